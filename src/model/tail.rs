//! Tail kinematics: n revolute joints plus a rigid caudal fin, Denavit–Hartenberg forward
//! kinematics (Seed §2.1.3 after Craig 1989 and Niku 2001; docs/model.md §2.3).
//!
//! All joint axes are parallel (body z). Standard D-H parameters per link i: θ_i variable,
//! d_i = 0, a_i = l_i, α_i = 0; the fin is an (n+1)-th rigid link with a = c_f, θ = 0:
//!
//! ```text
//!   A_i = RotZ(θ_i) · TransX(l_i),   T = A₁ ⋯ A_n · A_fin
//! ```
//!
//! The D-H base frame sits on joint 1 at the stern of the hull (body x = −a), x₀ pointing aft,
//! y₀ = body +y (starboard), z₀ up. With the cumulative angles ϕ_k = Σ_{i≤k} θ_i the closed
//! form is x_tip = Σ l_k cos ϕ_k + c_f cos ϕ_n, y_tip = Σ l_k sin ϕ_k + c_f sin ϕ_n and the fin
//! angle to the centreline is ϕ_n = Θ. The tendon spreads the bend uniformly (θ_i = Θ/n, see
//! `tendon.rs`), which the fast path [`uniform_bend_tip`] exploits; [`dh_forward`] is the
//! general matrix product, used to check it.

use nalgebra::Matrix4;
use serde::{Deserialize, Serialize};

use crate::error::{check, positive, ParamError};

/// Tail and caudal-fin geometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TailParams {
    /// Number of revolute joints n (Seed: 10).
    pub joints: usize,
    /// Length l of each link (m).
    pub link_length_m: f64,
    /// Caudal-fin chord c_f, hinge to trailing edge (m).
    pub fin_chord_m: f64,
    /// Caudal-fin trailing-edge span (depth) s (m).
    pub fin_span_m: f64,
    /// Mass of the whole tail behind the hull (m_t, kg): links, pins, tendons and fin. Its
    /// centroid, its inertia and the inertia the servo drives follow from it and the geometry
    /// ([`crate::model::tail_mass`]).
    pub mass_kg: f64,
    /// Thickness of the caudal fin's plate (m), for its mass.
    pub fin_thickness_m: f64,
    /// Density of the fin's material (kg/m³), for its mass.
    pub fin_density_kg_m3: f64,
    /// Depth of the tail section at joint 1 (m), for added mass and cross-flow drag.
    pub root_depth_m: f64,
    /// Depth of the tail section at the last joint, the peduncle (m).
    pub peduncle_depth_m: f64,
    /// Factor C_s on the 2-D strip added mass (π/4) ρ h² of the jointed tail's sections (–):
    /// 1 for a flat plate or an ellipse, about 1.2 for blunt rectangular links (DNV-RP-C205
    /// Table A-1; docs/model.md §2.4).
    #[serde(default = "one")]
    pub section_added_mass_factor: f64,
    /// Cross-flow drag coefficient of the jointed tail's sections (–): plate-like sections,
    /// not the hull's (docs/model.md §3.5).
    #[serde(default = "plate_cross_flow")]
    pub cross_flow_drag_coefficient: f64,
}

fn one() -> f64 {
    1.0
}

fn plate_cross_flow() -> f64 {
    1.2
}

impl TailParams {
    /// Checks the geometry; `hull_length_m` is 2a (the fin span may not exceed the body).
    pub fn validate(&self, prefix: &str, hull_length_m: f64) -> Result<(), ParamError> {
        check(
            (1..=64).contains(&self.joints),
            &format!("{prefix}.joints"),
            self.joints as f64,
            "must be between 1 and 64",
        )?;
        positive(&format!("{prefix}.link_length_m"), self.link_length_m)?;
        positive(&format!("{prefix}.fin_chord_m"), self.fin_chord_m)?;
        positive(&format!("{prefix}.fin_span_m"), self.fin_span_m)?;
        check(
            self.fin_span_m < hull_length_m,
            &format!("{prefix}.fin_span_m"),
            self.fin_span_m,
            &format!("must be smaller than the hull length 2a = {hull_length_m} m"),
        )?;
        positive(&format!("{prefix}.mass_kg"), self.mass_kg)?;
        positive(&format!("{prefix}.fin_thickness_m"), self.fin_thickness_m)?;
        check(
            self.fin_thickness_m < self.fin_chord_m,
            &format!("{prefix}.fin_thickness_m"),
            self.fin_thickness_m,
            &format!("must be smaller than the fin chord {} m", self.fin_chord_m),
        )?;
        crate::error::in_range(
            &format!("{prefix}.fin_density_kg_m3"),
            self.fin_density_kg_m3,
            100.0,
            20_000.0,
        )?;
        positive(&format!("{prefix}.root_depth_m"), self.root_depth_m)?;
        positive(&format!("{prefix}.peduncle_depth_m"), self.peduncle_depth_m)?;
        crate::error::in_range(
            &format!("{prefix}.section_added_mass_factor"),
            self.section_added_mass_factor,
            0.0,
            3.0,
        )?;
        crate::error::in_range(
            &format!("{prefix}.cross_flow_drag_coefficient"),
            self.cross_flow_drag_coefficient,
            0.0,
            5.0,
        )
    }

