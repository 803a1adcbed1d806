//! Resistive forces on the bent, moving tail: each link and each strip of the caudal fin meets
//! the water at its own relative velocity (the vehicle's motion plus the tail's own) and takes
//! a quadratic normal force on it (docs/model.md §2.4.6):
//!
//! ```text
//!   w_k = V_k · n̂_k,      F_k = −½ ρ C_D h_k Δl_k |w_k| w_k n̂_k
//! ```
//!
//! with V_k = (u − r y_k + ẋ_k, v + r x_k + ẏ_k) the section's velocity relative to the still
//! water in body axes, n̂_k = (sin ϕ_k, cos ϕ_k) its normal, h_k its depth and Δl_k its length
//! (Taylor 1952, *Proc. R. Soc. A* 214: 158, resistive theory of a swimming body in its
//! quadratic, separated cross-flow form; used beside Lighthill's reactive force by Porez, Boyer
//! & Ijspeert 2014, *Int. J. Robot. Res.* 33(10): 1322). The reactive force (the water's added
//! mass set in motion, inviscid) and this one (separated cross-flow, viscous) are the inertia
//! and drag terms of Morison et al. (1950, *Petroleum Trans. AIME* 189: 149) for a moving
//! section: two different physical effects, neither counted twice (docs/model.md §2.4.6). The
//! coefficients are steady-flow values (Hoerner 1965); an oscillating section's drag depends
//! on its Keulegan–Carpenter number (docs/limitations.md).
//!
//! Besides the force and its yaw moment on the hull, the loop forms the generalised force on
//! the bend, Q_Θ = Σ F_k · ∂p_k/∂Θ, which is what the tendons hold under a uniform bend
//! (θ_i = Θ/n, virtual work: the servo feels the mean of the joint moments, not the moment
//! about joint 1), and the bend Jacobian ∂p/∂Θ of the trailing edge, so that the reactive
//! force's own Q_Θ follows from the same geometry.

use crate::model::tail::{TailParams, FIN_STRIPS};

/// ½ ρ C_D h Δl of each section (kg/m): the links root to peduncle, then the fin's strips
/// hinge to trailing edge.
#[derive(Debug, Clone, PartialEq)]
pub struct ResistiveCoefficients {
    /// One per link.
    pub links_kg_per_m: Vec<f64>,
    /// One per fin strip (depth at the strip's centre, the trapezoid of
    /// [`TailParams::fin_area_m2`]).
    pub fin_kg_per_m: [f64; FIN_STRIPS],
    /// Added mass of each link, C_s (π/4) ρ h² Δl (kg): the same strips as the hull's
    /// added mass (`tendon_vehicle::tail_strips`).
    pub links_added_mass_kg: Vec<f64>,
    /// Added mass of each fin strip, β (π/4) ρ h² Δl (kg).
    pub fin_added_mass_kg: [f64; FIN_STRIPS],
}

impl ResistiveCoefficients {
    /// The coefficients of tail `p` in water of density ρ, with the links' cross-flow drag
    /// coefficient `p.cross_flow_drag_coefficient` and the fin's `fin_normal_drag_coefficient`;
    /// the sections' added mass with the links' `p.section_added_mass_factor` and the fin's
    /// shape factor `beta`.
    #[must_use]
    pub fn new(
        p: &TailParams,
        rho_kg_m3: f64,
        fin_normal_drag_coefficient: f64,
        beta: f64,
    ) -> Self {
        let n = p.joints as f64;
        let strip = std::f64::consts::FRAC_PI_4 * rho_kg_m3;
        let links_added_mass_kg = (0..p.joints)
            .map(|k| {
                let depth = p.link_depth_m((k as f64 + 0.5) / n);
                p.section_added_mass_factor * strip * depth * depth * p.link_length_m
            })
            .collect();
        let fin_added_mass_kg = std::array::from_fn(|j| {
            let depth = p.fin_depth_m((j as f64 + 0.5) / FIN_STRIPS as f64);
            beta * strip * depth * depth * p.fin_chord_m / FIN_STRIPS as f64
        });
        let links_kg_per_m = (0..p.joints)
            .map(|k| {
                let depth = p.link_depth_m((k as f64 + 0.5) / n);
                0.5 * rho_kg_m3 * p.cross_flow_drag_coefficient * depth * p.link_length_m
            })
            .collect();
        let dc = p.fin_chord_m / FIN_STRIPS as f64;
        let fin_kg_per_m = std::array::from_fn(|j| {
            let depth = p.fin_depth_m((j as f64 + 0.5) / FIN_STRIPS as f64);
            0.5 * rho_kg_m3 * fin_normal_drag_coefficient * depth * dc
        });
        Self {
            links_kg_per_m,
            fin_kg_per_m,
            links_added_mass_kg,
            fin_added_mass_kg,
        }
    }
}

