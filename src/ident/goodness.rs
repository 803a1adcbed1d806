//! Goodness of fit against the stated noise (docs/model.md §10.1): whether the residuals look like
//! the measurement noise the study file states, or like a model that cannot explain the data.
//!
//! Two checks, each with its threshold stated:
//! - **χ²/ν**: for residuals of the stated σ, ν s² is χ²-distributed with ν degrees of
//!   freedom, so s² = χ²/ν has mean 1 and standard deviation √(2/ν). A value outside
//!   1 ± 3√(2/ν) says the stated σ or the model is wrong.
//! - **whiteness**, per run and channel of the normalised residuals: the lag-1
//!   autocorrelation ρ₁ (for white noise ≈ N(0, 1/n), flagged when |ρ₁| > 3/√n) and the
//!   Wald–Wolfowitz runs test of the residuals' signs (flagged when |z| > 3). Correlated
//!   residuals mean the linearised intervals are too narrow.
//!
//! Both are necessary checks, not sufficient ones: a model error smaller than the noise passes
//! them and still biases the estimate.

use super::data::Channel;

/// Number of standard deviations of a statistic's null distribution beyond which it warns.
pub const Z_LIMIT: f64 = 3.0;

/// The normalised residuals of one run and channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualBlock {
    /// The run's id.
    pub run: String,
    /// The channel.
    pub channel: Channel,
    /// (model − measured) / σ at each sample.
    pub r: Vec<f64>,
}

/// Whiteness statistics of one block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Whiteness {
    /// Lag-1 autocorrelation of the residuals about their mean.
    pub lag1: f64,
    /// Its limit 3/√n for white noise of n samples.
    pub lag1_limit: f64,
    /// Runs-test z of the residuals' signs (≈ N(0, 1) for independent signs).
    pub runs_z: f64,
    /// Mean residual in units of σ.
    pub mean_sigma: f64,
}

/// The range of χ²/ν that residuals of the stated noise reach with about 99.7 % probability:
/// 1 ± 3√(2/ν).
#[must_use]
pub fn chi2_range(dof: usize) -> (f64, f64) {
    let half = Z_LIMIT * (2.0 / dof.max(1) as f64).sqrt();
    ((1.0 - half).max(0.0), 1.0 + half)
}

/// Lag-1 autocorrelation, runs-test z and mean of `r` (NaN statistics below four samples).
#[must_use]
pub fn whiteness(r: &[f64]) -> Whiteness {
    let n = r.len();
    let nan = Whiteness {
        lag1: f64::NAN,
        lag1_limit: f64::NAN,
        runs_z: f64::NAN,
        mean_sigma: f64::NAN,
    };
    if n < 4 {
        return nan;
    }
    let mean = r.iter().sum::<f64>() / n as f64;
    let var: f64 = r.iter().map(|x| (x - mean).powi(2)).sum();
    let cov: f64 = r.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    let lag1 = if var > 0.0 { cov / var } else { f64::NAN };
    // Runs of equal sign about zero (the residual should be centred on the model).
    let pos = r.iter().filter(|&&x| x > 0.0).count() as f64;
    let neg = r.iter().filter(|&&x| x < 0.0).count() as f64;
    let signs: Vec<bool> = r.iter().filter(|&&x| x != 0.0).map(|&x| x > 0.0).collect();
    let runs = 1.0 + signs.windows(2).filter(|w| w[0] != w[1]).count() as f64;
    let m = pos + neg;
    let expected = 1.0 + 2.0 * pos * neg / m;
    let variance = 2.0 * pos * neg * (2.0 * pos * neg - m) / (m * m * (m - 1.0));
    let runs_z = if variance > 0.0 {
        (runs - expected) / variance.sqrt()
    } else {
        f64::NAN
    };
    Whiteness {
        lag1,
        lag1_limit: Z_LIMIT / (n as f64).sqrt(),
        runs_z,
        mean_sigma: mean,
    }
}

/// The goodness-of-fit warnings of a fit with residual variance factor `s2` on `dof` degrees
/// of freedom and these residual blocks: χ²/ν outside its range, and each block whose
/// residuals are not white (with its lag-1 autocorrelation, runs-test z and mean residual).
#[must_use]
pub fn warnings(s2: f64, dof: usize, blocks: &[ResidualBlock]) -> Vec<String> {
    let mut out = Vec::new();
    let (lo, hi) = chi2_range(dof);
    if s2 > hi {
        out.push(format!(
            "χ²/ν = {s2:.3} is above {hi:.3} (1 + 3√(2/ν), ν = {dof}): the model does not explain the data within the stated noise (a model error, an underestimated σ, or a run that does not start where the model does); the intervals below are too narrow"
        ));
    } else if s2 < lo {
        out.push(format!(
            "χ²/ν = {s2:.3} is below {lo:.3} (1 − 3√(2/ν), ν = {dof}): the stated noise σ is larger than the residuals; the intervals below are too wide"
        ));
    }
    let mut not_white = Vec::new();
    for b in blocks {
        let w = whiteness(&b.r);
        if w.lag1.abs() > w.lag1_limit || w.runs_z.abs() > Z_LIMIT {
            not_white.push(format!(
                "{} {} (ρ₁ = {:+.2}, limit ±{:.2}; runs z = {:+.1}; mean {:+.2}σ)",
                b.run,
                b.channel.name(),
                w.lag1,
                w.lag1_limit,
                w.runs_z,
                w.mean_sigma
            ));
        }
    }
    if !not_white.is_empty() {
        out.push(format!(
            "residuals are not white in {} of {} run channels: {}; the model cannot explain these data within the stated noise and the linearised intervals understate the uncertainty",
            not_white.len(),
            blocks.len(),
            not_white.join(", ")
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::model::normal;

    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = crate::optim::rng_from(seed, 7);
        (0..n).map(|_| normal(&mut rng)).collect()
    }

    #[test]
    fn white_noise_passes_and_a_drift_fails() {
        let r = noise(2000, 1);
        let w = whiteness(&r);
        assert!(w.lag1.abs() < w.lag1_limit, "{w:?}");
        assert!(w.runs_z.abs() < Z_LIMIT, "{w:?}");
        // A slow sine under the noise (a model error of 1 σ) is caught by both statistics.
        let bad: Vec<f64> = r
            .iter()
            .enumerate()
            .map(|(i, x)| x + (i as f64 / 300.0).sin())
            .collect();
        let w = whiteness(&bad);
        assert!(w.lag1 > w.lag1_limit, "{w:?}");
        assert!(w.runs_z < -Z_LIMIT, "{w:?}");
    }

    #[test]
    fn chi2_range_is_three_standard_deviations() {
        let (lo, hi) = chi2_range(200);
        approx::assert_relative_eq!(hi, 1.3, epsilon = 1e-12);
        approx::assert_relative_eq!(lo, 0.7, epsilon = 1e-12);
        let block = ResidualBlock {
            run: "a".into(),
            channel: Channel::U,
            r: noise(500, 3),
        };
        assert!(warnings(1.0, 200, std::slice::from_ref(&block)).is_empty());
        let w = warnings(105.0, 200, &[block]);
        assert_eq!(w.len(), 1);
        assert!(
            w[0].starts_with("χ²/ν = 105.000 is above 1.300"),
            "{}",
            w[0]
        );
    }
}
