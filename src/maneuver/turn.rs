//! The turning circle (Seed Fig. 9; IMO MSC.137(76); docs/model.md §8.1).

use super::metrics::define_metrics;
use super::phases::{execute_delays_s, mean_by, over_phases, range_by};
use super::signal::{centred_mean, first_crossing, kasa_circle_fit, mean, sample_at};
use super::{approach_drift_deg, heading_change, period_samples, straight_approach, too_short};
use crate::error::SimError;
use crate::math::{Eta, Nu};
use crate::model::vehicle::{Input, Vehicle};
use crate::sim::{simulate, Run, SimSettings, Trajectory};
use serde::{Deserialize, Serialize};

/// Turning-circle settings (`[maneuvers.turn]`): the straight approach at full throttle,
/// then full steer until the end of the run. A run that has not turned 90° plus one full
/// revolution by `duration_s` is extended, up to `max_duration_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TurnSettings {
    /// Straight approach at full throttle before the execute (s).
    pub approach_s: f64,
    /// Whole run, approach included (s).
    pub duration_s: f64,
    /// Longest run the turn may be extended to when the vehicle has not completed 90° plus
    /// one steady revolution by `duration_s` (s); past it the manoeuvre fails with the
    /// heading change reached.
    pub max_duration_s: f64,
    /// Steer after the execute, as a fraction of the vehicle's maximum (–; 1 = the full tail
    /// offset or rudder angle; 0.5 turns a torpedo AUV at half its rudder limit).
    pub steer: f64,
}

impl Default for TurnSettings {
    fn default() -> Self {
        Self {
            approach_s: 30.0,
            duration_s: 90.0,
            max_duration_s: 300.0,
            steer: 1.0,
        }
    }
}

define_metrics! {
/// Turning-circle metrics (IMO MSC.137(76) definitions; docs/model.md §8.1).
pub struct TurnMetrics {
    /// Steady turning radius from the circle fit to the CO track over the last revolution (m).
    pub steady_turn_radius_m: f64,
    /// Steady turning radius Ū/|r̄| over the same revolution (m).
    pub steady_turn_radius_speed_m: f64,
    /// Advance at 90° heading change (m).
    pub advance_m: f64,
    /// Transfer at 90° heading change (m).
    pub transfer_m: f64,
    /// Tactical diameter: transfer at 180° heading change (m).
    pub tactical_diameter_m: f64,
    /// Steady speed in the turn (m/s).
    pub steady_turn_speed_m_s: f64,
    /// Steady yaw rate (°/s).
    pub steady_yaw_rate_deg_s: f64,
    /// Mean drift angle atan2(v, u) in the steady turn (°).
    pub drift_angle_deg: f64,
    /// Largest |change| of the cycle-averaged heading over the second half of the straight
    /// approach (°; the first half holds the start-up offset): a
    /// validity check (a warning above 5°, [`crate::maneuver::validity`]).
    pub approach_heading_drift_deg: f64,
    /// Run length actually simulated, approach included (s): more than
    /// `maneuvers.turn.duration_s` when the run was extended to complete 90° plus one
    /// revolution.
    pub duration_used_s: f64,
}
}

/// Turning circle at maximum steer after a straight approach (Seed Fig. 9; IMO MSC.137(76)),
/// each metric the mean over `phases` execute phases of the tail beat (module docs).
///
/// # Errors
/// A diverging simulation, or a run that does not turn 90° + one full revolution.
pub fn turning_circle<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &TurnSettings,
    phases: usize,
) -> Result<(TurnMetrics, Trajectory), SimError> {
    let delays = execute_delays_s(v, phases);
    // The straight approach up to the first execute is common to every phase: simulated
    // once, each phase branches from it (the same trajectories to the bit).
    let prefix = if delays.len() > 1 {
        Some(straight_approach(
            v,
            sim,
            "maneuvers.turn.approach_s",
            s.approach_s,
        )?)
    } else {
        None
    };
    let (runs, traj) = over_phases(&delays, |d| {
        turning_circle_from(
            v,
            sim,
            &TurnSettings {
                approach_s: s.approach_s + d,
                duration_s: s.duration_s + d,
                max_duration_s: s.max_duration_s + d,
                ..*s
            },
            prefix.as_ref(),
        )
    })?;
    Ok((
        TurnMetrics {
            steady_turn_radius_m: mean_by(&runs, |m| m.steady_turn_radius_m),
            steady_turn_radius_speed_m: mean_by(&runs, |m| m.steady_turn_radius_speed_m),
            advance_m: mean_by(&runs, |m| m.advance_m),
            transfer_m: mean_by(&runs, |m| m.transfer_m),
            tactical_diameter_m: mean_by(&runs, |m| m.tactical_diameter_m),
            steady_turn_speed_m_s: mean_by(&runs, |m| m.steady_turn_speed_m_s),
            steady_yaw_rate_deg_s: mean_by(&runs, |m| m.steady_yaw_rate_deg_s),
            drift_angle_deg: mean_by(&runs, |m| m.drift_angle_deg),
            approach_heading_drift_deg: range_by(&runs, |m| m.approach_heading_drift_deg).1,
            duration_used_s: mean_by(&runs, |m| m.duration_used_s),
        },
        traj,
    ))
}

