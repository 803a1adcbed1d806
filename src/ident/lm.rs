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

/// Whether a parameter at unit-box coordinate `z` with cost gradient `g` is held on its bound
/// for a step: it sits on a bound and the descent direction −g points out of the box.
fn held_on_bound(z: f64, g: f64) -> bool {
    (z <= 0.0 && g > 0.0) || (z >= 1.0 && g < 0.0)
}

/// Bounded Levenberg–Marquardt on `f` over the box `[lo, hi]` (see the module docs). `fixed`
/// marks parameters held at their start value (profiles).
///
/// Bounds by an active set (the variables at a bound whose gradient points outward, as in the
/// gradient projection method of Nocedal & Wright 2006, §16.7) and projection (the projected
/// Levenberg–Marquardt method of Kanzow, Yamashita & Fukushima 2004): a parameter on a bound whose descent direction points out of the box is
/// held there for the step, which the others then take on their own; a step that would leave
/// the box is projected back onto it. Without the active set, the step of a pair of
/// correlated parameters, one of them on its bound, is computed as if both moved, then cut to
/// the box: it is no longer a descent step, the damping rises, and the method crawls.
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
        // The active set: a parameter on a bound whose descent direction (−g) points out of
        // the box is held there for this step, with the fixed ones.
        let held: Vec<bool> = (0..p)
            .map(|i| fixed[i] || held_on_bound(z[i], g[i]))
            .collect();
        if held.iter().all(|&h| h) {
            // Every free parameter is on a bound with the descent pointing out: a stationary
            // point of the bounded problem.
            break;
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for i in 0..p {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let mut rhs = -g.clone();
            for i in (0..p).filter(|&i| held[i]) {
                a.row_mut(i).fill(0.0);
                a.column_mut(i).fill(0.0);
                a[(i, i)] = 1.0;
                rhs[i] = 0.0;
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

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Linear residuals r = A θ − b with two strongly correlated columns (as hull and fin drag
    /// in forward runs), whose unconstrained optimum θ = (1.5, 0.5) lies outside the box
    /// [0, 1]²: the bounded optimum holds θ₀ on its upper bound 1 and, in closed form,
    /// θ₁ = a₁ᵀ(b − a₀) / a₁ᵀa₁ (a₀, a₁ the columns).
    fn correlated() -> (DMatrix<f64>, DVector<f64>, [f64; 2]) {
        let a = DMatrix::from_row_slice(4, 2, &[1.0, 0.9, 1.0, 1.1, 1.0, 0.95, 1.0, 1.05]);
        let b = &a * DVector::from_column_slice(&[1.5, 0.5]);
        let a0 = a.column(0).into_owned();
        let a1 = a.column(1).into_owned();
        let t1 = a1.dot(&(&b - &a0)) / a1.dot(&a1);
        (a, b, [1.0, t1])
    }

    #[test]
    fn a_correlated_pair_with_one_on_its_bound_reaches_the_bounded_optimum_in_few_iterations() {
        let (a, b, want) = correlated();
        let f = |th: &[f64]| -> Result<Vec<f64>, String> {
            let r = &a * DVector::from_column_slice(th) - &b;
            Ok(r.iter().copied().collect())
        };
        let lm = levenberg_marquardt(&f, &[0.2, 0.2], &[0.0, 0.0], &[1.0, 1.0], &[false; 2], 60)
            .unwrap();
        // The closed form to 1e-9 (the residuals are linear: no step error).
        assert_relative_eq!(lm.theta[0], want[0], epsilon = 1e-9);
        assert_relative_eq!(lm.theta[1], want[1], epsilon = 1e-9);
        // A projected step without the active set crawls here (θ₁ still 4e-4
        // off); with it the bound is found and the rest is one linear solve.
        assert!(lm.iterations <= 10, "{} iterations", lm.iterations);
    }

    #[test]
    fn a_parameter_on_a_bound_is_released_when_the_descent_points_inward() {
        // The start sits on the lower bound of θ₀, but the optimum (0.3, 0.6) is inside.
        let f = |th: &[f64]| -> Result<Vec<f64>, String> {
            Ok(vec![th[0] - 0.3, th[1] - 0.6, 0.5 * (th[0] + th[1]) - 0.45])
        };
        let lm = levenberg_marquardt(&f, &[0.0, 1.0], &[0.0, 0.0], &[1.0, 1.0], &[false; 2], 60)
            .unwrap();
        assert_relative_eq!(lm.theta[0], 0.3, epsilon = 1e-8);
        assert_relative_eq!(lm.theta[1], 0.6, epsilon = 1e-8);
    }

    #[test]
    fn held_on_bound_only_where_the_descent_leaves_the_box() {
        assert!(held_on_bound(0.0, 1.0));
        assert!(!held_on_bound(0.0, -1.0));
        assert!(held_on_bound(1.0, -1.0));
        assert!(!held_on_bound(1.0, 1.0));
        assert!(!held_on_bound(0.5, 1.0));
    }
}
