//! Design comparison: any number of vehicle files through the same manoeuvres, stored as
//! tables (`comparison.json`, `metrics.csv`, `traces.parquet`, the resolved vehicle files) and
//! reported with the Seed's figures 3, 5, 8, 9 and 10 overlaid (one colour per vehicle
//! throughout; propeller vehicles dashed, as in the Seed).
//!
//! Three commands use it: `robosalmon run` on a `kind = "comparison"` file (the Seed's
//! comparison, `studies/seed_comparison.toml`), `robosalmon compare A.toml B.toml …`, and every
//! study, which compares its best design with its baseline. [`build`] makes the report from the
//! stored tables alone, so `robosalmon report DIR` never simulates.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use polars::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::doc::{change, num, Block, Doc};
use super::plots::{render, render_panels, Figure, Series, REFERENCE};
use super::table::{trajectory_columns, write_csv, write_parquet};
use super::{werr, ReportError};
use crate::config::{VehicleConfig, VehicleKind, MODEL_VERSION};
use crate::maneuver::Maneuver;
use crate::seed::{SEED_CLAIMS, SEED_VALUES};

/// One vehicle of a comparison.
#[derive(Debug, Clone)]
pub struct Entry {
    /// Label in tables and legends.
    pub label: String,
    /// The vehicle.
    pub cfg: VehicleConfig,
    /// The file whose comments give each value's provenance (usually the vehicle file).
    pub provenance_file: Option<PathBuf>,
    /// Notes that replace the provenance of some keys (a study's design variables).
    pub notes: BTreeMap<String, String>,
}

impl Entry {
    /// An entry whose provenance comes from its own file's comments.
    #[must_use]
    pub fn new(label: impl Into<String>, cfg: VehicleConfig) -> Self {
        let provenance_file = Some(cfg.path.clone());
        Self {
            label: label.into(),
            cfg,
            provenance_file,
            notes: BTreeMap::new(),
        }
    }
}

/// What a comparison is and how it is reported.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Name (report title).
    pub name: String,
    /// One sentence on its purpose.
    pub description: String,
    /// The manoeuvres, in order.
    pub maneuvers: Vec<Maneuver>,
    /// Show the Seed's numbers and findings beside the model's.
    pub seed_reference: bool,
}

/// One stored run (vehicle × manoeuvre).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredRun {
    /// The manoeuvre.
    pub maneuver: Maneuver,
    /// Why it failed (`None`: it ran).
    pub error: Option<String>,
    /// Wall-clock time of the simulation (s).
    pub wall_time_s: f64,
    /// Metrics by name (null when not defined).
    pub metrics: BTreeMap<String, Option<f64>>,
}

/// One parameter of a vehicle, with its provenance.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredParameter {
    /// Key path (`hull.mass_kg`).
    pub key: String,
    /// Value as written in TOML.
    pub value: String,
    /// The source or justification the file gives, the comment of the vehicle file, or how
    /// the value came about.
    pub provenance: String,
    /// Provenance tag `S`, `D` or `E`, when the file gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tag: Option<String>,
    /// Stated physical range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<(f64, f64)>,
}

/// One stored vehicle.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredVehicle {
    /// Label.
    pub label: String,
    /// The vehicle's own name.
    pub name: String,
    /// `tendon` or `propeller`.
    pub kind: VehicleKind,
    /// The vehicle file as given.
    pub file: String,
    /// Resolved vehicle file in the folder.
    pub resolved: String,
    /// The hull file it includes (`None`: an inline hull).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull_file: Option<String>,
    /// Fast (actuator) step (s).
    pub dt_fast_s: f64,
    /// Vehicle step (s).
    pub dt_vehicle_s: f64,
    /// Parameters with provenance.
    pub parameters: Vec<StoredParameter>,
    /// Runs, in the order of the manoeuvres.
    pub runs: Vec<StoredRun>,
}

/// `comparison.json`: everything about a comparison but its time series.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Stored {
    /// Always `comparison`.
    pub kind: String,
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Model version that made it.
    pub model_version: String,
    /// Show the Seed's values.
    pub seed_reference: bool,
    /// Manoeuvres.
    pub maneuvers: Vec<Maneuver>,
    /// Wall-clock time of all simulations (s).
    pub wall_time_s: f64,
    /// Sum of the simulations' own times (s).
    pub simulation_time_s: f64,
    /// Threads used.
    pub threads: usize,
    /// Vehicles, in order.
    pub vehicles: Vec<StoredVehicle>,
}

