//! Study files: what to vary, what to measure, what to optimise, and with which method.
//!
//! A study file is TOML with unknown keys rejected. Everything is checked before anything is
//! run or written: the vehicle loads, every variable's key exists in the vehicle file, bounds
//! are ordered, every metric exists, the catalogue is complete, and the optimiser settings
//! are valid for the design space. Errors name the file, the line and the key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::catalogue::Catalogue;
pub use super::design::{DesignSpace, DesignValue, Variable};
use super::method::Method;
pub use crate::config::format_f64;
use crate::config::{data_dir, VehicleConfig, VehicleSpec};
use crate::error::LoadError;
pub use crate::error::SpecError;
pub use crate::eval::{Bound, Constraint, FailurePolicy, Objective, OnFailure};
use crate::maneuver::Maneuver;

/// How a variable maps its unit-interval gene to a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// value = lower + u (upper − lower).
    #[default]
    Linear,
    /// value = lower (upper / lower)^u; both bounds positive.
    Log,
}

/// Variable type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum VarType {
    /// A real number between bounds.
    #[default]
    Real,
    /// An integer between bounds (ordinal).
    Integer,
    /// One of listed values.
    Categorical,
    /// A row of a catalogue table, optionally times each of its gear ratios.
    Catalogue,
}

/// One `[[variables]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableSpec {
    /// Variable type.
    #[serde(rename = "type", default)]
    pub kind: VarType,
    /// Vehicle-file key path it sets (`tendon.arm_radius_m`); not used by `catalogue`.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub key: String,
    /// In a study of several vehicles, the label of the one vehicle it applies to; without
    /// it, it applies to every vehicle that has the key (a hull key: all of them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<String>,
    /// Label in tables and plots (default: the key; required for `catalogue`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// Lower bound (real, integer; default: the lower end of the key's stated range).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<f64>,
    /// Upper bound (real, integer; default: the upper end of the key's stated range).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<f64>,
    /// Scale (real).
    #[serde(default)]
    pub scale: Scale,
    /// Starting value for local methods (default: the baseline's value when within bounds,
    /// else the middle of the range).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<f64>,
    /// Values of a categorical variable.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<toml::Value>,
    /// Catalogue file (relative to the study file, else to the data folder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<String>,
    /// Only these catalogue rows (by `name`; default all).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rows: Vec<String>,
    /// Only rows whose `kind` cell is one of these (default all).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kinds: Vec<String>,
    /// Expand each row over its `gear_ratios` cell, setting this vehicle key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_ratio_key: Option<String>,
    /// Vehicle key → catalogue column, for each value a row sets.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub set: BTreeMap<String, String>,
}

/// Direction of an objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    /// Smaller is better.
    Minimise,
    /// Larger is better.
    Maximise,
    /// As close as possible to `target`: minimise ((metric − target)/scale)².
    Target,
}

/// One `[[objectives]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// `maneuver.metric`, e.g. `turn.steady_turn_radius_m`.
    pub metric: String,
    /// Direction.
    pub goal: Goal,
    /// Target value, for `goal = "target"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Weight in the weighted sum of single-objective methods.
    #[serde(default = "one")]
    pub weight: f64,
    /// Typical magnitude: the objective is divided by it, so weights compare like with like.
    #[serde(default = "one")]
    pub scale: f64,
}

/// One `[[constraints]]` entry: `min ≤ metric ≤ max` (either or both).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// `maneuver.metric`.
    pub metric: String,
    /// Lower bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Upper bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Upper bound taken from this column of the catalogue variable's selected row (for
    /// example `max_current_a`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_column: Option<String>,
    /// Upper bound: the value of another metric (`metric ≤ max_metric`), for an ordering such
    /// as "the tendon vehicle turns tighter" in a joint study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_metric: Option<String>,
    /// Violation is measured in units of this (default 1).
    #[serde(default = "one")]
    pub scale: f64,
}

/// Study kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StudyKind {
    /// Find the best design.
    Optimise,
    /// Sample the design space and rank sensitivities.
    Doe,
}

fn one() -> f64 {
    1.0
}
fn default_seed() -> u64 {
    1
}
fn default_penalty() -> f64 {
    100.0
}

