//! Position servo: DC motor (Seed eqs. 1–2) + reduction gearbox + PID position loop with
//! voltage saturation (docs/model.md §2.1 for the HS-5645MG tail servo, §5.4 for the HS-311
//! rudder servo).
//!
//! ```text
//!   e  = θ_cmd − θ_out,      θ_out = θ_m / N
//!   V  = sat_{±V_s}( K_p e + K_i ∫e dt − K_d θ̇_out )       (derivative on measurement)
//!   J_eq ω̇_m + b ω_m = K_t i − T_l,m,   J_eq = J_m + J_load / N²
//!   T_l,m = T_l / (N η_g) if T_l ω ≥ 0 (motor drives the load), η_g T_l / N otherwise
//! ```
//!
//! The slew-rate and bandwidth limits of the servo are not imposed anywhere: they follow from
//! the voltage saturation, the back-EMF and the load torque. Anti-windup is conditional
//! integration (the integrator holds while the output is saturated in the direction of the
//! error). The commanded angle is clipped to the mechanical travel.
//!
//! The gearbox loses power in the direction it flows ([`reflected_load_torque_n_m`]): the
//! load torque is divided by η_g when the motor drives the load and multiplied by η_g when the
//! load drives the motor (the tail springing back).
//!
//! Simplifications (docs/limitations.md): the servo's deadband and its digital update
//! rate are not modelled (the PID is continuous).

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::error::{check, in_range, non_negative, positive, ParamError};
use crate::math::rk4_step;
use crate::model::motor::{self, DcMotorParams};

/// PID gains of the position loop, referred to the output shaft.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain K_p (V/rad).
    pub kp_v_per_rad: f64,
    /// Integral gain K_i (V/(rad·s)).
    pub ki_v_per_rad_s: f64,
    /// Derivative gain K_d (V·s/rad), acting on the measured output speed.
    pub kd_v_s_per_rad: f64,
}

/// How Seed eq. (1) is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElectricalModel {
    /// i = (V − K_e ω)/R: the singular-perturbation limit L → 0 (default; see `motor`).
    #[default]
    QuasiStatic,
    /// The current is a state; needs an inner step well below L/R.
    Dynamic,
}

/// Parameters of a position servo, as written in a vehicle file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoParams {
    /// Motor constants (motor shaft).
    pub motor: DcMotorParams,
    /// Gear ratio N = motor speed / output speed (–).
    pub gear_ratio: f64,
    /// Gearbox efficiency η_g (–).
    pub gear_efficiency: f64,
    /// Supply voltage V_s, the saturation of the PID output (V).
    pub supply_voltage_v: f64,
    /// Inertia of everything the output shaft drives (horn, linkage, rudder), referred to the
    /// output shaft (kg·m²). A tendon vehicle derives it from its tail
    /// ([`crate::model::tail_mass`]) and its file leaves it out; `None` builds a servo with
    /// no load inertia.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_inertia_kg_m2: Option<f64>,
    /// Mechanical travel: commands are clipped to ±this (degrees, converted on load).
    pub travel_limit_deg: f64,
    /// PID gains of the position loop on the output-shaft angle error.
    pub pid: PidGains,
    /// Treatment of the electrical equation.
    #[serde(default)]
    pub electrical: ElectricalModel,
}

