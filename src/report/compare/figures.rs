//! The figures of a comparison's report, from its stored traces: the Seed's figures 3
//! (servo steps), 5 (tail kinematics), 8 (surge speed), 9 (turning circle) and 10 (zig-zag),
//! one colour per vehicle throughout, propeller vehicles dashed as in the Seed.

use std::collections::BTreeMap;
use std::path::Path;

use polars::prelude::*;

use crate::config::VehicleKind;
use crate::maneuver::Maneuver;
use crate::report::doc::{Block, Doc};
use crate::report::plots::{render, render_panels, Figure, Series, REFERENCE};
use crate::study::comparison::{Stored, TRACE_COLUMNS};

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
    for name in TRACE_COLUMNS {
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

/// Adds the figures of a stored comparison to `doc`, rendering them into `dir`.
///
/// # Errors
/// A message naming the figure that could not be drawn.
pub(super) fn add(dir: &Path, s: &Stored, df: &DataFrame, doc: &mut Doc) -> Result<(), String> {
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
