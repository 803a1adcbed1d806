//! `robosalmon`: the command-line interface (thin; all logic lives in the library).
#![allow(clippy::print_stdout)] // the binary is the one place that prints

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use robosalmon::config::VehicleConfig;
use robosalmon::maneuver::Maneuver;

#[derive(Parser)]
#[command(
    version,
    about = "Design optimisation and identification for biomimetic (tendon-drive fish) and propeller underwater vehicles"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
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
    /// Run every manoeuvre of both default vehicles and print the results beside the Seed's.
    SeedCheck,
    /// Real-time factor of each manoeuvre on one core.
    Bench {
        /// Repetitions per manoeuvre (the median is reported).
        #[arg(long, default_value_t = 20)]
        repeat: usize,
    },
}

fn vehicle_label(arg: &str) -> String {
    std::path::Path::new(arg)
        .file_stem()
        .map_or_else(|| arg.to_string(), |s| s.to_string_lossy().into_owned())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.cmd {
        Cmd::Simulate {
            vehicle,
            maneuver,
            sets,
            out,
        } => {
            let cfg = VehicleConfig::load(&vehicle, &sets)?;
            let (metrics, traj) = cfg
                .run(maneuver)
                .map_err(|e| anyhow::anyhow!("{}: {e}", cfg.path.display()))?;
            let dir = out.unwrap_or_else(|| {
                PathBuf::from(format!(
                    "reports/simulate-{}-{}",
                    vehicle_label(&vehicle),
                    maneuver.name()
                ))
            });
            robosalmon::report::write_simulation(&dir, &cfg, maneuver, &metrics, &traj)?;
            let mut s = format!("{} — {}\n", cfg.name, maneuver.name());
            for (k, v) in metrics.list() {
                s.push_str(&format!("  {k:<28} {v:>12.4}\n"));
            }
            s.push_str(&format!("wrote {}\n", dir.display()));
            print!("{s}");
            Ok(())
        }
        Cmd::SeedCheck => {
            let rows = robosalmon::seed::compare()?;
            print!("{}", robosalmon::seed::markdown(&rows));
            if let Some(r) = rows.iter().find(|r| matches!(r.ordering, Some((_, false)))) {
                anyhow::bail!("the Seed's ordering does not hold for {}", r.quantity);
            }
            Ok(())
        }
        Cmd::Bench { repeat } => {
            print!("{}", robosalmon::bench::run(repeat)?);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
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
