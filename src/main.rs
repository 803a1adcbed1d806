//! `robosalmon`: the command-line interface (thin; all logic lives in the library). This file
//! holds the command line's definition and the dispatch to the commands in [`cli`].
#![allow(clippy::print_stdout)] // the binary is the one place that prints

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::info::Format;
use cli::run::RunArgs;
use cli::{args, Verdict};
use robosalmon::maneuver::Maneuver;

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
        /// `tendon`, `propeller`, `remus100_fossen`, `remus100_prestero` (the shipped
        /// vehicles) or a vehicle file.
        #[arg(long)]
        vehicle: String,
        /// The manoeuvre to simulate.
        #[arg(long, value_enum)]
        maneuver: Maneuver,
        /// Override a value of the vehicle file: `--set hull.semi_major_m=0.33` (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        sets: Vec<String>,
        /// Output folder (default `reports/simulate-<vehicle>-<maneuver>/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace a finished (or unfinished) output already in the output folder; without
        /// it such a folder is refused (a default folder: the run goes beside it).
        #[arg(long)]
        replace: bool,
    },
    /// Run a study file: optimisation or design of experiments, in parallel, with a journal.
    Run {
        /// The study file (TOML).
        study: PathBuf,
        /// Output folder (default: the study's `out`, else `reports/<name>/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace a finished (or unfinished) output already in the output folder; without
        /// it such a folder is refused (a default folder: the run goes beside it).
        #[arg(long)]
        replace: bool,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = args::jobs_arg, allow_hyphen_values = true)]
        jobs: usize,
        /// Continue from the output folder's journal (after a crash or a kill).
        #[arg(long)]
        resume: bool,
        /// Override the study's evaluation budget, or a comparison's number of uncertainty
        /// samples (quick checks).
        #[arg(long, value_parser = args::budget_arg, allow_hyphen_values = true)]
        budget: Option<usize>,
        /// Identification: drop invalid data rows (and report how many) instead of failing.
        #[arg(long)]
        drop_invalid: bool,
    },
    /// Make labelled synthetic tank-test runs from a stated parameter set, with seeded noise.
    Synth {
        /// `tendon`, `remus100_fossen`, `remus100_prestero` or a tendon or AUV vehicle file:
        /// the "true" vehicle.
        #[arg(long, default_value = "tendon")]
        vehicle: String,
        /// Override a value of the true vehicle (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        sets: Vec<String>,
        /// Output folder for the runs and the true vehicle file (default
        /// `reports/synth-<vehicle>/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace a finished (or unfinished) output already in the output folder; without
        /// it such a folder is refused (a default folder: the run goes beside it).
        #[arg(long)]
        replace: bool,
        /// Seed of the measurement noise; the same seed gives the same runs.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Multiplier of the default noise levels (0 = noise-free).
        #[arg(long, default_value_t = 1.0, value_parser = args::noise_arg, allow_hyphen_values = true)]
        noise: f64,
    },
    /// Compare vehicle files through the manoeuvres: figures, metrics and parameters in
    /// `report.html` and `report.md`.
    Compare {
        /// Vehicle files (or shipped names: `tendon`, `propeller`, `remus100_fossen`,
        /// `remus100_prestero`), two or more for a comparison.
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
        /// Override a value of every vehicle that has the key, as a comparison file's `set`:
        /// `--set hull.semi_major_m=0.33` (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        sets: Vec<String>,
        /// Output folder (default `reports/compare-<stems>/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace a finished (or unfinished) output already in the output folder; without
        /// it such a folder is refused (a default folder: the run goes beside it).
        #[arg(long)]
        replace: bool,
    },
    /// List every key of a vehicle (and its hull) with value, unit, tag, range, the file and
    /// line that state it, and its source.
    Keys {
        /// `tendon`, `propeller`, `remus100_fossen`, `remus100_prestero` (the shipped
        /// vehicles) or a vehicle file.
        vehicle: String,
        /// Override a value first, as `simulate --set` does (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        sets: Vec<String>,
        /// `table` (aligned, for reading) or `tsv` (tab-separated, for other programs).
        #[arg(long, value_enum, default_value_t = Format::Table)]
        format: Format,
    },
    /// List every metric (`<maneuver>.<name>`) with its unit and definition.
    Metrics {
        /// Only this manoeuvre's metrics.
        #[arg(value_enum)]
        maneuver: Option<Maneuver>,
        /// `table` (aligned, for reading) or `tsv` (tab-separated, for other programs).
        #[arg(long, value_enum, default_value_t = Format::Table)]
        format: Format,
    },
    /// Write the built-in vehicles, hull, propeller tables, motor catalogue, tank tests and
    /// example studies into DIR (`DIR/data/…`, `DIR/studies/…`) for editing; refuses to
    /// overwrite any file.
    Init {
        /// The folder to write into (made if needed).
        dir: PathBuf,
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
        #[arg(long, default_value_t = 20, value_parser = args::repeat_arg, allow_hyphen_values = true)]
        repeat: usize,
    },
}

fn run(command: Cli) -> anyhow::Result<()> {
    let strict = command.strict;
    match command.cmd {
        Cmd::Simulate {
            vehicle,
            maneuver,
            sets,
            out,
            replace,
        } => cli::simulate::simulate(&vehicle, maneuver, &sets, out, strict, replace),
        Cmd::Run {
            study,
            out,
            replace,
            jobs,
            resume,
            budget,
            drop_invalid,
        } => {
            let cluster = cli::run::join_cluster()?;
            let args = RunArgs {
                jobs,
                resume,
                replace,
                budget,
                drop_invalid,
                strict,
                cluster: cluster.as_ref(),
            };
            cli::run::run(&study, out, &args)
        }
        Cmd::Synth {
            vehicle,
            sets,
            out,
            replace,
            seed,
            noise,
        } => cli::synth::synth(cli::synth::SynthArgs {
            vehicle: &vehicle,
            sets: &sets,
            out,
            seed,
            noise,
            strict,
            replace,
        }),
        Cmd::Compare {
            vehicles,
            labels,
            maneuvers,
            seed_reference,
            sets,
            out,
            replace,
        } => cli::compare::compare(
            &vehicles,
            cli::compare::CompareArgs {
                labels,
                maneuvers,
                seed_reference,
                sets,
                out,
                strict,
                replace,
            },
        ),
        Cmd::Keys {
            vehicle,
            sets,
            format,
        } => cli::info::keys(&vehicle, &sets, format, strict),
        Cmd::Metrics { maneuver, format } => cli::info::metrics(maneuver, format),
        Cmd::Init { dir } => cli::info::init(&dir),
        Cmd::Report { dir } => cli::checks::report(&dir),
        Cmd::SeedCheck => cli::checks::seed_check(),
        Cmd::Bench { repeat } => cli::checks::bench(repeat),
    }
}

fn main() -> ExitCode {
    let command = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return ExitCode::from(cli::refused(&e)),
    };
    match run(command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", cli::one_line(&e));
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
