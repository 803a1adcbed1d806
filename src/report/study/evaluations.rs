//! A study's `evaluations.parquet` / `.csv` and their data dictionary,
//! `evaluations.columns.md`: one row per evaluation, one column per thing that means
//! something for the study's kind, each column named, given its unit and explained.
//!
//! The columns, in order:
//! - `index`, `batch`, `status` (`ok`, `cached`, `failed`, `cached_failed`), `failure` (the
//!   failure class, as `on_failure` names it) and `failure_message` (both null for a success),
//!   `warnings` (the validity warnings of its metrics, joined by "; ", null when none),
//!   `cached_from`, `wall_time_s`;
//! - one column per design variable, named by the variable;
//! - one column per metric (`maneuver.metric`, or `vehicle.maneuver.metric` in a joint
//!   study), in its own units; null when the evaluation failed or the metric does not apply;
//! - one column per objective, `<goal>:<metric>` (`maximise:surge.steady_surge_speed_m_s`,
//!   `minimise:…`, `target:…`): the metric's value in its own units and sign (not the scaled,
//!   sign-flipped cost the method minimised), null for a failure;
//! - one column per constraint, `violation:<metric>`: the distance outside its bounds in the
//!   metric's units (0 inside), and `violation`, the total scaled violation;
//! - by kind: an optimisation with one (weighted) objective has `cost` and `best`; a
//!   multi-objective one (NSGA-II) has `pareto` and `best` (the chosen compromise) and no
//!   `cost`; a design of experiments has neither `cost` nor `pareto`, and `best` only when it
//!   names a best design (it has objectives).
//!
//! No cell is ever infinite: what is not a finite number is written null.

use std::path::Path;

use polars::prelude::*;

use super::err;
use crate::display::unit;
use crate::eval::{Record, Status};
use crate::maneuver::{validity, Maneuver};
use crate::report::table::{write_csv, write_parquet};
use crate::study::{write_atomic, DesignValue, Study, StudyError, StudyKind, StudyResult};

/// One column of the evaluations table, as its data dictionary describes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnDoc {
    /// The column's name.
    pub name: String,
    /// Its unit ("–" for a ratio, a count or a text).
    pub unit: String,
    /// What it holds.
    pub meaning: String,
}

/// The evaluations table of a study and the description of each of its columns, in order.
#[derive(Debug, Clone)]
pub struct Evaluations {
    /// One row per evaluation.
    pub frame: DataFrame,
    /// One entry per column of `frame`, in the same order.
    pub columns: Vec<ColumnDoc>,
}

/// The name of an objective's column: `<goal>:<metric>`.
#[must_use]
pub fn objective_column(goal: &str, metric: &str) -> String {
    format!("{goal}:{metric}")
}

/// The goal of an objective as study files write it.
fn goal(o: &crate::eval::Objective) -> &'static str {
    if o.target.is_some() {
        "target"
    } else if o.sign > 0.0 {
        "minimise"
    } else {
        "maximise"
    }
}

