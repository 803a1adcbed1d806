//! The tendon-drive RoboSalmon (Seed §2): servo → tendon → D-H tail → Lighthill and resistive
//! forces → hull.
//!
//! Turning is by offsetting the centreline of the tail beat (Seed §2.1.4, Fig. 6): the servo
//! command is φ(t) = φ₀ + φ_a sin(2πft) with φ₀ = steer × `max_offset_deg`. The offset and the
//! amplitude share the servo's travel, so the amplitude is reduced to φ_a = min(`amplitude_deg`,
//! travel − |φ₀|) and the stroke stays symmetric about the offset centreline (docs/model.md §2.2).
//! The force is the instantaneous Lighthill force of the oscillating, offset tail, so the
//! thrust acting "along the altered centreline" emerges rather than being imposed (§2.5).
//!
//! The trailing-edge velocity includes the vehicle's own motion,
//! V = (u − r y_te + ẋ_rel, v + r x_te + ẏ_rel), and the force acts at the trailing edge
//! (yaw moment N = x_te F_y − y_te F_x). Each link and strip of the fin takes a resistive normal
//! force at its own velocity ([`tail_resistive`]). The servo is loaded by the generalised force
//! of all of them on the uniform bend (virtual work: the mean of the joint moments), carried by
//! whichever tendon is taut (`tendon.rs`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{in_range, positive, ParamError};
use crate::math::{self, Nu, Tau};
use crate::model::hull::{Environment, Hull, HullParams, PartMass, Strip};
use crate::model::lighthill;
use crate::model::servo::{Servo, ServoParams, ServoState};
use crate::model::tail::{self, TailParams};
use crate::model::tail_mass::{self, TailMass};
use crate::model::tail_resistive::{self, ResistiveCoefficients, TailLoads};
use crate::model::tendon::{self, TendonParams};
use crate::model::vehicle::{average_substeps, Channels, FastOut, Input, Vehicle};

/// Lighthill thrust and the fin's and tail's drag constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinThrustParams {
    /// Shape factor β of the trailing-edge virtual mass m = β(π/4)ρs² (–).
    pub lighthill_beta: f64,
    /// Normal-force (cross-flow) drag coefficient C_D,fin of the caudal fin's plate, on its
    /// planform and its own normal velocity ([`tail_resistive`]; docs/model.md §2.4.6) (–).
    pub fin_drag_coefficient: f64,
    /// Skin-friction coefficient C_f of the jointed tail on its wetted area (both sides of
    /// the links), for its axial drag X = −½ρ C_f S_wet |u| u (–); 0 for none.
    #[serde(default)]
    pub tail_skin_friction_coefficient: f64,
}

/// The drive limits: the "maximum input" of the Seed's manoeuvres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TendonDrive {
    /// Tail-beat frequency at full throttle (Hz; Seed: ≈ 1 Hz).
    pub max_tail_freq_hz: f64,
    /// Servo-arm amplitude of the tail beat (degrees; Seed: ±45°).
    pub amplitude_deg: f64,
    /// Servo-arm centreline offset at full steer (degrees).
    pub max_offset_deg: f64,
    /// Servo-arm neutral error (degrees): a constant centreline offset added to every
    /// command, as a servo horn centred one spline tooth off gives. 0 for a vehicle trimmed
    /// to run straight; the zig-zag and turn validity checks see a non-zero trim as a heading
    /// drift during the approach.
    #[serde(default)]
    pub trim_deg: f64,
}

/// Everything that defines a tendon-drive vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TendonVehicleParams {
    /// The water: its density ρ enters the hull's displaced mass, added mass and drag
    /// (docs/model.md §0).
    pub environment: Environment,
    /// Hull geometry, masses and hydrodynamic coefficients shared with the propeller vehicle.
    pub hull: HullParams,
    /// Tail servo (HS-5645MG).
    pub servo: ServoParams,
    /// Servo-arm radius and tendon offset that turn the arm angle into the tail bend
    /// (docs/model.md §2.2).
    pub tendon: TendonParams,
    /// Tail and fin geometry.
    pub tail: TailParams,
    /// Thrust and fin drag.
    pub thrust: FinThrustParams,
    /// Tail-beat frequency, amplitude and steering offset at full input (the Seed's "maximum
    /// input").
    pub drive: TendonDrive,
    /// The vehicle's own parts inside the hull's mass budget (the tail servo); the tail's
    /// links and fin join them from `tail` ([`tail_mass`]).
    #[serde(default)]
    pub parts: BTreeMap<String, PartMass>,
}