impl ServoParams {
    /// Checks every value; `prefix` is the key path of this table.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        self.motor.validate(&format!("{prefix}.motor"))?;
        positive(&format!("{prefix}.gear_ratio"), self.gear_ratio)?;
        in_range(
            &format!("{prefix}.gear_efficiency"),
            self.gear_efficiency,
            0.05,
            1.0,
        )?;
        positive(&format!("{prefix}.supply_voltage_v"), self.supply_voltage_v)?;
        if let Some(j) = self.load_inertia_kg_m2 {
            non_negative(&format!("{prefix}.load_inertia_kg_m2"), j)?;
        }
        in_range(
            &format!("{prefix}.travel_limit_deg"),
            self.travel_limit_deg,
            1.0,
            180.0,
        )?;
        non_negative(&format!("{prefix}.pid.kp_v_per_rad"), self.pid.kp_v_per_rad)?;
        non_negative(
            &format!("{prefix}.pid.ki_v_per_rad_s"),
            self.pid.ki_v_per_rad_s,
        )?;
        non_negative(
            &format!("{prefix}.pid.kd_v_s_per_rad"),
            self.pid.kd_v_s_per_rad,
        )?;
        check(
            self.electrical == ElectricalModel::QuasiStatic || self.motor.inductance_h > 0.0,
            &format!("{prefix}.motor.inductance_h"),
            self.motor.inductance_h,
            "must be positive when electrical = \"dynamic\"",
        )
    }

    /// Builds the runtime servo (degrees converted to radians here, once).
    #[must_use]
    pub fn build(&self) -> Servo {
        let j = self.motor.rotor_inertia_kg_m2
            + self.load_inertia_kg_m2.unwrap_or(0.0) / (self.gear_ratio * self.gear_ratio);
        let m = &self.motor;
        Servo {
            p: *self,
            travel_limit_rad: self.travel_limit_deg.to_radians(),
            inertia_motor_kg_m2: j,
            folded: Folded {
                a: m.torque_constant_n_m_per_a / (m.resistance_ohm * j),
                c: (m.torque_constant_n_m_per_a * m.back_emf_v_s_per_rad / m.resistance_ohm
                    + m.viscous_friction_n_m_s_per_rad)
                    / j,
                d: 1.0 / (self.gear_ratio * self.gear_efficiency * j),
                d_back: self.gear_efficiency / (self.gear_ratio * j),
                inv_n: 1.0 / self.gear_ratio,
                inv_r: 1.0 / m.resistance_ohm,
            },
        }
    }
}

/// Runtime servo model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Servo {
    /// Parameters as loaded.
    pub p: ServoParams,
    /// Command clip (rad).
    pub travel_limit_rad: f64,
    /// J_eq on the motor shaft (kg·m²).
    pub inertia_motor_kg_m2: f64,
    /// Seed eqs. (1)–(2) with i = (V − K_e ω)/R folded into ω̇ = a V − c ω − d T_l (hot path).
    folded: Folded,
}

/// Constants of the quasi-static servo equation ω̇_m = a V − c ω_m − d T_l,out:
/// a = K_t/(R J), c = (K_t K_e/R + b)/J, d = 1/(N η_g J) when the motor drives the load and
/// d_back = η_g/(N J) when the load drives the motor; 1/N and 1/R.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Folded {
    a: f64,
    c: f64,
    d: f64,
    d_back: f64,
    inv_n: f64,
    inv_r: f64,
}

/// Load torque at the output shaft reflected to the motor shaft through a gearbox of ratio
/// N and efficiency η, in the direction the power flows (N·m): T_l/(N η) when the motor
/// drives the load (T_l ω_out ≥ 0, the load resisting the motion), η T_l/N when the load
/// drives the motor (the friction of the gear mesh always takes power out of the flow;
/// docs/model.md §2.1).
#[inline]
#[must_use]
pub fn reflected_load_torque_n_m(
    load_out_n_m: f64,
    speed_out_rad_s: f64,
    gear_ratio: f64,
    efficiency: f64,
) -> f64 {
    if load_out_n_m * speed_out_rad_s >= 0.0 {
        load_out_n_m / (gear_ratio * efficiency)
    } else {
        load_out_n_m * efficiency / gear_ratio
    }
}

/// Servo state: output angle (rad), motor speed (rad/s), PID integral (rad·s), current (A;
/// a state only with the dynamic electrical model).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ServoState {
    /// Output-shaft angle θ_out (rad).
    pub angle_rad: f64,
    /// Motor-shaft speed ω_m (rad/s).
    pub motor_speed_rad_s: f64,
    /// ∫e dt of the PID (rad·s).
    pub integral_rad_s: f64,
    /// Motor current (A).
    pub current_a: f64,
}

/// Electrical quantities over one servo step (values at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ServoSample {
    /// Applied voltage (V).
    pub voltage_v: f64,
    /// Motor current (A).
    pub current_a: f64,
    /// Mean electrical power V·i over the step (W).
    pub mean_power_w: f64,
}

impl Servo {
    /// Output-shaft speed (rad/s).
    #[must_use]
    #[inline]
    pub fn output_speed_rad_s(&self, s: &ServoState) -> f64 {
        s.motor_speed_rad_s * self.folded.inv_n
    }

    /// Clips a command to the travel limit (rad).
    #[must_use]
    pub fn clip_command(&self, cmd_rad: f64) -> f64 {
        cmd_rad.clamp(-self.travel_limit_rad, self.travel_limit_rad)
    }

