//! Hull dynamics shared by both vehicles: Fossen's 6-DOF model (Seed eq. 3; docs/model.md §3)
//!
//! ```text
//!   M ν̇ + C(ν) ν + D(ν) ν + g(η) = τ,   M = M_RB + M_A,  C = C_RB + C_A
//! ```
//!
//! * M_RB: uniform prolate spheroid with the CG a distance z_g below the CO (Fossen eq. 3.44;
//!   MSS `spheroid.m`, `Hmtrx.m`), I_y and I_z scaled by an estimated factor for the tail mass.
//! * M_A: Lamb's k-factors for the spheroid (Fossen 1994 §2.4; MSS `imlay61.m`), plus a strip
//!   estimate of the added mass of appendages (tail, fin) in sway and yaw, *including* the
//!   sway–yaw coupling Y_ṙ = N_v̇ that an aft appendage brings (docs/model.md §3.3).
//! * C(ν) from M by Fossen (2021) Thm 3.2 (MSS `m2c.m`), skew-symmetric, so νᵀCν = 0. The
//!   Seed's printed eq. 6 is *not* used: it has the transcription errors listed in docs/model.md
//!   §3.4 and would inject energy.
//! * Munk moment: kept by default (`added_mass_coriolis = "full"`), because it is physically
//!   right for a slender body and the cross-flow drag below supplies the yaw damping that
//!   stabilises it. `"mss_reduced"` zeroes C_A(1,5),(5,1),(1,6),(6,1),(2,6),(6,2),(3,5),(5,3) as
//!   MSS `remus100.m` and PVS `remus100.py` do; both forms stay skew-symmetric.
//! * D(ν): quadratic surge drag on the frontal area (Seed eq. 7), cross-flow drag integrated
//!   over strips in sway/heave and yaw/pitch (MSS `crossFlowDrag.m`), linear roll and pitch
//!   damping at a given damping ratio (MSS/PVS REMUS).
//! * g(η): MSS `gvect.m`.

use serde::{Deserialize, Serialize};

pub mod coefficients;
mod mass;
pub use mass::{neutral_mass_kg, spheroid_volume_m3, WEIGHED_MASS_TOLERANCE};
pub mod forms;
mod strips;

pub use super::body_lift::{body_lift_constant_kg_per_m, body_lift_force, munk_moment};
pub use super::parts::{pitch_yaw_inertia_kg_m2, PartMass};
use crate::error::{check, in_range, non_negative, positive, ParamError};
use crate::math::{skew, Eta, EulerTrig, Matrix3, Matrix6, Nu, Tau, Vector3, G_M_S2};
pub use coefficients::{CoefficientHull, HullCoefficients, HullSpec};
use forms::{cross_flow_stations, linear_damping_from_time_constants, LiftDrag};
pub use forms::{AxialDragForm, CrossFlowRule, CrossFlowSection};
use strips::DragStrips;

/// Treatment of the added-mass Coriolis terms (the Munk-moment question, docs/model.md §3.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AddedMassCoriolis {
    /// C_A from M_A in full (Munk moment kept).
    #[default]
    Full,
    /// The MSS REMUS reduction (Munk moment and its companions zeroed).
    MssReduced,
}

/// The water the vehicle swims in (the `[environment]` table): its density ρ sets the
/// hull's displaced mass, added mass, cross-flow drag and body lift when the hull is built.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Water density ρ (kg/m³): 1000 for a fresh-water tank (docs/model.md §0).
    pub water_density_kg_m3: f64,
}

impl Environment {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), ParamError> {
        in_range(
            "environment.water_density_kg_m3",
            self.water_density_kg_m3,
            900.0,
            1100.0,
        )
    }
}

