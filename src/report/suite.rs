//! The index of a calibration suite's output folder: `index.md` and `index.html` (the suite's
//! report, linking each member's own report) and `index.json` (the same, for programs). Each
//! member study gets a row: its study file, its output folder, how it ended and its headline
//! result, read from the member's stored `summary.json`.

use std::path::Path;

use serde::Serialize;

use super::doc::{Block, Doc};
use super::{werr, ReportError};
use crate::display::value;
use crate::ident::IdentSummary;
use crate::study::suite::{MemberStatus, Suite};
use crate::study::summary::StudySummary;

/// One member of a suite as the index lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IndexEntry {
    /// The member's study file, as the suite resolved it.
    pub study: String,
    /// Its output folder, relative to the suite's folder.
    pub out: String,
    /// `finished`, `no result`, `failed` or `not run`.
    pub status: String,
    /// The verdict or error of a member that did not finish (`null` otherwise).
    pub message: Option<String>,
    /// The headline result: the best design's objectives (a study) or the fit's cost and
    /// reduced χ² (an identification); `null` when the member left no summary.
    pub headline: Option<String>,
}

/// `index.json`: the suite and its members, in the order they ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Index {
    /// The suite's name.
    pub suite: String,
    /// Its description.
    pub description: String,
    /// One entry per member study.
    pub members: Vec<IndexEntry>,
}

/// The headline of a member folder from its `summary.json`.
fn headline(dir: &Path) -> Option<String> {
    let p = dir.join("summary.json");
    if !p.is_file() {
        return None;
    }
    if let Ok(s) = super::read_json::<IdentSummary>(&p) {
        return Some(format!(
            "identification: cost {}, reduced χ² {}, {} parameters",
            value(s.cost),
            value(s.reduced_chi2),
            s.parameters.len()
        ));
    }
    let s: StudySummary = super::read_json(&p).ok()?;
    let Some(best) = &s.best else {
        return Some(format!(
            "{} evaluations ({} failed), no best design",
            s.evaluations, s.failures
        ));
    };
    let metric = |d: Option<&crate::study::summary::DesignSummary>, k: &str| {
        d.and_then(|d| d.metrics.get(k).copied().flatten())
            .unwrap_or(f64::NAN)
    };
    let objectives: Vec<String> = s
        .layout
        .objectives
        .iter()
        .map(|o| {
            let k = &o.metric;
            let target = o
                .target
                .map_or_else(String::new, |t| format!(", target {}", value(t)));
            format!(
                "`{k}` {} (baseline {}{target})",
                value(metric(Some(best), k)),
                value(metric(s.baseline.as_ref(), k))
            )
        })
        .collect();
    let feasible = if s.best_feasible == Some(false) {
        "least-violating design (none feasible)"
    } else {
        "best design"
    };
    Some(format!(
        "{feasible}, evaluation {} of {}: {}",
        best.index,
        s.evaluations,
        objectives.join("; ")
    ))
}

/// The index of `suite`, whose members ended as `statuses` (one per member, in order).
#[must_use]
pub fn index(suite: &Suite, statuses: &[MemberStatus]) -> Index {
    let members = suite
        .studies
        .iter()
        .zip(statuses)
        .map(|(study, status)| {
            let out = suite.member_out(study);
            let rel = out
                .strip_prefix(&suite.out)
                .unwrap_or(&out)
                .display()
                .to_string();
            IndexEntry {
                study: study.display().to_string(),
                out: rel,
                status: status.word().into(),
                message: status.message().map(String::from),
                headline: match status {
                    MemberStatus::NotRun | MemberStatus::Failed(_) => None,
                    _ => headline(&out),
                },
            }
        })
        .collect();
    Index {
        suite: suite.name.clone(),
        description: suite.description.clone(),
        members,
    }
}

/// The index as a report: a table of the members with links to their reports.
#[must_use]
pub fn doc(index: &Index) -> Doc {
    let mut d = Doc::new(format!("{}: calibration suite", index.suite));
    if !index.description.is_empty() {
        d.push(Block::Para(index.description.clone()));
    }
    d.push(Block::Para(format!(
        "{} member studies, run one after the other, each into its own folder here (its `report.html` / `report.md` is its full report). This index is also `index.json`.",
        index.members.len()
    )));
    let na = crate::display::NOT_APPLICABLE;
    d.push(Block::Table {
        caption: "Member studies".into(),
        head: ["study", "output folder", "status", "headline result"]
            .map(String::from)
            .to_vec(),
        rows: index
            .members
            .iter()
            .map(|m| {
                let status = match &m.message {
                    Some(why) => format!("{}: {why}", m.status),
                    None => m.status.clone(),
                };
                vec![
                    format!("`{}`", m.study),
                    format!("`{}/` (`{}/report.md`)", m.out, m.out),
                    status,
                    m.headline.clone().unwrap_or_else(|| na.to_string()),
                ]
            })
            .collect(),
    });
    d
}

/// Writes `index.md`, `index.html` and `index.json` into the suite's folder, each atomically.
///
/// # Errors
/// A [`ReportError`] naming the file.
pub fn write_index(suite: &Suite, statuses: &[MemberStatus]) -> Result<Index, ReportError> {
    let dir = &suite.out;
    std::fs::create_dir_all(dir).map_err(|e| werr(dir, e))?;
    let ix = index(suite, statuses);
    let d = doc(&ix);
    let json = serde_json::to_string_pretty(&ix).map_err(|e| werr(dir, e))? + "\n";
    super::write_files(
        dir,
        [
            ("index.md", d.markdown()),
            ("index.html", d.html()),
            ("index.json", json),
        ],
    )?;
    Ok(ix)
}
