//! A fast first estimate of the surge coefficients from the surge equation alone, as a
//! sign-constrained linear least-squares problem solved with Clarabel.
//!
//! Model (Fossen's surge equation with the tail's cycle-averaged thrust; docs/model.md §3, §5):
//!
//! (m + m_a) u̇ = s f² − k u|u|,
//!
//! with m the dry mass, m_a = −X_u̇ the surge added mass, s a thrust scale (the Lighthill mean
//! thrust grows as the square of the beat frequency at a fixed amplitude), and k = ½ ρ C_D A the
//! quadratic drag. This equation is homogeneous in (m + m_a, s, k): scaling all three by the same
//! factor fits any data equally well, so forward runs alone cannot separate the added mass from
//! the thrust scale (an absolute force reference — a bollard pull or a tow test — would). The
//! first estimate therefore fixes m + m_a at the hull's value (dry mass plus Lamb's added mass,
//! docs/model.md §3.3) and estimates θ = (s, k). To avoid differentiating noisy speeds it uses the
//! integral form over whole tail-beat periods [t_j, t_j + 1/f] (which also averages the thrust's
//! oscillation out):
//!
//! (m + m_a) Δu_j = s ∫ f² dt − k ∫ u|u| dt,
//!
//! and θ solves min ‖A θ − y‖² subject to θ ≥ 0 (positive thrust and drag), a convex QP:
//! min ½ θᵀ(AᵀA)θ − (Aᵀy)ᵀθ, −θ + s = 0, s ∈ ℝ₊².
//!
//! What it estimates is the *effective* quadratic drag: Lighthill's thrust falls with speed
//! (its −U²θ² recoil term), and that fall is indistinguishable from drag in this equation, so
//! k exceeds the hull's ½ ρ C_D A by the recoil share. It is a starting point for the
//! nonlinear fit, which models the tail in full.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::data::{Channel, InputKind, Run};

/// The linear first estimate of the surge coefficients, conditional on the surge mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurgeEstimate {
    /// Surge mass m + m_a the estimate is conditional on (kg).
    pub surge_mass_kg: f64,
    /// Thrust scale s in T = s f² (N·s²).
    pub thrust_scale_n_s2: f64,
    /// Effective quadratic drag k (kg/m).
    pub drag_kg_per_m: f64,
    /// Windows (equations) used.
    pub windows: usize,
    /// RMS of the equation residual relative to the RMS of y.
    pub relative_residual: f64,
}

/// Integral-form rows of one run: (regressors, y).
fn rows(run: &Run, surge_mass_kg: f64) -> Vec<([f64; 2], f64)> {
    let (Some(u), Some(f)) = (
        run.measured.get(&Channel::U),
        run.inputs.get(&InputKind::TailFreq),
    ) else {
        return Vec::new();
    };
    let t = &run.t_s;
    let mut out = Vec::new();
    let mut j = 0;
    while j + 1 < t.len() {
        let fj = f[j];
        if fj <= 0.0 {
            j += 1;
            continue;
        }
        let period = 1.0 / fj;
        let end = t.partition_point(|&x| x < t[j] + period);
        if end >= t.len() {
            break;
        }
        // Trapezoidal ∫ u|u| dt and ∫ f² dt over the window.
        let (mut iuu, mut iff) = (0.0, 0.0);
        for i in j..end {
            let dt = t[i + 1] - t[i];
            iuu += 0.5 * (u[i] * u[i].abs() + u[i + 1] * u[i + 1].abs()) * dt;
            iff += 0.5 * (f[i] * f[i] + f[i + 1] * f[i + 1]) * dt;
        }
        let du = u[end] - u[j];
        out.push(([iff, -iuu], surge_mass_kg * du));
        j = end;
    }
    out
}

