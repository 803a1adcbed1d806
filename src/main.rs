//! `robosalmon`: the command-line interface (thin; all logic lives in the library).
#![allow(clippy::print_stdout)] // the binary is the one place that prints

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use robosalmon::config::VehicleConfig;
use robosalmon::error::limits;
use robosalmon::maneuver::Maneuver;
use robosalmon::outdir::{vehicle_inputs, Output};

#[cfg(feature = "mpi")]
use robosalmon::eval::mpi::Cluster;

/// Without the `mpi` feature there is never a cluster (the type has no values).
#[cfg(not(feature = "mpi"))]
enum Cluster {}

#[derive(Parser)]
#[command(
    version,
    about = "Design optimisation and identification for biomimetic (tendon-drive fish) and propeller underwater vehicles"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
    /// Refuse any value outside its stated physical range (default: a warning line each).
    #[arg(long, global = true)]
    strict: bool,
}

#[derive(Subcommand)]
enum Cmd {
    /// Simulate one manoeuvre of one vehicle and write metrics, trajectory and plots.
    Simulate {
        /// `tendon`, `propeller` (the shipped defaults) or a vehicle file.
        #[arg(long)]
        vehicle: String,
        /// The manoeuvre.
        #[arg(long, value_enum)]
        maneuver: Maneuver,
        /// Override a value of the vehicle file: `--set hull.mass_kg=7.5` (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        sets: Vec<String>,
        /// Output folder (default `reports/simulate-<vehicle>-<maneuver>/`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a study file: optimisation or design of experiments, in parallel, with a journal.
    Run {
        /// The study file (TOML).
        study: PathBuf,
        /// Output folder (default: the study's `out`, else `reports/<name>/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = jobs_arg, allow_hyphen_values = true)]
        jobs: usize,
        /// Continue from the output folder's journal (after a crash or a kill).
        #[arg(long)]
        resume: bool,
        /// Override the study's evaluation budget (quick checks).
        #[arg(long, value_parser = budget_arg, allow_hyphen_values = true)]
        budget: Option<usize>,
        /// Identification: drop invalid data rows (and report how many) instead of failing.
        #[arg(long)]
        drop_invalid: bool,
    },
    /// Make labelled synthetic tank-test runs from a stated parameter set, with seeded noise.
    Synth {
        /// `tendon` or a tendon vehicle file: the "true" vehicle.
        #[arg(long, default_value = "tendon")]
        vehicle: String,
        /// Override a value of the true vehicle (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        sets: Vec<String>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Multiplier of the default noise levels (0 = noise-free).
        #[arg(long, default_value_t = 1.0, value_parser = noise_arg, allow_hyphen_values = true)]
        noise: f64,
    },
    /// Compare vehicle files through the manoeuvres: figures, metrics and parameters in
    /// `report.html` and `report.md`.
    Compare {
        /// Vehicle files (or `tendon`, `propeller`), two or more for a comparison.
        #[arg(required = true, num_args = 1..)]
        vehicles: Vec<String>,
        /// Labels, one per vehicle (default: the file stems).
        #[arg(long, value_delimiter = ',')]
        labels: Vec<String>,
        /// Manoeuvres (default: all four).
        #[arg(long, value_enum, value_delimiter = ',')]
        maneuvers: Vec<Maneuver>,
        /// Show the Seed's numbers and findings beside the model's.
        #[arg(long)]
        seed_reference: bool,
        /// Output folder (default `reports/compare-<stems>/`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Rebuild `report.html` and `report.md` of a finished output folder from its stored
    /// tables, without simulating.
    Report {
        /// The output folder of `run`, `compare` or a comparison file.
        dir: PathBuf,
    },
    /// Run every manoeuvre of both default vehicles and print the results beside the Seed's:
    /// each of its numbers reached or not (with the best reachable inside the ranges), each of
    /// its orderings holding or not.
    SeedCheck,
    /// Real-time factor of each manoeuvre on one core.
    Bench {
        /// Repetitions per manoeuvre (the median is reported).
        #[arg(long, default_value_t = 20, value_parser = repeat_arg, allow_hyphen_values = true)]
        repeat: usize,
    },
}

/// An integer argument in `[lo, hi]`.
fn bounded(s: &str, lo: usize, hi: usize, what: &str) -> Result<usize, String> {
    let n: usize = s.trim().parse().map_err(|_| {
        format!(
            "`{}` is not a whole number; {what} must lie in [{lo}, {hi}]",
            robosalmon::error::shown(s)
        )
    })?;
    if (lo..=hi).contains(&n) {
        Ok(n)
    } else {
        Err(format!("{n}: {what} must lie in [{lo}, {hi}]"))
    }
}

fn budget_arg(s: &str) -> Result<usize, String> {
    bounded(s, 1, limits::MAX_BUDGET, "the budget (evaluations)")
}

fn jobs_arg(s: &str) -> Result<usize, String> {
    bounded(
        s,
        0,
        limits::MAX_JOBS,
        "the number of threads (0 = all cores)",
    )
}

fn repeat_arg(s: &str) -> Result<usize, String> {
    bounded(s, 1, 10_000, "the repetitions")
}

fn noise_arg(s: &str) -> Result<f64, String> {
    let x: f64 = s.trim().parse().map_err(|_| {
        format!(
            "`{}` is not a number; the noise multiplier must lie in [0, 100]",
            robosalmon::error::shown(s)
        )
    })?;
    if (0.0..=100.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{x}: the noise multiplier must be a finite number in [0, 100]"
        ))
    }
}

