//! A hull given by explicit hydrodynamic coefficients in Prestero's notation (Prestero 2001,
//! MIT/WHOI thesis on REMUS, ch. 3–4; docs/model.md §11.2), instead of from its geometry.
//!
//! ```text
//!   M = M_RB + M_A,  M_A = −[X_u̇; Y_v̇ Y_ṙ; Z_ẇ Z_q̇; K_ṗ; M_ẇ M_q̇; N_v̇ N_ṙ]   (about the CB)
//!   C = C_RB(ν) + C_A(ν)   (Fossen 2021 Thm 3.2: the added-mass cross terms X_vr, Y_ur,a,
//!                           N_uv,a (Munk), … of Prestero's tables follow from M_A)
//!   X = X_uu u|u|
//!   Y = Y_vv v|v| + Y_rr r|r| + Y_uv u v + Y_ur u r
//!   Z = Z_ww w|w| + Z_qq q|q| + Z_uw u w + Z_uq u q
//!   K = K_pp p|p|
//!   M = M_ww w|w| + M_qq q|q| + M_uw u w + M_uq u q
//!   N = N_vv v|v| + N_rr r|r| + N_uv u v + N_ur u r
//! ```
//!
//! The lift coefficients Y_uv … N_ur here are the body and fin lift parts only: Prestero's
//! combined coefficients also hold the added-mass parts (Y_ur,a = X_u̇, N_uv,a = −(X_u̇ − Y_v̇),
//! …), which C_A supplies when `added_mass_coriolis = "full"`; his combined value is the sum
//! (docs/model.md §11.2 shows the sums). The control-surface and propeller terms belong to
//! the vehicle ([`crate::model::auv`]).
//!
//! [`HullSpec`] reads a hull file of either form (this one, or the geometry of
//! [`HullParams`]), and [`Hull::from_coefficients`] builds this one.

use serde::{Deserialize, Serialize};

use super::{
    AddedMassCoriolis, AxialDragForm, CrossFlowRule, CrossFlowSection, Environment, Hull,
    HullParams, PartMass, Strip,
};
use crate::error::{check, in_range, non_negative, positive, ParamError};
use crate::math::{skew, Matrix3, Matrix6, Nu, Tau, Vector3, G_M_S2};

/// The marker of a hull file given by coefficients: `hydrodynamics = "coefficients"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hydrodynamics {
    /// Explicit coefficients (this module).
    #[default]
    Coefficients,
}

