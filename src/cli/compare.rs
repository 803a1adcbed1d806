//! `robosalmon compare A.toml B.toml …`, and the comparison runs it shares with `robosalmon
//! run` on a comparison file: simulate, write the tables and the report, print the metrics.

use std::path::{Path, PathBuf};

use robosalmon::maneuver::Maneuver;
use robosalmon::outdir::vehicle_inputs;
use robosalmon::study::comparison::{self, default_label, unique_labels, Entry, Setup};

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
    } = args;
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

/// Runs a comparison into the output folder `dir` (besides the vehicles' files, `inputs` are
/// files the folder must not hold) and prints its metrics and failed runs.
pub fn comparison(
    dir: &Path,
    setup: &Setup,
    entries: &[Entry],
    inputs: &[PathBuf],
) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let mut inputs = inputs.to_vec();
    for e in entries {
        inputs.extend(vehicle_inputs(&e.cfg));
    }
    let mut output = claim(dir, "compare", &inputs)?;
    let staging = output.staging()?;
    let mut sim = comparison::simulate(setup, entries)?;
    comparison::write_tables(&staging, &mut sim)?;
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
    s.push_str(&format!(
        "wrote {} ({} figures) and report.md in {:.1} s\n",
        dir.join("report.html").display(),
        doc.figures().len(),
        t0.elapsed().as_secs_f64()
    ));
    print!("{s}");
    Ok(())
}
