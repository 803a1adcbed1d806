//! Studies: a study file ([`spec`]) drives an optimiser or sampler ([`crate::optim`]) through
//! the parallel evaluator ([`crate::eval`]) on the vehicle model, and leaves a folder with the
//! resolved study, the journal, and the results.
//!
//! `run` is the ask/tell loop: ask the method for a batch, let the evaluator answer it, tell
//! the method, until the method finishes or the budget is spent. Because every method is
//! deterministic given its seed and what it is told, and the evaluator answers in batch order,
//! a study gives the same evaluations for any thread count, and a resumed study replays its
//! journal to the exact point where it stopped.

pub mod catalogue;
pub mod comparison;
pub mod job;
pub mod spec;
pub mod suite;
pub mod summary;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use crate::config::{VehicleConfig, MODEL_VERSION};
use crate::eval::{Counts, EvalError, Evaluator, Journal, Problem, Record, Scoring, Status};
use crate::optim::argmin_adapter::{
    NelderMead, NelderMeadSettings, ParticleSwarm, ParticleSwarmSettings,
};
use crate::optim::de::{DeSettings, DifferentialEvolution};
use crate::optim::doe::{Grid, LatinHypercube, Morris, Sobol};
use crate::optim::enumerate::Enumerate;
use crate::optim::nsga2::{Nsga2, Nsga2Settings};
use crate::optim::{OptimError, Optimiser, Outcome, Point, Space};
use crate::outdir::Output;
pub use spec::{SpecError, Study, StudyFile, StudyKind, Variable};

/// Errors of a study run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The study file.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The evaluator (abort policy, journal).
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The method.
    #[error("optimiser: {0}")]
    Optim(#[from] OptimError),
    /// Writing the output folder.
    #[error("{path}: {message}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> StudyError + '_ {
    move |e| StudyError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn settings<T: serde::de::DeserializeOwned>(table: &toml::Table) -> Result<T, OptimError> {
    toml::Value::Table(table.clone())
        .try_into::<T>()
        .map_err(|e| {
            let reason = e.message().replace('\n', " ").trim().to_string();
            let key = reason.split('`').nth(1).unwrap_or("method").to_string();
            OptimError::BadSetting { key, reason }
        })
}

/// Settings of the DOE samplers.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SamplerSettings {
    /// Sobol': random digital shift.
    #[serde(default)]
    scramble: bool,
    /// Grid: points per real axis.
    #[serde(default)]
    points_per_axis: Option<usize>,
    /// Morris: grid levels.
    #[serde(default)]
    levels: Option<usize>,
}

/// Inner method of `enumerate`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct EnumerateSettings {
    inner: String,
    #[serde(default)]
    initial_step: Option<f64>,
    #[serde(default)]
    sd_tolerance: Option<f64>,
}

/// Largest population (or swarm) of a method: it is allocated before anything runs.
pub const MAX_POPULATION: usize = 100_000;