/// Columns kept of each trajectory for the figures (SI, angles in degrees).
const TRACE_COLUMNS: [(&str, &str, bool); 9] = [
    ("t_s", "t_s", false),
    ("servo_cmd_rad", "servo_cmd_deg", true),
    ("servo_rad", "servo_deg", true),
    ("fin_tip_y_m", "fin_tip_y_m", false),
    ("fin_angle_rad", "fin_angle_deg", true),
    ("u_m_s", "u_m_s", false),
    ("x_m", "x_m", false),
    ("y_m", "y_m", false),
    ("psi_rad", "psi_deg", true),
];

/// A comparison simulated and ready to be written.
#[derive(Debug)]
pub struct Simulated {
    stored: Stored,
    traces: DataFrame,
    resolved: Vec<String>,
}

/// Provenance comments of a vehicle file by key path: the comment after `key = value`, with
/// the comment lines that continue it; a table header's comment applies to its keys that have
/// none of their own.
#[must_use]
pub fn provenance(text: &str) -> BTreeMap<String, String> {
    fn comment_of(line: &str) -> Option<&str> {
        let mut in_str = false;
        for (i, c) in line.char_indices() {
            match c {
                '"' => in_str = !in_str,
                '#' if !in_str => return Some(line[i + 1..].trim()),
                _ => {}
            }
        }
        None
    }
    let mut out = BTreeMap::new();
    let mut section = String::new();
    let mut section_note: Option<String> = None;
    let mut last_key: Option<String> = None;
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with('#') {
            // A comment line indented under a commented key continues that key's comment.
            if line.starts_with(' ') {
                if let Some(k) = &last_key {
                    if let Some(v) = out.get_mut(k) {
                        let v: &mut String = v;
                        v.push(' ');
                        v.push_str(t.trim_start_matches('#').trim());
                    }
                }
            } else {
                last_key = None;
            }
            continue;
        }
        if let Some(rest) = t.strip_prefix('[') {
            let name = rest
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .trim_matches('[');
            section = name.to_string();
            section_note = comment_of(t).map(str::to_string);
            last_key = None;
            continue;
        }
        if let Some((k, _)) = t.split_once('=') {
            let key = k.trim().trim_matches('"');
            let path = if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            };
            let note = comment_of(t)
                .map(str::to_string)
                .or_else(|| section_note.as_ref().map(|s| format!("([{section}]) {s}")));
            if let Some(n) = note {
                out.insert(path.clone(), n);
                last_key = Some(path);
            } else {
                last_key = None;
            }
        }
    }
    out
}

fn flatten(t: &toml::Table, out: &mut Vec<(String, String)>) {
    for (path, v) in crate::config::leaves(t) {
        match v {
            toml::Value::Float(f) => out.push((path, crate::config::format_f64(*f))),
            toml::Value::String(p) if Path::new(p).is_absolute() => {
                out.push((path, format!("\"{}\"", display_path(Path::new(p)))));
            }
            other => out.push((path, other.to_string())),
        }
    }
}

/// A path as a reader should see it: relative to the working folder or to the crate, never
/// this machine's absolute location.
#[must_use]
pub fn display_path(p: &Path) -> String {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    if let Ok(r) = p.strip_prefix(crate_dir) {
        return r.display().to_string();
    }
    if let Ok(cwd) = std::env::current_dir() {
        if let Ok(r) = p.strip_prefix(&cwd) {
            return r.display().to_string();
        }
    }
    if p.is_absolute() {
        return p
            .file_name()
            .map_or_else(|| p.display().to_string(), |f| f.to_string_lossy().into());
    }
    p.display().to_string()
}

fn slug(s: &str) -> String {
    let s: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    let s = s.trim_matches('_').to_string();
    let mut out = String::new();
    for c in s.chars() {
        if !(c == '_' && out.ends_with('_')) {
            out.push(c);
        }
    }
    out
}