/// A hull file given by explicit coefficients (SI units, Prestero's notation and signs; the
/// origin at the centre of buoyancy).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientHull {
    /// Always `"coefficients"`.
    pub hydrodynamics: Hydrodynamics,
    /// Overall length (m): for reports and the strip-free hull's size.
    pub length_m: f64,
    /// Maximum diameter (m).
    pub diameter_m: f64,
    /// Mass m (kg); the weight is m g.
    pub mass_kg: f64,
    /// Buoyancy B (N); may differ from the weight.
    pub buoyancy_n: f64,
    /// CG below the CB, z_g (m).
    pub cg_below_cb_m: f64,
    /// Roll inertia I_xx about the origin (kg·m²).
    pub roll_inertia_kg_m2: f64,
    /// Pitch inertia I_yy about the origin (kg·m²).
    pub pitch_inertia_kg_m2: f64,
    /// Yaw inertia I_zz about the origin (kg·m²).
    pub yaw_inertia_kg_m2: f64,
    /// Added-mass Coriolis terms: `"full"` (C_A from M_A, the Munk moment included, as
    /// Prestero) or `"mss_reduced"`.
    #[serde(default)]
    pub added_mass_coriolis: AddedMassCoriolis,
    /// X_u̇ (kg).
    pub x_udot_kg: f64,
    /// Y_v̇ (kg).
    pub y_vdot_kg: f64,
    /// Y_ṙ (kg·m/rad); must equal N_v̇.
    pub y_rdot_kg_m_per_rad: f64,
    /// Z_ẇ (kg).
    pub z_wdot_kg: f64,
    /// Z_q̇ (kg·m/rad); must equal M_ẇ.
    pub z_qdot_kg_m_per_rad: f64,
    /// K_ṗ (kg·m²/rad).
    pub k_pdot_kg_m2_per_rad: f64,
    /// M_ẇ (kg·m).
    pub m_wdot_kg_m: f64,
    /// M_q̇ (kg·m²/rad).
    pub m_qdot_kg_m2_per_rad: f64,
    /// N_v̇ (kg·m).
    pub n_vdot_kg_m: f64,
    /// N_ṙ (kg·m²/rad).
    pub n_rdot_kg_m2_per_rad: f64,
    /// X_uu, axial drag (kg/m).
    pub x_uu_kg_per_m: f64,
    /// Y_vv, cross-flow drag (kg/m).
    pub y_vv_kg_per_m: f64,
    /// Y_rr, cross-flow drag (kg·m/rad²).
    pub y_rr_kg_m_per_rad2: f64,
    /// Z_ww, cross-flow drag (kg/m).
    pub z_ww_kg_per_m: f64,
    /// Z_qq, cross-flow drag (kg·m/rad²).
    pub z_qq_kg_m_per_rad2: f64,
    /// K_pp, rolling resistance (kg·m²/rad²).
    pub k_pp_kg_m2_per_rad2: f64,
    /// M_ww, cross-flow drag (kg).
    pub m_ww_kg: f64,
    /// M_qq, cross-flow drag (kg·m²/rad²).
    pub m_qq_kg_m2_per_rad2: f64,
    /// N_vv, cross-flow drag (kg).
    pub n_vv_kg: f64,
    /// N_rr, cross-flow drag (kg·m²/rad²).
    pub n_rr_kg_m2_per_rad2: f64,
    /// Y_uv, body and fin lift (kg/m).
    pub y_uv_kg_per_m: f64,
    /// Y_ur, fin lift (kg/rad): without the added-mass part X_u̇.
    pub y_ur_kg_per_rad: f64,
    /// Z_uw, body and fin lift (kg/m).
    pub z_uw_kg_per_m: f64,
    /// Z_uq, fin lift (kg/rad): without the added-mass part −X_u̇.
    pub z_uq_kg_per_rad: f64,
    /// M_uw, body and fin lift moment (kg): without the Munk moment.
    pub m_uw_kg: f64,
    /// M_uq, fin lift (kg·m/rad): without the added-mass part −Z_q̇.
    pub m_uq_kg_m_per_rad: f64,
    /// N_uv, body and fin lift moment (kg): without the Munk moment.
    pub n_uv_kg: f64,
    /// N_ur, fin lift (kg·m/rad): without the added-mass part Y_ṙ.
    pub n_ur_kg_m_per_rad: f64,
}

/// The force terms of a [`CoefficientHull`], ready for the equation of motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullCoefficients {
    /// The hull as loaded.
    pub p: CoefficientHull,
}

