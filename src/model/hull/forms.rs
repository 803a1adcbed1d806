//! The choices a geometry hull offers beside its coefficients, so that one hull model carries
//! both the RoboSalmon spheroid and Fossen's REMUS 100 parameterisation (docs/model.md §3.5,
//! §11): the section and the quadrature of the cross-flow strips, the form of the axial drag
//! (plain |u|u drag, or the hull as a low-aspect-ratio wing in the vertical plane) and the
//! low-speed linear damping.
//!
//! The defaults reproduce the RoboSalmon hull; the REMUS 100 hull file of MSS / PVS sets
//! `cross_flow_section = "cylinder"`, `cross_flow_rule = "closed"`,
//! `cross_flow_in_heave = false`, `axial_drag_form = "lift_drag"` and the linear damping time
//! constants.

use serde::{Deserialize, Serialize};

/// Lateral section of the hull's cross-flow strips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrossFlowSection {
    /// The spheroid's own depth h(x) = 2b √(1 − x²/a²).
    #[default]
    Spheroid,
    /// A cylinder of diameter 2b over the whole length 2a (MSS `crossFlowDrag(L, B, T)` with
    /// B = T = the diameter, as MSS / PVS `remus100` call it).
    Cylinder,
}

/// Quadrature of the cross-flow integral ∫ h(x) |v + x r| (v + x r) dx over −a … a.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrossFlowRule {
    /// n strips of width 2a/n, each evaluated at its centre: the integral over the length.
    #[default]
    Midpoint,
    /// n + 1 stations x = −a, −a + 2a/n, …, a, each weighted 2a/n, as MSS / PVS
    /// `crossFlowDrag` sums them (`for i in range(0, n + 1)`): a Riemann sum whose weights add
    /// up to (n + 1)/n of the length (5 % more with n = 20). Offered so that a comparison with
    /// those implementations compares the same equations (docs/model.md §11).
    Closed,
}

/// Form of the hull's axial (surge) drag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxialDragForm {
    /// X = −½ ρ C_D π b² |u| u (Seed eq. 7).
    #[default]
    Axial,
    /// The hull as a wing of span d = 2b and planform S = f L d in the vertical plane (MSS
    /// `forceLiftDrag.m`, PVS `gnc.forceLiftDrag`, after Beard & McLain 2012): drag
    /// ½ ρ U² S (C_D0 + C_L²/(π e AR)) with C_D0 S = C_D π b² and lift ½ ρ U² S C_Lα α, at the
    /// angle of attack α = atan2(w, u) and the speed U = |ν₁|, turned from flow to body axes.
    LiftDrag,
}

/// Precomputed constants of the hull-as-wing drag and lift ([`AxialDragForm::LiftDrag`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftDrag {
    /// ½ ρ S (kg/m).
    pub half_rho_area_kg_per_m: f64,
    /// Parasitic drag coefficient on S, C_D0 = C_D π b² / S (–).
    pub zero_lift_drag_coefficient: f64,
    /// Lift slope C_Lα = π AR / (1 + √(1 + (AR/2)²)) (1/rad).
    pub lift_slope_per_rad: f64,
    /// 1 / (π e AR): the induced-drag factor (–).
    pub induced_drag_factor: f64,
}

impl LiftDrag {
    /// The constants for a hull of length `length_m`, diameter `diameter_m`, axial drag
    /// coefficient `drag_coefficient` on the frontal area π d²/4, planform factor f (S = f L d)
    /// and Oswald efficiency e, in water of density `rho`.
    #[must_use]
    pub fn new(
        rho: f64,
        length_m: f64,
        diameter_m: f64,
        drag_coefficient: f64,
        planform_factor: f64,
        oswald_efficiency: f64,
    ) -> Self {
        let s = planform_factor * length_m * diameter_m;
        let ar = diameter_m * diameter_m / s;
        let frontal = std::f64::consts::PI * 0.25 * diameter_m * diameter_m;
        Self {
            half_rho_area_kg_per_m: 0.5 * rho * s,
            zero_lift_drag_coefficient: drag_coefficient * frontal / s,
            lift_slope_per_rad: std::f64::consts::PI * ar
                / (1.0 + (1.0 + (0.5 * ar).powi(2)).sqrt()),
            induced_drag_factor: 1.0 / (std::f64::consts::PI * oswald_efficiency * ar),
        }
    }

