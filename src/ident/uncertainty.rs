//! The uncertainty of a fit: s², the covariance (JᵀJ)⁻¹ s², standard errors, 95 % intervals
//! with Student-t quantiles, correlations and the condition number of JᵀJ, and the
//! profile-likelihood curves (see the module docs of [`crate::ident`]).

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::lm::{levenberg_marquardt, LmResult, ResidualFn};
use super::spec::ParameterSpec;

/// A profile-likelihood curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Key path of the profiled parameter, as in the study's `parameters`.
    pub key: String,
    /// Values the parameter was fixed at.
    pub grid: Vec<f64>,
    /// 2 Δcost / s² with the other parameters re-fitted.
    pub delta_chi2: Vec<f64>,
    /// Lower end of the 95 % profile interval (NaN when the grid does not reach it).
    pub low: f64,
    /// Upper end of the 95 % profile interval (NaN when the grid does not reach it).
    pub high: f64,
}

/// Student-t 97.5 % quantile: tabulated for ν = 1–10 (the resampling intervals' few units),
/// else Hill's (1970) expansion about the normal quantile (error < 10⁻³ for ν > 10).
#[must_use]
pub fn t975(nu: f64) -> f64 {
    const TABLE: [f64; 10] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    ];
    if nu.fract() == 0.0 && (1.0..=10.0).contains(&nu) {
        return TABLE[nu as usize - 1];
    }
    let z: f64 = 1.959_963_984_540_054;
    let g1 = (z.powi(3) + z) / 4.0;
    let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
    let g3 = (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / 384.0;
    z + g1 / nu + g2 / nu.powi(2) + g3 / nu.powi(3)
}

/// Uncertainty of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Residual variance factor s² (reduced χ²).
    pub s2: f64,
    /// Degrees of freedom n − p of the residuals (at least 1).
    pub dof: usize,
    /// Covariance (physical units).
    pub covariance: DMatrix<f64>,
    /// Standard error of each parameter, √ of the covariance diagonal (physical units).
    pub std_err: Vec<f64>,
    /// 95 % half-widths.
    pub ci95: Vec<f64>,
    /// Correlation matrix of the parameters, from the covariance (–, in [−1, 1]).
    pub correlation: DMatrix<f64>,
    /// Condition number of JᵀJ (scaled by the parameter spans).
    pub condition: f64,
}

/// Covariance and intervals from the Jacobian at the optimum.
#[must_use]
pub fn uncertainty(fit: &LmResult, spans: &[f64]) -> Uncertainty {
    let n = fit.residuals.len();
    let p = fit.theta.len();
    let dof = n.saturating_sub(p).max(1);
    let s2 = 2.0 * fit.cost / dof as f64;
    let jtj = fit.jacobian.transpose() * &fit.jacobian;
    // Condition in span-scaled coordinates, so units do not inflate it.
    let mut scaled = jtj.clone();
    for i in 0..p {
        for j in 0..p {
            scaled[(i, j)] *= spans[i] * spans[j];
        }
    }
    let sv = scaled.clone().svd(false, false).singular_values;
    let (mx, mn) = sv
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), &x| (a.max(x), b.min(x)));
    let condition = if mn > 0.0 { mx / mn } else { f64::INFINITY };
    let inv = jtj
        .clone()
        .pseudo_inverse(1e-14 * mx.max(1e-300))
        .unwrap_or_else(|_| DMatrix::from_element(p, p, f64::NAN));
    let covariance = inv * s2;
    let std_err: Vec<f64> = (0..p).map(|i| covariance[(i, i)].max(0.0).sqrt()).collect();
    let t = t975(dof as f64);
    let ci95 = std_err.iter().map(|s| t * s).collect();
    let correlation = DMatrix::from_fn(p, p, |i, j| covariance[(i, j)] / (std_err[i] * std_err[j]));
    Uncertainty {
        s2,
        dof,
        covariance,
        std_err,
        ci95,
        correlation,
        condition,
    }
}

