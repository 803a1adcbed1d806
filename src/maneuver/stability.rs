//! Directional stability of the straight run (docs/model.md §8.4): the motion linearised
//! about the steady straight run at full throttle, from the model's own forces, by central
//! differences of the simulation itself.
//!
//! The straight run of a propeller or torpedo vehicle is an equilibrium; that of a tail-beat
//! vehicle is periodic. One method covers both: the map P that takes a disturbance δx of the
//! hull's state at a beat's start to its value one period T later (the monodromy matrix of
//! Floquet theory; for an equilibrium P = e^{AT}, whose eigenvalues give A's), formed column by
//! column from runs disturbed by ±h (central differences, error O(h²)):
//!
//! ```text
//!   P e_j = [x(T; x₀ + h e_j) − x(T; x₀ − h e_j)] / 2h,   μ_i = eig(P),   λ_i = ln μ_i / T
//! ```
//!
//! The states are a lateral set (sway v, roll rate p, yaw rate r, roll angle φ, heading ψ) and a
//! longitudinal set (surge u, heave w, pitch rate q, pitch angle θ, depth z). The straight run
//! of a port–starboard symmetric vehicle without a tail beat separates them exactly; a tail
//! beat couples them (a surge disturbance changes the beat's lateral oscillation, seen at the
//! beat's start as a change of v, p, r and φ), so P is formed on both sets together, with the
//! heading and the depth left out when the motion does not depend on them (their column is
//! the unit vector, their multiplier 1) and kept when an autopilot holds them (the exponents
//! are then the closed loop's); the position in the horizontal plane is always left out. Each
//! mode counts for the set that holds at least 1 % of its eigenvector (in scaled states): a
//! mode shared by the sets counts for both. Re λ < 0 for every
//! exponent: a disturbance of the straight run dies out. The sway–yaw block of the map
//! alone (rows and columns v, r: roll's coupling left out) gives the classical index: λ₁λ₂ is the determinant of the sway–yaw
//! generator M⁻¹ ∂F/∂(v, r), whose sign is that of C = Y_v N_r − N_v (Y_r − m u) (Abkowitz
//! 1964, *Lectures on Ship Hydrodynamics*, §4; Fossen 2021 §7.1), made dimensionless by
//! (L/U)². Named simplifications: the actuators' own state (servo, motor) is not disturbed
//! (they follow their commands within a few tens of milliseconds, much faster than the hull);
//! the beat period is rounded to whole vehicle steps.

use serde::{Deserialize, Serialize};

use super::metrics::define_metrics;
use super::{straight_approach, too_short};
use crate::error::SimError;
use crate::model::vehicle::{Input, Vehicle};
use crate::sim::{SimSettings, Trajectory};

/// Settings of the stability analysis (`[maneuvers.stability]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StabilitySettings {
    /// Straight run at full throttle from rest before the analysis (s; lengthened to whole
    /// beat periods).
    pub approach_s: f64,
    /// Period of the map for a vehicle without a tail beat (s); a tail-beat vehicle uses its
    /// beat period.
    pub map_s: f64,
    /// Disturbance h relative to the state's scale: U for velocities, U/L for rates, 1 rad
    /// for angles (–).
    pub relative_disturbance: f64,
}

impl Default for StabilitySettings {
    fn default() -> Self {
        Self {
            approach_s: 60.0,
            map_s: 1.0,
            relative_disturbance: 1e-4,
        }
    }
}

define_metrics! {
/// Directional stability of the straight run at full throttle.
pub struct StabilityMetrics {
    /// Cycle-mean surge speed U of the straight run the motion is linearised about (m/s).
    pub straight_speed_m_s: f64,
    /// Largest real part of the lateral exponents (the modes with at least 1 % in sway, roll,
    /// yaw, roll angle; 1/s): < 0 when a sideways or yaw disturbance of the straight run dies
    /// out, > 0 when it grows.
    pub lateral_exponent_per_s: f64,
    /// Time constant −1/λ of the slowest lateral mode (s): how long a yaw disturbance takes to
    /// fall to 1/e. Not defined (NaN) when the straight run is laterally unstable.
    pub lateral_time_constant_s: f64,
    /// Frequency of the slowest lateral mode, |Im λ|/2π (Hz): 0 for a mode that decays
    /// without oscillating.
    pub lateral_frequency_hz: f64,
    /// Largest real part of the longitudinal exponents (the modes with at least 1 % in surge,
    /// heave, pitch, pitch angle; 1/s). A tail-beat vehicle's slowest mode may count for both.
    pub longitudinal_exponent_per_s: f64,
    /// Larger real part of the two exponents of the map's sway–yaw block (rows and
    /// columns v, r; roll's coupling left out; 1/s).
    pub sway_yaw_exponent_per_s: f64,
    /// Sway–yaw stability index λ₁λ₂ (L/U)² (–), L the hull length: the determinant of the
    /// sway–yaw generator, of the sign of Y_v N_r − N_v (Y_r − m u) (Abkowitz 1964); with
    /// both exponents negative, > 0. Near 0 the turn and the overshoot are hypersensitive.
    pub sway_yaw_index: f64,
}
}

