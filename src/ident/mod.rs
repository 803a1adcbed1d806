//! Parameter identification: fit model parameters to tank-test runs by simulation-error least
//! squares, with multi-start, bounds, optional Gaussian priors, and an honest uncertainty
//! statement (covariance from the Jacobian, confidence intervals, correlations,
//! identifiability warnings, profile likelihood).
//!
//! The cost is ½ Σ rᵢ², with rᵢ = (model − measured)/σ_channel over every sample of every run
//! and channel used (headings wrapped to ±π), plus (θ − μ)/σ_prior for each prior.
//!
//! **Method.** Starts: the initial design plus a seeded Latin hypercube, evaluated in parallel
//! through the studies' evaluator. The best `refine` starts are polished by a bounded
//! Levenberg–Marquardt (Moré 1978) in unit-box coordinates, the Jacobian by forward
//! differences with the p + 1 simulations of each iteration run in parallel; a step that
//! leaves the box is projected back onto it. argmin offers Gauss-Newton but neither bounds nor
//! Levenberg–Marquardt, hence our own (small, tested) implementation.
//!
//! **Uncertainty** (as lmfit): s² = 2·cost/(N − p), Cov = s² (JᵀJ)⁻¹ at the optimum in physical
//! units, standard errors √diag, 95 % intervals θ ± t₀.₉₇₅,N−p·SE, correlations. Warnings: a
//! parameter at a bound, |correlation| > 0.95, a near-singular JᵀJ (condition > 10¹⁰), or a
//! standard error larger than the estimate. Profile likelihood for chosen parameters: the
//! others re-fitted on a grid, and the interval where 2Δcost/s² ≤ 3.84.

pub mod data;
pub mod linear;
pub mod model;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::format_f64;
use crate::config::{data_dir, VehicleConfig};
use crate::error::LoadError;
use crate::error::SpecError;
use data::{Channel, Run};

/// One free parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Vehicle-file key path.
    pub key: String,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Initial value (default: the vehicle file's value).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<f64>,
    /// Gaussian prior mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_mean: Option<f64>,
    /// Gaussian prior standard deviation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_sd: Option<f64>,
}

/// Noise level of a channel, in the data file's units (e.g. degrees for `psi_deg`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// Standard deviation of the measurement noise.
    pub sigma: f64,
}

/// An identification study file (`kind = "identify"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifyFile {
    /// Study name.
    pub name: String,
    /// Must be `identify`.
    pub kind: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Vehicle file (or `tendon` / `propeller`).
    pub vehicle: String,
    /// Overrides of the vehicle.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
    /// Data files (relative to the study file, else to the data folder).
    pub data: Vec<String>,
    /// Only these runs (default all).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<String>,
    /// Drop invalid rows (and report how many) instead of failing.
    #[serde(default)]
    pub drop_invalid: bool,
    /// Channels used and their noise (`u_m_s = { sigma = 0.01 }`, `psi_deg = { sigma = 0.5 }`).
    pub channels: BTreeMap<String, ChannelSpec>,
    /// Free parameters.
    pub parameters: Vec<ParameterSpec>,
    /// Latin-hypercube starts besides the initial values.
    #[serde(default = "default_starts")]
    pub starts: usize,
    /// Starts polished by Levenberg–Marquardt.
    #[serde(default = "default_refine")]
    pub refine: usize,
    /// Levenberg–Marquardt iterations per start.
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    /// Parameters to profile.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub profile: Vec<String>,
    /// Seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Output folder (default `reports/<name>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub out: Option<String>,
}

fn default_starts() -> usize {
    8
}
fn default_refine() -> usize {
    2
}
fn default_iterations() -> usize {
    30
}
fn default_seed() -> u64 {
    1
}

/// A validated identification problem.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The file, resolved.
    pub file: IdentifyFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// The baseline vehicle.
    pub baseline: VehicleConfig,
    /// Runs used.
    pub runs: Vec<Run>,
    /// Rows dropped on load.
    pub dropped: usize,
    /// Channels used with σ in SI.
    pub channels: Vec<(Channel, f64)>,
    /// Initial values.
    pub initial: Vec<f64>,
}

fn channel_of(name: &str) -> Option<(Channel, f64)> {
    let deg = std::f64::consts::PI / 180.0;
    Some(match name {
        "u_m_s" => (Channel::U, 1.0),
        "x_m" => (Channel::X, 1.0),
        "y_m" => (Channel::Y, 1.0),
        "psi_deg" => (Channel::Psi, deg),
        "psi_rad" => (Channel::Psi, 1.0),
        "r_rad_s" => (Channel::R, 1.0),
        "servo_deg" => (Channel::Servo, deg),
        _ => return None,
    })
}

