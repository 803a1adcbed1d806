//! Validation of the torpedo-AUV core against an independent implementation: REMUS 100 as
//! Fossen parameterises it, `data/vehicles/remus100_fossen.toml`, against
//! PythonVehicleSimulator (PVS, github.com/cybergalactic/PythonVehicleSimulator, commit
//! c717e07 of 2025-05-13, `vehicles/remus100.py` with `lib/gnc.py`), and Prestero's coefficient
//! set, `data/vehicles/remus100_prestero.toml`, against his own combined coefficients.
//!
//! **How the reference numbers were obtained.** PVS's `remus100.dynamics` and
//! `gnc.attitudeEuler` were stepped from rest with the inputs below held (forward Euler, as its
//! `mainLoop.simulate` does) at h = 4, 2, 1 and 0.5 ms; the manoeuvre metrics were computed from
//! its trajectory by the definitions this project uses (docs/model.md §8): the steady radius a
//! least-squares circle through the track of the last full revolution, the tactical diameter
//! the transfer at 180° heading change, the zig-zag's rudder reversed the first step after the
//! heading change reaches ±the check angle, each overshoot the heading's excess over it. Steady
//! values agree to 7 digits at every h (Euler converges to the same fixed point); transient
//! ones move by first-order steps, and the value quoted is the 0.5 ms one (tactical diameter:
//! 36.82631 at 1 ms, 36.82644 at 0.5 ms, so ≈ 36.8266 at h → 0). Inputs: 1525 rpm throughout
//! (the propeller starting from rest with its 1 s lag), rudder 0 for a 20 s approach, then as
//! stated; stern planes 0; no current; ρ = 1026 kg/m³.
//!
//! **Tolerances.** The equations are the same (the hull file sets PVS's strip rule, section,
//! lift-drag and linear damping), so what is left is integration error: this project's
//! RK4 at 20 ms with exact actuator lags against PVS's Euler at 0.5 ms. Steady speed and
//! radius: 0.05 % (both converge to the same steady state). Advance, transfer and tactical
//! diameter: 0.1 % (the reference's own change from 1 to 0.5 ms is 0.01 %). Zig-zag overshoots
//! are small angles (≈ 1° of a 10–15° check) that PVS's trigger, quantised to its step,
//! scatters by ±0.005° (0.4 %) between step sizes: 1 %.

use robosalmon::config::VehicleConfig;
use robosalmon::maneuver::{Maneuver, Metrics};

fn vehicle(file: &str, sets: &[&str]) -> VehicleConfig {
    let path = format!("{}/data/vehicles/{file}", env!("CARGO_MANIFEST_DIR"));
    let sets: Vec<String> = sets.iter().map(|s| (*s).to_string()).collect();
    VehicleConfig::load(&path, &sets).unwrap()
}

fn metric(m: &Metrics, name: &str) -> f64 {
    m.list()
        .into_iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("no metric {name}"))
        .1
}

fn close(what: &str, ours: f64, reference: f64, rel: f64) {
    let err = (ours - reference).abs() / reference.abs();
    assert!(
        err <= rel,
        "{what}: ours {ours:.6} against PVS {reference:.6}: {:.3} % off (tolerance {:.2} %)",
        100.0 * err,
        100.0 * rel
    );
}

/// PVS reference values (see the module doc for how each was obtained).
mod pvs {
    /// Steady surge speed at 1525 rpm, rudder 0 (m/s; every h from 4 to 0.5 ms).
    pub const SPEED_M_S: f64 = 2.553_645;
    /// 15° rudder: steady radius (circle fit, m), tactical diameter, advance, transfer (m).
    pub const TURN_15: [f64; 4] = [18.461_73, 36.826_44, 19.864_92, 16.425_56];
    /// 7.5° rudder, the same four.
    pub const TURN_7_5: [f64; 4] = [30.132_45, 60.175_87, 31.868_74, 27.587_82];
    /// 15°/15° zig-zag: first and second overshoot (°), h = 0.5 ms.
    pub const ZIGZAG_15: [f64; 2] = [1.262_93, 1.150_75];
    /// 10°/10° zig-zag (rudder 10°): first and second overshoot (°), h = 0.5 ms.
    pub const ZIGZAG_10: [f64; 2] = [1.191_41, 0.954_95];
}

#[test]
fn val_remus100_steady_speed_at_the_nominal_rpm() {
    let cfg = vehicle("remus100_fossen.toml", &[]);
    let (m, _) = cfg.run(Maneuver::Surge).unwrap();
    close(
        "steady speed at 1525 rpm",
        metric(&m, "steady_surge_speed_m_s"),
        pvs::SPEED_M_S,
        5e-4,
    );
}

