//! Goodness of fit against the stated noise (docs/model.md §10.5): whether the residuals look like
//! the measurement noise the study file states, or like a model that cannot explain the data.
//!
//! The checks, each with its threshold stated (all at about three standard deviations of the
//! statistic's distribution under the null hypothesis "the residuals are the stated noise"):
//! - **χ²/ν**: for residuals of the stated σ, ν s² is χ²-distributed with ν degrees of
//!   freedom, so s² = χ²/ν has mean 1 and standard deviation √(2/ν). A value above
//!   1 + 3√(2/ν) says the model (or the stated σ) cannot explain the data; below 1 − 3√(2/ν)
//!   says the stated σ is too large.
//! - **whiteness**, per run and channel of the normalised residuals:
//!   - the lag-1 autocorrelation ρ₁ (for white noise ≈ N(0, 1/n), flagged when |ρ₁| > 3/√n);
//!   - the Wald–Wolfowitz runs test of the residuals' signs (flagged when |z| > 3);
//!   - the Ljung–Box portmanteau statistic Q = n(n + 2) Σₖ₌₁ʰ ρₖ² / (n − k) over
//!     h = min(10, n/5) lags (Ljung & Box 1978), ≈ χ²ₕ for white noise, flagged when its
//!     Wilson–Hilferty normal score exceeds 3 (p < 0.0013);
//!   - the mean residual in σ, and its score √n·mean against white noise (reported, not
//!     flagged on its own: an offset also fails the runs test).
//!
//! A fit whose χ²/ν is above its range or whose residuals fail any whiteness test in any run
//! channel is a **misfit**: the model cannot explain the data within the stated noise, its
//! linearised intervals understate the uncertainty, and the headline interval becomes the
//! resampling one ([`super::resample`]).
//!
//! These are necessary checks, not sufficient ones: a model error smaller than the noise, or
//! one that the free parameters absorb, passes them and still biases the estimate.

use serde::{Deserialize, Serialize};

use super::data::Channel;
use super::summary::nan_as_null;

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
    /// Ljung–Box statistic Q over [`Whiteness::lags`] lags.
    pub ljung_box_q: f64,
    /// Lags h of the Ljung–Box statistic, min(10, n/5).
    pub lags: usize,
    /// Wilson–Hilferty normal score of Q against χ²ₕ (≈ N(0, 1) for white noise).
    pub ljung_box_z: f64,
}

impl Whiteness {
    /// Whether any whiteness test fails at [`Z_LIMIT`] (a NaN statistic fails none).
    #[must_use]
    pub fn fails(&self) -> bool {
        self.lag1.abs() > self.lag1_limit
            || self.runs_z.abs() > Z_LIMIT
            || self.ljung_box_z > Z_LIMIT
    }
}

/// The Wilson–Hilferty (1931) normal score of `q` against a χ² distribution with `k` degrees
/// of freedom: ((q/k)^⅓ − (1 − 2/(9k))) / √(2/(9k)), accurate to a few 10⁻³ in the tail for
/// k ≥ 3.
#[must_use]
pub fn chi2_score(q: f64, k: usize) -> f64 {
    let k = k.max(1) as f64;
    let v = 2.0 / (9.0 * k);
    ((q / k).cbrt() - (1.0 - v)) / v.sqrt()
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
        ljung_box_q: f64::NAN,
        lags: 0,
        ljung_box_z: f64::NAN,
    };
    if n < 4 {
        return nan;
    }
    let mean = r.iter().sum::<f64>() / n as f64;
    let var: f64 = r.iter().map(|x| (x - mean).powi(2)).sum();
    let rho = |k: usize| -> f64 {
        if var > 0.0 {
            r.iter()
                .zip(&r[k..])
                .map(|(a, b)| (a - mean) * (b - mean))
                .sum::<f64>()
                / var
        } else {
            f64::NAN
        }
    };
    let lag1 = rho(1);
    let nf = n as f64;
    let lags = (n / 5).clamp(1, 10);
    let ljung_box_q = nf
        * (nf + 2.0)
        * (1..=lags)
            .map(|k| rho(k).powi(2) / (nf - k as f64))
            .sum::<f64>();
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
        lag1_limit: Z_LIMIT / nf.sqrt(),
        runs_z,
        mean_sigma: mean,
        ljung_box_q,
        lags,
        ljung_box_z: chi2_score(ljung_box_q, lags),
    }
}