/// The resistive loads of the tail at one instant (body axes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TailLoads {
    /// Surge force on the vehicle (N).
    pub force_x_n: f64,
    /// Sway force on the vehicle (N).
    pub force_y_n: f64,
    /// Yaw moment about the body origin (N·m).
    pub yaw_moment_n_m: f64,
    /// Generalised force on the bend Θ, Σ F_k · ∂p_k/∂Θ (N·m; positive: bending to
    /// starboard).
    pub bend_force_n_m: f64,
    /// Power the sections give the water, Σ ½ρ C_D h Δl |w|³ ≥ 0 (W).
    pub dissipated_w: f64,
    /// ∂p/∂Θ of the trailing edge (m, body axes): the reactive force's lever on the bend.
    pub tip_bend_jacobian_m: [f64; 2],
    /// The fluid momentum the tail's own motion (relative to the hull) carries alongside it,
    /// G = Σ m_k (v_own,k · n̂_k) n̂_k, [G_x, G_y, its moment about the body origin] (N·s,
    /// N·m·s): what the integral terms of Lighthill's theory differentiate (docs/model.md
    /// §2.4.1). The hull's own motion's share is the strips' added mass in M_A. Zero unless
    /// asked for ([`resistive_loads`]'s `MOMENTUM`).
    pub own_fluid_momentum: [f64; 3],
}

/// The fluid momentum the tail's own motion carries alongside it (see
/// [`TailLoads::own_fluid_momentum`]), for the tail state given as in [`resistive_loads`]; it
/// does not depend on the vehicle's motion.
#[must_use]
pub fn own_fluid_momentum(
    p: &TailParams,
    k: &ResistiveCoefficients,
    root_x_m: f64,
    sin_half_joint: f64,
    cos_half_joint: f64,
    bend_rate_rad_s: f64,
) -> [f64; 3] {
    resistive_loads::<true>(
        p,
        k,
        root_x_m,
        sin_half_joint,
        cos_half_joint,
        bend_rate_rad_s,
        [0.0; 3],
    )
    .own_fluid_momentum
}

/// The normal force on one section, −k |w| w with w = V · n̂ (N along n̂), and w (m/s).
#[inline]
#[must_use]
pub fn normal_drag_n(k_kg_per_m: f64, vx_m_s: f64, vy_m_s: f64, sin: f64, cos: f64) -> (f64, f64) {
    let w = vx_m_s * sin + vy_m_s * cos;
    (-k_kg_per_m * w.abs() * w, w)
}