fn check_turn(steer: &str, reference: [f64; 4], label: &str) {
    let cfg = vehicle(
        "remus100_fossen.toml",
        &[steer, "maneuvers.turn.duration_s=200.0"],
    );
    let (m, _) = cfg.run(Maneuver::Turn).unwrap();
    close(
        &format!("{label}: steady turning diameter"),
        2.0 * metric(&m, "steady_turn_radius_m"),
        2.0 * reference[0],
        5e-4,
    );
    for (i, name) in ["tactical_diameter_m", "advance_m", "transfer_m"]
        .iter()
        .enumerate()
    {
        close(
            &format!("{label}: {name}"),
            metric(&m, name),
            reference[i + 1],
            1e-3,
        );
    }
}

#[test]
fn val_remus100_turning_and_tactical_diameter_at_15_and_7_5_degrees_of_rudder() {
    check_turn("maneuvers.turn.steer=1.0", pvs::TURN_15, "15° rudder");
    check_turn("maneuvers.turn.steer=0.5", pvs::TURN_7_5, "7.5° rudder");
}

#[test]
fn val_remus100_zigzag_overshoots() {
    for (sets, reference, label) in [
        (
            [
                "maneuvers.zigzag.steer=1.0",
                "maneuvers.zigzag.heading_deg=15.0",
            ],
            pvs::ZIGZAG_15,
            "15°/15°",
        ),
        (
            [
                "maneuvers.zigzag.steer=0.6666666666666666",
                "maneuvers.zigzag.heading_deg=10.0",
            ],
            pvs::ZIGZAG_10,
            "10°/10°",
        ),
    ] {
        let cfg = vehicle("remus100_fossen.toml", &sets);
        let (m, _) = cfg.run(Maneuver::Zigzag).unwrap();
        close(
            &format!("{label}: first overshoot"),
            metric(&m, "first_overshoot_deg"),
            reference[0],
            1e-2,
        );
        close(
            &format!("{label}: second overshoot"),
            metric(&m, "second_overshoot_deg"),
            reference[1],
            1e-2,
        );
    }
}

#[test]
fn val_remus100_the_shipped_steps_are_converged() {
    // Halving both steps moves the turning circle's metrics by less than 10⁻⁵ (measured:
    // 7·10⁻¹³ and 7·10⁻⁸, so the tolerance is over a hundred times the change) and the zig-zag's
    // overshoots by less than 0.1 % (measured: 0.075 % and 0.060 %: the overshoot's own step
    // error at the shipped steps, which this tolerance bounds with a margin of 1.3, so that a
    // coarser default step or a first-order coupling fails here).
    let base = vehicle("remus100_fossen.toml", &[]);
    let fine = vehicle(
        "remus100_fossen.toml",
        &["sim.dt_fast_s=0.0025", "sim.dt_vehicle_s=0.01"],
    );
    for (which, names, tolerance) in [
        (
            Maneuver::Turn,
            &["steady_turn_radius_m", "tactical_diameter_m"][..],
            1e-5,
        ),
        (
            Maneuver::Zigzag,
            &["first_overshoot_deg", "second_overshoot_deg"][..],
            1e-3,
        ),
    ] {
        let (a, _) = base.run(which).unwrap();
        let (b, _) = fine.run(which).unwrap();
        for n in names {
            let (x, y) = (metric(&a, n), metric(&b, n));
            eprintln!(
                "{n}: {x} at the shipped steps, {y} at half of them: {:.4} %",
                100.0 * ((x - y) / y).abs()
            );
            close(&format!("{n} under step halving"), x, y, tolerance);
        }
    }
}

#[test]
fn val_remus100_the_mss_strip_sum_is_a_stated_departure_from_the_integral() {
    // PVS sums 21 cross-flow stations at L/20 (5 % more than the length); the midpoint rule
    // integrates the length. docs/guide.md, "Other vehicles", quotes the difference.
    let mss = vehicle("remus100_fossen.toml", &[]);
    let mid = vehicle(
        "remus100_fossen.toml",
        &["hull.cross_flow_rule=\"midpoint\""],
    );
    let (a, _) = mss.run(Maneuver::Turn).unwrap();
    let (b, _) = mid.run(Maneuver::Turn).unwrap();
    let (ra, rb) = (
        metric(&a, "steady_turn_radius_m"),
        metric(&b, "steady_turn_radius_m"),
    );
    // The closed sum's end stations carry the most yaw damping (∝ x³): the midpoint rule
    // damps less and turns tighter, by far more than the validation tolerance (measured:
    // 18.46 → 17.14 m, −7.2 %).
    assert!(
        rb < ra && (ra - rb) / ra > 0.05,
        "the strip rule should matter: {ra} against {rb}"
    );
}