/// The whiteness statistics of one run channel, as `summary.json` stores them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockCheck {
    /// The channel's SI name (`u_m_s`, `psi_rad`, …).
    pub channel: String,
    /// Whether any whiteness test fails.
    pub fails: bool,
    /// Lag-1 autocorrelation ρ₁ of the normalised residuals.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub lag1: f64,
    /// Its limit 3/√n for white noise.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub lag1_limit: f64,
    /// Ljung–Box lags h.
    pub ljung_box_lags: usize,
    /// Ljung–Box statistic Q.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub ljung_box_q: f64,
    /// Wilson–Hilferty score of Q against χ²ₕ (flagged above 3).
    #[serde(deserialize_with = "nan_as_null::one")]
    pub ljung_box_z: f64,
    /// Mean residual in σ.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub mean_sigma: f64,
    /// Score √n·mean of the mean residual against white noise.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub mean_z: f64,
    /// The run's id.
    pub run: String,
    /// Runs-test z of the residuals' signs (flagged beyond ±3).
    #[serde(deserialize_with = "nan_as_null::one")]
    pub runs_z: f64,
    /// Samples n.
    pub samples: usize,
}

/// Goodness of fit against the stated noise, with its verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Goodness {
    /// The run channels' whiteness statistics, in data order.
    pub blocks: Vec<BlockCheck>,
    /// The range of χ²/ν that residuals of the stated noise reach (1 ± 3√(2/ν)).
    #[serde(deserialize_with = "nan_as_null::pair")]
    pub chi2_range: [f64; 2],
    /// Degrees of freedom ν of χ²/ν.
    pub dof: usize,
    /// Whether the model cannot explain the data within the stated noise: χ²/ν above its
    /// range, or residuals that are not white in some run channel.
    pub misfit: bool,
    /// χ²/ν = s².
    #[serde(deserialize_with = "nan_as_null::one")]
    pub reduced_chi2: f64,
    /// The verdict in one sentence.
    pub verdict: String,
}

impl Goodness {
    /// The checks of a fit with residual variance factor `s2` on `dof` degrees of freedom and
    /// these residual blocks.
    #[must_use]
    pub fn new(s2: f64, dof: usize, blocks: &[ResidualBlock]) -> Self {
        let (lo, hi) = chi2_range(dof);
        let checks: Vec<BlockCheck> = blocks
            .iter()
            .map(|b| {
                let w = whiteness(&b.r);
                BlockCheck {
                    channel: b.channel.name().to_string(),
                    fails: w.fails(),
                    lag1: w.lag1,
                    lag1_limit: w.lag1_limit,
                    ljung_box_lags: w.lags,
                    ljung_box_q: w.ljung_box_q,
                    ljung_box_z: w.ljung_box_z,
                    mean_sigma: w.mean_sigma,
                    mean_z: w.mean_sigma * (b.r.len() as f64).sqrt(),
                    run: b.run.clone(),
                    runs_z: w.runs_z,
                    samples: b.r.len(),
                }
            })
            .collect();
        let failing = checks.iter().filter(|c| c.fails).count();
        let misfit = s2 > hi || failing > 0;
        let verdict = if misfit {
            let why = match (s2 > hi, failing) {
                (true, 0) => format!("χ²/ν = {s2:.3} is above {hi:.3}"),
                (false, k) => format!(
                    "the residuals are not white in {k} of {} run channels",
                    checks.len()
                ),
                (true, k) => format!(
                    "χ²/ν = {s2:.3} is above {hi:.3} and the residuals are not white in {k} of {} run channels",
                    checks.len()
                ),
            };
            format!("misfit: {why}; the model cannot explain these data within the stated noise, so the headline intervals are the resampling ones, which include model error")
        } else {
            format!("no misfit: χ²/ν = {s2:.3} within [{lo:.3}, {hi:.3}] and white residuals in all {} run channels; the headline intervals are the linearised (or profile) ones", checks.len())
        };
        Self {
            blocks: checks,
            chi2_range: [lo, hi],
            dof,
            misfit,
            reduced_chi2: s2,
            verdict,
        }
    }
}