/// Estimates (s, k) from the forward runs (those with `u_m_s` and `tail_freq_hz`), given the
/// surge mass m + m_a.
///
/// # Errors
/// Fewer windows than unknowns, or a solver failure.
pub fn surge_first_estimate(runs: &[Run], surge_mass_kg: f64) -> Result<SurgeEstimate, String> {
    let eqs: Vec<([f64; 2], f64)> = runs.iter().flat_map(|r| rows(r, surge_mass_kg)).collect();
    if eqs.len() < 3 {
        return Err(format!(
            "{} tail-beat windows: the first estimate needs at least 3",
            eqs.len()
        ));
    }
    // Column scaling for conditioning.
    let mut scale = [0.0f64; 2];
    for (a, _) in &eqs {
        for c in 0..2 {
            scale[c] += a[c] * a[c];
        }
    }
    let scale = scale.map(|s| (s / eqs.len() as f64).sqrt().max(1e-300));
    let mut ata = [[0.0f64; 2]; 2];
    let mut aty = [0.0f64; 2];
    for (a, y) in &eqs {
        let a = [a[0] / scale[0], a[1] / scale[1]];
        for i in 0..2 {
            aty[i] += a[i] * y;
            for k in 0..2 {
                ata[i][k] += a[i] * a[k];
            }
        }
    }
    // Clarabel takes the upper triangle of P.
    let p = CscMatrix::from(&[[ata[0][0], ata[0][1]], [0.0, ata[1][1]]]);
    let q: Vec<f64> = aty.iter().map(|v| -v).collect();
    let a = CscMatrix::from(&[[-1.0, 0.0], [0.0, -1.0]]);
    let b = vec![0.0; 2];
    let cones = [SupportedConeT::NonnegativeConeT(2)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| e.to_string())?;
    let mut solver =
        DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| e.to_string())?;
    solver.solve();
    if !matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return Err(format!("Clarabel: {:?}", solver.solution.status));
    }
    let x: Vec<f64> = solver
        .solution
        .x
        .iter()
        .zip(&scale)
        .map(|(x, s)| x / s)
        .collect();
    let (mut ss, mut yy) = (0.0, 0.0);
    for (a, y) in &eqs {
        let r = a[0] * x[0] + a[1] * x[1] - y;
        ss += r * r;
        yy += y * y;
    }
    Ok(SurgeEstimate {
        surge_mass_kg,
        thrust_scale_n_s2: x[0],
        drag_kg_per_m: x[1],
        windows: eqs.len(),
        relative_residual: (ss / yy.max(1e-300)).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// Noise-free runs of the surge equation itself (RK4, fine step), sampled at 20 Hz.
    fn ode_runs(m: f64, ma: f64, s: f64, k: f64) -> Vec<Run> {
        [0.4, 0.7, 1.0]
            .iter()
            .map(|&f| {
                let (dt, n) = (0.05, 801);
                let mut u = 0.0;
                let mut us = vec![0.0];
                let acc = |u: f64| (s * f * f - k * u * u.abs()) / (m + ma);
                for _ in 1..n {
                    let h = dt / 10.0;
                    for _ in 0..10 {
                        let k1 = acc(u);
                        let k2 = acc(u + 0.5 * h * k1);
                        let k3 = acc(u + 0.5 * h * k2);
                        let k4 = acc(u + h * k3);
                        u += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                    }
                    us.push(u);
                }
                Run {
                    id: format!("{f}"),
                    source: "ode".into(),
                    t_s: (0..n).map(|i| i as f64 * dt).collect(),
                    measured: BTreeMap::from([(Channel::U, us)]),
                    inputs: BTreeMap::from([(InputKind::TailFreq, vec![f; n])]),
                }
            })
            .collect()
    }

    #[test]
    fn recovers_the_coefficients_of_noise_free_surge_runs() {
        let (m, ma, s, k) = (7.07, 0.45, 1.2, 4.4);
        let e = surge_first_estimate(&ode_runs(m, ma, s, k), m + ma).unwrap();
        // Trapezoidal integrals at 20 Hz: well within the 20 % the brief asks for.
        approx::assert_relative_eq!(e.thrust_scale_n_s2, s, max_relative = 0.01);
        approx::assert_relative_eq!(e.drag_kg_per_m, k, max_relative = 0.01);
    }

    #[test]
    fn the_surge_equation_alone_is_homogeneous_in_mass_thrust_and_drag() {
        // Doubling the assumed surge mass doubles both estimates and fits equally well.
        let runs = ode_runs(7.07, 0.45, 1.2, 4.4);
        let a = surge_first_estimate(&runs, 7.52).unwrap();
        let b = surge_first_estimate(&runs, 15.04).unwrap();
        approx::assert_relative_eq!(
            b.thrust_scale_n_s2,
            2.0 * a.thrust_scale_n_s2,
            max_relative = 1e-6
        );
        approx::assert_relative_eq!(b.drag_kg_per_m, 2.0 * a.drag_kg_per_m, max_relative = 1e-6);
        approx::assert_relative_eq!(
            b.relative_residual,
            a.relative_residual,
            max_relative = 1e-4
        );
    }

    #[test]
    fn the_sign_constraints_hold_when_the_data_push_against_them() {
        // Speeds that fall while the tail beats: the unconstrained thrust would be negative.
        let mut runs = ode_runs(7.07, 0.45, 1.2, 4.4);
        for r in &mut runs {
            let u = r.measured.get_mut(&Channel::U).unwrap();
            let top = u[u.len() - 1];
            for x in u.iter_mut() {
                *x = top - *x;
            }
        }
        let e = surge_first_estimate(&runs, 7.52).unwrap();
        assert!(
            e.thrust_scale_n_s2 >= -1e-9 && e.drag_kg_per_m >= -1e-9,
            "{e:?}"
        );
    }
}
