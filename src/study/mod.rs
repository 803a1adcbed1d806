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
pub mod checks;
pub mod comparison;
pub mod job;
mod load;
pub mod spec;
pub mod suite;
pub mod summary;
pub mod uncertainty;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use crate::config::{VehicleConfig, MODEL_VERSION};
use crate::eval::{EvalError, Evaluator, Journal, Problem, Record, Scoring};
use crate::optim::{OptimError, Optimiser, Outcome, Point};
use crate::outdir::Output;
use crate::sim::Deadline;
pub mod design;
pub mod method;
mod problem;
mod results;
pub mod robust;

pub use design::{DesignSpace, DesignValue, Variable};
pub use method::{Method, SensitivityMethod, MAX_POPULATION};
pub use problem::VehicleProblem;
use results::sensitivity;
pub use results::{best_index, closest_to_targets, pareto, Sensitivity, StudyResult};
pub use spec::{SpecError, Study, StudyFile, StudyKind};

/// Errors of a study run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The study file.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The evaluator (abort policy, journal).
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The optimiser or DOE method refused its settings or was misused.
    #[error("optimiser: {0}")]
    Optim(#[from] OptimError),
    /// Writing the output folder.
    #[error("{path}: {message}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// What failed: the operating-system error, or why the study could not be serialised.
        message: String,
    },
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> StudyError + '_ {
    move |e| StudyError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Builds the study's method on its design space, from its initial point.
///
/// # Errors
/// Bad settings for this space, or a method that cannot handle it.
pub fn build_optimiser(study: &Study) -> Result<Box<dyn Optimiser>, OptimError> {
    study.method.build(
        &study.space(),
        &study.initial_point(),
        study.file.budget,
        study.file.seed,
    )
}

impl Study {
    /// Each variable's value at a point, as results show it.
    #[must_use]
    pub fn design(&self, p: &Point) -> Vec<DesignValue> {
        self.design_space.values(p)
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
        let spec = &self.members[m].cfg.spec;
        let design = self.design_space.assignments(m, p).map_err(|message| {
            crate::error::LoadError::Override {
                path: spec.path().to_path_buf(),
                assignment: self
                    .design(p)
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(" "),
                message,
            }
        })?;
        spec.build(&design)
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
            policy: self.file.on_failure.policies(),
            failure_penalty: self.file.failure_penalty.unwrap_or(0.0),
            constraint_penalty: self.file.constraint_penalty,
            multi_objective: self.method.is_multi_objective(),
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
        toml::to_string(&f).map_err(|e| e.to_string())
    }

    /// Fingerprint of the study and model: the journal belongs to exactly one.
    ///
    /// # Errors
    /// TOML serialisation.
    pub fn fingerprint(&self) -> Result<String, String> {
        let vehicles: Vec<String> = self.members.iter().map(|m| m.cfg.resolved_toml()).collect();
        let text = format!(
            "{MODEL_VERSION}\n{}\n{}",
            self.resolved_toml()?,
            vehicles.join("\n")
        );
        Ok(format!("{:016x}", crate::math::fnv1a(text.as_bytes())))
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

/// A [`Progress`] that reports nothing.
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
    let fingerprint = study.fingerprint().map_err(|message| StudyError::Io {
        path: output.dir().to_path_buf(),
        message,
    })?;
    let journal_path = output.dir().join("journal.jsonl");
    if opts.resume {
        // Every check that can refuse a resume (the folder's command, the journal's
        // fingerprint and every line of it) runs before anything in the folder changes, so a
        // refused resume leaves a finished output as it was.
        output.check_resumable().map_err(out_err)?;
        let r = Journal::open_resume(&journal_path, &fingerprint)
            .map_err(|m| StudyError::Eval(EvalError::Journal(m)))?;
        output.in_place(true).map_err(out_err)?;
        output.set_resumable();
        return Ok((r.journal, r.entries, r.dropped));
    }
    let out = &output.in_place(false).map_err(out_err)?;
    // The baseline vehicles beside the study, with data files copied so the folder is whole.
    for (k, m) in study.members.iter().enumerate() {
        let name = study.member_file("baseline", k);
        let table = study
            .member_file("propeller_table", k)
            .replace(".toml", ".csv");
        let (text, source) = m.cfg.portable_toml(Some(&table));
        if let Some(src) = source {
            let dst = out.join(&table);
            crate::defaults::copy(&src, &dst).map_err(io_err(&dst))?;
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
    let t_eval = Instant::now();
    let result = drive(opt.as_mut(), &mut ev, study.file.budget, progress);
    let evaluation_wall_s = t_eval.elapsed().as_secs_f64();
    progress.finish();
    result?;
    let records = ev.records().to_vec();
    let start = study.initial_point();
    let key = problem.key(&start);
    let baseline = match records.iter().find(|r| r.key == key) {
        Some(r) => r.clone(),
        None => {
            let t = Instant::now();
            let result = problem.evaluate(&start, study.file.time_limit_s.map(Deadline::after));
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
    let (pareto, best) = if study.method.is_multi_objective() {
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
        evaluation_wall_s,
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
