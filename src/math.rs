//! Fixed-size types and the notation of Fossen (2021), *Handbook of Marine Craft
//! Hydrodynamics and Motion Control*:
//!
//! ```text
//!   M ν̇ + C(ν) ν + D(ν) ν + g(η) = τ          (Seed eq. 3; Fossen eq. 6.1)
//!   η̇ = J(η) ν,  J = blockdiag(J₁(η₂), J₂(η₂)) (Seed eqs. 8–9; Fossen eqs. 2.40–2.41)
//! ```
//!
//! Body axes: x forward, y starboard, z down; NED earth frame; ZYX Euler angles
//! (docs/model.md §0, §4).

/// 3-vector of `f64`.
pub type Vector3 = nalgebra::Vector3<f64>;
/// 6-vector of `f64`.
pub type Vector6 = nalgebra::Vector6<f64>;
/// 3×3 matrix of `f64`.
pub type Matrix3 = nalgebra::Matrix3<f64>;
/// 6×6 matrix of `f64`.
pub type Matrix6 = nalgebra::Matrix6<f64>;
/// ν = [u v w p q r]ᵀ, body-axis velocities (m/s, rad/s).
pub type Nu = Vector6;
/// η = [x y z φ θ ψ]ᵀ, NED position (m) and ZYX Euler angles (rad).
pub type Eta = Vector6;
/// τ = [X Y Z K M N]ᵀ, generalised force in body axes (N, N·m).
pub type Tau = Vector6;

/// Standard gravity (m/s²).
pub const G_M_S2: f64 = 9.81;

use nalgebra::SVector;

