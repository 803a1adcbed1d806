//! Bounded Levenberg–Marquardt (Moré 1978) in unit-box coordinates, with a forward-difference
//! Jacobian whose p + 1 simulations run in parallel (see the module docs of [`crate::ident`]).

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// The least-squares cost ½ Σ rᵢ² of the weighted residuals `r`.
pub(super) fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|x| x * x).sum::<f64>()
}

/// Weighted residuals as a function of the parameters.
pub type ResidualFn<'a> = dyn Fn(&[f64]) -> Result<Vec<f64>, String> + Sync + 'a;

/// Result of one Levenberg–Marquardt run.
#[derive(Debug, Clone, PartialEq)]
pub struct LmResult {
    /// The parameters at the end of the run, in the order and units of the free parameters.
    pub theta: Vec<f64>,
    /// ½ Σ r².
    pub cost: f64,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
    /// Evaluations of the residual vector (each simulates every run), Jacobian columns included.
    pub evaluations: usize,
    /// Residuals at the optimum.
    pub residuals: Vec<f64>,
    /// Jacobian at the optimum (physical units), rows = residuals.
    pub jacobian: DMatrix<f64>,
}

/// Bounded Levenberg–Marquardt on `f` over the box `[lo, hi]` (see the module docs). `fixed`
/// marks parameters held at their start value (profiles).
///
/// # Errors
/// The residuals fail at the start.
pub fn levenberg_marquardt(
    f: &ResidualFn<'_>,
    start: &[f64],
    lo: &[f64],
    hi: &[f64],
    fixed: &[bool],
    max_iterations: usize,
) -> Result<LmResult, String> {
    let p = start.len();
    let span: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| b - a).collect();
    let to_theta = |z: &[f64]| -> Vec<f64> {
        z.iter()
            .zip(lo)
            .zip(&span)
            .map(|((z, l), s)| l + z * s)
            .collect()
    };
    let mut z: Vec<f64> = start
        .iter()
        .zip(lo)
        .zip(&span)
        .map(|((x, l), s)| (x - l) / s)
        .collect();
    let mut r = f(&to_theta(&z))?;
    let mut c = cost(&r);
    let mut evaluations = 1;
    let mut lambda = 1e-3;
    let free: Vec<usize> = (0..p).filter(|&i| !fixed[i]).collect();
    let h = 1e-5;
    let jac = |z: &[f64], r: &[f64]| -> (DMatrix<f64>, usize) {
        let cols: Vec<Option<Vec<f64>>> = free
            .par_iter()
            .map(|&j| {
                let mut zj = z.to_vec();
                let step = if z[j] + h <= 1.0 { h } else { -h };
                zj[j] += step;
                f(&to_theta(&zj))
                    .ok()
                    .map(|rj| rj.iter().zip(r).map(|(a, b)| (a - b) / step).collect())
            })
            .collect();
        let mut m = DMatrix::zeros(r.len(), p);
        for (k, &j) in free.iter().enumerate() {
            if let Some(col) = &cols[k] {
                for (i, v) in col.iter().enumerate() {
                    m[(i, j)] = *v;
                }
            }
        }
        (m, free.len())
    };
    let mut iterations = 0;
    let mut converged = false;
    let (mut jm, n) = jac(&z, &r);
    evaluations += n;
    while iterations < max_iterations {
        iterations += 1;
        let rv = DVector::from_column_slice(&r);
        let jtj = jm.transpose() * &jm;
        let g = jm.transpose() * rv;
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for i in 0..p {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
                if fixed[i] {
                    a[(i, i)] = 1.0;
                }
            }
            let mut rhs = -g.clone();
            for i in 0..p {
                if fixed[i] {
                    rhs[i] = 0.0;
                }
            }
            let Some(step) = a.lu().solve(&rhs) else {
                lambda *= 10.0;
                continue;
            };
            let zn: Vec<f64> = z
                .iter()
                .zip(step.iter())
                .map(|(a, s)| (a + s).clamp(0.0, 1.0))
                .collect();
            evaluations += 1;
            match f(&to_theta(&zn)) {
                Ok(rn) if cost(&rn) < c => {
                    let cn = cost(&rn);
                    let rel = (c - cn) / c.max(1e-300);
                    z = zn;
                    r = rn;
                    c = cn;
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = true;
                    converged = rel < 1e-10;
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if !improved || converged {
            break;
        }
        let (j2, n) = jac(&z, &r);
        jm = j2;
        evaluations += n;
    }
    // Jacobian in physical units.
    let mut jp = jm;
    for j in 0..p {
        let s = span[j];
        for i in 0..jp.nrows() {
            jp[(i, j)] /= s;
        }
    }
    Ok(LmResult {
        theta: to_theta(&z),
        cost: c,
        iterations,
        evaluations,
        residuals: r,
        jacobian: jp,
    })
}