/// The identifiability warnings of a fit: a parameter at a bound, a standard error not
/// smaller than the estimate, a pair with |correlation| > 0.95, and a near-singular JᵀJ
/// (condition > 10¹⁰); `spans` are the widths of the parameters' boxes.
#[must_use]
pub fn identifiability_warnings(
    parameters: &[ParameterSpec],
    best: &LmResult,
    unc: &Uncertainty,
    spans: &[f64],
) -> Vec<String> {
    let mut warnings = Vec::new();
    for (i, q) in parameters.iter().enumerate() {
        let x = best.theta[i];
        if (x - q.lower).abs() < 1e-6 * spans[i] || (q.upper - x).abs() < 1e-6 * spans[i] {
            warnings.push(format!(
                "{} is at a bound ({x}): the interval is not valid there",
                q.key
            ));
        }
        if unc.std_err[i].is_nan() || unc.std_err[i] >= x.abs() {
            warnings.push(format!(
                "{}: standard error {:.3e} ≥ |estimate|: not identifiable from these data",
                q.key, unc.std_err[i]
            ));
        }
        for (j, other) in parameters.iter().enumerate().take(i) {
            let c = unc.correlation[(i, j)];
            if c.abs() > 0.95 {
                warnings.push(format!(
                    "{} and {} are correlated ({c:.3}): the data constrain a combination, not each",
                    other.key, q.key
                ));
            }
        }
    }
    if unc.condition > 1e10 {
        warnings.push(format!(
            "JᵀJ is near-singular (condition {:.2e}): some parameters are not identifiable",
            unc.condition
        ));
    }
    warnings
}

/// The profile likelihood of parameter `k` (named `key`): it is fixed on a 9-point grid of
/// ± 3 standard errors around the optimum `best` (clamped to its bounds) while the others are
/// re-fitted by at most 10 Levenberg–Marquardt iterations, and the 95 % profile interval is
/// where 2 Δcost / s² crosses 3.84 (NaN on a side the grid does not reach). `bounds` are the
/// boxes' lower and upper ends; `max_iterations` is the fit's, capped at 10 here.
#[must_use]
pub fn profile(
    f: &ResidualFn<'_>,
    key: &str,
    k: usize,
    best: &LmResult,
    unc: &Uncertainty,
    (lo, hi): (&[f64], &[f64]),
    max_iterations: usize,
) -> Profile {
    let span = hi[k] - lo[k];
    let half = (3.0 * unc.std_err[k]).max(1e-6 * span);
    let grid: Vec<f64> = (0..9)
        .map(|g| (best.theta[k] - half + 2.0 * half * g as f64 / 8.0).clamp(lo[k], hi[k]))
        .collect();
    let mut fx = vec![false; best.theta.len()];
    fx[k] = true;
    let d: Vec<f64> = grid
        .par_iter()
        .map(|&v| {
            let mut s = best.theta.clone();
            s[k] = v;
            levenberg_marquardt(f, &s, lo, hi, &fx, max_iterations.min(10))
                .map_or(f64::NAN, |r| 2.0 * (r.cost - best.cost) / unc.s2)
        })
        .collect();
    let crossing = |range: &mut dyn Iterator<Item = usize>| -> f64 {
        let mut prev: Option<usize> = None;
        for i in range {
            if d[i] > 3.84 {
                if let Some(j) = prev {
                    let w = (3.84 - d[j]) / (d[i] - d[j]);
                    return grid[j] + w * (grid[i] - grid[j]);
                }
                return grid[i];
            }
            prev = Some(i);
        }
        f64::NAN
    };
    let low = crossing(&mut (0..5).rev());
    let high = crossing(&mut (4..9));
    Profile {
        key: key.to_string(),
        grid,
        delta_chi2: d,
        low,
        high,
    }
}