    /// Length of the jointed section, n·l (m).
    #[must_use]
    pub fn jointed_length_m(&self) -> f64 {
        self.joints as f64 * self.link_length_m
    }

    /// Caudal-fin planform area A_fin (m²): [`trapezoid_fin_area_m2`] of the peduncle depth,
    /// the trailing-edge span and the chord.
    #[must_use]
    pub fn fin_area_m2(&self) -> f64 {
        trapezoid_fin_area_m2(self.peduncle_depth_m, self.fin_span_m, self.fin_chord_m)
    }

    /// Depth of the jointed section a fraction `f` of the way from joint 1 (f = 0) to the
    /// peduncle (f = 1), tapering linearly (m).
    #[must_use]
    pub fn link_depth_m(&self, f: f64) -> f64 {
        self.root_depth_m + f * (self.peduncle_depth_m - self.root_depth_m)
    }

    /// Depth of the caudal fin a fraction `f` of its chord from the hinge (f = 0, the
    /// peduncle's depth) to the trailing edge (f = 1, the span): the trapezoid of
    /// [`TailParams::fin_area_m2`] (m).
    #[must_use]
    pub fn fin_depth_m(&self, f: f64) -> f64 {
        self.peduncle_depth_m + f * (self.fin_span_m - self.peduncle_depth_m)
    }

    /// Overall length of the tail behind joint 1, n·l + c_f (m).
    #[must_use]
    pub fn length_m(&self) -> f64 {
        self.jointed_length_m() + self.fin_chord_m
    }
}

/// Number of chordwise strips the caudal fin is divided into, for its added mass and its
/// resistive force (the depth is linear in the chord, so the midpoint rule integrates the
/// planform exactly).
pub const FIN_STRIPS: usize = 4;

/// Planform area of a caudal fin whose depth grows linearly from the peduncle's h_p at the
/// hinge to the span s at the trailing edge over the chord c (m²):
///
/// ```text
///   A_fin = (h_p + s)/2 · c
/// ```
///
/// The trapezoid is the planform the fin's added-mass strips integrate (docs/model.md §2.4),
/// so the fin's drag, its added mass and its thrust (∝ s²) follow one geometry; a forked or
/// lunate fin (a smaller area for the same span) is outside this planform.
#[must_use]
pub fn trapezoid_fin_area_m2(peduncle_depth_m: f64, span_m: f64, chord_m: f64) -> f64 {
    0.5 * (peduncle_depth_m + span_m) * chord_m
}

/// Trailing-edge kinematics in body axes, relative to the hull.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TipKinematics {
    /// Body x of the trailing edge (m, from the CO; negative: aft).
    pub x_m: f64,
    /// Body y of the trailing edge (m): the fin-tip lateral amplitude.
    pub y_m: f64,
    /// Fin angle ϕ_n to the centreline (rad), positive with the fin pointing to starboard.
    pub angle_rad: f64,
    /// Body-x velocity of the trailing edge relative to the hull (m/s).
    pub vx_m_s: f64,
    /// Body-y velocity of the trailing edge relative to the hull (m/s).
    pub vy_m_s: f64,
    /// Fin angular rate ϕ̇_n (rad/s).
    pub angle_rate_rad_s: f64,
    /// sin ϕ_n (from the rotation recurrence, no extra transcendental call).
    pub sin_angle: f64,
    /// cos ϕ_n.
    pub cos_angle: f64,
    /// cos(θ_i/2) = cos(Θ/2n), the tendon chord factor.
    pub cos_half_joint: f64,
}