fn line_of(text: &str, key: &str, nth: usize) -> usize {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let t = l.trim_start();
            t.strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with('='))
        })
        .nth(nth)
        .map_or(1, |(i, _)| i + 1)
}

impl Identification {
    /// Every file the identification reads: the study file, the vehicle (and its propeller
    /// table) and the data files.
    #[must_use]
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut v = vec![self.path.clone()];
        v.extend(crate::outdir::vehicle_inputs(&self.baseline));
        for r in &self.runs {
            if !v.contains(&r.source) {
                v.push(r.source.clone());
            }
        }
        v
    }

    /// Reads and validates an identification study: the vehicle loads, every parameter key
    /// exists and is numeric, bounds hold the initial value, the data load, and there are more
    /// samples than free parameters.
    ///
    /// # Errors
    /// [`SpecError`] naming the file, line and key; data errors naming file, row and column.
    pub fn load(path: &Path) -> Result<Self, SpecError> {
        Self::load_with(path, false)
    }

    /// As [`Identification::load`]; `drop_invalid` (the `--drop-invalid` flag) drops invalid
    /// rows even when the file does not ask to.
    ///
    /// # Errors
    /// As [`Identification::load`].
    pub fn load_with(path: &Path, drop_invalid: bool) -> Result<Self, SpecError> {
        let text = crate::error::read_text(path)?;
        let mut id = Self::from_text_with(path, &text, drop_invalid)?;
        id.file.drop_invalid |= drop_invalid;
        Ok(id)
    }

    /// As [`Identification::load`], from text.
    ///
    /// # Errors
    /// As [`Identification::load`].
    pub fn from_text(path: &Path, text: &str) -> Result<Self, SpecError> {
        Self::from_text_with(path, text, false)
    }

    fn from_text_with(path: &Path, text: &str, drop_invalid: bool) -> Result<Self, SpecError> {
        let text = crate::error::without_bom(text);
        let mut file: IdentifyFile = toml::from_str(text).map_err(|e| SpecError::Syntax {
            path: path.to_path_buf(),
            line: e.span().map_or(0, |s| {
                text[..s.start.min(text.len())].matches('\n').count() + 1
            }),
            message: e.message().replace('\n', " ").trim().to_string(),
        })?;
        let err = |key: &str, nth: usize, label: String, message: String| SpecError::Key {
            path: path.to_path_buf(),
            line: line_of(text, key, nth),
            key: label,
            message,
        };
        if file.kind != "identify" {
            return Err(err(
                "kind",
                0,
                "kind".into(),
                format!("`{}`: expected \"identify\"", file.kind),
            ));
        }
        for (key, value, limit) in [
            ("starts", file.starts, 10_000),
            ("refine", file.refine, 1_000),
            ("max_iterations", file.max_iterations, 10_000),
        ] {
            if value > limit {
                return Err(err(key, 0, key.into(), format!("{value}: at most {limit}")));
            }
        }
        for (i, p) in file.parameters.iter().enumerate() {
            if p.prior_mean.is_some_and(|m| !m.is_finite())
                || p.prior_sd.is_some_and(|m| !m.is_finite())
                || p.initial.is_some_and(|m| !m.is_finite())
            {
                return Err(err(
                    "prior_mean",
                    0,
                    format!("parameters[{i}]"),
                    "initial, prior_mean and prior_sd must be finite numbers".into(),
                ));
            }
        }
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let vehicle_arg = match file.vehicle.as_str() {
            "tendon" | "propeller" => file.vehicle.clone(),
            p => dir.join(p).to_string_lossy().into_owned(),
        };
        let baseline = VehicleConfig::load(&vehicle_arg, &file.set)?;
        let tree: toml::Table = baseline.tree().clone();
        let mut initial = Vec::new();
        for (i, p) in file.parameters.iter_mut().enumerate() {
            let current = p
                .key
                .split('.')
                .try_fold(None::<&toml::Value>, |acc, part| {
                    let t = match acc {
                        None => Some(&tree),
                        Some(v) => v.as_table(),
                    }?;
                    t.get(part).map(Some)
                })
                .flatten();
            let Some(value) =
                current.and_then(|v| v.as_float().or_else(|| v.as_integer().map(|x| x as f64)))
            else {
                return Err(err(
                    "key",
                    i,
                    format!("parameters[{i}].key"),
                    format!("`{}` is not a numeric key of the vehicle file", p.key),
                ));
            };
            if !(p.lower.is_finite() && p.upper.is_finite()) || p.lower >= p.upper {
                return Err(err(
                    "lower",
                    i,
                    format!("parameters[{i}].lower"),
                    format!("lower {} must be below upper {}", p.lower, p.upper),
                ));
            }
            if let Some((lo, hi)) = baseline.annotation(&p.key).and_then(|a| a.range) {
                if p.lower < lo || p.upper > hi {
                    return Err(err(
                        "lower",
                        i,
                        format!("parameters[{i}]"),
                        format!(
                            "bounds [{}, {}] leave the stated range [{lo}, {hi}] of `{}`: a fit searches only inside the ranges",
                            p.lower, p.upper, p.key
                        ),
                    ));
                }
            }
            let x0 = p.initial.unwrap_or(value);
            if !(p.lower..=p.upper).contains(&x0) {
                return Err(err(
                    if p.initial.is_some() {
                        "initial"
                    } else {
                        "lower"
                    },
                    i,
                    format!("parameters[{i}]"),
                    format!(
                        "the bounds [{}, {}] exclude the initial value {x0}",
                        p.lower, p.upper
                    ),
                ));
            }
            if p.prior_mean.is_some() != p.prior_sd.is_some()
                || p.prior_sd.is_some_and(|s| s.is_nan() || s <= 0.0)
            {
                return Err(err(
                    "prior_sd",
                    0,
                    format!("parameters[{i}].prior_sd"),
                    "give prior_mean and prior_sd > 0 together".into(),
                ));
            }
            p.initial = Some(x0);
            initial.push(x0);
        }
        if file.parameters.is_empty() {
            return Err(err(
                "parameters",
                0,
                "parameters".into(),
                "no free parameter".into(),
            ));
        }
        for k in &file.profile {
            if !file.parameters.iter().any(|p| &p.key == k) {
                return Err(err(
                    "profile",
                    0,
                    "profile".into(),
                    format!("`{k}` is not a free parameter"),
                ));
            }
        }
        let mut channels = Vec::new();
        for (name, c) in &file.channels {
            let Some((ch, k)) = channel_of(name) else {
                return Err(err(
                    name,
                    0,
                    format!("channels.{name}"),
                    "unknown channel (u_m_s, x_m, y_m, psi_deg, psi_rad, r_rad_s, servo_deg)"
                        .into(),
                ));
            };
            if c.sigma.is_nan() || c.sigma <= 0.0 {
                return Err(err(
                    name,
                    0,
                    format!("channels.{name}.sigma"),
                    "must be > 0".into(),
                ));
            }
            channels.push((ch, c.sigma * k));
        }
        if channels.is_empty() {
            return Err(err(
                "channels",
                0,
                "channels".into(),
                "no channel to fit".into(),
            ));
        }
        let mut runs = Vec::new();
        let mut dropped = 0;
        for (i, d) in file.data.iter().enumerate() {
            let local = dir.join(d);
            let p = if local.is_file() {
                local
            } else {
                data_dir().join(d)
            };
            if !p.is_file() {
                return Err(err(
                    "data",
                    0,
                    format!("data[{i}]"),
                    format!("no file `{d}` beside the study or in the data folder"),
                ));
            }
            let ds = data::load(&p, file.drop_invalid || drop_invalid)?;
            dropped += ds.dropped;
            runs.extend(ds.runs);
        }
        if !file.runs.is_empty() {
            for r in &file.runs {
                if !runs.iter().any(|x| &x.id == r) {
                    return Err(err(
                        "runs",
                        0,
                        "runs".into(),
                        format!("no run `{r}` in the data"),
                    ));
                }
            }
            runs.retain(|r| file.runs.contains(&r.id));
        }
        // Each run's inputs must make a valid vehicle and a run within the limits; a problem
        // is the data file's, and is reported as such.
        for r in &runs {
            let data_err = |m: String| {
                SpecError::Load(LoadError::Data {
                    path: r.source.clone(),
                    message: format!("run `{}`: {m}", crate::error::shown(&r.id)),
                })
            };
            let sets = model::run_sets(baseline.kind(), r).map_err(&data_err)?;
            let cfg = baseline
                .spec
                .parse_sets(&sets)
                .and_then(|d| baseline.spec.build(&d))
                .map_err(|e| match e {
                    LoadError::Invalid { source, .. } => {
                        data_err(format!("its inputs make the vehicle invalid: {source}"))
                    }
                    other => data_err(other.to_string()),
                })?;
            let last = r.t_s.last().copied().unwrap_or(0.0);
            cfg.sim
                .check_run("t_s (last row)", last + cfg.sim.dt_vehicle_s)
                .map_err(|e| data_err(e.to_string()))?;
        }
        let samples: usize = runs
            .iter()
            .map(|r| {
                channels
                    .iter()
                    .filter(|(c, _)| r.measured.contains_key(c))
                    .count()
                    * r.t_s.len()
            })
            .sum();
        if samples <= file.parameters.len() {
            return Err(err(
                "parameters",
                0,
                "parameters".into(),
                format!(
                    "{samples} samples for {} free parameters: need more samples than parameters",
                    file.parameters.len()
                ),
            ));
        }
        if file.out.is_none() {
            file.out = Some(format!("reports/{}", file.name));
        }
        Ok(Self {
            file,
            path: path.to_path_buf(),
            baseline,
            runs,
            dropped,
            channels,
            initial,
        })
    }

    /// Surge mass of the baseline vehicle, m + m_a = M₁₁ (kg): dry mass plus Lamb's added mass.
    #[must_use]
    pub fn baseline_surge_mass_kg(&self) -> f64 {
        use crate::model::vehicle::Vehicle;
        match &self.baseline.model {
            crate::config::Model::Tendon(v) => v.hull().M[(0, 0)],
            crate::config::Model::Propeller(v) => v.hull().M[(0, 0)],
        }
    }

    /// Number of free parameters.
    #[must_use]
    pub fn n_params(&self) -> usize {
        self.file.parameters.len()
    }

    fn sets(&self, theta: &[f64]) -> Vec<String> {
        self.file
            .parameters
            .iter()
            .zip(theta)
            .map(|(p, x)| format!("{}={}", p.key, format_f64(*x)))
            .collect()
    }

    /// The vehicle with parameters `theta`.
    ///
    /// # Errors
    /// An invalid parameter set.
    pub fn vehicle(&self, theta: &[f64]) -> Result<VehicleConfig, String> {
        let spec = &self.baseline.spec;
        spec.parse_sets(&self.sets(theta))
            .and_then(|d| spec.build(&d))
            .map_err(|e| e.to_string())
    }

    /// Model channels of every run at `theta`.
    ///
    /// # Errors
    /// An invalid parameter set or a diverging run.
    pub fn simulate(&self, theta: &[f64]) -> Result<Vec<BTreeMap<Channel, Vec<f64>>>, String> {
        let mut out = Vec::with_capacity(self.runs.len());
        for r in &self.runs {
            let mut sets = self.sets(theta);
            sets.extend(model::run_sets(self.baseline.kind(), r)?);
            let spec = &self.baseline.spec;
            let cfg = spec
                .parse_sets(&sets)
                .and_then(|d| spec.build(&d))
                .map_err(|e| e.to_string())?;
            out.push(model::simulate_run(&cfg, r)?);
        }
        Ok(out)
    }

    /// Weighted residuals (data then priors) at `theta`.
    ///
    /// # Errors
    /// As [`Identification::simulate`].
    pub fn residuals(&self, theta: &[f64]) -> Result<Vec<f64>, String> {
        let sim = self.simulate(theta)?;
        let mut r = Vec::new();
        for (run, m) in self.runs.iter().zip(&sim) {
            for &(c, sd) in &self.channels {
                let (Some(meas), Some(model)) = (run.measured.get(&c), m.get(&c)) else {
                    continue;
                };
                r.extend(
                    meas.iter()
                        .zip(model)
                        .map(|(y, f)| model::residual(c, *f, *y) / sd),
                );
            }
        }
        for (p, x) in self.file.parameters.iter().zip(theta) {
            if let (Some(mu), Some(sd)) = (p.prior_mean, p.prior_sd) {
                r.push((x - mu) / sd);
            }
        }
        if r.iter().any(|x| !x.is_finite()) {
            return Err("non-finite residual".into());
        }
        Ok(r)
    }
}

fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|x| x * x).sum::<f64>()
}

/// Weighted residuals as a function of the parameters.
pub type ResidualFn<'a> = dyn Fn(&[f64]) -> Result<Vec<f64>, String> + Sync + 'a;

/// A profile-likelihood curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Parameter key.
    pub key: String,
    /// Values the parameter was fixed at.
    pub grid: Vec<f64>,
    /// 2 Δcost / s² with the other parameters re-fitted.
    pub delta_chi2: Vec<f64>,
    /// Lower end of the 95 % profile interval (NaN when the grid does not reach it).
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

/// Result of one Levenberg–Marquardt run.
#[derive(Debug, Clone, PartialEq)]
pub struct LmResult {
    /// Parameters.
    pub theta: Vec<f64>,
    /// ½ Σ r².
    pub cost: f64,
    /// Iterations.
    pub iterations: usize,
    /// Residual evaluations.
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

/// Student-t 97.5 % quantile (Hill 1970 approximation via the normal; exact enough for ν ≥ 3).
#[must_use]
pub fn t975(nu: f64) -> f64 {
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
    /// Degrees of freedom.
    pub dof: usize,
    /// Covariance (physical units).
    pub covariance: DMatrix<f64>,
    /// Standard errors.
    pub std_err: Vec<f64>,
    /// 95 % half-widths.
    pub ci95: Vec<f64>,
    /// Correlations.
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

/// The cost of a start, as an evaluator problem on the unit box of the parameters: the
/// multi-start's evaluations, which an MPI job's worker ranks evaluate too.
pub struct StartCost<'a> {
    id: &'a Identification,
    lo: Vec<f64>,
    spans: Vec<f64>,
    names: Vec<String>,
}

impl<'a> StartCost<'a> {
    /// The start problem of `id`.
    #[must_use]
    pub fn new(id: &'a Identification) -> Self {
        let lo: Vec<f64> = id.file.parameters.iter().map(|q| q.lower).collect();
        let spans = id
            .file
            .parameters
            .iter()
            .zip(&lo)
            .map(|(q, l)| q.upper - l)
            .collect();
        Self {
            id,
            lo,
            spans,
            names: vec!["cost".into()],
        }
    }

