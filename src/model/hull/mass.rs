//! The hull's mass, derived from its geometry and the water (Archimedes), or weighed; its net
//! buoyancy (docs/model.md §3.2).

use super::{Hull, HullParams};
use crate::math::G_M_S2;

/// Volume of a prolate spheroid of semi-axes a > b, (4/3)π a b² (m³).
#[must_use]
pub fn spheroid_volume_m3(semi_major_m: f64, semi_minor_m: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * semi_major_m * semi_minor_m * semi_minor_m
}

/// Mass of a body that displaces `volume_m3` of water of density ρ and carries `ballast_kg`
/// beyond neutral buoyancy: ρ V + m_ballast (kg). Archimedes: its weight then exceeds its
/// buoyancy by m_ballast · g.
#[must_use]
pub fn neutral_mass_kg(rho_kg_m3: f64, volume_m3: f64, ballast_kg: f64) -> f64 {
    rho_kg_m3 * volume_m3 + ballast_kg
}

/// Relative difference above which a weighed hull mass is reported as not matching the one
/// derived from the hull (1 %: the precision of a kitchen or crane scale on a vehicle of a few
/// kilograms and of the semi-axes' millimetres on the volume, ≈ 3 × 1 mm / 75 mm).
pub const WEIGHED_MASS_TOLERANCE: f64 = 0.01;

impl HullParams {
    /// The mass the displaced water of density ρ gives the hull with its ballast,
    /// [`neutral_mass_kg`] of [`spheroid_volume_m3`] (kg).
    #[must_use]
    pub fn derived_mass_kg(&self, rho_kg_m3: f64) -> f64 {
        neutral_mass_kg(
            rho_kg_m3,
            spheroid_volume_m3(self.semi_major_m, self.semi_minor_m),
            self.ballast_kg,
        )
    }

    /// The vehicle's mass in water of density ρ: the weighed `mass_kg` if given, else
    /// [`HullParams::derived_mass_kg`] (kg).
    #[must_use]
    pub fn mass_at_kg(&self, rho_kg_m3: f64) -> f64 {
        self.mass_kg
            .unwrap_or_else(|| self.derived_mass_kg(rho_kg_m3))
    }
}

impl Hull {
    /// Net buoyancy B − W (N): 0 for a neutrally buoyant vehicle, > 0 when it rises.
    #[must_use]
    pub fn net_buoyancy_n(&self) -> f64 {
        self.buoyancy_n - self.weight_n
    }

    /// A weighed `hull.mass_kg` that differs from the mass the hull derives (its displaced
    /// water plus `hull.ballast_kg`) by more than [`WEIGHED_MASS_TOLERANCE`], as one line
    /// naming both and the net buoyancy; `None` when the mass is derived or matches.
    #[must_use]
    pub fn weighed_mass_warning(&self) -> Option<String> {
        if self.coefficients.is_some() {
            // A coefficient hull states its buoyancy: there is no derived mass to check.
            return None;
        }
        let m = self.p.mass_kg?;
        let derived = self.buoyancy_n / G_M_S2 + self.p.ballast_kg;
        let rel = (m - derived) / derived;
        (rel.abs() > WEIGHED_MASS_TOLERANCE).then(|| {
            format!(
                "`hull.mass_kg` = {m} kg (weighed) is {:+.1} % from the {derived:.4} kg the hull displaces with its ballast: a net buoyancy of {:+.2} N (< 0 sinks), beyond the {:.0} % that a weighing and the semi-axes explain",
                100.0 * rel,
                self.net_buoyancy_n(),
                100.0 * WEIGHED_MASS_TOLERANCE
            )
        })
    }
}