/// A study file as written (and, after [`Study::load`], as resolved with every default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Study name (output folder `reports/<name>/` by default).
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// `optimise` or `doe` (default: from the method).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<StudyKind>,
    /// `tendon`, `propeller` or a vehicle file relative to the study file.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub vehicle: String,
    /// Several vehicles evaluated together (instead of `vehicle`): each design is applied to
    /// every vehicle it concerns, and metrics are named `label.maneuver.metric`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub vehicles: Vec<MemberSpec>,
    /// Overrides applied to the baseline vehicle (`key.path=value`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
    /// Manoeuvres to run per design (default: those the metrics name).
    #[serde(default)]
    pub maneuvers: Vec<String>,
    /// Seed of every random choice.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Maximum number of evaluations (cache hits included).
    pub budget: usize,
    /// Output folder (default `reports/<name>`), relative to the working directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub out: Option<String>,
    /// Wall-clock limit of one evaluation (s); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<f64>,
    /// What a failed evaluation scores.
    #[serde(default)]
    pub on_failure: OnFailure,
    /// Cost of a failed evaluation under `on_failure = "penalty"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_penalty: Option<f64>,
    /// Single-objective methods that need one number (Nelder-Mead, particle swarm) minimise
    /// objective + constraint_penalty × violation; DE and NSGA-II use feasibility rules.
    #[serde(default = "default_penalty")]
    pub constraint_penalty: f64,
    /// Design variables.
    #[serde(default)]
    pub variables: Vec<VariableSpec>,
    /// Objectives.
    #[serde(default)]
    pub objectives: Vec<ObjectiveSpec>,
    /// Constraints.
    #[serde(default)]
    pub constraints: Vec<ConstraintSpec>,
    /// DOE: the metrics whose sensitivity is ranked (default: the objectives' metrics).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub responses: Vec<String>,
    /// `method = "..."` and its settings.
    pub optimiser: toml::Table,
}

/// One vehicle of a study of several (`[[vehicles]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemberSpec {
    /// Label: the prefix of its metrics (`tendon.turn.steady_turn_radius_m`).
    pub label: String,
    /// `tendon`, `propeller` or a vehicle file relative to the study file.
    pub file: String,
    /// Overrides of this vehicle only (after the study's `set`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
}

/// One vehicle of a study, loaded.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    /// Label (empty for the one vehicle of a single-vehicle study).
    pub label: String,
    /// The baseline vehicle (the study's `set` applied); its spec is what every design of
    /// this vehicle starts from.
    pub cfg: VehicleConfig,
}

/// A validated study, ready to run.
#[derive(Debug, Clone)]
pub struct Study {
    /// The file, resolved (every default filled in).
    pub file: StudyFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// Study kind.
    pub kind: StudyKind,
    /// Baseline vehicle (study overrides applied).
    pub baseline: VehicleConfig,
    /// Manoeuvres per design, in the Seed's order.
    pub maneuvers: Vec<Maneuver>,
    /// All metric keys the manoeuvres produce (`turn.steady_turn_radius_m`), in order.
    pub metric_names: Vec<String>,
    /// The variables and how points decode into designs.
    pub design_space: DesignSpace,
    /// Objectives.
    pub objectives: Vec<Objective>,
    /// Constraints.
    pub constraints: Vec<Constraint>,
    /// DOE responses (metric indices).
    pub responses: Vec<usize>,
    /// The method and its settings.
    pub method: Method,
    /// Catalogue files used (to copy beside the results).
    pub catalogues: Vec<PathBuf>,
    /// The vehicles (one for a single-vehicle study).
    pub members: Vec<Member>,
    /// Things worth a line that do not stop the study (bounds beyond a stated range, baseline
    /// values outside theirs).
    pub warnings: Vec<String>,
}

/// Best-effort line of `key` inside the `nth` `[[array]]` table or `[table]` (1-based).
fn line_of(text: &str, section: Option<(&str, usize)>, key: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    let mut start = 0;
    let mut end = lines.len();
    if let Some((name, nth)) = section {
        let header_aot = format!("[[{name}]]");
        let header_t = format!("[{name}]");
        let heads: Vec<usize> = lines
            .iter()
            .enumerate()
            .filter(|(_, l)| {
                let t = l.trim();
                t.starts_with(&header_aot) || t.starts_with(&header_t)
            })
            .map(|(i, _)| i)
            .collect();
        if let Some(&h) = heads.get(nth) {
            start = h;
            end = lines[h + 1..]
                .iter()
                .position(|l| l.trim_start().starts_with('['))
                .map_or(lines.len(), |p| h + 1 + p);
        }
    }
    let found = lines[start..end].iter().position(|l| {
        let t = l.trim_start();
        t.strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with('='))
            || t.strip_prefix(&format!("\"{key}\""))
                .is_some_and(|r| r.trim_start().starts_with('='))
    });
    found.map_or(start + 1, |p| start + p + 1)
}

impl Study {
    /// Reads and validates a study file.
    ///
    /// # Errors
    /// [`SpecError`] naming the file, line and key.
    pub fn load(path: &Path) -> Result<Self, SpecError> {
        Self::load_with_budget(path, None)
    }

    /// As [`Study::load`], with the budget overridden (reduced-budget checks).
    ///
    /// # Errors
    /// As [`Study::load`].
    pub fn load_with_budget(path: &Path, budget: Option<usize>) -> Result<Self, SpecError> {
        let text = crate::error::read_text(path)?;
        Self::from_text(path, &text, budget)
    }