    fn theta(&self, p: &crate::optim::Point) -> Vec<f64> {
        p.unit
            .iter()
            .zip(&self.lo)
            .zip(&self.spans)
            .map(|((u, l), s)| l + u * s)
            .collect()
    }
}

impl crate::eval::Problem for StartCost<'_> {
    fn metric_names(&self) -> &[String] {
        &self.names
    }
    fn key(&self, p: &crate::optim::Point) -> crate::eval::DesignKey {
        crate::eval::DesignKey(self.theta(p).iter().map(|x| x.to_bits()).collect())
    }
    fn evaluate(
        &self,
        p: &crate::optim::Point,
        _deadline: Option<crate::sim::Deadline>,
    ) -> Result<Vec<f64>, crate::eval::EvalFailure> {
        self.id
            .residuals(&self.theta(p))
            .map(|r| vec![cost(&r)])
            .map_err(crate::eval::EvalFailure::from)
    }
}

/// A finished fit.
#[derive(Debug, Clone)]
pub struct FitResult {
    /// The best fit.
    pub best: LmResult,
    /// Its uncertainty.
    pub uncertainty: Uncertainty,
    /// Warnings about identifiability.
    pub warnings: Vec<String>,
    /// Cost of each start (initial first), before refinement.
    pub start_costs: Vec<f64>,
    /// Profiles.
    pub profiles: Vec<Profile>,
    /// Total residual evaluations.
    pub evaluations: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// The linear first estimate of the surge coefficients (tendon forward runs only), or why
    /// there is none.
    pub first_estimate: Result<linear::SurgeEstimate, String>,
}