/// Hull parameters, as written in a vehicle file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullParams {
    /// Semi-major axis a (m): the hull is 2a long.
    pub semi_major_m: f64,
    /// Semi-minor axis b (m): the hull is 2b in diameter.
    pub semi_minor_m: f64,
    /// A weighed vehicle mass m (kg). Without it the mass is derived from the hull:
    /// [`neutral_mass_kg`] of the displaced volume, plus `ballast_kg`
    /// ([`HullParams::mass_at_kg`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Ballast beyond neutral buoyancy (kg; > 0 heavier, < 0 lighter than the water the hull
    /// displaces), used when no weighed mass is given: the vehicle's net weight is
    /// `ballast_kg · g`.
    #[serde(default)]
    pub ballast_kg: f64,
    /// CG below the CB, z_g (m); > 0 for roll and pitch stability.
    pub cg_below_cb_m: f64,
    /// Factor on the uniform-spheroid I_y = I_z, for mass carried aft by the tail (–).
    pub pitch_yaw_inertia_factor: f64,
    /// Factor on Lamb's added masses (–), 1 for the ideal spheroid; an identification handle.
    pub added_mass_factor: f64,
    /// K_ṗ = −r₄₄ I_x: roll added inertia ratio (MSS uses 0.3).
    pub roll_added_inertia_ratio: f64,
    /// Surge drag coefficient C_D,x on the frontal area πb² (–).
    pub surge_drag_coefficient: f64,
    /// Cross-flow drag coefficient C_D,c of the hull and tail sections (–).
    pub cross_flow_drag_coefficient: f64,
    /// Roll damping ratio ζ₄ (–).
    pub roll_damping_ratio: f64,
    /// Pitch damping ratio ζ₅ (–).
    pub pitch_damping_ratio: f64,
    /// Added-mass Coriolis terms: `"full"` (Munk moment kept) or `"mss_reduced"`.
    #[serde(default)]
    pub added_mass_coriolis: AddedMassCoriolis,
    /// Fraction k of the ideal-flow Munk moment ν₁ × (M_A,11 ν₁) that acts (–): 1 keeps it
    /// in full; k < 1 stands for its viscous reduction on a real body (the rest is added back
    /// as a separate moment, so C_A stays skew-symmetric).
    #[serde(default = "one")]
    pub munk_moment_factor: f64,
    /// Body-lift coefficient c_ydβ of the viscous hull lift (Prestero 2001 after Hoerner),
    /// on the reference area d² (–); 0 for none.
    #[serde(default)]
    pub body_lift_coefficient: f64,
    /// Body x of the body-lift centre of pressure x_cp (m, negative: aft of the centre).
    #[serde(default)]
    pub body_lift_centre_m: f64,
    /// Section of the cross-flow strips: `"spheroid"` (the hull's own depth) or `"cylinder"`
    /// (diameter 2b over the length, as MSS / PVS REMUS) ([`forms::CrossFlowSection`]).
    #[serde(default)]
    pub cross_flow_section: CrossFlowSection,
    /// Quadrature of the cross-flow integral: `"midpoint"` or `"closed"` (the MSS / PVS sum of
    /// 21 stations, [`forms::CrossFlowRule`]).
    #[serde(default)]
    pub cross_flow_rule: CrossFlowRule,
    /// Whether the hull's cross-flow strips also act in heave and pitch (MSS / PVS REMUS: sway
    /// and yaw only).
    #[serde(default = "yes")]
    pub cross_flow_in_heave: bool,
    /// Form of the axial drag: `"axial"` (−½ρ C_D π b² |u|u) or `"lift_drag"` (the hull as a
    /// wing in the vertical plane, MSS `forceLiftDrag`; [`forms::AxialDragForm`]).
    #[serde(default)]
    pub axial_drag_form: AxialDragForm,
    /// Planform area of the hull-as-wing over its length × diameter (–; MSS / PVS 0.7). Needed
    /// by `axial_drag_form = "lift_drag"` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_drag_planform_factor: Option<f64>,
    /// Oswald efficiency of the hull-as-wing's induced drag (–; MSS / PVS 0.7). Used by
    /// `axial_drag_form = "lift_drag"` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_drag_oswald_efficiency: Option<f64>,
    /// Low-speed linear damping: time constant T = M₁₁/D₁₁ in surge (s; 0 for none; MSS / PVS
    /// REMUS 20 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_damping_surge_time_s: Option<f64>,
    /// Linear damping time constant in sway (s; 0 for none; MSS / PVS REMUS 20 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_damping_sway_time_s: Option<f64>,
    /// Linear damping time constant in heave (s; 0 for none; MSS / PVS REMUS 20 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_damping_heave_time_s: Option<f64>,
    /// Linear damping time constant in yaw (s; 0 for none; MSS / PVS REMUS 1 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_damping_yaw_time_s: Option<f64>,
    /// Rate k at which the linear surge and sway damping fade with speed, × exp(−k U)
    /// (s/m; MSS / PVS REMUS 3; 0 for no fade).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_damping_fade_s_per_m: Option<f64>,
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

