//! The report of a design comparison, built from its stored tables alone (`comparison.json`
//! and `traces.parquet`, see [`crate::study::comparison::stored`]), so `robosalmon report DIR`
//! never simulates: the Seed's figures 3, 5, 8, 9 and 10 overlaid (one colour per vehicle
//! throughout; propeller vehicles dashed, as in the Seed), the Seed's numbers and findings
//! when asked, the metrics, the run settings and the parameters with their provenance.
//!
//! The runner that simulates a comparison and writes those tables is
//! [`crate::study::comparison`]; the figures are drawn in `compare/figures.rs`.

use std::path::Path;

use polars::prelude::*;

use super::doc::{num, Block, Doc};
use super::{werr, ReportError};
use crate::config::VehicleKind;
use crate::maneuver::Maneuver;
use crate::seed::{SEED_CLAIMS, SEED_VALUES};
use crate::study::comparison::{Stored, StoredParameter, StoredVehicle};
// Re-exported for `report::ident`, which builds its comparison through these names.
pub use crate::study::comparison::{run_tables, Entry, Setup};

mod figures;
pub mod uncertain;

/// Reads a stored comparison.
///
/// # Errors
/// A [`ReportError`] naming the missing or malformed file.
pub fn load(dir: &Path) -> Result<(Stored, DataFrame), ReportError> {
    let stored: Stored = super::read_json(&dir.join("comparison.json"))?;
    let traces = super::read_parquet(&dir.join("traces.parquet"))?;
    Ok((stored, traces))
}

/// Labels of the Seed's own reading of each metric (quantity with unit).
fn quantity(maneuver: Maneuver, metric: &str) -> String {
    format!("{}.{metric}", maneuver.name())
}

fn seed_tables(s: &Stored, doc: &mut Doc) {
    let metric = |i: usize, key: &str| -> f64 {
        let (m, k) = key.split_once('.').unwrap_or(("", key));
        s.vehicles[i]
            .runs
            .iter()
            .find(|r| r.maneuver.name() == m)
            .and_then(|r| r.metrics.get(k).copied().flatten())
            .unwrap_or(f64::NAN)
    };
    let mut rows = Vec::new();
    for (i, v) in s.vehicles.iter().enumerate() {
        for sv in SEED_VALUES.iter().filter(|sv| sv.kind == v.kind) {
            let ours = metric(i, sv.metric);
            let (lo, hi) = (
                metric(i, &format!("{}_min", sv.metric)),
                metric(i, &format!("{}_max", sv.metric)),
            );
            let phases = if lo.is_finite() && hi.is_finite() && hi > lo {
                format!("{} … {}", num(lo, 3), num(hi, 3))
            } else {
                "–".into()
            };
            rows.push(vec![
                sv.quantity.to_string(),
                v.label.clone(),
                num(sv.value, 3),
                num(ours, 3),
                phases,
                crate::seed::number_verdict(
                    sv,
                    ours,
                    (lo.is_finite() && hi.is_finite()).then_some((lo, hi)),
                )
                .1,
                sv.source.to_string(),
            ]);
        }
    }
    if !rows.is_empty() {
        doc.push(Block::Table {
            caption: "The model against the Seed's numbers".into(),
            head: [
                "quantity",
                "vehicle",
                "Seed",
                "model",
                "model over the execute phases",
                "verdict",
                "Seed's source",
            ]
            .map(String::from)
            .to_vec(),
            rows,
        });
        doc.push(Block::Para(format!(
            "\"Best reachable\": {}.",
            crate::seed::REACHABLE_SOURCE
        )));
    }
    let tendon = s
        .vehicles
        .iter()
        .position(|v| v.kind == VehicleKind::Tendon);
    let prop = s
        .vehicles
        .iter()
        .position(|v| v.kind == VehicleKind::Propeller);
    if let (Some(a), Some(b)) = (tendon, prop) {
        let rows = SEED_CLAIMS
            .iter()
            .map(|c| {
                let (x, y) = (metric(a, c.metric), metric(b, c.metric));
                let holds = match crate::seed::claim_holds(c, x, y) {
                    Some(true) => "yes",
                    Some(false) => "no",
                    None => "–",
                };
                vec![
                    c.claim.to_string(),
                    c.metric.to_string(),
                    num(x, 3),
                    num(y, 3),
                    holds.to_string(),
                ]
            })
            .collect();
        doc.push(Block::Table {
            caption: format!(
                "The Seed's findings, {} against {}",
                s.vehicles[a].label, s.vehicles[b].label
            ),
            head: [
                "the Seed finds",
                "metric",
                "tendon drive",
                "propeller",
                "holds in the model",
            ]
            .map(String::from)
            .to_vec(),
            rows,
        });
    }
}

