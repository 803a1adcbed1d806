//! Multirate simulation (Seed §4 and Fig. 7; docs/model.md §7).
//!
//! Two loops at separately configurable steps:
//! * the **fast loop** (`dt_fast_s`): servo or propeller motor, PID, tendon, D-H tail
//!   kinematics and the Lighthill force, RK4 per sub-step, with the vehicle velocity ν
//!   extrapolated linearly from the last two vehicle steps (docs/model.md §7: a plain hold is
//!   first order and dominated the error of the convergence study, through the tail-beat
//!   recoil in v and r);
//! * the **vehicle loop** (`dt_vehicle_s`, an integer multiple of `dt_fast_s`): the 6-DOF hull
//!   by RK4, driven by the fast loop's force *averaged* over the sub-steps of the outer step (a
//!   zero-order hold of the mean, not the last sample: the tail force has strong content at
//!   twice the beat frequency).
//!
//! The hot path allocates nothing: the only heap work is the trajectory, reserved up front.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::error::{check, limits, positive, ParamError, SimError};
use crate::math::{rk4_step, rzyx_trig, tzyx_trig, Eta, EulerTrig, Nu, Tau, Vector3};
use crate::model::hull::Hull;
use crate::model::vehicle::{Channels, Input, Vehicle};

/// Step sizes of the two loops, and the wall-clock deadline a run must meet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSettings {
    /// Fast (actuator and tail) step (s).
    pub dt_fast_s: f64,
    /// Vehicle step (s); an integer multiple of `dt_fast_s`.
    pub dt_vehicle_s: f64,
    /// A run still going at this deadline stops with [`SimError::TimeLimit`] (the study
    /// evaluator's limit per evaluation); not part of a vehicle file.
    #[serde(skip)]
    pub deadline: Option<Deadline>,
}

/// A wall-clock deadline: the instant it passes and the limit it was set from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deadline {
    at: std::time::Instant,
    limit_s: f64,
}

impl Deadline {
    /// The deadline `limit_s` seconds from now.
    #[must_use]
    pub fn after(limit_s: f64) -> Self {
        Self {
            at: std::time::Instant::now() + std::time::Duration::from_secs_f64(limit_s),
            limit_s,
        }
    }

    /// The limit (s) if the deadline has passed.
    #[must_use]
    pub fn passed(&self) -> Option<f64> {
        (std::time::Instant::now() > self.at).then_some(self.limit_s)
    }
}

impl SimSettings {
    /// Checks the steps and returns the number of fast sub-steps per vehicle step.
    ///
    /// # Errors
    /// If a step is not positive or the ratio is not an integer.
    pub fn substeps(&self) -> Result<usize, ParamError> {
        positive("sim.dt_fast_s", self.dt_fast_s)?;
        positive("sim.dt_vehicle_s", self.dt_vehicle_s)?;
        check(
            self.dt_fast_s >= limits::MIN_STEP_S,
            "sim.dt_fast_s",
            self.dt_fast_s,
            &format!("must be at least {} s (1 µs)", limits::MIN_STEP_S),
        )?;
        check(
            self.dt_vehicle_s <= 1.0,
            "sim.dt_vehicle_s",
            self.dt_vehicle_s,
            "must be at most 1 s",
        )?;
        let ratio = self.dt_vehicle_s / self.dt_fast_s;
        check(
            ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6,
            "sim.dt_vehicle_s",
            self.dt_vehicle_s,
            &format!(
                "must be an integer multiple of sim.dt_fast_s = {}",
                self.dt_fast_s
            ),
        )?;
        Ok(ratio.round() as usize)
    }

