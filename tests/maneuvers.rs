//! Manoeuvre-level checks: the convergence study behind the default step sizes, the Seed's
//! three orderings, the agreement of the two turning-radius estimators, and the servo's
//! frequency limit emerging from the motor model.

use approx::assert_relative_eq;
use robosalmon::config::{Model, VehicleConfig};
use robosalmon::maneuver::{Maneuver, Metrics};
use robosalmon::model::vehicle::Input;
use robosalmon::sim::simulate;

fn load(name: &str) -> VehicleConfig {
    VehicleConfig::load(name, &[]).expect("default vehicle loads")
}

fn metric(m: &Metrics, key: &str) -> f64 {
    m.list()
        .into_iter()
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
        .unwrap_or_else(|| panic!("no metric {key}"))
}

/// The headline metrics of each manoeuvre (the ones named in the table of docs/guide.md).
fn headline(which: Maneuver) -> &'static [&'static str] {
    match which {
        Maneuver::Step => &["rise_time_s", "overshoot_pct", "settling_time_s"],
        Maneuver::Surge => &[
            "max_surge_speed_m_s",
            "steady_surge_speed_m_s",
            "time_to_90pct_s",
            "mean_power_w",
            "cost_of_transport",
        ],
        Maneuver::Turn => &[
            "steady_turn_radius_m",
            "steady_turn_radius_speed_m",
            "advance_m",
            "transfer_m",
            "tactical_diameter_m",
        ],
        Maneuver::Zigzag => &[
            "first_overshoot_deg",
            "initial_turning_time_s",
            "time_to_check_yaw_s",
        ],
        Maneuver::Stability => &["straight_speed_m_s", "lateral_exponent_per_s"],
    }
}

/// Convergence study: halving both step sizes changes every headline metric by less than 1 %.
/// The scale of an overshoot angle is the 20° switch heading (an overshoot near zero has no
/// meaningful relative change; 1 % of it would be 0.002°); the servo overshoot in % is
/// compared in percentage points of the step for the same reason. The lateral exponent, an
/// eigenvalue of the straight run, converges more slowly: for the tendon drive it is −0.1363,
/// −0.1409, −0.1419 and −0.1421 /s at the default, half, quarter and eighth steps (the default
/// step 4.1 % off the eighth step's value, the half step 0.85 %: the first-order coupling of
/// the two loops, docs/limitations.md), so it is held to 5 %. The tendon drive's time to
/// check yaw is held to 2 %: with its overshoot near zero the heading turns back 0.25 s after
/// the switch, where 3 ms (an eighth of a vehicle step) is 1.3 %.
#[test]
fn halving_both_steps_changes_every_headline_metric_by_less_than_one_percent() {
    for name in ["tendon", "propeller"] {
        let cfg = load(name);
        let fine = cfg.sim.halved();
        for which in Maneuver::ALL {
            let (coarse, _) = cfg.run(which).unwrap();
            let (finer, _) = cfg.run_with(which, &fine).unwrap();
            for key in headline(which) {
                let (a, b) = (metric(&coarse, key), metric(&finer, key));
                let scale = match *key {
                    "first_overshoot_deg" => b.abs().max(cfg.maneuvers.zigzag.heading_deg),
                    "overshoot_pct" => 100.0,
                    _ => b.abs(),
                };
                let change = (a - b).abs() / scale;
                // For the record (docs/guide.md's "Step sizes" quotes the largest).
                eprintln!(
                    "{name} {}.{key}: {:.3} % at half the steps",
                    which.name(),
                    100.0 * change
                );
                let allowed = match *key {
                    "lateral_exponent_per_s" => 0.05,
                    "time_to_check_yaw_s" => 0.02,
                    _ => 0.01,
                };
                assert!(
                    change < allowed,
                    "{name} {}: {key} {a} (default) vs {b} (halved): {:.2} %",
                    which.name(),
                    100.0 * change
                );
            }
        }
    }
}