    /// PID voltage before and after saturation.
    #[inline]
    fn pid_voltage(
        &self,
        cmd_rad: f64,
        angle_rad: f64,
        speed_out: f64,
        integral: f64,
    ) -> (f64, f64) {
        let g = &self.p.pid;
        let e = cmd_rad - angle_rad;
        let raw = g.kp_v_per_rad * e + g.ki_v_per_rad_s * integral - g.kd_v_s_per_rad * speed_out;
        let vs = self.p.supply_voltage_v;
        (raw, raw.clamp(-vs, vs))
    }

    /// What both right-hand sides share, from θ_out, ω_m and ∫e: the output speed, the
    /// saturated PID voltage, the integrator's rate (0 while winding up against the
    /// saturation) and the folded load factor d for the direction the power flows.
    #[inline(always)]
    fn loop_terms(
        &self,
        angle_rad: f64,
        motor_speed_rad_s: f64,
        integral_rad_s: f64,
        cmd_rad: f64,
        load_torque_out_n_m: f64,
    ) -> (f64, f64, f64, f64) {
        let f = &self.folded;
        let speed_out = motor_speed_rad_s * f.inv_n;
        let (raw, v) = self.pid_voltage(cmd_rad, angle_rad, speed_out, integral_rad_s);
        let e = cmd_rad - angle_rad;
        let windup = (raw > v && e > 0.0) || (raw < v && e < 0.0);
        let d = if load_torque_out_n_m * motor_speed_rad_s >= 0.0 {
            f.d
        } else {
            f.d_back
        };
        (speed_out, v, if windup { 0.0 } else { e }, d)
    }

    /// Right-hand side on x = [θ_out, ω_m, ∫e, i].
    #[inline]
    fn rhs(&self, x: &SVector<f64, 5>, cmd_rad: f64, load_torque_out_n_m: f64) -> SVector<f64, 5> {
        let f = &self.folded;
        let (speed_out, v, de, d) = self.loop_terms(x[0], x[1], x[2], cmd_rad, load_torque_out_n_m);
        let (dw, di, i) = match self.p.electrical {
            ElectricalModel::QuasiStatic => (
                f.a * v - f.c * x[1] - d * load_torque_out_n_m,
                0.0,
                motor::quasi_static_current_a(&self.p.motor, v, x[1]),
            ),
            ElectricalModel::Dynamic => {
                let load_motor = reflected_load_torque_n_m(
                    load_torque_out_n_m,
                    speed_out,
                    self.p.gear_ratio,
                    self.p.gear_efficiency,
                );
                let dw = motor::speed_rate_rad_s2(
                    &self.p.motor,
                    self.inertia_motor_kg_m2,
                    x[3],
                    x[1],
                    load_motor,
                );
                (
                    dw,
                    motor::current_rate_a_s(&self.p.motor, v, x[3], x[1]),
                    x[3],
                )
            }
        };
        // x[4] is the electrical energy drawn, ∫ V i dt, integrated with the same RK4 weights.
        SVector::<f64, 5>::new(speed_out, dw, de, di, v * i)
    }

    /// Right-hand side of the quasi-static servo (Seed eqs. 1–2 with L di/dt = 0, folded as
    /// ω̇_m = a V − c ω_m − d T_l) on x = [θ_out, ω_m, ∫e, ∫V i dt]: the same arithmetic as
    /// [`Servo::rhs`] without the current state, whose rate is zero here. The hot path of
    /// the tendon vehicle's fast loop.
    #[inline(always)]
    fn rhs_quasi_static(
        &self,
        x: &SVector<f64, 4>,
        cmd_rad: f64,
        load_torque_out_n_m: f64,
    ) -> SVector<f64, 4> {
        let f = &self.folded;
        let (speed_out, v, de, d) = self.loop_terms(x[0], x[1], x[2], cmd_rad, load_torque_out_n_m);
        let dw = f.a * v - f.c * x[1] - d * load_torque_out_n_m;
        // Seed eq. (1) with L di/dt = 0, i = (V − K_e ω)/R.
        let i = (v - self.p.motor.back_emf_v_s_per_rad * x[1]) * f.inv_r;
        SVector::<f64, 4>::new(speed_out, dw, de, v * i)
    }

