//! The parallel evaluator: it answers an optimiser's batch of points with outcomes.
//!
//! - **Parallel and deterministic.** New points of a batch are evaluated on a rayon pool; each
//!   evaluation is a pure function of its point, and outcomes go back in the batch's order, so
//!   the results are bit-identical for any thread count.
//! - **Durable.** Every evaluation is appended to a JSON-lines journal as soon as it finishes
//!   (one `write` per line, so a killed process loses nothing it completed; the file is synced
//!   to disk after every batch). A resumed study replays the journal: the optimiser asks the
//!   same points again (it is deterministic given its seed and what it is told) and is
//!   answered from the journal, so nothing completed is repeated.
//! - **Cached.** A point whose key (design and model version) was seen before is answered from
//!   the earlier evaluation and recorded as a cache hit. Duplicates inside one batch are
//!   resolved in batch order, so cache hits do not depend on timing either.
//! - **Honest about failures.** A failed evaluation (non-finite state, invalid design, time
//!   limit, a non-finite metric an objective needs) is recorded with its reason and scored by
//!   the study's declared [`FailurePolicy`].

pub mod failure;
pub mod journal;
#[cfg(feature = "mpi")]
pub mod mpi;

use std::collections::HashMap;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::optim::{Outcome, Point};
use crate::sim::Deadline;
pub use failure::{EvalFailure, FailureClass, FailurePolicies, FailurePolicy, OnFailure};
pub use journal::{Journal, JournalEntry};

/// What identifies a design for the cache and the journal: bit patterns, so two points are
/// the same design exactly when they decode to the same values. The model version is part
/// of the journal's fingerprint, not of each key.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct DesignKey(pub Vec<u64>);

impl DesignKey {
    /// The key of a point taken as it is: the bits of each coordinate, then each level.
    #[must_use]
    pub fn of_point(p: &Point) -> Self {
        Self(
            p.unit
                .iter()
                .map(|u| u.to_bits())
                .chain(p.level.iter().map(|&l| l as u64))
                .collect(),
        )
    }
}

impl std::fmt::Display for DesignKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let words: Vec<String> = self.0.iter().map(|w| format!("{w:016x}")).collect();
        f.write_str(&words.join(":"))
    }
}

/// What the evaluator evaluates: a point → named metrics.
pub trait Problem: Sync {
    /// Metric names, in the order [`Problem::evaluate`] returns them.
    fn metric_names(&self) -> &[String];
    /// The design a point stands for (cache and journal matching); by default the point's
    /// own bits.
    fn key(&self, point: &Point) -> DesignKey {
        DesignKey::of_point(point)
    }
    /// Evaluates one point, stopping with [`EvalFailure::TimeLimit`] once `deadline` has
    /// passed.
    ///
    /// # Errors
    /// Any failure of the design (invalid parameters, diverging simulation, time limit).
    fn evaluate(&self, point: &Point, deadline: Option<Deadline>) -> Result<Vec<f64>, EvalFailure>;
}

/// How many ranks the launcher (Open MPI's `mpirun`, Slurm's `srun`, a PMI launcher) started
/// this process among: 1 when it was started on its own.
#[must_use]
pub fn launched_ranks() -> usize {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"]
        .iter()
        .filter_map(|v| std::env::var(v).ok()?.parse::<usize>().ok())
        .max()
        .unwrap_or(1)
}

/// What `Farm::evaluate` reports for one point: its position in the batch, the result, and
/// the wall time of the evaluation (s).
pub type FarmResult = (usize, Result<Vec<f64>, EvalFailure>, f64);

/// Somewhere else to simulate new points: the worker ranks of an MPI job (`--features mpi`).
/// Without a farm the evaluator uses its own rayon pool. A farm must not change results: it
/// evaluates the same [`Problem`] on the same points, so only where and when differ.
pub trait Farm {
    /// Evaluates `points` (each with its position in the batch), calling `done` once per point
    /// on the calling thread as the results arrive, in any order.
    ///
    /// # Errors
    /// What `done` returns, or a transport failure.
    fn evaluate(
        &self,
        points: &[(usize, &Point)],
        done: &mut dyn FnMut(FarmResult) -> Result<(), EvalError>,
    ) -> Result<(), EvalError>;

