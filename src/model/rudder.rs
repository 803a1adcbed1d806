//! Rudder in the propeller slipstream, and the lifting surfaces it shares its model with
//! (docs/model.md §5.3–5.4).
//!
//! ```text
//!   u_R, D_jet = Söding / Brix slipstream at the rudder, x behind the disc (see below)
//!   α   = δ_r + atan2(v + x_r r, u_R)                 angle of attack (δ_r > 0 turns to starboard)
//!   C_Lα = πAR / (1 + √(1 + (AR/2)²))                (MSS `forceLiftDrag.m`, Beard & McLain 2012)
//!   C_L = (1 − σ) C_Lα α + σ C_D,max sin α cos α      stall blend (Beard & McLain 2012 eq. 4.9;
//!                                                   C_D,max = 1.11 + 0.018 AR, Viterna & Corrigan 1982)
//!   C_D = C_D0 + (1 − σ) (C_Lα α)²/(π e AR) + σ C_D,max sin²α
//!   (X_r, Y_r) = flow_to_body(½ ρ V² A_r, C_L, C_D, α_f),  α_f = atan2(v + x_r r, u_R),  N_r = x_r Y_r
//! ```
//!
//! The lift stands across the surface's own inflow and the drag along it, turned into body
//! axes by the inflow angle α_f (`lift_drag.rs`); past the stall the pressure force stands
//! normal to the plate.
//!
//! The rudder sees the slipstream at its own position, contracted and mixed, not the far
//! wake; the part of its span outside the jet sees the free stream (the two parts are summed
//! strip-wise, Brix 1993; the MMG model's partial immersion, Yasukawa & Yoshimura 2015). The
//! inflow-angle term is the rudder's contribution to sway and yaw damping. Söding's lift
//! factor for a jet narrower than the chord (≈ 0.9 here) is not applied (docs/limitations.md).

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

/// Mean axial speed of the propeller slipstream at a rudder `x_m` ≥ 0 behind the disc, and
/// the jet's diameter there (m/s, m), by Söding's (1982) slipstream model as given by Brix
/// (1993, *Manoeuvring Technical Manual*, p. 84):
///
/// ```text
///   u∞  = √(V_A² + 2T/(ρπR²)),   r∞ = R √(½ (1 + V_A/u∞))
///   r_x = R [0.14 (r∞/R)³ + (r∞/R)(x/R)^1.5] / [0.14 (r∞/R)³ + (x/R)^1.5]
///   u_x = u∞ (r∞/r_x)²,          Δr = 0.15 x (u_x − V_A)/(u_x + V_A)
///   u_R = (u_x − V_A) (r_x/(r_x + Δr))² + V_A,   jet diameter 2 (r_x + Δr)
/// ```
///
/// At the disc it gives the actuator-disc speed ½(V_A + u∞) over the disc's diameter; the jet
/// contracts to r∞ and turbulent mixing (Δr) spreads and slows it downstream. With
/// `x_m = ∞` it returns the unmixed far wake (u∞, 2 r∞).
#[must_use]
pub fn slipstream_at_m_s(
    va_m_s: f64,
    thrust_n: f64,
    diameter_m: f64,
    rho_kg_m3: f64,
    x_m: f64,
) -> (f64, f64) {
    let va = va_m_s.max(0.0);
    let r = 0.5 * diameter_m;
    let u_inf = slipstream_speed_m_s(va, thrust_n, diameter_m, rho_kg_m3);
    if u_inf <= 1e-12 {
        return (va, diameter_m);
    }
    let r_inf = r * (0.5 * (1.0 + va / u_inf)).sqrt();
    if !x_m.is_finite() {
        return (u_inf, 2.0 * r_inf);
    }
    let x = x_m.max(0.0);
    let q = r_inf / r;
    let xr = (x / r).powf(1.5);
    let r_x = r * (0.14 * q.powi(3) + q * xr) / (0.14 * q.powi(3) + xr);
    let u_x = u_inf * (r_inf / r_x).powi(2);
    let dr = 0.15 * x * (u_x - va) / (u_x + va);
    let u_r = (u_x - va) * (r_x / (r_x + dr)).powi(2) + va;
    (u_r, 2.0 * (r_x + dr))
}

/// Normal-force coefficient of a stalled plate of aspect ratio AR at 90°,
/// C_D,max = 1.11 + 0.018 AR (Viterna & Corrigan 1982; Hoerner's plate values 1.17–1.2).
#[must_use]
pub fn stalled_normal_force_coefficient(aspect_ratio: f64) -> f64 {
    1.11 + 0.018 * aspect_ratio
}