    /// As [`Study::load`], from text already read.
    ///
    /// # Errors
    /// As [`Study::load`].
    #[allow(clippy::too_many_lines)]
    pub fn from_text(path: &Path, text: &str, budget: Option<usize>) -> Result<Self, SpecError> {
        let text = crate::error::without_bom(text);
        let mut file: StudyFile = toml::from_str(text).map_err(|e| SpecError::Syntax {
            path: path.to_path_buf(),
            line: e.span().map_or(0, |s| {
                text[..s.start.min(text.len())].matches('\n').count() + 1
            }),
            message: e.message().replace('\n', " ").trim().to_string(),
        })?;
        if let Some(b) = budget {
            file.budget = b;
        }
        let key_err =
            |section: Option<(&str, usize)>, key: &str, label: String, message: String| {
                SpecError::Key {
                    path: path.to_path_buf(),
                    line: line_of(text, section, key),
                    key: label,
                    message,
                }
            };
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();

        if file.name.trim().is_empty()
            || !file
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(key_err(
                None,
                "name",
                "name".into(),
                format!(
                    "`{}`: use letters, digits, `_` and `-` (it names the output folder)",
                    file.name
                ),
            ));
        }
        if file.budget == 0 {
            return Err(key_err(
                None,
                "budget",
                "budget".into(),
                "must be ≥ 1".into(),
            ));
        }
        if let Some(t) = file.time_limit_s {
            if !(t > 0.0 && t <= crate::error::limits::MAX_DURATION_S) {
                return Err(key_err(
                    None,
                    "time_limit_s",
                    "time_limit_s".into(),
                    format!(
                        "{t}: must lie in (0, {}] s",
                        crate::error::limits::MAX_DURATION_S
                    ),
                ));
            }
        }
        if !(file.constraint_penalty.is_finite() && file.constraint_penalty >= 0.0) {
            return Err(key_err(
                None,
                "constraint_penalty",
                "constraint_penalty".into(),
                format!("{}: must be finite and ≥ 0", file.constraint_penalty),
            ));
        }
        match (
            file.on_failure.policies().any(FailurePolicy::Penalty),
            file.failure_penalty,
        ) {
            (true, None) => {
                return Err(key_err(
                    None,
                    "on_failure",
                    "failure_penalty".into(),
                    "a \"penalty\" policy in on_failure needs failure_penalty = <cost>".into(),
                ))
            }
            (_, Some(p)) if !p.is_finite() => {
                return Err(key_err(
                    None,
                    "failure_penalty",
                    "failure_penalty".into(),
                    format!("{p}: must be finite"),
                ))
            }
            _ => {}
        }

        // Method.
        let method = Method::from_table(&file.optimiser).map_err(|e| {
            let (key, message) = match e {
                crate::optim::OptimError::BadSetting { key, reason } => (key, reason),
                other => ("method".to_string(), other.to_string()),
            };
            key_err(
                Some(("optimiser", 0)),
                &key,
                format!("optimiser.{key}"),
                message,
            )
        })?;
        let implied = method.kind();
        let kind = file.kind.unwrap_or(implied);
        if kind != implied {
            return Err(key_err(
                None,
                "kind",
                "kind".into(),
                format!(
                    "method `{}` is a {implied:?} method, not {kind:?}",
                    method.name()
                ),
            ));
        }
        file.kind = Some(kind);

        // Vehicles: a shipped name, or relative to the study file; one, or several labelled.
        let resolve = |v: &str| match v {
            "tendon" | "propeller" => v.to_string(),
            p if Path::new(p).is_absolute() => p.to_string(),
            p => dir.join(p).to_string_lossy().into_owned(),
        };
        let specs: Vec<MemberSpec> = match (file.vehicle.is_empty(), file.vehicles.is_empty()) {
            (false, true) => vec![MemberSpec {
                label: String::new(),
                file: file.vehicle.clone(),
                set: Vec::new(),
            }],
            (true, false) => file.vehicles.clone(),
            (false, false) => {
                return Err(key_err(
                    None,
                    "vehicles",
                    "vehicles".into(),
                    "give `vehicle` or [[vehicles]], not both".into(),
                ))
            }
            (true, true) => {
                return Err(key_err(
                    None,
                    "vehicle",
                    "vehicle".into(),
                    "missing: `vehicle = \"tendon\"` (or a file), or [[vehicles]] entries".into(),
                ))
            }
        };
        let mut members: Vec<Member> = Vec::new();
        for (i, m) in specs.iter().enumerate() {
            if file.vehicles.is_empty() {
                // The single vehicle of a one-vehicle study needs no label.
            } else if m.label.is_empty()
                || !m
                    .label
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
                || members.iter().any(|x| x.label == m.label)
            {
                return Err(key_err(
                    Some(("vehicles", i)),
                    "label",
                    format!("vehicles[{i}].label"),
                    format!(
                        "`{}`: a unique label of letters, digits, `_` and `-` (it prefixes the vehicle's metrics)",
                        m.label
                    ),
                ));
            }
            // The study's `set`, then the vehicle's own: parsed against the vehicle's spec, so
            // an unknown key fails here, at its line of the study file.
            let spec = VehicleSpec::load(&resolve(&m.file))?;
            let mut design = Vec::new();
            for (j, s) in file.set.iter().chain(&m.set).enumerate() {
                let own = j >= file.set.len();
                design.push(spec.parse_set(s).map_err(|e| {
                    let (section, at) = if own {
                        (Some(("vehicles", i)), format!("vehicles[{i}].set"))
                    } else {
                        (None, "set".to_string())
                    };
                    let message = match &e {
                        LoadError::Override { message, .. } => {
                            format!("`{}`: {message}", crate::error::shown(s))
                        }
                        other => other.to_string(),
                    };
                    key_err(section, "set", at, message)
                })?);
            }
            members.push(Member {
                label: m.label.clone(),
                cfg: spec.build(&design)?,
            });
        }
        let mut warnings: Vec<String> = members
            .iter()
            .flat_map(|m| m.cfg.warnings.iter().cloned())
            .collect();
        let baseline = members[0].cfg.clone();
        let vpath = baseline.path.clone();
        // A calibration fits targets: its variables may search only inside their ranges.
        let calibration =
            !file.objectives.is_empty() && file.objectives.iter().all(|o| o.goal == Goal::Target);

