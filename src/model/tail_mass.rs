//! The tail's mass as the tendon vehicle carries it (docs/model.md §2.3a): where the links' and
//! the fin's mass sits, the pitch and yaw inertia it gives the vehicle, and the inertia the
//! servo drives through the tendons. Everything here is derived, once, from the tail's
//! geometry, its total mass m_t and the fin's plate:
//!
//! ```text
//!   m_f = ρ_f · A_fin · t_f                     (the fin: a plate of the trapezoid planform)
//!   m_l = m_t − m_f                             (links, pins and tendons: n equal links)
//!   J_Θ = Σ_k (m_l/n) [(l k²/2n)² + (k/n)² l²/12] + m_f [(l (n+1)/2 + x̄_f)² + k_f²]
//!   J_load = (r/b_t)² J_Θ                       (reflected to the servo's output shaft)
//! ```
//!
//! J_Θ is the kinetic energy of the uniformly bent tail per ½Θ̇², at the straight tail: link k
//! turns at k Θ̇/n and its midpoint moves sideways at l k²/(2n) Θ̇; the fin turns at Θ̇ and its
//! centroid, x̄_f behind the hinge, moves at (l (n+1)/2 + x̄_f) Θ̇ (the closed form of
//! `tail.rs` differentiated at Θ = 0). The transmission dΘ/dφ = r/b_t is that of the tendon at
//! the straight tail (`tendon.rs`). Simplifications, named: the ratio and the lever arms are
//! taken at the straight tail (at the ends of a ±45° stroke dΘ/dφ is cos 45° of it, so the
//! servo's true load inertia there is about half; the servo model takes one constant inertia);
//! the water the tail carries is not in J_load (its reaction reaches the servo as the moment
//! of the Lighthill force, `tendon_vehicle.rs`); the horn (≈ 5 g at 20 mm, ≈ 1e-6 kg·m², 0.1 %)
//! is left out.

use crate::error::ParamError;
use crate::model::parts::PartMass;
use crate::model::tail::TailParams;

/// The tail's mass distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailMass {
    /// The fin's mass m_f (kg).
    pub fin_kg: f64,
    /// The links' mass m_l = m_t − m_f, pins and tendons included (kg).
    pub links_kg: f64,
    /// Body x of the whole tail's centre of mass (m; negative: aft).
    pub centroid_x_m: f64,
    /// Overall length behind joint 1, n·l + c_f (m).
    pub length_m: f64,
    /// Inertia of the bending tail per unit bend rate, J_Θ (kg·m²).
    pub bend_inertia_kg_m2: f64,
    /// The links as a slender rod and the fin as a slender rod of its radius of gyration, for
    /// the vehicle's pitch and yaw inertia ([`PartMass`]).
    pub parts: [PartMass; 2],
}

/// Mass of a plate of area `area_m2`, thickness `thickness_m` and density `density_kg_m3`
/// (kg).
#[must_use]
pub fn plate_mass_kg(area_m2: f64, thickness_m: f64, density_kg_m3: f64) -> f64 {
    density_kg_m3 * area_m2 * thickness_m
}

/// Centroid x̄ (from the edge of depth `h1_m`) and squared radius of gyration k² about it, of a
/// lamina whose depth grows linearly from `h1_m` to `h2_m` over the length `c_m` (m, m²): with
/// the area moments M₀ = c (h₁ + h₂)/2, M₁ = c² (h₁ + 2h₂)/6, M₂ = c³ (h₁ + 3h₂)/12,
/// x̄ = M₁/M₀ and k² = M₂/M₀ − x̄².
#[must_use]
pub fn trapezoid_centroid_gyration(h1_m: f64, h2_m: f64, c_m: f64) -> (f64, f64) {
    let m0 = c_m * (h1_m + h2_m) / 2.0;
    let m1 = c_m * c_m * (h1_m + 2.0 * h2_m) / 6.0;
    let m2 = c_m * c_m * c_m * (h1_m + 3.0 * h2_m) / 12.0;
    let x = m1 / m0;
    (x, m2 / m0 - x * x)
}

