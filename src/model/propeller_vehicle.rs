//! The propeller/rudder comparison vehicle (Seed §3; docs/model.md §5): a 540-class DC motor
//! through an 11:1 gearbox turns a 40 mm 3-blade propeller; an HS-311 servo sets the rudder,
//! which sits in the propeller slipstream; the supply is limited to 12 V.
//!
//! ```text
//!   J_eq ω̇_m = K_t i − b ω_m − Q(n, V_a)/(N η_g),   i = (V − K_e ω_m)/R,  n = ω_m/(2πN)
//!   X = (1 − t) T(n, V_a),  K = −Q (reaction torque),  V_a = (1 − w) u
//! ```
//!
//! The hull is the same spheroid as the fish's, with no tail: the Seed's propeller vehicle has
//! "no additional term for the drag of the moving tail and caudal fin".

use std::collections::BTreeMap;
use std::path::PathBuf;

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::error::{in_range, non_negative, positive, ParamError};
use crate::math::{rk4_step, Nu, Tau};
use crate::model::hull::{Environment, Hull, HullParams, PartMass};
use crate::model::motor::{self, DcMotorParams};
use crate::model::propeller::{scale_corrected, PropellerTable};
use crate::model::rudder::{self, RudderParams, StabiliserParams};
use crate::model::servo::{reflected_load_torque_n_m, Servo, ServoParams, ServoState};
use crate::model::vehicle::{Channels, FastOut, Input, Vehicle};

/// Gearbox, propeller and hull-interaction constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropulsionParams {
    /// Gear ratio N (Seed: 11).
    pub gear_ratio: f64,
    /// Gearbox efficiency η_g (–).
    pub gear_efficiency: f64,
    /// Propeller diameter D (m; Seed: 40 mm).
    pub diameter_m: f64,
    /// Propeller and shaft inertia at the propeller shaft (kg·m²).
    pub propeller_inertia_kg_m2: f64,
    /// Body x of the propeller disc (m, negative: aft); the rudder's inflow is the slipstream
    /// at `rudder.x_m − x_m` behind it. Without it the rudder sees the far wake.
    #[serde(default)]
    pub x_m: Option<f64>,
    /// Wake fraction w, V_a = (1 − w) u (–).
    pub wake_fraction: f64,
    /// Thrust deduction t, net thrust (1 − t) T (–).
    pub thrust_deduction: f64,
    /// Thrust/torque table (`j,kt,kq` or `rpm,thrust_n[,torque_n_m]`), relative to the vehicle
    /// file.
    pub table: PathBuf,
    /// Torque per unit thrust (m), used only by a measured table without a torque column.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub torque_per_thrust_m: f64,
    /// Scale correction of an open-water table's K_T for the model propeller's low Reynolds
    /// number (–; 1 for none; not applied to a measured table).
    #[serde(default = "one")]
    pub thrust_coefficient_factor: f64,
    /// Scale correction of an open-water table's K_Q (–; 1 for none).
    #[serde(default = "one")]
    pub torque_coefficient_factor: f64,
}

fn one() -> f64 {
    1.0
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The drive limit: the "maximum input" of the Seed's manoeuvres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerDrive {
    /// Motor voltage at full throttle (V; Seed: 12 V battery).
    pub max_motor_voltage_v: f64,
}

/// Everything that defines a propeller vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerVehicleParams {
    /// The water: its density ρ enters the hull's displaced mass, added mass and drag
    /// (docs/model.md §0).
    pub environment: Environment,
    /// Hull geometry, masses and hydrodynamic coefficients shared with the tendon vehicle
    /// (docs/model.md §1.3).
    pub hull: HullParams,
    /// Propulsion motor (RE540/1; RS-540 proxy).
    pub motor: DcMotorParams,
    /// Gearbox, propeller and hull-interaction constants (docs/model.md §5.2–5.3).
    pub propulsion: PropulsionParams,
    /// The rudder aft of the propeller, in the slipstream (docs/model.md §5.4).
    pub rudder: RudderParams,
    /// The fixed cruciform fins at the stern that keep the vehicle stable in yaw and pitch
    /// (area 0 for none).
    pub stabiliser: StabiliserParams,
    /// Rudder servo (HS-311).
    pub rudder_servo: ServoParams,
    /// Motor voltage at full throttle: the "maximum input" the manoeuvres scale.
    pub drive: PropellerDrive,
    /// The vehicle's own parts inside the hull's mass budget (motor, gearbox, rudder servo).
    #[serde(default)]
    pub parts: BTreeMap<String, PartMass>,
}

/// Runtime propeller vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct PropellerVehicle {
    /// Parameters as loaded.
    pub p: PropellerVehicleParams,
    /// The built hull (mass, added mass, damping, restoring), with no appendage strips.
    pub hull: Hull,
    /// The propeller's open-water curves or measured thrust/torque table, shared by all designs.
    pub table: std::sync::Arc<PropellerTable>,
    /// The built rudder servo (HS-311); its output angle is the rudder angle, positive when it
    /// turns the nose to starboard (docs/model.md §0).
    pub rudder_servo: Servo,
    inertia_motor_kg_m2: f64,
    max_rudder_rad: f64,
    rudder_span_m: f64,
    stall_rad: f64,
    stabiliser_stall_rad: f64,
}

