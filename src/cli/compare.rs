//! `robosalmon compare A.toml B.toml …`, and the comparison runs it shares with `robosalmon
//! run` on a comparison file: simulate, write the tables and the report, print the metrics.

use std::path::PathBuf;

use robosalmon::maneuver::Maneuver;
use robosalmon::outdir::vehicle_inputs;
use robosalmon::study::comparison::{self, default_label, uncertain, unique_labels, Entry, Setup};

use super::{claim, out_of_range};

/// What `robosalmon compare` was given besides the vehicles.
pub struct CompareArgs {
    /// One label per vehicle (empty: the file stems).
    pub labels: Vec<String>,
    /// The manoeuvres (empty: all four).
    pub maneuvers: Vec<Maneuver>,
    /// Whether the report shows the Seed's numbers and findings.
    pub seed_reference: bool,
    /// Overrides `key.path=value` of every vehicle that has the key.
    pub sets: Vec<String>,
    /// The output folder (default `reports/compare-<stems>/`).
    pub out: Option<PathBuf>,
    /// Whether a finished output in the folder may be replaced.
    pub replace: bool,
    /// Whether a value outside its stated range is an error.
    pub strict: bool,
}

/// `robosalmon compare`: two or more vehicles through the manoeuvres.
pub fn compare(vehicles: &[String], args: CompareArgs) -> anyhow::Result<()> {
    let CompareArgs {
        labels,
        maneuvers,
        seed_reference,
        sets,
        out,
        strict,
        replace,
    } = args;
    let existing = super::existing(false, replace)?;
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
    let labels = unique_labels(if labels.is_empty() {
        vehicles.iter().map(|v| default_label(v)).collect()
    } else {
        labels
    });
    let own: Vec<(String, Vec<String>)> = vehicles.iter().map(|v| (v.clone(), vec![])).collect();
    let mut entries = Vec::new();
    for (cfg, l) in comparison::load_vehicles(&own, &sets)?
        .into_iter()
        .zip(labels)
    {
        out_of_range(strict, &cfg.warnings)?;
        entries.push(Entry::new(l, cfg));
    }
    let stems: Vec<String> = vehicles.iter().map(|v| default_label(v)).collect();
    let default = PathBuf::from(format!("reports/compare-{}", stems.join("-")));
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
    comparison(out, default, existing, &setup, &entries, &[], None)
}

/// Progress of the samples on a terminal (stderr); nothing when stderr is not a terminal.
struct SampleBar(indicatif::ProgressBar);

impl uncertain::SampleProgress for SampleBar {
    fn start(&self, n: usize) {
        self.0.set_length(n as u64);
    }
    fn done(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// Runs a comparison into the output folder `given`, else `default` (besides the vehicles' files, `inputs` are
/// files the folder must not hold) and prints its metrics and failed runs; with a `plan`, also
/// its samples of the uncertain parameters, on that many threads (0: all cores).
pub fn comparison(
    given: Option<PathBuf>,
    default: PathBuf,
    existing: robosalmon::outdir::Existing,
    setup: &Setup,
    entries: &[Entry],
    inputs: &[PathBuf],
    plan: Option<(&uncertain::Plan, usize)>,
) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let mut inputs = inputs.to_vec();
    for e in entries {
        inputs.extend(vehicle_inputs(&e.cfg));
    }
    let mut output = claim(given, default, "compare", &inputs, existing)?;
    let dir = output.dir().to_path_buf();
    let staging = output.staging()?;
    let mut sim = comparison::simulate(setup, entries)?;
    comparison::write_tables(&staging, &mut sim)?;
    let sampled = match plan {
        Some((plan, threads)) => {
            let bar = indicatif::ProgressBar::with_draw_target(
                None,
                indicatif::ProgressDrawTarget::stderr(),
            );
            bar.set_style(indicatif::ProgressStyle::with_template(
                "{spinner} {pos}/{len} samples [{elapsed_precise} < {eta}] {per_sec}",
            )?);
            let s =
                uncertain::simulate(setup, entries, plan, sim.stored(), threads, &SampleBar(bar))?;
            uncertain::write_samples(&staging, &s, entries)?;
            Some(s)
        }
        None => None,
    };
    let doc = robosalmon::report::compare::build(&staging)?;
    let (stored, _) = robosalmon::report::compare::load(&staging)?;
    output.commit()?;
    let mut s = format!(
        "{}: {} vehicles × {} manoeuvres\n",
        setup.name,
        entries.len(),
        setup.maneuvers.len()
    );
    s.push_str(&robosalmon::report::compare::console_table(&stored).render("  "));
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
    for w in stored.validity_warnings() {
        s.push_str(&format!("warning: {w}\n"));
    }
    if let Some(u) = &sampled {
        s.push_str(&robosalmon::report::compare::uncertain::console(&u.stored));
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