/// Runtime tendon-drive vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct TendonVehicle {
    /// Parameters as loaded.
    pub p: TendonVehicleParams,
    /// Hull with the tail's added mass and cross-flow strips.
    pub hull: Hull,
    /// The built tail servo (HS-5645MG) that drives the tendons, its load inertia the tail's.
    pub servo: Servo,
    /// The tail's mass distribution, derived from its geometry and mass.
    pub tail_mass: TailMass,
    /// Body x of joint 1 (m): the stern of the hull.
    pub root_x_m: f64,
    /// Trailing-edge virtual mass per length (kg/m).
    pub virtual_mass_kg_per_m: f64,
    /// ½ ρ C_D h Δl of each link and fin strip, for the resistive forces.
    pub resistive: ResistiveCoefficients,
    /// Whether the hull also takes the integral terms of Lighthill's theory for the tail's own
    /// motion, −dG/dt with G its fluid momentum alongside the tail (over each fast sub-step
    /// −ΔG/Δt in body axes, so that their impulse there is exactly ΔG, plus the rotating
    /// frame's ω × G and v × G of Kirchhoff's equations; the servo's load does not include
    /// them).
    /// Off in every shipped vehicle, as in the Seed's tail-tip model; a test turns it on to
    /// measure what dropping them costs at a zig-zag's switch (docs/model.md §2.4.1).
    pub integral_terms: bool,
    /// ½ ρ C_f S_wet of the jointed tail (kg/m).
    pub tail_drag_kg_per_m: f64,
    amplitude_rad: f64,
    max_offset_rad: f64,
    trim_rad: f64,
    /// 1/(2n b_t) (1/m): sin(Θ/2n) = ΔL/(2n b_t) by a product.
    inv_chord_length_per_m: f64,
    /// r / b_t (–), of the transmission ratio dΘ/dφ.
    arm_over_offset: f64,
}

/// Strips of the tail (one per link, depth tapering root → peduncle) and of the fin
/// ([`tail::FIN_STRIPS`], depth tapering peduncle → span), on the straight tail, for the hull's
/// added mass: the links with their section factor (blunt rectangular sections), the fin with
/// Lighthill's β, the same shape factor as its trailing-edge virtual mass (one fin, one factor;
/// docs/model.md §2.4). Their drag is not the hull's: every section's drag is the resistive
/// force at its own velocity on the bent, moving tail, computed in the fast loop
/// ([`tail_resistive`]).
#[must_use]
pub fn tail_strips(t: &TailParams, beta: f64, root_x_m: f64) -> Vec<Strip> {
    let mut s = Vec::with_capacity(t.joints + tail::FIN_STRIPS);
    let n = t.joints as f64;
    for k in 0..t.joints {
        s.push(Strip {
            x_m: root_x_m - (k as f64 + 0.5) * t.link_length_m,
            depth_m: t.link_depth_m((k as f64 + 0.5) / n),
            length_m: t.link_length_m,
            added_mass_factor: t.section_added_mass_factor,
        });
    }
    let x_hinge = root_x_m - t.jointed_length_m();
    let m = tail::FIN_STRIPS as f64;
    let dc = t.fin_chord_m / m;
    for k in 0..tail::FIN_STRIPS {
        s.push(Strip {
            x_m: x_hinge - (k as f64 + 0.5) * dc,
            depth_m: t.fin_depth_m((k as f64 + 0.5) / m),
            length_m: dc,
            added_mass_factor: beta,
        });
    }
    s
}

