//! The 20/20 zig-zag (Seed Fig. 10; IMO MSC.137(76); MSS `zigzag.m`; docs/model.md §8.2).

use super::metrics::define_metrics;
use super::phases::{execute_delays_s, mean_by, over_phases, range_by};
use super::{approach_drift_deg, heading_change, period_samples, straight_approach, too_short};
use crate::error::SimError;
use crate::math::{Eta, Nu};
use crate::model::vehicle::{Input, Vehicle};
use crate::sim::{simulate, Run, SimSettings, Trajectory};
use serde::{Deserialize, Serialize};

/// Zig-zag settings (`[maneuvers.zigzag]`): the straight approach, the heading change that
/// reverses the steer, and the run length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZigzagSettings {
    /// Straight approach at full throttle before the first execute (s).
    pub approach_s: f64,
    /// Heading change that reverses the steer (degrees; 20 for the 20/20 test, whose steer is
    /// the vehicle's maximum).
    pub heading_deg: f64,
    /// Whole run, approach included (s).
    pub duration_s: f64,
    /// Steer of each leg, as a fraction of the vehicle's maximum (–; 1 = the full tail offset
    /// or rudder angle, as the 20/20 test of the Seed; 2/3 of a 15° rudder is a 10° zig-zag).
    pub steer: f64,
}

impl Default for ZigzagSettings {
    fn default() -> Self {
        Self {
            approach_s: 30.0,
            heading_deg: 20.0,
            duration_s: 70.0,
            steer: 1.0,
        }
    }
}

define_metrics! {
/// Zig-zag metrics (IMO MSC.137(76); docs/model.md §8.2), each the mean over the execute
/// phases, with the overshoots' range over the phases.
pub struct ZigzagMetrics {
    /// First overshoot angle (°).
    pub first_overshoot_deg: f64,
    /// First overshoot, 100 × angle / switch heading (%).
    pub first_overshoot_pct: f64,
    /// Second overshoot angle (°): how far the cycle-averaged heading passes −ψ_s after the
    /// third execute. It can be slightly negative: the on-board trigger (a causal one-beat
    /// mean advanced by r̄ T/2, exact in a steady turn) fires a little early while the yaw
    /// rate is still changing, and a vehicle that checks its yaw quickly then turns back
    /// before the centred average reaches −ψ_s. A negative value is an overshoot smaller
    /// than that trigger error, i.e. about zero.
    pub second_overshoot_deg: f64,
    /// Second overshoot, 100 × angle / switch heading (%; can be slightly negative, see
    /// `second_overshoot_deg`).
    pub second_overshoot_pct: f64,
    /// Smallest first overshoot over the execute phases (°).
    pub first_overshoot_deg_min: f64,
    /// Largest first overshoot over the execute phases (°).
    pub first_overshoot_deg_max: f64,
    /// Smallest first overshoot over the execute phases (%).
    pub first_overshoot_pct_min: f64,
    /// Largest first overshoot over the execute phases (%).
    pub first_overshoot_pct_max: f64,
    /// Smallest second overshoot over the execute phases (°).
    pub second_overshoot_deg_min: f64,
    /// Largest second overshoot over the execute phases (°).
    pub second_overshoot_deg_max: f64,
    /// First execute to the first switch heading (s).
    pub initial_turning_time_s: f64,
    /// Second execute to the first heading peak (s).
    pub time_to_check_yaw_s: f64,
    /// First to third execute (s).
    pub period_s: f64,
    /// Largest |change| of the cycle-averaged heading over the second half of the straight
    /// approach (the first half holds the start-up offset), the worst over the execute
    /// phases (°): a validity check (a warning above 2°,
    /// [`crate::maneuver::validity`]).
    pub approach_heading_drift_deg: f64,
}
}