/// The goodness-of-fit warnings of `g`: χ²/ν outside its range, and each run channel whose
/// residuals are not white (with its statistics).
#[must_use]
pub fn warnings(g: &Goodness) -> Vec<String> {
    let mut out = Vec::new();
    let ([lo, hi], s2, dof) = (g.chi2_range, g.reduced_chi2, g.dof);
    if s2 > hi {
        out.push(format!(
            "χ²/ν = {s2:.3} is above {hi:.3} (1 + 3√(2/ν), ν = {dof}): the model does not explain the data within the stated noise (a model error, an underestimated σ, or a run that does not start where the model does); the linearised intervals are too narrow (the headline intervals are the resampling ones)"
        ));
    } else if s2 < lo {
        out.push(format!(
            "χ²/ν = {s2:.3} is below {lo:.3} (1 − 3√(2/ν), ν = {dof}): the stated noise σ is larger than the residuals; the intervals below are too wide"
        ));
    }
    let not_white: Vec<String> = g
        .blocks
        .iter()
        .filter(|b| b.fails)
        .map(|b| {
            format!(
                "{} {} (ρ₁ = {:+.2}, limit ±{:.2}; runs z = {:+.1}; Ljung–Box z = {:+.1}; mean {:+.2}σ)",
                b.run, b.channel, b.lag1, b.lag1_limit, b.runs_z, b.ljung_box_z, b.mean_sigma
            )
        })
        .collect();
    if !not_white.is_empty() {
        out.push(format!(
            "residuals are not white in {} of {} run channels: {}; the model cannot explain these data within the stated noise and the linearised intervals understate the uncertainty (the headline intervals are the resampling ones)",
            not_white.len(),
            g.blocks.len(),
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
        assert!(w.ljung_box_z.abs() < Z_LIMIT && !w.fails(), "{w:?}");
        // A slow sine under the noise (a model error of 1 σ) is caught by both statistics.
        let bad: Vec<f64> = r
            .iter()
            .enumerate()
            .map(|(i, x)| x + (i as f64 / 300.0).sin())
            .collect();
        let w = whiteness(&bad);
        assert!(w.lag1 > w.lag1_limit, "{w:?}");
        assert!(w.runs_z < -Z_LIMIT, "{w:?}");
        assert!(w.ljung_box_z > Z_LIMIT && w.fails(), "{w:?}");
    }

    #[test]
    fn ljung_box_is_chi_squared_for_white_noise() {
        // Over 400 seeded white series of 500 samples (h = 10 lags), Q has the χ²₁₀ mean 10
        // and variance 20 to within their sampling error, and its Wilson–Hilferty score
        // exceeds 3 about as often as N(0, 1) does (0.13 %: ≤ 3 of 400).
        let qs: Vec<f64> = (0..400)
            .map(|s| whiteness(&noise(500, 100 + s)).ljung_box_q)
            .collect();
        let mean = qs.iter().sum::<f64>() / 400.0;
        let var = qs.iter().map(|q| (q - mean).powi(2)).sum::<f64>() / 399.0;
        assert!(
            (mean - 10.0).abs() < 4.0 * (20.0f64 / 400.0).sqrt(),
            "{mean}"
        );
        assert!((var - 20.0).abs() < 8.0, "{var}");
        let flagged = qs.iter().filter(|&&q| chi2_score(q, 10) > Z_LIMIT).count();
        assert!(flagged <= 3, "{flagged}");
        // The score of χ²ₖ's median is ≈ 0 and of its 99.87 % quantile ≈ 3 (k = 10: 9.342 and
        // 28.785, SciPy 1.x `chi2.ppf`).
        assert!(chi2_score(9.342, 10).abs() < 0.01);
        approx::assert_abs_diff_eq!(chi2_score(28.785, 10), 3.0, epsilon = 0.03);
    }

    #[test]
    fn the_verdict_names_the_misfit() {
        let white = ResidualBlock {
            run: "a".into(),
            channel: Channel::U,
            r: noise(500, 3),
        };
        let g = Goodness::new(1.0, 499, std::slice::from_ref(&white));
        assert!(!g.misfit && g.verdict.starts_with("no misfit"), "{g:?}");
        let drift = ResidualBlock {
            r: white
                .r
                .iter()
                .enumerate()
                .map(|(i, x)| x + (i as f64 / 80.0).sin())
                .collect(),
            ..white.clone()
        };
        let g = Goodness::new(1.4, 998, &[white, drift]);
        assert!(g.misfit && !g.blocks[0].fails && g.blocks[1].fails, "{g:?}");
        assert!(
            g.verdict.contains("not white in 1 of 2 run channels"),
            "{}",
            g.verdict
        );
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
        assert!(warnings(&Goodness::new(1.0, 200, std::slice::from_ref(&block))).is_empty());
        let w = warnings(&Goodness::new(105.0, 200, &[block]));
        assert_eq!(w.len(), 1);
        assert!(
            w[0].starts_with("χ²/ν = 105.000 is above 1.300 (1 + 3√(2/ν), ν = 200)"),
            "{}",
            w[0]
        );
    }
}
