//! Standard manoeuvres and their metrics (Seed §4; docs/model.md §8): the servo step response,
//! the forward run at maximum input, the turning circle and the 20/20 zig-zag. Each is a
//! function of any [`Vehicle`] returning a typed result and the recorded trajectory.
//!
//! Metrics that the tail beat would make jitter (heading, surge speed) are read from the
//! cycle-averaged signal: a centred moving average over exactly one beat period for
//! post-processing, a causal one for the zig-zag trigger (docs/model.md §8.2).
//!
//! Metrics whose trigger falls at an arbitrary point of a tail beat (the turn's onset, the
//! zig-zag's executes) are phase-averaged: the manoeuvre is run with its execute at
//! `execute_phases` instants spread evenly over one beat period (the approach lengthened by
//! k T/N, k = 0 … N − 1), and each metric is the mean over the runs; the zig-zag overshoots
//! also give their minimum and maximum (`first_overshoot_deg_min`, `…_max`). A propulsor
//! without a beat (the propeller) runs once. The trajectory returned is that of phase 0.

mod phases;
pub mod signal;
mod turn;
mod zigzag;

pub use phases::execute_delays_s;
pub use turn::{turning_circle, turning_circle_once};
pub use zigzag::{zigzag, zigzag_once};

use serde::{Deserialize, Serialize};

use crate::error::{positive, ParamError, SimError};
use crate::math::G_M_S2;
use crate::model::vehicle::{Input, Vehicle};
use crate::sim::{simulate, SimSettings, Trajectory};
use signal::{centred_mean, first_crossing, mean};

/// Servo step test settings (Seed Fig. 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StepSettings {
    /// Step size (degrees): the sequence is 0 → +A → −A → 0.
    pub amplitude_deg: f64,
    /// Hold time of each level (s).
    pub hold_s: f64,
}

impl Default for StepSettings {
    fn default() -> Self {
        Self {
            amplitude_deg: 30.0,
            hold_s: 1.0,
        }
    }
}

/// Forward run settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurgeSettings {
    /// Run length from rest (s).
    pub duration_s: f64,
    /// Final window over which the steady speed and power are averaged (s; trimmed to whole
    /// beat periods).
    pub window_s: f64,
}

impl Default for SurgeSettings {
    fn default() -> Self {
        Self {
            duration_s: 60.0,
            window_s: 10.0,
        }
    }
}

/// Turning-circle settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TurnSettings {
    /// Straight approach at full throttle before the execute (s).
    pub approach_s: f64,
    /// Whole run, approach included (s).
    pub duration_s: f64,
}

impl Default for TurnSettings {
    fn default() -> Self {
        Self {
            approach_s: 30.0,
            duration_s: 90.0,
        }
    }
}

/// Zig-zag settings.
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
}

impl Default for ZigzagSettings {
    fn default() -> Self {
        Self {
            approach_s: 30.0,
            heading_deg: 20.0,
            duration_s: 70.0,
        }
    }
}

/// All manoeuvre settings (the `[maneuvers]` table of a vehicle file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ManeuverSettings {
    /// Execute instants per tail-beat period over which the turn and zig-zag metrics are
    /// averaged (1 = a single run, not phase-robust).
    pub execute_phases: usize,
    /// Servo step.
    pub step: StepSettings,
    /// Forward run.
    pub surge: SurgeSettings,
    /// Turning circle.
    pub turn: TurnSettings,
    /// Zig-zag.
    pub zigzag: ZigzagSettings,
}

impl Default for ManeuverSettings {
    fn default() -> Self {
        Self {
            execute_phases: 8,
            step: StepSettings::default(),
            surge: SurgeSettings::default(),
            turn: TurnSettings::default(),
            zigzag: ZigzagSettings::default(),
        }
    }
}

