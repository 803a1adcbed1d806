//! The identification study file and its loading: the free parameters with their bounds and
//! priors ([`ParameterSpec`]), the channels with their noise ([`ChannelSpec`]), the file as
//! written ([`IdentifyFile`]), and the validated problem ([`Identification`]) that builds the
//! vehicle at a parameter vector, simulates every run and weighs the residuals.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::data::{self, Channel, Run};
use super::goodness::ResidualBlock;
use super::model;
use crate::config::{Assignment, VehicleConfig};
use crate::error::LoadError;
use crate::error::SpecError;

/// One free parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Dotted key path of the value in the vehicle file (e.g. `hull.cross_flow_drag_coefficient`).
    pub key: String,
    /// Smallest value the fit may give the parameter, in the vehicle file's units for the key.
    pub lower: f64,
    /// Largest value the fit may give the parameter, in the vehicle file's units for the key.
    pub upper: f64,
    /// Initial value (default: the vehicle file's value).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<f64>,
    /// Mean of a Gaussian prior on the parameter, in its units; give it with `prior_sd` or not at
    /// all.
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
    /// Name of the identification; the default output folder is `reports/<name>`.
    pub name: String,
    /// Must be `identify`.
    pub kind: String,
    /// Free-text description, for readers only; empty when absent.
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
    /// The parameters to identify, each a vehicle-file key with bounds and an optional prior.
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
    /// Key paths of the free parameters whose profile-likelihood curve is computed (default none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub profile: Vec<String>,
    /// Seed of the Latin-hypercube starts (default 1); the same seed gives the same fit.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Output folder (default `reports/<name>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub out: Option<String>,
    /// The run-level resampling interval (`[resampling]`; default a leave-one-out jackknife).
    #[serde(default)]
    pub resampling: super::resample::ResamplingSpec,
    /// When the step check finds the estimate would move by more than
    /// [`super::steps::SHIFT_LIMIT_SE`] standard errors at half the simulation steps, refit at
    /// the halved steps (up to [`super::steps::MAX_REFINEMENTS`] times) instead of only warning.
    #[serde(default)]
    pub refine_steps: bool,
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
    /// The vehicle with the study's overrides applied, before any parameter is fitted.
    pub baseline: VehicleConfig,
    /// The runs the fit uses, after the `runs` filter, in SI.
    pub runs: Vec<Run>,
    /// Rows dropped on load.
    pub dropped: usize,
    /// Channels used with σ in SI.
    pub channels: Vec<(Channel, f64)>,
    /// Start value of each free parameter: its `initial`, else the vehicle file's value.
    pub initial: Vec<f64>,
    /// Simulation steps (fast, vehicle; s) that replace the vehicle file's, as the step check
    /// and its refinement set them ([`Identification::at_steps`]); `None` keeps the file's.
    pub steps: Option<(f64, f64)>,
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

/// The number at dotted key path `key` of a vehicle file's tree (an integer read as a float),
/// or `None` when the key is missing or not a number.
#[must_use]
pub fn numeric_value(tree: &toml::Table, key: &str) -> Option<f64> {
    key.split('.')
        .try_fold(None::<&toml::Value>, |acc, part| {
            let t = match acc {
                None => Some(tree),
                Some(v) => v.as_table(),
            }?;
            t.get(part).map(Some)
        })
        .flatten()
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|x| x as f64)))
}

/// A study file's TOML error (syntax, an unknown key, a wrong type) as one line naming the
/// file and the line of the offending key.
pub(crate) fn syntax_error(path: &Path, text: &str, e: &toml::de::Error) -> SpecError {
    SpecError::Syntax {
        path: path.to_path_buf(),
        line: e.span().map_or(0, |s| {
            text[..s.start.min(text.len())].matches('\n').count() + 1
        }),
        message: e.message().replace('\n', " ").trim().to_string(),
    }
}

