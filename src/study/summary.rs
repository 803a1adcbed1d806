//! A study's `summary.json`: what the study was, how the run went, its best design against the
//! baseline and its sensitivities. [`StudySummary::new`] makes it from a finished run; the
//! report (`report::study`) reads it back through the same type, so writer and reader share
//! one definition and a missing field is an error naming the file, not an empty cell.
//!
//! The fields of every struct are declared in alphabetical order, the order the file has
//! always had (it was once written from a sorted JSON map), so the file is unchanged byte for
//! byte. A number that is not finite is written `null`; such fields are `Option<f64>`.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer, Serialize};

use super::{DesignValue, Study, StudyResult};
use crate::eval::{Bound, Record};

/// An `Option` field that must be present in the file (as `null` when it has no value):
/// without this, serde reads a missing `Option` as `None`.
fn required<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    Option::deserialize(d)
}

/// `Some(x)` for a finite `x`, else `None` (written `null`).
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// A value in the file that is either a number or a text: a design variable's value (real or
/// integer, or a categorical level), or a constraint's upper bound (a number, or what it is
/// compared with).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum NumberOrText {
    /// A number: a real or integer value, or a numeric bound.
    Number(f64),
    /// A text: a level's label, a metric's name, or a description of the bound.
    Text(String),
}

/// One evaluated design: its values, its metrics and how it scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSummary {
    /// The penalised cost the method minimised (`null` when not finite).
    #[serde(deserialize_with = "required")]
    pub cost: Option<f64>,
    /// The value of each design variable, by variable name.
    pub design: BTreeMap<String, NumberOrText>,
    /// The evaluation's index in `evaluations.csv`.
    pub index: usize,
    /// Every metric of the study by name (`null` when not defined).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// The scaled objectives, in the study's order (`null` when not finite).
    pub objectives: Vec<Option<f64>>,
    /// The total constraint violation (0 when feasible; `null` when not finite).
    #[serde(deserialize_with = "required")]
    pub violation: Option<f64>,
}

impl DesignSummary {
    fn new(study: &Study, rec: &Record) -> Self {
        let values = study.design(&rec.point);
        Self {
            cost: finite(rec.outcome.penalised),
            design: study
                .design_space
                .variables
                .iter()
                .zip(values)
                .map(|(v, d)| {
                    let d = match d {
                        DesignValue::Number(x) => NumberOrText::Number(x),
                        DesignValue::Label(s) => NumberOrText::Text(s),
                    };
                    (v.name().to_string(), d)
                })
                .collect(),
            index: rec.index,
            metrics: study
                .metric_names
                .iter()
                .zip(&rec.metrics)
                .map(|(n, &x)| (n.clone(), finite(x)))
                .collect(),
            objectives: rec.outcome.objectives.iter().map(|&x| finite(x)).collect(),
            violation: finite(rec.outcome.violation),
        }
    }
}

/// One objective's metric at the baseline and at the best design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Improvement {
    /// The metric at the baseline (`null` when not finite).
    #[serde(deserialize_with = "required")]
    pub baseline: Option<f64>,
    /// The metric at the best design (`null` when not finite).
    #[serde(deserialize_with = "required")]
    pub best: Option<f64>,
    /// 100 × (best − baseline) / |baseline|; `null` when not finite or when the baseline is
    /// near zero (the rule of [`crate::display`]: a percentage of nearly nothing means
    /// nothing; compare `best` and `baseline` in the metric's units instead).
    #[serde(deserialize_with = "required")]
    pub change_pct: Option<f64>,
}

/// For an objective with a target: the evaluation that came closest to it on its own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosestToTarget {
    /// The evaluation's index (`null` when no evaluation succeeded).
    #[serde(deserialize_with = "required")]
    pub evaluation: Option<usize>,
    /// The objective's metric.
    pub metric: String,
    /// The objective's target.
    #[serde(deserialize_with = "required")]
    pub target: Option<f64>,
    /// The metric of that evaluation (`null` when none).
    #[serde(deserialize_with = "required")]
    pub value: Option<f64>,
}

/// A design variable as the report needs it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableSummary {
    /// Whether the variable is real-valued (it then gets an axis in the figures).
    pub continuous: bool,
    /// The variable's name (its column in `evaluations.csv`).
    pub name: String,
}

/// An objective as the report needs it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSummary {
    /// `minimise`, `maximise` or `target`.
    pub goal: String,
    /// The metric the objective scores.
    pub metric: String,
    /// The target value of a `target` goal (`null` otherwise).
    #[serde(deserialize_with = "required")]
    pub target: Option<f64>,
    /// The objective's weight in the cost.
    pub weight: f64,
}

/// A constraint as the report needs it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSummary {
    /// The upper bound: a number, the metric it must not exceed, or `per catalogue row`
    /// (`null`: none).
    #[serde(deserialize_with = "required")]
    pub max: Option<NumberOrText>,
    /// The constrained metric.
    pub metric: String,
    /// The lower bound (`null`: none).
    #[serde(deserialize_with = "required")]
    pub min: Option<f64>,
}