/// Fast state: motor speed and rudder servo.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PropellerFast {
    /// Motor shaft speed ω_m (rad/s).
    pub motor_speed_rad_s: f64,
    /// Motor current at the end of the last sub-step (A).
    pub current_a: f64,
    /// State of the rudder servo; its output angle is the rudder angle (rad).
    pub rudder: ServoState,
}

impl PropellerVehicleParams {
    /// Validates everything and builds the runtime vehicle with an already loaded `table`
    /// (shared by every design of one vehicle file).
    ///
    /// # Errors
    /// The first failing rule, by key path.
    pub fn build(
        &self,
        table: std::sync::Arc<PropellerTable>,
    ) -> Result<PropellerVehicle, ParamError> {
        self.hull.validate()?;
        self.motor.validate("motor")?;
        let pp = &self.propulsion;
        positive("propulsion.gear_ratio", pp.gear_ratio)?;
        in_range("propulsion.gear_efficiency", pp.gear_efficiency, 0.05, 1.0)?;
        positive("propulsion.diameter_m", pp.diameter_m)?;
        in_range(
            "propulsion.diameter_m",
            pp.diameter_m,
            0.0,
            2.0 * self.hull.semi_minor_m * 2.0,
        )?;
        non_negative(
            "propulsion.propeller_inertia_kg_m2",
            pp.propeller_inertia_kg_m2,
        )?;
        if let Some(x) = pp.x_m {
            in_range("propulsion.x_m", x, self.rudder.x_m, 0.0)?;
        }
        in_range("propulsion.wake_fraction", pp.wake_fraction, 0.0, 0.9)?;
        in_range("propulsion.thrust_deduction", pp.thrust_deduction, 0.0, 0.9)?;
        in_range(
            "propulsion.thrust_coefficient_factor",
            pp.thrust_coefficient_factor,
            0.1,
            2.0,
        )?;
        in_range(
            "propulsion.torque_coefficient_factor",
            pp.torque_coefficient_factor,
            0.1,
            3.0,
        )?;
        if !table.has_torque() {
            positive("propulsion.torque_per_thrust_m", pp.torque_per_thrust_m)?;
        }
        self.rudder.validate()?;
        self.stabiliser.validate()?;
        self.rudder_servo.validate("rudder_servo")?;
        if self.rudder_servo.load_inertia_kg_m2.is_none() {
            return Err(crate::error::ParamError {
                key: "rudder_servo.load_inertia_kg_m2".into(),
                value: "(missing)".into(),
                reason: "must be given: the inertia of the rudder and its linkage at the servo's output shaft (kg·m²)".into(),
            });
        }
        in_range(
            "drive.max_motor_voltage_v",
            self.drive.max_motor_voltage_v,
            0.0,
            60.0,
        )?;
        for (name, part) in &self.parts {
            part.validate(&format!("parts.{name}"))?;
        }
        let parts: Vec<PartMass> = self.parts.values().copied().collect();
        let hull = Hull::build(&self.hull, &self.environment, &[], &parts)?;
        Ok(PropellerVehicle {
            p: self.clone(),
            hull,
            table,
            rudder_servo: self.rudder_servo.build(),
            inertia_motor_kg_m2: self.motor.rotor_inertia_kg_m2
                + pp.propeller_inertia_kg_m2 / (pp.gear_ratio * pp.gear_ratio),
            max_rudder_rad: self.rudder.max_deflection_deg.to_radians(),
            rudder_span_m: (self.rudder.area_m2 * self.rudder.aspect_ratio).sqrt(),
            stall_rad: self.rudder.stall_angle_deg.to_radians(),
            stabiliser_stall_rad: self.stabiliser.stall_angle_deg.to_radians(),
        })
    }
}

impl PropellerVehicle {
    /// Propeller thrust and torque (N, N·m) at motor speed ω_m and surge speed u.
    #[inline]
    #[must_use]
    pub fn thrust_torque(&self, motor_speed_rad_s: f64, u_m_s: f64) -> (f64, f64) {
        let pp = &self.p.propulsion;
        let n = motor_speed_rad_s / (2.0 * std::f64::consts::PI * pp.gear_ratio);
        let (t, q) = self.table.thrust_torque(
            n,
            (1.0 - pp.wake_fraction) * u_m_s,
            pp.diameter_m,
            self.p.environment.water_density_kg_m3,
            pp.torque_per_thrust_m,
        );
        match *self.table {
            PropellerTable::OpenWater { .. } => scale_corrected(
                t,
                q,
                pp.thrust_coefficient_factor,
                pp.torque_coefficient_factor,
            ),
            PropellerTable::ThrustRpm { .. } => (t, q),
        }
    }