impl TendonVehicleParams {
    /// Validates everything and builds the runtime vehicle (degrees → radians here, once).
    ///
    /// # Errors
    /// The first failing rule, by key path.
    pub fn build(&self) -> Result<TendonVehicle, ParamError> {
        self.hull.validate()?;
        self.servo.validate("servo")?;
        self.tendon.validate("tendon")?;
        self.tail.validate("tail", 2.0 * self.hull.semi_major_m)?;
        in_range(
            "thrust.lighthill_beta",
            self.thrust.lighthill_beta,
            0.0,
            2.0,
        )?;
        in_range(
            "thrust.fin_drag_coefficient",
            self.thrust.fin_drag_coefficient,
            0.0,
            5.0,
        )?;
        in_range(
            "thrust.tail_skin_friction_coefficient",
            self.thrust.tail_skin_friction_coefficient,
            0.0,
            1.0,
        )?;
        for (name, part) in &self.parts {
            part.validate(&format!("parts.{name}"))?;
        }
        positive("drive.max_tail_freq_hz", self.drive.max_tail_freq_hz)?;
        in_range(
            "drive.max_tail_freq_hz",
            self.drive.max_tail_freq_hz,
            0.0,
            20.0,
        )?;
        in_range(
            "drive.amplitude_deg",
            self.drive.amplitude_deg,
            0.0,
            self.servo.travel_limit_deg,
        )?;
        in_range(
            "drive.max_offset_deg",
            self.drive.max_offset_deg,
            0.0,
            self.servo.travel_limit_deg,
        )?;
        in_range(
            "drive.trim_deg",
            self.drive.trim_deg,
            -self.drive.max_offset_deg,
            self.drive.max_offset_deg,
        )?;
        if self.parts.contains_key("tail") {
            return Err(ParamError {
                key: "parts.tail".into(),
                value: "(a table)".into(),
                reason: "the tail's mass is `tail.mass_kg`; its centroid, length and inertia are derived from the tail's geometry: move mass_kg there and drop x_m and length_m".into(),
            });
        }
        let root_x_m = -self.hull.semi_major_m;
        let strips = tail_strips(&self.tail, self.thrust.lighthill_beta, root_x_m);
        let tail_mass = tail_mass::tail_mass(&self.tail, root_x_m)?;
        let mut parts: Vec<PartMass> = self.parts.values().copied().collect();
        parts.extend(tail_mass.parts);
        let mut servo = self.servo;
        servo.load_inertia_kg_m2 = Some(tail_mass::reflected_load_inertia_kg_m2(
            tail_mass.bend_inertia_kg_m2,
            self.tendon.arm_radius_m,
            self.tendon.offset_m,
        ));
        let hull = Hull::build(&self.hull, &self.environment, &strips, &parts)?;
        let rho = self.environment.water_density_kg_m3;
        // Both sides of the links.
        let wetted_m2: f64 = 2.0
            * strips[..self.tail.joints]
                .iter()
                .map(|s| s.depth_m * s.length_m)
                .sum::<f64>();
        Ok(TendonVehicle {
            p: self.clone(),
            hull,
            servo: servo.build(),
            tail_mass,
            root_x_m,
            virtual_mass_kg_per_m: lighthill::virtual_mass_kg_per_m(
                rho,
                self.tail.fin_span_m,
                self.thrust.lighthill_beta,
            ),
            resistive: ResistiveCoefficients::new(
                &self.tail,
                rho,
                self.thrust.fin_drag_coefficient,
                self.thrust.lighthill_beta,
            ),
            integral_terms: false,
            tail_drag_kg_per_m: 0.5 * rho * self.thrust.tail_skin_friction_coefficient * wetted_m2,
            amplitude_rad: self.drive.amplitude_deg.to_radians(),
            max_offset_rad: self.drive.max_offset_deg.to_radians(),
            trim_rad: self.drive.trim_deg.to_radians(),
            inv_chord_length_per_m: 1.0 / (2.0 * self.tail.joints as f64 * self.tendon.offset_m),
            arm_over_offset: self.tendon.arm_radius_m / self.tendon.offset_m,
        })
    }
}

/// Tail state derived from the servo: arm cosine and trailing-edge kinematics (the bend Θ
/// is `tip.angle_rad`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailState {
    /// cos φ of the servo arm.
    pub cos_arm: f64,
    /// sin(Θ/2n), half a joint angle (the tendon's chord relation).
    pub sin_half_joint: f64,
    /// Trailing-edge position, angle and velocities in body axes, relative to the hull.
    pub tip: tail::TipKinematics,
}

/// The tendon vehicle's fast state: the servo, and the tail kinematics of that servo state,
/// computed once after each servo step for both the next sub-step's force and the record
/// (`None` until the first sub-step, or for a state made by `Default`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TendonFast {
    /// The tail servo's state.
    pub servo: ServoState,
    /// Tail kinematics of `servo`.
    pub tail: Option<TailState>,
}

impl TendonVehicle {
    /// Servo-arm command of the tail-beat pattern at time `t_s` (rad).
    #[must_use]
    pub fn servo_command_rad(&self, input: &Input, t_s: f64) -> f64 {
        let f = input.throttle.clamp(0.0, 1.0) * self.p.drive.max_tail_freq_hz;
        self.servo_command_from_sine(input, t_s, (2.0 * std::f64::consts::PI * f * t_s).sin())
    }

    /// [`TendonVehicle::servo_command_rad`] given sin(2πft) of the beat (the fast loop
    /// advances the beat's sine and cosine by a rotation instead of calling `sin`).
    #[inline]
    #[must_use]
    pub fn servo_command_from_sine(&self, input: &Input, t_s: f64, sin_beat: f64) -> f64 {
        if let Some(a) = input.servo_rad {
            return a;
        }
        let offset = input.steer_at(t_s).clamp(-1.0, 1.0) * self.max_offset_rad + self.trim_rad;
        let amp = self
            .amplitude_rad
            .min(self.servo.travel_limit_rad - offset.abs())
            .max(0.0);
        offset + amp * sin_beat
    }