/// The lateral states of x = [η; ν]: v, p, r, φ, and the heading ψ.
const LATERAL: [usize; 5] = [7, 9, 11, 3, 5];
/// The longitudinal states: u, w, q, θ, and the depth z.
const LONGITUDINAL: [usize; 5] = [6, 8, 10, 4, 2];

/// A complex number as (re, im), enough for the eigenvalues here.
type Complex = (f64, f64);

/// The straight run the analysis linearises about: the approach at full throttle, the map
/// period, and the scales of the disturbances.
struct Straight<'v, V: Vehicle> {
    /// The run at the end of the approach, at `t0`.
    run: crate::sim::Run<'v, V>,
    /// The same run one map period on.
    base: crate::sim::Run<'v, V>,
    t0: f64,
    /// The map period: one beat (or `map_s`), in whole vehicle steps (s).
    map_s: f64,
    /// Mean surge speed over that period (m/s).
    speed: f64,
    /// Hull length (m).
    length: f64,
}

impl<'v, V: Vehicle> Straight<'v, V> {
    fn new(v: &'v V, sim: &SimSettings, s: &StabilitySettings) -> Result<Self, SimError> {
        let h = sim.dt_vehicle_s;
        let period = v.oscillation_period_s(1.0).unwrap_or(s.map_s);
        let steps = (period / h).round().max(1.0);
        let map_s = steps * h;
        let approach = (s.approach_s / map_s).ceil() * map_s;
        if approach < 2.0 * map_s {
            return Err(too_short(
                "maneuvers.stability.approach_s",
                s.approach_s,
                &format!("must span at least two map periods ({map_s} s each)"),
            ));
        }
        let run = straight_approach(v, sim, "maneuvers.stability.approach_s", approach)?;
        let t0 = run.time_s();
        let mut base = run.clone();
        base.advance(t0 + map_s, &mut straight_input)?;
        let traj = base.trajectory();
        let n0 = traj.len() - steps as usize - 1;
        let speed = traj.nu[n0..].iter().skip(1).map(|n| n[0]).sum::<f64>() / steps;
        Ok(Self {
            run,
            base,
            t0,
            map_s,
            speed,
            length: 2.0 * v.hull().p.semi_major_m,
        })
    }

    /// The scale of state `i` of x = [η; ν]: U for velocities, U/L for rates, 1 for angles
    /// and positions.
    fn scale(&self, i: usize) -> f64 {
        let u = self.speed.abs().max(0.1);
        match i {
            6..=8 => u,
            9..=11 => u / self.length,
            _ => 1.0,
        }
    }
}

