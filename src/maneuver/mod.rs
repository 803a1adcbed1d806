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

mod metrics;
mod phases;
pub mod signal;
mod stability;
mod step;
mod surge;
mod turn;
pub mod validity;
mod zigzag;

pub use metrics::MetricList;
pub use phases::execute_delays_s;
pub use stability::{lateral_deviation, stability, StabilityMetrics, StabilitySettings};
pub use step::{servo_step, StepMetrics, StepSettings};
pub use surge::{surge, SurgeMetrics, SurgeSettings};
pub use turn::{turning_circle, turning_circle_once, TurnMetrics, TurnSettings};
pub use zigzag::{zigzag, zigzag_once, ZigzagMetrics, ZigzagSettings};

use serde::{Deserialize, Serialize};

use crate::error::{positive, ParamError, SimError};
use crate::model::vehicle::{Input, Vehicle};
use crate::sim::{SimSettings, Trajectory};
use signal::centred_mean;

/// All manoeuvre settings (the `[maneuvers]` table of a vehicle file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ManeuverSettings {
    /// Execute instants per tail-beat period over which the turn and zig-zag metrics are
    /// averaged (1 = a single run, not phase-robust).
    pub execute_phases: usize,
    /// The servo step test (`[maneuvers.step]`): amplitude and hold of each level.
    pub step: StepSettings,
    /// The forward run at full input (`[maneuvers.surge]`): its length and averaging window.
    pub surge: SurgeSettings,
    /// The turning circle at full steer (`[maneuvers.turn]`): approach and run length.
    pub turn: TurnSettings,
    /// The zig-zag (`[maneuvers.zigzag]`): approach, switching heading and run length.
    pub zigzag: ZigzagSettings,
    /// The directional-stability analysis of the straight run (`[maneuvers.stability]`).
    pub stability: StabilitySettings,
}

impl Default for ManeuverSettings {
    fn default() -> Self {
        Self {
            execute_phases: 8,
            step: StepSettings::default(),
            surge: SurgeSettings::default(),
            turn: TurnSettings::default(),
            zigzag: ZigzagSettings::default(),
            stability: StabilitySettings::default(),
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
        duration("maneuvers.turn.max_duration_s", self.turn.max_duration_s)?;
        crate::error::check(
            self.turn.max_duration_s >= self.turn.duration_s,
            "maneuvers.turn.max_duration_s",
            self.turn.max_duration_s,
            &format!(
                "must be at least maneuvers.turn.duration_s = {}",
                self.turn.duration_s
            ),
        )?;
        for (key, steer) in [
            ("maneuvers.turn.steer", self.turn.steer),
            ("maneuvers.zigzag.steer", self.zigzag.steer),
        ] {
            positive(key, steer)?;
            crate::error::in_range(key, steer, 0.0, 1.0)?;
        }
        duration("maneuvers.zigzag.approach_s", self.zigzag.approach_s)?;
        positive("maneuvers.zigzag.heading_deg", self.zigzag.heading_deg)?;
        crate::error::in_range(
            "maneuvers.zigzag.heading_deg",
            self.zigzag.heading_deg,
            0.0,
            180.0,
        )?;
        duration("maneuvers.zigzag.duration_s", self.zigzag.duration_s)?;
        duration("maneuvers.stability.approach_s", self.stability.approach_s)?;
        duration("maneuvers.stability.map_s", self.stability.map_s)?;
        crate::error::in_range(
            "maneuvers.stability.relative_disturbance",
            self.stability.relative_disturbance,
            1e-8,
            1e-2,
        )?;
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
        sim.check_run("maneuvers.turn.max_duration_s", self.turn.max_duration_s)?;
        sim.check_run("maneuvers.zigzag.duration_s", self.zigzag.duration_s)?;
        sim.check_run(
            "maneuvers.stability.approach_s",
            self.stability.approach_s + 2.0 * self.stability.map_s,
        )?;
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
pub(crate) const STEP_LEAD_S: f64 = 0.1;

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
    /// Directional stability of the straight run (linearised; docs/model.md §8.4).
    Stability,
}

impl Maneuver {
    /// All manoeuvres, in the Seed's order.
    pub const ALL: [Maneuver; 5] = [
        Maneuver::Step,
        Maneuver::Surge,
        Maneuver::Turn,
        Maneuver::Zigzag,
        Maneuver::Stability,
    ];

    /// Names (with units) of the metrics this manoeuvre reports, in the order of
    /// [`Metrics::list`].
    #[must_use]
    pub fn metric_names(self) -> &'static [&'static str] {
        match self {
            Maneuver::Step => StepMetrics::NAMES,
            Maneuver::Surge => SurgeMetrics::NAMES,
            Maneuver::Turn => TurnMetrics::NAMES,
            Maneuver::Zigzag => ZigzagMetrics::NAMES,
            Maneuver::Stability => StabilityMetrics::NAMES,
        }
    }

    /// What each metric of [`Maneuver::metric_names`] measures, in the same order.
    #[must_use]
    pub fn metric_descriptions(self) -> &'static [&'static str] {
        match self {
            Maneuver::Step => StepMetrics::DESCRIPTIONS,
            Maneuver::Surge => SurgeMetrics::DESCRIPTIONS,
            Maneuver::Turn => TurnMetrics::DESCRIPTIONS,
            Maneuver::Zigzag => ZigzagMetrics::DESCRIPTIONS,
            Maneuver::Stability => StabilityMetrics::DESCRIPTIONS,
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
            Maneuver::Stability => "stability",
        }
    }
}