    /// Tail kinematics for servo state `s`: one [`math::sin_cos`] and one [`math::asin`]. The half-joint angle
    /// comes straight from the chord relation sin(Θ/2n) = ΔL/(2n b_t) (`tendon.rs`).
    #[inline]
    #[must_use]
    pub fn tail_state(&self, s: &ServoState) -> TailState {
        let (r, n) = (self.p.tendon.arm_radius_m, self.p.tail.joints);
        let (sin_arm, cos_arm) = math::sin_cos(s.angle_rad);
        // tendon::half_joint_sin and tendon::bend_per_arm_angle with their constant
        // divisions folded into products.
        let sh = (r * sin_arm * self.inv_chord_length_per_m).clamp(-1.0, 1.0);
        let ch = (1.0 - sh * sh).sqrt();
        let bend = 2.0 * n as f64 * math::asin(sh);
        let rate = self.arm_over_offset * cos_arm / ch * self.servo.output_speed_rad_s(s);
        TailState {
            cos_arm,
            sin_half_joint: sh,
            tip: tail::uniform_bend_tip_from_half_joint(
                &self.p.tail,
                self.root_x_m,
                bend,
                sh,
                ch,
                rate,
            ),
        }
    }

    /// The cached tail state of `x`, or computed when there is none yet.
    #[inline]
    fn cached_tail(&self, x: &TendonFast) -> TailState {
        match x.tail {
            Some(t) => t,
            None => self.tail_state(&x.servo),
        }
    }

    /// The water's forces on the tail in state `ts` on a vehicle moving at `nu`, and the
    /// servo torque that holds them through the taut tendon.
    #[inline]
    #[must_use]
    pub fn tail_forces(&self, ts: &TailState, nu: &Nu) -> TailForces {
        let tip = ts.tip;
        let (u, v, r) = (nu[0], nu[1], nu[5]);
        let resistive = tail_resistive::resistive_loads::<false>(
            &self.p.tail,
            &self.resistive,
            self.root_x_m,
            ts.sin_half_joint,
            tip.cos_half_joint,
            tip.angle_rate_rad_s,
            [u, v, r],
        );
        let vx = u - r * tip.y_m + tip.vx_m_s;
        let vy = v + r * tip.x_m + tip.vy_m_s;
        let reactive = lighthill::reactive_force_n(
            self.virtual_mass_kg_per_m,
            vx,
            vy,
            tip.sin_angle,
            tip.cos_angle,
        );
        // Virtual work of a uniform bend: the tendon holds Q_Θ = Σ F · ∂p/∂Θ, the mean of the
        // joint moments, against the bend (docs/model.md §2.2).
        let j = resistive.tip_bend_jacobian_m;
        let bend_force = reactive[0] * j[0] + reactive[1] * j[1] + resistive.bend_force_n_m;
        let (port, stbd) =
            tendon::tensions_n(-bend_force, self.p.tendon.offset_m, tip.cos_half_joint);
        TailForces {
            reactive_n: reactive,
            resistive,
            bend_force_n_m: bend_force,
            servo_load_torque_n_m: tendon::servo_load_torque_n_m(
                self.p.tendon.arm_radius_m,
                ts.cos_arm,
                port,
                stbd,
            ),
        }
    }