/// Builds the study's method from its settings.
///
/// # Errors
/// Bad settings for this space, or a method that cannot handle it.
pub fn build_optimiser(study: &Study) -> Result<Box<dyn Optimiser>, OptimError> {
    let space = study.space();
    let budget = study.file.budget;
    let seed = study.file.seed;
    let s = &study.settings;
    let initial = study.initial_point();
    let only_continuous = |method: &'static str| {
        if space.categorical.is_empty() {
            Ok(())
        } else {
            Err(OptimError::Unsupported {
                method,
                what: "categorical or catalogue variables".into(),
            })
        }
    };
    // A population is allocated (and its first generation asked) before anything runs.
    let cap = |key: &'static str, n: usize| -> Result<(), OptimError> {
        if n > MAX_POPULATION {
            return Err(OptimError::Setting {
                key,
                value: n.to_string(),
                reason: format!("at most {MAX_POPULATION}"),
            });
        }
        Ok(())
    };
    if budget > crate::error::limits::MAX_BUDGET {
        return Err(OptimError::Setting {
            key: "budget",
            value: budget.to_string(),
            reason: format!(
                "at most {} evaluations per run",
                crate::error::limits::MAX_BUDGET
            ),
        });
    }
    Ok(match study.method.as_str() {
        "nelder_mead" => Box::new(NelderMead::new(
            &space,
            &initial,
            &settings::<NelderMeadSettings>(s)?,
            budget,
        )?),
        "particle_swarm" => {
            let p = settings::<ParticleSwarmSettings>(s)?;
            cap("particles", p.particles)?;
            Box::new(ParticleSwarm::new(&space, &p, budget, seed)?)
        }
        "differential_evolution" => {
            let d = settings::<DeSettings>(s)?;
            cap("population", d.population)?;
            Box::new(DifferentialEvolution::new(space, d, budget, seed)?.with_initial(initial))
        }
        "nsga2" => {
            let d = settings::<Nsga2Settings>(s)?;
            cap("population", d.population)?;
            Box::new(Nsga2::new(space, d, budget, seed)?.with_initial(initial))
        }
        "enumerate" => {
            let e: EnumerateSettings = settings(s)?;
            if e.inner != "nelder_mead" {
                return Err(OptimError::Setting {
                    key: "inner",
                    value: e.inner,
                    reason: "the inner method of enumerate is nelder_mead".into(),
                });
            }
            let mut nm = NelderMeadSettings::default();
            if let Some(x) = e.initial_step {
                nm.initial_step = x;
            }
            if let Some(x) = e.sd_tolerance {
                nm.sd_tolerance = x;
            }
            let start = Point::continuous(initial.unit.clone());
            let factory = move |sub: &Space, b: usize| -> Result<Box<dyn Optimiser>, OptimError> {
                Ok(Box::new(NelderMead::new(sub, &start, &nm, b)?))
            };
            Box::new(Enumerate::new(&space, budget, &factory)?)
        }
        "latin_hypercube" => {
            let _: SamplerSettings = settings(s)?;
            Box::new(LatinHypercube::new(space, budget, seed)?)
        }
        "sobol" => {
            let x: SamplerSettings = settings(s)?;
            Box::new(Sobol::new(space, budget, seed, x.scramble)?)
        }
        "grid" => {
            let x: SamplerSettings = settings(s)?;
            let per = x.points_per_axis.unwrap_or(5);
            let size: usize = space
                .continuous
                .iter()
                .map(|c| match c {
                    crate::optim::Continuous::Real => per,
                    crate::optim::Continuous::Integer(k) => *k,
                })
                .chain(space.categorical.iter().copied())
                .try_fold(1usize, usize::checked_mul)
                .unwrap_or(usize::MAX);
            if size > budget {
                return Err(OptimError::Setting {
                    key: "budget",
                    value: budget.to_string(),
                    reason: if size == usize::MAX {
                        "the grid has more points than can be counted; lower points_per_axis".into()
                    } else {
                        format!(
                            "the grid has {size} points; raise the budget or lower points_per_axis"
                        )
                    },
                });
            }
            Box::new(Grid::new(space.clone(), per)?)
        }
        "morris" => {
            only_continuous("morris")?;
            let x: SamplerSettings = settings(s)?;
            let n = space.n_continuous();
            let trajectories = budget / (n + 1);
            if trajectories < 2 {
                return Err(OptimError::Setting {
                    key: "budget",
                    value: budget.to_string(),
                    reason: format!(
                        "Morris needs at least 2 trajectories of n + 1 = {} points",
                        n + 1
                    ),
                });
            }
            Box::new(Morris::new(
                space,
                trajectories,
                x.levels.unwrap_or(4),
                seed,
            )?)
        }
        other => {
            return Err(OptimError::Setting {
                key: "method",
                value: other.to_string(),
                reason: "unknown method".into(),
            })
        }
    })
}

/// A variable's value in a design.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignValue {
    /// Real or integer.
    Number(f64),
    /// A categorical value or catalogue level, as text.
    Label(String),
}

impl std::fmt::Display for DesignValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignValue::Number(x) => write!(f, "{x}"),
            DesignValue::Label(s) => write!(f, "{s}"),
        }
    }
}

