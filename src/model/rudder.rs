//! Rudder in the propeller slipstream (physics.md §5.3–5.4).
//!
//! ```text
//!   V_s = √(V_a² + 8T/(ρπD²))                      actuator-disc slipstream at the rudder
//!   α   = δ_r + atan2(v + x_r r, V_s)              angle of attack (δ_r > 0 turns to starboard)
//!   C_Lα = πAR / (1 + √(1 + (AR/2)²))             (MSS `forceLiftDrag.m`, Beard & McLain 2012)
//!   Y_r = −½ ρ V_s² A_r C_L(α),  N_r = x_r Y_r,  X_r = −½ ρ V_s² A_r (C_D0 + C_L²/(π e AR))
//! ```
//!
//! C_L = C_Lα α up to the stall angle, then held (README, model limitations). The inflow angle
//! term is the rudder's contribution to sway and yaw damping.

use serde::{Deserialize, Serialize};

use crate::error::{in_range, positive, ParamError};

/// Rudder geometry and aerodynamics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RudderParams {
    /// Planform area A_r (m²).
    pub area_m2: f64,
    /// Aspect ratio AR (–).
    pub aspect_ratio: f64,
    /// Body x of the rudder stock (m, negative: aft).
    pub x_m: f64,
    /// Maximum deflection (degrees; Seed: ±20°).
    pub max_deflection_deg: f64,
    /// Stall angle of attack (degrees).
    pub stall_angle_deg: f64,
    /// Zero-lift drag coefficient C_D0 (–).
    pub zero_lift_drag_coefficient: f64,
    /// Oswald efficiency e of the induced drag (–).
    pub oswald_efficiency: f64,
}

impl RudderParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("rudder.area_m2", self.area_m2)?;
        in_range("rudder.aspect_ratio", self.aspect_ratio, 0.1, 10.0)?;
        in_range("rudder.x_m", self.x_m, -5.0, 0.0)?;
        in_range(
            "rudder.max_deflection_deg",
            self.max_deflection_deg,
            1.0,
            60.0,
        )?;
        in_range("rudder.stall_angle_deg", self.stall_angle_deg, 5.0, 60.0)?;
        in_range(
            "rudder.zero_lift_drag_coefficient",
            self.zero_lift_drag_coefficient,
            0.0,
            1.0,
        )?;
        in_range("rudder.oswald_efficiency", self.oswald_efficiency, 0.1, 1.0)
    }
}

/// Low-aspect-ratio lift slope C_Lα (1/rad).
#[must_use]
pub fn lift_slope_per_rad(aspect_ratio: f64) -> f64 {
    std::f64::consts::PI * aspect_ratio / (1.0 + (1.0 + (0.5 * aspect_ratio).powi(2)).sqrt())
}

/// Actuator-disc slipstream speed far behind a propeller of diameter D giving thrust T (m/s).
#[must_use]
pub fn slipstream_speed_m_s(va_m_s: f64, thrust_n: f64, diameter_m: f64, rho_kg_m3: f64) -> f64 {
    (va_m_s * va_m_s
        + 8.0 * thrust_n.max(0.0) / (rho_kg_m3 * std::f64::consts::PI * diameter_m * diameter_m))
        .sqrt()
}

/// Fixed cruciform stabiliser fins at the stern of the propeller vehicle: a vertical pair
/// (sway/yaw) and a horizontal pair (heave/pitch) of the same size.
///
/// The Seed does not say how its propeller vehicle is kept directionally stable. A bare
/// spheroid with the Munk moment is not (measured here: with no fin the vehicle spins at a
/// 0.1 m radius and a 70° drift angle under 20° rudder), yet the Seed reports a 1.33 m turn.
/// Nor, with the pitch Munk moment and a CG only centimetres below the CB, is it stable in
/// pitch. Fixed cruciform fins are the usual answer on small AUVs; their size is an estimate
/// [E] (README, model limitations). Same lift model as the rudder, in the free stream.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StabiliserParams {
    /// Planform area of each pair (m²); 0 for none.
    pub area_m2: f64,
    /// Aspect ratio (–).
    pub aspect_ratio: f64,
    /// Body x of the fins' centre of pressure (m, negative: aft).
    pub x_m: f64,
    /// Stall angle of attack (degrees).
    pub stall_angle_deg: f64,
}

