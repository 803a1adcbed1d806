//! A study's results folder: the evaluations table, the best design as a vehicle file, a
//! summary, and the plots (convergence, Pareto front, DOE scatter and Morris μ*–σ).

use std::collections::BTreeMap;
use std::path::Path;

use polars::prelude::*;
use serde_json::json;

use super::compare;
use super::doc::{change, num, Block, Doc};
use super::plots::{render, render_panels, render_parallel, Figure, Parallel, Series};
use super::table::{write_csv, write_parquet};
use super::{werr, ReportError};
use crate::eval::{Record, Status};
use crate::maneuver::Maneuver;
use crate::study::comparison::{run_tables, Entry, Setup};
use crate::study::{write_atomic, DesignValue, Study, StudyError, StudyResult};

fn err(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The evaluations as a polars frame: one row per evaluation, unit-suffixed columns.
///
/// # Errors
/// Polars errors.
pub fn evaluations_frame(study: &Study, res: &StudyResult) -> PolarsResult<DataFrame> {
    let r = &res.records;
    let n = r.len();
    let mut cols: Vec<Column> = vec![
        Column::new(
            "index".into(),
            r.iter().map(|x| x.index as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            "batch".into(),
            r.iter().map(|x| x.batch as u64).collect::<Vec<_>>(),
        ),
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
        Column::new(
            "reason".into(),
            r.iter()
                .map(|x| match &x.status {
                    Status::Ok => String::new(),
                    Status::Failed(s) => s.clone(),
                })
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "cached_from".into(),
            r.iter()
                .map(|x| x.cached_from.map(|c| c as u64))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "wall_time_s".into(),
            r.iter().map(|x| x.wall_s).collect::<Vec<_>>(),
        ),
    ];
    let designs: Vec<Vec<DesignValue>> = r.iter().map(|x| study.design(&x.point).1).collect();
    for (k, v) in study.variables.iter().enumerate() {
        let name: PlSmallStr = v.name().into();
        if v.is_continuous() {
            let vals: Vec<f64> = designs
                .iter()
                .map(|d| match &d[k] {
                    DesignValue::Number(x) => *x,
                    DesignValue::Label(_) => f64::NAN,
                })
                .collect();
            cols.push(Column::new(name, vals));
        } else {
            let vals: Vec<String> = designs.iter().map(|d| d[k].to_string()).collect();
            cols.push(Column::new(name, vals));
        }
    }
    for (m, name) in study.metric_names.iter().enumerate() {
        cols.push(Column::new(
            name.as_str().into(),
            r.iter().map(|x| x.metrics[m]).collect::<Vec<_>>(),
        ));
    }
    let n_obj = r.first().map_or(0, |x| x.outcome.objectives.len());
    for k in 0..n_obj {
        cols.push(Column::new(
            format!("objective_{k}").into(),
            r.iter()
                .map(|x| x.outcome.objectives[k])
                .collect::<Vec<_>>(),
        ));
    }
    for (k, c) in study.constraints.iter().enumerate() {
        cols.push(Column::new(
            format!("violation:{}", c.metric).into(),
            r.iter().map(|x| x.violations[k]).collect::<Vec<_>>(),
        ));
    }
    cols.push(Column::new(
        "violation".into(),
        r.iter().map(|x| x.outcome.violation).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "cost".into(),
        r.iter().map(|x| x.outcome.penalised).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "pareto".into(),
        r.iter()
            .map(|x| res.pareto.contains(&x.index))
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "best".into(),
        r.iter()
            .map(|x| res.best == Some(x.index))
            .collect::<Vec<_>>(),
    ));
    DataFrame::new(n, cols)
}

fn design_json(study: &Study, rec: &Record) -> serde_json::Value {
    let (_, values) = study.design(&rec.point);
    let design: serde_json::Map<String, serde_json::Value> = study
        .variables
        .iter()
        .zip(values)
        .map(|(v, d)| {
            (
                v.name().to_string(),
                match d {
                    DesignValue::Number(x) => json!(x),
                    DesignValue::Label(s) => json!(s),
                },
            )
        })
        .collect();
    let metrics: serde_json::Map<String, serde_json::Value> = study
        .metric_names
        .iter()
        .zip(&rec.metrics)
        .map(|(n, &x)| (n.clone(), finite_or_null(x)))
        .collect();
    json!({
        "index": rec.index,
        "design": design,
        "metrics": metrics,
        "objectives": rec.outcome.objectives.iter().map(|&x| finite_or_null(x)).collect::<Vec<_>>(),
        "violation": finite_or_null(rec.outcome.violation),
        "cost": finite_or_null(rec.outcome.penalised),
    })
}

/// `summary.json`.
#[must_use]
pub fn summary_json(study: &Study, res: &StudyResult) -> serde_json::Value {
    let best = res.best.map(|i| design_json(study, &res.records[i]));
    let baseline = res.baseline.as_ref().map(|b| design_json(study, b));
    let improvement: Option<serde_json::Map<String, serde_json::Value>> =
        match (res.best, &res.baseline) {
            (Some(i), Some(b)) => Some(
                study
                    .objectives
                    .iter()
                    .map(|o| {
                        let (x0, x1) = (b.metrics[o.index], res.records[i].metrics[o.index]);
                        (
                            o.metric.clone(),
                            json!({
                                "baseline": finite_or_null(x0),
                                "best": finite_or_null(x1),
                                "change_pct": finite_or_null(100.0 * (x1 - x0) / x0.abs()),
                            }),
                        )
                    })
                    .collect(),
            ),
            _ => None,
        };
    let c = res.counts;
    json!({
        "study": study.file.name,
        "description": study.file.description,
        "kind": format!("{:?}", study.kind).to_lowercase(),
        "method": study.method,
        "seed": study.file.seed,
        "budget": study.file.budget,
        "model_version": crate::config::MODEL_VERSION,
        "threads": res.threads,
        "evaluations": res.records.len(),
        "simulated_this_run": c.evaluated,
        "cache_hits": c.cache_hits,
        "replayed_from_journal": c.replayed,
        "failures": c.failed,
        "wall_time_s": res.wall_s,
        "evaluations_per_s": if res.wall_s > 0.0 { c.evaluated as f64 / res.wall_s } else { 0.0 },
        "simulation_time_s": res.busy_s,
        "best": best,
        "best_feasible": res.best_feasible(),
        "baseline": baseline,
        "improvement": improvement,
        "closest_to_target": study
            .objectives
            .iter()
            .zip(crate::study::closest_to_targets(study, &res.records))
            .filter(|(o, _)| o.target.is_some())
            .map(|(o, c)| json!({
                "metric": o.metric,
                "target": o.target,
                "value": c.map(|x| finite_or_null(x.1)),
                "evaluation": c.map(|x| x.0),
            }))
            .collect::<Vec<_>>(),
        "pareto_front": res.pareto,
        "layout": {
            "variables": study.variables.iter().map(|v| json!({"name": v.name(), "continuous": v.is_continuous()})).collect::<Vec<_>>(),
            "metrics": study.metric_names,
            "objectives": study.objectives.iter().map(|o| json!({
                "metric": o.metric,
                "goal": if o.target.is_some() { "target" } else if o.sign > 0.0 { "minimise" } else { "maximise" },
                "target": o.target,
                "weight": o.weight,
            })).collect::<Vec<_>>(),
            "constraints": study.constraints.iter().map(|c| json!({
                "metric": c.metric,
                "min": c.min,
                "max": match &c.max {
                    Some(crate::eval::Bound::Fixed(x)) => json!(x),
                    Some(crate::eval::Bound::PerLevel { .. }) => json!("per catalogue row"),
                    Some(crate::eval::Bound::Metric(j)) => json!(study.metric_names[*j]),
                    None => serde_json::Value::Null,
                },
            })).collect::<Vec<_>>(),
            "responses": study.responses.iter().map(|&i| study.metric_names[i].clone()).collect::<Vec<_>>(),
        },
        "sensitivity": res.sensitivity.iter().map(|s| json!({
            "response": s.response,
            "method": s.method,
            "ranking": s.ranking.iter().map(|(v, a, b)| if s.method == "morris" {
                json!({"variable": v, "mu_star": finite_or_null(*a), "sigma": finite_or_null(*b)})
            } else {
                json!({"variable": v, "src": finite_or_null(*a), "r2": finite_or_null(*b)})
            }).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

/// The best design of member `m` as a vehicle file that `robosalmon simulate --vehicle
/// best.toml` runs (its propeller table is the copy beside it), carrying the baseline's
/// provenance and ranges.
///
/// # Errors
/// The design does not rebuild (it was evaluated, so this is not expected).
pub fn best_toml(study: &Study, m: usize, rec: &Record) -> Result<String, StudyError> {
    let mut cfg = study
        .member_vehicle(m, &rec.point)
        .map_err(|e| err(&study.path, e))?;
    cfg.annotations
        .clone_from(&study.members[m].cfg.annotations);
    let table = study
        .member_file("propeller_table", m)
        .replace(".toml", ".csv");
    let (text, _) = cfg.portable_toml(Some(&table));
    let (_, values) = study.design(&rec.point);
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
    for (v, d) in study.variables.iter().zip(values) {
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
    let mut df = evaluations_frame(study, res).map_err(|e| err(dir, e))?;
    let tmp = dir.join("evaluations.csv.tmp~");
    write_csv(&mut df, &tmp).map_err(|e| err(&tmp, e))?;
    std::fs::rename(&tmp, dir.join("evaluations.csv")).map_err(|e| err(dir, e))?;
    let tmp = dir.join("evaluations.parquet.tmp~");
    write_parquet(&mut df, &tmp).map_err(|e| err(&tmp, e))?;
    std::fs::rename(&tmp, dir.join("evaluations.parquet")).map_err(|e| err(dir, e))?;
    if let Some(i) = res.best {
        for m in 0..study.members.len() {
            write_atomic(
                &dir.join(study.member_file("best", m)),
                best_toml(study, m, &res.records[i])?.as_bytes(),
            )?;
        }
    }
    let summary =
        serde_json::to_string_pretty(&summary_json(study, res)).map_err(|e| err(dir, e))?;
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
        let (_, values) = study.design(&res.records[i].point);
        for (m, member) in study.members.iter().enumerate() {
            let mut best = study
                .member_vehicle(m, &res.records[i].point)
                .map_err(|e| err(&study.path, e))?;
            best.annotations.clone_from(&member.cfg.annotations);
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
            for (v, d) in study.variables.iter().zip(values.iter()) {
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

/// Sensitivity rankings by (response, method): (variable, index, secondary index).
type Rankings = BTreeMap<(String, String), Vec<(String, f64, f64)>>;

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

fn str_column(df: &DataFrame, name: &str) -> Vec<String> {
    df.column(name)
        .and_then(|c| c.cast(&DataType::String))
        .ok()
        .and_then(|c| {
            c.str()
                .ok()
                .map(|a| a.iter().map(|x| x.unwrap_or("").to_string()).collect())
        })
        .unwrap_or_else(|| vec![String::new(); df.height()])
}

/// Field `k` of a stored JSON object as text (empty when missing).
pub(crate) fn jstr(v: &serde_json::Value, k: &str) -> String {
    match v.get(k) {
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(serde_json::Value::Null) | None => String::new(),
        Some(x) => x.to_string(),
    }
}

/// Field `k` of a stored JSON object as a number (NaN when missing).
pub(crate) fn jnum(v: &serde_json::Value, k: &str) -> f64 {
    v.get(k)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or(f64::NAN)
}

/// Field `k` of a stored JSON object as a count ("–" when missing).
pub(crate) fn jcount(v: &serde_json::Value, k: &str) -> String {
    v.get(k)
        .and_then(serde_json::Value::as_u64)
        .map_or_else(|| "–".into(), |x| x.to_string())
}

fn stem_of(s: &str) -> String {
    s.replace(['.', ' ', '/', ':'], "_")
}

/// Builds `report.html` and `report.md` of a finished optimisation or DOE study folder from
/// its stored tables (`summary.json`, `evaluations.parquet`, `sensitivity.csv`, and the
/// baseline-against-best comparison in `comparison/`), rendering its figures beside them.
///
/// # Errors
/// A [`ReportError`] naming the missing or malformed file.
#[allow(clippy::too_many_lines)]
pub fn build(dir: &Path) -> Result<Doc, ReportError> {
    let sum: serde_json::Value = super::read_json(&dir.join("summary.json"))?;
    let df = super::read_parquet(&dir.join("evaluations.parquet"))?;
    let layout = sum.get("layout").cloned().unwrap_or_default();
    let list = |k: &str| {
        layout
            .get(k)
            .and_then(|v| v.as_array())
            .cloned()
            .unwrap_or_default()
    };
    let variables = list("variables");
    let objectives = list("objectives");
    let constraints = list("constraints");
    let responses: Vec<String> = list("responses")
        .iter()
        .filter_map(|v| v.as_str().map(str::to_string))
        .collect();
    let name = jstr(&sum, "study");
    let kind = jstr(&sum, "kind");
    let method = jstr(&sum, "method");
    let mut doc = Doc::new(format!(
        "{name}: {} study ({method})",
        if kind == "doe" {
            "design-of-experiments"
        } else {
            "optimisation"
        }
    ));
    let desc = jstr(&sum, "description");
    if !desc.is_empty() {
        doc.push(Block::Para(desc));
    }
    let count = |k: &str| jcount(&sum, k);
    doc.push(Block::Table {
        caption: "Run".into(),
        head: vec!["quantity".into(), "value".into()],
        rows: vec![
            vec!["method".into(), format!("`{method}`")],
            vec!["seed".into(), count("seed")],
            vec!["budget (evaluations)".into(), count("budget")],
            vec!["evaluations in the table".into(), count("evaluations")],
            vec!["simulated in this run".into(), count("simulated_this_run")],
            vec!["cache hits (repeated designs)".into(), count("cache_hits")],
            vec![
                "replayed from the journal (--resume)".into(),
                count("replayed_from_journal"),
            ],
            vec!["failed".into(), count("failures")],
            vec![
                "wall-clock time (s)".into(),
                num(jnum(&sum, "wall_time_s"), 2),
            ],
            vec![
                "evaluations per second".into(),
                num(jnum(&sum, "evaluations_per_s"), 1),
            ],
            vec!["threads".into(), count("threads")],
            vec![
                "model version".into(),
                format!("`{}`", jstr(&sum, "model_version")),
            ],
        ],
    });
    let goal_of = |o: &serde_json::Value| {
        let g = jstr(o, "goal");
        if g == "target" {
            format!("target {}", num(jnum(o, "target"), 4))
        } else {
            g
        }
    };
    if !objectives.is_empty() || !constraints.is_empty() {
        let mut rows: Vec<Vec<String>> = objectives
            .iter()
            .map(|o| {
                vec![
                    "objective".into(),
                    format!("`{}`", jstr(o, "metric")),
                    goal_of(o),
                    num(jnum(o, "weight"), 3),
                ]
            })
            .collect();
        rows.extend(constraints.iter().map(|c| {
            let lo = c.get("min").and_then(serde_json::Value::as_f64);
            let hi = c.get("max").cloned().unwrap_or_default();
            let hi = match hi {
                serde_json::Value::Number(n) => n.as_f64().map(|x| num(x, 4)),
                serde_json::Value::String(s) => Some(s),
                _ => None,
            };
            let bound = match (lo, hi) {
                (Some(a), Some(b)) => format!("{} ≤ value ≤ {b}", num(a, 4)),
                (Some(a), None) => format!("≥ {}", num(a, 4)),
                (None, Some(b)) => format!("≤ {b}"),
                (None, None) => "–".into(),
            };
            vec![
                "constraint".into(),
                format!("`{}`", jstr(c, "metric")),
                bound,
                "–".into(),
            ]
        }));
        doc.push(Block::Table {
            caption: "Objectives and constraints".into(),
            head: ["", "metric", "goal or bound", "weight"]
                .map(String::from)
                .to_vec(),
            rows,
        });
    }
    // Best against baseline.
    let best = sum.get("best").filter(|b| !b.is_null()).cloned();
    let base = sum.get("baseline").filter(|b| !b.is_null()).cloned();
    if let Some(b) = &best {
        let feasible = sum
            .get("best_feasible")
            .and_then(serde_json::Value::as_bool)
            != Some(false);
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
        let idx = b
            .get("index")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0);
        doc.push(Block::Para(format!(
            "Evaluation {idx}{}; `best.toml` in this folder is its vehicle file (`robosalmon simulate --vehicle best.toml` runs it).",
            if method == "nsga2" { ", the point of the Pareto front nearest the ideal point in scaled objectives" } else { "" }
        )));
        let val = |v: &serde_json::Value, sec: &str, k: &str| -> String {
            match v.get(sec).and_then(|d| d.get(k)) {
                Some(serde_json::Value::Number(n)) => num(n.as_f64().unwrap_or(f64::NAN), 4),
                Some(serde_json::Value::String(s)) => s.clone(),
                _ => "–".into(),
            }
        };
        let vnum = |v: &Option<serde_json::Value>, sec: &str, k: &str| {
            v.as_ref()
                .and_then(|v| v.get(sec))
                .and_then(|d| d.get(k))
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        let rows = variables
            .iter()
            .map(|v| {
                let n = jstr(v, "name");
                vec![
                    format!("`{n}`"),
                    base.as_ref()
                        .map_or_else(|| "–".into(), |x| val(x, "design", &n)),
                    val(b, "design", &n),
                ]
            })
            .collect();
        doc.push(Block::Table {
            caption: "Design variables".into(),
            head: ["variable", "baseline", "best"].map(String::from).to_vec(),
            rows,
        });
        let mut keys: Vec<String> = objectives.iter().map(|o| jstr(o, "metric")).collect();
        for c in &constraints {
            let m = jstr(c, "metric");
            if !keys.contains(&m) {
                keys.push(m);
            }
        }
        let rows = keys
            .iter()
            .map(|k| {
                let (x0, x1) = (vnum(&base, "metrics", k), vnum(&best, "metrics", k));
                vec![format!("`{k}`"), num(x0, 4), num(x1, 4), change(x0, x1, 4)]
            })
            .collect();
        doc.push(Block::Table {
            caption: "Objectives and constrained metrics".into(),
            head: ["metric", "baseline", "best", "best − baseline"]
                .map(String::from)
                .to_vec(),
            rows,
        });
    }
    // Figures from the evaluations table.
    doc.push(Block::Heading(2, "Figures".into()));
    let status = str_column(&df, "status");
    let first: Vec<usize> = (0..df.height())
        .filter(|&i| status[i] == "ok" || status[i] == "failed")
        .collect();
    let ok: Vec<usize> = (0..df.height()).filter(|&i| status[i] == "ok").collect();
    let best_flag = f64_column(&df, "best");
    let best_row = (0..df.height()).find(|&i| best_flag[i] > 0.5);
    let mut fig =
        |stem: String, svg: String, caption: String| doc.push(Block::Figure { stem, svg, caption });
    let e = |x: String| werr(dir, x);
    if kind != "doe" && method != "nsga2" {
        let x: Vec<f64> = f64_column(&df, "index").iter().map(|i| i + 1.0).collect();
        let cost = f64_column(&df, "cost");
        let mut b = f64::INFINITY;
        let running: Vec<f64> = cost
            .iter()
            .map(|&c| {
                if c < b {
                    b = c;
                }
                b
            })
            .collect();
        let svg = render(
            &Figure {
                title: &format!("{name}: convergence ({method})"),
                x_label: "evaluation",
                y_label: "cost (weighted, scaled objectives + penalty)",
                series: vec![
                    Series {
                        label: "each evaluation",
                        x: &x,
                        y: &cost,
                        dashed: false,
                        markers: true,
                        color: Some(0),
                    },
                    Series {
                        label: "best so far",
                        x: &x,
                        y: &running,
                        dashed: false,
                        markers: false,
                        color: Some(1),
                    },
                ],
                equal_aspect: false,
            },
            dir,
            "convergence",
        )
        .map_err(e)?;
        fig("convergence".into(), svg, "Cost of each evaluation (the weighted, scaled objectives plus the constraint penalty) and the best so far.".into());
    }
    if method == "nsga2" && objectives.len() >= 2 {
        let pareto = f64_column(&df, "pareto");
        let m: Vec<String> = objectives.iter().map(|o| jstr(o, "metric")).collect();
        let pairs: Vec<(usize, usize)> = if m.len() >= 3 {
            vec![(0, 1), (0, 2), (1, 2)]
        } else {
            vec![(0, 1)]
        };
        for (a, b) in pairs {
            let (ca, cb) = (f64_column(&df, &m[a]), f64_column(&df, &m[b]));
            let pick = |rows: &[usize], c: &[f64]| rows.iter().map(|&i| c[i]).collect::<Vec<f64>>();
            let mut front: Vec<usize> = (0..df.height()).filter(|&i| pareto[i] > 0.5).collect();
            front.sort_by(|&p, &q| ca[p].total_cmp(&ca[q]));
            let chosen: Vec<usize> = best_row.into_iter().collect();
            let (ax, ay, fx, fy, bx, by) = (
                pick(&ok, &ca),
                pick(&ok, &cb),
                pick(&front, &ca),
                pick(&front, &cb),
                pick(&chosen, &ca),
                pick(&chosen, &cb),
            );
            let stem = if (a, b) == (0, 1) {
                "pareto".to_string()
            } else {
                format!("pareto_{a}_{b}")
            };
            let svg = render(
                &Figure {
                    title: &format!("{name}: Pareto front"),
                    x_label: &m[a],
                    y_label: &m[b],
                    series: vec![
                        Series {
                            label: "evaluated",
                            x: &ax,
                            y: &ay,
                            dashed: false,
                            markers: true,
                            color: Some(0),
                        },
                        Series {
                            label: "Pareto front",
                            x: &fx,
                            y: &fy,
                            dashed: false,
                            markers: false,
                            color: Some(1),
                        },
                        Series {
                            label: "chosen compromise",
                            x: &bx,
                            y: &by,
                            dashed: false,
                            markers: true,
                            color: Some(2),
                        },
                    ],
                    equal_aspect: false,
                },
                dir,
                &stem,
            )
            .map_err(e)?;
            fig(stem, svg, format!("Feasible evaluations in `{}` against `{}`, the non-dominated front over all objectives (projected), and the chosen compromise (nearest the ideal point).", m[a], m[b]));
        }
    }
    // Parallel coordinates over the continuous variables and the objectives (DOE: responses).
    let cont: Vec<String> = variables
        .iter()
        .filter(|v| v.get("continuous").and_then(serde_json::Value::as_bool) == Some(true))
        .map(|v| jstr(v, "name"))
        .collect();
    let outs: Vec<String> = if kind == "doe" && !responses.is_empty() {
        responses.clone()
    } else {
        objectives.iter().map(|o| jstr(o, "metric")).collect()
    };
    if !cont.is_empty() && !outs.is_empty() && ok.len() >= 2 {
        let axes: Vec<String> = cont.iter().chain(&outs).cloned().collect();
        let cols: Vec<Vec<f64>> = axes.iter().map(|a| f64_column(&df, a)).collect();
        let rows: Vec<Vec<f64>> = ok
            .iter()
            .map(|&i| cols.iter().map(|c| c[i]).collect())
            .collect();
        let highlight = best_row.and_then(|b| ok.iter().position(|&i| i == b));
        let svg = render_parallel(
            &Parallel {
                title: &format!("{name}: parallel coordinates"),
                axes: &axes,
                rows: &rows,
                colour_by: cont.len(),
                highlight,
            },
            dir,
            "parallel_coordinates",
        )
        .map_err(e)?;
        fig("parallel_coordinates".into(), svg, format!("Every successful evaluation as a line across the variables and {}, each axis scaled to its range (labels: min and max); colour: `{}` (blue low, red high){}.", if kind == "doe" { "responses" } else { "objectives" }, outs[0], if highlight.is_some() { "; black: the chosen design" } else { "" }));
    }
    if kind == "doe" {
        for resp in &responses {
            let ys = f64_column(&df, resp);
            let yv: Vec<f64> = first.iter().map(|&i| ys[i]).collect();
            let xs: Vec<Vec<f64>> = cont
                .iter()
                .map(|v| {
                    let c = f64_column(&df, v);
                    first.iter().map(|&i| c[i]).collect()
                })
                .collect();
            let figs: Vec<Figure<'_>> = cont
                .iter()
                .zip(&xs)
                .map(|(v, x)| Figure {
                    title: v,
                    x_label: v,
                    y_label: resp,
                    series: vec![Series {
                        label: "",
                        x,
                        y: &yv,
                        dashed: false,
                        markers: true,
                        color: Some(0),
                    }],
                    equal_aspect: false,
                })
                .collect();
            if figs.is_empty() {
                continue;
            }
            let stem = format!("scatter_{}", stem_of(resp));
            let svg = render_panels(&format!("{resp} against each variable"), &figs, dir, &stem)
                .map_err(e)?;
            fig(
                stem,
                svg,
                format!("`{resp}` of every sampled design against each continuous variable."),
            );
        }
    }
    // Sensitivity.
    let sens = dir.join("sensitivity.csv");
    if sens.is_file() {
        let text = std::fs::read_to_string(&sens).map_err(|x| werr(&sens, x))?;
        let mut by: Rankings = BTreeMap::new();
        for line in text.lines().skip(1) {
            let c: Vec<&str> = line.split(',').collect();
            if c.len() >= 6 {
                by.entry((c[0].to_string(), c[1].to_string()))
                    .or_default()
                    .push((
                        c[3].to_string(),
                        c[4].parse().unwrap_or(f64::NAN),
                        c[5].parse().unwrap_or(f64::NAN),
                    ));
            }
        }
        for ((resp, how), rank) in &by {
            if how == "morris" {
                let pts: Vec<([f64; 1], [f64; 1], &str)> = rank
                    .iter()
                    .map(|(v, m, s)| ([*m], [*s], v.as_str()))
                    .collect();
                let series = pts
                    .iter()
                    .enumerate()
                    .map(|(k, (m, s, v))| Series {
                        label: v,
                        x: m,
                        y: s,
                        dashed: false,
                        markers: true,
                        color: Some(k),
                    })
                    .collect();
                let stem = format!("morris_{}", stem_of(resp));
                let svg = render(
                    &Figure {
                        title: &format!("Morris screening: {resp}"),
                        x_label: "μ* (mean |elementary effect|, response units per unit range)",
                        y_label: "σ (spread of effects: interaction or non-linearity)",
                        series,
                        equal_aspect: false,
                    },
                    dir,
                    &stem,
                )
                .map_err(e)?;
                fig(stem, svg, format!("Morris elementary effects of `{resp}`: far right, important; high, interacting or non-linear."));
            }
        }
        doc.push(Block::Heading(2, "Sensitivity".into()));
        for ((resp, how), rank) in &by {
            let (a, b) = if how == "morris" {
                ("μ*", "σ")
            } else {
                (
                    "standardised regression coefficient",
                    "R² of the linear fit",
                )
            };
            doc.push(Block::Table {
                caption: format!("`{resp}` ({how})"),
                head: vec!["rank".into(), "variable".into(), a.into(), b.into()],
                rows: rank
                    .iter()
                    .enumerate()
                    .map(|(k, (v, x, y))| {
                        vec![
                            (k + 1).to_string(),
                            format!("`{v}`"),
                            num(*x, 4),
                            num(*y, 4),
                        ]
                    })
                    .collect(),
            });
        }
    }
    compare::embed(
        dir,
        "Baseline against the best design, every manoeuvre",
        &mut doc,
    )?;
    doc.push(Block::Heading(2, "Files".into()));
    doc.push(Block::List(vec![
        "`study.toml`: the resolved study (re-running it reproduces this table); `baseline.toml`, `best.toml`: vehicle files".into(),
        "`evaluations.parquet` / `.csv`: one row per evaluation (design, metrics, objectives, violations, cost, Pareto and best flags); `journal.jsonl`: the durable log `--resume` replays".into(),
        "`summary.json`: counts, times, best and baseline, sensitivity; `sensitivity.csv`; `comparison/`: baseline and best through every manoeuvre".into(),
        "`robosalmon report` on this folder rebuilds this report from those tables".into(),
    ]));
    super::write_doc(dir, &doc)?;
    Ok(doc)
}