impl ManeuverSettings {
    /// Checks the settings: every duration positive and at most one simulated day, each
    /// approach shorter than its run, amplitudes and headings within a half turn.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::error::check(
            (1..=64).contains(&self.execute_phases),
            "maneuvers.execute_phases",
            self.execute_phases as f64,
            "must be between 1 and 64",
        )?;
        let day = crate::error::limits::MAX_DURATION_S;
        let duration = |key: &str, v: f64| -> Result<(), ParamError> {
            positive(key, v)?;
            crate::error::check(
                v <= day,
                key,
                v,
                &format!("must be at most {day} s (a run is limited to one simulated day)"),
            )
        };
        positive("maneuvers.step.amplitude_deg", self.step.amplitude_deg)?;
        crate::error::in_range(
            "maneuvers.step.amplitude_deg",
            self.step.amplitude_deg,
            0.0,
            180.0,
        )?;
        duration("maneuvers.step.hold_s", self.step.hold_s)?;
        duration("maneuvers.surge.duration_s", self.surge.duration_s)?;
        positive("maneuvers.surge.window_s", self.surge.window_s)?;
        crate::error::check(
            self.surge.window_s < self.surge.duration_s,
            "maneuvers.surge.window_s",
            self.surge.window_s,
            "must be shorter than maneuvers.surge.duration_s",
        )?;
        duration("maneuvers.turn.approach_s", self.turn.approach_s)?;
        duration("maneuvers.turn.duration_s", self.turn.duration_s)?;
        crate::error::check(
            self.turn.approach_s < self.turn.duration_s,
            "maneuvers.turn.approach_s",
            self.turn.approach_s,
            &format!(
                "must be shorter than maneuvers.turn.duration_s = {}",
                self.turn.duration_s
            ),
        )?;
        duration("maneuvers.zigzag.approach_s", self.zigzag.approach_s)?;
        positive("maneuvers.zigzag.heading_deg", self.zigzag.heading_deg)?;
        crate::error::in_range(
            "maneuvers.zigzag.heading_deg",
            self.zigzag.heading_deg,
            0.0,
            180.0,
        )?;
        duration("maneuvers.zigzag.duration_s", self.zigzag.duration_s)?;
        crate::error::check(
            self.zigzag.approach_s < self.zigzag.duration_s,
            "maneuvers.zigzag.approach_s",
            self.zigzag.approach_s,
            &format!(
                "must be shorter than maneuvers.zigzag.duration_s = {}",
                self.zigzag.duration_s
            ),
        )
    }

    /// Checks, before anything runs, that each manoeuvre at these step sizes stays within the
    /// resource limits (stored rows, fast sub-steps) and that every phase spans at least one
    /// vehicle step (the servo step's holds: two fast steps).
    ///
    /// # Errors
    /// A [`ParamError`] naming the duration key, its value and the limit.
    pub fn check_work(&self, sim: &SimSettings) -> Result<(), ParamError> {
        self.validate()?;
        let fine = SimSettings {
            dt_vehicle_s: sim.dt_fast_s,
            ..*sim
        };
        crate::error::check(
            self.step.hold_s >= 2.0 * sim.dt_fast_s,
            "maneuvers.step.hold_s",
            self.step.hold_s,
            &format!(
                "must span at least two fast steps (2 × sim.dt_fast_s = {} s)",
                2.0 * sim.dt_fast_s
            ),
        )?;
        fine.check_run(
            "maneuvers.step.hold_s",
            STEP_LEAD_S + 3.0 * self.step.hold_s,
        )?;
        sim.check_run("maneuvers.surge.duration_s", self.surge.duration_s)?;
        sim.check_run("maneuvers.turn.duration_s", self.turn.duration_s)?;
        sim.check_run("maneuvers.zigzag.duration_s", self.zigzag.duration_s)?;
        for (key, approach, duration) in [
            (
                "maneuvers.turn.approach_s",
                self.turn.approach_s,
                self.turn.duration_s,
            ),
            (
                "maneuvers.zigzag.approach_s",
                self.zigzag.approach_s,
                self.zigzag.duration_s,
            ),
        ] {
            crate::error::check(
                approach + sim.dt_vehicle_s <= duration,
                key,
                approach,
                &format!(
                    "must end at least one vehicle step (sim.dt_vehicle_s = {} s) before the run's end at {duration} s",
                    sim.dt_vehicle_s
                ),
            )?;
        }
        Ok(())
    }
}

/// Time before the first step of the servo step test (s).
const STEP_LEAD_S: f64 = 0.1;