/// A run that finished but whose result is not a success: the exit code says which
/// (README, "Exit codes").
#[derive(Debug)]
struct Verdict {
    code: u8,
    message: String,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Verdict {}

/// Exit code: the study finished, but no design satisfies its constraints.
const EXIT_INFEASIBLE: u8 = 3;
/// Exit code: the study finished, but every evaluation failed.
const EXIT_ALL_FAILED: u8 = 4;

/// Claims an output folder (see `robosalmon::outdir`) and tells the user when a stale lock
/// was taken over.
fn claim(dir: &Path, command: &str, inputs: &[PathBuf]) -> anyhow::Result<Output> {
    let out = Output::claim(dir, command, inputs)?;
    if let Some(note) = out.took_over() {
        eprintln!(
            "{}",
            robosalmon::error::one_line(&format!("note: {}: {note}", dir.display()))
        );
    }
    Ok(out)
}

fn vehicle_label(arg: &str) -> String {
    std::path::Path::new(arg)
        .file_stem()
        .map_or_else(|| arg.to_string(), |s| s.to_string_lossy().into_owned())
}

/// Values outside their stated ranges: one warning line each on stderr, or under `--strict`
/// an error naming the first.
fn out_of_range(strict: bool, warnings: &[String]) -> anyhow::Result<()> {
    match warnings.first() {
        Some(first) if strict => anyhow::bail!(
            "--strict: {first}{}",
            if warnings.len() > 1 {
                format!(" (and {} more)", warnings.len() - 1)
            } else {
                String::new()
            }
        ),
        _ => {
            for w in warnings {
                eprintln!("warning: {w}");
            }
            Ok(())
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let strict = cli.strict;
    match cli.cmd {
        Cmd::Simulate {
            vehicle,
            maneuver,
            sets,
            out,
        } => {
            let cfg = VehicleConfig::load(&vehicle, &sets)?;
            out_of_range(strict, &cfg.warnings)?;
            let dir = out.unwrap_or_else(|| {
                PathBuf::from(format!(
                    "reports/simulate-{}-{}",
                    vehicle_label(&vehicle),
                    maneuver.name()
                ))
            });
            let mut output = claim(&dir, "simulate", &vehicle_inputs(&cfg))?;
            let (metrics, traj) = cfg
                .run(maneuver)
                .map_err(|e| anyhow::anyhow!("{}: {e}", cfg.path.display()))?;
            let staging = output.staging()?;
            robosalmon::report::write_simulation(&staging, &cfg, maneuver, &metrics, &traj)?;
            output.commit()?;
            let mut s = format!("{} — {}\n", cfg.name, maneuver.name());
            for (k, v) in metrics.list() {
                s.push_str(&format!("  {k:<28} {v:>12.4}\n"));
            }
            s.push_str(&format!("wrote {}\n", dir.display()));
            print!("{s}");
            Ok(())
        }
        Cmd::Run {
            study,
            out,
            jobs,
            resume,
            budget,
            drop_invalid,
        } => {
            #[cfg(feature = "mpi")]
            let cluster = Cluster::from_env()?;
            #[cfg(not(feature = "mpi"))]
            let cluster: Option<Cluster> = {
                let n = robosalmon::eval::launched_ranks();
                if n > 1 {
                    anyhow::bail!(
                        "started as one of {n} MPI ranks, but this binary was built without MPI: rebuild with `cargo build --release --features mpi`"
                    );
                }
                None
            };
            let args = RunArgs {
                jobs,
                resume,
                budget,
                drop_invalid,
                strict,
                cluster: cluster.as_ref(),
            };
            run_study(&study, out, &args)
        }
        Cmd::Synth {
            vehicle,
            sets,
            out,
            seed,
            noise,
        } => synth(&vehicle, &sets, &out, seed, noise, strict),
        Cmd::Compare {
            vehicles,
            labels,
            maneuvers,
            seed_reference,
            out,
        } => compare(&vehicles, labels, maneuvers, seed_reference, out, strict),
        Cmd::Report { dir } => {
            let doc = robosalmon::report::rebuild(&dir)?;
            println!(
                "rebuilt {} ({} figures) and report.md",
                dir.join("report.html").display(),
                doc.figures().len()
            );
            Ok(())
        }
        Cmd::SeedCheck => {
            // A finding that does not hold is a result, not an error: the table says so.
            let rows = robosalmon::seed::compare()?;
            print!("{}", robosalmon::seed::markdown(&rows));
            Ok(())
        }
        Cmd::Bench { repeat } => {
            print!("{}", robosalmon::bench::run(repeat)?);
            let t = robosalmon::bench::throughput(80).map_err(|e| anyhow::anyhow!(e))?;
            let mut s = format!(
                "\nStudy throughput: {} turning circles (150 s, tendon vehicle), Latin hypercube\n",
                t.evaluations
            );
            for (threads, wall, eps) in &t.runs {
                s.push_str(&format!(
                    "  {threads} thread(s): {eps:8.1} evaluations/s ({wall:.2} s)\n"
                ));
            }
            s.push_str(&format!(
                "  parallel efficiency on 2 threads: {:.1} %\n  evaluator overhead beyond the simulation (1 thread): {:.1} % (bare simulation {:.2} ms)\n",
                100.0 * t.efficiency(),
                100.0 * t.overhead(),
                1e3 * t.bare_s
            ));
            print!("{s}");
            Ok(())
        }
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

fn compare(
    vehicles: &[String],
    labels: Vec<String>,
    maneuvers: Vec<Maneuver>,
    seed_reference: bool,
    out: Option<PathBuf>,
    strict: bool,
) -> anyhow::Result<()> {
    use robosalmon::study::comparison::{self as compare, Entry, Setup};
    if vehicles.len() < 2 {
        anyhow::bail!(
            "compare needs two or more vehicles, got {}: `robosalmon compare A.toml B.toml …` (use `simulate` for one)",
            vehicles.len()
        );
    }
    if !labels.is_empty() && labels.len() != vehicles.len() {
        anyhow::bail!(
            "--labels: {} labels for {} vehicles",
            labels.len(),
            vehicles.len()
        );
    }
    let labels = compare::unique_labels(if labels.is_empty() {
        vehicles.iter().map(|v| compare::default_label(v)).collect()
    } else {
        labels
    });
    let mut entries = Vec::new();
    for (v, l) in vehicles.iter().zip(labels) {
        let cfg = VehicleConfig::load(v, &[])?;
        out_of_range(strict, &cfg.warnings)?;
        entries.push(Entry::new(l, cfg));
    }
    let stems: Vec<String> = vehicles.iter().map(|v| compare::default_label(v)).collect();
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("reports/compare-{}", stems.join("-"))));
    let setup = Setup {
        name: format!("compare {}", stems.join(", ")),
        description: String::new(),
        maneuvers: if maneuvers.is_empty() {
            Maneuver::ALL.to_vec()
        } else {
            maneuvers
        },
        seed_reference,
    };
    comparison(&dir, &setup, &entries, &[])
}

fn comparison(
    dir: &std::path::Path,
    setup: &robosalmon::report::compare::Setup,
    entries: &[robosalmon::report::compare::Entry],
    inputs: &[PathBuf],
) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let mut inputs = inputs.to_vec();
    for e in entries {
        inputs.extend(vehicle_inputs(&e.cfg));
    }
    let mut output = claim(dir, "compare", &inputs)?;
    let staging = output.staging()?;
    let mut sim = robosalmon::study::comparison::simulate(setup, entries)?;
    robosalmon::study::comparison::write_tables(&staging, &mut sim)?;
    let doc = robosalmon::report::compare::build(&staging)?;
    let (stored, _) = robosalmon::report::compare::load(&staging)?;
    output.commit()?;
    let mut s = format!(
        "{}: {} vehicles × {} manoeuvres\n",
        setup.name,
        entries.len(),
        setup.maneuvers.len()
    );
    for m in &setup.maneuvers {
        for k in m.metric_names() {
            s.push_str(&format!("  {:<36}", format!("{}.{k}", m.name())));
            for v in &stored.vehicles {
                let x = v
                    .runs
                    .iter()
                    .find(|r| r.maneuver == *m)
                    .and_then(|r| r.metrics.get(*k).copied().flatten());
                s.push_str(&x.map_or_else(|| format!("{:>12}", "–"), |x| format!("{x:>12.4}")));
            }
            s.push('\n');
        }
    }
    for v in &stored.vehicles {
        for r in &v.runs {
            if let Some(e) = &r.error {
                s.push_str(&format!(
                    "warning: {} — {}: {e}\n",
                    v.label,
                    r.maneuver.name()
                ));
            }
        }
    }
    s.push_str(&format!(
        "wrote {} ({} figures) and report.md in {:.1} s\n",
        dir.join("report.html").display(),
        doc.figures().len(),
        t0.elapsed().as_secs_f64()
    ));
    print!("{s}");
    Ok(())
}

fn synth(
    vehicle: &str,
    sets: &[String],
    out: &std::path::Path,
    seed: u64,
    noise: f64,
    strict: bool,
) -> anyhow::Result<()> {
    use robosalmon::ident::model;
    let truth = VehicleConfig::load(vehicle, sets)?;
    out_of_range(strict, &truth.warnings)?;
    if truth.kind() != robosalmon::config::VehicleKind::Tendon {
        anyhow::bail!(
            "{}: synth makes tendon-vehicle runs; this is a {:?} vehicle",
            truth.path.display(),
            truth.kind()
        );
    }
    let mut output = claim(out, "synth", &vehicle_inputs(&truth))?;
    let plan = model::default_plan();
    let runs = model::synth(&truth, &plan, seed, noise).map_err(|e| anyhow::anyhow!(e))?;
    let dir = output.staging()?;
    let write = |name: &str, text: &str| -> anyhow::Result<()> {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| anyhow::anyhow!("{}: {e}", out.join(name).display()))
    };
    let (turn, surge): (Vec<_>, Vec<_>) = runs.into_iter().partition(|r| r.id.starts_with("turn"));
    write("surge_runs.csv", &model::runs_csv(&surge))?;
    write("turn_run.csv", &model::runs_csv(&turn))?;
    let mut head = format!(
        "# SYNTHETIC: the \"true\" vehicle behind surge_runs.csv and turn_run.csv (robosalmon synth,\n# seed {seed}, noise × {noise}). Overrides of `{vehicle}`:\n"
    );
    for s in sets {
        head.push_str(&format!("#   {s}\n"));
    }
    write("truth.toml", &(head + &truth.annotated_toml()))?;
    output.commit()?;
    println!(
        "wrote {} surge runs and {} turning run(s) to {}",
        surge.len(),
        turn.len(),
        out.display()
    );
    Ok(())
}

fn identify(path: &std::path::Path, out: Option<PathBuf>, args: &RunArgs) -> anyhow::Result<()> {
    let id = robosalmon::ident::Identification::load_with(path, args.drop_invalid)?;
    out_of_range(args.strict, &id.baseline.warnings)?;
    let out = out.unwrap_or_else(|| PathBuf::from(id.file.out.clone().unwrap_or_default()));
    #[cfg(feature = "mpi")]
    let farm = match args.cluster {
        Some(c) if !c.is_coordinator() => {
            let problem = robosalmon::ident::StartCost::new(&id);
            c.serve(&problem, worker_threads(args.jobs), None)?;
            return Ok(());
        }
        Some(c) => Some(c.farm()?),
        None => None,
    };
    #[cfg(feature = "mpi")]
    let farm_ref = farm.as_ref().map(|f| f as &dyn robosalmon::eval::Farm);
    #[cfg(not(feature = "mpi"))]
    let farm_ref = None;
    let mut output = claim(&out, "identify", &id.input_files())?;
    let fit = robosalmon::ident::fit_with(&id, farm_ref)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    #[cfg(feature = "mpi")]
    drop(farm);
    let staging = output.staging()?;
    robosalmon::report::ident::write_identification(&staging, &id, &fit)?;
    output.commit()?;
    let u = &fit.uncertainty;
    let mut s = format!(
        "{} (identify): cost {:.4}, reduced χ² {:.3}, {} LM iterations, {} simulations of {} runs in {:.1} s\n",
        id.file.name,
        fit.best.cost,
        u.s2,
        fit.best.iterations,
        fit.evaluations,
        id.runs.len(),
        fit.wall_s
    );
    if id.dropped > 0 {
        s.push_str(&format!(
            "dropped {} invalid rows (--drop-invalid)\n",
            id.dropped
        ));
    }
    for (i, q) in id.file.parameters.iter().enumerate() {
        s.push_str(&format!(
            "  {:<34} {:>12.6} ± {:.2e}  (95 %; initial {})\n",
            q.key, fit.best.theta[i], u.ci95[i], id.initial[i]
        ));
    }
    if let Ok(e) = &fit.first_estimate {
        s.push_str(&format!(
            "first estimate (linear surge equation, Clarabel, m + m_a = {:.3} kg): thrust scale {:.3} N·s², effective drag {:.3} kg/m ({} windows)\n",
            e.surge_mass_kg, e.thrust_scale_n_s2, e.drag_kg_per_m, e.windows
        ));
    }
    for w in &fit.warnings {
        s.push_str(&format!("warning: {w}\n"));
    }
    s.push_str(&format!("wrote {}\n", out.display()));
    print!("{s}");
    Ok(())
}

/// A suite: several study files run one after the other, each into `<out>/<its name>/`.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    name: String,
    #[allow(dead_code)]
    kind: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    studies: Vec<PathBuf>,
    #[serde(default)]
    out: Option<PathBuf>,
}

