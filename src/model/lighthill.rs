//! Reactive thrust of the caudal fin: Lighthill's (1971) large-amplitude elongated-body theory
//! in the trailing-edge form Wardle & Reid (1975) applied to filmed fish (Seed §2.1.4,
//! docs/model.md §2.4.1).
//!
//! At the trailing edge, with V the velocity of the trailing edge relative to still water,
//! t̂ the tangent pointing to the head, n̂ ⟂ t̂, w = V·n̂ and u_t = V·t̂, the reactive force of
//! the water on the fish is (frame-free form of Lighthill's P, Q; docs/model.md §2.4.1)
//!
//! ```text
//!   F = ½ m w² t̂ − m u_t w n̂,      m = β (π/4) ρ s²
//! ```
//!
//! The integral (fluid-momentum) terms of Lighthill's P and Q average to zero over a steady
//! cycle and are dropped, as the Seed's tail-tip model implies (docs/limitations.md).
//! The vehicle's own surge, sway and yaw enter through V (computed by the vehicle).

/// Virtual mass per unit length at the trailing edge, m = β (π/4) ρ s² (kg/m).
///
/// The baseline fin of docs/model.md §2.4.5 (s = 0.12 m, β = 1, fresh water) has m = 11.3 kg/m:
///
/// ```
/// let m = robosalmon::model::lighthill::virtual_mass_kg_per_m(1000.0, 0.12, 1.0);
/// assert!((m - 11.31).abs() < 0.01);
/// ```
#[must_use]
pub fn virtual_mass_kg_per_m(rho_kg_m3: f64, span_m: f64, beta: f64) -> f64 {
    beta * std::f64::consts::FRAC_PI_4 * rho_kg_m3 * span_m * span_m
}

/// Reactive force [F_x, F_y] (N, body axes) on a trailing edge at fin angle ϕ (given as
/// sin ϕ, cos ϕ; positive with the fin pointing to starboard) moving at [V_x, V_y] (m/s, body
/// axes, relative to the still water). The head-ward tangent is t̂ = (cos ϕ, −sin ϕ).
#[inline]
#[must_use]
pub fn reactive_force_n(
    m_kg_per_m: f64,
    vx_m_s: f64,
    vy_m_s: f64,
    sin_fin: f64,
    cos_fin: f64,
) -> [f64; 2] {
    let (s, c) = (sin_fin, cos_fin);
    // t̂ = (c, −s), n̂ = (s, c)
    let w = vx_m_s * s + vy_m_s * c;
    let ut = vx_m_s * c - vy_m_s * s;
    let a = 0.5 * m_kg_per_m * w * w;
    let b = m_kg_per_m * ut * w;
    [a * c - b * s, -a * s - b * c]
}

/// Lighthill's (1960) small-amplitude mean thrust, T̄ = (m/2)(⟨ḣ²⟩ − U²⟨h′²⟩) (N), from the
/// cycle means of the squared lateral velocity and slope at the trailing edge (§2.4.2).
#[must_use]
pub fn small_amplitude_mean_thrust_n(
    m_kg_per_m: f64,
    mean_hdot_sq: f64,
    speed_m_s: f64,
    mean_slope_sq: f64,
) -> f64 {
    0.5 * m_kg_per_m * (mean_hdot_sq - speed_m_s * speed_m_s * mean_slope_sq)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    /// Cycle mean of the thrust for h = A sin ωt, slope h′ = tan ϕ = S sin(ωt + δ), at speed U.
    fn mean_thrust(m: f64, u: f64, amp: f64, slope: f64, phase: f64) -> f64 {
        let n = 4000;
        (0..n)
            .map(|k| {
                let t = (k as f64 + 0.5) / n as f64;
                let hdot = amp * 2.0 * PI * (2.0 * PI * t).cos();
                let ang = (slope * (2.0 * PI * t + phase).sin()).atan();
                reactive_force_n(m, u, hdot, ang.sin(), ang.cos())[0]
            })
            .sum::<f64>()
            / n as f64
    }

    #[test]
    fn large_amplitude_thrust_reduces_to_lighthill_1960_at_small_angles() {
        // For amplitudes of 1e-3 the neglected terms are O(amplitude²) relative: 1e-5.
        let (m, u, amp, slope, phase) = (11.3, 0.3, 1e-3, 2e-3, 0.7);
        let hdot_sq = 0.5 * (amp * 2.0 * PI).powi(2);
        let slope_sq = 0.5 * slope * slope;
        let small = small_amplitude_mean_thrust_n(m, hdot_sq, u, slope_sq);
        assert_relative_eq!(
            mean_thrust(m, u, amp, slope, phase),
            small,
            max_relative = 1e-4
        );
    }

    #[test]
    fn backward_wave_at_the_swimming_speed_gives_no_thrust() {
        // h = H sin(kx − ωt) with ω/k = U makes w = ḣ + U h′ = 0 at every instant: F = 0.
        let (m, u) = (11.3, 0.4);
        for k in 0..20 {
            let ang: f64 = 0.6 * (k as f64 * 0.3).sin();
            let hdot = -u * ang.tan();
            // V_x = U, V_y = ḣ; with w = 0 both components vanish (round-off only).
            let f = reactive_force_n(m, u, hdot, ang.sin(), ang.cos());
            assert_relative_eq!(f[0], 0.0, epsilon = 1e-12);
            assert_relative_eq!(f[1], 0.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn virtual_mass_of_the_baseline_fin() {
        // docs/model.md §2.4.5: s = 0.12 m, β = 1, ρ = 1000 gives m = 11.3 kg/m.
        assert_relative_eq!(
            virtual_mass_kg_per_m(1000.0, 0.12, 1.0),
            11.31,
            max_relative = 1e-3
        );
    }
}