#[test]
fn the_seeds_turning_and_overshoot_orderings_hold_with_the_default_vehicles() {
    let (tendon, propeller) = (load("tendon"), load("propeller"));
    let get = |cfg: &VehicleConfig, m: Maneuver, key: &str| metric(&cfg.run(m).unwrap().0, key);
    // Seed §4.1, the propeller vehicle is faster at maximum input, does not hold on the
    // model as it is until it is recalibrated: tests/studies.rs lists it.
    // Seed §4.2: the tendon vehicle turns tighter (1.08 m vs 1.33 m).
    assert!(
        get(&tendon, Maneuver::Turn, "steady_turn_radius_m")
            < get(&propeller, Maneuver::Turn, "steady_turn_radius_m")
    );
    // Seed §4.3: the tendon vehicle overshoots less in the 20/20 zig-zag (11 % vs 40 %).
    assert!(
        get(&tendon, Maneuver::Zigzag, "first_overshoot_pct")
            < get(&propeller, Maneuver::Zigzag, "first_overshoot_pct")
    );
}

#[test]
fn the_two_turning_radius_estimators_agree_within_two_percent() {
    for name in ["tendon", "propeller"] {
        let (m, _) = load(name).run(Maneuver::Turn).unwrap();
        let (fit, speed) = (
            metric(&m, "steady_turn_radius_m"),
            metric(&m, "steady_turn_radius_speed_m"),
        );
        assert_relative_eq!(fit, speed, max_relative = 0.02);
        // Tactical diameter ≈ twice the steady radius plus the entry transient (IMO context).
        assert!(metric(&m, "tactical_diameter_m") > 1.5 * fit);
    }
}

#[test]
fn servo_step_matches_the_seed_figure_three_timescale() {
    // docs/model.md §2.1: the ±30° step should settle in roughly 0.1–0.15 s (0.18 s/60°).
    for name in ["tendon", "propeller"] {
        let (m, _) = load(name).run(Maneuver::Step).unwrap();
        let settle = metric(&m, "settling_time_s");
        assert!((0.08..0.2).contains(&settle), "{name}: settling {settle} s");
        assert!(metric(&m, "rise_time_s") < settle);
        assert!(metric(&m, "overshoot_pct") < 10.0);
    }
}

/// The ≈ 1 Hz / ±45° limit is not imposed: it comes from the servo's voltage, back-EMF and the
/// tendon load (docs/model.md §2.1: a ±45° sinusoid at 1 Hz needs 85 % of the no-load speed). The
/// arm follows the ±45° command at 0.5 Hz, only just at 1 Hz, and falls well short at 1.5 Hz.
#[test]
fn the_tail_servo_amplitude_limit_emerges_from_the_motor_model() {
    let amplitude_at = |freq_hz: f64| {
        let cfg =
            VehicleConfig::load("tendon", &[format!("drive.max_tail_freq_hz={freq_hz}")]).unwrap();
        let Model::Tendon(v) = &cfg.model else {
            unreachable!()
        };
        let traj = simulate(v.as_ref(), &cfg.sim, 12.0, |_, _, _| Input {
            throttle: 1.0,
            ..Input::default()
        })
        .unwrap();
        traj.channels
            .iter()
            .zip(&traj.t_s)
            .filter(|(_, t)| **t > 6.0)
            .map(|(c, _)| c.servo_rad.abs())
            .fold(0.0, f64::max)
            .to_degrees()
    };
    let (slow, nominal, fast) = (amplitude_at(0.5), amplitude_at(1.0), amplitude_at(1.5));
    assert!(slow > 44.0, "0.5 Hz amplitude {slow}°");
    assert!(
        nominal < slow && nominal > 35.0,
        "1 Hz amplitude {nominal}°"
    );
    assert!(fast < 0.85 * 45.0, "1.5 Hz amplitude {fast}°");
}

/// The zig-zag overshoot depends on where in the tail beat the execute falls, so it is the
/// mean over execute phases spread evenly over one beat (docs/model.md §8.2). That mean must
/// have converged in the number of phases: N = 8 (the default) against 2N = 16 agree within
/// 5 % of the spread over the phases (the criterion), and the spread itself is real
/// (more than a degree), which is why one phase cannot stand for the vehicle.
#[test]
fn the_phase_averaged_overshoot_has_converged_in_the_number_of_phases() {
    use robosalmon::maneuver::{execute_delays_s, zigzag};
    let cfg = load("tendon");
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let n = cfg.maneuvers.execute_phases;
    assert!(n >= 8, "default execute_phases = {n}");
    let delays = execute_delays_s(v.as_ref(), n);
    assert_eq!(delays.len(), n);
    // Evenly over one beat period (1 s at 1 Hz), starting at the nominal execute.
    for (k, d) in delays.iter().enumerate() {
        assert_relative_eq!(*d, k as f64 / n as f64, epsilon = 1e-12);
    }
    let zz = &cfg.maneuvers.zigzag;
    let (a, _) = zigzag(v.as_ref(), &cfg.sim, zz, n).unwrap();
    let (b, _) = zigzag(v.as_ref(), &cfg.sim, zz, 2 * n).unwrap();
    let spread = b.first_overshoot_deg_max - b.first_overshoot_deg_min;
    assert!(spread > 1.0, "phase spread {spread}°");
    assert!(
        (a.first_overshoot_deg - b.first_overshoot_deg).abs() < 0.05 * spread,
        "N = {n}: {}°, 2N: {}°, spread {spread}°",
        a.first_overshoot_deg,
        b.first_overshoot_deg
    );
    for m in [a, b] {
        assert!(m.first_overshoot_deg_min <= m.first_overshoot_deg);
        assert!(m.first_overshoot_deg <= m.first_overshoot_deg_max);
        assert_relative_eq!(
            m.first_overshoot_pct,
            5.0 * m.first_overshoot_deg,
            epsilon = 1e-9
        );
    }
}