    /// Advances the servo by `dt_s` with the command and the output-side load torque held
    /// (zero-order hold), by one RK4 step. The sample's power is the mean over the step.
    #[inline]
    pub fn step(
        &self,
        s: &mut ServoState,
        cmd_rad: f64,
        load_torque_out_n_m: f64,
        dt_s: f64,
    ) -> ServoSample {
        let cmd = self.clip_command(cmd_rad);
        if self.p.electrical == ElectricalModel::QuasiStatic {
            // The current is not a state: integrate the other four (elementwise the same
            // operations as the five-state form, so the same numbers to the bit).
            let x = SVector::<f64, 4>::new(s.angle_rad, s.motor_speed_rad_s, s.integral_rad_s, 0.0);
            let x = rk4_step(&x, dt_s, |y| {
                self.rhs_quasi_static(y, cmd, load_torque_out_n_m)
            });
            s.angle_rad = x[0];
            s.motor_speed_rad_s = x[1];
            s.integral_rad_s = x[2];
            let (_, v) = self.pid_voltage(cmd, x[0], x[1] * self.folded.inv_n, x[2]);
            s.current_a = motor::quasi_static_current_a(&self.p.motor, v, x[1]);
            return ServoSample {
                voltage_v: v,
                current_a: s.current_a,
                mean_power_w: x[3] / dt_s,
            };
        }
        let x = SVector::<f64, 5>::new(
            s.angle_rad,
            s.motor_speed_rad_s,
            s.integral_rad_s,
            s.current_a,
            0.0,
        );
        let x = rk4_step(&x, dt_s, |y| self.rhs(y, cmd, load_torque_out_n_m));
        s.angle_rad = x[0];
        s.motor_speed_rad_s = x[1];
        s.integral_rad_s = x[2];
        let (_, v) = self.pid_voltage(cmd, x[0], x[1] * self.folded.inv_n, x[2]);
        s.current_a = match self.p.electrical {
            ElectricalModel::QuasiStatic => motor::quasi_static_current_a(&self.p.motor, v, x[1]),
            ElectricalModel::Dynamic => x[3],
        };
        ServoSample {
            voltage_v: v,
            current_a: s.current_a,
            mean_power_w: x[4] / dt_s,
        }
    }

    /// No-load output speed at the supply voltage (rad/s).
    #[must_use]
    pub fn no_load_output_speed_rad_s(&self) -> f64 {
        self.p.motor.no_load_speed_rad_s(self.p.supply_voltage_v) / self.p.gear_ratio
    }