impl StabiliserParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::error::non_negative("stabiliser.area_m2", self.area_m2)?;
        in_range("stabiliser.aspect_ratio", self.aspect_ratio, 0.1, 10.0)?;
        in_range("stabiliser.x_m", self.x_m, -5.0, 0.0)?;
        in_range(
            "stabiliser.stall_angle_deg",
            self.stall_angle_deg,
            5.0,
            60.0,
        )
    }
}

/// Force (X, Y, N) in body axes of a lifting surface of area A, aspect ratio AR at body x,
/// set at `deflection_rad` in a stream of axial speed `inflow_m_s` and lateral speed
/// `lateral_m_s` (= v + x r). |α| is capped at `stall_rad`.
#[inline]
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn lifting_surface_force(
    area_m2: f64,
    aspect_ratio: f64,
    x_m: f64,
    zero_lift_drag: f64,
    oswald: f64,
    rho_kg_m3: f64,
    stall_rad: f64,
    deflection_rad: f64,
    inflow_m_s: f64,
    lateral_m_s: f64,
) -> [f64; 3] {
    let alpha =
        (deflection_rad + lateral_m_s.atan2(inflow_m_s.max(1e-9))).clamp(-stall_rad, stall_rad);
    let cl = lift_slope_per_rad(aspect_ratio) * alpha;
    let q = 0.5 * rho_kg_m3 * (inflow_m_s * inflow_m_s + lateral_m_s * lateral_m_s) * area_m2;
    let cd = zero_lift_drag + cl * cl / (std::f64::consts::PI * oswald * aspect_ratio);
    let y = -q * cl;
    [-q * cd, y, x_m * y]
}

/// Rudder force (X, Y, N) in body axes for deflection δ_r (rad), inflow speed V_s (m/s) and
/// the local lateral velocity v + x_r r (m/s). `stall_rad` caps |α|.
#[inline]
#[must_use]
pub fn rudder_force(
    p: &RudderParams,
    rho_kg_m3: f64,
    stall_rad: f64,
    deflection_rad: f64,
    inflow_m_s: f64,
    lateral_m_s: f64,
) -> [f64; 3] {
    lifting_surface_force(
        p.area_m2,
        p.aspect_ratio,
        p.x_m,
        p.zero_lift_drag_coefficient,
        p.oswald_efficiency,
        rho_kg_m3,
        stall_rad,
        deflection_rad,
        inflow_m_s,
        lateral_m_s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn lift_slope_at_aspect_ratio_one_and_a_half() {
        // physics.md §5.4: ≈ 2.1 /rad at AR = 1.5 (2 digits).
        assert_relative_eq!(lift_slope_per_rad(1.5), 2.1, epsilon = 0.05);
    }

    #[test]
    fn bollard_slipstream_matches_physics_sheet() {
        // physics.md §5.3: V_s ≈ 1.0 m/s at bollard with T ≈ 0.64 N, D = 40 mm.
        assert_relative_eq!(
            slipstream_speed_m_s(0.0, 0.64, 0.04, 1000.0),
            1.0,
            epsilon = 0.02
        );
    }

    #[test]
    fn positive_deflection_turns_the_nose_to_starboard_and_opposite_is_mirrored() {
        let p = RudderParams {
            area_m2: 0.0025,
            aspect_ratio: 1.5,
            x_m: -0.35,
            max_deflection_deg: 20.0,
            stall_angle_deg: 25.0,
            zero_lift_drag_coefficient: 0.01,
            oswald_efficiency: 0.7,
        };
        let s = 25f64.to_radians();
        let f = rudder_force(&p, 1000.0, s, 0.2, 1.0, 0.0);
        assert!(f[2] > 0.0 && f[1] < 0.0 && f[0] < 0.0);
        let g = rudder_force(&p, 1000.0, s, -0.2, 1.0, 0.0);
        assert_relative_eq!(g[1], -f[1], epsilon = 1e-15);
        assert_relative_eq!(g[0], f[0], epsilon = 1e-15);
    }
}