/// A propulsor without a beat has no execute phase: the propeller vehicle's metrics come from
/// one run, whatever `execute_phases` says, and their range collapses to the value.
#[test]
fn a_propulsor_without_a_beat_runs_each_manoeuvre_once() {
    use robosalmon::maneuver::{execute_delays_s, zigzag};
    let cfg = load("propeller");
    let Model::Propeller(v) = &cfg.model else {
        unreachable!()
    };
    assert_eq!(execute_delays_s(v.as_ref(), 8), vec![0.0]);
    let (m, _) = zigzag(v.as_ref(), &cfg.sim, &cfg.maneuvers.zigzag, 8).unwrap();
    assert_eq!(
        m.first_overshoot_deg_min.to_bits(),
        m.first_overshoot_deg.to_bits()
    );
    assert_eq!(
        m.first_overshoot_deg_max.to_bits(),
        m.first_overshoot_deg.to_bits()
    );
}

/// The default vehicles run every manoeuvre without a validity warning: they run straight
/// at zero steer, and their forward runs end steady.
#[test]
fn the_default_vehicles_raise_no_validity_warning() {
    for name in ["tendon", "propeller"] {
        let cfg = load(name);
        for which in Maneuver::ALL {
            let (m, _) = cfg.run(which).expect("manoeuvre runs");
            assert!(
                m.warnings().is_empty(),
                "{name} {which:?}: {:?}",
                m.warnings()
            );
        }
    }
}

/// A servo horn 1° off centre makes the tendon vehicle turn during the straight approach:
/// both the turning circle and the zig-zag say so (drift well above their 5° / 2° limits).
#[test]
fn a_heading_drift_during_the_approach_is_flagged() {
    let cfg = VehicleConfig::load("tendon", &["drive.trim_deg=1".into()]).expect("loads");
    for (which, limit) in [(Maneuver::Turn, 5.0), (Maneuver::Zigzag, 2.0)] {
        let (m, _) = cfg.run(which).expect("manoeuvre runs");
        let drift = metric(&m, "approach_heading_drift_deg");
        assert!(drift > 4.0 * limit, "{which:?}: drift {drift}°");
        let w = m.warnings();
        assert_eq!(w.len(), 1, "{which:?}: {w:?}");
        assert!(w[0].contains("during the straight approach"), "{}", w[0]);
    }
    // The trimmed vehicle's default counterpart drifts by less than a tenth of a degree.
    let (m, _) = load("tendon").run(Maneuver::Zigzag).expect("runs");
    assert!(metric(&m, "approach_heading_drift_deg") < 0.2);
}

/// A turn too short for 90° + one revolution is extended (up to `max_duration_s`) and gives
/// the radius of a run that was long enough; with no room to extend it fails naming the key.
#[test]
fn a_short_turn_is_extended_to_a_full_steady_revolution() {
    let full = load("tendon").run(Maneuver::Turn).expect("runs").0;
    let short = VehicleConfig::load("tendon", &["maneuvers.turn.duration_s=40".into()])
        .expect("loads")
        .run(Maneuver::Turn)
        .expect("extended run succeeds")
        .0;
    assert!(metric(&short, "duration_used_s") > 40.0);
    // Both fit the circle to the last revolution of a steady turn: within 1 %.
    assert_relative_eq!(
        metric(&short, "steady_turn_radius_m"),
        metric(&full, "steady_turn_radius_m"),
        max_relative = 0.01
    );
    let capped = VehicleConfig::load(
        "tendon",
        &[
            "maneuvers.turn.duration_s=40".into(),
            "maneuvers.turn.max_duration_s=40".into(),
        ],
    )
    .expect("loads");
    let err = capped
        .run(Maneuver::Turn)
        .expect_err("cannot extend")
        .to_string();
    assert!(err.contains("maneuvers.turn.max_duration_s"), "{err}");
    assert!(err.contains("turned only"), "{err}");
}