impl CoefficientHull {
    /// Checks the values: sizes and masses positive, added masses and damping of the
    /// dissipative sign, the added-mass matrix symmetric.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("hull.length_m", self.length_m)?;
        in_range("hull.length_m", self.length_m, 0.0, 100.0)?;
        positive("hull.diameter_m", self.diameter_m)?;
        check(
            self.diameter_m < self.length_m,
            "hull.diameter_m",
            self.diameter_m,
            "must be smaller than hull.length_m",
        )?;
        positive("hull.mass_kg", self.mass_kg)?;
        positive("hull.buoyancy_n", self.buoyancy_n)?;
        non_negative("hull.cg_below_cb_m", self.cg_below_cb_m)?;
        for (k, v) in [
            ("hull.roll_inertia_kg_m2", self.roll_inertia_kg_m2),
            ("hull.pitch_inertia_kg_m2", self.pitch_inertia_kg_m2),
            ("hull.yaw_inertia_kg_m2", self.yaw_inertia_kg_m2),
        ] {
            positive(k, v)?;
        }
        for (k, v) in [
            ("hull.x_udot_kg", self.x_udot_kg),
            ("hull.y_vdot_kg", self.y_vdot_kg),
            ("hull.z_wdot_kg", self.z_wdot_kg),
            ("hull.k_pdot_kg_m2_per_rad", self.k_pdot_kg_m2_per_rad),
            ("hull.m_qdot_kg_m2_per_rad", self.m_qdot_kg_m2_per_rad),
            ("hull.n_rdot_kg_m2_per_rad", self.n_rdot_kg_m2_per_rad),
            ("hull.x_uu_kg_per_m", self.x_uu_kg_per_m),
            ("hull.y_vv_kg_per_m", self.y_vv_kg_per_m),
            ("hull.z_ww_kg_per_m", self.z_ww_kg_per_m),
            ("hull.k_pp_kg_m2_per_rad2", self.k_pp_kg_m2_per_rad2),
            ("hull.m_qq_kg_m2_per_rad2", self.m_qq_kg_m2_per_rad2),
            ("hull.n_rr_kg_m2_per_rad2", self.n_rr_kg_m2_per_rad2),
        ] {
            check(
                v <= 0.0,
                k,
                v,
                "must be ≤ 0 (an added mass or a damping coefficient in Prestero's sign convention)",
            )?;
        }
        // The added-mass matrix is symmetric: Y_ṙ = N_v̇ and Z_q̇ = M_ẇ.
        for (key, v, twin, w) in [
            (
                "hull.n_vdot_kg_m",
                self.n_vdot_kg_m,
                "hull.y_rdot_kg_m_per_rad",
                self.y_rdot_kg_m_per_rad,
            ),
            (
                "hull.m_wdot_kg_m",
                self.m_wdot_kg_m,
                "hull.z_qdot_kg_m_per_rad",
                self.z_qdot_kg_m_per_rad,
            ),
        ] {
            check(
                (v - w).abs() <= 1e-9 * w.abs().max(1.0),
                key,
                v,
                &format!("must equal {twin} = {w} (the added-mass matrix is symmetric)"),
            )?;
        }
        Ok(())
    }

    /// The rigid-body mass matrix about the origin, with the inertias given about it
    /// (Fossen 2021 eq. 3.44 with I_o = I_g − m S(r_g)²): [[m I, −m S(r_g)], [m S(r_g), I_o]].
    #[must_use]
    pub fn rigid_body_mass_matrix(&self) -> Matrix6 {
        let m = self.mass_kg;
        let s = skew(&Vector3::new(0.0, 0.0, self.cg_below_cb_m));
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m * s));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(m * s));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&Matrix3::from_diagonal(&Vector3::new(
                self.roll_inertia_kg_m2,
                self.pitch_inertia_kg_m2,
                self.yaw_inertia_kg_m2,
            )));
        out
    }

    /// The added-mass matrix M_A = −(the derivatives), positive semi-definite.
    #[must_use]
    pub fn added_mass_matrix(&self) -> Matrix6 {
        let mut a = Matrix6::zeros();
        a[(0, 0)] = -self.x_udot_kg;
        a[(1, 1)] = -self.y_vdot_kg;
        a[(1, 5)] = -self.y_rdot_kg_m_per_rad;
        a[(5, 1)] = -self.n_vdot_kg_m;
        a[(2, 2)] = -self.z_wdot_kg;
        a[(2, 4)] = -self.z_qdot_kg_m_per_rad;
        a[(4, 2)] = -self.m_wdot_kg_m;
        a[(3, 3)] = -self.k_pdot_kg_m2_per_rad;
        a[(4, 4)] = -self.m_qdot_kg_m2_per_rad;
        a[(5, 5)] = -self.n_rdot_kg_m2_per_rad;
        a
    }
}

impl HullCoefficients {
    /// The quadratic damping and lift force of the coefficients at ν (N, N·m).
    #[inline]
    #[must_use]
    pub fn force(&self, nu: &Nu) -> Tau {
        let c = &self.p;
        let (u, v, w, p, q, r) = (nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]);
        Tau::new(
            c.x_uu_kg_per_m * u * u.abs(),
            c.y_vv_kg_per_m * v * v.abs()
                + c.y_rr_kg_m_per_rad2 * r * r.abs()
                + c.y_uv_kg_per_m * u * v
                + c.y_ur_kg_per_rad * u * r,
            c.z_ww_kg_per_m * w * w.abs()
                + c.z_qq_kg_m_per_rad2 * q * q.abs()
                + c.z_uw_kg_per_m * u * w
                + c.z_uq_kg_per_rad * u * q,
            c.k_pp_kg_m2_per_rad2 * p * p.abs(),
            c.m_ww_kg * w * w.abs()
                + c.m_qq_kg_m2_per_rad2 * q * q.abs()
                + c.m_uw_kg * u * w
                + c.m_uq_kg_m_per_rad * u * q,
            c.n_vv_kg * v * v.abs()
                + c.n_rr_kg_m2_per_rad2 * r * r.abs()
                + c.n_uv_kg * u * v
                + c.n_ur_kg_m_per_rad * u * r,
        )
    }
}

/// A hull as a vehicle file of the torpedo-AUV kind gives it: from its geometry
/// ([`HullParams`], as the RoboSalmon hull) or by explicit coefficients ([`CoefficientHull`],
/// marked `hydrodynamics = "coefficients"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum HullSpec {
    /// Hydrodynamics from the geometry.
    Geometry(HullParams),
    /// Explicit coefficients (Prestero's notation).
    Coefficients(CoefficientHull),
}

