//! Resampling intervals that include model error (docs/model.md §10.7).
//!
//! The linearised interval s²(JᵀJ)⁻¹ assumes the residuals are the stated white noise. When
//! the model cannot explain the data, the residuals are correlated within a run and differ in
//! mean from run to run, and that interval is far too narrow. Resampling whole units of data
//! (runs, or contiguous time blocks of a run) and refitting lets the spread of the estimates
//! between units, which a model error creates, show in the interval:
//!
//! - **Leave-one-out jackknife** (default): g refits, each without one unit; standard error
//!   SE_J = √((g − 1)/g Σ (θ₍ₖ₎ − θ̄)²) (Efron & Stein 1981) and the interval
//!   θ̂ ± t₀.₉₇₅,g−1 · SE_J around the full-data estimate.
//! - **Bootstrap over units**: B refits with multinomial weights on the g units (a block
//!   bootstrap when the units are time blocks; Künsch 1989), seeded from the study; the
//!   interval is the 2.5–97.5 % percentile interval of the refitted estimates.
//!
//! Each refit minimises Σ wᵤ Σ r² over the units (weights 0 or 1 for the jackknife, counts for
//! the bootstrap), starting from the full-data estimate with the fit's bounds and iteration
//! limit; priors keep weight 1. The refits run in parallel (rayon) and each is deterministic,
//! so the result does not depend on the thread count.
//!
//! Units: whole runs when there are at least [`MIN_UNITS`] runs (`units = "auto"`), else
//! `blocks_per_run` contiguous time blocks of every run (all channels of a block together).
//! A time block must be longer than the residuals' correlation time for the interval to hold;
//! with few units the interval is itself uncertain (g = 5 gives t₀.₉₇₅,₄ = 2.78).

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::lm::{levenberg_marquardt, LmResult};
use super::spec::Identification;
use super::uncertainty::t975;

/// The fewest runs that `units = "auto"` resamples as whole runs.
pub const MIN_UNITS: usize = 3;

/// How the resampling interval is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Leave one unit out at a time.
    #[default]
    Jackknife,
    /// Multinomial resampling of the units, `replicates` times.
    Bootstrap,
    /// No resampling interval (the headline is the linearised or profile interval even under
    /// misfit, and the summary says so).
    None,
}

/// The units the resampling leaves out or redraws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Units {
    /// Runs when there are at least [`MIN_UNITS`], else time blocks.
    #[default]
    Auto,
    /// Whole runs.
    Runs,
    /// `blocks_per_run` contiguous time blocks of every run.
    TimeBlocks,
}

/// The `[resampling]` table of an identification study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResamplingSpec {
    /// `jackknife` (default), `bootstrap` or `none`.
    #[serde(default)]
    pub method: Method,
    /// `auto` (default), `runs` or `time_blocks`.
    #[serde(default)]
    pub units: Units,
    /// Time blocks per run when the units are time blocks (default 5).
    #[serde(default = "default_blocks")]
    pub blocks_per_run: usize,
    /// Bootstrap replicates (default 200).
    #[serde(default = "default_replicates")]
    pub replicates: usize,
}

fn default_blocks() -> usize {
    5
}
fn default_replicates() -> usize {
    200
}

impl Default for ResamplingSpec {
    fn default() -> Self {
        Self {
            method: Method::default(),
            units: Units::default(),
            blocks_per_run: default_blocks(),
            replicates: default_replicates(),
        }
    }
}

impl ResamplingSpec {
    /// Checks the numbers, naming the key of the first wrong one.
    ///
    /// # Errors
    /// The key and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(2..=100).contains(&self.blocks_per_run) {
            return Err((
                "blocks_per_run",
                format!("{}: must be 2 to 100", self.blocks_per_run),
            ));
        }
        if !(20..=10_000).contains(&self.replicates) {
            return Err((
                "replicates",
                format!("{}: must be 20 to 10000", self.replicates),
            ));
        }
        Ok(())
    }
}