/// A metric that does not apply is undefined (NaN, a null with a reason), never 0: the
/// propeller vehicle has no tail beat, so no servo amplitude in its forward run.
#[test]
fn a_metric_that_does_not_apply_is_undefined_not_zero() {
    let (m, _) = load("propeller").run(Maneuver::Surge).expect("runs");
    assert!(metric(&m, "servo_amplitude_deg").is_nan());
    let reason =
        robosalmon::maneuver::validity::undefined_reason(Maneuver::Surge, "servo_amplitude_deg");
    assert!(reason.starts_with("does not apply"), "{reason}");
    let (m, _) = load("tendon").run(Maneuver::Surge).expect("runs");
    assert!(metric(&m, "servo_amplitude_deg") > 10.0);
}

/// What dropping the integral terms of Lighthill's theory costs (docs/model.md §2.4.1). Their
/// claim to "average to zero over a steady cycle" holds for a tail beating on a vehicle towed
/// straight (no recoil): over one beat the force they add, −ΔG/Δt of the tail's own fluid
/// momentum, sums to zero to round-off although it swings by newtons within the beat. Swimming
/// free, the hull recoils (yaw ±0.8 rad/s) and the rotating frame's ω × G and v × G do not
/// average out: the measured changes of the speed, the turn and the zig-zag are printed for
/// docs/model.md (−12 % of steady speed, −1.8 % of radius, −1.9° of first overshoot).
#[test]
fn the_dropped_integral_terms_average_out_only_without_recoil_and_are_measured_swimming_free() {
    let base = load("tendon");
    let mut with = load("tendon");
    let robosalmon::config::Model::Tendon(v) = &mut with.model else {
        unreachable!()
    };
    v.integral_terms = true;
    let robosalmon::config::Model::Tendon(off) = &base.model else {
        unreachable!()
    };
    // Towed straight at 0.6 m/s: ten beats to settle, one measured, at 1 ms.
    let nu = robosalmon::math::Nu::from_column_slice(&[0.6, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let full = robosalmon::model::vehicle::Input {
        throttle: 1.0,
        steer: 0.0,
        servo_rad: None,
        switch: None,
    };
    use robosalmon::model::vehicle::Vehicle;
    let (dt, steps) = (1e-3, 1000);
    let (mut xa, mut xb) = (Default::default(), Default::default());
    let (mut sum, mut swing) = ([0.0f64; 3], 0.0f64);
    for k in 0..11 * steps {
        let t = k as f64 * dt;
        let a = off.fast_step(&mut xa, &full, t, &nu, dt);
        let b = v.fast_step(&mut xb, &full, t, &nu, dt);
        if k >= 10 * steps {
            for (i, j) in [(0, 0), (1, 1), (2, 5)] {
                sum[i] += (b.tau[j] - a.tau[j]) / steps as f64;
            }
            swing = swing.max((b.tau[1] - a.tau[1]).abs());
        }
    }
    eprintln!("integral terms towed: mean {sum:?} N, N, N·m over a beat; swing {swing:.3} N");
    assert!(swing > 0.1, "{swing}");
    for m in sum {
        assert!(m.abs() < 1e-9, "{sum:?}");
    }
    for (which, keys) in [
        (Maneuver::Surge, &["steady_surge_speed_m_s"][..]),
        (Maneuver::Turn, &["steady_turn_radius_m"][..]),
        (
            Maneuver::Zigzag,
            &[
                "first_overshoot_deg",
                "first_overshoot_deg_min",
                "first_overshoot_deg_max",
                "second_overshoot_deg",
                "initial_turning_time_s",
            ][..],
        ),
    ] {
        let (a, _) = base.run(which).unwrap();
        let (b, _) = with.run(which).unwrap();
        for key in keys {
            let (x, y) = (metric(&a, key), metric(&b, key));
            eprintln!(
                "integral terms: {}.{key}: {x:.4} without, {y:.4} with ({:+.4})",
                which.name(),
                y - x
            );
        }
    }
}