/// What a metric of a study measures: its manoeuvre's description of it.
fn metric_meaning(name: &str) -> String {
    let mut parts = name.rsplitn(3, '.');
    let (metric, maneuver) = (parts.next().unwrap_or(name), parts.next().unwrap_or(""));
    let vehicle = parts.next();
    let what = Maneuver::ALL
        .iter()
        .find(|m| m.name() == maneuver)
        .and_then(|m| {
            m.metric_names().iter().position(|n| *n == metric).map(|k| {
                m.metric_descriptions()[k]
                    .trim()
                    .trim_end_matches('.')
                    .to_string()
            })
        })
        .unwrap_or_else(|| "metric".into());
    match vehicle {
        Some(v) => format!("vehicle `{v}`, {maneuver}: {what}"),
        None => format!("{maneuver}: {what}"),
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Builds the columns and their descriptions together, so they cannot drift apart.
struct Builder {
    cols: Vec<Column>,
    docs: Vec<ColumnDoc>,
}

impl Builder {
    fn add(&mut self, col: Column, unit: &str, meaning: impl Into<String>) {
        self.docs.push(ColumnDoc {
            name: col.name().to_string(),
            unit: unit.into(),
            meaning: meaning.into(),
        });
        self.cols.push(col);
    }
}

fn ok(r: &Record) -> bool {
    matches!(r.status, Status::Ok)
}

/// The evaluations of a finished study and their data dictionary (see the module doc).
///
/// # Errors
/// Any error polars raises while building the frame's columns.
#[allow(clippy::too_many_lines)]
pub fn evaluations(study: &Study, res: &StudyResult) -> PolarsResult<Evaluations> {
    let r = &res.records;
    let mut b = Builder {
        cols: Vec::new(),
        docs: Vec::new(),
    };
    let u64s = |f: &dyn Fn(&Record) -> usize| r.iter().map(|x| f(x) as u64).collect::<Vec<_>>();
    b.add(
        Column::new("index".into(), u64s(&|x| x.index)),
        "–",
        "position of the evaluation in the study (0-based)",
    );
    b.add(
        Column::new("batch".into(), u64s(&|x| x.batch)),
        "–",
        "the batch the method asked for it in",
    );
    b.add(
        Column::new(
            "status".into(),
            r.iter()
                .map(|x| match (&x.status, x.cached_from) {
                    (Status::Ok, None) => "ok",
                    (Status::Ok, Some(_)) => "cached",
                    (Status::Failed(_), None) => "failed",
                    (Status::Failed(_), Some(_)) => "cached_failed",
                })
                .collect::<Vec<_>>(),
        ),
        "–",
        "`ok`, `failed`, or `cached` / `cached_failed` for a repeated design answered from the cache",
    );
    let failure = |f: &dyn Fn(&crate::eval::EvalFailure) -> String| {
        r.iter()
            .map(|x| match &x.status {
                Status::Ok => None,
                Status::Failed(e) => Some(f(e)),
            })
            .collect::<Vec<_>>()
    };
    b.add(
        Column::new("failure".into(), failure(&|e| e.class().name().to_string())),
        "–",
        "the failure's class (`invalid_design`, `diverged`, `time_limit`, `maneuver_failed`, `metric_undefined`, `other`; the keys of `on_failure`); null for a success",
    );
    b.add(
        Column::new("failure_message".into(), failure(&ToString::to_string)),
        "–",
        "why it failed, for a person to read; null for a success",
    );
    b.add(
        Column::new(
            "warnings".into(),
            r.iter()
                .map(|x| {
                    let w = validity::warnings_by_name(&study.metric_names, &x.metrics);
                    (!w.is_empty()).then(|| w.join("; "))
                })
                .collect::<Vec<_>>(),
        ),
        "–",
        "the validity warnings of the evaluation's metrics (`maneuver::validity`: an unsteady forward run, an approach that drifted), joined by \"; \"; null when there are none",
    );
    b.add(
        Column::new(
            "cached_from".into(),
            r.iter()
                .map(|x| x.cached_from.map(|c| c as u64))
                .collect::<Vec<_>>(),
        ),
        "–",
        "index of the evaluation a cache hit was answered from; null otherwise",
    );
    b.add(
        Column::new(
            "wall_time_s".into(),
            r.iter().map(|x| x.wall_s).collect::<Vec<_>>(),
        ),
        "s",
        "wall-clock time of the evaluation (0 for a cache hit); the one column that differs between identical runs",
    );
    let designs: Vec<Vec<DesignValue>> = r.iter().map(|x| study.design(&x.point)).collect();
    for (k, v) in study.design_space.variables.iter().enumerate() {
        let name: PlSmallStr = v.name().into();
        if v.is_continuous() {
            let vals: Vec<Option<f64>> = designs
                .iter()
                .map(|d| match &d[k] {
                    DesignValue::Number(x) => finite(*x),
                    DesignValue::Label(_) => None,
                })
                .collect();
            b.add(
                Column::new(name, vals),
                &unit(v.name()),
                "design variable (the value the vehicle was built with)",
            );
        } else {
            let vals: Vec<String> = designs.iter().map(|d| d[k].to_string()).collect();
            b.add(
                Column::new(name, vals),
                &unit(v.name()),
                "design variable: a level or catalogue row",
            );
        }
    }
    for (m, name) in study.metric_names.iter().enumerate() {
        b.add(
            Column::new(
                name.as_str().into(),
                r.iter()
                    .map(|x| finite(x.metrics[m]).filter(|_| ok(x)))
                    .collect::<Vec<_>>(),
            ),
            &unit(name),
            format!(
                "{}; null when the evaluation failed or the metric does not apply",
                metric_meaning(name)
            ),
        );
    }
    for o in &study.objectives {
        let name = objective_column(goal(o), &o.metric);
        if b.docs.iter().any(|d| d.name == name) {
            continue;
        }
        let how = match o.target {
            Some(t) => format!("objective: bring `{}` to the target {t}", o.metric),
            None => format!("objective: {} `{}`", goal(o), o.metric),
        };
        b.add(
            Column::new(
                name.into(),
                r.iter()
                    .map(|x| finite(x.metrics[o.index]).filter(|_| ok(x)))
                    .collect::<Vec<_>>(),
            ),
            &unit(&o.metric),
            format!(
                "{how} (weight {}, scale {}): the metric's value in its own units and sign; null for a failure",
                o.weight, o.scale
            ),
        );
    }
    for (k, c) in study.constraints.iter().enumerate() {
        b.add(
            Column::new(
                format!("violation:{}", c.metric).into(),
                r.iter()
                    .map(|x| finite(x.violations[k] * c.scale).filter(|_| ok(x)))
                    .collect::<Vec<_>>(),
            ),
            &unit(&c.metric),
            format!(
                "how far `{}` lies outside its bounds, in its units (0 inside them); null for a failure",
                c.metric
            ),
        );
    }
    if !study.constraints.is_empty() {
        b.add(
            Column::new(
                "violation".into(),
                r.iter()
                    .map(|x| finite(x.outcome.violation).filter(|_| ok(x)))
                    .collect::<Vec<_>>(),
            ),
            "–",
            "total violation: the sum over constraints of each one's violation divided by its `scale` (0 when feasible); null for a failure",
        );
    }
    let optimise = study.kind == StudyKind::Optimise;
    let multi = study.method.is_multi_objective();
    if optimise && !multi {
        b.add(
            Column::new(
                "cost".into(),
                r.iter()
                    .map(|x| finite(x.outcome.penalised))
                    .collect::<Vec<_>>(),
            ),
            "–",
            "what the method minimised: the weighted sum of the objectives, each divided by its scale (maximised ones negated, targets as the squared scaled distance), plus `constraint_penalty` × violation; a failure's `failure_penalty` under the `penalty` policy, null under `worst`",
        );
    }
    if optimise && multi {
        b.add(
            Column::new(
                "pareto".into(),
                r.iter()
                    .map(|x| res.pareto.contains(&x.index))
                    .collect::<Vec<_>>(),
            ),
            "–",
            "true for the evaluations on the Pareto front (non-dominated over all objectives, feasible first)",
        );
    }
    if optimise || res.best.is_some() {
        b.add(
            Column::new(
                "best".into(),
                r.iter()
                    .map(|x| res.best == Some(x.index))
                    .collect::<Vec<_>>(),
            ),
            "–",
            if multi {
                "true for the chosen compromise (the front point nearest the ideal point in scaled objectives), the design in `best.toml`"
            } else {
                "true for the best design (feasible first, then the lowest cost), the design in `best.toml`"
            },
        );
    }
    let frame = DataFrame::new(r.len(), b.cols)?;
    Ok(Evaluations {
        frame,
        columns: b.docs,
    })
}

/// The data dictionary as Markdown (`evaluations.columns.md`).
#[must_use]
pub fn columns_markdown(study: &Study, columns: &[ColumnDoc]) -> String {
    let mut s = format!(
        "# Columns of `evaluations.parquet` / `evaluations.csv`\n\nStudy `{}` ({}, method `{}`): one row per evaluation. Values are in the unit given (SI, angles in degrees where the name says `deg`); an empty (null) cell is a value that does not exist: a failed evaluation's metrics, a metric that does not apply, a success's failure. No cell is infinite.\n\n| column | unit | meaning |\n|---|---|---|\n",
        study.file.name,
        match study.kind {
            StudyKind::Optimise if study.method.is_multi_objective() => {
                "multi-objective optimisation"
            }
            StudyKind::Optimise => "optimisation",
            StudyKind::Doe => "design of experiments",
        },
        study.method.name()
    );
    for c in columns {
        s.push_str(&format!(
            "| `{}` | {} | {} |\n",
            c.name,
            c.unit,
            c.meaning.replace('|', "\\|").replace('\n', " ")
        ));
    }
    s
}

/// Writes `evaluations.csv`, `evaluations.parquet` and `evaluations.columns.md` into `dir`,
/// each atomically.
///
/// # Errors
/// A [`StudyError::Io`] naming the file.
pub fn write(dir: &Path, study: &Study, res: &StudyResult) -> Result<(), StudyError> {
    let Evaluations { mut frame, columns } = evaluations(study, res).map_err(|x| err(dir, x))?;
    for (name, csv) in [("evaluations.csv", true), ("evaluations.parquet", false)] {
        let tmp = dir.join(format!("{name}.tmp~"));
        if csv {
            write_csv(&mut frame, &tmp).map_err(|x| err(&tmp, x))?;
        } else {
            write_parquet(&mut frame, &tmp).map_err(|x| err(&tmp, x))?;
        }
        std::fs::rename(&tmp, dir.join(name)).map_err(|x| err(&dir.join(name), x))?;
    }
    write_atomic(
        &dir.join("evaluations.columns.md"),
        columns_markdown(study, &columns).as_bytes(),
    )
}