pub(crate) fn line_of(text: &str, key: &str, nth: usize) -> usize {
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
        let mut file: IdentifyFile =
            toml::from_str(text).map_err(|e| syntax_error(path, text, &e))?;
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
        if let Err((key, message)) = file.resampling.check() {
            return Err(err(key, 0, format!("resampling.{key}"), message));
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
        let vehicle_arg = crate::config::vehicle_named_in(&dir, &file.vehicle);
        let baseline = VehicleConfig::load(&vehicle_arg, &file.set)?;
        let tree: toml::Table = baseline.tree().clone();
        let mut initial = Vec::new();
        for (i, p) in file.parameters.iter_mut().enumerate() {
            let Some(value) = numeric_value(&tree, &p.key) else {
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
            let p = crate::defaults::locate(Some(&dir), d);
            if !crate::defaults::present(&p) && crate::defaults::embedded(&p).is_none() {
                return Err(err(
                    "data",
                    0,
                    format!("data[{i}]"),
                    format!(
                        "no file `{d}` beside the study, in ./data or among the embedded defaults"
                    ),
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
            let design = model::run_design(&baseline.spec, r).map_err(&data_err)?;
            let cfg = baseline.spec.build(&design).map_err(|e| match e {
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
            steps: None,
        })
    }

    /// The simulation steps (fast, vehicle; s) the fit simulates with.
    #[must_use]
    pub fn sim_steps(&self) -> (f64, f64) {
        self.steps
            .unwrap_or((self.baseline.sim.dt_fast_s, self.baseline.sim.dt_vehicle_s))
    }

    /// The same problem simulated at steps `dt_fast_s` and `dt_vehicle_s` (s).
    ///
    /// # Errors
    /// Steps the vehicle or a run's length does not allow.
    pub fn at_steps(&self, dt_fast_s: f64, dt_vehicle_s: f64) -> Result<Self, String> {
        let mut out = self.clone();
        out.steps = Some((dt_fast_s, dt_vehicle_s));
        let cfg = out.vehicle(&out.initial)?;
        cfg.sim.substeps().map_err(|e| e.to_string())?;
        for r in &out.runs {
            let last = r.t_s.last().copied().unwrap_or(0.0);
            cfg.sim
                .check_run("t_s (last row)", last + cfg.sim.dt_vehicle_s)
                .map_err(|e| format!("run `{}`: {e}", crate::error::shown(&r.id)))?;
        }
        Ok(out)
    }

    /// The same problem at both simulation steps halved.
    ///
    /// # Errors
    /// As [`Identification::at_steps`].
    pub fn halved_steps(&self) -> Result<Self, String> {
        let (f, v) = self.sim_steps();
        self.at_steps(0.5 * f, 0.5 * v)
    }

    /// Surge mass of the baseline vehicle, m + m_a = M₁₁ (kg): dry mass plus Lamb's added mass.
    #[must_use]
    pub fn baseline_surge_mass_kg(&self) -> f64 {
        use crate::model::vehicle::Vehicle;
        match &self.baseline.model {
            crate::config::Model::Tendon(v) => v.hull().M[(0, 0)],
            crate::config::Model::Propeller(v) => v.hull().M[(0, 0)],
            crate::config::Model::Auv(v) => v.hull().M[(0, 0)],
        }
    }

    /// Number of free parameters.
    #[must_use]
    pub fn n_params(&self) -> usize {
        self.file.parameters.len()
    }

    /// The typed design that puts `theta` into the vehicle (keys checked at load).
    ///
    /// # Errors
    /// A value its key cannot take.
    pub(super) fn design(&self, theta: &[f64]) -> Result<Vec<Assignment>, String> {
        let spec = &self.baseline.spec;
        let mut design = self
            .file
            .parameters
            .iter()
            .zip(theta)
            .map(|(p, x)| Assignment::number(&spec.key_path(&p.key)?, *x))
            .collect::<Result<Vec<_>, String>>()?;
        if let Some((f, v)) = self.steps {
            design.push(Assignment::number(&spec.key_path("sim.dt_fast_s")?, f)?);
            design.push(Assignment::number(&spec.key_path("sim.dt_vehicle_s")?, v)?);
        }
        Ok(design)
    }

    /// The vehicle with parameters `theta`.
    ///
    /// # Errors
    /// An invalid parameter set.
    pub fn vehicle(&self, theta: &[f64]) -> Result<VehicleConfig, String> {
        self.baseline
            .spec
            .build(&self.design(theta)?)
            .map_err(|e| e.to_string())
    }

    /// Model channels of every run at `theta`.
    ///
    /// # Errors
    /// An invalid parameter set or a diverging run.
    pub fn simulate(&self, theta: &[f64]) -> Result<Vec<BTreeMap<Channel, Vec<f64>>>, String> {
        let spec = &self.baseline.spec;
        let mut out = Vec::with_capacity(self.runs.len());
        for r in &self.runs {
            let mut design = self.design(theta)?;
            design.extend(model::run_design(spec, r)?);
            let cfg = spec.build(&design).map_err(|e| e.to_string())?;
            out.push(model::simulate_run(&cfg, r)?);
        }
        Ok(out)
    }

    /// The weighted data residuals (model − measured) / σ at `theta`, one block per run and
    /// fitted channel, in data order.
    ///
    /// # Errors
    /// As [`Identification::simulate`].
    pub fn residual_blocks(&self, theta: &[f64]) -> Result<Vec<ResidualBlock>, String> {
        let sim = self.simulate(theta)?;
        let mut out = Vec::new();
        for (run, m) in self.runs.iter().zip(&sim) {
            for &(c, sd) in &self.channels {
                let (Some(meas), Some(model)) = (run.measured.get(&c), m.get(&c)) else {
                    continue;
                };
                out.push(ResidualBlock {
                    run: run.id.clone(),
                    channel: c,
                    r: meas
                        .iter()
                        .zip(model)
                        .map(|(y, f)| model::residual(c, *f, *y) / sd)
                        .collect(),
                });
            }
        }
        Ok(out)
    }

    /// Weighted residuals (data then priors) at `theta`.
    ///
    /// # Errors
    /// As [`Identification::simulate`].
    pub fn residuals(&self, theta: &[f64]) -> Result<Vec<f64>, String> {
        let mut r: Vec<f64> = self
            .residual_blocks(theta)?
            .into_iter()
            .flat_map(|b| b.r)
            .collect();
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