    /// Threads evaluating in all (for the summary).
    fn threads(&self) -> usize;
}

/// Minimise `sign · weight · metric / scale`, or, with a target, `weight · ((metric −
/// target) / scale)²`.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    /// Target value (calibration to reported results).
    pub target: Option<f64>,
    /// Name of the metric the objective acts on (e.g. a manoeuvre metric key).
    pub metric: String,
    /// Index into the problem's metrics.
    pub index: usize,
    /// +1 minimise, −1 maximise.
    pub sign: f64,
    /// Weight in the weighted sum (single-objective methods).
    pub weight: f64,
    /// Typical magnitude of the metric, in its units: it divides the metric (or its distance to
    /// the target) so that objectives of different units can be summed.
    pub scale: f64,
}

/// Upper bound of a constraint.
#[derive(Debug, Clone, PartialEq)]
pub enum Bound {
    /// The same upper bound, in the metric's units, for every design.
    Fixed(f64),
    /// One value per level of categorical gene `gene` (a catalogue column).
    PerLevel {
        /// Index of the categorical gene whose level selects the bound.
        gene: usize,
        /// The upper bound for each level of that gene, in the metric's units.
        values: Vec<f64>,
    },
    /// The value of another metric (index into the problem's metrics): an ordering between two
    /// vehicles of a joint study, or two metrics of one.
    Metric(usize),
}

/// `min ≤ metric ≤ max`.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    /// Name of the constrained metric.
    pub metric: String,
    /// Index into the problem's metrics.
    pub index: usize,
    /// Lower bound on the metric, in its units; `None` for no lower bound.
    pub min: Option<f64>,
    /// Upper bound on the metric; `None` for no upper bound.
    pub max: Option<Bound>,
    /// Divides the distance outside the bounds, so a violation of 1 is one `scale` beyond them.
    pub scale: f64,
}

/// Turns metrics into an [`Outcome`].
#[derive(Debug, Clone, PartialEq)]
pub struct Scoring {
    /// The objectives, combined into one weighted sum unless `multi_objective` is set.
    pub objectives: Vec<Objective>,
    /// The constraints; their scaled violations are summed and penalised.
    pub constraints: Vec<Constraint>,
    /// Failure policy of each class of failure.
    pub policy: FailurePolicies,
    /// Cost under [`FailurePolicy::Penalty`].
    pub failure_penalty: f64,
    /// Penalty per unit violation in [`Outcome::penalised`].
    pub constraint_penalty: f64,
    /// True when the optimiser works on the objectives separately (NSGA-II); otherwise they
    /// are combined into one weighted sum.
    pub multi_objective: bool,
}

/// Result status of one evaluation.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// The evaluation succeeded and its metrics were scored.
    Ok,
    /// Failed, with the reason.
    Failed(EvalFailure),
}