    /// One fast sub-step given the servo command: the tail's forces in the tail state at the
    /// start of the step load the servo through the taut tendon (held over the step), then the
    /// servo advances and the tail state of its new angle is cached.
    #[inline]
    fn fast_step_with_command(
        &self,
        x: &mut TendonFast,
        cmd_rad: f64,
        nu: &Nu,
        dt_s: f64,
    ) -> FastOut {
        let ts = self.cached_tail(x);
        let tip = ts.tip;
        let f = self.tail_forces(&ts, nu);
        let e = self
            .servo
            .step(&mut x.servo, cmd_rad, f.servo_load_torque_n_m, dt_s);
        let next = self.tail_state(&x.servo);
        x.tail = Some(next);
        let (fr, rs) = (f.reactive_n, f.resistive);
        let mut tau = Tau::new(
            fr[0] + rs.force_x_n,
            fr[1] + rs.force_y_n,
            0.0,
            0.0,
            0.0,
            tip.x_m * fr[1] - tip.y_m * fr[0] + rs.yaw_moment_n_m,
        );
        if self.integral_terms {
            let g = |t: &TailState| {
                tail_resistive::own_fluid_momentum(
                    &self.p.tail,
                    &self.resistive,
                    self.root_x_m,
                    t.sin_half_joint,
                    t.tip.cos_half_joint,
                    t.tip.angle_rate_rad_s,
                )
            };
            let (g0, g1) = (g(&ts), g(&next));
            // Kirchhoff's equations for the momentum G in the rotating body frame: the force
            // −(dG/dt + ω × G), the moment −(dH/dt + v × G), at the step's mean G.
            let (gx, gy) = (0.5 * (g0[0] + g1[0]), 0.5 * (g0[1] + g1[1]));
            let (u, v, r) = (nu[0], nu[1], nu[5]);
            tau[0] -= (g1[0] - g0[0]) / dt_s - r * gy;
            tau[1] -= (g1[1] - g0[1]) / dt_s + r * gx;
            tau[5] -= (g1[2] - g0[2]) / dt_s + (u * gy - v * gx);
        }
        FastOut {
            tau,
            aux: [0.0; 3],
            power_w: e.mean_power_w,
        }
    }
}

/// The water's forces on the tail at one instant ([`TendonVehicle::tail_forces`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailForces {
    /// Lighthill's reactive force at the trailing edge [F_x, F_y] (N, body axes).
    pub reactive_n: [f64; 2],
    /// The links' and fin's resistive loads.
    pub resistive: TailLoads,
    /// Generalised force of both on the bend Θ (N·m; positive: bending to starboard).
    pub bend_force_n_m: f64,
    /// Load torque on the servo's output shaft (N·m), opposing positive φ when the
    /// starboard tendon is taut.
    pub servo_load_torque_n_m: f64,
}

impl Vehicle for TendonVehicle {
    type Fast = TendonFast;

    fn hull(&self) -> &Hull {
        &self.hull
    }

    #[inline]
    fn fast_step(
        &self,
        x: &mut TendonFast,
        input: &Input,
        t_s: f64,
        nu: &Nu,
        dt_s: f64,
    ) -> FastOut {
        let cmd = self.servo_command_rad(input, t_s);
        self.fast_step_with_command(x, cmd, nu, dt_s)
    }

    /// The sub-steps of one vehicle step with the beat's sine advanced by a rotation:
    /// sin(ω(t + (j+1)h)) = sin(ω(t + jh)) cos ωh + cos(ω(t + jh)) sin ωh, two `sin_cos`
    /// per vehicle step instead of one `sin` per sub-step (the same command to round-off,
    /// ≈ 1e-16 rad per sub-step).
    #[inline]
    fn fast_loop(
        &self,
        x: &mut TendonFast,
        input: &Input,
        t_s: f64,
        nu: &Nu,
        nu_slope: &Nu,
        dt_s: f64,
        substeps: usize,
    ) -> FastOut {
        let f = input.throttle.clamp(0.0, 1.0) * self.p.drive.max_tail_freq_hz;
        let w = 2.0 * std::f64::consts::PI * f;
        let (mut sb, mut cb) = math::sin_cos(w * t_s);
        let (sh, ch) = math::sin_cos(w * dt_s);
        average_substeps(t_s, nu, nu_slope, dt_s, substeps, |t_j, nu_j| {
            let cmd = self.servo_command_from_sine(input, t_j, sb);
            let o = self.fast_step_with_command(x, cmd, nu_j, dt_s);
            let sn = sb * ch + cb * sh;
            cb = cb * ch - sb * sh;
            sb = sn;
            o
        })
    }

    #[inline]
    fn tau(&self, nu: &Nu, avg: &FastOut) -> Tau {
        let u = nu[0];
        let mut t = avg.tau;
        t[0] -= self.tail_drag_kg_per_m * u.abs() * u;
        t
    }

    fn oscillation_period_s(&self, throttle: f64) -> Option<f64> {
        let f = throttle.clamp(0.0, 1.0) * self.p.drive.max_tail_freq_hz;
        (f > 0.0).then(|| 1.0 / f)
    }

    fn channels(&self, x: &TendonFast, input: &Input, t_s: f64) -> Channels {
        let ts = self.cached_tail(x);
        Channels {
            servo_cmd_rad: self.servo.clip_command(self.servo_command_rad(input, t_s)),
            servo_rad: x.servo.angle_rad,
            tip_y_m: ts.tip.y_m,
            fin_angle_rad: ts.tip.angle_rad,
            current_a: x.servo.current_a,
            motor_speed_rad_s: x.servo.motor_speed_rad_s,
        }
    }
}