/// The four manoeuvres.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum Maneuver {
    /// Servo step response (±A degrees).
    Step,
    /// Forward run at maximum input.
    Surge,
    /// Turning circle at maximum steer.
    Turn,
    /// 20/20 zig-zag.
    Zigzag,
}

impl Maneuver {
    /// All manoeuvres, in the Seed's order.
    pub const ALL: [Maneuver; 4] = [
        Maneuver::Step,
        Maneuver::Surge,
        Maneuver::Turn,
        Maneuver::Zigzag,
    ];

    /// Names (with units) of the metrics this manoeuvre reports, in the order of
    /// [`Metrics::list`].
    #[must_use]
    pub fn metric_names(self) -> &'static [&'static str] {
        match self {
            Maneuver::Step => &[
                "rise_time_s",
                "overshoot_pct",
                "settling_time_s",
                "peak_speed_deg_s",
                "itae_s2",
                "peak_current_a",
            ],
            Maneuver::Surge => &[
                "max_surge_speed_m_s",
                "steady_surge_speed_m_s",
                "time_to_90pct_s",
                "mean_power_w",
                "cost_of_transport",
                "steady_drift",
                "peak_current_a",
                "steady_current_a",
                "servo_amplitude_deg",
            ],
            Maneuver::Turn => &[
                "steady_turn_radius_m",
                "steady_turn_radius_speed_m",
                "advance_m",
                "transfer_m",
                "tactical_diameter_m",
                "steady_turn_speed_m_s",
                "steady_yaw_rate_deg_s",
                "drift_angle_deg",
            ],
            Maneuver::Zigzag => &[
                "first_overshoot_deg",
                "first_overshoot_pct",
                "second_overshoot_deg",
                "second_overshoot_pct",
                "first_overshoot_deg_min",
                "first_overshoot_deg_max",
                "first_overshoot_pct_min",
                "first_overshoot_pct_max",
                "second_overshoot_deg_min",
                "second_overshoot_deg_max",
                "initial_turning_time_s",
                "time_to_check_yaw_s",
                "period_s",
            ],
        }
    }

    /// Short name used in file names and metric keys (`turn.steady_turn_radius_m`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Maneuver::Step => "step",
            Maneuver::Surge => "surge",
            Maneuver::Turn => "turn",
            Maneuver::Zigzag => "zigzag",
        }
    }
}

/// Metrics of any manoeuvre as (name with unit, value) pairs, in a fixed order.
pub type MetricList = Vec<(&'static str, f64)>;

/// Servo step-response metrics (on the 0 → +A step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetrics {
    /// 10–90 % rise time (s).
    pub rise_time_s: f64,
    /// Overshoot beyond the step, in % of the step.
    pub overshoot_pct: f64,
    /// Time to stay within ±2 % of the step (s).
    pub settling_time_s: f64,
    /// Peak output speed during the run (°/s).
    pub peak_speed_deg_s: f64,
    /// Integral of time-weighted absolute error over the first hold, ∫ (t − t₀) |e| / A dt
    /// with the error normalised by the step (s²): the classic ITAE tuning criterion.
    pub itae_s2: f64,
    /// Largest servo-motor current, sampled at the fast step (A).
    pub peak_current_a: f64,
}

impl StepMetrics {
    /// Named values.
    #[must_use]
    pub fn list(&self) -> MetricList {
        vec![
            ("rise_time_s", self.rise_time_s),
            ("overshoot_pct", self.overshoot_pct),
            ("settling_time_s", self.settling_time_s),
            ("peak_speed_deg_s", self.peak_speed_deg_s),
            ("itae_s2", self.itae_s2),
            ("peak_current_a", self.peak_current_a),
        ]
    }
}