impl Scoring {
    /// Scores an evaluation. Returns the status (a non-finite metric that an objective or
    /// constraint needs makes it a failure), the outcome, and each constraint's violation.
    #[must_use]
    pub fn score(
        &self,
        point: &Point,
        result: &Result<Vec<f64>, EvalFailure>,
    ) -> (Status, Outcome, Vec<f64>) {
        let n_obj = if self.multi_objective {
            self.objectives.len()
        } else {
            1
        };
        let fail = |reason: EvalFailure| {
            let outcome = match self.policy.of(&reason) {
                FailurePolicy::Penalty => Outcome {
                    objectives: vec![self.failure_penalty; n_obj],
                    violation: 0.0,
                    penalised: self.failure_penalty,
                },
                FailurePolicy::Worst | FailurePolicy::Abort => Outcome {
                    objectives: vec![f64::INFINITY; n_obj],
                    violation: f64::INFINITY,
                    penalised: f64::INFINITY,
                },
            };
            (
                Status::Failed(reason),
                outcome,
                vec![f64::NAN; self.constraints.len()],
            )
        };
        let m = match result {
            Ok(m) => m,
            Err(reason) => return fail(reason.clone()),
        };
        let needed = self
            .objectives
            .iter()
            .map(|o| (o.index, &o.metric))
            .chain(self.constraints.iter().map(|c| (c.index, &c.metric)));
        for (i, name) in needed {
            if !m[i].is_finite() {
                return fail(EvalFailure::MetricUndefined {
                    metric: name.clone(),
                    value: m[i].to_string(),
                });
            }
        }
        let terms: Vec<f64> = self
            .objectives
            .iter()
            .map(|o| match o.target {
                Some(t) => ((m[o.index] - t) / o.scale).powi(2),
                None => o.sign * m[o.index] / o.scale,
            })
            .collect();
        let objectives = if self.multi_objective {
            terms
        } else {
            vec![self
                .objectives
                .iter()
                .zip(&terms)
                .map(|(o, t)| o.weight * t)
                .sum()]
        };
        let violations: Vec<f64> = self
            .constraints
            .iter()
            .map(|c| {
                let x = m[c.index];
                let below = c.min.map_or(0.0, |lo| (lo - x).max(0.0));
                let above = match &c.max {
                    None => 0.0,
                    Some(Bound::Fixed(hi)) => (x - hi).max(0.0),
                    Some(Bound::PerLevel { gene, values }) => {
                        (x - values[point.level[*gene]]).max(0.0)
                    }
                    Some(Bound::Metric(j)) => (x - m[*j]).max(0.0),
                };
                (below + above) / c.scale
            })
            .collect();
        let violation: f64 = violations.iter().sum();
        let weighted: f64 = if self.multi_objective {
            self.objectives
                .iter()
                .zip(&objectives)
                .map(|(o, t)| o.weight * t)
                .sum()
        } else {
            objectives[0]
        };
        (
            Status::Ok,
            Outcome {
                objectives,
                violation,
                penalised: weighted + self.constraint_penalty * violation,
            },
            violations,
        )
    }
}

/// One evaluation as recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Position in the study (0-based).
    pub index: usize,
    /// Batch it was asked in.
    pub batch: usize,
    /// The design's key (bit patterns of its values), used for cache hits and resume.
    pub key: DesignKey,
    /// The point the optimiser asked for.
    pub point: Point,
    /// Whether the evaluation succeeded, or its failure with the reason.
    pub status: Status,
    /// Index of the evaluation this one was answered from (cache hit).
    pub cached_from: Option<usize>,
    /// Metric values (NaN where not available).
    pub metrics: Vec<f64>,
    /// Outcome told to the optimiser.
    pub outcome: Outcome,
    /// Violation of each constraint.
    pub violations: Vec<f64>,
    /// Wall time of the evaluation (s); 0 for cache hits.
    pub wall_s: f64,
    /// Answered from the journal of an earlier run (resume).
    pub replayed: bool,
}

/// Errors that stop the evaluator: an abort under the failure policy, or a journal,
/// thread-pool or transport failure.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// `on_failure = "abort"` and an evaluation failed.
    #[error("evaluation {index} failed and on_failure = \"abort\": {reason}")]
    Aborted {
        /// Position of the failed evaluation in the study (0-based).
        index: usize,
        /// The failure that triggered the abort, as printed.
        reason: String,
    },
    /// The journal could not be written, or does not match the study.
    #[error("{0}")]
    Journal(String),
}

/// How the evaluations of a study so far were answered: simulated, from the cache or from the
/// journal, and how many failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    /// Simulated in this run.
    pub evaluated: usize,
    /// Answered from the cache.
    pub cache_hits: usize,
    /// Answered from the journal of an earlier run.
    pub replayed: usize,
    /// Failures (any source).
    pub failed: usize,
}

/// The parallel, cached, journalled evaluator of a [`Problem`] (see the module docs).
pub struct Evaluator<'p, P: Problem> {
    problem: &'p P,
    scoring: Scoring,
    pool: rayon::ThreadPool,
    farm: Option<&'p dyn Farm>,
    time_limit_s: Option<f64>,
    records: Vec<Record>,
    cache: HashMap<DesignKey, usize>,
    journal: Option<Journal>,
    replay: HashMap<usize, JournalEntry>,
    batch: usize,
    counts: Counts,
    /// Wall time spent inside `Problem::evaluate`, summed over threads (s).
    pub busy_s: f64,
}