/// The sections of a comparison report: the Seed's numbers (when asked), the figures, the
/// metrics table, the run settings and the parameters with provenance; `data` is the folder
/// the comparison is stored in, `dir` the one the figures are rendered into.
///
/// # Errors
/// A [`ReportError`] naming the figure that could not be drawn.
pub fn sections(
    dir: &Path,
    data: &Path,
    s: &Stored,
    df: &DataFrame,
    doc: &mut Doc,
) -> Result<(), ReportError> {
    if s.seed_reference {
        doc.push(Block::Heading(2, "Against the Seed".into()));
        doc.push(Block::Para("The Seed (Watts, McGookin & Macauley) gives two pairs of numbers, the steady turning radius and the 20/20 zig-zag overshoot, and orderings between the vehicles; its overshoot percentages are read as 100 × overshoot angle / 20° (docs/model.md §8.2). The tendon-drive vehicle's turn and zig-zag metrics are means over execute instants spread evenly over one tail beat (their range is shown); a number is reached when the model comes within the stated tolerance, and a number that is not reached is given with the best the joint calibration could reach for it inside the stated ranges.".into()));
        seed_tables(s, doc);
    }
    if let Some(u) = crate::study::comparison::uncertain::load(data).map_err(|e| werr(data, e))? {
        uncertain::section(dir, &u, doc)?;
    }
    doc.push(Block::Heading(2, "Figures".into()));
    doc.push(Block::Para(format!(
        "One colour per vehicle in every figure ({}); propeller vehicles dashed, tendon-drive vehicles solid, as in the Seed; grey: commands and reference lines.",
        s.vehicles
            .iter()
            .enumerate()
            .map(|(i, v)| format!("{}: {}", v.label, super::plots::colour_name(i)))
            .collect::<Vec<_>>()
            .join(", ")
    )));
    figures::add(dir, data, s, df, doc).map_err(|e| werr(dir, e))?;
    doc.push(Block::Heading(2, "Metrics".into()));
    doc.push(Block::Para(format!(
        "Values to {} significant digits (the stored tables keep full precision); — : the metric does not apply to that vehicle or its run failed (no change is computed). {}",
        crate::display::DIGITS,
        CHANGE_RULE
    )));
    for &m in &s.maneuvers {
        doc.push(metrics_table(s, m));
    }
    let failed: Vec<String> = s
        .vehicles
        .iter()
        .flat_map(|v| {
            v.runs.iter().filter_map(move |r| {
                r.error
                    .as_ref()
                    .map(|e| format!("{} — {}: {e}", v.label, r.maneuver.name()))
            })
        })
        .collect();
    if !failed.is_empty() {
        doc.push(Block::Para("Failed runs (their metrics show as —):".into()));
        doc.push(Block::List(failed));
    }
    let undefined = s.undefined_metrics();
    if !undefined.is_empty() {
        doc.push(Block::Para(
            "Metrics shown as — in runs that succeeded:".into(),
        ));
        doc.push(Block::List(undefined));
    }
    let warnings = s.validity_warnings();
    if !warnings.is_empty() {
        doc.push(Block::Para(
            "Validity warnings (the metrics above are computed but do not mean what their names say; docs/model.md §8.3):".into(),
        ));
        doc.push(Block::List(warnings));
    }
    doc.push(Block::Heading(2, "Model, settings and run time".into()));
    doc.push(Block::Table {
        caption: String::new(),
        head: [
            "vehicle",
            "kind",
            "vehicle file",
            "fast step dt_fast_s",
            "vehicle step dt_vehicle_s",
            "simulation time (s)",
        ]
        .map(String::from)
        .to_vec(),
        rows: s
            .vehicles
            .iter()
            .map(|v| {
                vec![
                    v.label.clone(),
                    format!("{:?}", v.kind).to_lowercase(),
                    format!("`{}`", v.file),
                    num(v.dt_fast_s, 4),
                    num(v.dt_vehicle_s, 4),
                    num(v.runs.iter().map(|r| r.wall_time_s).sum::<f64>(), 3),
                ]
            })
            .collect(),
    });
    doc.push(Block::List(vec![
        format!("model version: `{}`", s.model_version),
        format!("manoeuvres: {}", s.maneuvers.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")),
        format!(
            "run time: {} s wall clock for {} simulations on {} threads ({} s of simulation)",
            num(s.wall_time_s, 2),
            s.vehicles.len() * s.maneuvers.len(),
            s.threads,
            num(s.simulation_time_s, 2)
        ),
        "data files: `comparison.json` (metrics, parameters, settings), `metrics.csv`, `traces.parquet` / `traces.csv` (the figures' time series), `vehicles/*.toml` (each vehicle fully resolved: `robosalmon simulate --vehicle` repeats a run); `robosalmon report` on this folder rebuilds the report from them".into(),
    ]));
    doc.push(Block::Heading(
        2,
        "Vehicle parameters and their provenance".into(),
    ));
    doc.push(Block::Para("Tags as in docs/model.md §0: S sourced, D derived, E estimate; a range is the physical range the value must stay in; \"calibrated\" values were fitted to the Seed's results inside their ranges (docs/results.md, \"Calibration to the Seed\").".into()));
    // Values that differ between vehicles sharing a key.
    if s.vehicles.len() > 1 {
        let mut keys: Vec<&str> = Vec::new();
        for v in &s.vehicles {
            for p in &v.parameters {
                if !keys.contains(&p.key.as_str()) {
                    keys.push(&p.key);
                }
            }
        }
        let val = |v: &StoredVehicle, k: &str| {
            v.parameters
                .iter()
                .find(|p| p.key == k)
                .map(|p| p.value.clone())
        };
        let rows: Vec<Vec<String>> = keys
            .iter()
            .filter(|k| {
                let vals: Vec<String> = s.vehicles.iter().filter_map(|v| val(v, k)).collect();
                vals.len() >= 2 && vals.iter().any(|x| *x != vals[0])
            })
            .map(|k| {
                let mut r = vec![format!("`{k}`")];
                r.extend(
                    s.vehicles
                        .iter()
                        .map(|v| val(v, k).unwrap_or_else(|| "–".into())),
                );
                r
            })
            .collect();
        if !rows.is_empty() {
            let mut head = vec!["parameter that differs (– : not in that vehicle)".to_string()];
            head.extend(s.vehicles.iter().map(|v| v.label.clone()));
            doc.push(Block::Table {
                caption: String::new(),
                head,
                rows,
            });
        }
    }
    // Values at an end of their stated range (within 5 % of its width): where a calibration
    // leaned on the range, or a design sits at the limit of what the files vouch for.
    let mut at_end: Vec<String> = Vec::new();
    for v in &s.vehicles {
        for p in &v.parameters {
            let (Some((lo, hi)), Ok(x)) = (p.range, p.value.parse::<f64>()) else {
                continue;
            };
            let f = (x - lo) / (hi - lo);
            if hi > lo && !(0.05..=0.95).contains(&f) {
                let line = format!("`{}` = {} in [{lo}, {hi}]", p.key, p.value);
                let line = if p.key.starts_with("hull.") {
                    line
                } else {
                    format!("{}: {line}", v.label)
                };
                if !at_end.contains(&line) {
                    at_end.push(line);
                }
            }
        }
    }
    if !at_end.is_empty() {
        doc.push(Block::Para(format!(
            "{} value(s) lie at an end of their stated range (within 5 % of its width):",
            at_end.len()
        )));
        doc.push(Block::List(at_end));
    }
    let row = |p: &StoredParameter| {
        vec![
            format!("`{}`", p.key),
            p.value.clone(),
            p.tag.clone().unwrap_or_else(|| "–".into()),
            p.range
                .map_or_else(|| "–".into(), |(lo, hi)| format!("[{lo}, {hi}]")),
            p.provenance.clone(),
        ]
    };
    let head = || {
        ["key", "value", "tag", "range", "source"]
            .map(String::from)
            .to_vec()
    };
    // The hull once, when every vehicle includes the same hull file with the same values.
    let hull_of = |v: &StoredVehicle| -> Vec<(String, String)> {
        v.parameters
            .iter()
            .filter(|p| p.key.starts_with("hull."))
            .map(|p| (p.key.clone(), p.value.clone()))
            .collect()
    };
    let shared_hull = s.vehicles.len() > 1
        && s.vehicles[0].hull_file.is_some()
        && s.vehicles.iter().all(|v| {
            v.hull_file == s.vehicles[0].hull_file && hull_of(v) == hull_of(&s.vehicles[0])
        });
    if shared_hull {
        let v = &s.vehicles[0];
        let rows: Vec<Vec<String>> = v
            .parameters
            .iter()
            .filter(|p| p.key.starts_with("hull."))
            .map(row)
            .collect();
        doc.push(Block::Details(
            format!(
                "the hull, shared by every vehicle: `{}` ({} parameters)",
                v.hull_file.clone().unwrap_or_default(),
                rows.len()
            ),
            vec![Block::Table {
                caption: String::new(),
                head: head(),
                rows,
            }],
        ));
    }
    for v in &s.vehicles {
        let own: Vec<&StoredParameter> = v
            .parameters
            .iter()
            .filter(|p| !(shared_hull && p.key.starts_with("hull.")))
            .collect();
        doc.push(Block::Details(
            format!(
                "{}: {} {}parameters ({})",
                v.label,
                own.len(),
                if shared_hull { "own " } else { "" },
                v.name
            ),
            vec![Block::Table {
                caption: String::new(),
                head: head(),
                rows: own.into_iter().map(row).collect(),
            }],
        ));
    }
    Ok(())
}

/// Adds the comparison stored in `dir/comparison/` (a study's baseline against its best
/// design), under `heading`, with its figures rendered into `dir`; nothing when there is none.
///
/// # Errors
/// A [`ReportError`] naming the malformed file or the figure that could not be drawn.
pub fn embed(dir: &Path, heading: &str, doc: &mut Doc) -> Result<(), ReportError> {
    let sub = dir.join("comparison");
    if !sub.join("comparison.json").is_file() {
        return Ok(());
    }
    doc.push(Block::Heading(2, heading.into()));
    let (s, traces) = load(&sub)?;
    sections(dir, &sub, &s, &traces, doc)
}

/// How a report states the change rule of [`crate::display`].
pub(crate) const CHANGE_RULE: &str = "A change is given as a percentage of the baseline only when |baseline| ≥ max(10⁻⁶ × the largest |value| in the row, the unit's floor: 0.1 mm, 0.1 mm/s, 0.1 ms, 0.1 mA, 0.001°, 0.001 %, 1 mW, 10⁻⁶ for a ratio); otherwise in the metric's own units.";

fn run(v: &StoredVehicle, m: Maneuver) -> Option<&crate::study::comparison::StoredRun> {
    v.runs.iter().find(|r| r.maneuver == m)
}

/// Metric `k` of manoeuvre `m` for each vehicle (NaN where it does not apply or the run
/// failed).
fn metric_values(s: &Stored, m: Maneuver, k: &str) -> Vec<f64> {
    s.vehicles
        .iter()
        .map(|v| {
            run(v, m)
                .and_then(|r| r.metrics.get(k).copied().flatten())
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// The metrics of a stored comparison as a console table: metric, unit, one column per
/// vehicle (by its label), values to [`crate::display::DIGITS`] significant digits, "—"
/// where a metric does not apply or the run failed.
#[must_use]
pub fn console_table(s: &Stored) -> crate::display::Table {
    let mut head = vec!["metric".to_string(), "unit".to_string()];
    head.extend(s.vehicles.iter().map(|v| v.label.clone()));
    let mut t = crate::display::Table::new(head);
    for &m in &s.maneuvers {
        for k in m.metric_names() {
            let mut row = vec![quantity(m, k), crate::display::unit(k)];
            row.extend(
                metric_values(s, m, k)
                    .into_iter()
                    .map(crate::display::value),
            );
            t.push(row);
        }
    }
    t
}

/// One manoeuvre's metrics: metric, unit, one column per vehicle, then each vehicle's change
/// against the first.
fn metrics_table(s: &Stored, m: Maneuver) -> Block {
    let first = &s.vehicles[0];
    let mut head = vec!["metric".to_string(), "unit".to_string()];
    head.extend(s.vehicles.iter().map(|v| v.label.clone()));
    for v in s.vehicles.iter().skip(1) {
        head.push(format!("{} − {}", v.label, first.label));
    }
    let rows = m
        .metric_names()
        .iter()
        .map(|k| {
            let vals = metric_values(s, m, k);
            let unit = crate::display::unit(k);
            let row_max = vals
                .iter()
                .filter(|x| x.is_finite())
                .fold(0.0_f64, |a, x| a.max(x.abs()));
            let mut row = vec![quantity(m, k), unit.clone()];
            row.extend(s.vehicles.iter().zip(&vals).map(|(v, &x)| {
                let failed = run(v, m).is_none_or(|r| r.error.is_some());
                if !x.is_finite() && failed {
                    format!("{} (run failed)", crate::display::NOT_APPLICABLE)
                } else {
                    crate::display::value(x)
                }
            }));
            row.extend(
                vals.iter()
                    .skip(1)
                    .map(|&x| crate::display::change(vals[0], x, row_max, &unit)),
            );
            row
        })
        .collect();
    Block::Table {
        caption: format!("{} ({})", maneuver_title(m), m.name()),
        head,
        rows,
    }
}

fn maneuver_title(m: Maneuver) -> &'static str {
    match m {
        Maneuver::Step => "Servo ±30° step",
        Maneuver::Surge => "Forward run at maximum input",
        Maneuver::Turn => "Turning circle",
        Maneuver::Zigzag => "20/20 zig-zag",
        Maneuver::Stability => "Directional stability of the straight run",
    }
}

/// Builds `report.html` and `report.md` of a comparison folder from its stored tables.
///
/// # Errors
/// A [`ReportError`] naming the missing file or the figure that could not be drawn.
pub fn build(dir: &Path) -> Result<Doc, ReportError> {
    let (s, df) = load(dir)?;
    let mut doc = Doc::new(format!("{}: design comparison", s.name));
    if !s.description.is_empty() {
        doc.push(Block::Para(s.description.clone()));
    }
    doc.push(Block::Para(format!(
        "{} vehicles through {} manoeuvres with `{}`.",
        s.vehicles.len(),
        s.maneuvers.len(),
        s.model_version
    )));
    sections(dir, dir, &s, &df, &mut doc)?;
    super::write_doc(dir, &doc)?;
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two vehicles' surge runs: the propeller's servo amplitude does not apply (null), the
    /// tendon vehicle's drift is nearly zero, and the propeller's turn failed.
    fn stored() -> Stored {
        let vehicle = |label: &str, kind: &str, amplitude: serde_json::Value, drift: f64| {
            serde_json::json!({
                "label": label, "name": label, "kind": kind, "file": "f", "resolved": "r",
                "dt_fast_s": 1e-4, "dt_vehicle_s": 1e-3, "parameters": [],
                "runs": [
                    {"maneuver": "surge", "error": null, "wall_time_s": 0.1, "metrics": {
                        "servo_amplitude_deg": amplitude, "steady_drift": drift,
                        "steady_surge_speed_m_s": if kind == "tendon" { 0.58 } else { 0.62 }}},
                    {"maneuver": "turn", "error": if kind == "tendon" { serde_json::Value::Null } else { "diverged".into() },
                     "wall_time_s": 0.1, "metrics": {"steady_turn_radius_m": if kind == "tendon" { serde_json::json!(1.1) } else { serde_json::Value::Null }}}
                ]
            })
        };
        serde_json::from_value(serde_json::json!({
            "kind": "comparison", "name": "t", "description": "", "model_version": "v",
            "seed_reference": false, "maneuvers": ["surge", "turn"], "wall_time_s": 0.2,
            "simulation_time_s": 0.2, "threads": 1,
            "vehicles": [
                vehicle("tendon", "tendon", serde_json::json!(42.8), 1e-8),
                vehicle("propeller", "propeller", serde_json::Value::Null, 5.6e-4),
            ]
        }))
        .unwrap()
    }

    fn rows(b: &Block) -> (&[String], &[Vec<String>]) {
        match b {
            Block::Table { head, rows, .. } => (head, rows),
            _ => panic!("not a table"),
        }
    }

    fn row<'a>(rows: &'a [Vec<String>], key: &str) -> &'a [String] {
        rows.iter().find(|r| r[0] == key).unwrap()
    }

    #[test]
    fn a_metric_that_does_not_apply_is_a_dash_with_no_change_and_never_zero() {
        let s = stored();
        let t = metrics_table(&s, Maneuver::Surge);
        let (head, body) = rows(&t);
        assert_eq!(
            head,
            [
                "metric",
                "unit",
                "tendon",
                "propeller",
                "propeller − tendon"
            ]
        );
        let r = row(body, "surge.servo_amplitude_deg");
        assert_eq!(r[1..], ["°", "42.80", "—", "—"]);
        // A failed run says so.
        let t = metrics_table(&s, Maneuver::Turn);
        let r = row(rows(&t).1, "turn.steady_turn_radius_m");
        assert_eq!(r[3], "— (run failed)");
        assert_eq!(r[4], "—");
    }

    #[test]
    fn a_change_from_a_near_zero_baseline_is_in_the_metrics_units_not_a_percentage() {
        let t = metrics_table(&stored(), Maneuver::Surge);
        let body = rows(&t).1;
        let drift = row(body, "surge.steady_drift");
        assert!(!drift[4].contains('%'), "{drift:?}");
        let speed = row(body, "surge.steady_surge_speed_m_s");
        assert_eq!(speed[4], "+0.04000 (+6.90 %)");
    }

    #[test]
    fn the_console_table_names_every_vehicle_and_unit() {
        let text = console_table(&stored()).render("");
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        assert_eq!(head, ["metric", "unit", "tendon", "propeller"]);
        assert!(text.contains("surge.servo_amplitude_deg"), "{text}");
        let amp = text
            .lines()
            .find(|l| l.starts_with("surge.servo_amplitude_deg"))
            .unwrap();
        assert!(amp.ends_with('—') && amp.contains("42.80"), "{amp}");
    }
}