/// A finished resampling interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Resampling {
    /// The method used.
    pub method: Method,
    /// What the units were, in words (`5 runs`, `4 time blocks of each of 2 runs`).
    pub units: String,
    /// Number of units g.
    pub unit_count: usize,
    /// The refitted estimates, one row per replicate that converged (jackknife: unit k left
    /// out, in unit order).
    pub estimates: Vec<Vec<f64>>,
    /// Refits that failed to simulate.
    pub failed: usize,
    /// Standard error of each parameter (jackknife SE_J, or the bootstrap standard deviation).
    pub std_err: Vec<f64>,
    /// The 95 % interval of each parameter, low end first.
    pub ci95: Vec<[f64; 2]>,
    /// Residual evaluations spent.
    pub evaluations: usize,
}

/// The unit of every entry of [`Identification::residuals`] at `theta` (`None` for a prior,
/// which is never reweighted), the number of units and their description.
///
/// # Errors
/// The residuals fail at `theta`.
fn unit_map(
    id: &Identification,
    theta: &[f64],
    spec: &ResamplingSpec,
) -> Result<(Vec<Option<usize>>, usize, String), String> {
    let by_runs = match spec.units {
        Units::Runs => true,
        Units::TimeBlocks => false,
        Units::Auto => id.runs.len() >= MIN_UNITS,
    };
    let blocks = id.residual_blocks(theta)?;
    let mut map = Vec::new();
    for b in &blocks {
        let run = id.runs.iter().position(|r| r.id == b.run).unwrap_or(0);
        let n = b.r.len().max(1);
        map.extend((0..b.r.len()).map(|i| {
            Some(if by_runs {
                run
            } else {
                run * spec.blocks_per_run + i * spec.blocks_per_run / n
            })
        }));
    }
    // Identification::residuals appends one residual per prior after the data.
    let priors = id
        .file
        .parameters
        .iter()
        .filter(|p| p.prior_mean.is_some() && p.prior_sd.is_some())
        .count();
    map.extend(std::iter::repeat_n(None, priors));
    let runs = id.runs.len();
    Ok(if by_runs {
        (map, runs, format!("{runs} runs"))
    } else {
        let g = runs * spec.blocks_per_run;
        (
            map,
            g,
            format!(
                "{} time blocks of each of {runs} run{}",
                spec.blocks_per_run,
                if runs == 1 { "" } else { "s" }
            ),
        )
    })
}

/// The resampling interval of the fit `best` of `id` (see the module docs), or `None` when
/// the spec asks for none or there are fewer than two units.
///
/// # Errors
/// The residuals fail at the estimate.
pub fn resample(
    id: &Identification,
    best: &LmResult,
    spec: &ResamplingSpec,
) -> Result<Option<Resampling>, String> {
    if spec.method == Method::None {
        return Ok(None);
    }
    let (map, g, units) = unit_map(id, &best.theta, spec)?;
    if g < 2 {
        return Ok(None);
    }
    let weights: Vec<Vec<f64>> = match spec.method {
        Method::Jackknife => (0..g)
            .map(|k| (0..g).map(|u| if u == k { 0.0 } else { 1.0 }).collect())
            .collect(),
        Method::Bootstrap => {
            let mut rng = crate::optim::rng_from(id.file.seed, 0x4a4b);
            (0..spec.replicates)
                .map(|_| {
                    let mut w = vec![0.0; g];
                    for _ in 0..g {
                        w[rng.random_range(0..g)] += 1.0;
                    }
                    w
                })
                .collect()
        }
        Method::None => unreachable!("returned above"),
    };
    let lo: Vec<f64> = id.file.parameters.iter().map(|q| q.lower).collect();
    let hi: Vec<f64> = id.file.parameters.iter().map(|q| q.upper).collect();
    let fixed = vec![false; lo.len()];
    let refits: Vec<Result<LmResult, String>> = weights
        .par_iter()
        .map(|w| {
            let scale: Vec<f64> = map.iter().map(|u| u.map_or(1.0, |u| w[u].sqrt())).collect();
            let f = |th: &[f64]| -> Result<Vec<f64>, String> {
                let mut r = id.residuals(th)?;
                for (x, s) in r.iter_mut().zip(&scale) {
                    *x *= s;
                }
                Ok(r)
            };
            levenberg_marquardt(&f, &best.theta, &lo, &hi, &fixed, id.file.max_iterations)
        })
        .collect();
    let evaluations = refits
        .iter()
        .map(|r| r.as_ref().map_or(1, |x| x.evaluations))
        .sum();
    let failed = refits.iter().filter(|r| r.is_err()).count();
    let estimates: Vec<Vec<f64>> = refits.into_iter().flatten().map(|r| r.theta).collect();
    let p = best.theta.len();
    let (std_err, ci95) = (0..p)
        .map(|j| {
            let x: Vec<f64> = estimates.iter().map(|e| e[j]).collect();
            match spec.method {
                Method::Jackknife => jackknife_interval(&x, best.theta[j]),
                _ => bootstrap_interval(&x),
            }
        })
        .unzip();
    Ok(Some(Resampling {
        method: spec.method,
        units,
        unit_count: g,
        estimates,
        failed,
        std_err,
        ci95,
        evaluations,
    }))
}

