//! What the multirate loop needs from a vehicle: a hull plus a propulsor with its own fast
//! state ([`Vehicle`]), the demand it takes ([`Input`]) and what it hands back ([`FastOut`],
//! [`Channels`]). The two implementations are [`crate::model::tendon_vehicle::TendonVehicle`]
//! and [`crate::model::propeller_vehicle::PropellerVehicle`]: static dispatch, no trait objects
//! on the hot path (house style R4).

use crate::math::{Eta, Nu, Tau};
use crate::model::hull::Hull;

/// Actuator demand, common to both vehicles and expressed against each vehicle's limits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Input {
    /// Propulsion demand in [0, 1]: tail-beat frequency (tendon) or motor voltage (propeller)
    /// as a fraction of the vehicle's maximum.
    pub throttle: f64,
    /// Steering demand in [−1, 1] of the maximum tail offset or rudder angle; positive turns
    /// to starboard.
    pub steer: f64,
    /// Direct servo angle command (rad), bypassing the pattern generator: the servo step test.
    pub servo_rad: Option<f64>,
    /// A steer change inside the step: (time in s, new steer). Lets a manoeuvre switch at an
    /// event time between vehicle steps.
    pub switch: Option<(f64, f64)>,
}

impl Input {
    /// The steer in force at time `t_s`.
    #[inline]
    #[must_use]
    pub fn steer_at(&self, t_s: f64) -> f64 {
        match self.switch {
            Some((ts, s)) if t_s >= ts => s,
            _ => self.steer,
        }
    }
}

/// What one fast sub-step hands to the vehicle loop (averaged over the outer step).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FastOut {
    /// Propulsor generalised force applied directly (N, N·m).
    pub tau: Tau,
    /// Vehicle-specific averaged inputs of [`Vehicle::tau`] (fin |sin ϕ|; thrust, rudder;
    /// rudder, stern planes, rpm).
    pub aux: [f64; 3],
    /// Electrical power drawn from the supply (W).
    pub power_w: f64,
}

impl FastOut {
    /// Adds a sub-step output (for the outer-step mean).
    #[inline]
    pub fn accumulate(&mut self, o: &FastOut) {
        self.tau += o.tau;
        for (a, b) in self.aux.iter_mut().zip(o.aux) {
            *a += b;
        }
        self.power_w += o.power_w;
    }
    /// Scales every field.
    #[inline]
    pub fn scale(&mut self, f: f64) {
        self.tau *= f;
        for a in &mut self.aux {
            *a *= f;
        }
        self.power_w *= f;
    }
}

/// The mean of `step(t_j, ν_j)` over the sub-steps j = 0 … n−1 of one vehicle step from
/// `t_s`: t_j = t + j dt, and ν_j = ν + ν̇ (j + ½) dt, ν extrapolated linearly to the
/// sub-step's midpoint (docs/model.md §7).
#[inline]
pub fn average_substeps(
    t_s: f64,
    nu: &Nu,
    nu_slope: &Nu,
    dt_s: f64,
    substeps: usize,
    mut step: impl FnMut(f64, &Nu) -> FastOut,
) -> FastOut {
    let mut avg = FastOut::default();
    for j in 0..substeps {
        let nu_j = nu + nu_slope * ((j as f64 + 0.5) * dt_s);
        avg.accumulate(&step(t_s + j as f64 * dt_s, &nu_j));
    }
    avg.scale(1.0 / substeps as f64);
    avg
}

/// Instantaneous actuator channels, sampled at the end of each vehicle step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Channels {
    /// Servo command after clipping (rad): tail servo or rudder servo.
    pub servo_cmd_rad: f64,
    /// Servo output angle (rad).
    pub servo_rad: f64,
    /// Fin-tip lateral position (m); 0 for the propeller vehicle.
    pub tip_y_m: f64,
    /// Fin angle (rad) or rudder deflection (rad).
    pub fin_angle_rad: f64,
    /// Main motor current (A).
    pub current_a: f64,
    /// Main motor or servo shaft speed (rad/s).
    pub motor_speed_rad_s: f64,
}

/// A vehicle the multirate loop can integrate: a hull plus a propulsor with its own fast state.
pub trait Vehicle: Sync {
    /// Actuator state of the fast loop.
    type Fast: Copy + Default + Send + Sync;
    /// The built hull whose 6-DOF equation of motion the slow loop integrates.
    fn hull(&self) -> &Hull;
    /// One fast sub-step from time `t_s`, with ν held.
    fn fast_step(&self, x: &mut Self::Fast, input: &Input, t_s: f64, nu: &Nu, dt_s: f64)
        -> FastOut;
    /// The fast sub-steps of one vehicle step from time `t_s`: `substeps` steps of `dt_s`,
    /// each seeing ν extrapolated to its midpoint, ν + ν̇ (j + ½) dt (docs/model.md §7), and
    /// their outputs averaged. The default calls [`Vehicle::fast_step`]; a vehicle may
    /// override it to share work between its sub-steps, with the same result.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn fast_loop(
        &self,
        x: &mut Self::Fast,
        input: &Input,
        t_s: f64,
        nu: &Nu,
        nu_slope: &Nu,
        dt_s: f64,
        substeps: usize,
    ) -> FastOut {
        average_substeps(t_s, nu, nu_slope, dt_s, substeps, |t_j, nu_j| {
            self.fast_step(x, input, t_j, nu_j, dt_s)
        })
    }
    /// External generalised force for the hull given ν (evaluated at every RK4 stage) and the
    /// averaged fast output.
    fn tau(&self, nu: &Nu, avg: &FastOut) -> Tau;
    /// The vehicle's own autopilot, run at the start of every vehicle step before the fast
    /// loop: it may replace the manoeuvre's demand (a heading hold while the manoeuvre asks
    /// for no steer) and set the commands of actuators the manoeuvre does not drive (a depth
    /// hold on the stern planes) in the fast state. The default has none.
    fn autopilot(
        &self,
        fast: &mut Self::Fast,
        input: Input,
        eta: &Eta,
        nu: &Nu,
        dt_s: f64,
    ) -> Input {
        let _ = (fast, eta, nu, dt_s);
        input
    }
    /// Actuator channels for the record.
    fn channels(&self, x: &Self::Fast, input: &Input, t_s: f64) -> Channels;
    /// Period of the propulsor's own oscillation at `throttle` (s): the tail beat. `None` for a
    /// propulsor that does not oscillate. Manoeuvre metrics average over whole periods.
    fn oscillation_period_s(&self, throttle: f64) -> Option<f64> {
        let _ = throttle;
        None
    }
    /// Whether the model has an electric motor whose current it computes (a vehicle whose
    /// propeller speed is an input has none: its current metrics do not apply).
    fn has_motor_model(&self) -> bool {
        true
    }
    /// Vehicle mass (kg), for the cost of transport.
    fn mass_kg(&self) -> f64 {
        self.hull().mass_kg
    }
}