fn suite(
    path: &std::path::Path,
    text: &str,
    out: Option<PathBuf>,
    args: &RunArgs,
) -> anyhow::Result<()> {
    let text = robosalmon::error::without_bom(text);
    let f: SuiteFile = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map_or(0, |s| text[..s.start].matches('\n').count() + 1);
        anyhow::anyhow!("{}:{line}: {}", path.display(), e.message().trim())
    })?;
    let dir = path
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    let base = out
        .or(f.out)
        .unwrap_or_else(|| PathBuf::from(format!("reports/{}", f.name)));
    let studies: Vec<PathBuf> = f.studies.iter().map(|s| dir.join(s)).collect();
    // Check every member first, so a bad one stops the suite before anything runs.
    for s in &studies {
        robosalmon::study::Study::load_with_budget(s, args.budget)?;
    }
    // A member that finished without a feasible design (or whose evaluations all failed) does
    // not stop the others; the suite exits with the first such verdict.
    let mut verdict: Option<anyhow::Error> = None;
    for s in &studies {
        let stem = s
            .file_stem()
            .map_or_else(|| "study".into(), |x| x.to_string_lossy().into_owned());
        let member = RunArgs {
            resume: false,
            drop_invalid: false,
            ..*args
        };
        match run_study(s, Some(base.join(stem)), &member) {
            Err(e) if e.downcast_ref::<Verdict>().is_some() => {
                verdict.get_or_insert(e);
            }
            other => other?,
        }
    }
    verdict.map_or(Ok(()), Err)
}