/// One turning circle with its execute at `s.approach_s`.
///
/// # Errors
/// As [`turning_circle`].
pub fn turning_circle_once<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &TurnSettings,
) -> Result<(TurnMetrics, Trajectory), SimError> {
    turning_circle_from(v, sim, s, None)
}

/// [`turning_circle_once`], branching from `prefix` (a straight approach no longer than
/// `s.approach_s`) when there is one.
fn turning_circle_from<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &TurnSettings,
    prefix: Option<&Run<'_, V>>,
) -> Result<(TurnMetrics, Trajectory), SimError> {
    let approach = s.approach_s;
    let w = period_samples(v, sim);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let needed = 2.0 * std::f64::consts::PI + half_pi;
    let mut duration = s.duration_s;
    let (traj, i_exec, dpsi, sign) = loop {
        let mut control = |t: f64, _: &Eta, _: &Nu| Input {
            throttle: 1.0,
            steer: if t < approach { 0.0 } else { s.steer },
            servo_rad: None,
            switch: None,
        };
        let traj = match prefix {
            Some(p) => p.branch(duration, &mut control)?,
            None => simulate(v, sim, duration, control)?,
        };
        let i_exec = traj.t_s.partition_point(|&x| x < approach);
        let dpsi = heading_change(&traj, w, i_exec);
        let last = dpsi.last().copied().unwrap_or(0.0);
        let sign = if last >= 0.0 { 1.0 } else { -1.0 };
        let total = sign * last;
        if total >= needed {
            break (traj, i_exec, dpsi, sign);
        }
        if duration >= s.max_duration_s {
            return Err(too_short(
                "maneuvers.turn.max_duration_s",
                s.max_duration_s,
                &format!(
                    "the vehicle turned only {:.0}° in the {:.0} s after the execute; the steady radius needs 90° + one revolution",
                    total.to_degrees(),
                    duration - approach
                ),
            ));
        }
        duration = extended_duration(duration, approach, total, needed, s.max_duration_s);
    };
    let t = &traj.t_s;
    let x: Vec<f64> = traj.eta.iter().map(|e| e[0]).collect();
    let y: Vec<f64> = traj.eta.iter().map(|e| e[1]).collect();
    let psi0 = sample_at(
        t,
        &centred_mean(&traj.eta.iter().map(|e| e[5]).collect::<Vec<_>>(), w),
        approach,
    );
    let (x0, y0) = (x[i_exec], y[i_exec]);
    let along = |tq: f64| {
        (sample_at(t, &x, tq) - x0) * psi0.cos() + (sample_at(t, &y, tq) - y0) * psi0.sin()
    };
    let across = |tq: f64| {
        -(sample_at(t, &x, tq) - x0) * psi0.sin() + (sample_at(t, &y, tq) - y0) * psi0.cos()
    };
    let sdpsi: Vec<f64> = dpsi.iter().map(|d| sign * d).collect();
    let total = sdpsi.last().copied().unwrap_or(0.0);
    let t90 = first_crossing(t, &sdpsi, half_pi, i_exec, true).unwrap_or(f64::NAN);
    let t180 = first_crossing(t, &sdpsi, 2.0 * half_pi, i_exec, true).unwrap_or(f64::NAN);
    // The last full revolution of (cycle-averaged) heading, trimmed to whole beat periods.
    let t_rev = first_crossing(t, &sdpsi, total - 2.0 * std::f64::consts::PI, i_exec, true)
        .unwrap_or(t[i_exec]);
    let n = t.len();
    let mut i_rev = t.partition_point(|&a| a < t_rev);
    if w > 1 {
        i_rev = n - 1 - ((n - 1 - i_rev) / w) * w;
    }
    let speed: Vec<f64> = (i_rev..n - 1).map(|i| traj.speed_m_s(i)).collect();
    let r: Vec<f64> = traj.nu[i_rev..n - 1].iter().map(|nu| nu[5]).collect();
    let drift: Vec<f64> = traj.nu[i_rev..n - 1]
        .iter()
        .map(|nu| nu[1].atan2(nu[0]))
        .collect();
    let (u_bar, r_bar) = (mean(&speed), mean(&r));
    let fit = kasa_circle_fit(&x[i_rev..], &y[i_rev..]).map_or(f64::NAN, |c| c.2);
    Ok((
        TurnMetrics {
            steady_turn_radius_m: fit,
            steady_turn_radius_speed_m: u_bar / r_bar.abs(),
            advance_m: along(t90),
            transfer_m: sign * across(t90),
            tactical_diameter_m: sign * across(t180),
            steady_turn_speed_m_s: u_bar,
            steady_yaw_rate_deg_s: r_bar.to_degrees(),
            drift_angle_deg: mean(&drift).to_degrees(),
            approach_heading_drift_deg: approach_drift_deg(&traj, w, i_exec),
            duration_used_s: duration,
        },
        traj,
    ))
}

/// The next run length of a turn that turned only `total` (rad) of the `needed` heading change
/// in `duration_s` (s): the time the mean turn rate since the execute needs, with a 20 %
/// margin, at least 1.5 × the current run after the approach, at most `max_s`.
fn extended_duration(duration_s: f64, approach_s: f64, total: f64, needed: f64, max_s: f64) -> f64 {
    let turning = duration_s - approach_s;
    let factor = if total > 0.0 {
        (1.2 * needed / total).max(1.5)
    } else {
        f64::INFINITY
    };
    (approach_s + factor * turning).min(max_s)
}
