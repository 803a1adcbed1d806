//! `robosalmon simulate`: one manoeuvre of one vehicle, its metrics printed and its outputs
//! written.

use std::path::PathBuf;

use robosalmon::config::VehicleConfig;
use robosalmon::display::{unit, value, Table};
use robosalmon::maneuver::Maneuver;
use robosalmon::outdir::vehicle_inputs;
use robosalmon::study::comparison::default_label;

use super::{claim, out_of_range};

/// Simulates `maneuver` of `vehicle` (with the overrides `sets`) into `out`, by default
/// `reports/simulate-<vehicle>-<maneuver>/` (or beside it, see [`claim`]), and prints the
/// metrics; a finished output in `out` is replaced only with `replace`.
pub fn simulate(
    vehicle: &str,
    maneuver: Maneuver,
    sets: &[String],
    out: Option<PathBuf>,
    strict: bool,
    replace: bool,
) -> anyhow::Result<()> {
    let existing = super::existing(false, replace)?;
    let cfg = VehicleConfig::load(vehicle, sets)?;
    out_of_range(strict, &cfg.warnings)?;
    let default = PathBuf::from(format!(
        "reports/simulate-{}-{}",
        default_label(vehicle),
        maneuver.name()
    ));
    let mut output = claim(out, default, "simulate", &vehicle_inputs(&cfg), existing)?;
    let dir = output.dir().to_path_buf();
    let (metrics, traj) = cfg
        .run(maneuver)
        .map_err(|e| anyhow::anyhow!("{}: {e}", cfg.path.display()))?;
    let staging = output.staging()?;
    robosalmon::report::write_simulation(&staging, &cfg, maneuver, &metrics, &traj)?;
    output.commit()?;
    let mut s = format!("{} — {}\n", cfg.name, maneuver.name());
    let mut t = Table::new(["metric", "unit", cfg.name.as_str()]);
    for (k, v) in metrics.list() {
        t.push([format!("{}.{k}", maneuver.name()), unit(k), value(v)]);
    }
    s.push_str(&t.render("  "));
    s.push_str(&format!("wrote {}\n", dir.display()));
    print!("{s}");
    for w in metrics.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(())
}
