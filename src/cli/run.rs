//! `robosalmon run`: the file's kind (see `robosalmon::study::job`) decides what runs — a
//! study (optimisation or DOE, with a progress bar and a journal), an identification, a
//! calibration suite (its studies one after the other) or a comparison — on this machine or
//! as one rank of an MPI job.

use std::path::{Path, PathBuf};

use robosalmon::display::{unit, value, Table, NOT_APPLICABLE};
use robosalmon::study::comparison;
use robosalmon::study::job::{Job, JobKind};
use robosalmon::study::suite::{MemberStatus, Suite};
use robosalmon::study::{self, RunOptions, Study};

use super::{claim, is_coordinator, out_of_range, Cluster, Verdict};
use super::{EXIT_ALL_FAILED, EXIT_INFEASIBLE};

/// The options of `robosalmon run`, and the MPI job this process is part of.
#[derive(Clone, Copy)]
pub struct RunArgs<'c> {
    /// Worker threads (0: all cores).
    pub jobs: usize,
    /// Whether to continue from the output folder's journal.
    pub resume: bool,
    /// Whether a finished or interrupted output in the folder may be replaced.
    pub replace: bool,
    /// An evaluation budget that replaces the study's.
    pub budget: Option<usize>,
    /// Identification: whether invalid data rows are dropped instead of failing.
    pub drop_invalid: bool,
    /// Whether a value outside its stated range is an error.
    pub strict: bool,
    /// The MPI job this process is a rank of (`None`: it runs alone).
    pub cluster: Option<&'c Cluster>,
}

/// The MPI job this process was started in, if any. Without the `mpi` feature, being started
/// as one of several ranks is an error (each would run the whole study).
pub fn join_cluster() -> anyhow::Result<Option<Cluster>> {
    #[cfg(feature = "mpi")]
    {
        Ok(Cluster::from_env()?)
    }
    #[cfg(not(feature = "mpi"))]
    {
        let n = robosalmon::eval::launched_ranks();
        if n > 1 {
            anyhow::bail!(
                "started as one of {n} MPI ranks, but this binary was built without MPI: rebuild with `cargo build --release --features mpi`"
            );
        }
        Ok(None)
    }
}

/// Threads of a worker rank: `--jobs`, else its share of the node's cores.
#[cfg(feature = "mpi")]
pub fn worker_threads(jobs: usize) -> usize {
    if jobs > 0 {
        jobs
    } else {
        Cluster::default_worker_threads()
    }
}

/// Progress bar on a terminal (stderr); nothing when stderr is not a terminal.
struct Bar(indicatif::ProgressBar);