/// Inertia of a uniformly bent tail per unit bend rate at the straight tail, J_Θ (kg·m²), for
/// `joints` links of length `link_m` sharing `links_kg`, and a fin of mass `fin_kg` whose
/// centroid is `fin_centroid_m` behind the hinge with squared radius of gyration
/// `fin_gyration_m2` (the module's formula).
#[must_use]
pub fn bend_inertia_kg_m2(
    joints: usize,
    link_m: f64,
    links_kg: f64,
    fin_kg: f64,
    fin_centroid_m: f64,
    fin_gyration_m2: f64,
) -> f64 {
    let n = joints as f64;
    let m_k = links_kg / n;
    let links: f64 = (1..=joints)
        .map(|k| {
            let k = k as f64;
            let lateral = link_m * k * k / (2.0 * n);
            let turn = k / n;
            m_k * (lateral * lateral + turn * turn * link_m * link_m / 12.0)
        })
        .sum();
    let arm = link_m * (n + 1.0) / 2.0 + fin_centroid_m;
    links + fin_kg * (arm * arm + fin_gyration_m2)
}

/// The servo's load inertia at its output shaft from the tail, J_load = (r/b_t)² J_Θ (kg·m²).
#[must_use]
pub fn reflected_load_inertia_kg_m2(
    bend_inertia_kg_m2: f64,
    arm_radius_m: f64,
    tendon_offset_m: f64,
) -> f64 {
    let ratio = arm_radius_m / tendon_offset_m;
    ratio * ratio * bend_inertia_kg_m2
}