/// Simulates every entry through every manoeuvre on the rayon pool (results in entry ×
/// manoeuvre order whatever the thread count).
///
/// # Errors
/// A resolved vehicle file that does not parse (not expected).
pub fn simulate(setup: &Setup, entries: &[Entry]) -> Result<Simulated, ReportError> {
    let t0 = Instant::now();
    let jobs: Vec<(usize, Maneuver)> = (0..entries.len())
        .flat_map(|i| setup.maneuvers.iter().map(move |&m| (i, m)))
        .collect();
    let results: Vec<_> = jobs
        .par_iter()
        .map(|&(i, m)| {
            let t = Instant::now();
            let r = entries[i].cfg.run(m).map_err(|e| e.to_string());
            (r, t.elapsed().as_secs_f64())
        })
        .collect();
    let wall = t0.elapsed().as_secs_f64();
    let mut vehicles = Vec::new();
    let mut resolved = Vec::new();
    let (mut c_vehicle, mut c_maneuver) = (Vec::<u32>::new(), Vec::<&str>::new());
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); TRACE_COLUMNS.len()];
    let mut busy = 0.0;
    for (i, e) in entries.iter().enumerate() {
        let mut flat = Vec::new();
        flatten(e.cfg.tree(), &mut flat);
        let notes = e
            .provenance_file
            .as_ref()
            .and_then(|p| std::fs::read_to_string(p).ok())
            .map(|t| provenance(&t))
            .unwrap_or_default();
        let parameters = flat
            .into_iter()
            .map(|(key, value)| {
                let a = e.cfg.annotation(&key);
                let provenance = e
                    .notes
                    .get(&key)
                    .cloned()
                    .or_else(|| a.filter(|a| !a.source.is_empty()).map(|a| a.source.clone()))
                    .or_else(|| notes.get(&key).cloned())
                    .unwrap_or_else(|| "default (not set in the vehicle file)".into());
                StoredParameter {
                    key,
                    value,
                    provenance,
                    tag: a.and_then(|a| a.tag).map(|t| t.letter().to_string()),
                    range: a.and_then(|a| a.range),
                }
            })
            .collect();
        let mut runs = Vec::new();
        for (k, &m) in setup.maneuvers.iter().enumerate() {
            let (r, dt) = &results[i * setup.maneuvers.len() + k];
            busy += dt;
            let (error, metrics) = match r {
                Ok((met, traj)) => {
                    let all = trajectory_columns(traj);
                    for (j, (src, _, deg)) in TRACE_COLUMNS.iter().enumerate() {
                        let v = &all.iter().find(|c| c.0 == *src).map(|c| &c.1);
                        if let Some(v) = v {
                            cols[j]
                                .extend(v.iter().map(|&x| if *deg { x.to_degrees() } else { x }));
                        }
                    }
                    c_vehicle.extend(std::iter::repeat_n(i as u32, traj.len()));
                    c_maneuver.extend(std::iter::repeat_n(m.name(), traj.len()));
                    (
                        None,
                        met.list()
                            .into_iter()
                            .map(|(k, v)| (k.to_string(), v.is_finite().then_some(v)))
                            .collect(),
                    )
                }
                Err(why) => (
                    Some(why.clone()),
                    m.metric_names()
                        .iter()
                        .map(|k| ((*k).to_string(), None))
                        .collect(),
                ),
            };
            runs.push(StoredRun {
                maneuver: m,
                error,
                wall_time_s: *dt,
                metrics,
            });
        }
        let file_name = format!("vehicles/{}_{}.toml", i + 1, slug(&e.label));
        resolved.push(e.cfg.annotated_toml());
        vehicles.push(StoredVehicle {
            label: e.label.clone(),
            name: e.cfg.name.clone(),
            kind: e.cfg.kind(),
            file: display_path(&e.cfg.path),
            resolved: file_name,
            hull_file: e.cfg.hull_file().map(display_path),
            dt_fast_s: e.cfg.sim.dt_fast_s,
            dt_vehicle_s: e.cfg.sim.dt_vehicle_s,
            parameters,
            runs,
        });
    }
    let n = c_vehicle.len();
    let mut columns = vec![
        Column::new("vehicle".into(), c_vehicle),
        Column::new("maneuver".into(), c_maneuver),
    ];
    for ((_, name, _), v) in TRACE_COLUMNS.iter().zip(cols) {
        columns.push(Column::new((*name).into(), v));
    }
    let traces = DataFrame::new(n, columns).map_err(|e| werr(Path::new("traces"), e))?;
    Ok(Simulated {
        stored: Stored {
            kind: "comparison".into(),
            name: setup.name.clone(),
            description: setup.description.clone(),
            model_version: MODEL_VERSION.into(),
            seed_reference: setup.seed_reference,
            maneuvers: setup.maneuvers.clone(),
            wall_time_s: wall,
            simulation_time_s: busy,
            threads: rayon::current_num_threads(),
            vehicles,
        },
        traces,
        resolved,
    })
}