impl Study {
    /// The design a point stands for: `key=value` overrides on the baseline, and each
    /// variable's value.
    #[must_use]
    pub fn design(&self, p: &Point) -> (Vec<String>, Vec<DesignValue>) {
        let (sets, values) = self.design_by_variable(p);
        (sets.into_iter().flatten().collect(), values)
    }

    /// The overrides of member `m` (index into `members`) for a point: each variable's
    /// overrides if it applies to that member and the member has the key.
    #[must_use]
    pub fn member_sets(&self, m: usize, p: &Point) -> Vec<String> {
        let (sets, _) = self.design_by_variable(p);
        let tree = &self.members[m].tree;
        sets.into_iter()
            .zip(&self.scopes)
            .filter(|(_, scope)| scope.is_none_or(|s| s == m))
            .flat_map(|(s, _)| s)
            .filter(|s| {
                s.split_once('=')
                    .is_some_and(|(k, _)| crate::provenance::value_at(tree, k).is_some())
            })
            .collect()
    }

    /// Overrides and value of each variable, in variable order.
    fn design_by_variable(&self, p: &Point) -> (Vec<Vec<String>>, Vec<DesignValue>) {
        let mut sets = Vec::new();
        let mut values = Vec::new();
        let (mut ci, mut ki) = (0, 0);
        for v in &self.variables {
            match v {
                Variable::Real {
                    key,
                    lower,
                    upper,
                    log,
                    ..
                } => {
                    let u = p.unit[ci].clamp(0.0, 1.0);
                    ci += 1;
                    let x = if *log {
                        lower * (upper / lower).powf(u)
                    } else {
                        lower + u * (upper - lower)
                    };
                    sets.push(vec![format!("{key}={}", spec::format_f64(x))]);
                    values.push(DesignValue::Number(x));
                }
                Variable::Integer {
                    key, lower, upper, ..
                } => {
                    let u = p.unit[ci].clamp(0.0, 1.0);
                    ci += 1;
                    let n = upper - lower + 1;
                    let x = lower + ((u * n as f64).floor() as i64).min(n - 1);
                    sets.push(vec![format!("{key}={x}")]);
                    values.push(DesignValue::Number(x as f64));
                }
                Variable::Categorical {
                    key, values: vals, ..
                } => {
                    let val = &vals[p.level[ki]];
                    ki += 1;
                    sets.push(vec![format!("{key}={val}")]);
                    values.push(DesignValue::Label(match val {
                        toml::Value::String(s) => s.clone(),
                        other => other.to_string(),
                    }));
                }
                Variable::Catalogue {
                    labels, sets: s, ..
                } => {
                    let l = p.level[ki];
                    ki += 1;
                    sets.push(
                        s[l].iter()
                            .map(|(k, x)| format!("{k}={}", spec::format_f64(*x)))
                            .collect(),
                    );
                    values.push(DesignValue::Label(labels[l].clone()));
                }
            }
        }
        (sets, values)
    }

    /// The vehicle of a design (the first vehicle of a study of several).
    ///
    /// # Errors
    /// An invalid design.
    pub fn vehicle(&self, p: &Point) -> Result<VehicleConfig, crate::error::LoadError> {
        self.member_vehicle(0, p)
    }

    /// Vehicle `m` of a design.
    ///
    /// # Errors
    /// An invalid design.
    pub fn member_vehicle(
        &self,
        m: usize,
        p: &Point,
    ) -> Result<VehicleConfig, crate::error::LoadError> {
        let member = &self.members[m];
        VehicleConfig::from_text(&member.cfg.path, &member.text, &self.member_sets(m, p))
    }

    /// Whether the study evaluates several vehicles together.
    #[must_use]
    pub fn is_joint(&self) -> bool {
        self.members.len() > 1
    }

    /// File name of member `m`'s vehicle in the output folder: `<stem>.toml` for a
    /// single-vehicle study, `<stem>_<label>.toml` for a joint one.
    #[must_use]
    pub fn member_file(&self, stem: &str, m: usize) -> String {
        if self.is_joint() {
            format!("{stem}_{}.toml", self.members[m].label)
        } else {
            format!("{stem}.toml")
        }
    }