/// The tail's mass distribution, with joint 1 at body x = `root_x_m`.
///
/// # Errors
/// `tail.mass_kg` when it is lighter than the fin alone.
pub fn tail_mass(t: &TailParams, root_x_m: f64) -> Result<TailMass, ParamError> {
    let fin_kg = plate_mass_kg(t.fin_area_m2(), t.fin_thickness_m, t.fin_density_kg_m3);
    let links_kg = t.mass_kg - fin_kg;
    if links_kg <= 0.0 {
        return Err(ParamError::new(
            "tail.mass_kg",
            t.mass_kg,
            format!(
                "must exceed the fin's own mass {fin_kg:.4} kg (ρ_f·A_fin·t_f from tail.fin_density_kg_m3, tail.fin_span_m, tail.fin_chord_m, tail.peduncle_depth_m and tail.fin_thickness_m)"
            ),
        ));
    }
    let (x_fin, k2_fin) =
        trapezoid_centroid_gyration(t.peduncle_depth_m, t.fin_span_m, t.fin_chord_m);
    let jointed = t.jointed_length_m();
    let links = PartMass {
        mass_kg: links_kg,
        x_m: root_x_m - jointed / 2.0,
        length_m: jointed,
    };
    let fin = PartMass {
        mass_kg: fin_kg,
        x_m: root_x_m - jointed - x_fin,
        length_m: (12.0 * k2_fin).sqrt(),
    };
    Ok(TailMass {
        fin_kg,
        links_kg,
        centroid_x_m: (links_kg * links.x_m + fin_kg * fin.x_m) / t.mass_kg,
        length_m: t.length_m(),
        bend_inertia_kg_m2: bend_inertia_kg_m2(
            t.joints,
            t.link_length_m,
            links_kg,
            fin_kg,
            x_fin,
            k2_fin,
        ),
        parts: [links, fin],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_rectangle_and_a_triangle_have_their_textbook_centroids_and_gyration() {
        // Rectangle: x̄ = c/2, k² = c²/12; triangle from a point: x̄ = 2c/3, k² = c²/18.
        let (x, k2) = trapezoid_centroid_gyration(0.1, 0.1, 0.08);
        assert_relative_eq!(x, 0.04, max_relative = 1e-14);
        assert_relative_eq!(k2, 0.08 * 0.08 / 12.0, max_relative = 1e-12);
        let (x, k2) = trapezoid_centroid_gyration(0.0, 0.1, 0.09);
        assert_relative_eq!(x, 0.06, max_relative = 1e-14);
        assert_relative_eq!(k2, 0.09 * 0.09 / 18.0, max_relative = 1e-12);
    }

    #[test]
    fn bend_inertia_is_the_kinetic_energy_of_the_bending_tail() {
        // Independent check: the kinetic energy ½ J_Θ Θ̇² of point masses at the links'
        // midpoints and of the fin's strips, their velocities by central differences of the
        // joint-by-joint positions at Θ = ±h (straight tail), plus the links' own rotation.
        let (n, l, m_l) = (10usize, 0.018, 0.40);
        let (h1, h2, c, m_f) = (0.04, 0.12, 0.08, 0.02);
        type Points = Vec<(f64, f64)>;
        let position = |bend: f64| -> (Points, Points) {
            let (mut x, mut y) = (0.0, 0.0);
            let mut mids = Vec::new();
            for k in 1..=n {
                let a = bend * k as f64 / n as f64;
                mids.push((x + 0.5 * l * a.cos(), y + 0.5 * l * a.sin()));
                x += l * a.cos();
                y += l * a.sin();
            }
            // The fin in 2 000 strips along its chord, each weighted by its depth.
            let strips = (0..2000)
                .map(|i| {
                    let s = (i as f64 + 0.5) / 2000.0 * c;
                    (x + s * bend.cos(), y + s * bend.sin())
                })
                .collect();
            (mids, strips)
        };
        let h = 1e-6;
        let (a, fa) = position(h);
        let (b, fb) = position(-h);
        let speed2 = |p: &(f64, f64), q: &(f64, f64)| {
            ((p.0 - q.0) / (2.0 * h)).powi(2) + ((p.1 - q.1) / (2.0 * h)).powi(2)
        };
        let links: f64 = a
            .iter()
            .zip(&b)
            .enumerate()
            .map(|(k, (p, q))| {
                let turn = (k + 1) as f64 / n as f64;
                m_l / n as f64 * (speed2(p, q) + turn * turn * l * l / 12.0)
            })
            .sum();
        let weights: Vec<f64> = (0..2000)
            .map(|i| h1 + (h2 - h1) * (i as f64 + 0.5) / 2000.0)
            .collect();
        let total: f64 = weights.iter().sum();
        let fin: f64 = fa
            .iter()
            .zip(&fb)
            .zip(&weights)
            .map(|((p, q), w)| m_f * w / total * speed2(p, q))
            .sum();
        let (xf, k2) = trapezoid_centroid_gyration(h1, h2, c);
        // Central differences at h = 1e-6 rad: error ≈ h² ≈ 1e-12; the fin's 2 000 strips
        // ≈ 1/(12·2000²) ≈ 2e-8 relative.
        assert_relative_eq!(
            bend_inertia_kg_m2(n, l, m_l, m_f, xf, k2),
            links + fin,
            max_relative = 1e-6
        );
    }

    #[test]
    fn the_tail_mass_moves_with_its_geometry() {
        let t = crate::model::tail::tests::baseline();
        let base = tail_mass(&t, -0.3).unwrap();
        // Fin: (0.04 + 0.12)/2 × 0.08 m² × 3 mm × 1100 kg/m³.
        assert_relative_eq!(base.fin_kg, 0.0064 * 0.003 * 1100.0, max_relative = 1e-12);
        assert_relative_eq!(base.links_kg + base.fin_kg, t.mass_kg, max_relative = 1e-15);
        assert_relative_eq!(base.length_m, 0.25 + 0.08, max_relative = 1e-15);
        // A longer link moves the centroid aft and raises the bend inertia; a wider fin
        // makes the fin heavier.
        let longer = tail_mass(
            &TailParams {
                link_length_m: 0.03,
                ..t
            },
            -0.3,
        )
        .unwrap();
        assert!(longer.centroid_x_m < base.centroid_x_m);
        assert!(longer.bend_inertia_kg_m2 > base.bend_inertia_kg_m2);
        let wider = tail_mass(
            &TailParams {
                fin_span_m: 0.18,
                ..t
            },
            -0.3,
        )
        .unwrap();
        assert!(wider.fin_kg > base.fin_kg);
        // A tail lighter than its fin is refused, naming the mass.
        let e = tail_mass(&TailParams { mass_kg: 0.01, ..t }, -0.3).unwrap_err();
        assert_eq!(e.key, "tail.mass_kg");
    }
}