/// Writes the comparison's tables into `dir` (created if needed): `comparison.json`,
/// `metrics.csv`, `traces.parquet`, `vehicles/*.toml`.
///
/// # Errors
/// A [`ReportError`] naming the file.
pub fn write_tables(dir: &Path, sim: &mut Simulated) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir.join("vehicles")).map_err(|e| werr(dir, e))?;
    for (v, text) in sim.stored.vehicles.iter().zip(&sim.resolved) {
        let p = dir.join(&v.resolved);
        std::fs::write(&p, text).map_err(|e| werr(&p, e))?;
    }
    let p = dir.join("comparison.json");
    let json = serde_json::to_string_pretty(&sim.stored).map_err(|e| werr(&p, e))?;
    std::fs::write(&p, json + "\n").map_err(|e| werr(&p, e))?;
    let mut csv = String::from("vehicle,maneuver,metric,value\n");
    for v in &sim.stored.vehicles {
        for r in &v.runs {
            for (k, x) in &r.metrics {
                csv.push_str(&format!(
                    "\"{}\",{},{k},{}\n",
                    v.label.replace('"', "\"\""),
                    r.maneuver.name(),
                    x.map_or_else(String::new, |x| format!("{x}"))
                ));
            }
        }
    }
    let p = dir.join("metrics.csv");
    std::fs::write(&p, csv).map_err(|e| werr(&p, e))?;
    let p = dir.join("traces.parquet");
    write_parquet(&mut sim.traces, &p).map_err(|e| werr(&p, e))?;
    let p = dir.join("traces.csv");
    write_csv(&mut sim.traces, &p).map_err(|e| werr(&p, e))
}

/// Reads a stored comparison.
///
/// # Errors
/// A [`ReportError`] naming the missing or malformed file.
pub fn load(dir: &Path) -> Result<(Stored, DataFrame), ReportError> {
    let stored: Stored = super::read_json(&dir.join("comparison.json"))?;
    let traces = super::read_parquet(&dir.join("traces.parquet"))?;
    Ok((stored, traces))
}

/// One vehicle's trace of one manoeuvre: the named columns.
struct Trace {
    cols: BTreeMap<&'static str, Vec<f64>>,
}

impl Trace {
    fn get(&self, name: &str) -> &[f64] {
        self.cols.get(name).map_or(&[], Vec::as_slice)
    }
}

fn traces_of(df: &DataFrame, vehicle: usize, maneuver: Maneuver) -> Result<Trace, String> {
    let v = df
        .column("vehicle")
        .and_then(|c| c.u32().cloned())
        .map_err(|e| e.to_string())?;
    let m = df
        .column("maneuver")
        .and_then(|c| c.str().cloned())
        .map_err(|e| e.to_string())?;
    let rows: Vec<usize> = (0..df.height())
        .filter(|&i| v.get(i) == Some(vehicle as u32) && m.get(i) == Some(maneuver.name()))
        .collect();
    let mut cols = BTreeMap::new();
    for (_, name, _) in TRACE_COLUMNS {
        let c = df
            .column(name)
            .and_then(|c| c.f64().cloned())
            .map_err(|e| e.to_string())?;
        cols.insert(
            name,
            rows.iter().map(|&i| c.get(i).unwrap_or(f64::NAN)).collect(),
        );
    }
    Ok(Trace { cols })
}

/// Labels of the Seed's own reading of each metric (quantity with unit).
fn quantity(maneuver: Maneuver, metric: &str) -> String {
    format!("{}.{metric}", maneuver.name())
}