/// Weight σ of the stalled plate in the stall blend at angle of attack α past the stall angle
/// α₀: σ = (1 + e^{−M(α−α₀)} + e^{M(α+α₀)}) / ((1 + e^{−M(α−α₀)})(1 + e^{M(α+α₀)})), M = 50
/// (Beard & McLain 2012, *Small Unmanned Aircraft*, eq. 4.10): ≈ 0 below the stall, ≈ 1 above,
/// smooth in α so that the integrators see no jump.
#[inline]
#[must_use]
pub fn stall_blend(alpha_rad: f64, stall_rad: f64) -> f64 {
    const M: f64 = 50.0;
    // Written with e^{−M|·|} only, so it cannot overflow at large |α|.
    let e1 = (-M * (alpha_rad - stall_rad)).min(700.0).exp();
    let e2 = (M * (alpha_rad + stall_rad)).min(700.0).exp();
    (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2))
}

/// Lift coefficient with stall: the linear C_Lα α blended into the stalled flat plate
/// C_D,max sin α cos α past the stall angle α₀ by [`stall_blend`] (Beard & McLain 2012,
/// eqs. 4.9–4.10, the source of MSS `forceLiftDrag.m`, with the plate's normal force of
/// Viterna & Corrigan 1982 in place of their 2 sin²α cos α, which is the better model of a
/// low-aspect-ratio plate and keeps the largest lift at the stall).
#[inline]
#[must_use]
pub fn lift_coefficient(
    alpha_rad: f64,
    lift_slope_per_rad: f64,
    stall_rad: f64,
    stalled_normal_force: f64,
) -> f64 {
    lift_and_drag_coefficients(
        alpha_rad,
        lift_slope_per_rad,
        stall_rad,
        stalled_normal_force,
        0.0,
        1.0,
        1.0,
    )
    .0
}

/// Lift and drag coefficients (C_L, C_D) with stall, one blend weight for both: the lift of
/// [`lift_coefficient`], and the drag blended as the lift is: attached, the parasitic drag and
/// the induced drag of the linear lift, C_D0 + (C_Lα α)²/(π e AR); stalled, the parasitic drag
/// and the drag part C_D,max sin²α of the plate's normal force C_D,max sin α, so that past the
/// stall the pressure force stands normal to the plate (Viterna & Corrigan 1982; Hoerner 1965,
/// *Fluid-Dynamic Drag*, §3).
#[inline]
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn lift_and_drag_coefficients(
    alpha_rad: f64,
    lift_slope_per_rad: f64,
    stall_rad: f64,
    stalled_normal_force: f64,
    zero_lift_drag: f64,
    oswald: f64,
    aspect_ratio: f64,
) -> (f64, f64) {
    let sigma = stall_blend(alpha_rad, stall_rad);
    let (s, c) = alpha_rad.sin_cos();
    let linear = lift_slope_per_rad * alpha_rad;
    let lift = (1.0 - sigma) * linear + sigma * stalled_normal_force * s * c;
    let drag = zero_lift_drag
        + (1.0 - sigma) * linear * linear / (std::f64::consts::PI * oswald * aspect_ratio)
        + sigma * stalled_normal_force * s * s;
    (lift, drag)
}

