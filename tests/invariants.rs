//! Physics invariants of the assembled vehicles (house style R14.3).
//!
//! * A neutrally buoyant vehicle with no input stays exactly where it is.
//! * With damping and restoring switched off, the hull conserves kinetic energy ½ νᵀMν: a
//!   skew-symmetric C(ν) does no work (Fossen 2021 §3.1), so any drift beyond the RK4 error
//!   would expose a wrong Coriolis matrix such as the Seed's printed eq. 6.
//! * M is symmetric positive definite for every valid design.
//! * A mirrored steer gives a mirrored turn; a centred tail gives no mean yaw drift.
//! * The hull's mass is derived from its semi-axes, its ballast and the water: a longer hull
//!   moves the mass, the inertia and the buoyancy together and stays neutrally buoyant; a
//!   weighed mass replaces the derivation and is reported beyond 1 %.
//! * The fin's area follows its span; the tail's centroid, length, inertia and the servo's
//!   load inertia follow the links and the fin.

use approx::assert_relative_eq;
use robosalmon::config::{Model, VehicleConfig};
use robosalmon::math::{rk4_step, Nu, Tau};
use robosalmon::model::hull::{Environment, Hull};
use robosalmon::model::vehicle::{Input, Vehicle};
use robosalmon::sim::{simulate, Trajectory};

fn load(name: &str, sets: &[&str]) -> VehicleConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    VehicleConfig::load(name, &sets).expect("default vehicle loads")
}

fn run(cfg: &VehicleConfig, t_end: f64, input: Input) -> Trajectory {
    match &cfg.model {
        Model::Tendon(v) => simulate(v.as_ref(), &cfg.sim, t_end, |_, _, _| input),
        Model::Propeller(v) => simulate(v.as_ref(), &cfg.sim, t_end, |_, _, _| input),
        Model::Auv(v) => simulate(v.as_ref(), &cfg.sim, t_end, |_, _, _| input),
    }
    .expect("simulation runs")
}

/// Mean of `f` over the samples with t in [from_s, end): a whole number of beat periods when
/// both ends are whole seconds (one sample more would bias the mean of a 1 Hz oscillation).
fn mean_over(traj: &Trajectory, from_s: f64, f: impl Fn(usize) -> f64) -> f64 {
    let end = traj.t_s.last().copied().unwrap_or(0.0) - 1e-9;
    let idx: Vec<usize> = (0..traj.len())
        .filter(|&i| traj.t_s[i] >= from_s - 1e-9 && traj.t_s[i] < end)
        .collect();
    idx.iter().map(|&i| f(i)).sum::<f64>() / idx.len() as f64
}

#[test]
fn no_input_gives_no_motion() {
    for name in ["tendon", "propeller"] {
        // The shipped vehicles as they are: their mass is derived from the hull's displaced
        // water, so g(η) vanishes identically at rest (before, the stated 7.069 kg left
        // 4 mN of net weight and this test had to set an exact mass).
        let cfg = load(name, &[]);
        let traj = run(&cfg, 20.0, Input::default());
        for i in 0..traj.len() {
            // No force anywhere: the state must stay at zero up to round-off.
            assert!(
                traj.eta[i].norm() < 1e-9 && traj.nu[i].norm() < 1e-9,
                "{name}: moved at t = {}",
                traj.t_s[i]
            );
        }
    }
}

#[test]
fn undamped_hull_conserves_kinetic_energy() {
    let cfg = load(
        "tendon",
        &[
            "hull.surge_drag_coefficient=0",
            "hull.cross_flow_drag_coefficient=0",
            "hull.roll_damping_ratio=0",
            "hull.pitch_damping_ratio=0",
            "hull.body_lift_coefficient=0",
            "hull.munk_moment_factor=1",
            "tail.cross_flow_drag_coefficient=0",
        ],
    );
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let mut p = v.hull.p;
    p.cg_below_cb_m = 0.0;
    // The mass is the derived, neutral one (no weighed mass in the shipped hull).
    assert_eq!(p.mass_kg, None);
    let strips = robosalmon::model::tendon_vehicle::tail_strips(
        &v.p.tail,
        v.p.thrust.lighthill_beta,
        -p.semi_major_m,
    );
    // The vehicle's own parts stay: they are rigid-body mass, which conserves energy too.
    let parts: Vec<_> = v.p.parts.values().copied().collect();
    let hull = Hull::build(
        &p,
        &Environment {
            water_density_kg_m3: 1000.0,
        },
        &strips,
        &parts,
    )
    .unwrap();
    let energy = |nu: &Nu| 0.5 * nu.dot(&(hull.M * nu));
    let mut x = nalgebra::SVector::<f64, 12>::zeros();
    let nu0 = Nu::new(0.4, -0.1, 0.05, 0.3, -0.2, 0.25);
    x.fixed_rows_mut::<6>(6).copy_from(&nu0);
    let e0 = energy(&nu0);
    for _ in 0..10_000 {
        x = rk4_step(&x, 1e-3, |s| {
            robosalmon::sim::state_rate(&hull, s, &Tau::zeros())
        });
    }
    let nu: Nu = x.fixed_rows::<6>(6).into_owned();
    // RK4 at 1 ms over 10 s on motions with rates ≈ 1 rad/s: energy error O(h⁴) ≈ 1e-10.
    assert_relative_eq!(energy(&nu), e0, max_relative = 1e-8);
}

