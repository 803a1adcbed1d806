//! `robosalmon bench`: the real-time factor (simulated seconds per wall second) of each
//! manoeuvre of each default vehicle, on the calling thread (one core).

use std::time::Instant;

use crate::config::VehicleConfig;
use crate::error::LoadError;
use crate::maneuver::Maneuver;

/// One benchmark row.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// Vehicle name.
    pub vehicle: String,
    /// Manoeuvre.
    pub maneuver: Maneuver,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Median wall time (s).
    pub wall_s: f64,
}

/// Times every manoeuvre of both default vehicles `repeat` times.
///
/// # Errors
/// If a default vehicle file cannot be loaded or a simulation fails.
pub fn measure(repeat: usize) -> Result<Vec<BenchRow>, LoadError> {
    let mut rows = Vec::new();
    for name in ["tendon", "propeller"] {
        let cfg = VehicleConfig::load(name, &[])?;
        for m in Maneuver::ALL {
            let mut times = Vec::with_capacity(repeat.max(1));
            let mut simulated = 0.0;
            for _ in 0..repeat.max(1) {
                let t0 = Instant::now();
                let r = cfg.run(m);
                times.push(t0.elapsed().as_secs_f64());
                if let Ok((_, traj)) = r {
                    simulated = traj.t_s.last().copied().unwrap_or(0.0);
                }
            }
            times.sort_by(f64::total_cmp);
            rows.push(BenchRow {
                vehicle: name.to_string(),
                maneuver: m,
                simulated_s: simulated,
                wall_s: times[times.len() / 2],
            });
        }
    }
    Ok(rows)
}

/// Runs [`measure`] and formats the table.
///
/// # Errors
/// As [`measure`].
pub fn run(repeat: usize) -> Result<String, LoadError> {
    let rows = measure(repeat)?;
    let mut s = format!(
        "{:<10} {:<8} {:>12} {:>12} {:>16}\n",
        "vehicle", "maneuver", "simulated_s", "wall_ms", "real_time_factor"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<10} {:<8} {:>12.1} {:>12.3} {:>16.0}\n",
            r.vehicle,
            r.maneuver.name(),
            r.simulated_s,
            1e3 * r.wall_s,
            r.simulated_s / r.wall_s
        ));
    }
    Ok(s)
}