/// Forward-run metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurgeMetrics {
    /// Largest instantaneous surge speed (m/s).
    pub max_surge_speed_m_s: f64,
    /// Cycle-averaged surge speed over the final window (m/s).
    pub steady_surge_speed_m_s: f64,
    /// Time for the cycle-averaged speed to reach 90 % of the steady speed (s).
    pub time_to_90pct_s: f64,
    /// Mean electrical power over the final window (W).
    pub mean_power_w: f64,
    /// Cost of transport P / (m g U) (–).
    pub cost_of_transport: f64,
    /// Relative change of the cycle-averaged speed between the last two windows (–): a check
    /// that the run was long enough.
    pub steady_drift: f64,
    /// Largest main-motor current, sampled at the vehicle step (A): the start-up transient.
    /// A transient shorter than the step is missed, so it is not step-converged (it changes by
    /// tens of % when the step is halved); compare `steady_current_a` with motor ratings.
    pub peak_current_a: f64,
    /// Mean |current| of the main motor over the final window (A): compare with a motor's
    /// continuous rating.
    pub steady_current_a: f64,
    /// Largest |servo angle| over the final window (°): the tail-beat amplitude the servo
    /// actually reaches (≈ 0 for the propeller vehicle's rudder servo).
    pub servo_amplitude_deg: f64,
}

impl SurgeMetrics {
    /// Named values.
    #[must_use]
    pub fn list(&self) -> MetricList {
        vec![
            ("max_surge_speed_m_s", self.max_surge_speed_m_s),
            ("steady_surge_speed_m_s", self.steady_surge_speed_m_s),
            ("time_to_90pct_s", self.time_to_90pct_s),
            ("mean_power_w", self.mean_power_w),
            ("cost_of_transport", self.cost_of_transport),
            ("steady_drift", self.steady_drift),
            ("peak_current_a", self.peak_current_a),
            ("steady_current_a", self.steady_current_a),
            ("servo_amplitude_deg", self.servo_amplitude_deg),
        ]
    }
}

/// Turning-circle metrics (IMO MSC.137(76) definitions; docs/model.md §8.1).
#[derive(Debug, Clone, Copy, PartialEq)]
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
}

impl TurnMetrics {
    /// Named values.
    #[must_use]
    pub fn list(&self) -> MetricList {
        vec![
            ("steady_turn_radius_m", self.steady_turn_radius_m),
            (
                "steady_turn_radius_speed_m",
                self.steady_turn_radius_speed_m,
            ),
            ("advance_m", self.advance_m),
            ("transfer_m", self.transfer_m),
            ("tactical_diameter_m", self.tactical_diameter_m),
            ("steady_turn_speed_m_s", self.steady_turn_speed_m_s),
            ("steady_yaw_rate_deg_s", self.steady_yaw_rate_deg_s),
            ("drift_angle_deg", self.drift_angle_deg),
        ]
    }
}

/// Zig-zag metrics (IMO MSC.137(76); docs/model.md §8.2), each the mean over the execute
/// phases, with the overshoots' range over the phases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZigzagMetrics {
    /// First overshoot angle (°).
    pub first_overshoot_deg: f64,
    /// First overshoot, 100 × angle / switch heading (%).
    pub first_overshoot_pct: f64,
    /// Second overshoot angle (°).
    pub second_overshoot_deg: f64,
    /// Second overshoot (%).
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
}

impl ZigzagMetrics {
    /// Named values.
    #[must_use]
    pub fn list(&self) -> MetricList {
        vec![
            ("first_overshoot_deg", self.first_overshoot_deg),
            ("first_overshoot_pct", self.first_overshoot_pct),
            ("second_overshoot_deg", self.second_overshoot_deg),
            ("second_overshoot_pct", self.second_overshoot_pct),
            ("first_overshoot_deg_min", self.first_overshoot_deg_min),
            ("first_overshoot_deg_max", self.first_overshoot_deg_max),
            ("first_overshoot_pct_min", self.first_overshoot_pct_min),
            ("first_overshoot_pct_max", self.first_overshoot_pct_max),
            ("second_overshoot_deg_min", self.second_overshoot_deg_min),
            ("second_overshoot_deg_max", self.second_overshoot_deg_max),
            ("initial_turning_time_s", self.initial_turning_time_s),
            ("time_to_check_yaw_s", self.time_to_check_yaw_s),
            ("period_s", self.period_s),
        ]
    }
}

/// Metrics of one manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Metrics {
    /// Servo step.
    Step(StepMetrics),
    /// Forward run.
    Surge(SurgeMetrics),
    /// Turning circle.
    Turn(TurnMetrics),
    /// Zig-zag.
    Zigzag(ZigzagMetrics),
}