        // Variables.
        let mut variables = Vec::new();
        let mut catalogues = Vec::new();
        let mut scopes = Vec::new();
        for (i, v) in file.variables.iter_mut().enumerate() {
            let sec = Some(("variables", i));
            let label = |k: &str| format!("variables[{i}].{k}");
            let scope = match &v.vehicle {
                None => None,
                Some(l) => Some(members.iter().position(|m| &m.label == l).ok_or_else(|| {
                    key_err(
                        sec,
                        "vehicle",
                        label("vehicle"),
                        format!(
                            "`{l}` is not the label of a vehicle of this study ({})",
                            members
                                .iter()
                                .map(|m| format!("`{}`", m.label))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })?),
            };
            scopes.push(scope);
            let applies = |k: usize| scope.is_none_or(|s| s == k);
            let has_value = |key: &str| {
                (0..members.len()).any(|k| {
                    applies(k)
                        && members[k]
                            .cfg
                            .spec
                            .value(key)
                            .is_some_and(|x| !x.is_table())
                })
            };
            // The range a real variable must respect: the key's stated range in every vehicle
            // it applies to (their intersection).
            let mut range: Option<(f64, f64, String)> = None;
            if v.kind != VarType::Catalogue {
                if v.key.is_empty() {
                    return Err(key_err(
                        sec,
                        "key",
                        label("key"),
                        "missing vehicle key path".into(),
                    ));
                }
                let holders: Vec<usize> = (0..members.len())
                    .filter(|&k| applies(k) && members[k].cfg.spec.value(&v.key).is_some())
                    .collect();
                let Some(&first) = holders.first() else {
                    return Err(key_err(
                        sec,
                        "key",
                        label("key"),
                        format!(
                            "`{}` is not a key of the vehicle file {}",
                            v.key,
                            scope.map_or(&vpath, |k| &members[k].cfg.path).display()
                        ),
                    ));
                };
                let current = members[first].cfg.spec.value(&v.key);
                if current.is_some_and(toml::Value::is_table) {
                    return Err(key_err(
                        sec,
                        "key",
                        label("key"),
                        format!("`{}` is a table, not a value", v.key),
                    ));
                }
                for &k in &holders {
                    if let Some(a) = members[k].cfg.annotation(&v.key) {
                        if let Some((lo, hi)) = a.range {
                            range = Some(match range {
                                None => (lo, hi, format!("{}:{}", a.file.display(), a.line)),
                                Some((l, h, w)) => (l.max(lo), h.min(hi), w),
                            });
                        }
                    }
                }
                if v.name.is_empty() {
                    v.name.clone_from(&v.key);
                }
            } else if v.name.is_empty() {
                return Err(key_err(
                    sec,
                    "type",
                    label("name"),
                    "a catalogue variable needs a name".into(),
                ));
            }
            if v.kind == VarType::Real {
                if let Some((lo, hi, _)) = &range {
                    v.lower = v.lower.or(Some(*lo));
                    v.upper = v.upper.or(Some(*hi));
                }
                if let (Some((rlo, rhi, at)), Some(lo), Some(hi)) = (&range, v.lower, v.upper) {
                    if lo < *rlo || hi > *rhi {
                        let what = format!(
                            "bounds [{lo}, {hi}] leave the stated range [{rlo}, {rhi}] of `{}` ({at})",
                            v.key
                        );
                        if calibration {
                            return Err(key_err(
                                sec,
                                "lower",
                                label("lower"),
                                format!("{what}: a calibration searches only inside the ranges; narrow the bounds (or omit them to use the range)"),
                            ));
                        }
                        warnings.push(format!(
                            "{}: variables[{i}]: {what}; designs outside it go beyond what the vehicle file vouches for",
                            path.display()
                        ));
                    }
                }
            }
            let bounds = |v: &VariableSpec| -> Result<(f64, f64), SpecError> {
                let (Some(lo), Some(hi)) = (v.lower, v.upper) else {
                    return Err(key_err(
                        sec,
                        "key",
                        label("lower"),
                        "lower and upper are required".into(),
                    ));
                };
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(key_err(
                        sec,
                        "lower",
                        label("lower"),
                        "bounds must be finite".into(),
                    ));
                }
                if lo >= hi {
                    return Err(key_err(
                        sec,
                        "lower",
                        label("lower"),
                        format!("lower {lo} must be below upper {hi}"),
                    ));
                }
                Ok((lo, hi))
            };
            let var = match v.kind {
                VarType::Real => {
                    let (lo, hi) = bounds(v)?;
                    if v.scale == Scale::Log && lo <= 0.0 {
                        return Err(key_err(
                            sec,
                            "lower",
                            label("lower"),
                            format!("{lo}: a log scale needs lower > 0"),
                        ));
                    }
                    if let Some(x) = v.initial {
                        if !(lo..=hi).contains(&x) {
                            return Err(key_err(
                                sec,
                                "initial",
                                label("initial"),
                                format!("{x} is outside [{lo}, {hi}]"),
                            ));
                        }
                    }
                    Variable::Real {
                        name: v.name.clone(),
                        key: v.key.clone(),
                        lower: lo,
                        upper: hi,
                        log: v.scale == Scale::Log,
                    }
                }
                VarType::Integer => {
                    let (lo, hi) = bounds(v)?;
                    if lo.abs() > 1e12 || hi.abs() > 1e12 {
                        return Err(key_err(
                            sec,
                            "lower",
                            label("lower"),
                            "integer bounds must lie within ±10¹²".into(),
                        ));
                    }
                    if lo.fract() != 0.0 || hi.fract() != 0.0 {
                        return Err(key_err(
                            sec,
                            "lower",
                            label("lower"),
                            "integer bounds must be whole numbers".into(),
                        ));
                    }
                    Variable::Integer {
                        name: v.name.clone(),
                        key: v.key.clone(),
                        lower: lo as i64,
                        upper: hi as i64,
                    }
                }
                VarType::Categorical => {
                    if v.values.len() < 2 {
                        return Err(key_err(
                            sec,
                            "values",
                            label("values"),
                            "needs at least two values".into(),
                        ));
                    }
                    Variable::Categorical {
                        name: v.name.clone(),
                        key: v.key.clone(),
                        values: v.values.clone(),
                    }
                }
                VarType::Catalogue => {
                    let Some(cat) = &v.catalogue else {
                        return Err(key_err(
                            sec,
                            "type",
                            label("catalogue"),
                            "missing catalogue file".into(),
                        ));
                    };
                    let local = dir.join(cat);
                    let cpath = if local.is_file() {
                        local
                    } else {
                        data_dir().join(cat)
                    };
                    let c = Catalogue::load(&cpath)?;
                    if v.set.is_empty() {
                        return Err(key_err(
                            sec,
                            "type",
                            label("set"),
                            "map vehicle keys to catalogue columns in [variables.set]".into(),
                        ));
                    }
                    for (vk, col) in &v.set {
                        if !has_value(vk) {
                            return Err(key_err(
                                sec,
                                vk,
                                format!("variables[{i}].set.{vk}"),
                                format!("`{vk}` is not a value of the vehicle file"),
                            ));
                        }
                        if !c.columns.contains(col) {
                            return Err(key_err(
                                sec,
                                vk,
                                format!("variables[{i}].set.{vk}"),
                                format!("catalogue {} has no column `{col}`", cpath.display()),
                            ));
                        }
                    }
                    if let Some(g) = &v.gear_ratio_key {
                        if !has_value(g) {
                            return Err(key_err(
                                sec,
                                "gear_ratio_key",
                                label("gear_ratio_key"),
                                format!("`{g}` is not a value of the vehicle file"),
                            ));
                        }
                    }
                    for r in &v.rows {
                        if !c.rows.iter().any(|row| &row.name == r) {
                            return Err(key_err(
                                sec,
                                "rows",
                                label("rows"),
                                format!("no row `{r}` in {}", cpath.display()),
                            ));
                        }
                    }
                    let mut labels = Vec::new();
                    let mut sets = Vec::new();
                    let mut columns = Vec::new();
                    for row in &c.rows {
                        if !v.rows.is_empty() && !v.rows.contains(&row.name) {
                            continue;
                        }
                        if !v.kinds.is_empty()
                            && !v
                                .kinds
                                .iter()
                                .any(|k| c.cell(row, "kind").is_ok_and(|x| x == k))
                        {
                            continue;
                        }
                        let mut base = Vec::new();
                        for (vk, col) in &v.set {
                            base.push((vk.clone(), c.number(row, col)?));
                        }
                        let mut nums = BTreeMap::new();
                        for col in &c.columns {
                            if let Ok(x) = c.number(row, col) {
                                nums.insert(col.clone(), x);
                            }
                        }
                        match &v.gear_ratio_key {
                            Some(g) => {
                                for ratio in c.numbers(row, "gear_ratios")? {
                                    let mut s = base.clone();
                                    s.push((g.clone(), ratio));
                                    labels.push(format!("{} × {ratio}", row.name));
                                    sets.push(s);
                                    columns.push(nums.clone());
                                }
                            }
                            None => {
                                labels.push(row.name.clone());
                                sets.push(base);
                                columns.push(nums);
                            }
                        }
                    }
                    if labels.is_empty() {
                        return Err(key_err(
                            sec,
                            "catalogue",
                            label("rows"),
                            "no catalogue row matches rows/kinds".into(),
                        ));
                    }
                    catalogues.push(cpath);
                    Variable::Catalogue {
                        name: v.name.clone(),
                        labels,
                        sets,
                        columns,
                    }
                }
            };
            variables.push(var);
        }
        if variables.is_empty() {
            return Err(key_err(
                None,
                "variables",
                "variables".into(),
                "a study needs at least one [[variables]] entry".into(),
            ));
        }
        for (i, a) in variables.iter().enumerate() {
            if variables[..i].iter().any(|b| b.name() == a.name()) {
                return Err(key_err(
                    Some(("variables", i)),
                    "key",
                    format!("variables[{i}]"),
                    format!("`{}` appears twice", a.name()),
                ));
            }
        }

        // Manoeuvres and metrics: `maneuver.metric`, or `label.maneuver.metric` in a study of
        // several vehicles.
        let several = members.len() > 1;
        let metric_maneuver = |m: &str| -> Option<Maneuver> {
            let m = if several {
                let (l, rest) = m.split_once('.')?;
                members.iter().any(|x| x.label == l).then_some(rest)?
            } else {
                m
            };
            let (man, name) = m.split_once('.')?;
            let man = Maneuver::ALL.into_iter().find(|x| x.name() == man)?;
            man.metric_names().contains(&name).then_some(man)
        };
        let prefixes: Vec<String> = if several {
            members.iter().map(|m| format!("{}.", m.label)).collect()
        } else {
            vec![String::new()]
        };
        let all_metrics: Vec<String> = prefixes
            .iter()
            .flat_map(|p| {
                Maneuver::ALL.iter().flat_map(move |m| {
                    m.metric_names()
                        .iter()
                        .map(move |n| format!("{p}{}.{n}", m.name()))
                })
            })
            .collect();
        let unknown_metric = |section: Option<(&str, usize)>, label: String, m: &str| {
            // The metrics of the named manoeuvre, else the manoeuvres (one line, not the list
            // of every metric).
            let man = m.split('.').next().unwrap_or("");
            let hint = match Maneuver::ALL.into_iter().find(|x| x.name() == man) {
                Some(x) => format!("the {man} metrics are {}", x.metric_names().join(", ")),
                None => format!(
                    "metrics are <manoeuvre>.<metric> with a manoeuvre of step, surge, turn, zigzag ({} in all)",
                    all_metrics.len()
                ),
            };
            key_err(
                section,
                "metric",
                label,
                format!("unknown metric `{}`; {hint}", crate::error::shown(m)),
            )
        };
        let mut used: Vec<Maneuver> = Vec::new();
        for (i, o) in file.objectives.iter().enumerate() {
            let m = metric_maneuver(&o.metric).ok_or_else(|| {
                unknown_metric(
                    Some(("objectives", i)),
                    format!("objectives[{i}].metric"),
                    &o.metric,
                )
            })?;
            used.push(m);
            if (o.goal == Goal::Target) != o.target.is_some_and(f64::is_finite) {
                return Err(key_err(
                    Some(("objectives", i)),
                    "goal",
                    format!("objectives[{i}].target"),
                    "goal = \"target\" needs target = <value>, and target needs goal = \"target\""
                        .into(),
                ));
            }
            if !(o.scale.is_finite() && o.scale > 0.0 && o.weight.is_finite() && o.weight >= 0.0) {
                return Err(key_err(
                    Some(("objectives", i)),
                    "scale",
                    format!("objectives[{i}]"),
                    "scale must be > 0 and weight ≥ 0".into(),
                ));
            }
        }
        for (i, c) in file.constraints.iter().enumerate() {
            let m = metric_maneuver(&c.metric).ok_or_else(|| {
                unknown_metric(
                    Some(("constraints", i)),
                    format!("constraints[{i}].metric"),
                    &c.metric,
                )
            })?;
            used.push(m);
            if c.min.is_none()
                && c.max.is_none()
                && c.max_column.is_none()
                && c.max_metric.is_none()
            {
                return Err(key_err(
                    Some(("constraints", i)),
                    "metric",
                    format!("constraints[{i}]"),
                    "needs min, max, max_column or max_metric".into(),
                ));
            }
            if let Some(other) = &c.max_metric {
                let m = metric_maneuver(other).ok_or_else(|| {
                    unknown_metric(
                        Some(("constraints", i)),
                        format!("constraints[{i}].max_metric"),
                        other,
                    )
                })?;
                used.push(m);
                if c.max.is_some() || c.max_column.is_some() {
                    return Err(key_err(
                        Some(("constraints", i)),
                        "max_metric",
                        format!("constraints[{i}]"),
                        "give one of max, max_column and max_metric".into(),
                    ));
                }
            }
            if c.min.is_some_and(|x| !x.is_finite()) || c.max.is_some_and(|x| !x.is_finite()) {
                return Err(key_err(
                    Some(("constraints", i)),
                    if c.min.is_some() { "min" } else { "max" },
                    format!("constraints[{i}]"),
                    "min and max must be finite numbers".into(),
                ));
            }
            if let (Some(lo), Some(hi)) = (c.min, c.max) {
                if lo > hi {
                    return Err(key_err(
                        Some(("constraints", i)),
                        "min",
                        format!("constraints[{i}].min"),
                        format!("min {lo} is above max {hi}"),
                    ));
                }
            }
            if c.scale.is_nan() || c.scale <= 0.0 {
                return Err(key_err(
                    Some(("constraints", i)),
                    "scale",
                    format!("constraints[{i}].scale"),
                    "must be > 0".into(),
                ));
            }
        }
        for (i, r) in file.responses.iter().enumerate() {
            let m = metric_maneuver(r)
                .ok_or_else(|| unknown_metric(None, format!("responses[{i}]"), r))?;
            used.push(m);
        }
        if kind == StudyKind::Optimise && file.objectives.is_empty() {
            return Err(key_err(
                None,
                "objectives",
                "objectives".into(),
                "an optimisation needs at least one [[objectives]] entry".into(),
            ));
        }
        let mut maneuvers: Vec<Maneuver> = Vec::new();
        for (i, m) in file.maneuvers.iter().enumerate() {
            let Some(x) = Maneuver::ALL.into_iter().find(|x| x.name() == m) else {
                return Err(key_err(
                    None,
                    "maneuvers",
                    format!("maneuvers[{i}]"),
                    format!("unknown manoeuvre `{m}`; one of step, surge, turn, zigzag"),
                ));
            };
            maneuvers.push(x);
        }
        if let Some(m) = used
            .iter()
            .find(|m| !file.maneuvers.is_empty() && !maneuvers.contains(m))
        {
            return Err(key_err(
                None,
                "maneuvers",
                "maneuvers".into(),
                format!(
                    "a metric needs manoeuvre `{}`, which is not listed",
                    m.name()
                ),
            ));
        }
        maneuvers.extend(used);
        let maneuvers: Vec<Maneuver> = Maneuver::ALL
            .into_iter()
            .filter(|m| maneuvers.contains(m))
            .collect();
        if maneuvers.is_empty() {
            return Err(key_err(
                None,
                "maneuvers",
                "maneuvers".into(),
                "no manoeuvre to run: list maneuvers or name metrics".into(),
            ));
        }
        file.maneuvers = maneuvers.iter().map(|m| m.name().to_string()).collect();
        let metric_names: Vec<String> = prefixes
            .iter()
            .flat_map(|p| {
                maneuvers.iter().flat_map(move |m| {
                    m.metric_names()
                        .iter()
                        .map(move |n| format!("{p}{}.{n}", m.name()))
                })
            })
            .collect();
        let index_of = |m: &str| metric_names.iter().position(|n| n == m).unwrap_or(0);

        let objectives = file
            .objectives
            .iter()
            .map(|o| Objective {
                target: if o.goal == Goal::Target {
                    o.target
                } else {
                    None
                },
                metric: o.metric.clone(),
                index: index_of(&o.metric),
                sign: if o.goal == Goal::Minimise { 1.0 } else { -1.0 },
                weight: o.weight,
                scale: o.scale,
            })
            .collect();
        let catalogue_genes: Vec<(usize, &Variable)> = variables
            .iter()
            .filter(|v| !v.is_continuous())
            .enumerate()
            .filter(|(_, v)| matches!(v, Variable::Catalogue { .. }))
            .collect();
        let mut constraints = Vec::new();
        for (i, c) in file.constraints.iter().enumerate() {
            let max = match (&c.max_column, c.max) {
                (None, None) if c.max_metric.is_some() => {
                    c.max_metric.as_deref().map(|o| Bound::Metric(index_of(o)))
                }
                (Some(_), Some(_)) => {
                    return Err(key_err(
                        Some(("constraints", i)),
                        "max_column",
                        format!("constraints[{i}]"),
                        "give max or max_column, not both".into(),
                    ))
                }
                (Some(col), None) => {
                    let [(
                        gene,
                        Variable::Catalogue {
                            columns, labels, ..
                        },
                    )] = catalogue_genes.as_slice()
                    else {
                        return Err(key_err(
                            Some(("constraints", i)),
                            "max_column",
                            format!("constraints[{i}].max_column"),
                            "needs exactly one catalogue variable".into(),
                        ));
                    };
                    let values = columns
                        .iter()
                        .zip(labels)
                        .map(|(cols, l)| {
                            cols.get(col).copied().ok_or_else(|| {
                                key_err(
                                    Some(("constraints", i)),
                                    "max_column",
                                    format!("constraints[{i}].max_column"),
                                    format!("catalogue level `{l}` has no numeric `{col}`"),
                                )
                            })
                        })
                        .collect::<Result<Vec<f64>, _>>()?;
                    Some(Bound::PerLevel {
                        gene: *gene,
                        values,
                    })
                }
                (None, Some(x)) => Some(Bound::Fixed(x)),
                (None, None) => None,
            };
            constraints.push(Constraint {
                metric: c.metric.clone(),
                index: index_of(&c.metric),
                min: c.min,
                max,
                scale: c.scale,
            });
        }
        if file.responses.is_empty() && kind == StudyKind::Doe {
            file.responses = file.objectives.iter().map(|o| o.metric.clone()).collect();
        }
        if kind == StudyKind::Doe && file.responses.is_empty() {
            return Err(key_err(
                None,
                "responses",
                "responses".into(),
                "a DOE needs responses = [\"maneuver.metric\", ...] or objectives".into(),
            ));
        }
        let responses = file.responses.iter().map(|r| index_of(r)).collect();
        if file.out.is_none() {
            file.out = Some(format!("reports/{}", file.name));
        }
        let specs: Vec<&VehicleSpec> = members.iter().map(|m| &m.cfg.spec).collect();
        let design_space =
            DesignSpace::new(variables, scopes, &specs).map_err(|(i, message)| {
                key_err(
                    Some(("variables", i)),
                    "values",
                    format!("variables[{i}].values"),
                    message,
                )
            })?;
        let study = Self {
            file,
            path: path.to_path_buf(),
            kind,
            baseline,
            maneuvers,
            metric_names,
            design_space,
            objectives,
            constraints,
            responses,
            method,
            catalogues,
            members,
            warnings,
        };
        // Build the optimiser once so that bad settings fail here, before anything is written.
        super::build_optimiser(&study).map_err(|e| {
            use crate::optim::OptimError;
            let (key, message) = match &e {
                OptimError::Setting { key, value, reason } if value.is_empty() => {
                    ((*key).to_string(), reason.clone())
                }
                OptimError::Setting { key, value, reason } => {
                    ((*key).to_string(), format!("{value}: {reason}"))
                }
                OptimError::BadSetting { key, reason } => (key.clone(), reason.clone()),
                _ => ("method".to_string(), e.to_string()),
            };
            let section = if key == "budget" {
                None
            } else {
                Some(("optimiser", 0))
            };
            key_err(
                section,
                &key,
                if key == "budget" {
                    key.clone()
                } else {
                    format!("optimiser.{key}")
                },
                message,
            )
        })?;
        Ok(study)
    }