/// The study's variables, metrics, objectives, constraints and responses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// The constraints, in the study's order.
    pub constraints: Vec<ConstraintSummary>,
    /// Every metric's name, in the order of the evaluations' columns.
    pub metrics: Vec<String>,
    /// The objectives, in the study's order.
    pub objectives: Vec<ObjectiveSummary>,
    /// DOE: the metrics whose sensitivity is ranked.
    pub responses: Vec<String>,
    /// The design variables, in the study's order.
    pub variables: Vec<VariableSummary>,
}

/// One variable's Morris indices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MorrisRank {
    /// μ*, the mean absolute elementary effect (`null` when not finite).
    #[serde(deserialize_with = "required")]
    pub mu_star: Option<f64>,
    /// σ, the spread of the elementary effects (`null` when not finite).
    #[serde(deserialize_with = "required")]
    pub sigma: Option<f64>,
    /// The variable's name.
    pub variable: String,
}

/// One variable's standardised regression coefficient.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SrcRank {
    /// R² of the linear fit (`null` when not finite).
    #[serde(deserialize_with = "required")]
    pub r2: Option<f64>,
    /// The standardised regression coefficient (`null` when not finite).
    #[serde(deserialize_with = "required")]
    pub src: Option<f64>,
    /// The variable's name.
    pub variable: String,
}

/// One row of a sensitivity ranking, by method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Ranked {
    /// Morris screening: μ* and σ.
    Morris(MorrisRank),
    /// Linear regression: SRC and R².
    Src(SrcRank),
}

/// The sensitivity of one response to each variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySummary {
    /// `morris` or `src`.
    pub method: String,
    /// The variables, most influential first.
    pub ranking: Vec<Ranked>,
    /// The response metric.
    pub response: String,
}

/// `summary.json` of an optimisation or DOE study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySummary {
    /// The baseline design (the study's starting point), when it was evaluated.
    #[serde(deserialize_with = "required")]
    pub baseline: Option<DesignSummary>,
    /// The best design (for NSGA-II the chosen compromise), when there is one.
    #[serde(deserialize_with = "required")]
    pub best: Option<DesignSummary>,
    /// Whether the best design satisfies every constraint (`null`: no best design).
    #[serde(deserialize_with = "required")]
    pub best_feasible: Option<bool>,
    /// The evaluation budget.
    pub budget: usize,
    /// Evaluations answered from the cache (repeated designs).
    pub cache_hits: usize,
    /// For each objective with a target, the evaluation closest to it.
    pub closest_to_target: Vec<ClosestToTarget>,
    /// The study's description (may be empty).
    pub description: String,
    /// Evaluations in the table.
    pub evaluations: usize,
    /// Simulated evaluations per second of wall-clock time in this run.
    pub evaluations_per_s: f64,
    /// Evaluations that failed, of any class (the evaluator's failed count).
    pub failures: usize,
    /// Each objective's metric at the baseline and at the best design (`null` without both).
    #[serde(deserialize_with = "required")]
    pub improvement: Option<BTreeMap<String, Improvement>>,
    /// `optimise` or `doe`.
    pub kind: String,
    /// What the study varies, measures and scores.
    pub layout: Layout,
    /// The method's name (`de`, `nsga2`, `latin_hypercube`, …).
    pub method: String,
    /// The model version that ran it.
    pub model_version: String,
    /// The Pareto front's evaluations (multi-objective), in evaluation order.
    pub pareto_front: Vec<usize>,
    /// Evaluations replayed from the journal (`--resume`).
    pub replayed_from_journal: usize,
    /// The study's seed.
    pub seed: u64,
    /// The sensitivity rankings (DOE).
    pub sensitivity: Vec<SensitivitySummary>,
    /// Evaluations simulated in this run.
    pub simulated_this_run: usize,
    /// Time spent inside the simulations, summed over threads (s).
    pub simulation_time_s: f64,
    /// The study's name.
    pub study: String,
    /// Threads the evaluations ran on.
    pub threads: usize,
    /// Wall-clock time of this run (s).
    pub wall_time_s: f64,
    /// What the results should not be taken at face value for ([`super::checks`]): a best
    /// design at a bound or infeasible, many failures, manoeuvre validity warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