impl<'p, P: Problem> Evaluator<'p, P> {
    /// An evaluator on `threads` threads (0 = all cores).
    ///
    /// # Errors
    /// The thread pool cannot be built.
    pub fn new(problem: &'p P, scoring: Scoring, threads: usize) -> Result<Self, EvalError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| EvalError::Journal(format!("cannot start {threads} threads: {e}")))?;
        Ok(Self {
            problem,
            scoring,
            pool,
            farm: None,
            time_limit_s: None,
            records: Vec::new(),
            cache: HashMap::new(),
            journal: None,
            replay: HashMap::new(),
            batch: 0,
            counts: Counts::default(),
            busy_s: 0.0,
        })
    }

    /// Limits each evaluation's wall time (simulations stop with a time-limit failure).
    #[must_use]
    pub fn with_time_limit(mut self, limit_s: Option<f64>) -> Self {
        self.time_limit_s = limit_s;
        self
    }

    /// Simulates new points on `farm` instead of the local pool (which then stays idle).
    #[must_use]
    pub fn with_farm(mut self, farm: Option<&'p dyn Farm>) -> Self {
        self.farm = farm;
        self
    }

    /// Appends every evaluation to `journal`, answering the entries it already holds.
    #[must_use]
    pub fn with_journal(mut self, journal: Journal, replay: Vec<JournalEntry>) -> Self {
        self.replay = replay.into_iter().map(|e| (e.index, e)).collect();
        self.journal = Some(journal);
        self
    }

    /// Records so far, in evaluation order.
    #[must_use]
    pub fn records(&self) -> &[Record] {
        &self.records
    }