fn mean_and_ss(x: &[f64]) -> (f64, f64) {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    (mean, x.iter().map(|v| (v - mean).powi(2)).sum())
}

/// The jackknife standard error SE_J = √((g − 1)/g Σ (θ₍ₖ₎ − θ̄)²) of the g leave-one-out
/// estimates `x` and the 95 % interval `centre` ± t₀.₉₇₅,g−1 SE_J (NaN below two estimates).
#[must_use]
pub fn jackknife_interval(x: &[f64], centre: f64) -> (f64, [f64; 2]) {
    let g = x.len();
    if g < 2 {
        return (f64::NAN, [f64::NAN; 2]);
    }
    let (_, ss) = mean_and_ss(x);
    let se = ((g as f64 - 1.0) / g as f64 * ss).sqrt();
    let h = t975((g - 1) as f64) * se;
    (se, [centre - h, centre + h])
}

/// The bootstrap standard deviation of the replicate estimates `x` and their 2.5–97.5 %
/// percentile interval (type-7 quantiles; NaN below two estimates).
#[must_use]
pub fn bootstrap_interval(x: &[f64]) -> (f64, [f64; 2]) {
    if x.len() < 2 {
        return (f64::NAN, [f64::NAN; 2]);
    }
    let (_, ss) = mean_and_ss(x);
    let sorted = crate::stats::sorted_finite(x);
    (
        (ss / (x.len() as f64 - 1.0)).sqrt(),
        [
            crate::stats::quantile_sorted(&sorted, 0.025),
            crate::stats::quantile_sorted(&sorted, 0.975),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jackknife_of_a_mean_is_its_standard_error() {
        // For the sample mean, the leave-one-out means give SE_J = s/√n exactly
        // (Efron & Stein 1981).
        let y = [1.0, 4.0, 2.5, 7.0, 3.0, 5.5];
        let n = y.len() as f64;
        let total: f64 = y.iter().sum();
        let loo: Vec<f64> = y.iter().map(|v| (total - v) / (n - 1.0)).collect();
        let (mean, ss) = mean_and_ss(&y);
        let s = (ss / (n - 1.0)).sqrt();
        let (se, ci) = jackknife_interval(&loo, mean);
        approx::assert_relative_eq!(se, s / n.sqrt(), max_relative = 1e-12);
        approx::assert_relative_eq!(ci[1] - mean, 2.571 * se, max_relative = 1e-12);
        assert!(jackknife_interval(&[1.0], 1.0).0.is_nan());
    }

    #[test]
    fn the_bootstrap_interval_is_the_percentile_range() {
        let x: Vec<f64> = (0..=200).map(f64::from).collect();
        let (sd, ci) = bootstrap_interval(&x);
        approx::assert_relative_eq!(ci[0], 5.0, epsilon = 1e-12);
        approx::assert_relative_eq!(ci[1], 195.0, epsilon = 1e-12);
        approx::assert_relative_eq!(sd, (201.0f64 * 202.0 / 12.0).sqrt(), max_relative = 1e-12);
    }

    #[test]
    fn a_resampling_table_is_checked() {
        let spec: ResamplingSpec =
            toml::from_str("method = \"bootstrap\"\nreplicates = 5").unwrap();
        assert_eq!(spec.check().unwrap_err().0, "replicates");
        assert!(toml::from_str::<ResamplingSpec>("method = \"jacknife\"").is_err());
        assert_eq!(ResamplingSpec::default().check(), Ok(()));
    }
}
