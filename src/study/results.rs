//! What a study run produced, and how it is read: the best record (feasibility first), the
//! evaluation closest to each target, the Pareto front and its compromise point, and the
//! sensitivity rankings of a design of experiments.

use super::method::SensitivityMethod;
use super::spec::{Study, StudyKind};
use crate::eval::{Counts, Record, Status};
use crate::optim::Point;

/// Sensitivity of one response to each variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// Name of the response metric ranked.
    pub response: String,
    /// Method: `morris` (μ*, σ) or `src` (standardised regression coefficient, R²).
    pub method: &'static str,
    /// (variable, primary index, secondary index) sorted by |primary|, largest first. For
    /// Morris: μ*, σ (in response units per unit-interval step); for SRC: SRC, R² of the fit.
    pub ranking: Vec<(String, f64, f64)>,
}

/// What a study run produced.
#[derive(Debug, Clone)]
pub struct StudyResult {
    /// Every evaluation in order.
    pub records: Vec<Record>,
    /// How the evaluations were answered (simulated, cache, journal) and how many failed.
    pub counts: Counts,
    /// Wall time of this run (s).
    pub wall_s: f64,
    /// Wall time of the evaluations alone (s): the ask/evaluate/tell loop, without the
    /// output folder's set-up, the baseline evaluated outside the budget and the summaries.
    pub evaluation_wall_s: f64,
    /// Summed evaluation time inside the simulation (s).
    pub busy_s: f64,
    /// Index of the best (or chosen compromise) design.
    pub best: Option<usize>,
    /// Indices of the Pareto front (multi-objective), in evaluation order.
    pub pareto: Vec<usize>,
    /// Sensitivity rankings (DOE).
    pub sensitivity: Vec<Sensitivity>,
    /// Threads that evaluated: the local pool's size, or the farm's threads in an MPI job.
    pub threads: usize,
    /// The baseline design (the study's starting point), evaluated once outside the budget
    /// unless the study evaluated it.
    pub baseline: Option<Record>,
    /// Things the user should know (a damaged journal line dropped on resume).
    pub notes: Vec<String>,
}

impl StudyResult {
    /// Whether the best design satisfies every constraint (`None` without a best design).
    /// When no design does, `best` is the least-violating one.
    #[must_use]
    pub fn best_feasible(&self) -> Option<bool> {
        self.best.map(|b| self.records[b].outcome.violation <= 0.0)
    }

    /// The number of failed evaluations when every evaluation failed, else `None`.
    #[must_use]
    pub fn all_failed(&self) -> Option<usize> {
        (!self.records.is_empty() && self.records.iter().all(|r| !is_ok(r)))
            .then_some(self.records.len())
    }
}

pub(super) fn is_ok(r: &Record) -> bool {
    matches!(r.status, Status::Ok)
}

/// The best record: feasibility first, then the (weighted) objective; ties by index.
#[must_use]
pub fn best_index(records: &[Record]) -> Option<usize> {
    records
        .iter()
        .filter(|r| is_ok(r) && r.cached_from.is_none())
        .fold(None::<&Record>, |best, r| match best {
            Some(b) if !r.outcome.better_than(&b.outcome) => Some(b),
            _ => Some(r),
        })
        .map(|r| r.index)
}

/// For each objective with a target: the evaluation whose metric came closest to it, and that
/// value (`None` when no evaluation succeeded). For a calibration this says what the search
/// could reach for each target on its own, inside the same bounds.
#[must_use]
pub fn closest_to_targets(study: &Study, records: &[Record]) -> Vec<Option<(usize, f64)>> {
    study
        .objectives
        .iter()
        .map(|o| {
            let target = o.target?;
            records
                .iter()
                .filter(|r| is_ok(r) && r.metrics[o.index].is_finite())
                .min_by(|a, b| {
                    let d = |r: &Record| (r.metrics[o.index] - target).abs();
                    d(a).total_cmp(&d(b)).then(a.index.cmp(&b.index))
                })
                .map(|r| (r.index, r.metrics[o.index]))
        })
        .collect()
}

/// Pareto front of the successful, first-time evaluations, and the compromise design: the
/// front point closest to the ideal point after scaling each objective to [0, 1] over the
/// front.
#[must_use]
pub fn pareto(records: &[Record]) -> (Vec<usize>, Option<usize>) {
    let rows: Vec<&Record> = records
        .iter()
        .filter(|r| is_ok(r) && r.cached_from.is_none())
        .collect();
    let objs: Vec<Vec<f64>> = rows.iter().map(|r| r.outcome.objectives.clone()).collect();
    let viol: Vec<f64> = rows.iter().map(|r| r.outcome.violation).collect();
    let front: Vec<usize> = crate::optim::pareto::pareto_front(&objs, &viol)
        .into_iter()
        .map(|i| rows[i].index)
        .collect();
    if front.is_empty() {
        return (front, None);
    }
    let m = records[front[0]].outcome.objectives.len();
    let (mut lo, mut hi) = (vec![f64::INFINITY; m], vec![f64::NEG_INFINITY; m]);
    for &i in &front {
        for (k, v) in records[i].outcome.objectives.iter().enumerate() {
            lo[k] = lo[k].min(*v);
            hi[k] = hi[k].max(*v);
        }
    }
    let dist = |i: usize| -> f64 {
        records[i]
            .outcome
            .objectives
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let span = hi[k] - lo[k];
                if span > 0.0 {
                    ((v - lo[k]) / span).powi(2)
                } else {
                    0.0
                }
            })
            .sum()
    };
    let best = front
        .iter()
        .copied()
        .fold(None::<(usize, f64)>, |acc, i| {
            let d = dist(i);
            match acc {
                Some((_, bd)) if bd <= d => acc,
                _ => Some((i, d)),
            }
        })
        .map(|x| x.0);
    (front, best)
}

pub(super) fn sensitivity(study: &Study, records: &[Record]) -> Vec<Sensitivity> {
    if study.kind != StudyKind::Doe {
        return Vec::new();
    }
    let names: Vec<String> = study
        .design_space
        .variables
        .iter()
        .filter(|v| v.is_continuous())
        .map(|v| v.name().to_string())
        .collect();
    if names.is_empty() {
        return Vec::new();
    }
    let mut out = Vec::new();
    for &ri in &study.responses {
        let y: Vec<f64> = records.iter().map(|r| r.metrics[ri]).collect();
        let morris = study.method.sensitivity() == Some(SensitivityMethod::Morris);
        let mut ranking: Vec<(String, f64, f64)> = if morris {
            let pts: Vec<Point> = records.iter().map(|r| r.point.clone()).collect();
            crate::optim::doe::morris_indices(names.len(), &pts, &y)
                .into_iter()
                .zip(&names)
                .map(|(m, n)| (n.clone(), m.mu_star, m.sigma))
                .collect()
        } else {
            let x: Vec<Vec<f64>> = records.iter().map(|r| r.point.unit.clone()).collect();
            match crate::optim::doe::standardised_regression_coefficients(&x, &y) {
                Some((src, r2)) => src
                    .into_iter()
                    .zip(&names)
                    .map(|(s, n)| (n.clone(), s, r2))
                    .collect(),
                None => continue,
            }
        };
        ranking.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        out.push(Sensitivity {
            response: study.metric_names[ri].clone(),
            method: if morris { "morris" } else { "src" },
            ranking,
        });
    }
    out
}