/// One D-H link transform A = RotZ(θ)·TransZ(d)·TransX(a)·RotX(α) (Craig 1989, standard form).
#[must_use]
pub fn dh_matrix(theta_rad: f64, d_m: f64, a_m: f64, alpha_rad: f64) -> Matrix4<f64> {
    let (st, ct) = theta_rad.sin_cos();
    let (sa, ca) = alpha_rad.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a_m * ct, //
        st,
        ct * ca,
        -ct * sa,
        a_m * st, //
        0.0,
        sa,
        ca,
        d_m, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// General D-H forward kinematics of the tail for arbitrary joint angles: returns the tip
/// (x₀, y₀) in the base frame and the fin angle.
#[must_use]
pub fn dh_forward(
    joint_angles_rad: &[f64],
    link_length_m: f64,
    fin_chord_m: f64,
) -> (f64, f64, f64) {
    let mut t = Matrix4::identity();
    for &th in joint_angles_rad {
        t *= dh_matrix(th, 0.0, link_length_m, 0.0);
    }
    t *= dh_matrix(0.0, 0.0, fin_chord_m, 0.0);
    (t[(0, 3)], t[(1, 3)], t[(1, 0)].atan2(t[(0, 0)]))
}

/// Trailing-edge kinematics for a uniform bend Θ (θ_i = Θ/n) and bend rate Θ̇, in body axes
/// with joint 1 at body x = `root_x_m`. Closed form of [`dh_forward`] differentiated
/// analytically; one `sin_cos` and n complex rotations, no allocation.
#[inline]
#[must_use]
pub fn uniform_bend_tip(
    p: &TailParams,
    root_x_m: f64,
    bend_rad: f64,
    bend_rate_rad_s: f64,
) -> TipKinematics {
    let (sh, ch) = (bend_rad / (2.0 * p.joints as f64)).sin_cos();
    uniform_bend_tip_from_half_joint(p, root_x_m, bend_rad, sh, ch, bend_rate_rad_s)
}

/// [`uniform_bend_tip`] from sin and cos of half a joint angle, θ_i/2 = Θ/2n, which the tendon
/// geometry gives without a transcendental call (sin(Θ/2n) = ΔL/(2n b_t)); the joint angle's
/// own sine and cosine follow by the double-angle formulas.
///
/// With z = e^{iθ_i} the link directions are z^k, so the tip is l Σ z^k + c_f z^n and, every
/// link k turning at k Θ̇/n, its velocity is i Θ̇ (l/n Σ k z^k + c_f z^n): two sums, formed
/// here in two interleaved chains (odd and even k, each advanced by z²) so that the
/// rotations do not wait on each other. The geometric-series closed forms of the sums are not
/// used: Σ k z^k = (Σ z^k − n z^{n+1})/(1 − z) loses digits as 1/θ_i near a straight tail,
/// which the tail passes twice a beat. [`uniform_bend_tip_recurrence`] is the joint-by-joint
/// reference the tests hold this to.
#[inline]
#[must_use]
pub fn uniform_bend_tip_from_half_joint(
    p: &TailParams,
    root_x_m: f64,
    bend_rad: f64,
    sin_half_joint: f64,
    cos_half_joint: f64,
    bend_rate_rad_s: f64,
) -> TipKinematics {
    let n = p.joints;
    let (sd, cd) = (
        2.0 * sin_half_joint * cos_half_joint,
        1.0 - 2.0 * sin_half_joint * sin_half_joint,
    );
    // z² advances both chains.
    let (sd2, cd2) = (2.0 * sd * cd, cd * cd - sd * sd);
    // Chain a holds z^k, chain b z^(k+1), k odd.
    let (mut ca, mut sa, mut cb, mut sb) = (cd, sd, cd2, sd2);
    let (mut sxa, mut sya, mut kxa, mut kya) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut sxb, mut syb, mut kxb, mut kyb) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut c_last, mut s_last) = (1.0f64, 0.0f64);
    let mut k = 1usize;
    let mut kf = 1.0f64;
    while k < n {
        sxa += ca;
        sya += sa;
        kxa += kf * ca;
        kya += kf * sa;
        sxb += cb;
        syb += sb;
        kxb += (kf + 1.0) * cb;
        kyb += (kf + 1.0) * sb;
        (c_last, s_last) = (cb, sb);
        let can = ca * cd2 - sa * sd2;
        sa = sa * cd2 + ca * sd2;
        ca = can;
        let cbn = cb * cd2 - sb * sd2;
        sb = sb * cd2 + cb * sd2;
        cb = cbn;
        k += 2;
        kf += 2.0;
    }
    if k == n {
        sxa += ca;
        sya += sa;
        kxa += kf * ca;
        kya += kf * sa;
        (c_last, s_last) = (ca, sa);
    }
    let (c, s) = (c_last, s_last);
    let link_rate = p.link_length_m * bend_rate_rad_s / n as f64;
    let fin_rate = p.fin_chord_m * bend_rate_rad_s;
    let x0 = p.link_length_m * (sxa + sxb) + p.fin_chord_m * c;
    let y0 = p.link_length_m * (sya + syb) + p.fin_chord_m * s;
    let dx0 = -link_rate * (kya + kyb) - fin_rate * s;
    let dy0 = link_rate * (kxa + kxb) + fin_rate * c;
    let base = [x0, y0, dx0, dy0, s, c];
    tip_in_body_axes(&base, root_x_m, bend_rad, bend_rate_rad_s, cos_half_joint)
}