/// Skew-symmetric matrix S(a) with S(a) b = a × b (Fossen eq. 2.10; MSS `Smtrx.m`).
#[must_use]
pub fn skew(a: &Vector3) -> Matrix3 {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// sin x and cos x together, inline: Cody–Waite reduction by π/2 in two parts and the
/// minimax kernels of fdlibm (Sun Microsystems 1993; as in musl's `__sin`, `__cos`,
/// `__rem_pio2`), within 1 ulp of the correctly rounded values (tested against `std`). The
/// hot loops call it instead of the C library's `sincos`, whose call and general range
/// reduction cost more than the kernels themselves; beyond |x| = 2²⁰ π/2 it defers to `std`.
#[inline(always)]
#[must_use]
#[allow(clippy::excessive_precision)] // fdlibm's constants as published
pub fn sin_cos(x: f64) -> (f64, f64) {
    const PIO4: f64 = std::f64::consts::FRAC_PI_4;
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    // π/2 as 33 bits + the rest (fdlibm pio2_1, pio2_1t).
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
    const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
    const TOINT: f64 = 1.5 / f64::EPSILON;
    let a = x.abs();
    if a <= PIO4 {
        return (kernel_sin(x, 0.0), kernel_cos(x, 0.0));
    }
    if a.is_nan() || a >= 1_647_099.0 {
        // |x| ≥ 2²⁰ π/2, or not finite.
        return x.sin_cos();
    }
    // n = round(x · 2/π) without a libm call; r = x − n π/2 as y0 + y1.
    let fnum = (x * INV_PIO2 + TOINT) - TOINT;
    let n = fnum as i64;
    let r = x - fnum * PIO2_1;
    let w = fnum * PIO2_1T;
    let y0 = r - w;
    let y1 = (r - y0) - w;
    let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// fdlibm's sine kernel on |x| ≤ π/4, with the tail y of a reduced argument x + y.
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's constants as published
fn kernel_sin(x: f64, y: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// fdlibm's cosine kernel on |x| ≤ π/4, with the tail y of a reduced argument x + y.
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's constants as published
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// asin x, inline for |x| < ½ by fdlibm's rational approximation (as musl's `asin`), within
/// 1 ulp (tested against `std`); `std` elsewhere.
#[inline]
#[must_use]
#[allow(clippy::excessive_precision)] // fdlibm's constants as published
pub fn asin(x: f64) -> f64 {
    const P0: f64 = 1.666_666_666_666_666_574_15e-01;
    const P1: f64 = -3.255_658_186_224_009_154_05e-01;
    const P2: f64 = 2.012_125_321_348_629_258_81e-01;
    const P3: f64 = -4.005_553_450_067_941_140_27e-02;
    const P4: f64 = 7.915_349_942_898_145_321_76e-04;
    const P5: f64 = 3.479_331_075_960_211_675_70e-05;
    const Q1: f64 = -2.403_394_911_734_414_218_78e+00;
    const Q2: f64 = 2.020_945_760_233_505_694_71e+00;
    const Q3: f64 = -6.882_839_716_054_532_930_30e-01;
    const Q4: f64 = 7.703_815_055_590_193_527_91e-02;
    if x.is_nan() || x.abs() >= 0.5 {
        return x.asin();
    }
    let z = x * x;
    let p = z * (P0 + z * (P1 + z * (P2 + z * (P3 + z * (P4 + z * P5)))));
    let q = 1.0 + z * (Q1 + z * (Q2 + z * (Q3 + z * Q4)));
    x + x * (p / q)
}

/// Sines and cosines of the ZYX Euler angles (φ, θ, ψ): computed once per evaluation of the
/// vehicle's rate and shared by J₁, J₂ and g(η).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerTrig {
    /// sin φ.
    pub sin_phi: f64,
    /// cos φ.
    pub cos_phi: f64,
    /// sin θ.
    pub sin_theta: f64,
    /// cos θ.
    pub cos_theta: f64,
    /// sin ψ.
    pub sin_psi: f64,
    /// cos ψ.
    pub cos_psi: f64,
}

impl EulerTrig {
    /// Three [`sin_cos`].
    #[inline]
    #[must_use]
    pub fn new(phi_rad: f64, theta_rad: f64, psi_rad: f64) -> Self {
        let (sin_phi, cos_phi) = sin_cos(phi_rad);
        let (sin_theta, cos_theta) = sin_cos(theta_rad);
        let (sin_psi, cos_psi) = sin_cos(psi_rad);
        Self {
            sin_phi,
            cos_phi,
            sin_theta,
            cos_theta,
            sin_psi,
            cos_psi,
        }
    }
}

/// Rotation matrix R_zyx(φ, θ, ψ) = J₁(η₂), body → NED (Fossen eq. 2.18; MSS `Rzyx.m`).
#[must_use]
pub fn rzyx(phi_rad: f64, theta_rad: f64, psi_rad: f64) -> Matrix3 {
    rzyx_trig(&EulerTrig::new(phi_rad, theta_rad, psi_rad))
}

/// [`rzyx`] from the angles' sines and cosines.
#[inline]
#[must_use]
pub fn rzyx_trig(t: &EulerTrig) -> Matrix3 {
    let (sphi, cphi, sth, cth, spsi, cpsi) = (
        t.sin_phi,
        t.cos_phi,
        t.sin_theta,
        t.cos_theta,
        t.sin_psi,
        t.cos_psi,
    );
    Matrix3::new(
        cpsi * cth,
        -spsi * cphi + cpsi * sth * sphi,
        spsi * sphi + cpsi * cphi * sth,
        spsi * cth,
        cpsi * cphi + sphi * sth * spsi,
        -cpsi * sphi + sth * spsi * cphi,
        -sth,
        cth * sphi,
        cth * cphi,
    )
}

/// Euler-angle rate transform T_zyx(φ, θ) = J₂(η₂) (Fossen eq. 2.29; MSS `Tzyx.m`).
/// Singular at θ = ±90°, which planar manoeuvres never approach.
#[must_use]
pub fn tzyx(phi_rad: f64, theta_rad: f64) -> Matrix3 {
    tzyx_trig(&EulerTrig::new(phi_rad, theta_rad, 0.0))
}

/// [`tzyx`] from the angles' sines and cosines (tan θ = sin θ / cos θ).
#[inline]
#[must_use]
pub fn tzyx_trig(t: &EulerTrig) -> Matrix3 {
    let (sphi, cphi, cth) = (t.sin_phi, t.cos_phi, t.cos_theta);
    let tth = t.sin_theta / cth;
    Matrix3::new(
        1.0,
        sphi * tth,
        cphi * tth,
        0.0,
        cphi,
        -sphi,
        0.0,
        sphi / cth,
        cphi / cth,
    )
}

/// Smallest signed angle, mapped to [−π, π) (MSS `ssa.m`).
#[must_use]
pub fn ssa(angle_rad: f64) -> f64 {
    (angle_rad + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

/// One classic four-stage Runge–Kutta step of ẋ = f(x) over `h_s`, inputs held over the step
/// (MSS `rk4.m`). Both loops of the multirate scheme use it (docs/model.md §7); fixed steps keep a
/// cost function a smooth function of the design (house style R6).
#[inline]
#[must_use]
pub fn rk4_step<const N: usize>(
    x: &SVector<f64, N>,
    h_s: f64,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (0.5 * h_s)));
    let k3 = f(&(x + k2 * (0.5 * h_s)));
    let k4 = f(&(x + k3 * h_s));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h_s / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    #[test]
    fn harmonic_oscillator_error_falls_with_the_fourth_power_of_the_step() {
        // ẍ = −x from (1, 0): exact x(t) = cos t. Global RK4 error is O(h⁴): halving h must
        // cut it by ≈ 16 (accept 12–20 for the pre-asymptotic constant).
        let err = |h: f64| {
            let n = (2.0 / h).round() as usize;
            let mut x = Vector2::new(1.0, 0.0);
            for _ in 0..n {
                x = rk4_step(&x, h, |s| Vector2::new(s[1], -s[0]));
            }
            (x[0] - 2.0f64.cos()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
        assert_relative_eq!(err(0.01), 0.0, epsilon = 1e-9);
    }

    /// Distance in units in the last place (of the larger magnitude; 0 for equal values).
    fn ulps(a: f64, b: f64) -> f64 {
        if a.to_bits() == b.to_bits() {
            return 0.0;
        }
        let scale = a.abs().max(b.abs());
        (a - b).abs() / (scale * f64::EPSILON).max(f64::MIN_POSITIVE)
    }

    #[test]
    fn inline_sin_cos_and_asin_agree_with_std_to_an_ulp_or_two() {
        // Deterministic sweep over the reduced range, every quadrant, large headings and the
        // hand-over to std; within 2 ulp of std (each within 1 ulp of the true value), or
        // within 2e-16 absolute where the value itself is near zero.
        let mut x = -1000.0f64;
        while x < 1000.0 {
            for v in [x, x * 1e-3, x * 1e-6, x * 2000.0] {
                let (s, c) = sin_cos(v);
                let (s0, c0) = v.sin_cos();
                assert!(
                    ulps(s, s0) <= 2.0 || (s - s0).abs() < 2e-16,
                    "sin({v}) {s} {s0}"
                );
                assert!(
                    ulps(c, c0) <= 2.0 || (c - c0).abs() < 2e-16,
                    "cos({v}) {c} {c0}"
                );
            }
            x += 0.012_345_678_9;
        }
        for k in -40..=40 {
            let v = f64::from(k) * std::f64::consts::FRAC_PI_2;
            let (s, c) = sin_cos(v);
            let (s0, c0) = v.sin_cos();
            assert!(
                (s - s0).abs() < 2e-16 * v.abs().max(1.0)
                    && (c - c0).abs() < 2e-16 * v.abs().max(1.0)
            );
        }
        let mut x = -1.0f64;
        while x <= 1.0 {
            assert!(ulps(asin(x), x.asin()) <= 2.0, "asin({x})");
            x += 0.000_123_4;
        }
        assert_eq!(asin(1e-300).to_bits(), 1e-300f64.to_bits());
        assert!(sin_cos(f64::NAN).0.is_nan() && asin(f64::NAN).is_nan());
    }

    #[test]
    fn skew_matrix_is_the_cross_product() {
        let a = Vector3::new(1.0, -2.0, 0.5);
        let b = Vector3::new(0.3, 0.7, -1.1);
        assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-15);
    }

    #[test]
    fn rotation_is_orthonormal_with_unit_determinant() {
        let r = rzyx(0.3, -0.2, 2.5);
        // Round-off only: products of a few sines and cosines.
        assert_relative_eq!(r.transpose() * r, Matrix3::identity(), epsilon = 1e-14);
        assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-14);
    }

    #[test]
    fn pure_yaw_rotates_surge_into_north_east() {
        let r = rzyx(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert_relative_eq!(r * Vector3::x(), Vector3::y(), epsilon = 1e-15);
    }

    #[test]
    fn ssa_wraps_into_half_open_interval() {
        assert_relative_eq!(
            ssa(3.0 * std::f64::consts::PI / 2.0),
            -std::f64::consts::FRAC_PI_2,
            epsilon = 1e-12
        );
        assert_relative_eq!(ssa(0.25), 0.25, epsilon = 1e-15);
    }
}

/// FNV-1a's 64-bit offset basis: the hash of no bytes.
pub const FNV1A_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bit, continued over `bytes` from the hash `h` (start from [`FNV1A_OFFSET`]): a
/// stable hash (std's hasher is not stable across releases) for checksums and fingerprints.
#[must_use]
pub fn fnv1a_update(h: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// FNV-1a, 64 bit, of `bytes`.
#[must_use]
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_update(FNV1A_OFFSET, bytes)
}

#[cfg(test)]
mod fnv_tests {
    use super::*;

    #[test]
    fn fnv1a_gives_the_published_test_vectors_and_streams() {
        // The FNV reference test vectors (Fowler, Noll & Vo; IETF draft-eastlake-fnv).
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
        assert_eq!(fnv1a_update(fnv1a(b"foo"), b"bar"), fnv1a(b"foobar"));
    }
}
