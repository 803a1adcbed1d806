//! A study's results folder: the evaluations table, the best design as a vehicle file, the
//! summary ([`crate::study::summary`]), the baseline-against-best comparison, and the report
//! built from those stored tables (its figures and sensitivity tables are in `study/figures.rs`).

use std::path::Path;

use polars::prelude::*;

use super::compare;
use super::doc::{num, Block, Doc};
use super::ReportError;
use crate::display;
use crate::eval::Record;
use crate::maneuver::Maneuver;
use crate::study::comparison::{run_tables, Entry, Setup};
use crate::study::summary::{DesignSummary, Layout, NumberOrText, ObjectiveSummary, StudySummary};
use crate::study::{write_atomic, Study, StudyError, StudyResult};

mod evaluations;
mod figures;

pub use evaluations::{columns_markdown, evaluations, objective_column, ColumnDoc, Evaluations};

fn err(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The best design of member `m` as a vehicle file that `robosalmon simulate --vehicle
/// best.toml` runs (its propeller table is the copy beside it), carrying the baseline's
/// provenance and ranges.
///
/// # Errors
/// The design does not rebuild (it was evaluated, so this is not expected).
pub fn best_toml(study: &Study, m: usize, rec: &Record) -> Result<String, StudyError> {
    let cfg = study
        .member_vehicle(m, &rec.point)
        .map_err(|e| err(&study.path, e))?;
    let table = study
        .member_file("propeller_table", m)
        .replace(".toml", ".csv");
    let (text, _) = cfg.portable_toml(Some(&table));
    let values = study.design(&rec.point);
    let mut head = if rec.outcome.violation > 0.0 {
        format!(
            "# NO FEASIBLE DESIGN in study `{}` ({}): this is the least-violating design, evaluation {} (total violation {}).\n",
            study.file.name, study.method, rec.index, rec.outcome.violation
        )
    } else {
        format!(
            "# Best design of study `{}` ({}), evaluation {}.\n",
            study.file.name, study.method, rec.index
        )
    };
    for (v, d) in study.design_space.variables.iter().zip(values) {
        head.push_str(&format!("#   {} = {d}\n", v.name()));
    }
    for o in &study.objectives {
        head.push_str(&format!("#   {} = {}\n", o.metric, rec.metrics[o.index]));
    }
    Ok(head + &text)
}

/// Writes the results of a finished study into its output folder (each file atomically).
///
/// # Errors
/// A [`StudyError::Io`] naming the file.
pub fn write_study(dir: &Path, study: &Study, res: &StudyResult) -> Result<(), StudyError> {
    evaluations::write(dir, study, res)?;
    if let Some(i) = res.best {
        for m in 0..study.members.len() {
            write_atomic(
                &dir.join(study.member_file("best", m)),
                best_toml(study, m, &res.records[i])?.as_bytes(),
            )?;
        }
    }
    let summary =
        serde_json::to_string_pretty(&StudySummary::new(study, res)).map_err(|e| err(dir, e))?;
    write_atomic(&dir.join("summary.json"), (summary + "\n").as_bytes())?;
    if !res.sensitivity.is_empty() {
        let mut s = String::from("response,method,rank,variable,index,secondary\n");
        for x in &res.sensitivity {
            for (k, (v, a, b)) in x.ranking.iter().enumerate() {
                s.push_str(&format!(
                    "{},{},{},{v},{a},{b}\n",
                    x.response,
                    x.method,
                    k + 1
                ));
            }
        }
        write_atomic(&dir.join("sensitivity.csv"), s.as_bytes())?;
    }
    // The best design against the baseline on every manoeuvre, then the report.
    if let Some(i) = res.best {
        let mut entries = Vec::new();
        let values = study.design(&res.records[i].point);
        for (m, member) in study.members.iter().enumerate() {
            let best = study
                .member_vehicle(m, &res.records[i].point)
                .map_err(|e| err(&study.path, e))?;
            let name = |what: &str| {
                if member.label.is_empty() {
                    what.to_string()
                } else {
                    format!("{} {what}", member.label)
                }
            };
            let mut base = Entry::new(name("baseline"), member.cfg.clone());
            base.provenance_file = Some(member.cfg.path.clone());
            let mut opt = Entry::new(name("best"), best);
            opt.provenance_file = Some(member.cfg.path.clone());
            for (v, d) in study.design_space.variables.iter().zip(values.iter()) {
                let note = format!("design variable `{}` of this study = {d}", v.name());
                let keys: Vec<String> = match v {
                    crate::study::Variable::Real { key, .. }
                    | crate::study::Variable::Integer { key, .. }
                    | crate::study::Variable::Categorical { key, .. } => vec![key.clone()],
                    crate::study::Variable::Catalogue { labels, sets, .. } => labels
                        .iter()
                        .position(|l| *l == d.to_string())
                        .map(|k| sets[k].iter().map(|(key, _)| key.clone()).collect())
                        .unwrap_or_default(),
                };
                for key in keys {
                    opt.notes.insert(key, note.clone());
                }
            }
            entries.push(base);
            entries.push(opt);
        }
        let setup = Setup {
            name: study.file.name.clone(),
            description: format!(
                "baseline against the best design of study `{}`",
                study.file.name
            ),
            maneuvers: Maneuver::ALL.to_vec(),
            seed_reference: false,
        };
        run_tables(&dir.join("comparison"), &setup, &entries).map_err(|e| err(dir, e))?;
    }
    build(dir).map_err(|e| err(dir, e))?;
    Ok(())
}

/// A column of a stored table as `f64` (booleans as 0/1, missing values as NaN).
pub(crate) fn f64_column(df: &DataFrame, name: &str) -> Vec<f64> {
    df.column(name)
        .and_then(|c| c.cast(&DataType::Float64))
        .ok()
        .and_then(|c| {
            c.f64()
                .ok()
                .map(|a| a.iter().map(|x| x.unwrap_or(f64::NAN)).collect())
        })
        .unwrap_or_else(|| vec![f64::NAN; df.height()])
}

/// The table of how the run went: method, seed, budget, counts, times.
fn run_table(sum: &StudySummary) -> Block {
    let row = |q: &str, v: String| vec![q.to_string(), v];
    Block::Table {
        caption: "Run".into(),
        head: vec!["quantity".into(), "value".into()],
        rows: vec![
            row("method", format!("`{}`", sum.method)),
            row("seed", sum.seed.to_string()),
            row("budget (evaluations)", sum.budget.to_string()),
            row("evaluations in the table", sum.evaluations.to_string()),
            row("simulated in this run", sum.simulated_this_run.to_string()),
            row("cache hits (repeated designs)", sum.cache_hits.to_string()),
            row(
                "replayed from the journal (--resume)",
                sum.replayed_from_journal.to_string(),
            ),
            row("failed", sum.failures.to_string()),
            row("wall-clock time (s)", num(sum.wall_time_s, 2)),
            row("evaluations per second", num(sum.evaluations_per_s, 1)),
            row("threads", sum.threads.to_string()),
            row("model version", format!("`{}`", sum.model_version)),
        ],
    }
}

/// The table of the objectives (goal, weight) and constraints (bounds).
fn scoring_table(layout: &Layout) -> Block {
    let goal_of = |o: &ObjectiveSummary| {
        if o.goal == "target" {
            format!("target {}", num(o.target.unwrap_or(f64::NAN), 4))
        } else {
            o.goal.clone()
        }
    };
    let mut rows: Vec<Vec<String>> = layout
        .objectives
        .iter()
        .map(|o| {
            vec![
                "objective".into(),
                format!("`{}`", o.metric),
                goal_of(o),
                num(o.weight, 3),
            ]
        })
        .collect();
    rows.extend(layout.constraints.iter().map(|c| {
        let hi = c.max.as_ref().map(|b| match b {
            NumberOrText::Number(x) => num(*x, 4),
            NumberOrText::Text(s) => s.clone(),
        });
        let bound = match (c.min, hi) {
            (Some(a), Some(b)) => format!("{} ≤ value ≤ {b}", num(a, 4)),
            (Some(a), None) => format!("≥ {}", num(a, 4)),
            (None, Some(b)) => format!("≤ {b}"),
            (None, None) => "–".into(),
        };
        vec![
            "constraint".into(),
            format!("`{}`", c.metric),
            bound,
            "–".into(),
        ]
    }));
    Block::Table {
        caption: "Objectives and constraints".into(),
        head: ["", "metric", "goal or bound", "weight"]
            .map(String::from)
            .to_vec(),
        rows,
    }
}

/// The best design (`b`, or the least-violating one) against the baseline: its variables and
/// the metrics the study scores or constrains.
fn best_against_baseline(sum: &StudySummary, b: &DesignSummary, doc: &mut Doc) {
    let layout = &sum.layout;
    let base = sum.baseline.as_ref();
    let feasible = sum.best_feasible != Some(false);
    doc.push(Block::Heading(
        2,
        if feasible {
            "Best design".into()
        } else {
            "No feasible design: the least-violating design".into()
        },
    ));
    if !feasible {
        doc.push(Block::Para(
            "No evaluated design satisfies every constraint. The design below violates them least; it is not a solution of the study.".into(),
        ));
    }
    doc.push(Block::Para(format!(
        "Evaluation {}{}; `best.toml` in this folder is its vehicle file (`robosalmon simulate --vehicle best.toml` runs it).",
        b.index,
        if sum.method == "nsga2" { ", the point of the Pareto front nearest the ideal point in scaled objectives" } else { "" }
    )));
    let val = |d: &DesignSummary, k: &str| -> String {
        match d.design.get(k) {
            Some(NumberOrText::Number(x)) => num(*x, 4),
            Some(NumberOrText::Text(s)) => s.clone(),
            None => "–".into(),
        }
    };
    let metric = |d: Option<&DesignSummary>, k: &str| {
        d.and_then(|d| d.metrics.get(k).copied().flatten())
            .unwrap_or(f64::NAN)
    };
    let rows = layout
        .variables
        .iter()
        .map(|v| {
            let n = &v.name;
            vec![
                format!("`{n}`"),
                base.map_or_else(|| "–".into(), |x| val(x, n)),
                val(b, n),
            ]
        })
        .collect();
    doc.push(Block::Table {
        caption: "Design variables".into(),
        head: ["variable", "baseline", "best"].map(String::from).to_vec(),
        rows,
    });
    let mut keys: Vec<&str> = layout
        .objectives
        .iter()
        .map(|o| o.metric.as_str())
        .collect();
    for c in &layout.constraints {
        if !keys.contains(&c.metric.as_str()) {
            keys.push(&c.metric);
        }
    }
    let rows = keys
        .iter()
        .map(|k| {
            let (x0, x1) = (metric(base, k), metric(Some(b), k));
            let unit = display::unit(k);
            let row_max = [x0, x1]
                .iter()
                .filter(|x| x.is_finite())
                .fold(0.0_f64, |a, x| a.max(x.abs()));
            vec![
                format!("`{k}`"),
                unit.clone(),
                display::value(x0),
                display::value(x1),
                display::change(x0, x1, row_max, &unit),
            ]
        })
        .collect();
    doc.push(Block::Table {
        caption: "Objectives and constrained metrics".into(),
        head: ["metric", "unit", "baseline", "best", "best − baseline"]
            .map(String::from)
            .to_vec(),
        rows,
    });
    doc.push(Block::Para(format!(
        "— : the metric does not apply or was not computed (no change is given). {}",
        compare::CHANGE_RULE
    )));
}

/// Builds `report.html` and `report.md` of a finished optimisation or DOE study folder from
/// its stored tables (`summary.json`, `evaluations.parquet`, `sensitivity.csv`, and the
/// baseline-against-best comparison in `comparison/`), rendering its figures beside them.
///
/// # Errors
/// A [`ReportError`] naming the missing or malformed file.
pub fn build(dir: &Path) -> Result<Doc, ReportError> {
    let sum: StudySummary = super::read_json(&dir.join("summary.json"))?;
    let df = super::read_parquet(&dir.join("evaluations.parquet"))?;
    let layout = &sum.layout;
    let (name, kind, method) = (&sum.study, sum.kind.as_str(), sum.method.as_str());
    let mut doc = Doc::new(format!(
        "{name}: {} study ({method})",
        if kind == "doe" {
            "design-of-experiments"
        } else {
            "optimisation"
        }
    ));
    if !sum.description.is_empty() {
        doc.push(Block::Para(sum.description.clone()));
    }
    doc.push(run_table(&sum));
    if !sum.warnings.is_empty() {
        doc.push(Block::Heading(2, "Warnings".into()));
        doc.push(Block::List(sum.warnings.clone()));
    }
    if !layout.objectives.is_empty() || !layout.constraints.is_empty() {
        doc.push(scoring_table(layout));
    }
    if let Some(b) = &sum.best {
        best_against_baseline(&sum, b, &mut doc);
    }
    figures::add(dir, &sum, &df, &mut doc)?;
    compare::embed(
        dir,
        "Baseline against the best design, every manoeuvre",
        &mut doc,
    )?;
    doc.push(Block::Heading(2, "Files".into()));
    doc.push(Block::List(vec![
        "`study.toml`: the resolved study (re-running it reproduces this table); `baseline.toml`, `best.toml`: vehicle files".into(),
        "`evaluations.parquet` / `.csv`: one row per evaluation (status and failure, design, metrics, objectives as `<goal>:<metric>` in the metric's units, violations, and the cost, Pareto and best flags where the study's kind has them); `evaluations.columns.md`: each column's unit and meaning; `journal.jsonl`: the durable log `--resume` replays".into(),
        "`summary.json`: counts, times, best and baseline, sensitivity; `sensitivity.csv`; `comparison/`: baseline and best through every manoeuvre".into(),
        "`robosalmon report` on this folder rebuilds this report from those tables".into(),
    ]));
    super::write_doc(dir, &doc)?;
    Ok(doc)
}