/// The straight run's stability (module doc).
///
/// # Errors
/// A diverging simulation; an approach too short for the map.
pub fn stability<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &StabilitySettings,
) -> Result<(StabilityMetrics, Trajectory), SimError> {
    let st = Straight::new(v, sim, s)?;
    let map = |states: &[usize]| -> Result<Vec<Vec<f64>>, SimError> {
        let n = states.len();
        let mut p = vec![vec![0.0; n]; n];
        for (j, &sj) in states.iter().enumerate() {
            let dx = s.relative_disturbance * st.scale(sj);
            let end = |sign: f64| -> Result<nalgebra::SVector<f64, 12>, SimError> {
                let mut r = st.run.clone();
                r.disturb(sj, sign * dx);
                r.advance(st.t0 + st.map_s, &mut straight_input)?;
                Ok(r.state())
            };
            let (a, b) = (end(1.0)?, end(-1.0)?);
            for (i, &si) in states.iter().enumerate() {
                p[i][j] = (a[si] - b[si]) / (2.0 * dx);
            }
        }
        Ok(p)
    };
    // λ = ln μ / T.
    let exponent = |(re, im): Complex| (re.hypot(im).ln() / st.map_s, im.atan2(re) / st.map_s);
    let exponents =
        |p: &[Vec<f64>]| -> Vec<Complex> { eigenvalues(p).into_iter().map(exponent).collect() };
    let slowest = |l: &[Complex]| {
        l.iter().copied().fold(
            (f64::NEG_INFINITY, 0.0),
            |a, b| if b.0 > a.0 { b } else { a },
        )
    };
    // Both sets in one map: [v, p, r, φ, ψ, u, w, q, θ, z], made dimensionless by the states'
    // scales (eigenvalues do not change, the modes' shares become comparable).
    let all: Vec<usize> = LATERAL.iter().chain(LONGITUDINAL.iter()).copied().collect();
    let mut full = map(&all)?;
    for (i, row) in full.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x *= st.scale(all[j]) / st.scale(all[i]);
        }
    }
    // The sway–yaw block (rows and columns v, r): the same runs.
    let sway_yaw = exponents(&[vec![full[0][0], full[0][2]], vec![full[2][0], full[2][2]]]);
    let (kept, reduced) = without_neutral(&full, &[4, 9]);
    let modes = modes(&reduced);
    let share = |m: &Mode, lateral: bool| -> f64 {
        kept.iter()
            .zip(&m.shares)
            .filter(|(&k, _)| (k < 5) == lateral)
            .map(|(_, s)| s)
            .sum()
    };
    let of_set = |lateral: bool| -> Vec<Complex> {
        modes
            .iter()
            .filter(|m| share(m, lateral) >= MIXED_SHARE)
            .map(|m| exponent(m.multiplier))
            .collect()
    };
    let lateral = of_set(true);
    let longitudinal = of_set(false);
    let (lat, lat_im) = slowest(&lateral);
    // λ₁λ₂: for a complex pair |λ|², for two real exponents their product.
    let det = {
        let ((a, b), (c, d)) = (sway_yaw[0], sway_yaw[1]);
        a * c - b * d
    };
    let u = st.speed.abs().max(1e-9);
    let metrics = StabilityMetrics {
        straight_speed_m_s: st.speed,
        lateral_exponent_per_s: lat,
        lateral_time_constant_s: if lat < 0.0 { -1.0 / lat } else { f64::NAN },
        lateral_frequency_hz: lat_im.abs() / (2.0 * std::f64::consts::PI),
        longitudinal_exponent_per_s: slowest(&longitudinal).0,
        sway_yaw_exponent_per_s: slowest(&sway_yaw).0,
        sway_yaw_index: det * (st.length / u).powi(2),
    };
    Ok((metrics, st.base.trajectory().clone()))
}

/// The map without those of the states `candidates` (the heading, the depth) that the motion
/// does not depend on: a column that is the unit vector (a disturbed heading leaves every
/// other state as it was, to round-off), multiplier 1. A vehicle flown on a heading or depth
/// hold keeps it: its exponents are then those of the closed loop. Returns the kept states'
/// indices into `p` and the reduced map.
fn without_neutral(p: &[Vec<f64>], candidates: &[usize]) -> (Vec<usize>, Vec<Vec<f64>>) {
    let n = p.len();
    let kept: Vec<usize> = (0..n)
        .filter(|&j| {
            !candidates.contains(&j)
                || !(0..n).all(|i| {
                    let want = if i == j { 1.0 } else { 0.0 };
                    (p[i][j] - want).abs() < 1e-9
                })
        })
        .collect();
    let reduced = kept
        .iter()
        .map(|&i| kept.iter().map(|&j| p[i][j]).collect())
        .collect();
    (kept, reduced)
}

/// A mode counts for a set (lateral or longitudinal) when at least this share of its
/// eigenvector's squared norm (in scaled states) lies in the set's states. The straight run of
/// a propeller or torpedo vehicle is symmetric, its modes lie wholly in one set (shares 0 or 1
/// to round-off); a tail beat couples the sets (the beat's lateral oscillation changes with a
/// surge disturbance), and a mode shared between them counts for both.
const MIXED_SHARE: f64 = 0.01;

/// One eigenvalue μ of the map and its mode's share in each state.
struct Mode {
    multiplier: Complex,
    shares: Vec<f64>,
}