/// The options of `robosalmon run`, and the MPI job this process is part of.
#[derive(Clone, Copy)]
struct RunArgs<'c> {
    jobs: usize,
    resume: bool,
    budget: Option<usize>,
    drop_invalid: bool,
    strict: bool,
    cluster: Option<&'c Cluster>,
}

/// Threads of a worker rank: `--jobs`, else its share of the node's cores.
#[cfg(feature = "mpi")]
fn worker_threads(jobs: usize) -> usize {
    if jobs > 0 {
        jobs
    } else {
        Cluster::default_worker_threads()
    }
}

fn run_study(path: &std::path::Path, out: Option<PathBuf>, args: &RunArgs) -> anyhow::Result<()> {
    let RunArgs {
        jobs,
        resume,
        budget,
        ..
    } = *args;
    use robosalmon::study::{self, RunOptions, Study};
    let text = robosalmon::error::read_text(path)?;
    let kind = toml::from_str::<toml::Table>(&text)
        .ok()
        .and_then(|t| t.get("kind").and_then(|k| k.as_str().map(str::to_string)));
    match kind.as_deref() {
        Some("identify") => return identify(path, out, args),
        Some("suite") => return suite(path, &text, out, args),
        Some("comparison") => {
            // A comparison is a handful of simulations: rank 0 runs it alone.
            if args.cluster.is_some_and(|c| !is_coordinator(c)) {
                return Ok(());
            }
            let (setup, entries, default_out) =
                robosalmon::study::comparison::load_file(path, &text)?;
            for e in &entries {
                out_of_range(args.strict, &e.cfg.warnings)?;
            }
            return comparison(
                &out.unwrap_or(default_out),
                &setup,
                &entries,
                &[path.to_path_buf()],
            );
        }
        _ => {}
    }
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
    let out = out.unwrap_or_else(|| {
        PathBuf::from(
            study
                .file
                .out
                .clone()
                .unwrap_or_else(|| format!("reports/{}", study.file.name)),
        )
    });
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    bar.set_style(indicatif::ProgressStyle::with_template(
        "{spinner} {pos}/{len} evaluations [{elapsed_precise} < {eta}] {per_sec} {msg}",
    )?);
    let mut output = claim(&out, "run", &study.input_files())?;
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
        let (_, values) = study.design(&rec.point);
        if res.best_feasible() == Some(false) {
            s.push_str(&format!(
                "no feasible design; the least-violating (evaluation {b}, violation {:.4}):\n",
                rec.outcome.violation
            ));
        } else {
            s.push_str(&format!("best (evaluation {b}):\n"));
        }
        for (v, d) in study.variables.iter().zip(values) {
            s.push_str(&format!("  {:<34} {d}\n", v.name()));
        }
        for o in &study.objectives {
            let base = res
                .baseline
                .as_ref()
                .map_or(f64::NAN, |r| r.metrics[o.index]);
            s.push_str(&format!(
                "  {:<34} {:.5} (baseline {:.5})\n",
                o.metric, rec.metrics[o.index], base
            ));
        }
    }
    for sens in &res.sensitivity {
        s.push_str(&format!(
            "sensitivity of {} ({}):\n",
            sens.response, sens.method
        ));
        for (v, a, b) in &sens.ranking {
            s.push_str(&format!("  {v:<34} {a:>10.4} {b:>10.4}\n"));
        }
    }
    for n in &res.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    s.push_str(&format!("wrote {}\n", out.display()));
    print!("{s}");
    if let Some(n) = res.all_failed() {
        let first = res
            .records
            .iter()
            .find_map(|r| match &r.status {
                robosalmon::eval::Status::Failed(why) => Some(why.clone()),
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
                "{}: no feasible design: no evaluation satisfies every constraint; {} holds the least-violating design",
                study.file.name,
                out.join("best.toml").display()
            ),
        }
        .into());
    }
    Ok(())
}

/// Rank 0 of an MPI job (always true without MPI, where there is no job).
fn is_coordinator(c: &Cluster) -> bool {
    #[cfg(feature = "mpi")]
    {
        c.is_coordinator()
    }
    #[cfg(not(feature = "mpi"))]
    {
        match *c {}
    }
}

/// The error as one line: each cause appended once (a cause already quoted by its parent is
/// not repeated), invisible characters escaped, at most ~300 characters.
fn one_line(e: &anyhow::Error) -> String {
    let mut s = e.to_string();
    for c in e.chain().skip(1) {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
    }
    robosalmon::error::one_line(&format!("error: {s}"))
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
            }
            // One line: clap's first line (what is wrong), without its usage block.
            let text = e.render().to_string();
            let first = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("error");
            let first = if first.starts_with("error:") {
                first.to_string()
            } else {
                format!("error: {first}")
            };
            eprintln!(
                "{}",
                robosalmon::error::one_line(&format!("{first} (see --help)"))
            );
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", one_line(&e));
            let code = e.downcast_ref::<Verdict>().map_or(1, |v| v.code);
            ExitCode::from(code)
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn cli_definition_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