    /// How the evaluations so far were answered and how many failed.
    #[must_use]
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Evaluates a batch; `observer` sees each record as it completes (on worker threads).
    ///
    /// # Errors
    /// An abort under [`FailurePolicy::Abort`], a journal write error, or a journal entry
    /// that does not match the point asked (the study changed since the journal was written).
    pub fn evaluate(
        &mut self,
        points: Vec<Point>,
        observer: &(dyn Fn(&Record) + Sync),
    ) -> Result<Vec<Outcome>, EvalError> {
        let start = self.records.len();
        let batch = self.batch;
        self.batch += 1;
        // 1. Decide, in batch order, what answers each point.
        enum Source {
            Journal(Box<JournalEntry>),
            Cache(usize),
            New,
        }
        let keys: Vec<DesignKey> = points.iter().map(|p| self.problem.key(p)).collect();
        let mut sources = Vec::with_capacity(points.len());
        let mut first_in_batch: HashMap<&DesignKey, usize> = HashMap::new();
        for (j, key) in keys.iter().enumerate() {
            let index = start + j;
            if let Some(e) = self.replay.remove(&index) {
                if &e.key != key {
                    return Err(EvalError::Journal(format!(
                        "journal entry {index} is for design `{}`, but the study asks for `{key}`: \
                         the study or the model changed since the journal was written; run with --replace instead of --resume",
                        e.key
                    )));
                }
                sources.push(Source::Journal(Box::new(e)));
            } else if let Some(&i) = self.cache.get(key) {
                sources.push(Source::Cache(i));
            } else if let Some(&i) = first_in_batch.get(key) {
                sources.push(Source::Cache(i));
            } else {
                first_in_batch.insert(key, index);
                sources.push(Source::New);
            }
        }
        // 2. Evaluate the new points in parallel, journaling each as it completes.
        let problem = self.problem;
        let scoring = &self.scoring;
        let limit = self.time_limit_s;
        let journal = self.journal.as_ref();
        let new: Vec<usize> = sources
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s, Source::New))
            .map(|(j, _)| j)
            .collect();
        // One completed evaluation → its record, journaled and observed.
        let finish = |j: usize, result: Result<Vec<f64>, EvalFailure>, wall_s: f64| {
            let (status, outcome, violations) = scoring.score(&points[j], &result);
            let metrics = result.unwrap_or_else(|_| vec![f64::NAN; problem.metric_names().len()]);
            let rec = Record {
                index: start + j,
                batch,
                key: keys[j].clone(),
                point: points[j].clone(),
                status,
                cached_from: None,
                metrics,
                outcome,
                violations,
                wall_s,
                replayed: false,
            };
            if let Some(jr) = journal {
                jr.append(&JournalEntry::from_record(&rec))
                    .map_err(EvalError::Journal)?;
            }
            observer(&rec);
            Ok(rec)
        };
        let fresh: Vec<Result<Record, EvalError>> = if let Some(farm) = self.farm {
            let todo: Vec<(usize, &Point)> = new.iter().map(|&j| (j, &points[j])).collect();
            let mut got = Vec::with_capacity(new.len());
            farm.evaluate(&todo, &mut |(j, result, wall_s)| {
                got.push((j, finish(j, result, wall_s)?));
                Ok(())
            })?;
            // Back into the order of `new`, as the local pool returns them.
            got.sort_by_key(|(j, _)| *j);
            if got.len() != new.len() || got.iter().zip(&new).any(|((a, _), b)| a != b) {
                return Err(EvalError::Journal(
                    "the farm did not return every point of the batch exactly once".into(),
                ));
            }
            got.into_iter().map(|(_, r)| Ok(r)).collect()
        } else {
            self.pool.install(|| {
                // One task per point (no runs of points on one thread that another thread,
                // idle at the end of the batch, cannot take).
                new.par_iter()
                    .with_max_len(1)
                    .map(|&j| {
                        let t0 = Instant::now();
                        let result = problem.evaluate(&points[j], limit.map(Deadline::after));
                        finish(j, result, t0.elapsed().as_secs_f64())
                    })
                    .collect()
            })
        };
        let mut fresh_by_j: HashMap<usize, Record> = HashMap::new();
        for (j, r) in new.iter().zip(fresh) {
            let r = r?;
            self.busy_s += r.wall_s;
            fresh_by_j.insert(*j, r);
        }
        // 3. Assemble in batch order.
        let mut outcomes = Vec::with_capacity(points.len());
        for (j, source) in sources.into_iter().enumerate() {
            let index = start + j;
            let rec = match source {
                Source::New => {
                    self.counts.evaluated += 1;
                    fresh_by_j.remove(&j).ok_or_else(|| {
                        EvalError::Journal(format!("evaluation {index} went missing"))
                    })?
                }
                Source::Journal(e) => {
                    self.counts.replayed += 1;
                    let result = match &e.failure {
                        None => Ok(e.metrics()),
                        Some(f) => Err(f.clone()),
                    };
                    let (status, outcome, violations) = self.scoring.score(&points[j], &result);
                    let rec = Record {
                        index,
                        batch,
                        key: keys[j].clone(),
                        point: points[j].clone(),
                        status,
                        cached_from: e.from,
                        metrics: result
                            .unwrap_or_else(|_| vec![f64::NAN; self.problem.metric_names().len()]),
                        outcome,
                        violations,
                        wall_s: e.wall_s,
                        replayed: true,
                    };
                    observer(&rec);
                    rec
                }
                Source::Cache(i) => {
                    self.counts.cache_hits += 1;
                    // The source is an earlier batch or an earlier point of this one: either
                    // way it is already recorded.
                    let src =
                        self.records.get(i).cloned().ok_or_else(|| {
                            EvalError::Journal(format!("cache source {i} missing"))
                        })?;
                    let rec = Record {
                        index,
                        batch,
                        key: keys[j].clone(),
                        point: points[j].clone(),
                        cached_from: Some(src.cached_from.unwrap_or(src.index)),
                        wall_s: 0.0,
                        replayed: false,
                        ..src
                    };
                    if let Some(jr) = &self.journal {
                        jr.append(&JournalEntry::from_record(&rec))
                            .map_err(EvalError::Journal)?;
                    }
                    observer(&rec);
                    rec
                }
            };
            if matches!(rec.status, Status::Failed(_)) {
                self.counts.failed += 1;
            }
            self.cache.entry(rec.key.clone()).or_insert(index);
            outcomes.push(rec.outcome.clone());
            self.records.push(rec);
        }
        if let Some(jr) = &self.journal {
            jr.sync().map_err(EvalError::Journal)?;
        }
        if self.scoring.policy.any(FailurePolicy::Abort) {
            let policy = self.scoring.policy;
            let failed = self.records[start..].iter().find_map(|r| match &r.status {
                Status::Failed(f) if policy.of(f) == FailurePolicy::Abort => {
                    Some((r.index, f.to_string()))
                }
                _ => None,
            });
            if let Some((index, reason)) = failed {
                return Err(EvalError::Aborted { index, reason });
            }
        }
        Ok(outcomes)
    }
}