impl HullParams {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("hull.semi_major_m", self.semi_major_m)?;
        in_range("hull.semi_major_m", self.semi_major_m, 0.0, 100.0)?;
        positive("hull.semi_minor_m", self.semi_minor_m)?;
        check(
            self.semi_minor_m < self.semi_major_m,
            "hull.semi_minor_m",
            self.semi_minor_m,
            &format!(
                "must be smaller than hull.semi_major_m = {} (a prolate spheroid)",
                self.semi_major_m
            ),
        )?;
        if let Some(m) = self.mass_kg {
            positive("hull.mass_kg", m)?;
        }
        check(
            self.ballast_kg.is_finite(),
            "hull.ballast_kg",
            self.ballast_kg,
            "must be a finite mass",
        )?;
        non_negative("hull.cg_below_cb_m", self.cg_below_cb_m)?;
        check(
            self.cg_below_cb_m < self.semi_minor_m,
            "hull.cg_below_cb_m",
            self.cg_below_cb_m,
            "must lie inside the hull (below hull.semi_minor_m)",
        )?;
        in_range(
            "hull.pitch_yaw_inertia_factor",
            self.pitch_yaw_inertia_factor,
            0.5,
            5.0,
        )?;
        in_range("hull.added_mass_factor", self.added_mass_factor, 0.0, 3.0)?;
        in_range(
            "hull.roll_added_inertia_ratio",
            self.roll_added_inertia_ratio,
            0.0,
            2.0,
        )?;
        non_negative("hull.surge_drag_coefficient", self.surge_drag_coefficient)?;
        non_negative(
            "hull.cross_flow_drag_coefficient",
            self.cross_flow_drag_coefficient,
        )?;
        non_negative("hull.roll_damping_ratio", self.roll_damping_ratio)?;
        non_negative("hull.pitch_damping_ratio", self.pitch_damping_ratio)?;
        in_range("hull.munk_moment_factor", self.munk_moment_factor, 0.0, 1.0)?;
        in_range(
            "hull.body_lift_coefficient",
            self.body_lift_coefficient,
            0.0,
            10.0,
        )?;
        in_range(
            "hull.body_lift_centre_m",
            self.body_lift_centre_m,
            -self.semi_major_m,
            self.semi_major_m,
        )?;
        if self.axial_drag_form == AxialDragForm::LiftDrag {
            for (key, v) in [
                (
                    "hull.lift_drag_planform_factor",
                    self.lift_drag_planform_factor,
                ),
                (
                    "hull.lift_drag_oswald_efficiency",
                    self.lift_drag_oswald_efficiency,
                ),
            ] {
                let v = v.ok_or_else(|| {
                    ParamError::new(
                        key,
                        f64::NAN,
                        "is needed by axial_drag_form = \"lift_drag\"",
                    )
                })?;
                in_range(key, v, 0.1, 1.0)?;
            }
        }
        for (key, t) in [
            (
                "hull.linear_damping_surge_time_s",
                self.linear_damping_surge_time_s,
            ),
            (
                "hull.linear_damping_sway_time_s",
                self.linear_damping_sway_time_s,
            ),
            (
                "hull.linear_damping_heave_time_s",
                self.linear_damping_heave_time_s,
            ),
            (
                "hull.linear_damping_yaw_time_s",
                self.linear_damping_yaw_time_s,
            ),
        ] {
            in_range(key, t.unwrap_or(0.0), 0.0, 1.0e4)?;
        }
        in_range(
            "hull.linear_damping_fade_s_per_m",
            self.linear_damping_fade_s_per_m.unwrap_or(0.0),
            0.0,
            100.0,
        )
    }
}