    /// The body-axis surge and heave force (N) at velocity ν (MSS `forceLiftDrag.m`):
    ///
    /// ```text
    ///   α = atan2(w, u),  U² = u² + v² + w²,  C_L = C_Lα α,  C_D = C_D0 + k C_L²
    ///   X = −½ρU²S (C_D cos α − C_L sin α),  Z = −½ρU²S (C_D sin α + C_L cos α)
    /// ```
    #[inline]
    #[must_use]
    pub fn force(&self, u: f64, v: f64, w: f64) -> (f64, f64) {
        let alpha = w.atan2(u);
        let q = self.half_rho_area_kg_per_m * (u * u + v * v + w * w);
        let cl = self.lift_slope_per_rad * alpha;
        let cd = self.zero_lift_drag_coefficient + self.induced_drag_factor * cl * cl;
        crate::model::lift_drag::flow_to_body_n(q, cl, cd, alpha)
    }
}

/// Station positions and weights of the cross-flow integral over −a … a with `n` intervals.
#[must_use]
pub fn cross_flow_stations(rule: CrossFlowRule, a_m: f64, n: usize) -> Vec<(f64, f64)> {
    let dx = 2.0 * a_m / n as f64;
    match rule {
        CrossFlowRule::Midpoint => (0..n).map(|i| (-a_m + (i as f64 + 0.5) * dx, dx)).collect(),
        CrossFlowRule::Closed => (0..=n).map(|i| (-a_m + i as f64 * dx, dx)).collect(),
    }
}

/// Linear damping D_ii = M_ii / T_i (MSS `Dmtrx.m`, PVS `remus100`): the time constant T_i
/// of each degree of freedom, 0 for none.
#[must_use]
pub fn linear_damping_from_time_constants(m_diag: &[f64; 6], time_s: &[f64; 6]) -> [f64; 6] {
    let mut d = [0.0; 6];
    for i in 0..6 {
        if time_s[i] > 0.0 {
            d[i] = m_diag[i] / time_s[i];
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_closed_rule_weighs_one_interval_more_than_the_length() {
        let m: f64 = cross_flow_stations(CrossFlowRule::Midpoint, 0.8, 20)
            .iter()
            .map(|s| s.1)
            .sum();
        let c: f64 = cross_flow_stations(CrossFlowRule::Closed, 0.8, 20)
            .iter()
            .map(|s| s.1)
            .sum();
        assert_relative_eq!(m, 1.6, epsilon = 1e-12);
        assert_relative_eq!(c, 1.6 * 21.0 / 20.0, epsilon = 1e-12);
    }

    #[test]
    fn lift_drag_is_pure_drag_at_zero_incidence_and_lifts_against_heave() {
        // REMUS 100 of MSS / PVS: L = 1.6 m, d = 0.19 m, C_D 0.42, f = 0.7, e = 0.7.
        let ld = LiftDrag::new(1026.0, 1.6, 0.19, 0.42, 0.7, 0.7);
        let (x, z) = ld.force(2.0, 0.0, 0.0);
        let frontal = std::f64::consts::PI * 0.095 * 0.095;
        assert_relative_eq!(
            x,
            -0.5 * 1026.0 * 0.42 * frontal * 4.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(z, 0.0, epsilon = 1e-12);
        // Heave w > 0 (down) gives an upward (negative) lift, and more drag along the flow
        // (induced drag): −(X cos α + Z sin α) exceeds the zero-incidence drag.
        let (x2, z2) = ld.force(2.0, 0.0, 0.1);
        let alpha = 0.1f64.atan2(2.0);
        let drag = -(x2 * alpha.cos() + z2 * alpha.sin());
        assert!(z2 < 0.0 && drag > -x, "{x2} {z2} {drag}");
        // Symmetric in w.
        let (x3, z3) = ld.force(2.0, 0.0, -0.1);
        assert_relative_eq!(x3, x2, max_relative = 1e-12);
        assert_relative_eq!(z3, -z2, max_relative = 1e-12);
    }
}