#[test]
fn mass_matrix_is_positive_definite_across_designs() {
    for (a, b, span, link) in [
        (0.25, 0.06, 0.06, 0.015),
        (0.30, 0.075, 0.12, 0.025),
        (0.40, 0.09, 0.18, 0.035),
    ] {
        let cfg = load(
            "tendon",
            &[
                &format!("hull.semi_major_m={a}"),
                &format!("hull.semi_minor_m={b}"),
                &format!("tail.fin_span_m={span}"),
                &format!("tail.link_length_m={link}"),
            ],
        );
        let Model::Tendon(v) = &cfg.model else {
            unreachable!()
        };
        let m = v.hull.M;
        assert_relative_eq!(m, m.transpose(), epsilon = 1e-14);
        assert!(m.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
    }
}

#[test]
fn mirrored_steer_gives_a_mirrored_turn() {
    for name in ["tendon", "propeller"] {
        let cfg = load(name, &[]);
        let port = run(
            &cfg,
            40.0,
            Input {
                throttle: 1.0,
                steer: -1.0,
                ..Input::default()
            },
        );
        let stbd = run(
            &cfg,
            40.0,
            Input {
                throttle: 1.0,
                steer: 1.0,
                ..Input::default()
            },
        );
        let r_port = mean_over(&port, 20.0, |i| port.nu[i][5]);
        let r_stbd = mean_over(&stbd, 20.0, |i| stbd.nu[i][5]);
        assert!(
            r_stbd > 0.0,
            "{name}: positive steer must turn to starboard"
        );
        // The tail beat starts with the same phase in both runs and the propeller torque rolls
        // the hull one way only, so the mirror is exact only up to those: 1 %.
        assert_relative_eq!(r_port, -r_stbd, max_relative = 0.01);
    }
}

#[test]
fn centred_tail_gives_no_mean_yaw_drift() {
    let cfg = load("tendon", &[]);
    let traj = run(
        &cfg,
        60.0,
        Input {
            throttle: 1.0,
            ..Input::default()
        },
    );
    let r_bar = mean_over(&traj, 30.0, |i| traj.nu[i][5]);
    let u_bar = mean_over(&traj, 30.0, |i| traj.nu[i][0]);
    // The mean yaw rate of a symmetric stroke must vanish; 1e-4 rad/s is 0.2° over 30 s.
    assert!(r_bar.abs() < 1e-4, "mean yaw rate {r_bar} rad/s");
    assert!(u_bar > 0.1);
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    assert!(v.oscillation_period_s(1.0).is_some());
}

/// ρ·(4/3)πab² of the shipped hull's minor semi-axis 0.075 m in fresh water (kg).
fn displaced_kg(semi_major_m: f64) -> f64 {
    1000.0 * 4.0 / 3.0 * std::f64::consts::PI * semi_major_m * 0.075 * 0.075
}

#[test]
fn a_longer_hull_moves_its_mass_inertia_and_buoyancy_together_and_stays_neutral() {
    let base = load("tendon", &[]);
    let long = load("tendon", &["hull.semi_major_m=0.33"]);
    for (cfg, a) in [(&base, 0.30), (&long, 0.33)] {
        let h = cfg.model.hull();
        assert_relative_eq!(h.mass_kg, displaced_kg(a), max_relative = 1e-12);
        assert_relative_eq!(h.M_rb[(0, 0)], h.mass_kg, max_relative = 1e-15);
        assert!(h.net_buoyancy_n().abs() < 1e-12, "{}", h.net_buoyancy_n());
    }
    // Roll inertia (2/5) m b² + m z_g² about the CO: ∝ m at a fixed b and z_g, so 10 % more.
    let (hb, hl) = (base.model.hull(), long.model.hull());
    assert_relative_eq!(hl.M_rb[(3, 3)] / hb.M_rb[(3, 3)], 1.1, max_relative = 1e-12);
    // And the run: with the mass stated (7.069 kg) the longer hull displaced 0.78 kg more
    // water than it weighed and rose 29.5 m in the 60 s forward run; now it ends within
    // 0.3 m of the shipped hull's depth (both about 2.4 m up: with no depth control the
    // beating tail's roll and yaw trim the nose up, a mean pitch of 4.9° over the last 20 s).
    let depth = |cfg: &VehicleConfig| {
        let (_, traj) = cfg.run(robosalmon::maneuver::Maneuver::Surge).unwrap();
        traj.eta.last().unwrap()[2]
    };
    let (zb, zl) = (depth(&base), depth(&long));
    assert!((zl - zb).abs() < 0.3, "depth {zl} m against {zb} m");
}

#[test]
fn a_weighed_mass_replaces_the_derived_one_and_beyond_one_percent_is_reported() {
    let tmp = tempfile::tempdir().unwrap();
    // The resolved vehicle holds the hull inline: a weighed mass is one more line in it.
    let text = load("tendon", &[]).resolved_toml();
    assert!(text.contains("[hull]\n"), "{text}");
    let weighed = |m: f64| {
        let t = text.replacen("[hull]\n", &format!("[hull]\nmass_kg = {m}\n"), 1);
        VehicleConfig::from_text(&tmp.path().join("v.toml"), &t, &[]).unwrap()
    };
    let displaced = displaced_kg(0.30);
    // 0.45 % above the derived mass: within what a scale and the semi-axes explain.
    let close = weighed(7.1);
    assert_relative_eq!(close.model.hull().mass_kg, 7.1, max_relative = 1e-15);
    assert!(close.warnings.is_empty(), "{:?}", close.warnings);
    // 6.1 % above it: used, and reported with its net buoyancy (the vehicle sinks).
    let heavy = weighed(7.5);
    let h = heavy.model.hull();
    assert_relative_eq!(h.mass_kg, 7.5, max_relative = 1e-15);
    let net = (displaced - 7.5) * robosalmon::math::G_M_S2;
    assert_relative_eq!(h.net_buoyancy_n(), net, max_relative = 1e-12);
    let w = heavy.warnings.join("\n");
    assert_eq!(heavy.warnings.len(), 1, "{w}");
    assert!(
        w.contains("`hull.mass_kg` = 7.5 kg (weighed) is +6.1 %")
            && w.contains(&format!("{net:+.2} N")),
        "{w}"
    );
}

#[test]
fn the_fin_span_moves_the_fin_area_its_strips_its_drag_and_the_thrust_together() {
    // Trapezoid planform (h_p + s)/2 · c of the shipped fin (h_p 0.04 m, c 0.08 m).
    let area = |s: f64| 0.5 * (0.04 + s) * 0.08;
    let cfg = |s: f64| load("tendon", &[&format!("tail.fin_span_m={s}")]);
    let (narrow, wide) = (cfg(0.08), cfg(0.16));
    let tendon = |c: &VehicleConfig| match &c.model {
        Model::Tendon(v) => v.as_ref().clone(),
        _ => unreachable!(),
    };
    let (vn, vw) = (tendon(&narrow), tendon(&wide));
    for (v, s) in [(&vn, 0.08), (&vw, 0.16)] {
        assert_relative_eq!(v.p.tail.fin_area_m2(), area(s), max_relative = 1e-15);
        // The fin's resistive strips sum to ½ ρ C_D,fin A_fin with the file's ρ = 1000 and
        // C_D,fin = 1.2.
        assert_relative_eq!(
            v.resistive.fin_kg_per_m.iter().sum::<f64>(),
            0.5 * 1000.0 * 1.2 * area(s),
            max_relative = 1e-12
        );
        // Lighthill's virtual mass β (π/4) ρ s² with β = 0.5008.
        let m = 0.5008 * std::f64::consts::FRAC_PI_4 * 1000.0 * s * s;
        assert_relative_eq!(v.virtual_mass_kg_per_m, m, max_relative = 1e-12);
    }
    // The fin's added-mass strips integrate the same planform: their sway added mass grows
    // with the area, and the fin (part of the tail's mass) weighs more.
    assert!(vw.hull.M_a[(1, 1)] > vn.hull.M_a[(1, 1)]);
    assert!(vw.tail_mass.fin_kg > vn.tail_mass.fin_kg);
    assert_relative_eq!(
        vw.tail_mass.fin_kg / vn.tail_mass.fin_kg,
        area(0.16) / area(0.08),
        max_relative = 1e-12
    );
    // And the swim: the wider fin's thrust (∝ s²) outgrows its drag (∝ A_fin): faster.
    let speed = |c: &VehicleConfig| match c.run(robosalmon::maneuver::Maneuver::Surge).unwrap().0 {
        robosalmon::maneuver::Metrics::Surge(m) => m.steady_surge_speed_m_s,
        _ => unreachable!(),
    };
    assert!(speed(&wide) > speed(&narrow));
}

#[test]
fn the_links_move_the_tails_centroid_its_inertia_and_the_servos_load_together() {
    let cfg = |l: f64| load("tendon", &[&format!("tail.link_length_m={l}")]);
    let parts = |c: &VehicleConfig| match &c.model {
        Model::Tendon(v) => (
            v.tail_mass,
            v.servo.p.load_inertia_kg_m2.unwrap(),
            v.hull.M_rb[(5, 5)],
        ),
        _ => unreachable!(),
    };
    let (short, long) = (parts(&cfg(0.015)), parts(&cfg(0.030)));
    // Length n·l + c_f; the centroid moves aft by the links' half-length change weighted by
    // their share of the mass (the fin moves by the whole change).
    assert_relative_eq!(short.0.length_m, 10.0 * 0.015 + 0.08, max_relative = 1e-15);
    assert_relative_eq!(long.0.length_m, 10.0 * 0.030 + 0.08, max_relative = 1e-15);
    let m_t = 0.4238;
    let shift = (short.0.links_kg * 0.5 * 0.15 + short.0.fin_kg * 0.15) / m_t;
    assert_relative_eq!(
        short.0.centroid_x_m - long.0.centroid_x_m,
        shift,
        max_relative = 1e-12
    );
    // The servo's load (r/b_t)² J_Θ grows with the lever arms, and so does the yaw inertia.
    assert!(long.1 > 2.0 * short.1, "{} against {}", long.1, short.1);
    assert!(long.2 > short.2);
    // At the shipped tail the load is ≈ 1.3e-3 kg·m² (docs/model.md §2.3a), a third of the
    // 3e-3 the file stated before it was derived: by hand, links 0.402 kg → 8.3e-4, fin
    // 0.021 kg at 0.146 m → 4.5e-4, times (24.87/25)².
    let shipped = parts(&load("tendon", &[]));
    assert_relative_eq!(shipped.1, 1.27e-3, max_relative = 0.02);
}

/// The Munk factor is a property of the hull (docs/model.md §3.4): it scales the hull's own
/// Munk moment, not the tail's or the fins' added mass. Its effect on the yaw and pitch moment
/// of an oblique flow is therefore the same in both vehicles, which share the hull; were it
/// applied to each vehicle's whole added mass (strips included) the two would differ by the
/// tail's and the fins' share (6.45 against 5.50 kg of Munk coefficient).
#[test]
fn the_munk_factor_moves_the_same_hull_moment_in_both_vehicles() {
    let nu: Nu = Nu::from_column_slice(&[0.5, 0.08, -0.05, 0.0, 0.0, 0.0]);
    let moment = |name: &str, f: &str| {
        let cfg = load(name, &[&format!("hull.munk_moment_factor={f}")]);
        cfg.model.hull().lift_force(&nu)
    };
    let mut effects = Vec::new();
    for name in ["tendon", "propeller"] {
        let (lo, hi) = (moment(name, "0.8"), moment(name, "1.0"));
        effects.push([hi[4] - lo[4], hi[5] - lo[5]]);
    }
    for k in 0..2 {
        assert!(effects[0][k].abs() > 1e-4, "{effects:?}");
        assert_relative_eq!(effects[0][k], effects[1][k], max_relative = 1e-12);
    }
}

/// A straight tail at rest in still water gets no force, and in a straight stream with the
/// tail held straight the only force is along −x (no side force or yaw moment: a sign or
/// symmetry error in the tail's forces would show here).
#[test]
fn a_straight_tail_at_rest_gets_no_force_and_in_a_stream_only_a_drag() {
    let cfg = load("tendon", &[]);
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let still = Input {
        throttle: 0.0,
        steer: 0.0,
        servo_rad: None,
        switch: None,
    };
    for (u, drag) in [(0.0, false), (0.5, true)] {
        let nu = Nu::from_column_slice(&[u, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut x = Default::default();
        for k in 0..200 {
            let o = v.fast_step(&mut x, &still, k as f64 * 5e-3, &nu, 5e-3);
            let t = v.tau(&nu, &o);
            for i in 1..6 {
                assert!(t[i].abs() < 1e-12, "u {u}: component {i} = {}", t[i]);
            }
            if drag {
                assert!(t[0] < -1e-3, "u {u}: X = {}", t[0]);
            } else {
                assert!(t[0].abs() < 1e-12, "u {u}: X = {}", t[0]);
            }
        }
    }
}

/// Every derived value names what it derives from, and nothing else moves it: each numeric key
/// of the shipped vehicles is moved by 1 % (an integer by one) and the vehicle rebuilt; a
/// derived value changes exactly when the moved key is one of its listed inputs (the net
/// buoyancy of a vehicle whose mass is derived stays 0 whatever its inputs do: it is checked
/// one way only).
#[test]
fn a_derived_value_moves_with_its_listed_inputs_and_nothing_else() {
    use robosalmon::config::keys::DERIVED;
    use robosalmon::config::VehicleSpec;
    for name in ["tendon", "propeller"] {
        let base = load(name, &[]);
        let kind = base.kind();
        let keys = VehicleSpec::load(name).unwrap().keys(&[]).unwrap();
        let mut moved_any = 0;
        for k in keys
            .iter()
            .filter(|k| !matches!(k.stated, robosalmon::config::Stated::Derived { .. }))
        {
            let text = match &k.value {
                toml::Value::Float(v) if *v != 0.0 => format!("{}={}", k.key, v * 1.01),
                toml::Value::Float(_) => format!("{}=0.001", k.key),
                toml::Value::Integer(i) => format!("{}={}", k.key, i + 1),
                _ => continue,
            };
            let Ok(moved) = VehicleConfig::load(name, std::slice::from_ref(&text)) else {
                continue;
            };
            moved_any += 1;
            for d in DERIVED.iter().filter(|d| d.kinds.contains(&kind)) {
                let (Some(a), Some(b)) = ((d.value)(&base.model), (d.value)(&moved.model)) else {
                    continue;
                };
                let changed = (a - b).abs() > 1e-12 * a.abs().max(1e-9);
                let listed = d.from.contains(&k.key.as_str());
                if d.key == "hull.net_buoyancy_n" {
                    assert!(
                        !changed || listed,
                        "{name}: {text} moves {} ({a} -> {b})",
                        d.key
                    );
                } else {
                    assert_eq!(
                        changed,
                        listed,
                        "{name}: {text} {} {} ({a} -> {b}), which lists {:?}",
                        if changed { "moves" } else { "does not move" },
                        d.key,
                        d.from
                    );
                }
            }
        }
        assert!(moved_any > 40, "{name}: only {moved_any} keys moved");
    }
}

/// The tail's power balance over a steady cycle, the vehicle towed straight at U (a towing
/// tank): the power the servo's output shaft gives the tendons, τ_load φ̇, equals the power of
/// the water's forces on the tail, split as useful power (the tail's thrust on the hull, X U),
/// the power Lighthill's reactive force leaves in the wake (½ m w² u_t at the trailing edge,
/// Lighthill 1971) and the power the resistive forces dissipate (Σ ½ρ C_D h Δl |w|³). The
/// water's side is formed here from the section positions of the general D-H product, their
/// velocities by central differences in time, and the two force laws written out: not from the
/// vehicle's own loop. A servo loaded with the moment about joint 1 instead of the virtual
/// work of the uniform bend (the mean of the joint moments) gives 1.42 W of shaft power against
/// 0.90 W in the water (+57 %).
#[test]
fn the_tails_power_balance_closes_over_a_steady_cycle() {
    use robosalmon::model::tail::{dh_forward, FIN_STRIPS};
    let cfg = load("tendon", &[]);
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let (u, dt) = (0.6, 2e-4);
    let nu = Nu::from_column_slice(&[u, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let full = Input {
        throttle: 1.0,
        steer: 0.0,
        servo_rad: None,
        switch: None,
    };
    let p = &v.p.tail;
    let n = p.joints;
    let rho = 1000.0;
    let (cd_link, cd_fin) = (
        p.cross_flow_drag_coefficient,
        v.p.thrust.fin_drag_coefficient,
    );
    let m_te = v.virtual_mass_kg_per_m;
    let root = v.root_x_m;
    // Sections (x, y, direction angle, ½ρ C_D h Δl) of the tail at bend Θ.
    let sections = |bend: f64| {
        let th = vec![bend / n as f64; n];
        let l = p.link_length_m;
        let dc = p.fin_chord_m / FIN_STRIPS as f64;
        let mut out = Vec::new();
        for k in 1..=n {
            let (x0, y0, a) = dh_forward(&th[..k], l, -0.5 * l);
            let h = p.link_depth_m((k as f64 - 0.5) / n as f64);
            out.push((root - x0, y0, a, 0.5 * rho * cd_link * h * l));
        }
        for j in 0..FIN_STRIPS {
            let f = (j as f64 + 0.5) / FIN_STRIPS as f64;
            let (x0, y0, a) = dh_forward(&th, l, f * p.fin_chord_m);
            out.push((root - x0, y0, a, 0.5 * rho * cd_fin * p.fin_depth_m(f) * dc));
        }
        let (x0, y0, a) = dh_forward(&th, l, p.fin_chord_m);
        out.push((root - x0, y0, a, 0.0));
        out
    };
    let period = 1.0 / v.p.drive.max_tail_freq_hz;
    let steps = (period / dt).round() as usize;
    let mut x = Default::default();
    // Ten beats to settle the servo, then one measured.
    for k in 0..10 * steps {
        v.fast_step(&mut x, &full, k as f64 * dt, &nu, dt);
    }
    let (mut shaft, mut useful, mut wake, mut dissipated) = (0.0, 0.0, 0.0, 0.0);
    let (mut reactive_x, mut resistive_x) = (0.0, 0.0);
    for k in 10 * steps..11 * steps {
        let ts = v.tail_state(&x.servo);
        let f = v.tail_forces(&ts, &nu);
        reactive_x += f.reactive_n[0];
        resistive_x += f.resistive.force_x_n;
        shaft += f.servo_load_torque_n_m * v.servo.output_speed_rad_s(&x.servo);
        // The water's side, from the D-H sections moving at Θ̇.
        let (bend, rate) = (ts.tip.angle_rad, ts.tip.angle_rate_rad_s);
        let h = 1e-6;
        let (now, ahead, behind) = (sections(bend), sections(bend + h), sections(bend - h));
        let mut fx = 0.0;
        for i in 0..now.len() {
            let (_, _, ang, kk) = now[i];
            // Body x of a section is root − x₀: its velocity is the hull's u plus its own.
            let vx = u + (ahead[i].0 - behind[i].0) / (2.0 * h) * rate;
            let vy = (ahead[i].1 - behind[i].1) / (2.0 * h) * rate;
            let (s, c) = ang.sin_cos();
            let w = vx * s + vy * c;
            if i + 1 < now.len() {
                let fn_ = -kk * w.abs() * w;
                fx += fn_ * s;
                dissipated += kk * w.abs().powi(3);
            } else {
                // The trailing edge: Lighthill's reactive force and the power it sheds.
                let ut = vx * c - vy * s;
                fx += 0.5 * m_te * w * w * c - m_te * ut * w * s;
                wake += 0.5 * m_te * w * w * ut;
            }
        }
        useful += fx * u;
        v.fast_step(&mut x, &full, k as f64 * dt, &nu, dt);
    }
    let s = steps as f64;
    let (shaft, useful, wake, dissipated) = (shaft / s, useful / s, wake / s, dissipated / s);
    eprintln!(
        "tail power at U = {u} m/s: shaft {shaft:.4} W = useful {useful:.4} + wake {wake:.4} + dissipated {dissipated:.4} W (Froude efficiency {:.3}); mean X: reactive {:.4} N, resistive {:.4} N",
        useful / shaft,
        reactive_x / s,
        resistive_x / s
    );
    assert!(shaft > 0.0 && wake > 0.0 && dissipated > 0.0);
    // Central differences in Θ (h = 1e-6 rad): ≈ 1e-10 relative per section.
    assert_relative_eq!(shaft, useful + wake + dissipated, max_relative = 1e-6);
}