/// A slice of the body, for strip theory: position, local lateral depth and length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Body x of the strip centre (m).
    pub x_m: f64,
    /// Lateral projected depth h(x) (m).
    pub depth_m: f64,
    /// Strip length dx (m).
    pub length_m: f64,
    /// Factor C_s on the 2-D added mass (π/4) ρ h² dx of the section (–): 1 for a flat plate
    /// or any ellipse, above 1 for blunt rectangular sections, below 1 for 3-D end effects.
    pub added_mass_factor: f64,
}

/// Lamb's k-factors (k₁ surge, k₂ sway/heave, k′ pitch/yaw) of a prolate spheroid with
/// semi-axes a > b (Fossen 1994 §2.4; MSS `imlay61.m`; docs/model.md §3.3).
///
/// Lamb's classic table at L/D = 5 gives k₁ = 0.059, k₂ = 0.894, k′ = 0.700:
///
/// ```
/// let (k1, k2, kp) = robosalmon::model::hull::lamb_k_factors(0.5, 0.1);
/// assert!((k1 - 0.0591).abs() < 1e-4 && (k2 - 0.8943).abs() < 1e-4 && (kp - 0.6999).abs() < 1e-4);
/// ```
#[must_use]
pub fn lamb_k_factors(a_m: f64, b_m: f64) -> (f64, f64, f64) {
    let e = (1.0 - (b_m / a_m).powi(2)).sqrt();
    let e2 = e * e;
    let lam = ((1.0 + e) / (1.0 - e)).ln();
    let alpha0 = 2.0 * (1.0 - e2) / (e2 * e) * (0.5 * lam - e);
    let beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e2 * e) * lam;
    let k1 = alpha0 / (2.0 - alpha0);
    let k2 = beta0 / (2.0 - beta0);
    let kp = e2 * e2 * (beta0 - alpha0) / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * (beta0 - alpha0)));
    (k1, k2, kp)
}

/// Rigid-body mass matrix about the CO for a CG at `r_g_m` (Fossen eq. 3.44):
/// M_RB = [[m I, −m S(r_g)], [m S(r_g), I_g − m S(r_g)²]].
#[must_use]
pub fn rigid_body_mass_matrix(
    mass_kg: f64,
    inertia_cg_kg_m2: &Matrix3,
    r_g_m: &Vector3,
) -> Matrix6 {
    let s = skew(r_g_m);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * mass_kg));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mass_kg * s));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(mass_kg * s));
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(inertia_cg_kg_m2 - mass_kg * s * s));
    m
}

/// Coriolis–centripetal matrix from a mass matrix (Fossen 2021 Thm 3.2; MSS `m2c.m`):
///
/// ```text
///   C(ν) = [[0, −S(M₁₁ν₁ + M₁₂ν₂)], [−S(M₁₁ν₁ + M₁₂ν₂), −S(M₂₁ν₁ + M₂₂ν₂)]]
/// ```
///
/// after symmetrising M. Skew-symmetric for every ν.
#[must_use]
#[allow(non_snake_case)]
pub fn m2c(M: &Matrix6, nu: &Nu) -> Matrix6 {
    let M = 0.5 * (M + M.transpose());
    let p = M * nu;
    let s1 = skew(&Vector3::new(p[0], p[1], p[2]));
    let s2 = skew(&Vector3::new(p[3], p[4], p[5]));
    let mut c = Matrix6::zeros();
    c.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s1));
    c.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-s1));
    c.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-s2));
    c
}

/// Restoring forces g(η) for weight W at r_g and buoyancy B at r_b (MSS `gvect.m`).
#[must_use]
pub fn restoring_forces(
    weight_n: f64,
    buoyancy_n: f64,
    theta_rad: f64,
    phi_rad: f64,
    r_g_m: &Vector3,
    r_b_m: &Vector3,
) -> Tau {
    let trig = EulerTrig::new(phi_rad, theta_rad, 0.0);
    restoring_forces_trig(weight_n, buoyancy_n, &trig, r_g_m, r_b_m)
}

