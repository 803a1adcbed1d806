//! `robosalmon synth`: labelled synthetic tank-test runs of a stated "true" tendon vehicle or
//! torpedo AUV, with seeded noise, for trying an identification on data whose answer is known.

use std::path::PathBuf;

use robosalmon::config::VehicleConfig;
use robosalmon::ident::model;
use robosalmon::outdir::vehicle_inputs;

use super::{claim, out_of_range};

/// What `robosalmon synth` was given.
pub struct SynthArgs<'a> {
    /// `tendon`, a shipped REMUS 100 or a tendon or AUV vehicle file: the "true" vehicle.
    pub vehicle: &'a str,
    /// Overrides of the true vehicle (`key.path=value`).
    pub sets: &'a [String],
    /// The output folder (default `reports/synth-<vehicle>/`).
    pub out: Option<PathBuf>,
    /// The noise seed.
    pub seed: u64,
    /// The multiplier of the default noise levels (0: noise-free).
    pub noise: f64,
    /// Whether a value outside its stated range is an error.
    pub strict: bool,
    /// Whether a finished output in the folder may be replaced.
    pub replace: bool,
}

/// Writes `surge_runs.csv`, `turn_run.csv` and `truth.toml` (the true vehicle) into `out`,
/// by default `reports/synth-<vehicle>/`.
pub fn synth(args: SynthArgs<'_>) -> anyhow::Result<()> {
    let SynthArgs {
        vehicle,
        sets,
        out,
        seed,
        noise,
        strict,
        replace,
    } = args;
    let existing = super::existing(false, replace)?;
    let default = PathBuf::from(format!(
        "reports/synth-{}",
        robosalmon::study::comparison::default_label(vehicle)
    ));
    let truth = VehicleConfig::load(vehicle, sets)?;
    out_of_range(strict, &truth.warnings)?;
    let plan = match truth.kind() {
        robosalmon::config::VehicleKind::Tendon => model::default_plan(),
        robosalmon::config::VehicleKind::Auv => model::auv_plan(),
        robosalmon::config::VehicleKind::Propeller => anyhow::bail!(
            "{}: synth makes tendon-vehicle and AUV runs; this is a propeller vehicle",
            truth.path.display()
        ),
    };
    let mut output = claim(out, default, "synth", &vehicle_inputs(&truth), existing)?;
    let out = output.dir().to_path_buf();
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