/// The eigenvalues of `p` with their modes: each eigenvector the right singular vector of the
/// smallest singular value of P − μI, its squared moduli normalised to sum to 1.
fn modes(p: &[Vec<f64>]) -> Vec<Mode> {
    let n = p.len();
    eigenvalues(p)
        .into_iter()
        .map(|(re, im)| {
            let m = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                let d = if i == j { 1.0 } else { 0.0 };
                nalgebra::Complex::new(p[i][j] - d * re, -d * im)
            });
            let svd = m.svd(false, true);
            let k = svd.singular_values.argmin().0;
            let shares: Vec<f64> = svd
                .v_t
                .map(|vt| (0..n).map(|i| vt[(k, i)].norm_sqr()).collect())
                .unwrap_or_else(|| vec![1.0 / n as f64; n]);
            let total: f64 = shares.iter().sum();
            Mode {
                multiplier: (re, im),
                shares: shares.iter().map(|s| s / total).collect(),
            }
        })
        .collect()
}

/// Full throttle, straight ahead.
fn straight_input(_: f64, _: &crate::math::Eta, _: &crate::math::Nu) -> Input {
    Input {
        throttle: 1.0,
        steer: 0.0,
        servo_rad: None,
        switch: None,
    }
}

/// Eigenvalues (re, im) of a small real square matrix given by rows (nalgebra's Schur form).
fn eigenvalues(p: &[Vec<f64>]) -> Vec<Complex> {
    let n = p.len();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| p[i][j]);
    m.complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect()
}

/// The lateral deviation of a straight run disturbed in state `i` of x = [η; ν] (by the
/// analysis's h) from the undisturbed run, sampled at the end of each of `periods` map
/// periods: (time since the disturbance (s), the deviation of v, p, r, φ, each over its
/// scale, as a Euclidean norm relative to h). The simulated decay that the tests hold the
/// exponents to.
///
/// # Errors
/// A diverging simulation; an approach too short for the map.
pub fn lateral_deviation<V: Vehicle>(
    v: &V,
    sim: &SimSettings,
    s: &StabilitySettings,
    i: usize,
    periods: usize,
) -> Result<Vec<(f64, f64)>, SimError> {
    let st = Straight::new(v, sim, s)?;
    let dx = s.relative_disturbance * st.scale(i);
    let (mut base, mut moved) = (st.run.clone(), st.run.clone());
    moved.disturb(i, dx);
    let mut out = Vec::with_capacity(periods);
    for k in 1..=periods {
        let t = st.t0 + k as f64 * st.map_s;
        base.advance(t, &mut straight_input)?;
        moved.advance(t, &mut straight_input)?;
        let (a, b) = (base.state(), moved.state());
        let norm = LATERAL[..4]
            .iter()
            .map(|&j| ((b[j] - a[j]) / st.scale(j)).powi(2))
            .sum::<f64>()
            .sqrt()
            / s.relative_disturbance;
        out.push((k as f64 * st.map_s, norm));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_block_diagonal_map_has_modes_wholly_in_one_block_and_a_coupled_one_shares() {
        let p = vec![
            vec![0.5, 0.0, 0.0],
            vec![0.0, 0.8, 0.0],
            vec![0.0, 0.0, 0.3],
        ];
        for m in modes(&p) {
            let big = m.shares.iter().copied().fold(0.0, f64::max);
            assert_relative_eq!(big, 1.0, epsilon = 1e-12);
        }
        // [[a, c], [c, a]]: modes (1, ±1)/√2, half in each state.
        for m in modes(&[vec![0.5, 0.2], vec![0.2, 0.5]]) {
            assert_relative_eq!(m.shares[0], 0.5, epsilon = 1e-12);
        }
        // A neutral heading (unit column) is dropped, a held one kept.
        let (kept, r) = without_neutral(&[vec![0.5, 0.0], vec![0.1, 1.0]], &[1]);
        assert_eq!((kept, r.len()), (vec![0], 1));
        let (kept, _) = without_neutral(&[vec![0.5, 0.1], vec![0.1, 0.9]], &[1]);
        assert_eq!(kept, vec![0, 1]);
    }

    #[test]
    fn eigenvalues_of_a_rotation_and_a_diagonal() {
        let mut e = eigenvalues(&[vec![0.0, -2.0], vec![2.0, 0.0]]);
        e.sort_by(|a, b| a.1.total_cmp(&b.1));
        assert_relative_eq!(e[0].0, 0.0, epsilon = 1e-14);
        assert_relative_eq!(e[0].1, -2.0, epsilon = 1e-14);
        assert_relative_eq!(e[1].1, 2.0, epsilon = 1e-14);
        let mut d = eigenvalues(&[vec![0.5, 0.0], vec![0.0, 0.25]]);
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_relative_eq!(d[0].0, 0.25, epsilon = 1e-14);
        assert_relative_eq!(d[1].0, 0.5, epsilon = 1e-14);
    }
}