    /// Checks, before a run of `t_end_s` starts, that it stays within the resource limits:
    /// at most [`limits::MAX_DURATION_S`] simulated, [`limits::MAX_ROWS`] stored rows and
    /// [`limits::MAX_FAST_STEPS`] fast sub-steps. `key` names the duration in the message.
    ///
    /// # Errors
    /// A [`ParamError`] naming `key`, the value and the limit; a step error.
    pub fn check_run(&self, key: &str, t_end_s: f64) -> Result<(), ParamError> {
        let substeps = self.substeps()?;
        let limit = |reason: String| ParamError::new(key, t_end_s, reason);
        if !(0.0..=limits::MAX_DURATION_S).contains(&t_end_s) {
            return Err(limit(format!(
                "must lie in [0, {}] s (a run is limited to one simulated day)",
                limits::MAX_DURATION_S
            )));
        }
        let rows = (t_end_s / self.dt_vehicle_s).round() + 1.0;
        if rows > limits::MAX_ROWS {
            return Err(limit(format!(
                "{rows:.3e} stored rows at sim.dt_vehicle_s = {} s; a run is limited to {:.0e} rows",
                self.dt_vehicle_s,
                limits::MAX_ROWS
            )));
        }
        let fast = (rows - 1.0) * substeps as f64;
        if fast > limits::MAX_FAST_STEPS {
            return Err(limit(format!(
                "{fast:.3e} fast sub-steps at sim.dt_fast_s = {} s; a run is limited to {:.0e}",
                self.dt_fast_s,
                limits::MAX_FAST_STEPS
            )));
        }
        Ok(())
    }

    /// Both steps halved (for convergence studies).
    #[must_use]
    pub fn halved(&self) -> Self {
        Self {
            dt_fast_s: 0.5 * self.dt_fast_s,
            dt_vehicle_s: 0.5 * self.dt_vehicle_s,
            deadline: self.deadline,
        }
    }
}

/// Recorded time series, one row per vehicle step (structure of arrays, SI units).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Time (s).
    pub t_s: Vec<f64>,
    /// η rows.
    pub eta: Vec<Eta>,
    /// ν rows.
    pub nu: Vec<Nu>,
    /// Mean propulsor force over the step (N, N·m).
    pub tau: Vec<Tau>,
    /// Mean electrical power over the step (W).
    pub power_w: Vec<f64>,
    /// Actuator channels at the end of the step.
    pub channels: Vec<Channels>,
    /// The demand applied during the step.
    pub input: Vec<Input>,
}

impl Trajectory {
    fn reserve(&mut self, n: usize) {
        self.t_s.reserve(n);
        self.eta.reserve(n);
        self.nu.reserve(n);
        self.tau.reserve(n);
        self.power_w.reserve(n);
        self.channels.reserve(n);
        self.input.reserve(n);
    }

    fn with_capacity(n: usize) -> Self {
        Self {
            t_s: Vec::with_capacity(n),
            eta: Vec::with_capacity(n),
            nu: Vec::with_capacity(n),
            tau: Vec::with_capacity(n),
            power_w: Vec::with_capacity(n),
            channels: Vec::with_capacity(n),
            input: Vec::with_capacity(n),
        }
    }

    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True when nothing was recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Speed over ground U = √(u² + v²) of row `i` (m/s).
    #[must_use]
    pub fn speed_m_s(&self, i: usize) -> f64 {
        self.nu[i][0].hypot(self.nu[i][1])
    }
}

/// Names of the 12 vehicle states, for error messages.
pub const STATE_NAMES: [&str; 12] = [
    "x_m",
    "y_m",
    "z_m",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "u_m_s",
    "v_m_s",
    "w_m_s",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
];

/// η̇ = J(η) ν (Seed eqs. 8–9; Fossen eqs. 2.40–2.41).
#[inline]
#[must_use]
pub fn kinematics(eta: &Eta, nu: &Nu) -> Eta {
    kinematics_trig(&EulerTrig::new(eta[3], eta[4], eta[5]), nu)
}

/// [`kinematics`] from the Euler angles' sines and cosines.
#[inline]
#[must_use]
pub fn kinematics_trig(trig: &EulerTrig, nu: &Nu) -> Eta {
    let j1 = rzyx_trig(trig);
    let j2 = tzyx_trig(trig);
    let p = j1 * Vector3::new(nu[0], nu[1], nu[2]);
    let a = j2 * Vector3::new(nu[3], nu[4], nu[5]);
    Eta::new(p.x, p.y, p.z, a.x, a.y, a.z)
}

/// Rate of the 12-state vehicle vector x = [η; ν]: [J(η)ν; ν̇] with ν̇ from the hull under
/// the external force `tau`.
#[inline]
#[must_use]
pub fn state_rate(hull: &Hull, x: &SVector<f64, 12>, tau: &Tau) -> SVector<f64, 12> {
    let eta: Eta = x.fixed_rows::<6>(0).into_owned();
    let nu: Nu = x.fixed_rows::<6>(6).into_owned();
    // One set of Euler-angle sines and cosines for J(η) and g(η).
    let trig = EulerTrig::new(eta[3], eta[4], eta[5]);
    let mut d = SVector::<f64, 12>::zeros();
    d.fixed_rows_mut::<6>(0)
        .copy_from(&kinematics_trig(&trig, &nu));
    d.fixed_rows_mut::<6>(6)
        .copy_from(&hull.acceleration_trig(&trig, &nu, tau));
    d
}