/// Fixed cruciform stabiliser fins at the stern of the propeller vehicle: a vertical pair
/// (sway/yaw) and a horizontal pair (heave/pitch) of the same size.
///
/// The Seed does not say how its propeller vehicle is kept directionally stable. A bare
/// spheroid with the Munk moment is not (measured here: with no fin the vehicle spins at a
/// 0.1 m radius and a 70° drift angle under 20° rudder), yet the Seed reports a 1.33 m turn.
/// Nor, with the pitch Munk moment and a CG only centimetres below the CB, is it stable in
/// pitch. Fixed cruciform fins are the usual answer on small AUVs; their size is an estimate
/// \[E\] (docs/limitations.md). Same lift model as the rudder, in the free stream.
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
/// `lateral_m_s` (= v + x r), stalling at `stall_rad`: the lift and the drag
/// ([`lift_and_drag_coefficients`]) at the angle of attack α = δ + α_f, turned from the flow at
/// α_f = atan2(lateral, inflow) into body axes ([`crate::model::lift_drag::flow_to_body_n`]).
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
    let flow = lateral_m_s.atan2(inflow_m_s.max(1e-9));
    let alpha = deflection_rad + flow;
    let (slope, plate) = (
        lift_slope_per_rad(aspect_ratio),
        stalled_normal_force_coefficient(aspect_ratio),
    );
    let (cl, cd) = lift_and_drag_coefficients(
        alpha,
        slope,
        stall_rad,
        plate,
        zero_lift_drag,
        oswald,
        aspect_ratio,
    );
    let q = 0.5 * rho_kg_m3 * (inflow_m_s * inflow_m_s + lateral_m_s * lateral_m_s) * area_m2;
    let (x, y) = crate::model::lift_drag::flow_to_body_n(q, cl, cd, flow);
    [x, y, x_m * y]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn lift_slope_at_aspect_ratio_one_and_a_half() {
        // docs/model.md §5.4: ≈ 2.1 /rad at AR = 1.5 (2 digits).
        assert_relative_eq!(lift_slope_per_rad(1.5), 2.1, epsilon = 0.05);
    }

    #[test]
    fn bollard_slipstream_matches_model_reference() {
        // docs/model.md §5.3: V_s ≈ 1.0 m/s at bollard with T ≈ 0.64 N, D = 40 mm.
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
        let force = |delta: f64| {
            lifting_surface_force(
                p.area_m2,
                p.aspect_ratio,
                p.x_m,
                p.zero_lift_drag_coefficient,
                p.oswald_efficiency,
                1000.0,
                s,
                delta,
                1.0,
                0.0,
            )
        };
        let f = force(0.2);
        assert!(f[2] > 0.0 && f[1] < 0.0 && f[0] < 0.0);
        let g = force(-0.2);
        assert_relative_eq!(g[1], -f[1], epsilon = 1e-15);
        assert_relative_eq!(g[0], f[0], epsilon = 1e-15);
    }

    #[test]
    fn slipstream_starts_at_the_disc_speed_and_contracts_downstream() {
        // At the disc: the actuator-disc speed ½(V_A + u∞) over the disc diameter (to
        // round-off). Downstream the potential jet contracts and mixing slows it, so the
        // speed stays between V_A and u∞ and the far-wake limit is (u∞, 2 r∞).
        let (va, t, d, rho) = (0.38, 0.44, 0.04, 1000.0);
        let u_inf = slipstream_speed_m_s(va, t, d, rho);
        let (u0, d0) = slipstream_at_m_s(va, t, d, rho, 0.0);
        assert_relative_eq!(u0, 0.5 * (va + u_inf), max_relative = 1e-12);
        assert_relative_eq!(d0, d, max_relative = 1e-12);
        for x in [0.5 * d, d, 2.0 * d] {
            let (u, _) = slipstream_at_m_s(va, t, d, rho, x);
            assert!(u > va && u < u_inf, "x = {x}: {u}");
        }
        // Brix/Söding at 1 D behind this propeller: ≈ 0.78 m/s (a hand evaluation of the
        // same formula, 2 digits).
        assert_relative_eq!(slipstream_at_m_s(va, t, d, rho, d).0, 0.78, epsilon = 0.01);
        let (uf, df) = slipstream_at_m_s(va, t, d, rho, f64::INFINITY);
        assert_relative_eq!(uf, u_inf, max_relative = 1e-12);
        // Far-wake continuity: the disc's volume flow passes through the contracted jet.
        let disc_flow = 0.25 * std::f64::consts::PI * d * d * 0.5 * (va + u_inf);
        assert_relative_eq!(
            0.25 * std::f64::consts::PI * df * df * uf,
            disc_flow,
            max_relative = 1e-12
        );
        // Bollard pull (V_A = 0) stays finite.
        assert!(slipstream_at_m_s(0.0, 0.64, d, rho, d).0.is_finite());
    }

    #[test]
    fn lift_is_linear_below_stall_a_flat_plate_above_and_odd() {
        let (slope, stall) = (2.1, 22f64.to_radians());
        let cd = stalled_normal_force_coefficient(1.5);
        let lift_coefficient =
            |a: f64, slope: f64, stall: f64| lift_coefficient(a, slope, stall, cd);
        // Well below the stall the blend is the linear lift (σ ≈ e^{−M α₀} ≈ 5e-9).
        let a = 5f64.to_radians();
        assert_relative_eq!(
            lift_coefficient(a, slope, stall),
            slope * a,
            max_relative = 1e-6
        );
        // Well above it, the stalled plate C_D,max sin α cos α.
        let a = 45f64.to_radians();
        let plate = cd * a.sin() * a.cos();
        assert_relative_eq!(
            lift_coefficient(a, slope, stall),
            plate,
            max_relative = 1e-6
        );
        // Odd in α, continuous through the stall (no jump between samples 0.01° apart).
        for k in 0..900 {
            let a = (k as f64 * 0.1).to_radians();
            assert_relative_eq!(
                lift_coefficient(-a, slope, stall),
                -lift_coefficient(a, slope, stall),
                epsilon = 1e-15
            );
            let jump = (lift_coefficient(a + 1.7e-4, slope, stall)
                - lift_coefficient(a, slope, stall))
            .abs();
            assert!(jump < 0.01, "α = {}°: jump {jump}", k as f64 * 0.1);
        }
        // Lift falls past the stall: the peak lies near α₀.
        let peak =
            (0..900)
                .map(|k| (k as f64 * 0.1).to_radians())
                .fold((0.0, 0.0), |(ba, bc), a| {
                    let c = lift_coefficient(a, slope, stall);
                    if c > bc {
                        (a, c)
                    } else {
                        (ba, bc)
                    }
                });
        assert!(
            (peak.0 - stall).abs() < 3f64.to_radians(),
            "peak at {}°",
            peak.0.to_degrees()
        );
    }

    #[test]
    fn a_lifting_surface_meets_its_closed_forms_attached_and_stalled() {
        // Attached (stall at 31°): at flow angles 0°, 10° and 24° with no deflection, the
        // body-axis force is the closed form X = q (C_L sin α − C_D cos α),
        // Y = −q (C_L cos α + C_D sin α) with C_L = C_Lα α, C_D = C_D0 + C_L²/(π e AR),
        // C_Lα = πAR/(1 + √(1 + (AR/2)²)) written out here (AR 1.5: 2.0944 /rad).
        let (area, ar, x, cd0, e, rho) = (0.0075, 1.5, -0.3, 0.03, 0.7, 1000.0);
        let stall = 30.7f64.to_radians();
        let slope = std::f64::consts::PI * 1.5 / (1.0 + (1.0f64 + 0.5625).sqrt());
        for deg in [0.0f64, 10.0, 24.0] {
            let a = deg.to_radians();
            let (u, lat) = (0.5 * a.cos(), 0.5 * a.sin());
            let q = 0.5 * rho * 0.25 * area;
            let cl = slope * a;
            let cd = cd0 + cl * cl / (std::f64::consts::PI * e * ar);
            let f = lifting_surface_force(area, ar, x, cd0, e, rho, stall, 0.0, u, lat);
            // The blend's stalled weight at 24° against 30.7° is e^{−50·0.117} ≈ 3e-3 of
            // the difference between the plate and the line: 2e-3 relative.
            let tol = if deg < 20.0 { 1e-6 } else { 5e-3 };
            assert_relative_eq!(
                f[0],
                q * (cl * a.sin() - cd * a.cos()),
                max_relative = tol,
                epsilon = 1e-15
            );
            assert_relative_eq!(f[1], -q * (cl * a.cos() + cd * a.sin()), max_relative = tol);
            assert_relative_eq!(f[2], x * f[1], max_relative = 1e-15);
        }
        // Stalled, at 55° and 70°: the pressure force is the plate's normal force
        // C_D,max sin α, normal to the plate (body −y for an undeflected surface), and the
        // parasitic drag C_D0 acts along the flow. (At 55° the blend's attached weight is
        // e^{−50·0.42} ≈ 6e-10, far below the tolerance; at 45° it would be 4e-6, a 1e-4
        // relative change in the small axial force.)
        for deg in [55.0f64, 70.0] {
            let a = deg.to_radians();
            let (u, lat) = (0.5 * a.cos(), 0.5 * a.sin());
            let q = 0.5 * rho * 0.25 * area;
            let f = lifting_surface_force(area, ar, x, cd0, e, rho, stall, 0.0, u, lat);
            let normal = q * (1.11 + 0.018 * ar) * a.sin();
            assert_relative_eq!(f[0], -q * cd0 * a.cos(), max_relative = 1e-6);
            assert_relative_eq!(f[1], -normal - q * cd0 * a.sin(), max_relative = 1e-6);
        }
        // A deflected surface in a straight stream: lift across, drag along −x, and the
        // stalled plate's normal force is normal to the plate (at δ from the stream).
        let d = 50f64.to_radians();
        let f = lifting_surface_force(area, ar, x, cd0, e, rho, stall, d, 0.5, 0.0);
        let q = 0.5 * rho * 0.25 * area;
        let normal = q * (1.11 + 0.018 * ar) * d.sin();
        assert_relative_eq!(f[0], -q * cd0 - normal * d.sin(), max_relative = 1e-6);
        assert_relative_eq!(f[1], -normal * d.cos(), max_relative = 1e-6);
    }
}
