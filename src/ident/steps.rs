//! The simulation steps checked inside the fit (docs/model.md §10.8).
//!
//! A simulation-error fit inherits the integrator's error. The convergence study's "every
//! headline metric moves < 1 % when both steps are halved" is not enough for a fit whose
//! standard error is 0.5 %: the estimate can sit several standard errors from where the
//! continuous-time model would put it, with residuals that no statistic can tell from noise.
//! So at the estimate θ̂ the fit re-evaluates the model at both steps halved and takes one
//! Gauss–Newton step on the fine-step residuals, Δθ = −(J_hᵀJ_h)⁺ J_hᵀ r_h(θ̂) with the
//! forward-difference Jacobian J_h at the fine steps, clipped to the bounds. Its size in
//! linearised standard errors, |Δθᵢ| / SEᵢ, is how far the estimate would move at the finer
//! steps. Above [`SHIFT_LIMIT_SE`] the fit warns; with
//! `refine_steps = true` it refits at the halved steps and checks again, up to
//! [`MAX_REFINEMENTS`] times.
//!
//! The Gauss–Newton step is a first-order estimate: it is accurate when the shift is small
//! compared with the curvature of the cost, which is the case it has to decide.

use serde::{Deserialize, Serialize};

use super::lm::{levenberg_marquardt, LmResult};
use super::spec::Identification;
use super::summary::nan_as_null;
use super::uncertainty::uncertainty;

/// Largest shift of the estimate at half the steps, in standard errors, for the fit to count
/// as step-converged.
pub const SHIFT_LIMIT_SE: f64 = 0.3;

/// Most halvings of the steps that `refine_steps = true` makes.
pub const MAX_REFINEMENTS: usize = 3;

/// One level of the step check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepLevel {
    /// Fast step of the fit at this level (s).
    pub dt_fast_s: f64,
    /// Vehicle step of the fit at this level (s).
    pub dt_vehicle_s: f64,
    /// Shift of each estimate at half these steps, in linearised standard errors (signed).
    #[serde(deserialize_with = "nan_as_null::vec")]
    pub shift_se: Vec<f64>,
}

impl StepLevel {
    /// The largest |shift| in standard errors (NaN when any is NaN).
    #[must_use]
    pub fn max_shift_se(&self) -> f64 {
        self.shift_se
            .iter()
            .try_fold(0.0f64, |m, x| (!x.is_nan()).then(|| m.max(x.abs())))
            .unwrap_or(f64::NAN)
    }
}

/// The step check of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepCheck {
    /// Whether the final estimate moves by at most [`SHIFT_LIMIT_SE`] standard errors at half
    /// its steps.
    pub converged: bool,
    /// Why the check could not be made (the halved steps exceed a run's step limit, or a
    /// simulation failed at them), else empty.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub error: String,
    /// Every level checked, coarsest first; the last is the final estimate's.
    pub levels: Vec<StepLevel>,
    /// The shift limit used (standard errors).
    pub limit_se: f64,
    /// Halvings made by `refine_steps` (0 when not asked or not needed).
    pub refinements: usize,
}

impl StepCheck {
    /// The final estimate's steps (fast, vehicle; s).
    #[must_use]
    pub fn steps(&self) -> (f64, f64) {
        self.levels
            .last()
            .map_or((f64::NAN, f64::NAN), |l| (l.dt_fast_s, l.dt_vehicle_s))
    }
}

/// The shift of `best` (with linearised standard errors `se`) when `id` is simulated at half
/// its steps, in standard errors; with the residual evaluations spent.
///
/// # Errors
/// The halved steps are not allowed, or the model fails at them.
pub fn shift_at_half_steps(
    id: &Identification,
    best: &LmResult,
    se: &[f64],
) -> Result<(Vec<f64>, usize), String> {
    let fine = id.halved_steps()?;
    let lo: Vec<f64> = id.file.parameters.iter().map(|q| q.lower).collect();
    let hi: Vec<f64> = id.file.parameters.iter().map(|q| q.upper).collect();
    let f = |th: &[f64]| fine.residuals(th);
    // No iteration: the fine-step residuals and Jacobian at θ̂ (physical units).
    let at = levenberg_marquardt(&f, &best.theta, &lo, &hi, &vec![false; lo.len()], 0)?;
    let delta = gauss_newton_step(&at.jacobian, &at.residuals);
    let shift = delta
        .iter()
        .zip(&best.theta)
        .zip(lo.iter().zip(&hi))
        .zip(se)
        .map(|(((d, th), (l, h)), s)| ((th + d).clamp(*l, *h) - th) / s)
        .collect();
    Ok((shift, at.evaluations))
}