/// Runs the multirate simulation from rest at the origin for `t_end_s`, asking `control` for
/// the demand at the start of every vehicle step (it sees t, η and ν). The settings'
/// deadline is checked every 64 vehicle steps, so the check costs nothing measurable.
///
/// # Errors
/// [`SimError::NonFinite`] as soon as a state stops being finite; [`SimError::TimeLimit`]
/// once the deadline has passed; a settings error if the steps are invalid.
pub fn simulate<V: Vehicle>(
    vehicle: &V,
    settings: &SimSettings,
    t_end_s: f64,
    mut control: impl FnMut(f64, &Eta, &Nu) -> Input,
) -> Result<Trajectory, SimError> {
    settings.check_run("run length (s)", t_end_s)?;
    let mut run = Run::start(vehicle, settings, t_end_s, &mut control)?;
    run.advance(t_end_s, &mut control)?;
    Ok(run.traj)
}

/// A simulation that can be stopped, copied and continued: [`simulate`] in pieces. Running
/// it to t₁ and then on to t₂ gives the trajectory of one run to t₂, to the bit (the same
/// steps in the same order). The phase-averaged manoeuvres simulate their common straight
/// approach once and branch each execute phase from a copy ([`Run::branch`]).
pub struct Run<'v, V: Vehicle> {
    vehicle: &'v V,
    settings: SimSettings,
    substeps: usize,
    x: SVector<f64, 12>,
    fast: V::Fast,
    nu_prev: Nu,
    /// Vehicle steps done.
    k: usize,
    traj: Trajectory,
    /// What `control` answered, in order: at t = 0 for the first record, then at the start of
    /// every step done.
    demands: Vec<Input>,
}

impl<V: Vehicle> Clone for Run<'_, V> {
    fn clone(&self) -> Self {
        Self {
            vehicle: self.vehicle,
            settings: self.settings,
            substeps: self.substeps,
            x: self.x,
            fast: self.fast,
            nu_prev: self.nu_prev,
            k: self.k,
            traj: self.traj.clone(),
            demands: self.demands.clone(),
        }
    }
}

impl<'v, V: Vehicle> Run<'v, V> {
    /// A run at rest at the origin with its first record (asking `control` for the demand at
    /// t = 0), with room for `capacity_s` of records.
    ///
    /// # Errors
    /// A settings error if the steps are invalid.
    pub fn start(
        vehicle: &'v V,
        settings: &SimSettings,
        capacity_s: f64,
        control: &mut impl FnMut(f64, &Eta, &Nu) -> Input,
    ) -> Result<Self, SimError> {
        let substeps = settings.substeps()?;
        let steps = (capacity_s.max(0.0) / settings.dt_vehicle_s).round() as usize;
        let mut traj = Trajectory::with_capacity(steps + 1);
        let fast = V::Fast::default();
        let input = control(0.0, &Eta::zeros(), &Nu::zeros());
        traj.t_s.push(0.0);
        traj.eta.push(Eta::zeros());
        traj.nu.push(Nu::zeros());
        traj.tau.push(Tau::zeros());
        traj.power_w.push(0.0);
        traj.channels.push(vehicle.channels(&fast, &input, 0.0));
        traj.input.push(input);
        Ok(Self {
            vehicle,
            settings: *settings,
            substeps,
            x: SVector::<f64, 12>::zeros(),
            fast,
            nu_prev: Nu::zeros(),
            k: 0,
            traj,
            demands: vec![input],
        })
    }

    /// The trajectory so far.
    #[must_use]
    pub fn trajectory(&self) -> &Trajectory {
        &self.traj
    }

    /// The vehicle state x = [η; ν] now.
    #[must_use]
    pub fn state(&self) -> SVector<f64, 12> {
        self.x
    }