/// Adds the figures of a stored comparison to `doc`, rendering them into `dir`.
///
/// # Errors
/// A message naming the figure that could not be drawn.
fn figures(dir: &Path, s: &Stored, df: &DataFrame, doc: &mut Doc) -> Result<(), String> {
    let has = |m: Maneuver| s.maneuvers.contains(&m);
    let ok = |i: usize, m: Maneuver| {
        s.vehicles[i]
            .runs
            .iter()
            .any(|r| r.maneuver == m && r.error.is_none())
    };
    let style = |i: usize| s.vehicles[i].kind == VehicleKind::Propeller;
    let mut traces: BTreeMap<(usize, Maneuver), Trace> = BTreeMap::new();
    for i in 0..s.vehicles.len() {
        for &m in &s.maneuvers {
            if ok(i, m) {
                traces.insert((i, m), traces_of(df, i, m)?);
            }
        }
    }
    let labels: Vec<&str> = s.vehicles.iter().map(|v| v.label.as_str()).collect();
    let mut push = |stem: &str, svg: String, caption: String| {
        doc.push(Block::Figure {
            stem: stem.into(),
            svg,
            caption,
        });
    };
    // Fig. 3: servo step responses.
    if has(Maneuver::Step) {
        let mut series = Vec::new();
        let mut first_cmd = None;
        for (i, &label) in labels.iter().enumerate() {
            if let Some(t) = traces.get(&(i, Maneuver::Step)) {
                first_cmd.get_or_insert(i);
                series.push(Series {
                    label,
                    x: t.get("t_s"),
                    y: t.get("servo_deg"),
                    dashed: style(i),
                    markers: false,
                    color: Some(i),
                });
            }
        }
        if let Some(i) = first_cmd {
            let t = &traces[&(i, Maneuver::Step)];
            series.push(Series {
                label: "command",
                x: t.get("t_s"),
                y: t.get("servo_cmd_deg"),
                dashed: false,
                markers: false,
                color: Some(REFERENCE),
            });
            let svg = render(
                &Figure {
                    title: "Servo response to ±30° steps (Seed Fig. 3)",
                    x_label: "time (s)",
                    y_label: "servo output angle (deg)",
                    series,
                    equal_aspect: false,
                },
                dir,
                "fig03_servo_step",
            )?;
            push("fig03_servo_step", svg, "Servo step response (Seed Fig. 3): the tail servo of a tendon-drive vehicle, the rudder servo of a propeller vehicle; grey: the command.".to_string());
        }
    }
    // Fig. 5: tendon-drive tail kinematics over the last seconds of the forward run.
    if has(Maneuver::Surge) {
        let window_s = 5.0;
        let tendon: Vec<usize> = (0..s.vehicles.len())
            .filter(|&i| {
                s.vehicles[i].kind == VehicleKind::Tendon
                    && traces.contains_key(&(i, Maneuver::Surge))
            })
            .collect();
        if !tendon.is_empty() {
            // (vehicle, time, [servo angle, fin-tip position, fin angle]) over the window.
            let mut windows: Vec<(usize, Vec<f64>, [Vec<f64>; 3])> = Vec::new();
            for &i in &tendon {
                let t = &traces[&(i, Maneuver::Surge)];
                let ts = t.get("t_s");
                let end = ts.last().copied().unwrap_or(0.0);
                let k0 = ts.partition_point(|&x| x < end - window_s);
                let w = |n: &str| t.get(n)[k0..].to_vec();
                windows.push((
                    i,
                    w("t_s"),
                    [w("servo_deg"), w("fin_tip_y_m"), w("fin_angle_deg")],
                ));
            }
            let panel = |title, y_label, k: usize| Figure {
                title,
                x_label: "time (s)",
                y_label,
                series: windows
                    .iter()
                    .map(|w| Series {
                        label: labels[w.0],
                        x: &w.1,
                        y: &w.2[k],
                        dashed: false,
                        markers: false,
                        color: Some(w.0),
                    })
                    .collect(),
                equal_aspect: false,
            };
            let figs = [
                panel("servo arm angle", "servo angle (deg)", 0),
                panel(
                    "caudal fin tip amplitude",
                    "fin-tip lateral position (m)",
                    1,
                ),
                panel("caudal fin angle", "fin angle to centreline (deg)", 2),
            ];
            let svg = render_panels(
                "Tendon-drive tail kinematics, last 5 s of the forward run (Seed Fig. 5)",
                &figs,
                dir,
                "fig05_tail_kinematics",
            )?;
            push("fig05_tail_kinematics", svg, format!("Tail kinematics at maximum input (Seed Fig. 5): servo arm angle (top), caudal-fin tip lateral position (middle) and fin angle (bottom), over the last {window_s} s of the forward run. Tendon-drive vehicles only: a propeller vehicle has no tail."));
        }
    }
    // Fig. 8: surge speed, forward run.
    let mut overlay = |m: Maneuver,
                       stem: &str,
                       title: &str,
                       x: &str,
                       xl: &str,
                       y: &str,
                       yl: &str,
                       equal: bool,
                       extra: Vec<(Vec<f64>, Vec<f64>)>,
                       caption: String|
     -> Result<(), String> {
        if !has(m) {
            return Ok(());
        }
        let mut series: Vec<Series<'_>> = (0..s.vehicles.len())
            .filter_map(|i| {
                traces.get(&(i, m)).map(|t| Series {
                    label: labels[i],
                    x: t.get(x),
                    y: t.get(y),
                    dashed: style(i),
                    markers: false,
                    color: Some(i),
                })
            })
            .collect();
        if series.is_empty() {
            return Ok(());
        }
        for (k, (ex, ey)) in extra.iter().enumerate() {
            series.push(Series {
                label: if k == 0 { "reference" } else { "" },
                x: ex,
                y: ey,
                dashed: true,
                markers: false,
                color: Some(REFERENCE),
            });
        }
        let svg = render(
            &Figure {
                title,
                x_label: xl,
                y_label: yl,
                series,
                equal_aspect: equal,
            },
            dir,
            stem,
        )?;
        push(stem, svg, caption);
        Ok(())
    };
    overlay(
        Maneuver::Surge,
        "fig08_surge_speed",
        "Surge speed at maximum input (Seed Fig. 8)",
        "t_s",
        "time (s)",
        "u_m_s",
        "surge speed u (m/s)",
        false,
        Vec::new(),
        "Forward run from rest at maximum input, 1 Hz tail beat or 12 V on the propeller motor (Seed Fig. 8).".to_string(),
    )?;
    overlay(
        Maneuver::Turn,
        "fig09_turning_circle",
        "Turning circle (Seed Fig. 9)",
        "y_m",
        "east y (m)",
        "x_m",
        "north x (m)",
        true,
        Vec::new(),
        "Track of the turning circle: straight approach, then the maximum tail offset or 20° of rudder (Seed Fig. 9; equal axes).".to_string(),
    )?;
    let zig_extra = if has(Maneuver::Zigzag) {
        let t_end = (0..s.vehicles.len())
            .filter_map(|i| traces.get(&(i, Maneuver::Zigzag)))
            .filter_map(|t| t.get("t_s").last().copied())
            .fold(0.0, f64::max);
        vec![
            (vec![0.0, t_end], vec![20.0, 20.0]),
            (vec![0.0, t_end], vec![-20.0, -20.0]),
        ]
    } else {
        Vec::new()
    };
    overlay(
        Maneuver::Zigzag,
        "fig10_zigzag",
        "20/20 zig-zag: heading (Seed Fig. 10)",
        "t_s",
        "time (s)",
        "psi_deg",
        "heading psi (deg)",
        false,
        zig_extra,
        "20/20 zig-zag after a straight approach; grey dashed: the ±20° switching headings (Seed Fig. 10).".to_string(),
    )?;
    Ok(())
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
                crate::seed::number_verdict(sv, ours).1,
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
/// metrics table, the run settings and the parameters with provenance.
///
/// # Errors
/// A [`ReportError`] naming the figure that could not be drawn.
pub fn sections(dir: &Path, s: &Stored, df: &DataFrame, doc: &mut Doc) -> Result<(), ReportError> {
    if s.seed_reference {
        doc.push(Block::Heading(2, "Against the Seed".into()));
        doc.push(Block::Para("The Seed (Watts, McGookin & Macauley) gives two pairs of numbers, the steady turning radius and the 20/20 zig-zag overshoot, and orderings between the vehicles; its overshoot percentages are read as 100 × overshoot angle / 20° (docs/model.md §8.2). The tendon-drive vehicle's turn and zig-zag metrics are means over execute instants spread evenly over one tail beat (their range is shown); a number is reached when the model comes within the stated tolerance, and a number that is not reached is given with the best the joint calibration could reach for it inside the stated ranges.".into()));
        seed_tables(s, doc);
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
    figures(dir, s, df, doc).map_err(|e| werr(dir, e))?;
    doc.push(Block::Heading(2, "Metrics".into()));
    let first = &s.vehicles[0];
    for &m in &s.maneuvers {
        let mut head = vec!["metric".to_string()];
        head.extend(s.vehicles.iter().map(|v| v.label.clone()));
        for v in s.vehicles.iter().skip(1) {
            head.push(format!("{} − {}", v.label, first.label));
        }
        let run = |v: &StoredVehicle| v.runs.iter().find(|r| r.maneuver == m).cloned();
        let rows = m
            .metric_names()
            .iter()
            .map(|k| {
                let vals: Vec<f64> = s
                    .vehicles
                    .iter()
                    .map(|v| {
                        run(v)
                            .and_then(|r| r.metrics.get(*k).copied().flatten())
                            .unwrap_or(f64::NAN)
                    })
                    .collect();
                let mut row = vec![quantity(m, k)];
                row.extend(vals.iter().map(|&x| num(x, 4)));
                row.extend(vals.iter().skip(1).map(|&x| change(vals[0], x, 4)));
                row
            })
            .collect();
        doc.push(Block::Table {
            caption: format!("{} ({})", maneuver_title(m), m.name()),
            head,
            rows,
        });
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
        doc.push(Block::Para("Failed runs (their metrics show as –):".into()));
        doc.push(Block::List(failed));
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
    doc.push(Block::Para("Tags as in docs/model.md §0: S sourced, D derived, E estimate; a range is the physical range the value must stay in; \"calibrated\" values were fitted to the Seed's results inside their ranges (README, Calibration to the Seed).".into()));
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
    sections(dir, &s, &traces, doc)
}

fn maneuver_title(m: Maneuver) -> &'static str {
    match m {
        Maneuver::Step => "Servo ±30° step",
        Maneuver::Surge => "Forward run at maximum input",
        Maneuver::Turn => "Turning circle",
        Maneuver::Zigzag => "20/20 zig-zag",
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
    sections(dir, &s, &df, &mut doc)?;
    super::write_doc(dir, &doc)?;
    Ok(doc)
}

/// Simulates, writes the tables and the report into `dir` (the staging folder of a claimed
/// output, see [`crate::outdir`]).
///
/// # Errors
/// A [`ReportError`] naming the file.
pub fn run(dir: &Path, setup: &Setup, entries: &[Entry]) -> Result<Doc, ReportError> {
    let mut sim = simulate(setup, entries)?;
    write_tables(dir, &mut sim)?;
    build(dir)
}

/// Simulates and writes only the tables into `dir`, a sub-folder of a claimed output folder
/// (replaced if it is there), for a report that embeds the comparison in its own (a study's
/// best design against its baseline).
///
/// # Errors
/// A [`ReportError`] naming the file.
pub fn run_tables(dir: &Path, setup: &Setup, entries: &[Entry]) -> Result<(), ReportError> {
    let mut sim = simulate(setup, entries)?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| werr(dir, e))?;
    }
    write_tables(dir, &mut sim)
}

/// A `kind = "comparison"` file (`studies/seed_comparison.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonFile {
    /// Always `comparison`.
    pub kind: String,
    /// Name (report title, default output folder `reports/<name>`).
    pub name: String,
    /// One sentence on its purpose.
    #[serde(default)]
    pub description: String,
    /// Output folder.
    #[serde(default)]
    pub out: Option<String>,
    /// Show the Seed's numbers and findings.
    #[serde(default)]
    pub seed_reference: bool,
    /// Manoeuvres (default: all four).
    #[serde(default)]
    pub maneuvers: Option<Vec<Maneuver>>,
    /// Overrides `key.path=value` of every vehicle that has the key (a hull key: every
    /// vehicle, since they share the hull), applied before each vehicle's own `set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// The vehicles.
    pub vehicles: Vec<ComparisonVehicle>,
}