    fn rudder_command_rad(&self, input: &Input, t_s: f64) -> f64 {
        input
            .servo_rad
            .unwrap_or(input.steer_at(t_s).clamp(-1.0, 1.0) * self.max_rudder_rad)
    }
}

impl Vehicle for PropellerVehicle {
    type Fast = PropellerFast;

    fn hull(&self) -> &Hull {
        &self.hull
    }

    #[inline]
    fn fast_step(
        &self,
        x: &mut PropellerFast,
        input: &Input,
        t_s: f64,
        nu: &Nu,
        dt_s: f64,
    ) -> FastOut {
        let volts = input.throttle.clamp(0.0, 1.0) * self.p.drive.max_motor_voltage_v;
        let pp = &self.p.propulsion;
        // State [ω_m, ∫ V i dt]: the energy is integrated with the same RK4 weights.
        let w = SVector::<f64, 2>::new(x.motor_speed_rad_s, 0.0);
        let w = rk4_step(&w, dt_s, |s| {
            let i = motor::quasi_static_current_a(&self.p.motor, volts, s[0]);
            let (_, q) = self.thrust_torque(s[0], nu[0]);
            let dw = motor::speed_rate_rad_s2(
                &self.p.motor,
                self.inertia_motor_kg_m2,
                i,
                s[0],
                reflected_load_torque_n_m(
                    q,
                    s[0] / pp.gear_ratio,
                    pp.gear_ratio,
                    pp.gear_efficiency,
                ),
            );
            SVector::<f64, 2>::new(dw, volts * i)
        });
        x.motor_speed_rad_s = w[0];
        x.current_a = motor::quasi_static_current_a(&self.p.motor, volts, w[0]);
        let (thrust, torque) = self.thrust_torque(w[0], nu[0]);
        let s = self.rudder_servo.step(
            &mut x.rudder,
            self.rudder_command_rad(input, t_s),
            0.0,
            dt_s,
        );
        let delta = x
            .rudder
            .angle_rad
            .clamp(-self.max_rudder_rad, self.max_rudder_rad);
        FastOut {
            tau: Tau::new(
                (1.0 - pp.thrust_deduction) * thrust,
                0.0,
                0.0,
                -torque,
                0.0,
                0.0,
            ),
            aux: [thrust, delta, 0.0],
            power_w: w[1] / dt_s + s.mean_power_w,
        }
    }

    #[inline]
    fn tau(&self, nu: &Nu, avg: &FastOut) -> Tau {
        let pp = &self.p.propulsion;
        let rho = self.p.environment.water_density_kg_m3;
        let va = (1.0 - pp.wake_fraction) * nu[0];
        let rd = &self.p.rudder;
        let behind = pp.x_m.map_or(f64::INFINITY, |x| x - rd.x_m);
        let (vs, ds) = rudder::slipstream_at_m_s(va, avg.aux[0], pp.diameter_m, rho, behind);
        // The span inside the slipstream sees V(x); the rest sees the free stream.
        let inside = (ds / self.rudder_span_m).min(1.0);
        let lateral = nu[1] + rd.x_m * nu[5];
        let part = |area_m2: f64, inflow_m_s: f64| {
            rudder::lifting_surface_force(
                area_m2,
                rd.aspect_ratio,
                rd.x_m,
                rd.zero_lift_drag_coefficient,
                rd.oswald_efficiency,
                rho,
                self.stall_rad,
                avg.aux[1],
                inflow_m_s,
                lateral,
            )
        };
        let a = part(inside * rd.area_m2, vs);
        let b = part((1.0 - inside) * rd.area_m2, nu[0]);
        let f = [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
        // Cruciform stabiliser: the vertical pair sees v + x r, the horizontal pair w − x q.
        let st = &self.p.stabiliser;
        let fin = |lateral_m_s: f64| {
            rudder::lifting_surface_force(
                st.area_m2,
                st.aspect_ratio,
                st.x_m,
                self.p.rudder.zero_lift_drag_coefficient,
                self.p.rudder.oswald_efficiency,
                rho,
                self.stabiliser_stall_rad,
                0.0,
                nu[0],
                lateral_m_s,
            )
        };
        let g = fin(nu[1] + st.x_m * nu[5]);
        let h = fin(nu[2] - st.x_m * nu[4]);
        let mut t = avg.tau;
        t[0] += f[0] + g[0] + h[0];
        t[1] += f[1] + g[1];
        t[2] += h[1];
        t[4] -= st.x_m * h[1];
        t[5] += f[2] + g[2];
        t
    }

    fn channels(&self, x: &PropellerFast, input: &Input, t_s: f64) -> Channels {
        Channels {
            servo_cmd_rad: self
                .rudder_servo
                .clip_command(self.rudder_command_rad(input, t_s)),
            servo_rad: x.rudder.angle_rad,
            tip_y_m: 0.0,
            fin_angle_rad: x
                .rudder
                .angle_rad
                .clamp(-self.max_rudder_rad, self.max_rudder_rad),
            current_a: x.current_a,
            motor_speed_rad_s: x.motor_speed_rad_s,
        }
    }
}
