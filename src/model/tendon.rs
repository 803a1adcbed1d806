//! Tendon transmission from the servo arm to the tail joints (Seed §2.1.2, docs/model.md §2.2).
//!
//! Geometry ("double horn, tendons parallel to the body axis", docs/model.md §2.2 model 1): the
//! arm of radius r carries one tendon on each side; turning the arm by φ shortens one tendon by
//!
//! ```text
//!   ΔL(φ) = r sin φ
//! ```
//!
//! and lets the other pay out by the same amount. Each tendon runs at lateral offset b_t from
//! the joint axes, so a joint bent by θ_i shortens it by the chord 2 b_t sin(θ_i/2). With equal
//! joint stiffness the bend spreads uniformly over the n joints (θ_i = Θ/n), so
//!
//! ```text
//!   ΔL = 2 n b_t sin(Θ / 2n)   ⇒   Θ = 2n asin(ΔL / (2 n b_t))  (≈ ΔL/b_t for small Θ)
//! ```
//!
//! Loads, by virtual work: a tail moment M (about the joints, positive bending to starboard)
//! needs tendon tension F = M / (dΔL/dΘ) = M / (b_t cos(Θ/2n)) on the side that pulls that way.
//! A tendon cannot push: the other side is slack and carries nothing. The servo then feels
//! T_l = r cos φ (F_stbd − F_port).

use serde::{Deserialize, Serialize};

use crate::error::{positive, ParamError};

/// Tendon-drive geometry: the servo arm that pulls the two tendons (docs/model.md §2.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TendonParams {
    /// Servo-arm radius r at the tendon attachment (m).
    pub arm_radius_m: f64,
    /// Lateral offset b_t of each tendon from the joint axes (m).
    pub offset_m: f64,
}

impl TendonParams {
    /// Checks the geometry.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        positive(&format!("{prefix}.arm_radius_m"), self.arm_radius_m)?;
        positive(&format!("{prefix}.offset_m"), self.offset_m)
    }
}

/// Tendon displacement ΔL (m) of the starboard tendon for arm angle φ (rad).
#[must_use]
pub fn displacement_m(arm_radius_m: f64, arm_angle_rad: f64) -> f64 {
    arm_radius_m * arm_angle_rad.sin()
}

/// sin(θ_i/2) = ΔL/(2n b_t), clamped at ±1 (the tail folded to its geometric limit).
#[inline]
#[must_use]
pub fn half_joint_sin(displacement_m: f64, offset_m: f64, n_joints: usize) -> f64 {
    (displacement_m / (2.0 * n_joints as f64 * offset_m)).clamp(-1.0, 1.0)
}

/// Total tail bend Θ = Σθ_i = 2n asin(ΔL/(2n b_t)) (rad) over `n_joints` joints.
#[must_use]
pub fn total_bend_rad(displacement_m: f64, offset_m: f64, n_joints: usize) -> f64 {
    2.0 * n_joints as f64 * half_joint_sin(displacement_m, offset_m, n_joints).asin()
}

/// dΘ/dφ = r cos φ / (b_t cos(Θ/2n)), the transmission ratio from arm angle to total bend
/// (–), from the cosines of the arm angle and of half a joint angle.
#[must_use]
pub fn bend_per_arm_angle(
    arm_radius_m: f64,
    offset_m: f64,
    cos_arm: f64,
    cos_half_joint: f64,
) -> f64 {
    arm_radius_m * cos_arm / (offset_m * cos_half_joint)
}

/// cos(θ_i/2) = cos(Θ/2n), the chord factor of each joint (–).
#[must_use]
pub fn half_joint_cos(bend_rad: f64, n_joints: usize) -> f64 {
    (bend_rad / (2.0 * n_joints as f64)).cos()
}

/// Tendon tensions (port, starboard) in N that hold a tail moment `moment_n_m` (positive:
/// bending the tail to starboard), F = M / (b_t cos(Θ/2n)). The slack side carries no load.
#[must_use]
pub fn tensions_n(moment_n_m: f64, offset_m: f64, cos_half_joint: f64) -> (f64, f64) {
    let f = moment_n_m / (offset_m * cos_half_joint);
    ((-f).max(0.0), f.max(0.0))
}

/// Load torque on the servo output shaft (N·m) from the tendon tensions, opposing positive φ
/// when the starboard tendon is taut.
#[must_use]
pub fn servo_load_torque_n_m(arm_radius_m: f64, cos_arm: f64, port_n: f64, stbd_n: f64) -> f64 {
    arm_radius_m * cos_arm * (stbd_n - port_n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn baseline_bend_matches_model_reference() {
        // docs/model.md §1.2: Θ_max = r sin45°/b_t = 0.566 rad for r = 20 mm, b_t = 25 mm
        // (small-angle form); the exact chord form differs by O(Θ³/n²) ≈ 0.03 %.
        let th = total_bend_rad(displacement_m(0.020, 45f64.to_radians()), 0.025, 10);
        assert_relative_eq!(th, 0.566, max_relative = 2e-3);
    }

    #[test]
    fn bend_inverts_the_chord_geometry() {
        let th = 0.7;
        let dl = 2.0 * 10.0 * 0.025 * (th / 20.0f64).sin();
        assert_relative_eq!(total_bend_rad(dl, 0.025, 10), th, epsilon = 1e-12);
    }

    #[test]
    fn transmission_ratio_is_the_derivative_of_the_bend() {
        // Central difference with h = 1e-6: truncation O(h²) ≈ 1e-12, round-off ≈ 1e-10.
        let (r, b, phi) = (0.02, 0.025, 0.4);
        let h = 1e-6;
        let fd = (total_bend_rad(displacement_m(r, phi + h), b, 10)
            - total_bend_rad(displacement_m(r, phi - h), b, 10))
            / (2.0 * h);
        let th = total_bend_rad(displacement_m(r, phi), b, 10);
        assert_relative_eq!(
            bend_per_arm_angle(r, b, phi.cos(), half_joint_cos(th, 10)),
            fd,
            max_relative = 1e-7
        );
    }

    #[test]
    fn slack_tendon_carries_no_load() {
        let (port, stbd) = tensions_n(0.5, 0.025, half_joint_cos(0.3, 10));
        assert!(port == 0.0 && stbd > 0.0);
        let (port, stbd) = tensions_n(-0.5, 0.025, half_joint_cos(0.3, 10));
        assert!(stbd == 0.0 && port > 0.0);
        // Virtual work: F dΔL = M dΘ, so T_l dφ = M dΘ.
        let (r, b, phi) = (0.02, 0.025, 0.3);
        let th = total_bend_rad(displacement_m(r, phi), b, 10);
        let (p, s) = tensions_n(0.5, b, half_joint_cos(th, 10));
        let tl = servo_load_torque_n_m(r, phi.cos(), p, s);
        assert_relative_eq!(
            tl,
            0.5 * bend_per_arm_angle(r, b, phi.cos(), half_joint_cos(th, 10)),
            max_relative = 1e-12
        );
    }
}