/// The resistive loads of the uniformly bent tail (θ_i = Θ/n, given as the sine and cosine of
/// half a joint angle, as the tendon gives them) bending at `bend_rate_rad_s`, on a vehicle
/// moving at (u, v, r), with joint 1 at body x = `root_x_m`. One pass over the links and the
/// fin's strips, the link directions advanced by a rotation; no allocation. The fluid momentum
/// of the tail's own motion is formed only when `MOMENTUM` is true (the integral terms'
/// measurement, [`own_fluid_momentum`]); the simulation's fast loop leaves it out.
#[allow(clippy::too_many_arguments)]
#[inline]
#[must_use]
pub fn resistive_loads<const MOMENTUM: bool>(
    p: &TailParams,
    k: &ResistiveCoefficients,
    root_x_m: f64,
    sin_half_joint: f64,
    cos_half_joint: f64,
    bend_rate_rad_s: f64,
    uvr: [f64; 3],
) -> TailLoads {
    let [u, v, r] = uvr;
    let (sd, cd) = (
        2.0 * sin_half_joint * cos_half_joint,
        1.0 - 2.0 * sin_half_joint * sin_half_joint,
    );
    let mut out = TailLoads::default();
    // One section at base-frame point (bx, by) (x₀ aft of joint 1, y₀ to starboard) with
    // bend Jacobian (jx, jy) and direction (c, s).
    let mut section = |kk: f64, ma: f64, bx: f64, by: f64, jx: f64, jy: f64, c: f64, s: f64| {
        let (x, y) = (root_x_m - bx, by);
        let (jbx, jby) = (-jx, jy);
        if MOMENTUM {
            let g = ma * (jbx * s + jby * c) * bend_rate_rad_s;
            let (gx, gy) = (g * s, g * c);
            out.own_fluid_momentum[0] += gx;
            out.own_fluid_momentum[1] += gy;
            out.own_fluid_momentum[2] += x * gy - y * gx;
        }
        let vx = u - r * y + jbx * bend_rate_rad_s;
        let vy = v + r * x + jby * bend_rate_rad_s;
        let (f, w) = normal_drag_n(kk, vx, vy, s, c);
        let (fx, fy) = (f * s, f * c);
        out.force_x_n += fx;
        out.force_y_n += fy;
        out.yaw_moment_n_m += x * fy - y * fx;
        out.bend_force_n_m += fx * jbx + fy * jby;
        out.dissipated_w -= f * w;
    };
    let l = p.link_length_m;
    let inv_n = 1.0 / p.joints as f64;
    let (mut c, mut s) = (1.0f64, 0.0f64);
    // Joint k−1's position and bend Jacobian.
    let (mut px, mut py, mut jx, mut jy) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (i, (&kk, &ma)) in k
        .links_kg_per_m
        .iter()
        .zip(&k.links_added_mass_kg)
        .enumerate()
    {
        let cn = c * cd - s * sd;
        s = s * cd + c * sd;
        c = cn;
        // Link i+1 points at (i+1)θ: ∂(direction)/∂Θ = i (i+1)/n · direction.
        let kn = (i + 1) as f64 * inv_n;
        section(
            kk,
            ma,
            px + 0.5 * l * c,
            py + 0.5 * l * s,
            jx - 0.5 * l * kn * s,
            jy + 0.5 * l * kn * c,
            c,
            s,
        );
        px += l * c;
        py += l * s;
        jx -= l * kn * s;
        jy += l * kn * c;
    }
    // The fin is rigid on the last link: it points at Θ, ∂(direction)/∂Θ = i · direction.
    let dc = p.fin_chord_m / FIN_STRIPS as f64;
    for (j, (&kk, &ma)) in k.fin_kg_per_m.iter().zip(&k.fin_added_mass_kg).enumerate() {
        let xi = (j as f64 + 0.5) * dc;
        section(
            kk,
            ma,
            px + xi * c,
            py + xi * s,
            jx - xi * s,
            jy + xi * c,
            c,
            s,
        );
    }
    let cf = p.fin_chord_m;
    out.tip_bend_jacobian_m = [-(jx - cf * s), jy + cf * c];
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::tail::dh_forward;
    use crate::model::tail::tests::baseline;
    use approx::assert_relative_eq;

    /// Each section's position and direction from the general D-H product of the joints up
    /// to it (independent of the rotation recurrence): link k's centre is the chain of k links
    /// ending with a "fin" of length −l/2, a fin strip the whole chain with a fin of length ξ.
    fn sections(p: &TailParams, root_x_m: f64, bend: f64) -> Vec<(f64, f64, f64)> {
        let th = vec![bend / p.joints as f64; p.joints];
        let l = p.link_length_m;
        let mut out: Vec<(f64, f64, f64)> = (1..=p.joints)
            .map(|k| dh_forward(&th[..k], l, -0.5 * l))
            .collect();
        let dc = p.fin_chord_m / FIN_STRIPS as f64;
        out.extend((0..FIN_STRIPS).map(|j| dh_forward(&th, l, (j as f64 + 0.5) * dc)));
        out.into_iter()
            .map(|(x0, y0, a)| (root_x_m - x0, y0, a))
            .collect()
    }

    #[test]
    fn the_loads_equal_the_section_sum_from_the_denavit_hartenberg_chain() {
        // Θ(t) = 0.5 sin(2πt) at t = 0.13 s; velocities by central differences in time of
        // the D-H positions (h = 1e-6 s: error ≈ 1e-10 relative), forces by the section formula
        // written out here.
        let p = baseline();
        let k = ResistiveCoefficients::new(&p, 1000.0, 1.2, 0.8);
        let (root, uvr) = (-0.3, [0.55, -0.04, 0.3]);
        let w = 2.0 * std::f64::consts::PI;
        let bend = |t: f64| 0.5 * (w * t).sin();
        let (t, h) = (0.13, 1e-6);
        let rate = 0.5 * w * (w * t).cos();
        let (a, b, now) = (
            sections(&p, root, bend(t + h)),
            sections(&p, root, bend(t - h)),
            sections(&p, root, bend(t)),
        );
        let coeffs: Vec<f64> = k
            .links_kg_per_m
            .iter()
            .chain(k.fin_kg_per_m.iter())
            .copied()
            .collect();
        let masses: Vec<f64> = k
            .links_added_mass_kg
            .iter()
            .chain(k.fin_added_mass_kg.iter())
            .copied()
            .collect();
        let (mut fx, mut fy, mut n, mut q, mut d) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut g = [0.0f64; 3];
        for i in 0..now.len() {
            let (x, y, ang) = now[i];
            let (ox, oy) = ((a[i].0 - b[i].0) / (2.0 * h), (a[i].1 - b[i].1) / (2.0 * h));
            let vx = uvr[0] - uvr[2] * y + ox;
            let vy = uvr[1] + uvr[2] * x + oy;
            let wn = vx * ang.sin() + vy * ang.cos();
            let f = -coeffs[i] * wn.abs() * wn;
            let (sx, sy) = (f * ang.sin(), f * ang.cos());
            fx += sx;
            fy += sy;
            n += x * sy - y * sx;
            q += (sx * ox + sy * oy) / rate;
            d -= f * wn;
            // The own motion's fluid momentum m (v_own · n̂) n̂.
            let wo = ox * ang.sin() + oy * ang.cos();
            let (gx, gy) = (masses[i] * wo * ang.sin(), masses[i] * wo * ang.cos());
            g[0] += gx;
            g[1] += gy;
            g[2] += x * gy - y * gx;
        }
        let sh = (bend(t) / 20.0).sin();
        let ch = (bend(t) / 20.0).cos();
        let got = resistive_loads::<true>(&p, &k, root, sh, ch, rate, uvr);
        assert_relative_eq!(got.force_x_n, fx, max_relative = 1e-7);
        assert_relative_eq!(got.force_y_n, fy, max_relative = 1e-7);
        assert_relative_eq!(got.yaw_moment_n_m, n, max_relative = 1e-7);
        assert_relative_eq!(got.bend_force_n_m, q, max_relative = 1e-7);
        assert_relative_eq!(got.dissipated_w, d, max_relative = 1e-7);
        for (got, want) in got.own_fluid_momentum.iter().zip(g) {
            assert_relative_eq!(*got, want, max_relative = 1e-7);
        }
        // The trailing edge's Jacobian: its position's derivative in Θ.
        let tip = |bd: f64| {
            let (x0, y0, _) = dh_forward(&[bd / 10.0; 10], p.link_length_m, p.fin_chord_m);
            (root - x0, y0)
        };
        let (tp, tm) = (tip(bend(t) + 1e-6), tip(bend(t) - 1e-6));
        assert_relative_eq!(
            got.tip_bend_jacobian_m[0],
            (tp.0 - tm.0) / 2e-6,
            max_relative = 1e-6
        );
        assert_relative_eq!(
            got.tip_bend_jacobian_m[1],
            (tp.1 - tm.1) / 2e-6,
            max_relative = 1e-6
        );
        // The coefficients' sums: ½ ρ C_D times the link's side area and the fin's planform.
        let side: f64 = (0..10)
            .map(|i| p.link_depth_m((i as f64 + 0.5) / 10.0) * p.link_length_m)
            .sum();
        assert_relative_eq!(
            k.links_kg_per_m.iter().sum::<f64>(),
            0.5 * 1000.0 * 1.2 * side,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            k.fin_kg_per_m.iter().sum::<f64>(),
            0.5 * 1000.0 * 1.2 * p.fin_area_m2(),
            max_relative = 1e-12
        );
    }

    #[test]
    fn a_straight_tail_at_rest_in_still_water_gets_no_force() {
        let p = baseline();
        let k = ResistiveCoefficients::new(&p, 1000.0, 1.2, 0.8);
        let got = resistive_loads::<false>(&p, &k, -0.3, 0.0, 1.0, 0.0, [0.0; 3]);
        assert!(got.force_x_n.abs() < 1e-300);
        assert!(got.force_y_n.abs() < 1e-300);
        assert!(got.dissipated_w.abs() < 1e-300);
        // Towed straight: the flow runs along every section (w = 0), no normal force either.
        let towed = resistive_loads::<false>(&p, &k, -0.3, 0.0, 1.0, 0.0, [0.6, 0.0, 0.0]);
        assert!(towed.force_y_n.abs() < 1e-300);
        assert!(towed.force_x_n.abs() < 1e-300);
    }

    #[test]
    fn a_straight_tail_in_sway_gets_the_cross_flow_drag_of_its_side_area() {
        // Pure sway v at no bend: every section meets v normally, F_y = −Σ k |v| v.
        let p = baseline();
        let k = ResistiveCoefficients::new(&p, 1000.0, 1.2, 0.8);
        let v = 0.2;
        let got = resistive_loads::<false>(&p, &k, -0.3, 0.0, 1.0, 0.0, [0.0, v, 0.0]);
        let sum: f64 = k.links_kg_per_m.iter().chain(&k.fin_kg_per_m).sum();
        assert_relative_eq!(got.force_y_n, -sum * v * v, max_relative = 1e-14);
        assert_relative_eq!(got.dissipated_w, sum * v * v * v, max_relative = 1e-14);
        // A bend rate on a still vehicle: the sections resist it, Q_Θ opposes Θ̇ and the
        // water takes power.
        let moving = resistive_loads::<false>(&p, &k, -0.3, 0.0, 1.0, 1.5, [0.0; 3]);
        assert!(moving.bend_force_n_m < 0.0);
        assert_relative_eq!(
            -moving.bend_force_n_m * 1.5,
            moving.dissipated_w,
            max_relative = 1e-12
        );
    }
}