/// 20/20 zig-zag (Seed Fig. 10; IMO MSC.137(76); MSS `zigzag.m`): full steer to starboard;
/// when the causal cycle-averaged heading change reaches +ψ_s the steer reverses, at −ψ_s it
/// reverses again. Each metric is the mean over `phases` execute phases of the tail beat, the
/// overshoots with their range (module docs).
///
/// # Errors
/// A diverging simulation, or a run too short for three executes.
pub fn zigzag<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &ZigzagSettings,
    phases: usize,
) -> Result<(ZigzagMetrics, Trajectory), SimError> {
    let delays = execute_delays_s(v, phases);
    // The straight approach up to the first execute is common to every phase: simulated
    // once, each phase branches from it (the same trajectories to the bit).
    let prefix = if delays.len() > 1 {
        Some(straight_approach(
            v,
            sim,
            "maneuvers.zigzag.approach_s",
            s.approach_s,
        )?)
    } else {
        None
    };
    let (runs, traj) = over_phases(&delays, |d| {
        zigzag_from(
            v,
            sim,
            &ZigzagSettings {
                approach_s: s.approach_s + d,
                duration_s: s.duration_s + d,
                ..*s
            },
            prefix.as_ref(),
        )
    })?;
    let (first_min, first_max) = range_by(&runs, |m| m.first_overshoot_deg);
    let (second_min, second_max) = range_by(&runs, |m| m.second_overshoot_deg);
    let pct = 100.0 / s.heading_deg;
    let first = mean_by(&runs, |m| m.first_overshoot_deg);
    let second = mean_by(&runs, |m| m.second_overshoot_deg);
    Ok((
        ZigzagMetrics {
            first_overshoot_deg: first,
            first_overshoot_pct: pct * first,
            second_overshoot_deg: second,
            second_overshoot_pct: pct * second,
            first_overshoot_deg_min: first_min,
            first_overshoot_deg_max: first_max,
            first_overshoot_pct_min: pct * first_min,
            first_overshoot_pct_max: pct * first_max,
            second_overshoot_deg_min: second_min,
            second_overshoot_deg_max: second_max,
            initial_turning_time_s: mean_by(&runs, |m| m.initial_turning_time_s),
            time_to_check_yaw_s: mean_by(&runs, |m| m.time_to_check_yaw_s),
            period_s: mean_by(&runs, |m| m.period_s),
            approach_heading_drift_deg: range_by(&runs, |m| m.approach_heading_drift_deg).1,
        },
        traj,
    ))
}

/// One zig-zag with its first execute at `s.approach_s` (every `_min`/`_max` equals its mean).
///
/// # Errors
/// As [`zigzag`].
pub fn zigzag_once<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &ZigzagSettings,
) -> Result<(ZigzagMetrics, Trajectory), SimError> {
    zigzag_from(v, sim, s, None)
}