    /// Stall torque at the output at the supply voltage (N·m): K_t (V/R) N η_g.
    #[must_use]
    pub fn stall_output_torque_n_m(&self) -> f64 {
        self.p.motor.stall_torque_n_m(self.p.supply_voltage_v)
            * self.p.gear_ratio
            * self.p.gear_efficiency
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// HS-5645MG estimate of docs/model.md §2.1 (the values of `data/vehicles/tendon.toml`).
    pub(crate) fn hs5645() -> ServoParams {
        ServoParams {
            motor: DcMotorParams {
                resistance_ohm: 3.0,
                inductance_h: 0.5e-3,
                back_emf_v_s_per_rad: 4.27e-3,
                torque_constant_n_m_per_a: 4.27e-3,
                rotor_inertia_kg_m2: 1e-7,
                viscous_friction_n_m_s_per_rad: 3e-7,
            },
            gear_ratio: 230.0,
            gear_efficiency: 0.6,
            supply_voltage_v: 6.0,
            load_inertia_kg_m2: Some(0.0),
            travel_limit_deg: 90.0,
            pid: PidGains {
                kp_v_per_rad: 90.0,
                ki_v_per_rad_s: 0.0,
                kd_v_s_per_rad: 1.0,
            },
            electrical: ElectricalModel::QuasiStatic,
        }
    }

    fn run(servo: &Servo, cmd_rad: f64, dt_s: f64, t_s: f64) -> (ServoState, f64) {
        let mut s = ServoState::default();
        let mut peak = 0.0f64;
        for _ in 0..(t_s / dt_s).round() as usize {
            servo.step(&mut s, cmd_rad, 0.0, dt_s);
            peak = peak.max(servo.output_speed_rad_s(&s));
        }
        (s, peak)
    }

    #[test]
    fn no_load_slew_matches_the_datasheet_at_six_volts() {
        // Datasheet: 0.18 s/60° at 6 V = 333 °/s. A large step keeps the loop saturated long
        // enough (≫ the 15 ms mechanical time constant) to reach the no-load speed; the motor
        // constants are rounded estimates, so accept 3 %.
        let servo = hs5645().build();
        let (_, peak) = run(&servo, 80f64.to_radians(), 1e-4, 0.3);
        assert_relative_eq!(peak.to_degrees(), 333.0, max_relative = 0.03);
        assert_relative_eq!(servo.stall_output_torque_n_m(), 1.187, max_relative = 0.03);
    }

    #[test]
    fn saturated_servo_reaches_the_analytic_no_load_speed() {
        // With no position feedback reachable (huge command) the motor runs at V_s and must
        // settle at V/(K_e + R b/K_t) / N; after 0.5 s (≈ 30 time constants) and RK4 at 0.1 ms:
        // 1e-6.
        let mut p = hs5645();
        p.travel_limit_deg = 180.0;
        let servo = p.build();
        let (s, _) = run(&servo, 3.0, 1e-4, 0.5);
        assert_relative_eq!(
            servo.output_speed_rad_s(&s),
            servo.no_load_output_speed_rad_s(),
            max_relative = 1e-6
        );
    }

    #[test]
    fn quasi_static_current_matches_the_dynamic_electrical_model() {
        // L/R = 0.17 ms against a ≈ 15 ms mechanical time constant: the reduction must change
        // the ±30° step response by well under 1 % of the step.
        let p = hs5645();
        let qs = p.build();
        let mut pd = p;
        pd.electrical = ElectricalModel::Dynamic;
        let dy = pd.build();
        let (mut a, mut b) = (ServoState::default(), ServoState::default());
        let cmd = 30f64.to_radians();
        let mut max_diff = 0.0f64;
        for _ in 0..15_000 {
            qs.step(&mut a, cmd, 0.0, 2e-5);
            dy.step(&mut b, cmd, 0.0, 2e-5);
            max_diff = max_diff.max((a.angle_rad - b.angle_rad).abs());
        }
        assert!(max_diff < 0.01 * cmd, "max difference {} rad", max_diff);
        assert_relative_eq!(a.angle_rad, cmd, max_relative = 0.01);
    }

    #[test]
    fn folded_hot_path_equals_the_two_motor_equations() {
        // ω̇ = a V − c ω − d T_l must be eqs. (1)–(2) with L di/dt = 0, to round-off.
        let p = hs5645();
        let servo = p.build();
        for (v, w, tl) in [
            (6.0, 0.0, 0.0),
            (-3.0, 800.0, 0.4),
            (1.5, -1200.0, -0.9),
            (2.0, 900.0, -0.5),
            (-1.0, -700.0, 0.3),
        ] {
            let i = motor::quasi_static_current_a(&p.motor, v, w);
            let reference = motor::speed_rate_rad_s2(
                &p.motor,
                servo.inertia_motor_kg_m2,
                i,
                w,
                reflected_load_torque_n_m(tl, w / p.gear_ratio, p.gear_ratio, p.gear_efficiency),
            );
            let f = &servo.folded;
            let d = if tl * w >= 0.0 { f.d } else { f.d_back };
            assert_relative_eq!(
                f.a * v - f.c * w - d * tl,
                reference,
                max_relative = 1e-12,
                epsilon = 1e-6
            );
        }
    }

    #[test]
    fn the_gearbox_loses_power_in_the_direction_it_flows() {
        // Whichever side drives, the receiving shaft gets η times the power of the giving
        // shaft (exact, so to round-off).
        let (n, eta) = (230.0, 0.6);
        let (w_out, t_l) = (2.0, 0.5);
        let t_m = reflected_load_torque_n_m(t_l, w_out, n, eta);
        assert_relative_eq!(t_l * w_out, eta * t_m * (w_out * n), max_relative = 1e-12);
        let t_m = reflected_load_torque_n_m(-t_l, w_out, n, eta);
        assert_relative_eq!(-t_m * (w_out * n), eta * t_l * w_out, max_relative = 1e-12);
        // η = 1 is lossless in both directions.
        assert_relative_eq!(reflected_load_torque_n_m(-t_l, w_out, n, 1.0), -t_l / n);
    }

    #[test]
    fn command_is_clipped_to_the_travel() {
        let mut p = hs5645();
        p.travel_limit_deg = 45.0;
        let servo = p.build();
        let (s, _) = run(&servo, 1.5, 1e-4, 0.6);
        assert_relative_eq!(s.angle_rad, 45f64.to_radians(), max_relative = 1e-3);
    }
}