/// [`restoring_forces`] from the sines and cosines of the Euler angles, shared with the
/// kinematics J(η) (MSS `gvect.m`).
#[inline]
#[must_use]
pub fn restoring_forces_trig(
    weight_n: f64,
    buoyancy_n: f64,
    trig: &EulerTrig,
    r_g_m: &Vector3,
    r_b_m: &Vector3,
) -> Tau {
    let (sth, cth, sphi, cphi) = (trig.sin_theta, trig.cos_theta, trig.sin_phi, trig.cos_phi);
    let (w, b) = (weight_n, buoyancy_n);
    Tau::new(
        (w - b) * sth,
        -(w - b) * cth * sphi,
        -(w - b) * cth * cphi,
        -(r_g_m.y * w - r_b_m.y * b) * cth * cphi + (r_g_m.z * w - r_b_m.z * b) * cth * sphi,
        (r_g_m.z * w - r_b_m.z * b) * sth + (r_g_m.x * w - r_b_m.x * b) * cth * cphi,
        -(r_g_m.x * w - r_b_m.x * b) * cth * sphi - (r_g_m.y * w - r_b_m.y * b) * sth,
    )
}

/// Number of strips along the hull for the cross-flow integral (MSS uses 20).
pub const HULL_STRIPS: usize = 20;

/// Hull model with every matrix precomputed; the per-step work is [`Hull::acceleration`].
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct Hull {
    /// Parameters as loaded.
    pub p: HullParams,
    /// Rigid-body mass matrix M_RB.
    pub M_rb: Matrix6,
    /// Added-mass matrix M_A (positive definite, i.e. minus the derivatives).
    pub M_a: Matrix6,
    /// M = M_RB + M_A.
    pub M: Matrix6,
    /// M⁻¹.
    pub M_inv: Matrix6,
    /// ½ ρ C_D,x π b² (kg/m): surge drag X = −k |u| u.
    pub surge_drag_kg_per_m: f64,
    strips: DragStrips,
    /// Vehicle mass m (kg): weighed, or derived from the hull ([`HullParams::mass_at_kg`]).
    pub mass_kg: f64,
    /// Weight W (N).
    pub weight_n: f64,
    /// Buoyancy B (N).
    pub buoyancy_n: f64,
    /// CG relative to the CO (m).
    pub r_g_m: Vector3,
    /// Linear roll damping (N·m·s/rad).
    pub roll_damping_n_m_s: f64,
    /// Linear pitch damping (N·m·s/rad).
    pub pitch_damping_n_m_s: f64,
    /// ½ ρ d² c_ydβ of the body lift (kg/m).
    pub body_lift_kg_per_m: f64,
    /// 1 − k: the fraction of the Munk moment taken back (0 with the full Munk moment).
    pub munk_residual: f64,
    /// The hull's own added mass (Lamb's, without the appendages' strips): the Munk factor
    /// acts on the hull's Munk moment alone (docs/model.md §3.4).
    pub own_added_mass: Matrix6,
    /// The hull-as-wing drag and lift (`axial_drag_form = "lift_drag"`), replacing the plain
    /// surge drag.
    pub lift_drag: Option<LiftDrag>,
    /// Diagonal linear damping D_ii (N·s/m, N·m·s/rad) beside the quadratic terms (the roll
    /// and pitch terms are in `roll_damping_n_m_s`, `pitch_damping_n_m_s`).
    pub linear_damping: [f64; 6],
    /// The rate k (s/m) at which the linear surge and sway damping fade, × exp(−k |ν₁|).
    pub linear_damping_fade_s_per_m: f64,
    /// Explicit hydrodynamic coefficients (a hull given by coefficients): they replace the
    /// strips, the surge drag and the body lift.
    pub coefficients: Option<Box<HullCoefficients>>,
}