/// Runs the identification.
///
/// # Errors
/// Every start fails.
pub fn fit(id: &Identification) -> Result<FitResult, String> {
    fit_with(id, None)
}

/// As [`fit`], with the multi-start's evaluations on `farm` (an MPI job's worker ranks); the
/// Levenberg–Marquardt refinements, the covariance and the profiles run here.
///
/// # Errors
/// Every start fails.
pub fn fit_with(
    id: &Identification,
    farm: Option<&dyn crate::eval::Farm>,
) -> Result<FitResult, String> {
    let t0 = std::time::Instant::now();
    let p = id.n_params();
    let lo: Vec<f64> = id.file.parameters.iter().map(|q| q.lower).collect();
    let hi: Vec<f64> = id.file.parameters.iter().map(|q| q.upper).collect();
    let spans: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| b - a).collect();
    let mut rng = crate::optim::rng_from(id.file.seed, 0x4944);
    let lhs = crate::optim::doe::latin_hypercube_points(
        &crate::optim::Space::real(p),
        id.file.starts,
        false,
        &mut rng,
    );
    let mut starts = vec![id.initial.clone()];
    starts.extend(lhs.iter().map(|pt| {
        pt.unit
            .iter()
            .zip(&lo)
            .zip(&spans)
            .map(|((u, l), s)| l + u * s)
            .collect()
    }));
    let f = |th: &[f64]| id.residuals(th);
    // The starts go through the studies' evaluator (parallel, cached, deterministic).
    let problem = StartCost::new(id);
    let scoring = crate::eval::Scoring {
        objectives: vec![crate::eval::Objective {
            target: None,
            metric: "cost".into(),
            index: 0,
            sign: 1.0,
            weight: 1.0,
            scale: 1.0,
        }],
        constraints: Vec::new(),
        policy: crate::eval::FailurePolicies::default(),
        failure_penalty: 0.0,
        constraint_penalty: 0.0,
        multi_objective: false,
    };
    let mut ev = crate::eval::Evaluator::new(&problem, scoring, 0)
        .map_err(|e| e.to_string())?
        .with_farm(farm);
    let points: Vec<crate::optim::Point> = starts
        .iter()
        .map(|th| {
            crate::optim::Point::continuous(
                th.iter()
                    .zip(&lo)
                    .zip(&spans)
                    .map(|((x, l), s)| (x - l) / s)
                    .collect(),
            )
        })
        .collect();
    let start_costs: Vec<f64> = ev
        .evaluate(points, &|_| {})
        .map_err(|e| e.to_string())?
        .iter()
        .map(|o| o.penalised)
        .collect();
    let mut order: Vec<usize> = (0..starts.len()).collect();
    order.sort_by(|&a, &b| start_costs[a].total_cmp(&start_costs[b]).then(a.cmp(&b)));
    let fixed = vec![false; p];
    let fits: Vec<Result<LmResult, String>> = order
        .iter()
        .take(id.file.refine.max(1))
        .filter(|&&i| start_costs[i].is_finite())
        .map(|&i| levenberg_marquardt(&f, &starts[i], &lo, &hi, &fixed, id.file.max_iterations))
        .collect();
    let mut evaluations = starts.len();
    let mut best: Option<LmResult> = None;
    for r in fits.into_iter().flatten() {
        evaluations += r.evaluations;
        if best.as_ref().is_none_or(|b| r.cost < b.cost) {
            best = Some(r);
        }
    }
    let best = best.ok_or("every start failed to simulate")?;
    let unc = uncertainty(&best, &spans);
    let mut warnings = Vec::new();
    for (i, q) in id.file.parameters.iter().enumerate() {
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
        for j in 0..i {
            let c = unc.correlation[(i, j)];
            if c.abs() > 0.95 {
                warnings.push(format!(
                    "{} and {} are correlated ({c:.3}): the data constrain a combination, not each",
                    id.file.parameters[j].key, q.key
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
    let mut profiles = Vec::new();
    for key in &id.file.profile {
        let k = id
            .file
            .parameters
            .iter()
            .position(|q| &q.key == key)
            .unwrap_or(0);
        let half = (3.0 * unc.std_err[k]).max(1e-6 * spans[k]);
        let grid: Vec<f64> = (0..9)
            .map(|g| (best.theta[k] - half + 2.0 * half * g as f64 / 8.0).clamp(lo[k], hi[k]))
            .collect();
        let mut fx = vec![false; p];
        fx[k] = true;
        let d: Vec<f64> = grid
            .par_iter()
            .map(|&v| {
                let mut s = best.theta.clone();
                s[k] = v;
                levenberg_marquardt(&f, &s, &lo, &hi, &fx, id.file.max_iterations.min(10))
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
        let lo_ci = crossing(&mut (0..5).rev());
        let hi_ci = crossing(&mut (4..9));
        evaluations += 9 * 10;
        profiles.push(Profile {
            key: key.clone(),
            grid,
            delta_chi2: d,
            low: lo_ci,
            high: hi_ci,
        });
    }
    let first_estimate = match id.baseline.kind() {
        crate::config::VehicleKind::Tendon => {
            linear::surge_first_estimate(&id.runs, id.baseline_surge_mass_kg())
        }
        crate::config::VehicleKind::Propeller => {
            Err("the first estimate needs tail-frequency runs (tendon vehicle)".into())
        }
    };
    Ok(FitResult {
        first_estimate,
        best,
        uncertainty: unc,
        warnings,
        start_costs,
        profiles,
        evaluations,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
