//! The typed `summary.json` of an identification ([`IdentSummary`]): written by the results
//! folder (`report::ident::write_identification`) and read back by its report, so that both
//! sides share one set of field names and a missing field is an error, never a default.
//!
//! Fields are declared in alphabetical order, the order in which the file has always been
//! written. A number that is not finite (a NaN standard error, a profile interval the grid
//! does not reach) is written as `null`, as JSON has no NaN, and read back as NaN.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::fit::FitResult;
use super::goodness::Goodness;
use super::resample::Method;
use super::spec::Identification;
use super::steps::StepCheck;

/// What `summary.json` of an identification holds: the fit's statistics, its estimates with
/// their intervals, the residuals per channel, the warnings and the profiles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentSummary {
    /// Residual statistics per fitted channel, by SI channel name (`u_m_s`, `psi_rad`, …).
    pub channels: BTreeMap<String, ChannelSummary>,
    /// Condition number of JᵀJ in span-scaled coordinates (`null` when infinite).
    #[serde(deserialize_with = "nan_as_null::one")]
    pub condition_jtj: f64,
    /// Correlation matrix of the estimates, row-major in parameter order.
    #[serde(deserialize_with = "nan_as_null::matrix")]
    pub correlation: Vec<Vec<f64>>,
    /// Weighted cost ½ Σ (r/σ)² at the optimum.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub cost: f64,
    /// Covariance s² (JᵀJ)⁻¹ of the estimates in the vehicle file's units, row-major in
    /// parameter order: what a later design of experiments (`kind = "next_test"`) starts from.
    /// Empty when read from a folder written before the covariance was stored (such a folder
    /// still rebuilds its report; `next_test` asks for the identification to be re-run).
    #[serde(default, deserialize_with = "nan_as_null::matrix")]
    pub covariance: Vec<Vec<f64>>,
    /// Degrees of freedom N − p of the residual variance.
    pub dof: usize,
    /// Residual evaluations (simulations of every run) spent by the whole fit.
    pub evaluations: usize,
    /// The linear first estimate of the surge coefficients, or why there is none.
    pub first_estimate: FirstEstimate,
    /// Goodness of fit against the stated noise and its misfit verdict (`null` in a folder
    /// written before it was stored).
    #[serde(default)]
    pub goodness: Option<Goodness>,
    /// Levenberg–Marquardt iterations of the best start.
    pub iterations: usize,
    /// The folder's kind, always `identify` (what tells a report folder's kind).
    pub kind: String,
    /// The free parameters in the study file's order.
    pub parameters: Vec<ParameterSummary>,
    /// The profile-likelihood curves of the parameters the study asked to profile.
    pub profiles: Vec<ProfileSummary>,
    /// Residual variance factor s² (reduced χ²; ≈ 1 when the stated σ are right).
    #[serde(deserialize_with = "nan_as_null::one")]
    pub reduced_chi2: f64,
    /// The resampling interval's method and units (`null` when none was made).
    #[serde(default)]
    pub resampling: Option<ResamplingSummary>,
    /// Data rows dropped on load under `drop_invalid`.
    pub rows_dropped: usize,
    /// Identifiers of the runs fitted, in data order.
    pub runs: Vec<String>,
    /// Cost of each start (the initial design first) before refinement.
    #[serde(deserialize_with = "nan_as_null::vec")]
    pub start_costs: Vec<f64>,
    /// The step check at half the simulation steps (`null` in a folder written before it was
    /// stored).
    #[serde(default)]
    pub step_check: Option<StepCheck>,
    /// Name of the identification study.
    pub study: String,
    /// Wall-clock time of the fit (s).
    #[serde(deserialize_with = "nan_as_null::one")]
    pub wall_time_s: f64,
    /// Identifiability warnings (bounds, correlations, conditioning, large errors).
    pub warnings: Vec<String>,
}

/// The residuals of one channel at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelSummary {
    /// Coefficient of determination 1 − SS_res / SS_tot of the measured values.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub r2: f64,
    /// Root-mean-square residual in SI units.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub rmse_si: f64,
    /// Number of samples of the channel over all runs.
    pub samples: usize,
    /// The stated noise σ in SI units.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub sigma_si: f64,
}

/// How a resampling interval was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResamplingSummary {
    /// Residual evaluations spent on the refits.
    pub evaluations: usize,
    /// Refits that failed to simulate.
    pub failed: usize,
    /// `jackknife` or `bootstrap`.
    pub method: Method,
    /// Number of units g.
    pub unit_count: usize,
    /// The units, in words (`5 runs`).
    pub units: String,
}

fn nan() -> f64 {
    f64::NAN
}

fn nan_pair() -> [f64; 2] {
    [f64::NAN; 2]
}