/// The trailing edge given in the D-H base frame (x₀ aft from joint 1, y₀ to starboard) as
/// [x₀, y₀, ẋ₀, ẏ₀, sin ϕ_n, cos ϕ_n], in body axes with joint 1 at body x = `root_x_m`
/// (x = root − x₀).
#[inline]
fn tip_in_body_axes(
    base: &[f64; 6],
    root_x_m: f64,
    bend_rad: f64,
    bend_rate_rad_s: f64,
    cos_half_joint: f64,
) -> TipKinematics {
    let [x0, y0, dx0, dy0, sin_angle, cos_angle] = *base;
    TipKinematics {
        x_m: root_x_m - x0,
        y_m: y0,
        angle_rad: bend_rad,
        vx_m_s: -dx0,
        vy_m_s: dy0,
        angle_rate_rad_s: bend_rate_rad_s,
        sin_angle,
        cos_angle,
        cos_half_joint,
    }
}

/// The joint-by-joint recurrence of [`uniform_bend_tip_from_half_joint`]: each link's
/// direction is the previous one rotated by θ_i = Θ/n, its contribution to the tip velocity
/// l (k/n) Θ̇ added as it comes (the form before the interleaved sums; kept as the reference
/// of the tests).
#[must_use]
pub fn uniform_bend_tip_recurrence(
    p: &TailParams,
    root_x_m: f64,
    bend_rad: f64,
    bend_rate_rad_s: f64,
) -> TipKinematics {
    let (sin_half_joint, cos_half_joint) = (bend_rad / (2.0 * p.joints as f64)).sin_cos();
    let n = p.joints as f64;
    let (sd, cd) = (
        2.0 * sin_half_joint * cos_half_joint,
        1.0 - 2.0 * sin_half_joint * sin_half_joint,
    );
    let (mut c, mut s) = (1.0f64, 0.0f64);
    let (mut x0, mut y0, mut dx0, mut dy0) = (0.0, 0.0, 0.0, 0.0);
    for k in 1..=p.joints {
        let cn = c * cd - s * sd;
        s = s * cd + c * sd;
        c = cn;
        let rate = p.link_length_m * (k as f64 / n) * bend_rate_rad_s;
        x0 += p.link_length_m * c;
        y0 += p.link_length_m * s;
        dx0 -= rate * s;
        dy0 += rate * c;
    }
    x0 += p.fin_chord_m * c;
    y0 += p.fin_chord_m * s;
    dx0 -= p.fin_chord_m * bend_rate_rad_s * s;
    dy0 += p.fin_chord_m * bend_rate_rad_s * c;
    let base = [x0, y0, dx0, dy0, s, c];
    tip_in_body_axes(&base, root_x_m, bend_rad, bend_rate_rad_s, cos_half_joint)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::assert_relative_eq;

    pub(crate) fn baseline() -> TailParams {
        TailParams {
            joints: 10,
            link_length_m: 0.025,
            fin_chord_m: 0.08,
            fin_span_m: 0.12,
            mass_kg: 0.3,
            fin_thickness_m: 0.003,
            fin_density_kg_m3: 1100.0,
            root_depth_m: 0.08,
            peduncle_depth_m: 0.04,
            section_added_mass_factor: 1.0,
            cross_flow_drag_coefficient: 1.2,
        }
    }

    #[test]
    fn closed_form_equals_the_denavit_hartenberg_product() {
        let p = baseline();
        let bend = 0.566;
        let (x0, y0, ang) = dh_forward(&[bend / 10.0; 10], p.link_length_m, p.fin_chord_m);
        let tip = uniform_bend_tip(&p, -0.3, bend, 0.0);
        // Same arithmetic in a different order: round-off only.
        assert_relative_eq!(tip.x_m, -0.3 - x0, epsilon = 1e-14);
        assert_relative_eq!(tip.y_m, y0, epsilon = 1e-14);
        assert_relative_eq!(tip.angle_rad, ang, epsilon = 1e-14);
        assert_relative_eq!(tip.sin_angle, bend.sin(), epsilon = 1e-14);
        assert_relative_eq!(tip.cos_angle, bend.cos(), epsilon = 1e-14);
        assert_relative_eq!(tip.cos_half_joint, (bend / 20.0).cos(), epsilon = 1e-14);
    }

    #[test]
    fn interleaved_sums_equal_the_joint_recurrence() {
        // Same sums in another order and grouping: round-off only (up to 64 rotations of
        // ≈ 1e-16 each, summed over 64 links: below 1e-13 m and m/s on tails up to 1.6 m at
        // up to ≈ 1.4 m/s); every joint count from 1 to 64 (odd and even ends of the two
        // chains), bends from straight to beyond the travel.
        for joints in 1..=64 {
            let p = TailParams {
                joints,
                ..baseline()
            };
            for bend in [0.0, 1e-9, -3e-4, 0.2, -0.566, 1.3] {
                let rate = 1.7;
                let a = uniform_bend_tip(&p, -0.3, bend, rate);
                let b = uniform_bend_tip_recurrence(&p, -0.3, bend, rate);
                assert_relative_eq!(a.x_m, b.x_m, epsilon = 1e-13);
                assert_relative_eq!(a.y_m, b.y_m, epsilon = 1e-13);
                assert_relative_eq!(a.vx_m_s, b.vx_m_s, epsilon = 1e-13);
                assert_relative_eq!(a.vy_m_s, b.vy_m_s, epsilon = 1e-13);
                assert_relative_eq!(a.sin_angle, b.sin_angle, epsilon = 1e-13);
                assert_relative_eq!(a.cos_angle, b.cos_angle, epsilon = 1e-13);
            }
        }
    }

    #[test]
    fn straight_tail_lies_on_the_centreline() {
        let p = baseline();
        let tip = uniform_bend_tip(&p, -0.3, 0.0, 0.0);
        assert_relative_eq!(tip.x_m, -0.3 - 0.25 - 0.08, epsilon = 1e-15);
        assert_relative_eq!(tip.y_m, 0.0, epsilon = 1e-15);
    }

    #[test]
    fn baseline_tip_amplitude_matches_model_reference() {
        // docs/model.md §1.2: Θ_max = 32° gives a tip amplitude of ≈ 0.118 m.
        let tip = uniform_bend_tip(&baseline(), -0.3, 0.566, 0.0);
        assert_relative_eq!(tip.y_m, 0.118, max_relative = 5e-3);
    }

    #[test]
    fn tip_velocity_is_the_time_derivative_of_the_position() {
        // Θ(t) = 0.5 sin(2πt); central difference, h = 1e-6 s: error ≈ 1e-10 relative.
        let p = baseline();
        let bend = |t: f64| 0.5 * (2.0 * std::f64::consts::PI * t).sin();
        let (t, h) = (0.13, 1e-6);
        let rate = 0.5 * 2.0 * std::f64::consts::PI * (2.0 * std::f64::consts::PI * t).cos();
        let tip = uniform_bend_tip(&p, -0.3, bend(t), rate);
        let a = uniform_bend_tip(&p, -0.3, bend(t + h), 0.0);
        let b = uniform_bend_tip(&p, -0.3, bend(t - h), 0.0);
        assert_relative_eq!(tip.vx_m_s, (a.x_m - b.x_m) / (2.0 * h), max_relative = 1e-6);
        assert_relative_eq!(tip.vy_m_s, (a.y_m - b.y_m) / (2.0 * h), max_relative = 1e-6);
    }
}