/// Metrics of one manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Metrics {
    /// Step-response metrics of the servo (rise, overshoot, settling, current).
    Step(StepMetrics),
    /// Speed, power and current of the forward run at full input.
    Surge(SurgeMetrics),
    /// Radius, advance, transfer and steady-turn values of the turning circle.
    Turn(TurnMetrics),
    /// Overshoots and times of the zig-zag, phase-averaged, with their range.
    Zigzag(ZigzagMetrics),
    /// Exponents of the linearised straight run.
    Stability(StabilityMetrics),
}

impl Metrics {
    /// The metrics as (name with unit, value) pairs, in the order of
    /// [`Maneuver::metric_names`].
    #[must_use]
    pub fn list(&self) -> MetricList {
        match self {
            Metrics::Step(m) => m.list(),
            Metrics::Surge(m) => m.list(),
            Metrics::Turn(m) => m.list(),
            Metrics::Zigzag(m) => m.list(),
            Metrics::Stability(m) => m.list(),
        }
    }

    /// The manoeuvre these metrics come from.
    #[must_use]
    pub fn maneuver(&self) -> Maneuver {
        match self {
            Metrics::Step(_) => Maneuver::Step,
            Metrics::Surge(_) => Maneuver::Surge,
            Metrics::Turn(_) => Maneuver::Turn,
            Metrics::Zigzag(_) => Maneuver::Zigzag,
            Metrics::Stability(_) => Maneuver::Stability,
        }
    }

    /// The validity warnings of these metrics ([`validity`]).
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        validity::warnings(self.maneuver(), &self.list())
    }
}

/// Largest |current| in a record (A).
pub(crate) fn peak_current(traj: &Trajectory) -> f64 {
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
            Maneuver::Stability => ("maneuvers.stability.approach_s", m.stability.approach_s),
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
        Maneuver::Stability => {
            let (a, t) = stability(v, sim, &m.stability)?;
            (Metrics::Stability(a), t)
        }
    })
}

/// Heading drift of the straight approach that ends at sample `i_exec` (°): the largest
/// |change| of the cycle-averaged heading over the approach's second half, measured from its
/// value at the half-way sample. The first half is left out because a vehicle starting from
/// rest takes up a constant heading offset in its first beats (the first tail stroke goes one
/// way); what invalidates a manoeuvre is a heading still changing when it starts. Only
/// samples whose one-beat window ends before the execute count.
pub(crate) fn approach_drift_deg(traj: &Trajectory, w: usize, i_exec: usize) -> f64 {
    let psi: Vec<f64> = traj.eta.iter().map(|e| e[5]).collect();
    let avg = centred_mean(&psi, w);
    let end = i_exec.saturating_sub(w / 2).min(avg.len());
    let start = (i_exec / 2).min(end.saturating_sub(1));
    let Some(&p0) = avg.get(start) else {
        return f64::NAN;
    };
    avg[start..end]
        .iter()
        .map(|p| (p - p0).abs())
        .fold(0.0, f64::max)
        .to_degrees()
}

/// The straight approach at full throttle that the execute phases of a turn or a zig-zag
/// share, run to `approach_s` (checked against the run limits under `key` first).
pub(crate) fn straight_approach<'v, V: Vehicle>(
    v: &'v V,
    sim: &SimSettings,
    key: &str,
    approach_s: f64,
) -> Result<crate::sim::Run<'v, V>, SimError> {
    sim.check_run(key, approach_s)?;
    let mut straight = |_: f64, _: &crate::math::Eta, _: &crate::math::Nu| Input {
        throttle: 1.0,
        steer: 0.0,
        servo_rad: None,
        switch: None,
    };
    let mut run = crate::sim::Run::start(v, sim, approach_s, &mut straight)?;
    run.advance(approach_s, &mut straight)?;
    Ok(run)
}

/// Cycle-averaged heading relative to its value at `i_exec` (rad).
pub(crate) fn heading_change(traj: &Trajectory, w: usize, i_exec: usize) -> Vec<f64> {
    let psi: Vec<f64> = traj.eta.iter().map(|e| e[5]).collect();
    let avg = centred_mean(&psi, w);
    let p0 = avg[i_exec];
    avg.iter().map(|p| p - p0).collect()
}