#[test]
fn val_remus100_prestero_hull_reproduces_his_combined_linear_coefficients() {
    // The hull file gives the body- and fin-lift parts; C_A from his added masses adds the
    // rest. The linearised hull force about straight motion at u₀ must give his combined
    // coefficients (Prestero 2001, Table B.1, as docs/model.md §11.2 lists them), with the
    // rigid-body ∓m u terms: ∂Y/∂v = Y_uv u₀, ∂Y/∂r = (Y_ur − m) u₀, ∂N/∂v = N_uv u₀,
    // ∂N/∂r = N_ur u₀, ∂Z/∂w = Z_uw u₀, ∂Z/∂q = (Z_uq + m) u₀, ∂M/∂w = M_uw u₀, ∂M/∂q = M_uq u₀.
    use robosalmon::config::Model;
    use robosalmon::math::Nu;
    use robosalmon::model::vehicle::Vehicle;
    let cfg = vehicle("remus100_prestero.toml", &[]);
    let Model::Auv(v) = &cfg.model else {
        panic!("an AUV")
    };
    let hull = v.hull();
    let m = 30.51;
    let u0 = 1.5;
    let force = |nu: &Nu| -hull.coriolis_force(nu) + hull.damping_force(nu) + hull.lift_force(nu);
    let d = |row: usize, col: usize| {
        let h = 1e-6;
        let mut a = Nu::zeros();
        a[0] = u0;
        let mut b = a;
        a[col] += h;
        b[col] -= h;
        (force(&a)[row] - force(&b)[row]) / (2.0 * h) / u0
    };
    for (what, got, want) in [
        ("Y_uv", d(1, 1), -28.6),
        ("Y_ur − m", d(1, 5), 5.22 - m),
        ("N_uv", d(5, 1), -24.0),
        ("N_ur", d(5, 5), -2.0),
        ("Z_uw", d(2, 2), -28.6),
        ("Z_uq + m", d(2, 4), -5.22 + m),
        ("M_uw", d(4, 2), 24.0),
        ("M_uq", d(4, 4), -2.0),
    ] {
        assert!(
            (got - want).abs() < 0.01,
            "{what}: {got:.4} against Prestero's {want}"
        );
    }
    // His combined set is straight-line unstable in yaw: Y_v N_r − N_v (Y_r − m u) < 0
    // (docs/model.md §11.2), which the straight approach's heading drift shows.
    let index = d(1, 1) * d(5, 5) - d(5, 1) * d(1, 5);
    assert!(index < 0.0, "stability index {index}");
    let open = vehicle(
        "remus100_prestero.toml",
        &["autopilot.heading_hold=false", "autopilot.depth_hold=false"],
    );
    let (turn, _) = open.run(Maneuver::Turn).unwrap();
    assert!(
        metric(&turn, "approach_heading_drift_deg") > 5.0,
        "the unstable set should drift on a straight approach, open loop"
    );
    // The shipped file's heading and depth hold keep the approach straight.
    let (turn, _) = cfg.run(Maneuver::Turn).unwrap();
    assert!(
        metric(&turn, "approach_heading_drift_deg") < 2.0,
        "the heading hold should keep the approach straight"
    );
}

#[test]
fn val_remus100_the_autopilot_holds_heading_and_depth_and_leaves_the_manoeuvre_alone() {
    // On the stable Fossen set, a heading and depth hold changes nothing after the execute:
    // the turn's steady radius is the open-loop one to 0.5 % (the hold only trims the stern
    // planes).
    let open = vehicle("remus100_fossen.toml", &[]);
    let path = format!(
        "{}/data/vehicles/remus100_fossen.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[autopilot]\nheading_hold = true\nheading_kp = 3.0\nheading_kd_s = 2.0\n\
           heading_ki_per_s = 0.2\ndepth_hold = true\ndepth_kp_rad_per_m = 0.1\n\
           max_pitch_deg = 15.0\npitch_kp = 5.0\npitch_kd_s = 2.0\npitch_ki_per_s = 0.3\n";
    let held = VehicleConfig::from_text(std::path::Path::new(&path), &text, &[]).unwrap();
    let (a, _) = open.run(Maneuver::Turn).unwrap();
    let (b, _) = held.run(Maneuver::Turn).unwrap();
    close(
        "turn radius with the depth hold",
        metric(&b, "steady_turn_radius_m"),
        metric(&a, "steady_turn_radius_m"),
        5e-3,
    );
    // On Prestero's unstable, 7 N buoyant set the hold is what keeps a straight run straight
    // and level: open loop it ends 120 s later turned through revolutions and 8 m deeper,
    // nose down; held, within 0.1° of its heading and 1 m of its depth.
    let end = |cfg: &VehicleConfig| *cfg.run(Maneuver::Surge).unwrap().1.eta.last().unwrap();
    let free = end(&vehicle(
        "remus100_prestero.toml",
        &["autopilot.heading_hold=false", "autopilot.depth_hold=false"],
    ));
    assert!(
        free[5].abs() > 1.0 && free[2].abs() > 5.0,
        "open loop: ψ {} rad, z {} m",
        free[5],
        free[2]
    );
    let kept = end(&vehicle("remus100_prestero.toml", &[]));
    assert!(
        kept[5].to_degrees().abs() < 0.1 && kept[2].abs() < 1.0,
        "held: ψ {}°, z {} m",
        kept[5].to_degrees(),
        kept[2]
    );
}