impl<'de> Deserialize<'de> for HullSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let table = toml::Table::deserialize(d)?;
        let coefficients = match table.get("hydrodynamics") {
            None => false,
            Some(toml::Value::String(s)) if s == "coefficients" => true,
            Some(toml::Value::String(s)) if s == "geometry" => false,
            Some(other) => {
                return Err(D::Error::custom(format!(
                    "hydrodynamics = {other}: expected \"coefficients\" or \"geometry\""
                )))
            }
        };
        let msg = |e: toml::de::Error| D::Error::custom(e.message().replace('\n', " "));
        if coefficients {
            table.try_into().map(HullSpec::Coefficients).map_err(msg)
        } else {
            let mut table = table;
            table.remove("hydrodynamics");
            table.try_into().map(HullSpec::Geometry).map_err(msg)
        }
    }
}

impl HullSpec {
    /// Builds the hull (appendage strips and parts only for a geometry hull).
    ///
    /// # Errors
    /// As [`Hull::build`] and [`Hull::from_coefficients`].
    pub fn build(
        &self,
        env: &Environment,
        appendages: &[Strip],
        parts: &[PartMass],
    ) -> Result<Hull, ParamError> {
        match self {
            HullSpec::Geometry(p) => Hull::build(p, env, appendages, parts),
            HullSpec::Coefficients(c) => Hull::from_coefficients(c, env),
        }
    }
}

impl Hull {
    /// Builds a hull given by explicit coefficients ([`CoefficientHull`]): M_RB and M_A as
    /// the file gives them, C from them, the coefficients' damping and lift, and no strips.
    /// `p` holds the hull's length, diameter, mass and CG; its geometric coefficients are 0.
    ///
    /// # Errors
    /// If the coefficients are invalid or M is not positive definite.
    #[allow(non_snake_case)]
    pub fn from_coefficients(c: &CoefficientHull, env: &Environment) -> Result<Self, ParamError> {
        c.validate()?;
        env.validate()?;
        let M_rb = c.rigid_body_mass_matrix();
        let M_a = c.added_mass_matrix();
        let M = M_rb + M_a;
        let M_inv = M
            .cholesky()
            .ok_or_else(|| {
                ParamError::new(
                    "hull.mass_kg",
                    c.mass_kg,
                    "mass matrix is not positive definite",
                )
            })?
            .inverse();
        let p = HullParams {
            semi_major_m: 0.5 * c.length_m,
            semi_minor_m: 0.5 * c.diameter_m,
            mass_kg: Some(c.mass_kg),
            ballast_kg: 0.0,
            cg_below_cb_m: c.cg_below_cb_m,
            pitch_yaw_inertia_factor: 1.0,
            added_mass_factor: 1.0,
            roll_added_inertia_ratio: 0.0,
            surge_drag_coefficient: 0.0,
            cross_flow_drag_coefficient: 0.0,
            roll_damping_ratio: 0.0,
            pitch_damping_ratio: 0.0,
            added_mass_coriolis: c.added_mass_coriolis,
            munk_moment_factor: 1.0,
            body_lift_coefficient: 0.0,
            body_lift_centre_m: 0.0,
            cross_flow_section: CrossFlowSection::default(),
            cross_flow_rule: CrossFlowRule::default(),
            cross_flow_in_heave: true,
            axial_drag_form: AxialDragForm::default(),
            lift_drag_planform_factor: None,
            lift_drag_oswald_efficiency: None,
            linear_damping_surge_time_s: None,
            linear_damping_sway_time_s: None,
            linear_damping_heave_time_s: None,
            linear_damping_yaw_time_s: None,
            linear_damping_fade_s_per_m: None,
        };
        Ok(Self {
            p,
            M_rb,
            M_a,
            M,
            M_inv,
            surge_drag_kg_per_m: 0.0,
            strips: Default::default(),
            mass_kg: c.mass_kg,
            weight_n: c.mass_kg * G_M_S2,
            buoyancy_n: c.buoyancy_n,
            r_g_m: Vector3::new(0.0, 0.0, c.cg_below_cb_m),
            roll_damping_n_m_s: 0.0,
            pitch_damping_n_m_s: 0.0,
            body_lift_kg_per_m: 0.0,
            munk_residual: 0.0,
            own_added_mass: Matrix6::zeros(),
            lift_drag: None,
            linear_damping: [0.0; 6],
            linear_damping_fade_s_per_m: 0.0,
            coefficients: Some(Box::new(HullCoefficients { p: *c })),
        })
    }
}