/// One free parameter's estimate and its intervals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterSummary {
    /// The linearised 95 % interval θ ± t·SE, low end first.
    #[serde(deserialize_with = "nan_as_null::pair")]
    pub ci95: [f64; 2],
    /// The fitted value, in the vehicle file's units for the key.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub estimate: f64,
    /// Which interval is the headline one (`linearised`, `profile`, `jackknife over 5 runs`,
    /// …; empty in a folder written before the headline was stored).
    #[serde(default)]
    pub headline: String,
    /// The headline 95 % interval, clipped to the bounds (see `crate::ident::headline`).
    #[serde(default = "nan_pair", deserialize_with = "nan_as_null::pair")]
    pub headline_ci95: [f64; 2],
    /// The value the fit started from.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub initial: f64,
    /// The vehicle-file key path of the parameter.
    pub key: String,
    /// The resampling 95 % interval (NaN when none was made).
    #[serde(default = "nan_pair", deserialize_with = "nan_as_null::pair")]
    pub resampling_ci95: [f64; 2],
    /// The resampling standard error (NaN when none was made).
    #[serde(default = "nan", deserialize_with = "nan_as_null::one")]
    pub resampling_std_err: f64,
    /// Standard error from s² (JᵀJ)⁻¹.
    #[serde(deserialize_with = "nan_as_null::one")]
    pub std_err: f64,
}

/// One profile-likelihood curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProfileSummary {
    /// The 95 % profile interval, low end first (NaN on a side the grid does not reach).
    #[serde(deserialize_with = "nan_as_null::pair")]
    pub ci95: [f64; 2],
    /// 2 Δcost / s² at each grid value, the other parameters re-fitted.
    #[serde(deserialize_with = "nan_as_null::vec")]
    pub delta_chi2: Vec<f64>,
    /// The values the parameter was fixed at.
    #[serde(deserialize_with = "nan_as_null::vec")]
    pub grid: Vec<f64>,
    /// The vehicle-file key path of the profiled parameter.
    pub key: String,
}

/// The linear first estimate of the surge coefficients as stored, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FirstEstimate {
    /// The estimate, conditional on the assumed surge mass.
    Estimate {
        /// Effective quadratic drag k (kg/m).
        #[serde(deserialize_with = "nan_as_null::one")]
        effective_drag_kg_per_m: f64,
        /// How the estimate was made, in words.
        method: String,
        /// RMS of the equation residual relative to the RMS of its left-hand side.
        #[serde(deserialize_with = "nan_as_null::one")]
        relative_residual: f64,
        /// The surge mass m + m_a the estimate assumes (kg).
        #[serde(deserialize_with = "nan_as_null::one")]
        surge_mass_kg_assumed: f64,
        /// Thrust scale s in T = s f² (N·s²).
        #[serde(deserialize_with = "nan_as_null::one")]
        thrust_scale_n_s2: f64,
        /// Number of integral-form equations used.
        windows: usize,
    },
    /// No estimate could be made.
    Unavailable {
        /// Why not (for example, the vehicle has no tail-frequency runs).
        unavailable: String,
    },
}

/// How the first estimate is made, as the summary states it.
const FIRST_ESTIMATE_METHOD: &str = "sign-constrained linear least squares on the integral surge equation (Clarabel), given m + m_a";

impl IdentSummary {
    /// The summary of `fit` of `id`, with the residual statistics `channels` computed by the
    /// caller (which holds the simulated runs).
    #[must_use]
    pub fn new(
        id: &Identification,
        fit: &FitResult,
        channels: BTreeMap<String, ChannelSummary>,
    ) -> Self {
        let th = &fit.best.theta;
        let u = &fit.uncertainty;
        let p = id.n_params();
        Self {
            channels,
            condition_jtj: u.condition,
            correlation: (0..p)
                .map(|i| (0..p).map(|j| u.correlation[(i, j)]).collect())
                .collect(),
            cost: fit.best.cost,
            covariance: (0..p)
                .map(|i| (0..p).map(|j| u.covariance[(i, j)]).collect())
                .collect(),
            dof: u.dof,
            evaluations: fit.evaluations,
            first_estimate: match &fit.first_estimate {
                Ok(e) => FirstEstimate::Estimate {
                    effective_drag_kg_per_m: e.drag_kg_per_m,
                    method: FIRST_ESTIMATE_METHOD.into(),
                    relative_residual: e.relative_residual,
                    surge_mass_kg_assumed: e.surge_mass_kg,
                    thrust_scale_n_s2: e.thrust_scale_n_s2,
                    windows: e.windows,
                },
                Err(why) => FirstEstimate::Unavailable {
                    unavailable: why.clone(),
                },
            },
            goodness: Some(fit.goodness.clone()),
            iterations: fit.best.iterations,
            kind: "identify".into(),
            parameters: id
                .file
                .parameters
                .iter()
                .enumerate()
                .map(|(i, q)| ParameterSummary {
                    ci95: [th[i] - u.ci95[i], th[i] + u.ci95[i]],
                    estimate: th[i],
                    headline: fit.headline[i].kind.clone(),
                    headline_ci95: fit.headline[i].ci95,
                    initial: id.initial[i],
                    key: q.key.clone(),
                    resampling_ci95: fit.resampling.as_ref().map_or(nan_pair(), |r| r.ci95[i]),
                    resampling_std_err: fit.resampling.as_ref().map_or(f64::NAN, |r| r.std_err[i]),
                    std_err: u.std_err[i],
                })
                .collect(),
            profiles: fit
                .profiles
                .iter()
                .map(|p| ProfileSummary {
                    ci95: [p.low, p.high],
                    delta_chi2: p.delta_chi2.clone(),
                    grid: p.grid.clone(),
                    key: p.key.clone(),
                })
                .collect(),
            reduced_chi2: u.s2,
            resampling: fit.resampling.as_ref().map(|r| ResamplingSummary {
                evaluations: r.evaluations,
                failed: r.failed,
                method: r.method,
                unit_count: r.unit_count,
                units: r.units.clone(),
            }),
            rows_dropped: id.dropped,
            runs: id.runs.iter().map(|r| r.id.clone()).collect(),
            start_costs: fit.start_costs.clone(),
            step_check: Some(fit.step_check.clone()),
            study: id.file.name.clone(),
            wall_time_s: fit.wall_s,
            warnings: fit.warnings.clone(),
        }
    }
}

