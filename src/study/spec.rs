//! Study files: what to vary, what to measure, what to optimise, and with which method.
//!
//! A study file is TOML with unknown keys rejected. Everything is checked before anything is
//! run or written: the vehicle loads, every variable's key exists in the vehicle file, bounds
//! are ordered, every metric exists, the catalogue is complete, and the optimiser settings
//! are valid for the design space. Errors name the file, the line and the key.
//!
//! This file holds the format and the [`Study`] it loads into; the checks, one step a file,
//! are in the `load` module beside it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use super::design::{DesignSpace, DesignValue, Variable};
use super::load::{Compiled, Ctx};
use super::method::Method;
pub use crate::config::format_f64;
use crate::config::{VehicleConfig, VehicleSpec};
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
    /// Smaller is better (`minimize` is read as well).
    #[serde(alias = "minimize")]
    Minimise,
    /// Larger is better (`maximize` is read as well).
    #[serde(alias = "maximize")]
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
    /// Find the best design (`optimize` is read as well).
    #[serde(alias = "optimize")]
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
    /// A shipped vehicle (`tendon`, `propeller`, `remus100_fossen`, `remus100_prestero`) or a
    /// vehicle file relative to the study file.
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
    /// Uncertain parameters, for goals on a statistic over their samples (robust design,
    /// `study::robust`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<crate::study::uncertainty::UncertaintyFile>,
}

/// One vehicle of a study of several (`[[vehicles]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemberSpec {
    /// Label: the prefix of its metrics (`tendon.turn.steady_turn_radius_m`).
    pub label: String,
    /// A shipped vehicle (`tendon`, `propeller`, `remus100_fossen`, `remus100_prestero`) or a
    /// vehicle file relative to the study file.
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
    /// The uncertain parameters, their sample and the statistics the goals use (`None`: the
    /// study has no `[uncertainty]`).
    pub robust: Option<crate::study::robust::Robust>,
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

    /// As [`Study::load`], from text already read. The steps run in this order, so the first
    /// error a file has is the one reported: the settings and the method, the vehicles, the
    /// variables, the metrics and goals, the design space, and last the method's settings on
    /// that space.
    ///
    /// # Errors
    /// As [`Study::load`].
    pub fn from_text(path: &Path, text: &str, budget: Option<usize>) -> Result<Self, SpecError> {
        let cx = Ctx::new(path, text);
        let mut file = cx.parse()?;
        if let Some(b) = budget {
            file.budget = b;
        }
        cx.check_limits(&file)?;
        let (method, kind) = cx.method(&mut file)?;
        let members = cx.members(&file)?;
        let mut warnings: Vec<String> = members
            .iter()
            .flat_map(|m| m.cfg.warnings.iter().cloned())
            .collect();
        let Compiled {
            variables,
            scopes,
            catalogues,
        } = cx.variables(&mut file, &members, &mut warnings)?;
        let goals = cx.goals(&mut file, kind, &members, &variables)?;
        if file.out.is_none() {
            file.out = Some(format!("reports/{}", file.name));
        }
        let design_space = cx.design_space(variables, scopes, &members)?;
        let robust = cx.robust(&file, &members, goals.statistics)?;
        let study = Self {
            file,
            path: path.to_path_buf(),
            kind,
            baseline: members[0].cfg.clone(),
            maneuvers: goals.maneuvers,
            metric_names: goals.metric_names,
            design_space,
            objectives: goals.objectives,
            constraints: goals.constraints,
            responses: goals.responses,
            method,
            catalogues,
            members,
            warnings,
            robust,
        };
        cx.check_optimiser(&study)?;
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
    fn f64_overrides_round_trip() {
        for v in [0.1, 1e-5, 11.0, 123_456.789, 2.0f64.sqrt()] {
            let s = format_f64(v);
            let back: toml::Table = toml::from_str(&format!("v = {s}")).unwrap();
            assert_eq!(back["v"].as_float().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }
}
