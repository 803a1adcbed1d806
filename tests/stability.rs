//! Directional stability of the straight run (docs/model.md §8.4): the exponents of the
//! linearised motion, from central differences of the simulation over one map period, are
//! held to the decay of a small yaw disturbance in a simulated run, for the tendon, propeller
//! and REMUS 100 vehicles, and the analysis runs for all four shipped vehicles.

use robosalmon::config::{Model, VehicleConfig};
use robosalmon::maneuver::{lateral_deviation, Maneuver, Metrics, StabilityMetrics};

fn stability(cfg: &VehicleConfig) -> StabilityMetrics {
    match cfg.run(Maneuver::Stability).expect("runs").0 {
        Metrics::Stability(m) => m,
        _ => unreachable!(),
    }
}

/// The growth rate of a yaw-rate disturbance in a simulated straight run (1/s): the slope of
/// ln ‖δ‖ over the map periods from `from` to `to`, by least squares.
fn simulated_rate(cfg: &VehicleConfig, periods: usize, from: usize) -> f64 {
    let s = &cfg.maneuvers.stability;
    let d = match &cfg.model {
        Model::Tendon(v) => lateral_deviation(v.as_ref(), &cfg.sim, s, 11, periods),
        Model::Propeller(v) => lateral_deviation(v.as_ref(), &cfg.sim, s, 11, periods),
        Model::Auv(v) => lateral_deviation(v.as_ref(), &cfg.sim, s, 11, periods),
    }
    .unwrap();
    let pts: Vec<(f64, f64)> = d[from..].iter().map(|&(t, n)| (t, n.ln())).collect();
    let n = pts.len() as f64;
    let (mt, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    sxy / sxx
}

#[test]
fn stability_runs_for_every_shipped_vehicle() {
    for name in [
        "tendon",
        "propeller",
        "remus100_fossen",
        "remus100_prestero",
    ] {
        let m = stability(&VehicleConfig::load(name, &[]).unwrap());
        assert!(m.straight_speed_m_s > 0.1, "{name}: {m:?}");
        for v in [
            m.lateral_exponent_per_s,
            m.longitudinal_exponent_per_s,
            m.sway_yaw_exponent_per_s,
            m.sway_yaw_index,
        ] {
            assert!(v.is_finite(), "{name}: {m:?}");
        }
        eprintln!("{name}: {m:?}");
    }
}

#[test]
fn the_slowest_lateral_exponent_is_the_decay_of_a_simulated_yaw_disturbance() {
    // After the faster modes have died out (the first `from` periods), a small yaw-rate
    // disturbance decays (or grows) at the slowest lateral exponent: within 10 %. The
    // REMUS 100 (Fossen's coefficients) is nearly neutral in yaw (a time constant of about
    // ten minutes) and its next mode is slow too: its window is periods of one second from
    // 150 to 400. The tendon vehicle's slowest mode, shared by yaw, roll and surge through the
    // tail beat, oscillates with a period of ≈ 7 s: its window spans 50 beats (about seven of
    // the mode's periods; over 20 beats the fit of ln ‖δ‖ is 9 % off, over 50 1 %).
    for (name, periods, from) in [
        ("tendon", 60, 10),
        ("propeller", 30, 10),
        ("remus100_fossen", 400, 150),
    ] {
        let cfg = VehicleConfig::load(name, &[]).unwrap();
        let m = stability(&cfg);
        let rate = simulated_rate(&cfg, periods, from);
        eprintln!(
            "{name}: exponent {} /s, simulated {rate} /s",
            m.lateral_exponent_per_s
        );
        assert!(
            (rate - m.lateral_exponent_per_s).abs() <= 0.1 * m.lateral_exponent_per_s.abs(),
            "{name}: simulated {rate} /s against the exponent {} /s",
            m.lateral_exponent_per_s
        );
    }
}