impl Hull {
    /// Builds the hull with extra `appendages` strips (tail, fin) that add sway/yaw added
    /// mass (each with its own factor on the strip value (π/4) ρ h² dx; their drag is the
    /// vehicle's, not the hull's), and the vehicle's own `parts` inside the hull's mass budget.
    ///
    /// # Errors
    /// If the parameters are invalid, the parts weigh as much as the vehicle, or M is not
    /// positive definite.
    #[allow(non_snake_case)]
    pub fn build(
        p: &HullParams,
        env: &Environment,
        appendages: &[Strip],
        parts: &[PartMass],
    ) -> Result<Self, ParamError> {
        p.validate()?;
        env.validate()?;
        let rho = env.water_density_kg_m3;
        let (a, b, m) = (p.semi_major_m, p.semi_minor_m, p.mass_at_kg(rho));
        check(
            m > 0.0,
            "hull.ballast_kg",
            p.ballast_kg,
            &format!(
                "leaves no mass: the hull displaces {:.4} kg",
                p.derived_mass_kg(rho) - p.ballast_kg
            ),
        )?;
        let m_parts: f64 = parts.iter().map(|x| x.mass_kg).sum();
        check(
            m_parts < m,
            "hull.mass_kg",
            m,
            &format!("must exceed the mass of the vehicle's parts ({m_parts} kg)"),
        )?;
        let ix = 0.4 * m * b * b;
        let iyz = pitch_yaw_inertia_kg_m2(m, a, b, p.pitch_yaw_inertia_factor, parts);
        let r_g = Vector3::new(0.0, 0.0, p.cg_below_cb_m);
        let M_rb = rigid_body_mass_matrix(
            m,
            &Matrix3::from_diagonal(&Vector3::new(ix, iyz, iyz)),
            &r_g,
        );

        let (k1, k2, kp) = lamb_k_factors(a, b);
        let f = p.added_mass_factor;
        // Lamb's added masses refer to the mass of the displaced fluid.
        let m_disp = rho * spheroid_volume_m3(a, b);
        let iy_disp = 0.2 * m_disp * (a * a + b * b);
        let mut M_a = Matrix6::from_diagonal(&nalgebra::Vector6::new(
            f * k1 * m_disp,
            f * k2 * m_disp,
            f * k2 * m_disp,
            p.roll_added_inertia_ratio * ix,
            f * kp * iy_disp,
            f * kp * iy_disp,
        ));
        let own_added_mass = M_a;
        let (mut y_v, mut y_r, mut n_r) = (0.0, 0.0, 0.0);
        for s in appendages {
            let ma = s.added_mass_factor
                * std::f64::consts::FRAC_PI_4
                * rho
                * s.depth_m
                * s.depth_m
                * s.length_m;
            y_v += ma;
            y_r += ma * s.x_m;
            n_r += ma * s.x_m * s.x_m;
        }
        M_a[(1, 1)] += y_v;
        M_a[(1, 5)] += y_r;
        M_a[(5, 1)] += y_r;
        M_a[(5, 5)] += n_r;
        let M = M_rb + M_a;
        let M_inv = M
            .cholesky()
            .ok_or_else(|| {
                ParamError::new("hull.mass_kg", m, "mass matrix is not positive definite")
            })?
            .inverse();

        let mut strips = DragStrips::default();
        for (x, dx) in cross_flow_stations(p.cross_flow_rule, a, HULL_STRIPS) {
            let h = match p.cross_flow_section {
                CrossFlowSection::Spheroid => 2.0 * b * (1.0 - (x / a).powi(2)).max(0.0).sqrt(),
                CrossFlowSection::Cylinder => 2.0 * b,
            };
            strips.push(
                x,
                0.5 * rho * p.cross_flow_drag_coefficient * h * dx,
                p.cross_flow_in_heave,
            );
        }
        strips.pad();

        let weight_n = m * G_M_S2;
        let buoyancy_n = m_disp * G_M_S2;
        let bg_w = p.cg_below_cb_m * weight_n;
        let roll_damping_n_m_s = 2.0 * p.roll_damping_ratio * (bg_w * M[(3, 3)]).sqrt();
        let pitch_damping_n_m_s = 2.0 * p.pitch_damping_ratio * (bg_w * M[(4, 4)]).sqrt();
        let lift_drag = (p.axial_drag_form == AxialDragForm::LiftDrag).then(|| {
            LiftDrag::new(
                rho,
                2.0 * a,
                2.0 * b,
                p.surge_drag_coefficient,
                p.lift_drag_planform_factor.unwrap_or(0.7),
                p.lift_drag_oswald_efficiency.unwrap_or(0.7),
            )
        });
        let m_diag = [
            M[(0, 0)],
            M[(1, 1)],
            M[(2, 2)],
            M[(3, 3)],
            M[(4, 4)],
            M[(5, 5)],
        ];
        let linear_damping = linear_damping_from_time_constants(
            &m_diag,
            &[
                p.linear_damping_surge_time_s.unwrap_or(0.0),
                p.linear_damping_sway_time_s.unwrap_or(0.0),
                p.linear_damping_heave_time_s.unwrap_or(0.0),
                0.0,
                0.0,
                p.linear_damping_yaw_time_s.unwrap_or(0.0),
            ],
        );
        Ok(Self {
            p: *p,
            M_rb,
            M_a,
            M,
            M_inv,
            surge_drag_kg_per_m: if lift_drag.is_some() {
                0.0
            } else {
                0.5 * rho * p.surge_drag_coefficient * std::f64::consts::PI * b * b
            },
            strips,
            mass_kg: m,
            weight_n,
            buoyancy_n,
            r_g_m: r_g,
            roll_damping_n_m_s,
            pitch_damping_n_m_s,
            body_lift_kg_per_m: body_lift_constant_kg_per_m(rho, 2.0 * b, p.body_lift_coefficient),
            munk_residual: match p.added_mass_coriolis {
                AddedMassCoriolis::Full => 1.0 - p.munk_moment_factor,
                AddedMassCoriolis::MssReduced => 0.0,
            },
            own_added_mass,
            lift_drag,
            linear_damping,
            linear_damping_fade_s_per_m: p.linear_damping_fade_s_per_m.unwrap_or(0.0),
            coefficients: None,
        })
    }