    /// How outcomes are scored.
    #[must_use]
    pub fn scoring(&self) -> Scoring {
        Scoring {
            objectives: self.objectives.clone(),
            constraints: self.constraints.clone(),
            policy: self.file.on_failure,
            failure_penalty: self.file.failure_penalty.unwrap_or(0.0),
            constraint_penalty: self.file.constraint_penalty,
            multi_objective: self.method == "nsga2",
        }
    }

    /// The resolved study file as written into the output folder: every default filled in,
    /// and the vehicle and catalogues pointing at the copies beside it.
    ///
    /// # Errors
    /// TOML serialisation.
    pub fn resolved_toml(&self) -> Result<String, String> {
        let mut f = self.file.clone();
        if self.is_joint() {
            for (k, v) in f.vehicles.iter_mut().enumerate() {
                v.file = self.member_file("baseline", k);
                v.set.clear();
            }
        } else {
            f.vehicle = "baseline.toml".into();
        }
        f.set.clear();
        for v in &mut f.variables {
            if let Some(c) = &v.catalogue {
                v.catalogue = Path::new(c)
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned());
            }
        }
        let mut opt = self.settings.clone();
        opt.insert("method".into(), toml::Value::String(self.method.clone()));
        f.optimiser = opt;
        toml::to_string(&f).map_err(|e| e.to_string())
    }

    /// Fingerprint of the study and model: the journal belongs to exactly one.
    ///
    /// # Errors
    /// TOML serialisation.
    pub fn fingerprint(&self) -> Result<String, String> {
        let vehicles: Vec<&str> = self.members.iter().map(|m| m.text.as_str()).collect();
        let text = format!(
            "{MODEL_VERSION}\n{}\n{}",
            self.resolved_toml()?,
            vehicles.join("\n")
        );
        Ok(format!("{:016x}", fnv1a(text.as_bytes())))
    }
}

/// FNV-1a, 64 bit: a stable hash (std's hasher is not stable across releases).
#[must_use]
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The vehicle model as an evaluator [`Problem`].
pub struct VehicleProblem<'s> {
    study: &'s Study,
}

impl<'s> VehicleProblem<'s> {
    /// Wraps a study.
    #[must_use]
    pub fn new(study: &'s Study) -> Self {
        Self { study }
    }
}

impl Problem for VehicleProblem<'_> {
    fn metric_names(&self) -> &[String] {
        &self.study.metric_names
    }

    fn key(&self, p: &Point) -> String {
        let (sets, _) = self.study.design(p);
        format!("{MODEL_VERSION}|{}", sets.join(";"))
    }

    fn evaluate(&self, p: &Point) -> Result<Vec<f64>, String> {
        let mut out = Vec::with_capacity(self.study.metric_names.len());
        for (k, member) in self.study.members.iter().enumerate() {
            let who = if self.study.is_joint() {
                format!("{}: ", member.label)
            } else {
                String::new()
            };
            let cfg = self
                .study
                .member_vehicle(k, p)
                .map_err(|e| format!("{who}invalid design: {e}"))?;
            for &m in &self.study.maneuvers {
                let (metrics, _) = cfg.run(m).map_err(|e| format!("{who}{}: {e}", m.name()))?;
                out.extend(metrics.list().into_iter().map(|(_, v)| v));
            }
        }
        Ok(out)
    }
}

/// Receives progress; the binary draws a bar, tests and library users pass [`NoProgress`].
pub trait Progress: Sync {
    /// The study starts with this budget.
    fn start(&self, budget: usize);
    /// One evaluation finished; `best` is the best penalised cost so far.
    fn record(&self, record: &Record, best: f64);
    /// The study ended.
    fn finish(&self);
}

/// Silence.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: usize) {}
    fn record(&self, _: &Record, _: f64) {}
    fn finish(&self) {}
}

/// Options of [`run`].
#[derive(Clone)]
pub struct RunOptions<'a> {
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Continue from the folder's journal.
    pub resume: bool,
    /// Evaluate elsewhere (the worker ranks of an MPI job) instead of on local threads.
    pub farm: Option<&'a dyn crate::eval::Farm>,
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("threads", &self.threads)
            .field("resume", &self.resume)
            .field("farm", &self.farm.map(|x| x.threads()))
            .finish()
    }
}