/// [`zigzag_once`], branching from `prefix` (a straight approach no longer than
/// `s.approach_s`) when there is one.
fn zigzag_from<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &ZigzagSettings,
    prefix: Option<&Run<'_, V>>,
) -> Result<(ZigzagMetrics, Trajectory), SimError> {
    let approach = s.approach_s;
    let psi_s = s.heading_deg.to_radians();
    let w = period_samples(v, sim);
    // Causal moving averages of ψ and r over the last beat period (ring buffers, allocated
    // once), as an on-board controller would compute them. The mean over the last period lags
    // the cycle-averaged heading by half a period, so the trigger advances it by r̄ (T − h)/2
    // (exact in a steady turn). Without this the 1 Hz beat alone would add r T/2 (≈ 10° at
    // 20 °/s) to the overshoot, a property of the filter rather than of the vehicle.
    let mut ring = vec![0.0; w];
    let mut ring_r = vec![0.0; w];
    let (mut filled, mut head, mut sum, mut sum_r) = (0usize, 0usize, 0.0f64, 0.0f64);
    let half_period = 0.5 * (w as f64 - 1.0) * sim.dt_vehicle_s;
    let mut psi_ref: Option<f64> = None;
    let mut steer = s.steer;
    let mut executes: Vec<f64> = Vec::with_capacity(16);
    let h = sim.dt_vehicle_s;
    let mut control = |t: f64, eta: &Eta, nu: &Nu| {
        sum += eta[5] - ring[head];
        sum_r += nu[5] - ring_r[head];
        ring[head] = eta[5];
        ring_r[head] = nu[5];
        head = (head + 1) % w;
        filled = (filled + 1).min(w);
        let r_bar = sum_r / filled as f64;
        let psi_f = sum / filled as f64 + r_bar * half_period;
        if t < approach {
            return Input {
                throttle: 1.0,
                steer: 0.0,
                servo_rad: None,
                switch: None,
            };
        }
        let p0 = *psi_ref.get_or_insert_with(|| {
            executes.push(t);
            psi_f
        });
        // The execute falls between vehicle steps: extrapolate the estimate with r̄ and hand
        // the fast loop the switch time, so the trigger is not quantised to the vehicle step.
        let d = psi_f - p0;
        let target = if steer > 0.0 { psi_s } else { -psi_s };
        let crosses = (steer > 0.0 && d + r_bar.max(0.0) * h >= psi_s)
            || (steer < 0.0 && d + r_bar.min(0.0) * h <= -psi_s);
        if crosses {
            let dt = if r_bar.abs() > 1e-12 {
                ((target - d) / r_bar).clamp(0.0, h)
            } else {
                0.0
            };
            let before = steer;
            steer = -steer;
            executes.push(t + dt);
            return Input {
                throttle: 1.0,
                steer: before,
                servo_rad: None,
                switch: Some((t + dt, steer)),
            };
        }
        Input {
            throttle: 1.0,
            steer,
            servo_rad: None,
            switch: None,
        }
    };
    let traj = match prefix {
        Some(p) => p.branch(s.duration_s, &mut control)?,
        None => simulate(v, sim, s.duration_s, control)?,
    };
    if executes.len() < 3 {
        return Err(too_short(
            "maneuvers.zigzag.duration_s",
            s.duration_s,
            &format!(
                "only {} executes happened; the metrics need three",
                executes.len()
            ),
        ));
    }
    let t = &traj.t_s;
    let i_exec = t.partition_point(|&x| x < executes[0]);
    let dpsi = heading_change(&traj, w, i_exec);
    let idx = |tq: f64| t.partition_point(|&x| x < tq);
    let (i2, i3) = (idx(executes[1]), idx(executes[2]));
    let i4 = executes.get(3).map_or(t.len(), |&e| idx(e));
    let (k_peak, peak) =
        (i2..i3)
            .map(|i| (i, dpsi[i]))
            .fold((i2, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    // Peak time and value refined by the parabola through the peak sample and its neighbours,
    // so that neither is quantised to the vehicle step.
    let (t_peak, peak) = if k_peak > 0 && k_peak + 1 < dpsi.len() {
        let (ym, y0, yp) = (dpsi[k_peak - 1], dpsi[k_peak], dpsi[k_peak + 1]);
        let den = ym - 2.0 * y0 + yp;
        let d = if den < 0.0 {
            (0.5 * (ym - yp) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let dt = t[k_peak + 1] - t[k_peak];
        (t[k_peak] + d * dt, y0 - 0.25 * (ym - yp) * d)
    } else {
        (t[k_peak], peak)
    };
    let trough = dpsi[i3..i4].iter().copied().fold(f64::MAX, f64::min);
    let first = (peak - psi_s).to_degrees();
    let second = (-trough - psi_s).to_degrees();
    let hs = s.heading_deg;
    Ok((
        ZigzagMetrics {
            first_overshoot_deg: first,
            first_overshoot_pct: 100.0 * first / hs,
            second_overshoot_deg: second,
            second_overshoot_pct: 100.0 * second / hs,
            first_overshoot_deg_min: first,
            first_overshoot_deg_max: first,
            first_overshoot_pct_min: 100.0 * first / hs,
            first_overshoot_pct_max: 100.0 * first / hs,
            second_overshoot_deg_min: second,
            second_overshoot_deg_max: second,
            initial_turning_time_s: executes[1] - executes[0],
            time_to_check_yaw_s: t_peak - executes[1],
            period_s: executes[2] - executes[0],
            approach_heading_drift_deg: approach_drift_deg(&traj, w, i_exec),
        },
        traj,
    ))
}