    /// Forces of the hull beyond M, C, D and g: the viscous body lift and the part of the
    /// hull's own Munk moment that the `munk_moment_factor` takes back (N, N·m): the factor
    /// stands for the viscous reduction of the potential couple on the hull (Hopkins 1951;
    /// Jorgensen 1977), a property of the hull, so the appendages' strips keep their full
    /// ideal-flow terms and the factor acts alike on both vehicles.
    #[inline]
    #[must_use]
    pub fn lift_force(&self, nu: &Nu) -> Tau {
        let mut t = body_lift_force(self.body_lift_kg_per_m, self.p.body_lift_centre_m, nu);
        if self.munk_residual != 0.0 {
            let munk = munk_moment(&self.own_added_mass, nu);
            t[3] -= self.munk_residual * munk.x;
            t[4] -= self.munk_residual * munk.y;
            t[5] -= self.munk_residual * munk.z;
        }
        t
    }

    /// C(ν) = C_RB(ν) + C_A(ν), with the Munk-moment choice applied.
    #[must_use]
    pub fn coriolis_matrix(&self, nu: &Nu) -> Matrix6 {
        m2c(&self.M_rb, nu) + self.coriolis_matrix_added_mass(nu)
    }

    /// Hydrodynamic damping force −D(ν)ν (N, N·m): the force the water applies.
    #[must_use]
    pub fn damping_force(&self, nu: &Nu) -> Tau {
        let mut t = match &self.coefficients {
            Some(c) => c.force(nu),
            None => self.geometry_damping_force(nu),
        };
        if self.linear_damping.iter().any(|&d| d != 0.0) {
            let fade = if self.linear_damping_fade_s_per_m > 0.0 {
                let speed = (nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2]).sqrt();
                (-self.linear_damping_fade_s_per_m * speed).exp()
            } else {
                1.0
            };
            for i in 0..6 {
                let f = if i < 2 { fade } else { 1.0 };
                t[i] -= f * self.linear_damping[i] * nu[i];
            }
        }
        t
    }

    /// The geometry hull's damping: cross-flow strips, axial drag (or the hull-as-wing) and
    /// the linear roll and pitch damping.
    #[inline]
    fn geometry_damping_force(&self, nu: &Nu) -> Tau {
        let (u, v, w, p, q, r) = (nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]);
        let (y, z, m, n) = self.strips.forces(v, w, q, r);
        let (x, z_ld) = match &self.lift_drag {
            Some(ld) => ld.force(u, v, w),
            None => (-self.surge_drag_kg_per_m * u.abs() * u, 0.0),
        };
        Tau::new(
            x,
            y,
            z + z_ld,
            -self.roll_damping_n_m_s * p,
            m - self.pitch_damping_n_m_s * q,
            n,
        )
    }

    /// Restoring force g(η) (on the left-hand side of the equation of motion).
    #[must_use]
    pub fn restoring(&self, eta: &Eta) -> Tau {
        self.restoring_trig(&EulerTrig::new(eta[3], eta[4], 0.0))
    }

    /// [`Hull::restoring`] from the Euler angles' sines and cosines.
    #[inline]
    #[must_use]
    pub fn restoring_trig(&self, trig: &EulerTrig) -> Tau {
        restoring_forces_trig(
            self.weight_n,
            self.buoyancy_n,
            trig,
            &self.r_g_m,
            &Vector3::zeros(),
        )
    }

    /// C(ν)ν without forming C: with the momentum p = Mν of Thm 3.2,
    /// C(ν)ν = [ν₂ × p₁ ; ν₁ × p₁ + ν₂ × p₂] (C is linear in M, so C_RB + C_A = C(M)). The
    /// `"mss_reduced"` option falls back to the explicit matrix for C_A.
    #[inline]
    #[must_use]
    pub fn coriolis_force(&self, nu: &Nu) -> Tau {
        #[inline]
        fn momentum_form(m: &Matrix6, nu: &Nu) -> Tau {
            let p = m * nu;
            let v1 = Vector3::new(nu[0], nu[1], nu[2]);
            let v2 = Vector3::new(nu[3], nu[4], nu[5]);
            let p1 = Vector3::new(p[0], p[1], p[2]);
            let p2 = Vector3::new(p[3], p[4], p[5]);
            let a = v2.cross(&p1);
            let b = v1.cross(&p1) + v2.cross(&p2);
            Tau::new(a.x, a.y, a.z, b.x, b.y, b.z)
        }
        match self.p.added_mass_coriolis {
            AddedMassCoriolis::Full => momentum_form(&self.M, nu),
            AddedMassCoriolis::MssReduced => {
                momentum_form(&self.M_rb, nu) + self.coriolis_matrix_added_mass(nu) * nu
            }
        }
    }

    fn coriolis_matrix_added_mass(&self, nu: &Nu) -> Matrix6 {
        let mut c_a = m2c(&self.M_a, nu);
        if self.p.added_mass_coriolis == AddedMassCoriolis::MssReduced {
            for (i, j) in [
                (0, 4),
                (4, 0),
                (0, 5),
                (5, 0),
                (1, 5),
                (5, 1),
                (2, 4),
                (4, 2),
            ] {
                c_a[(i, j)] = 0.0;
            }
        }
        c_a
    }

    /// ν̇ = M⁻¹ (τ − C(ν)ν − D(ν)ν − g(η)) for the external force `tau`.
    #[inline]
    #[must_use]
    pub fn acceleration(&self, eta: &Eta, nu: &Nu, tau: &Tau) -> Nu {
        self.acceleration_trig(&EulerTrig::new(eta[3], eta[4], eta[5]), nu, tau)
    }

    /// [`Hull::acceleration`] from the Euler angles' sines and cosines (computed once per
    /// RK4 stage and shared with the kinematics J(η), `sim::state_rate`).
    #[inline]
    #[must_use]
    pub fn acceleration_trig(&self, trig: &EulerTrig, nu: &Nu, tau: &Tau) -> Nu {
        self.M_inv
            * (tau - self.coriolis_force(nu) + self.damping_force(nu) + self.lift_force(nu)
                - self.restoring_trig(trig))
    }
}

#[cfg(test)]
pub(crate) mod tests;