/// Sensitivity of one response to each variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// Response metric.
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
    /// Counters.
    pub counts: Counts,
    /// Wall time of this run (s).
    pub wall_s: f64,
    /// Summed evaluation time inside the simulation (s).
    pub busy_s: f64,
    /// Index of the best (or chosen compromise) design.
    pub best: Option<usize>,
    /// Indices of the Pareto front (multi-objective), in evaluation order.
    pub pareto: Vec<usize>,
    /// Sensitivity rankings (DOE).
    pub sensitivity: Vec<Sensitivity>,
    /// Threads used.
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

impl Study {
    /// Every file the study reads: the study file, the baseline vehicle (and its propeller
    /// table) and the catalogues. An output folder must not hold any of them.
    #[must_use]
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut v = vec![self.path.clone()];
        for m in &self.members {
            v.extend(crate::outdir::vehicle_inputs(&m.cfg));
        }
        v.extend(self.catalogues.iter().cloned());
        v
    }
}

fn is_ok(r: &Record) -> bool {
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
    let front: Vec<usize> = crate::optim::nsga2::pareto_front(&objs, &viol)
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

fn sensitivity(study: &Study, records: &[Record]) -> Vec<Sensitivity> {
    if study.kind != StudyKind::Doe {
        return Vec::new();
    }
    let names: Vec<String> = study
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
        let mut ranking: Vec<(String, f64, f64)> = if study.method == "morris" {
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
            method: if study.method == "morris" {
                "morris"
            } else {
                "src"
            },
            ranking,
        });
    }
    out
}

/// What preparing the output folder produced.
type Prepared = (
    Journal,
    Vec<crate::eval::JournalEntry>,
    Option<(usize, String)>,
);

/// Prepares the output folder (claimed by the caller): a fresh run moves the previous output
/// aside and writes the resolved study, baseline vehicle, catalogues and the journal's header;
/// a resumed run opens the journal.
fn prepare(study: &Study, opts: &RunOptions, output: &mut Output) -> Result<Prepared, StudyError> {
    let out = &output.in_place(opts.resume).map_err(out_err)?;
    let fingerprint = study.fingerprint().map_err(|message| StudyError::Io {
        path: out.clone(),
        message,
    })?;
    let journal_path = out.join("journal.jsonl");
    if opts.resume {
        let r = Journal::open_resume(&journal_path, &fingerprint)
            .map_err(|m| StudyError::Eval(EvalError::Journal(m)))?;
        output.set_resumable();
        return Ok((r.journal, r.entries, r.dropped));
    }
    // The baseline vehicles beside the study, with data files copied so the folder is whole.
    for (k, m) in study.members.iter().enumerate() {
        let name = study.member_file("baseline", k);
        let table = study
            .member_file("propeller_table", k)
            .replace(".toml", ".csv");
        let (text, source) = m.cfg.portable_toml(Some(&table));
        if let Some(src) = source {
            let dst = out.join(&table);
            std::fs::copy(&src, &dst).map_err(io_err(&dst))?;
        }
        let head = format!(
            "# Baseline vehicle{} of study `{}` (study overrides applied, defaults filled in).\n",
            if m.label.is_empty() {
                String::new()
            } else {
                format!(" `{}`", m.label)
            },
            study.file.name
        );
        write_atomic(&out.join(name), (head + &text).as_bytes())?;
    }
    for c in &study.catalogues {
        if let Some(name) = c.file_name() {
            std::fs::copy(c, out.join(name)).map_err(io_err(c))?;
        }
    }
    let resolved = study.resolved_toml().map_err(|message| StudyError::Io {
        path: out.clone(),
        message,
    })?;
    write_atomic(
        &out.join("study.toml"),
        format!(
            "# Resolved study: every default filled in. `robosalmon run` on this file repeats the run.\n{resolved}"
        )
        .as_bytes(),
    )?;
    let j = Journal::create(&journal_path, &fingerprint)
        .map_err(|m| StudyError::Eval(EvalError::Journal(m)))?;
    // From here on an interrupted run can be resumed: a failure keeps it (unless it replaced
    // a previous output, which is then put back).
    output.set_resumable();
    Ok((j, Vec::new(), None))
}