/// The Gauss–Newton step −(JᵀJ)⁺ Jᵀ r of residuals `r` with Jacobian `j` (pseudo-inverse, so a
/// parameter the residuals do not depend on does not move).
#[must_use]
pub fn gauss_newton_step(j: &nalgebra::DMatrix<f64>, r: &[f64]) -> Vec<f64> {
    let jtj = j.transpose() * j;
    let g = j.transpose() * nalgebra::DVector::from_column_slice(r);
    let largest = jtj.diagonal().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    jtj.pseudo_inverse(1e-14 * largest.max(1e-300)).map_or_else(
        |_| vec![f64::NAN; r.len().min(j.ncols())],
        |inv| (-(inv * g)).iter().copied().collect(),
    )
}

/// Checks `best` of `id` at half the steps and, when `id.file.refine_steps` asks, refits at
/// the halved steps until the shift is within the limit or [`MAX_REFINEMENTS`] halvings are
/// made. Returns the problem at the final steps, the final estimate, the check and the
/// residual evaluations spent.
///
/// # Errors
/// A refit fails at its start.
pub fn check_and_refine(
    id: &Identification,
    mut best: LmResult,
    spans: &[f64],
) -> Result<(Identification, LmResult, StepCheck, usize), String> {
    let lo: Vec<f64> = id.file.parameters.iter().map(|q| q.lower).collect();
    let hi: Vec<f64> = id.file.parameters.iter().map(|q| q.upper).collect();
    let mut work = id.clone();
    let mut check = StepCheck {
        converged: false,
        error: String::new(),
        levels: Vec::new(),
        limit_se: SHIFT_LIMIT_SE,
        refinements: 0,
    };
    let mut evaluations = 0;
    loop {
        let se = uncertainty(&best, spans).std_err;
        let (dt_fast_s, dt_vehicle_s) = work.sim_steps();
        match shift_at_half_steps(&work, &best, &se) {
            Err(e) => {
                check.levels.push(StepLevel {
                    dt_fast_s,
                    dt_vehicle_s,
                    shift_se: vec![f64::NAN; se.len()],
                });
                check.error = e;
                break;
            }
            Ok((shift_se, n)) => {
                evaluations += n;
                let level = StepLevel {
                    dt_fast_s,
                    dt_vehicle_s,
                    shift_se,
                };
                check.converged = level.max_shift_se() <= SHIFT_LIMIT_SE;
                check.levels.push(level);
                if check.converged || !id.file.refine_steps || check.refinements == MAX_REFINEMENTS
                {
                    break;
                }
            }
        }
        let finer = match work.halved_steps() {
            Ok(f) => f,
            Err(e) => {
                check.error = e;
                break;
            }
        };
        let f = |th: &[f64]| finer.residuals(th);
        let refit = levenberg_marquardt(
            &f,
            &best.theta,
            &lo,
            &hi,
            &vec![false; lo.len()],
            id.file.max_iterations,
        )?;
        evaluations += refit.evaluations;
        best = refit;
        work = finer;
        check.refinements += 1;
    }
    Ok((work, best, check, evaluations))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gauss_newton_step_solves_a_linear_problem_in_one() {
        // r(θ) = Aθ − b at θ = 0: the step is the least-squares solution.
        let a = nalgebra::DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 2.0, 1.0, 1.0]);
        let b = [1.0, 2.0, 2.5];
        let r: Vec<f64> = b.iter().map(|x| -x).collect();
        let step = gauss_newton_step(&a, &r);
        let lsq = a
            .clone()
            .svd(true, true)
            .solve(&nalgebra::DVector::from_column_slice(&b), 1e-14)
            .unwrap();
        approx::assert_relative_eq!(step[0], lsq[0], epsilon = 1e-12);
        approx::assert_relative_eq!(step[1], lsq[1], epsilon = 1e-12);
        // A parameter nothing depends on does not move.
        let a = nalgebra::DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 2.0, 0.0]);
        let step = gauss_newton_step(&a, &[-1.0, -2.0]);
        approx::assert_relative_eq!(step[0], 1.0, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(step[1], 0.0, epsilon = 1e-15);
    }
}
