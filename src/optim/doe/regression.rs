//! Linear-regression sensitivity: [`standardised_regression_coefficients`] of a sample
//! (Saltelli et al. 2008, *Global Sensitivity Analysis: The Primer*, ch. 1).

use nalgebra::{DMatrix, DVector};

/// least-squares fit of `y` on the columns of `x` with an intercept (Saltelli et al. 2008,
/// ch. 1): SRCⱼ = bⱼ · sd(xⱼ)/sd(y), where y ≈ b₀ + Σⱼ bⱼxⱼ; for a linear model with
/// independent inputs Σ SRCⱼ² = R².
///
/// `x` holds one row per sample. Rows with a non-finite `y` or `x` value are skipped. The fit
/// is solved on standardised columns by singular value decomposition (nalgebra).
///
/// Returns `None` when the rows have unequal lengths, there are no columns, fewer usable rows
/// than columns + 2 (no residual degree of freedom), `y` or a column is constant, or the
/// columns are (numerically) collinear.
#[must_use]
pub fn standardised_regression_coefficients(x: &[Vec<f64>], y: &[f64]) -> Option<(Vec<f64>, f64)> {
    let p = x.first()?.len();
    if p == 0 || x.len() != y.len() || x.iter().any(|r| r.len() != p) {
        return None;
    }
    let rows: Vec<usize> = (0..x.len())
        .filter(|&i| y[i].is_finite() && x[i].iter().all(|v| v.is_finite()))
        .collect();
    let m = rows.len();
    if m < p + 2 {
        return None;
    }
    #[allow(clippy::cast_precision_loss)]
    let mf = m as f64;
    let mean_sd = |value: &dyn Fn(usize) -> f64| {
        let mean = rows.iter().map(|&i| value(i)).sum::<f64>() / mf;
        let var = rows.iter().map(|&i| (value(i) - mean).powi(2)).sum::<f64>() / (mf - 1.0);
        (mean, var.sqrt())
    };
    let (y_mean, y_sd) = mean_sd(&|i| y[i]);
    let stats: Vec<(f64, f64)> = (0..p).map(|j| mean_sd(&|i| x[i][j])).collect();
    // A spread below 1e-12 of the mean is rounding noise: a constant column or output.
    let varies = |mean: f64, sd: f64| sd.is_finite() && sd > 1e-12 * mean.abs().max(1e-300);
    if !varies(y_mean, y_sd) || stats.iter().any(|&(mu, sd)| !varies(mu, sd)) {
        return None;
    }
    let z = DMatrix::from_fn(m, p, |r, j| (x[rows[r]][j] - stats[j].0) / stats[j].1);
    let w = DVector::from_fn(m, |r, _| (y[rows[r]] - y_mean) / y_sd);
    let svd = z.clone().svd(true, true);
    let s_max = svd.singular_values.max();
    let s_min = svd.singular_values.min();
    if s_max.is_nan() || s_max <= 0.0 || s_min / s_max < 1e-10 {
        return None;
    }
    let b = svd.solve(&w, 0.0).ok()?;
    let residual = &w - &z * &b;
    let ss_tot = w.norm_squared();
    let r2 = 1.0 - residual.norm_squared() / ss_tot;
    let src: Vec<f64> = b.iter().copied().collect();
    if src.iter().all(|v| v.is_finite()) && r2.is_finite() {
        Some((src, r2))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::types::rng_from;
    use approx::assert_abs_diff_eq;
    use rand::Rng;

    #[test]
    fn src_recovers_standardised_coefficients_of_a_linear_model() {
        let mut rng = rng_from(4, 4);
        let a = [3.0, -2.0, 0.5];
        let x: Vec<Vec<f64>> = (0..200)
            .map(|i| {
                vec![
                    rng.random::<f64>(),
                    10.0 * rng.random::<f64>(),
                    f64::from(i % 7),
                ]
            })
            .collect();
        let mut y: Vec<f64> = x
            .iter()
            .map(|r| 1.0 + r.iter().zip(&a).map(|(v, c)| v * c).sum::<f64>())
            .collect();
        y[5] = f64::NAN; // skipped
        y[9] = f64::INFINITY; // skipped
        let rows: Vec<usize> = (0..200).filter(|&i| y[i].is_finite()).collect();
        let sd = |v: &dyn Fn(usize) -> f64| {
            #[allow(clippy::cast_precision_loss)]
            let m = rows.len() as f64;
            let mean = rows.iter().map(|&i| v(i)).sum::<f64>() / m;
            (rows.iter().map(|&i| (v(i) - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt()
        };
        let sd_y = sd(&|i| y[i]);
        let (src, r2) = standardised_regression_coefficients(&x, &y).unwrap();
        for j in 0..3 {
            let expect = a[j] * sd(&|i| x[i][j]) / sd_y;
            assert_abs_diff_eq!(src[j], expect, epsilon = 1e-10);
        }
        assert_abs_diff_eq!(r2, 1.0, epsilon = 1e-10);
        // Independent-ish inputs: Σ SRC² ≈ R².
        let sum_sq: f64 = src.iter().map(|s| s * s).sum();
        assert!((sum_sq - 1.0).abs() < 0.1, "{sum_sq}");
    }

    #[test]
    fn src_with_noise_has_r2_below_one_and_refuses_degenerate_input() {
        let mut rng = rng_from(5, 5);
        let x: Vec<Vec<f64>> = (0..300).map(|_| vec![rng.random::<f64>()]).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|r| r[0] + 0.3 * (rng.random::<f64>() - 0.5))
            .collect();
        let (src, r2) = standardised_regression_coefficients(&x, &y).unwrap();
        // With one input the SRC is the correlation and SRC² = R².
        assert_abs_diff_eq!(src[0] * src[0], r2, epsilon = 1e-10);
        assert!(r2 > 0.8 && r2 < 0.99, "{r2}");
        // Collinear columns.
        let xc: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0], 2.0 * r[0] + 1.0]).collect();
        assert!(standardised_regression_coefficients(&xc, &y).is_none());
        // Too few rows, constant y, constant column, mismatched lengths, no columns.
        assert!(standardised_regression_coefficients(&x[..2], &y[..2]).is_none());
        assert!(standardised_regression_coefficients(&x, &vec![1.0; 300]).is_none());
        let xk: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0], 3.0]).collect();
        assert!(standardised_regression_coefficients(&xk, &y).is_none());
        assert!(standardised_regression_coefficients(&x, &y[..10]).is_none());
        assert!(standardised_regression_coefficients(&[vec![]], &[1.0]).is_none());
        assert!(standardised_regression_coefficients(&[], &[]).is_none());
    }
}