fn out_err(e: crate::outdir::OutError) -> StudyError {
    StudyError::Io {
        path: e.path,
        message: e.message,
    }
}

/// Writes a file through a temporary file and a rename, so it is never half-written.
///
/// # Errors
/// I/O.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    let tmp = path.with_extension("tmp~");
    std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Runs a study: the ask/tell loop over the parallel evaluator.
///
/// # Errors
/// [`StudyError`]: the output folder, the journal, an abort, or the method.
pub fn run(
    study: &Study,
    opts: &RunOptions,
    output: &mut Output,
    progress: &dyn Progress,
) -> Result<StudyResult, StudyError> {
    let t0 = Instant::now();
    let mut opt = build_optimiser(study)?;
    let (journal, replay, dropped) = prepare(study, opts, output)?;
    let mut notes = Vec::new();
    if let Some((line, why)) = dropped {
        notes.push(format!(
            "dropped the damaged last line {line} of {} ({why}); its evaluation is run again",
            output.dir().join("journal.jsonl").display()
        ));
    }
    let problem = VehicleProblem::new(study);
    let threads = if opts.threads == 0 {
        std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
    } else {
        opts.threads
    };
    let threads = opts.farm.map_or(threads, |f| f.threads());
    let mut ev = Evaluator::new(
        &problem,
        study.scoring(),
        if opts.farm.is_some() { 1 } else { threads },
    )?
    .with_time_limit(study.file.time_limit_s)
    .with_farm(opts.farm)
    .with_journal(journal, replay);
    let result = drive(opt.as_mut(), &mut ev, study.file.budget, progress);
    progress.finish();
    result?;
    let records = ev.records().to_vec();
    let start = study.initial_point();
    let key = problem.key(&start);
    let baseline = match records.iter().find(|r| r.key == key) {
        Some(r) => r.clone(),
        None => {
            let t = Instant::now();
            let result = problem.evaluate(&start);
            let (status, outcome, violations) = study.scoring().score(&start, &result);
            Record {
                index: usize::MAX,
                batch: 0,
                key,
                point: start,
                status,
                cached_from: None,
                metrics: result.unwrap_or_else(|_| vec![f64::NAN; study.metric_names.len()]),
                outcome,
                violations,
                wall_s: t.elapsed().as_secs_f64(),
                replayed: false,
            }
        }
    };
    let (pareto, best) = if study.method == "nsga2" {
        pareto(&records)
    } else {
        (Vec::new(), best_index(&records))
    };
    // A DOE without objectives has no "best".
    let best = best.filter(|_| !study.objectives.is_empty());
    Ok(StudyResult {
        sensitivity: sensitivity(study, &records),
        counts: ev.counts(),
        busy_s: ev.busy_s,
        records,
        wall_s: t0.elapsed().as_secs_f64(),
        best,
        pareto,
        threads,
        baseline: Some(baseline),
        notes,
    })
}

/// The ask/tell loop on any problem (also used by tests on analytic functions).
///
/// # Errors
/// The evaluator or the method.
pub fn drive<P: Problem>(
    opt: &mut dyn Optimiser,
    ev: &mut Evaluator<'_, P>,
    budget: usize,
    progress: &dyn Progress,
) -> Result<(), StudyError> {
    progress.start(budget);
    let best = Mutex::new(f64::INFINITY);
    let observer = |r: &Record| {
        let b = {
            let mut b = best
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if r.outcome.penalised < *b {
                *b = r.outcome.penalised;
            }
            *b
        };
        progress.record(r, b);
    };
    loop {
        let done = ev.records().len();
        if done >= budget {
            break;
        }
        let mut points = opt.ask()?;
        if points.is_empty() {
            break;
        }
        points.truncate(budget - done);
        let n = points.len();
        let outcomes: Vec<Outcome> = ev.evaluate(points, &observer)?;
        if outcomes.len() == n {
            opt.tell(&outcomes)?;
        }
    }
    Ok(())
}