    /// Time now (s): the vehicle steps done times the vehicle step.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.settings.dt_vehicle_s
    }

    /// Adds `dx` to state `i` of x = [η; ν] (a disturbance). A velocity's previous value,
    /// from which the fast loop extrapolates ν, moves with it, so the disturbance is a step in
    /// the state and not also a kick in its rate. The actuators' state is not disturbed.
    ///
    /// # Panics
    /// If `i` ≥ 12.
    pub fn disturb(&mut self, i: usize, dx: f64) {
        self.x[i] += dx;
        if i >= 6 {
            self.nu_prev[i - 6] += dx;
        }
    }

    /// Continues the run to `t_end_s` (the vehicle steps up to round(t_end / h)).
    ///
    /// # Errors
    /// As [`simulate`].
    pub fn advance(
        &mut self,
        t_end_s: f64,
        control: &mut impl FnMut(f64, &Eta, &Nu) -> Input,
    ) -> Result<(), SimError> {
        let (vehicle, settings, substeps) = (self.vehicle, self.settings, self.substeps);
        let h = settings.dt_vehicle_s;
        let hf = h / substeps as f64;
        let steps = (t_end_s / h).round() as usize;
        let hull = vehicle.hull();
        let traj = &mut self.traj;
        traj.reserve(steps.saturating_sub(self.k));
        let (mut x, mut fast, mut nu_prev) = (self.x, self.fast, self.nu_prev);
        let mut out = Ok(());
        for k in self.k..steps {
            let t = k as f64 * h;
            if k % 64 == 63 {
                if let Some(limit_s) = settings.deadline.and_then(|d| d.passed()) {
                    out = Err(SimError::TimeLimit { t_s: t, limit_s });
                    break;
                }
            }
            let eta: Eta = x.fixed_rows::<6>(0).into_owned();
            let nu: Nu = x.fixed_rows::<6>(6).into_owned();
            let demand = control(t, &eta, &nu);
            self.demands.push(demand);
            let input = vehicle.autopilot(&mut fast, demand, &eta, &nu, h);

            // The fast loop sees ν extrapolated linearly from the last two vehicle steps,
            // evaluated at each sub-step's midpoint: second order in the vehicle step, where a
            // plain hold is first order (the tail-beat recoil in v and r makes that error large).
            let slope = (nu - nu_prev) / h;
            nu_prev = nu;
            let avg = vehicle.fast_loop(&mut fast, &input, t, &nu, &slope, hf, substeps);

            x = rk4_step(&x, h, |s| {
                let nu: Nu = s.fixed_rows::<6>(6).into_owned();
                state_rate(hull, s, &vehicle.tau(&nu, &avg))
            });
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                out = Err(SimError::NonFinite {
                    t_s: t + h,
                    channel: STATE_NAMES[i],
                    value: x[i],
                });
                break;
            }
            let t1 = t + h;
            traj.t_s.push(t1);
            traj.eta.push(x.fixed_rows::<6>(0).into_owned());
            traj.nu.push(x.fixed_rows::<6>(6).into_owned());
            traj.tau.push(avg.tau);
            traj.power_w.push(avg.power_w);
            traj.channels.push(vehicle.channels(&fast, &input, t1));
            traj.input.push(input);
            self.k = k + 1;
        }
        (self.x, self.fast, self.nu_prev) = (x, fast, nu_prev);
        out
    }

    /// A copy of this run continued to `t_end_s` under `control`, whose state (a manoeuvre's
    /// filters, its execute times) is first brought to where it would stand by replaying
    /// the recorded t, η, ν of the steps done: the trajectory of `simulate(…, t_end_s,
    /// control)`, to the bit, without simulating the common part again.
    ///
    /// # Errors
    /// As [`simulate`].
    ///
    /// # Panics
    /// If `control` does not answer the steps done with the demands this run had: a
    /// manoeuvre may only branch from a run whose steps its own control would have taken.
    pub fn branch(
        &self,
        t_end_s: f64,
        control: &mut impl FnMut(f64, &Eta, &Nu) -> Input,
    ) -> Result<Trajectory, SimError> {
        self.settings.check_run("run length (s)", t_end_s)?;
        let h = self.settings.dt_vehicle_s;
        for (i, d) in self.demands.iter().enumerate() {
            let got = if i == 0 {
                control(0.0, &Eta::zeros(), &Nu::zeros())
            } else {
                let k = i - 1;
                control(k as f64 * h, &self.traj.eta[k], &self.traj.nu[k])
            };
            assert!(
                got == *d,
                "a branch's control differs from the common run at step {i}"
            );
        }
        let mut run = self.clone();
        run.advance(t_end_s, control)?;
        Ok(run.traj)
    }
}