impl robosalmon::study::Progress for Bar {
    fn start(&self, budget: usize) {
        self.0.set_length(budget as u64);
    }
    fn record(&self, _: &robosalmon::eval::Record, best: f64) {
        self.0.set_message(format!("best {best:.5}"));
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// Runs the file at `path` into `out` (default: the file's own), whatever its kind.
pub fn run(path: &Path, out: Option<PathBuf>, args: &RunArgs) -> anyhow::Result<()> {
    let job = Job::read(path)?;
    match job.kind {
        JobKind::Identification => super::identify::identify(path, out, args),
        JobKind::NextTest => {
            // A handful of simulations and one refit: rank 0 runs it alone.
            if args.cluster.is_some_and(|c| !is_coordinator(c)) {
                return Ok(());
            }
            super::next_test::next_test(path, out, args.jobs, super::existing(false, args.replace)?)
        }
        JobKind::Suite => suite(&Suite::parse(path, &job.text, out)?, args),
        JobKind::Comparison => {
            // A comparison is a handful of simulations: rank 0 runs it alone.
            if args.cluster.is_some_and(|c| !is_coordinator(c)) {
                return Ok(());
            }
            let mut loaded = comparison::load_file(path, &job.text)?;
            // A comparison's evaluations are the samples of its uncertain parameters.
            if let (Some(plan), Some(b)) = (loaded.plan.as_mut(), args.budget) {
                plan.uncertainty.samples = b.clamp(1, robosalmon::study::uncertainty::MAX_SAMPLES);
            }
            for e in &loaded.entries {
                out_of_range(args.strict, &e.cfg.warnings)?;
            }
            super::compare::comparison(
                out,
                loaded.out,
                super::existing(false, args.replace)?,
                &loaded.setup,
                &loaded.entries,
                &[path.to_path_buf()],
                loaded.plan.as_ref().map(|p| (p, args.jobs)),
            )
        }
        JobKind::Study => run_study(path, out, args),
    }
}

/// Runs a suite's studies one after the other, after checking that every one loads.
fn suite(suite: &Suite, args: &RunArgs) -> anyhow::Result<()> {
    // Check every member first, so a bad one stops the suite before anything runs, and
    // refuse before any member runs when one of them would replace a result.
    for s in &suite.studies {
        Study::load_with_budget(s, args.budget)?;
    }
    if !args.replace {
        for s in &suite.studies {
            let dir = suite.member_out(s);
            if let Some(h) = robosalmon::outdir::held(&dir)? {
                anyhow::bail!(
                    "{}: holds {} output of `{}` (suite member {}); nothing was changed: pass --replace to replace the suite's outputs, or pick another --out",
                    dir.display(),
                    if h.complete { "the finished" } else { "an unfinished" },
                    h.command,
                    s.display()
                );
            }
        }
    }
    // A member that finished without a feasible design (or whose evaluations all failed) does
    // not stop the others; the suite exits with the first such verdict. The index of the
    // members is written however the suite ends.
    let mut verdict: Option<anyhow::Error> = None;
    let mut statuses = vec![MemberStatus::NotRun; suite.studies.len()];
    let mut stopped: Option<anyhow::Error> = None;
    for (k, s) in suite.studies.iter().enumerate() {
        let member = RunArgs {
            resume: false,
            drop_invalid: false,
            ..*args
        };
        match run(s, Some(suite.member_out(s)), &member) {
            Ok(()) => statuses[k] = MemberStatus::Finished,
            Err(e) if e.downcast_ref::<Verdict>().is_some() => {
                statuses[k] = MemberStatus::Verdict(e.to_string());
                verdict.get_or_insert(e);
            }
            Err(e) => {
                statuses[k] = MemberStatus::Failed(
                    super::one_line(&e)
                        .trim_start_matches("error: ")
                        .to_string(),
                );
                stopped = Some(e);
                break;
            }
        }
    }
    if args.cluster.is_none_or(is_coordinator) {
        robosalmon::report::suite::write_index(suite, &statuses)?;
        println!(
            "suite {}: wrote {} (index.md, index.json)",
            suite.name,
            suite.out.join("index.html").display()
        );
    }
    match (stopped, verdict) {
        (Some(e), _) | (None, Some(e)) => Err(e),
        (None, None) => Ok(()),
    }
}

/// Runs an optimisation or DOE study, writes its outputs and prints its result; a worker rank
/// of an MPI job serves the coordinator's evaluations instead.
fn run_study(path: &Path, out: Option<PathBuf>, args: &RunArgs) -> anyhow::Result<()> {
    let RunArgs {
        jobs,
        resume,
        budget,
        ..
    } = *args;
    let study = Study::load_with_budget(path, budget)?;
    out_of_range(args.strict, &study.warnings)?;
    #[cfg(feature = "mpi")]
    let farm = match args.cluster {
        Some(c) if !c.is_coordinator() => {
            let problem = robosalmon::study::VehicleProblem::new(&study);
            c.serve(&problem, worker_threads(jobs), study.file.time_limit_s)?;
            return Ok(());
        }
        Some(c) => Some(c.farm()?),
        None => None,
    };
    let default = PathBuf::from(
        study
            .file
            .out
            .clone()
            .unwrap_or_else(|| format!("reports/{}", study.file.name)),
    );
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    bar.set_style(indicatif::ProgressStyle::with_template(
        "{spinner} {pos}/{len} evaluations [{elapsed_precise} < {eta}] {per_sec} {msg}",
    )?);
    let existing = super::existing(resume, args.replace)?;
    let mut output = claim(out, default, "run", &study.input_files(), existing)?;
    let out = output.dir().to_path_buf();
    let opts = RunOptions {
        threads: jobs,
        resume,
        #[cfg(feature = "mpi")]
        farm: farm.as_ref().map(|f| f as &dyn robosalmon::eval::Farm),
        #[cfg(not(feature = "mpi"))]
        farm: None,
    };
    let res = study::run(&study, &opts, &mut output, &Bar(bar));
    // Release the workers before writing the outputs (they have nothing more to do).
    #[cfg(feature = "mpi")]
    drop(farm);
    let res = res?;
    robosalmon::report::study::write_study(&out, &study, &res)?;
    output.finish()?;
    print!("{}", outcome(&study, &res, &out));
    verdict(&study, &res, &out)
}

/// What a finished study prints: its counts and speed, its best design against the baseline,
/// its sensitivities and notes.
fn outcome(study: &Study, res: &study::StudyResult, out: &Path) -> String {
    let c = res.counts;
    let mut s = format!(
        "{} ({}): {} evaluations ({} simulated, {} cache hits, {} from the journal, {} failed) in {:.1} s, {:.1} evaluations/s on {} threads\n",
        study.file.name,
        study.method,
        res.records.len(),
        c.evaluated,
        c.cache_hits,
        c.replayed,
        c.failed,
        res.wall_s,
        if res.wall_s > 0.0 { c.evaluated as f64 / res.wall_s } else { 0.0 },
        res.threads
    );
    if let Some(b) = res.best {
        let rec = &res.records[b];
        let values = study.design(&rec.point);
        if res.best_feasible() == Some(false) {
            s.push_str(&format!(
                "no feasible design; the least-violating (evaluation {b}, violation {:.4}):\n",
                rec.outcome.violation
            ));
        } else {
            s.push_str(&format!("best (evaluation {b}):\n"));
        }
        let base = res.baseline.as_ref();
        let base_values = base.map(|r| study.design(&r.point));
        let mut t = Table::new([
            "variable or objective".to_string(),
            "unit".into(),
            "baseline".into(),
            format!("best (evaluation {b})"),
        ]);
        for (k, (v, d)) in study.design_space.variables.iter().zip(&values).enumerate() {
            let b0 = base_values
                .as_ref()
                .map_or_else(|| NOT_APPLICABLE.to_string(), |x| shown(&x[k]));
            t.push([v.name().to_string(), unit(v.name()), b0, shown(d)]);
        }
        for o in &study.objectives {
            let b0 = base.map_or(f64::NAN, |r| r.metrics[o.index]);
            t.push([
                o.metric.clone(),
                unit(&o.metric),
                value(b0),
                value(rec.metrics[o.index]),
            ]);
        }
        s.push_str(&t.render("  "));
    }
    for sens in &res.sensitivity {
        s.push_str(&format!(
            "sensitivity of {} ({}):\n",
            sens.response, sens.method
        ));
        let (a, b) = if sens.method == "morris" {
            ("mu* (response units)", "sigma")
        } else {
            ("standardised regression coefficient", "R² of the fit")
        };
        let mut t = Table::new(["variable", a, b]);
        for (v, x, y) in &sens.ranking {
            t.push([v.clone(), value(*x), value(*y)]);
        }
        s.push_str(&t.render("  "));
    }
    for n in &res.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    for w in robosalmon::study::checks::warnings(study, res) {
        s.push_str(&format!("warning: {w}\n"));
    }
    s.push_str(&format!("wrote {}\n", out.display()));
    s
}

/// A design variable's value as the console shows it.
fn shown(d: &study::DesignValue) -> String {
    match d {
        study::DesignValue::Number(x) => value(*x),
        study::DesignValue::Label(l) => l.clone(),
    }
}

/// A finished study whose every evaluation failed, or that found no feasible design, is a
/// [`Verdict`] with its own exit code.
fn verdict(study: &Study, res: &study::StudyResult, out: &Path) -> anyhow::Result<()> {
    if let Some(n) = res.all_failed() {
        let first = res
            .records
            .iter()
            .find_map(|r| match &r.status {
                robosalmon::eval::Status::Failed(why) => Some(why.to_string()),
                robosalmon::eval::Status::Ok => None,
            })
            .unwrap_or_default();
        return Err(Verdict {
            code: EXIT_ALL_FAILED,
            message: format!(
                "{}: every evaluation failed ({n} of {n}; the first: {}); the reasons are in {}",
                study.file.name,
                robosalmon::error::shown(&first),
                out.join("evaluations.csv").display()
            ),
        }
        .into());
    }
    if res.best_feasible() == Some(false) {
        return Err(Verdict {
            code: EXIT_INFEASIBLE,
            message: format!(
                "{}: no feasible design: no evaluation satisfies every constraint; {} {} the least-violating design",
                study.file.name,
                (0..study.members.len())
                    .map(|m| out.join(study.member_file("best", m)).display().to_string())
                    .collect::<Vec<_>>()
                    .join(" and "),
                if study.members.len() > 1 { "hold" } else { "holds" }
            ),
        }
        .into());
    }
    Ok(())
}