impl Metrics {
    /// Named values.
    #[must_use]
    pub fn list(&self) -> MetricList {
        match self {
            Metrics::Step(m) => m.list(),
            Metrics::Surge(m) => m.list(),
            Metrics::Turn(m) => m.list(),
            Metrics::Zigzag(m) => m.list(),
        }
    }
}

/// Largest |current| in a record (A).
fn peak_current(traj: &Trajectory) -> f64 {
    traj.channels
        .iter()
        .map(|c| c.current_a.abs())
        .fold(0.0, f64::max)
}

/// Error for a run too short to measure what it should.
pub(crate) fn too_short(key: &'static str, value: f64, what: &str) -> SimError {
    SimError::Param(ParamError::new(key, value, what))
}

/// Samples per oscillation period at the vehicle step (1 for a non-oscillating propulsor).
pub(crate) fn period_samples<V: Vehicle>(v: &V, settings: &SimSettings) -> usize {
    v.oscillation_period_s(1.0)
        .map_or(1, |p| (p / settings.dt_vehicle_s).round().max(1.0) as usize)
}

/// Runs one manoeuvre.
///
/// # Errors
/// A diverging simulation, or a run too short for its metric.
pub fn run<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    m: &ManeuverSettings,
    which: Maneuver,
) -> Result<(Metrics, Trajectory), SimError> {
    m.check_work(sim)?;
    // The cycle-averaged metrics need the run to span a couple of tail beats.
    if let Some(period) = v.oscillation_period_s(1.0) {
        let (key, duration) = match which {
            Maneuver::Step => ("", f64::INFINITY),
            Maneuver::Surge => ("maneuvers.surge.duration_s", m.surge.duration_s),
            Maneuver::Turn => ("maneuvers.turn.duration_s", m.turn.duration_s),
            Maneuver::Zigzag => ("maneuvers.zigzag.duration_s", m.zigzag.duration_s),
        };
        if !(period.is_finite() && 2.0 * period <= duration) {
            return Err(too_short(
                key,
                duration,
                &format!("must span at least two tail-beat periods ({period} s each)"),
            ));
        }
    }
    Ok(match which {
        Maneuver::Step => {
            let (a, t) = servo_step(v, sim, &m.step)?;
            (Metrics::Step(a), t)
        }
        Maneuver::Surge => {
            let (a, t) = surge(v, sim, &m.surge)?;
            (Metrics::Surge(a), t)
        }
        Maneuver::Turn => {
            let (a, t) = turning_circle(v, sim, &m.turn, m.execute_phases)?;
            (Metrics::Turn(a), t)
        }
        Maneuver::Zigzag => {
            let (a, t) = zigzag(v, sim, &m.zigzag, m.execute_phases)?;
            (Metrics::Zigzag(a), t)
        }
    })
}