impl StudySummary {
    /// The summary of a finished study run.
    #[must_use]
    pub fn new(study: &Study, res: &StudyResult) -> Self {
        let improvement = match (res.best, &res.baseline) {
            (Some(i), Some(b)) => Some(
                study
                    .objectives
                    .iter()
                    .map(|o| {
                        let (x0, x1) = (b.metrics[o.index], res.records[i].metrics[o.index]);
                        let imp = Improvement {
                            baseline: finite(x0),
                            best: finite(x1),
                            change_pct: finite(100.0 * (x1 - x0) / x0.abs()).filter(|_| {
                                let unit = crate::display::unit(&o.metric);
                                crate::display::relative_applies(x0, x1, 0.0, &unit)
                            }),
                        };
                        (o.metric.clone(), imp)
                    })
                    .collect(),
            ),
            _ => None,
        };
        let closest_to_target = study
            .objectives
            .iter()
            .zip(super::closest_to_targets(study, &res.records))
            .filter(|(o, _)| o.target.is_some())
            .map(|(o, c)| ClosestToTarget {
                evaluation: c.map(|x| x.0),
                metric: o.metric.clone(),
                target: o.target,
                value: c.and_then(|x| finite(x.1)),
            })
            .collect();
        let c = res.counts;
        Self {
            baseline: res.baseline.as_ref().map(|b| DesignSummary::new(study, b)),
            best: res.best.map(|i| DesignSummary::new(study, &res.records[i])),
            best_feasible: res.best_feasible(),
            budget: study.file.budget,
            cache_hits: c.cache_hits,
            closest_to_target,
            description: study.file.description.clone(),
            evaluations: res.records.len(),
            evaluations_per_s: if res.wall_s > 0.0 {
                c.evaluated as f64 / res.wall_s
            } else {
                0.0
            },
            failures: c.failed,
            improvement,
            kind: format!("{:?}", study.kind).to_lowercase(),
            layout: Layout::new(study),
            method: study.method.name().to_string(),
            model_version: crate::config::MODEL_VERSION.into(),
            pareto_front: res.pareto.clone(),
            replayed_from_journal: c.replayed,
            seed: study.file.seed,
            sensitivity: res
                .sensitivity
                .iter()
                .map(|s| SensitivitySummary {
                    method: s.method.into(),
                    ranking: s
                        .ranking
                        .iter()
                        .map(|(v, a, b)| {
                            let variable = v.clone();
                            if s.method == "morris" {
                                Ranked::Morris(MorrisRank {
                                    mu_star: finite(*a),
                                    sigma: finite(*b),
                                    variable,
                                })
                            } else {
                                Ranked::Src(SrcRank {
                                    r2: finite(*b),
                                    src: finite(*a),
                                    variable,
                                })
                            }
                        })
                        .collect(),
                    response: s.response.clone(),
                })
                .collect(),
            simulated_this_run: c.evaluated,
            simulation_time_s: res.busy_s,
            study: study.file.name.clone(),
            threads: res.threads,
            wall_time_s: res.wall_s,
            warnings: super::checks::warnings(study, res),
        }
    }
}

impl Layout {
    fn new(study: &Study) -> Self {
        Self {
            constraints: study
                .constraints
                .iter()
                .map(|c| ConstraintSummary {
                    max: c.max.as_ref().map(|b| match b {
                        Bound::Fixed(x) => NumberOrText::Number(*x),
                        Bound::PerLevel { .. } => NumberOrText::Text("per catalogue row".into()),
                        Bound::Metric(j) => NumberOrText::Text(study.metric_names[*j].clone()),
                    }),
                    metric: c.metric.clone(),
                    min: c.min,
                })
                .collect(),
            metrics: study.metric_names.clone(),
            objectives: study
                .objectives
                .iter()
                .map(|o| ObjectiveSummary {
                    goal: if o.target.is_some() {
                        "target"
                    } else if o.sign > 0.0 {
                        "minimise"
                    } else {
                        "maximise"
                    }
                    .into(),
                    metric: o.metric.clone(),
                    target: o.target,
                    weight: o.weight,
                })
                .collect(),
            responses: study
                .responses
                .iter()
                .map(|&i| study.metric_names[i].clone())
                .collect(),
            variables: study
                .design_space
                .variables
                .iter()
                .map(|v| VariableSummary {
                    continuous: v.is_continuous(),
                    name: v.name().to_string(),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_field_is_an_error_and_null_is_none() {
        let c: ClosestToTarget = serde_json::from_str(
            r#"{"evaluation": null, "metric": "m", "target": 1.5, "value": null}"#,
        )
        .unwrap();
        assert_eq!(c.evaluation, None);
        assert_eq!(c.target, Some(1.5));
        let e = serde_json::from_str::<ClosestToTarget>(r#"{"metric": "m", "target": 1.5}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing field `evaluation`"), "{e}");
    }

    #[test]
    fn rankings_read_back_as_the_method_that_wrote_them() {
        let m = Ranked::Morris(MorrisRank {
            mu_star: Some(1.0),
            sigma: None,
            variable: "a".into(),
        });
        let s = Ranked::Src(SrcRank {
            r2: Some(0.5),
            src: Some(-0.25),
            variable: "b".into(),
        });
        for r in [m, s] {
            let text = serde_json::to_string(&r).unwrap();
            assert_eq!(serde_json::from_str::<Ranked>(&text).unwrap(), r, "{text}");
        }
    }
}