/// JSON has no NaN: serde_json writes a non-finite number as `null`, and these read `null`
/// back as NaN (a missing field is still an error).
pub(crate) mod nan_as_null {
    use serde::{Deserialize, Deserializer};

    /// Reads a number, `null` as NaN.
    pub fn one<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    /// Reads a list of numbers, each `null` as NaN.
    pub fn vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(d)?
            .into_iter()
            .map(|x| x.unwrap_or(f64::NAN))
            .collect())
    }

    /// Reads a pair of numbers, each `null` as NaN.
    pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        let [a, b] = <[Option<f64>; 2]>::deserialize(d)?;
        Ok([a.unwrap_or(f64::NAN), b.unwrap_or(f64::NAN)])
    }

    /// Reads a matrix of numbers (a list of rows), each `null` as NaN.
    pub fn matrix<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        Ok(Vec::<Vec<Option<f64>>>::deserialize(d)?
            .into_iter()
            .map(|r| r.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> IdentSummary {
        IdentSummary {
            channels: BTreeMap::from([(
                "u_m_s".to_string(),
                ChannelSummary {
                    r2: 0.99,
                    rmse_si: 0.01,
                    samples: 40,
                    sigma_si: 0.01,
                },
            )]),
            condition_jtj: f64::INFINITY,
            correlation: vec![vec![1.0, f64::NAN], vec![f64::NAN, 1.0]],
            cost: 12.5,
            covariance: vec![vec![4e-4, f64::NAN], vec![f64::NAN, 1e-2]],
            dof: 38,
            evaluations: 90,
            first_estimate: FirstEstimate::Unavailable {
                unavailable: "no tail-frequency runs".into(),
            },
            goodness: None,
            iterations: 7,
            kind: "identify".into(),
            parameters: vec![ParameterSummary {
                ci95: [0.1, 0.3],
                estimate: 0.2,
                headline: "linearised".into(),
                headline_ci95: [0.1, 0.3],
                initial: 0.25,
                key: "hull.surge_drag_coefficient".into(),
                resampling_ci95: [f64::NAN, 0.35],
                resampling_std_err: f64::NAN,
                std_err: f64::NAN,
            }],
            profiles: vec![ProfileSummary {
                ci95: [f64::NAN, 0.4],
                delta_chi2: vec![1.0, 0.0],
                grid: vec![0.1, 0.2],
                key: "hull.surge_drag_coefficient".into(),
            }],
            reduced_chi2: 1.02,
            resampling: None,
            rows_dropped: 0,
            runs: vec!["a".into()],
            start_costs: vec![14.0, f64::INFINITY],
            step_check: None,
            study: "fit".into(),
            wall_time_s: 0.5,
            warnings: Vec::new(),
        }
    }

    #[test]
    fn round_trips_with_non_finite_numbers_as_null() {
        let s = sample();
        let text = serde_json::to_string_pretty(&s).unwrap();
        assert!(text.contains("\"condition_jtj\": null"), "{text}");
        let back: IdentSummary = serde_json::from_str(&text).unwrap();
        assert!(back.condition_jtj.is_nan() && back.parameters[0].std_err.is_nan());
        assert!(back.profiles[0].ci95[0].is_nan() && back.correlation[0][1].is_nan());
        assert_eq!(back.first_estimate, s.first_estimate);
        assert_eq!(back.runs, s.runs);
        // Written in alphabetical order, as the untyped map wrote it.
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(serde_json::to_string_pretty(&v).unwrap(), text);
    }

    #[test]
    fn a_missing_field_is_an_error_naming_it() {
        let mut v = serde_json::to_value(sample()).unwrap();
        v.as_object_mut().unwrap().remove("reduced_chi2");
        let e = serde_json::from_value::<IdentSummary>(v).unwrap_err();
        assert!(
            e.to_string().contains("missing field `reduced_chi2`"),
            "{e}"
        );
    }
}