/// Servo step response (Seed Fig. 3): 0 → +A → −A → 0, each held `hold_s`, vehicle free and
/// not propelled. The servo is recorded at the fast step (the vehicle loop runs at the fast
/// step too, so the record resolves the ≈ 0.1 s rise).
///
/// # Errors
/// A diverging simulation.
pub fn servo_step<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &StepSettings,
) -> Result<(StepMetrics, Trajectory), SimError> {
    let fine = SimSettings {
        dt_vehicle_s: sim.dt_fast_s,
        ..*sim
    };
    let a = s.amplitude_deg.to_radians();
    let t0 = STEP_LEAD_S;
    let hold = s.hold_s;
    let traj = simulate(v, &fine, t0 + 3.0 * hold, |t, _, _| {
        let level = if t < t0 {
            0.0
        } else if t < t0 + hold {
            a
        } else if t < t0 + 2.0 * hold {
            -a
        } else {
            0.0
        };
        Input {
            throttle: 0.0,
            steer: 0.0,
            servo_rad: Some(level),
            switch: None,
        }
    })?;
    let ang: Vec<f64> = traj.channels.iter().map(|c| c.servo_rad).collect();
    let i0 = traj.t_s.partition_point(|&t| t < t0);
    let i1 = traj.t_s.partition_point(|&t| t < t0 + hold);
    let t = &traj.t_s;
    let r10 = first_crossing(t, &ang, 0.1 * a, i0, true).unwrap_or(f64::NAN);
    let r90 = first_crossing(t, &ang, 0.9 * a, i0, true).unwrap_or(f64::NAN);
    let peak = ang[i0..i1].iter().copied().fold(f64::MIN, f64::max);
    let band = 0.02 * a;
    // Settling: the last exit from the ±2 % band, interpolated between samples.
    let last_out = (i0..i1)
        .rev()
        .find(|&i| (ang[i] - a).abs() > band)
        .unwrap_or(i0);
    let settle_t = if last_out + 1 < i1 {
        let (e0, e1) = (
            (ang[last_out] - a).abs() - band,
            (ang[last_out + 1] - a).abs() - band,
        );
        t[last_out] + e0 / (e0 - e1) * (t[last_out + 1] - t[last_out])
    } else {
        t[last_out]
    };
    let peak_speed = traj
        .channels
        .windows(2)
        .zip(t.windows(2))
        .map(|(c, tt)| ((c[1].servo_rad - c[0].servo_rad) / (tt[1] - tt[0])).abs())
        .fold(0.0, f64::max);
    let itae = (i0..i1.saturating_sub(1))
        .map(|i| {
            let f = |j: usize| (t[j] - t0) * (ang[j] - a).abs() / a.abs();
            0.5 * (f(i) + f(i + 1)) * (t[i + 1] - t[i])
        })
        .sum();
    Ok((
        StepMetrics {
            rise_time_s: r90 - r10,
            overshoot_pct: 100.0 * ((peak - a) / a).max(0.0),
            settling_time_s: settle_t - t0,
            peak_speed_deg_s: peak_speed.to_degrees(),
            itae_s2: itae,
            peak_current_a: peak_current(&traj),
        },
        traj,
    ))
}

/// Forward run at maximum input from rest (Seed Fig. 8).
///
/// # Errors
/// A diverging simulation.
pub fn surge<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &SurgeSettings,
) -> Result<(SurgeMetrics, Trajectory), SimError> {
    let traj = simulate(v, sim, s.duration_s, |_, _, _| Input {
        throttle: 1.0,
        steer: 0.0,
        servo_rad: None,
        switch: None,
    })?;
    let w = period_samples(v, sim);
    let u: Vec<f64> = traj.nu.iter().map(|n| n[0]).collect();
    let u_avg = centred_mean(&u, w);
    let n = u.len();
    // Whole periods in the window, ending at the last sample.
    let win = ((s.window_s / sim.dt_vehicle_s).round() as usize / w).max(1) * w;
    if 2 * win >= n {
        return Err(too_short(
            "maneuvers.surge.duration_s",
            s.duration_s,
            "must exceed twice maneuvers.surge.window_s",
        ));
    }
    let steady = mean(&u[n - win..]);
    let previous = mean(&u[n - 2 * win..n - win]);
    let power = mean(&traj.power_w[n - win..]);
    let t90 = first_crossing(&traj.t_s, &u_avg, 0.9 * steady, 0, true).unwrap_or(f64::NAN);
    Ok((
        SurgeMetrics {
            max_surge_speed_m_s: u.iter().copied().fold(f64::MIN, f64::max),
            steady_surge_speed_m_s: steady,
            time_to_90pct_s: t90,
            mean_power_w: power,
            cost_of_transport: power / (v.mass_kg() * G_M_S2 * steady),
            steady_drift: (steady - previous) / steady,
            peak_current_a: peak_current(&traj),
            steady_current_a: traj.channels[n - win..]
                .iter()
                .map(|c| c.current_a.abs())
                .sum::<f64>()
                / win as f64,
            servo_amplitude_deg: traj.channels[n - win..]
                .iter()
                .map(|c| c.servo_rad.abs())
                .fold(0.0, f64::max)
                .to_degrees(),
        },
        traj,
    ))
}

/// Cycle-averaged heading relative to its value at `i_exec` (rad).
pub(crate) fn heading_change(traj: &Trajectory, w: usize, i_exec: usize) -> Vec<f64> {
    let psi: Vec<f64> = traj.eta.iter().map(|e| e[5]).collect();
    let avg = centred_mean(&psi, w);
    let p0 = avg[i_exec];
    avg.iter().map(|p| p - p0).collect()
}