/// One vehicle of a comparison file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonVehicle {
    /// Label (default: the file's stem).
    #[serde(default)]
    pub label: Option<String>,
    /// `tendon`, `propeller` or a vehicle file relative to the comparison file.
    pub file: String,
    /// Overrides `key.path=value` of this vehicle only.
    #[serde(default)]
    pub set: Vec<String>,
}

/// Errors of a comparison file or command line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// The file does not parse or has a bad value.
    #[error("{path}:{line}: {message}")]
    Spec {
        /// The file.
        path: PathBuf,
        /// Line (0: unknown).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A vehicle does not load.
    #[error(transparent)]
    Vehicle(#[from] crate::error::LoadError),
    /// Writing failed.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// Unique labels: a repeated label gets ` (2)`, ` (3)`, ….
#[must_use]
pub fn unique_labels(labels: Vec<String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in labels {
        let mut cand = l.clone();
        let mut k = 2;
        while out.contains(&cand) {
            cand = format!("{l} ({k})");
            k += 1;
        }
        out.push(cand);
    }
    out
}

/// The label a vehicle argument gets by default: its file stem.
#[must_use]
pub fn default_label(arg: &str) -> String {
    Path::new(arg)
        .file_stem()
        .map_or_else(|| arg.to_string(), |s| s.to_string_lossy().into_owned())
}

/// 1-based line of the first line starting with `key` (0 when none).
fn line_of_text(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().starts_with(key))
        .map_or(0, |i| i + 1)
}

/// Loads a comparison file: its setup, its vehicles and its output folder.
///
/// # Errors
/// A [`CompareError`] naming the file and line, or the vehicle that does not load.
pub fn load_file(path: &Path, text: &str) -> Result<(Setup, Vec<Entry>, PathBuf), CompareError> {
    let spec_err = |line: usize, message: String| CompareError::Spec {
        path: path.to_path_buf(),
        line,
        message,
    };
    let f: ComparisonFile = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map_or(0, |s| text[..s.start].matches('\n').count() + 1);
        spec_err(line, e.message().trim().to_string())
    })?;
    if f.vehicles.len() < 2 {
        return Err(spec_err(
            0,
            format!(
                "`vehicles`: a comparison needs two or more vehicles, the file has {}",
                f.vehicles.len()
            ),
        ));
    }
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut entries = Vec::new();
    let labels = unique_labels(
        f.vehicles
            .iter()
            .map(|v| v.label.clone().unwrap_or_else(|| default_label(&v.file)))
            .collect(),
    );
    let mut bases = Vec::new();
    for v in &f.vehicles {
        let arg = match v.file.as_str() {
            "tendon" | "propeller" => v.file.clone(),
            p if Path::new(p).is_absolute() => p.to_string(),
            p => dir.join(p).to_string_lossy().into_owned(),
        };
        let tree: toml::Table = VehicleConfig::load(&arg, &[])?.tree().clone();
        bases.push((arg, tree));
    }
    // A comparison-wide override applies to every vehicle that has its key.
    let has = |tree: &toml::Table, set: &str| {
        set.split_once('=')
            .is_some_and(|(k, _)| crate::provenance::value_at(tree, k.trim()).is_some())
    };
    if let Some(bad) = f.set.iter().find(|s| !bases.iter().any(|(_, t)| has(t, s))) {
        return Err(spec_err(
            line_of_text(text, "set"),
            format!("set `{bad}`: no vehicle of this comparison has that key"),
        ));
    }
    for ((v, label), (arg, tree)) in f.vehicles.iter().zip(labels).zip(&bases) {
        let sets: Vec<String> = f
            .set
            .iter()
            .filter(|s| has(tree, s))
            .chain(&v.set)
            .cloned()
            .collect();
        let cfg = VehicleConfig::load(arg, &sets)?;
        entries.push(Entry::new(label, cfg));
    }
    let maneuvers = f.maneuvers.unwrap_or_else(|| Maneuver::ALL.to_vec());
    if maneuvers.is_empty() {
        return Err(spec_err(
            0,
            "`maneuvers`: at least one manoeuvre is needed".into(),
        ));
    }
    let out = PathBuf::from(f.out.unwrap_or_else(|| format!("reports/{}", f.name)));
    Ok((
        Setup {
            name: f.name,
            description: f.description,
            maneuvers,
            seed_reference: f.seed_reference,
        },
        entries,
        out,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn provenance_reads_key_comments_continuations_and_section_notes() {
        let text = "kind = \"tendon\"   # the kind\n[hull]\nmass_kg = 7.0   # [D] from volume\n                # and density\nname = \"a#b\"\n[servo]   # [S] Hitec\ngear_ratio = 230.0\n";
        let p = provenance(text);
        assert_eq!(p["kind"], "the kind");
        assert_eq!(p["hull.mass_kg"], "[D] from volume and density");
        assert!(!p.contains_key("hull.name"));
        assert_eq!(p["servo.gear_ratio"], "([servo]) [S] Hitec");
    }

    #[test]
    fn labels_are_made_unique_and_paths_relative() {
        assert_eq!(
            unique_labels(vec!["a".into(), "a".into(), "b".into(), "a".into()]),
            vec!["a", "a (2)", "b", "a (3)"]
        );
        assert_eq!(default_label("x/y/best.toml"), "best");
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/vehicles/tendon.toml");
        assert_eq!(display_path(&p), "data/vehicles/tendon.toml");
        assert_eq!(slug("Tendon drive (v2)"), "tendon_drive_v2");
    }
}