    /// The space the optimiser sees (see [`DesignSpace::space`]).
    #[must_use]
    pub fn space(&self) -> crate::optim::Space {
        self.design_space.space()
    }

    /// The baseline design as a point (the starting point of local methods): each variable
    /// at its `initial`, else at the baseline vehicle's value.
    #[must_use]
    pub fn initial_point(&self) -> crate::optim::Point {
        let initial: Vec<Option<f64>> = self.file.variables.iter().map(|v| v.initial).collect();
        let specs: Vec<&VehicleSpec> = self.members.iter().map(|m| &m.cfg.spec).collect();
        self.design_space.initial(&initial, &specs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_of_finds_keys_in_array_tables() {
        let t = "name = \"x\"\n[[variables]]\nkey = \"a\"\nlower = 1\n[[variables]]\nkey = \"b\"\nlower = 2\n";
        assert_eq!(line_of(t, None, "name"), 1);
        assert_eq!(line_of(t, Some(("variables", 1)), "lower"), 7);
        assert_eq!(line_of(t, Some(("variables", 0)), "key"), 3);
    }

    #[test]
    fn f64_overrides_round_trip() {
        for v in [0.1, 1e-5, 11.0, 123_456.789, 2.0f64.sqrt()] {
            let s = format_f64(v);
            let back: toml::Table = toml::from_str(&format!("v = {s}")).unwrap();
            assert_eq!(back["v"].as_float().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }
}
