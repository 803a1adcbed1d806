//! End-to-end tests of the reports: the Seed's comparison (`run studies/seed_comparison.toml`),
//! `compare`, the report of every study kind, `report DIR` rebuilding a report from the stored
//! tables, and each report opened in headless Chromium (every figure drawn, no console error).

use crate::common;

use std::path::Path;

use common::cli::{robosalmon, run_ok, study};

/// The ids of the report's figures, in order.
fn figure_ids(html: &str) -> Vec<String> {
    html.split("<figure id=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap_or("").to_string())
        .collect()
}

/// Checks a report folder: both files, the expected figures (inline in the HTML, as SVG files
/// beside the Markdown), no NaN, no empty table cell, nothing fetched from a network, no script;
/// then renders it in headless Chromium. Returns the HTML.
fn check_report(dir: &Path, expected: &[&str]) -> String {
    check_report_rendered(dir, expected).0
}

/// As [`check_report`], also returning what Chromium drew (`None` without Chromium).
fn check_report_rendered(
    dir: &Path,
    expected: &[&str],
) -> (String, Option<common::browser::RenderCheck>) {
    let html = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    let ids = figure_ids(&html);
    for e in expected {
        assert!(
            ids.iter().any(|i| i == e),
            "{}: figure {e} missing (has {ids:?})",
            dir.display()
        );
    }
    for id in &ids {
        assert!(dir.join(format!("{id}.svg")).is_file(), "{id}.svg missing");
        assert!(dir.join(format!("{id}.png")).is_file(), "{id}.png missing");
        assert!(
            md.contains(&format!("]({id}.svg)")),
            "report.md does not link {id}"
        );
    }
    for (name, text) in [("report.html", &html), ("report.md", &md)] {
        assert!(!text.contains("NaN"), "{name} has NaN");
        assert!(!text.contains("inf "), "{name} has inf");
    }
    assert!(!html.contains("<td></td>"), "an empty table cell");
    assert!(!html.contains("<script"), "a script in a static report");
    let without_ns = html.replace("http://www.w3.org/2000/svg", "");
    assert!(
        !without_ns.contains("http://") && !without_ns.contains("https://"),
        "a network reference"
    );
    assert!(!html.contains(env!("CARGO_MANIFEST_DIR")), "a machine path");
    let mut rendered = None;
    if common::browser::require_chromium("reports").is_some() {
        let r = common::browser::render_check(&dir.join("report.html")).unwrap();
        assert_eq!(r.figures, ids.len(), "{r:?}");
        assert_eq!(r.drawn, r.figures, "a figure is not drawn: {r:?}");
        assert_eq!(r.broken_images, 0, "{r:?}");
        assert!(r.console_errors.is_empty(), "{:?}", r.console_errors);
        // Every chart labels its axes: some text that is not a tick number.
        for d in &r.details {
            let words = d
                .texts
                .iter()
                .filter(|t| t.chars().any(char::is_alphabetic) && t.parse::<f64>().is_err())
                .count();
            assert!(words >= 1, "{}: no axis label or legend: {d:?}", d.id);
        }
        rendered = Some(r);
    }
    (html, rendered)
}

/// The value cells of the table row whose first cell is `key`.
fn row<'a>(html: &'a str, key: &str) -> Vec<&'a str> {
    let start = html
        .find(&format!("<tr><td>{key}</td>"))
        .or_else(|| html.find(&format!("<tr><td><code>{key}</code></td>")))
        .unwrap_or_else(|| panic!("no row {key}"));
    let end = html[start..].find("</tr>").unwrap() + start;
    html[start..end]
        .split("<td")
        .skip(2)
        .map(|c| {
            let c = c.split_once('>').map_or(c, |x| x.1);
            c.trim_end_matches("</td>")
        })
        .collect()
}

/// The cells of the first table row that starts with `start`, tags stripped.
fn row_cells(html: &str, start: &str) -> Vec<String> {
    let at = html
        .find(start)
        .unwrap_or_else(|| panic!("no row starting {start}"));
    let end = html[at..].find("</tr>").unwrap() + at;
    html[at..end]
        .split("<td")
        .skip(1)
        .map(|c| {
            let c = c.split_once('>').map_or(c, |x| x.1);
            c.trim_end_matches("</td>").to_string()
        })
        .collect()
}

#[test]
fn seed_comparison_writes_the_seeds_figures_and_numbers_and_rebuilds_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("seed");
    let o = out.to_string_lossy().into_owned();
    let stdout = run_ok(&["run", &study("seed_comparison"), "--out", &o]);
    assert!(stdout.contains("report.html"), "{stdout}");
    let (html, rendered) = check_report_rendered(
        &out,
        &[
            "fig03_servo_step",
            "fig05_tail_kinematics",
            "fig08_surge_speed",
            "fig09_turning_circle",
            "fig10_zigzag",
        ],
    );
    // In Chromium: the comparison figures draw one series per vehicle at least, and name both
    // vehicles in their legends.
    if let Some(r) = &rendered {
        for (id, axes) in [
            ("fig08_surge_speed", ["time (s)", "surge speed u (m/s)"]),
            ("fig09_turning_circle", ["east y (m)", "north x (m)"]),
            ("fig10_zigzag", ["time (s)", "heading ψ (deg)"]),
        ] {
            let d = r.figure(id).unwrap_or_else(|| panic!("{id} not rendered"));
            assert!(d.series >= 2, "{id}: {} series: {d:?}", d.series);
            for label in axes.iter().chain(&["tendon drive", "propeller"]) {
                assert!(
                    d.texts.iter().any(|t| t.contains(label)),
                    "{id}: no text {label}: {:?}",
                    d.texts
                );
            }
        }
    }
    // Both vehicles' metrics in every manoeuvre's table, after the unit, with a difference
    // column.
    let r = row(&html, "turn.steady_turn_radius_m");
    assert_eq!(r.len(), 4, "{r:?}");
    assert_eq!(r[0], "m");
    let tendon: f64 = r[1].parse().unwrap();
    let prop: f64 = r[2].parse().unwrap();
    // The table shows the radii the model computes (the seed check's run of the same
    // defaults), to the table's four significant digits; whether they reach the Seed's is
    // tests/studies.rs's question.
    let rows = robosalmon::seed::compare().unwrap();
    let ours = rows
        .iter()
        .find(|r| r.metric == "turn.steady_turn_radius_m")
        .unwrap();
    approx::assert_relative_eq!(tendon, ours.ours_tendon, max_relative = 5e-4);
    approx::assert_relative_eq!(prop, ours.ours_propeller, max_relative = 5e-4);
    assert!(tendon < prop);
    for k in [
        "step.rise_time_s",
        "surge.max_surge_speed_m_s",
        "zigzag.first_overshoot_pct",
        "turn.tactical_diameter_m",
    ] {
        let r = row(&html, k);
        assert!(r.iter().all(|c| *c != "–" && *c != "—"), "{k}: {r:?}");
    }
    // A change is a percentage only of a baseline at or above the floor (10⁻⁶ for a ratio,
    // and 10⁻⁶ of the row's largest value); of nearly nothing it is given in the metric's
    // units. The steady drift's row: either way by the rule.
    let r = row(&html, "surge.steady_drift");
    let (base, other): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
    let floor = 1e-6f64.max(1e-6 * base.abs().max(other.abs()));
    assert_eq!(r[3].contains('%'), base.abs() >= floor, "{r:?}");
    assert!(
        html.contains("only when |baseline| ≥"),
        "the change rule is not stated"
    );
    // The Seed's numbers: each row's model value is the model's metric of the metrics table,
    // and its verdict follows from the Seed's number, that value and the stated tolerance
    // (5 % of the radius, 2.5 points of overshoot), judged here independently.
    let seed_rows = [
        (
            "steady turning radius (m)",
            "tendon drive",
            "turn.steady_turn_radius_m",
            1,
            1.08,
        ),
        (
            "20/20 zig-zag first overshoot (%)",
            "tendon drive",
            "zigzag.first_overshoot_pct",
            1,
            11.0,
        ),
        (
            "steady turning radius (m)",
            "propeller",
            "turn.steady_turn_radius_m",
            2,
            1.33,
        ),
        (
            "20/20 zig-zag first overshoot (%)",
            "propeller",
            "zigzag.first_overshoot_pct",
            2,
            40.0,
        ),
    ];
    for (quantity, vehicle, metric, col, seed) in seed_rows {
        let cells = row_cells(&html, &format!("<tr><td>{quantity}</td><td>{vehicle}</td>"));
        let (seed_cell, model_cell, verdict) = (&cells[2], &cells[3], &cells[5]);
        approx::assert_relative_eq!(seed_cell.parse::<f64>().unwrap(), seed, max_relative = 1e-9);
        let model: f64 = model_cell.parse().unwrap();
        let table: f64 = row(&html, metric)[col].parse().unwrap();
        // The metrics table shows four significant digits, the Seed's table three decimals.
        approx::assert_relative_eq!(model, table, max_relative = 1e-3);
        let admits = |x: f64| {
            if metric.starts_with("turn.") {
                (x - seed).abs() <= 0.05 * seed
            } else {
                (x - seed).abs() <= 2.5
            }
        };
        // A phase-averaged number is reached only when every execute phase is.
        let phases: Vec<f64> = cells[4]
            .split(" … ")
            .filter_map(|c| c.parse::<f64>().ok())
            .collect();
        let within = admits(model) && phases.iter().all(|&p| admits(p));
        assert_eq!(
            verdict.starts_with("reached: "),
            within,
            "{quantity} / {vehicle}: {verdict}"
        );
        let spread = phases.len() == 2
            && !within
            && (admits(model) || (phases[0]..=phases[1]).contains(&seed));
        assert_eq!(
            verdict.starts_with("within the phase spread"),
            spread,
            "{quantity} / {vehicle}: {verdict}"
        );
        assert!(
            verdict.starts_with("reached: ")
                || verdict.starts_with("not reached: ")
                || verdict.starts_with("within the phase spread, not reached: "),
            "{verdict}"
        );
    }
    // Each finding's verdict follows from the two numbers beside it.
    let findings = [
        "the propeller vehicle is faster (maximum surge speed)",
        "the propeller vehicle is faster (steady surge speed)",
        "the tendon-drive vehicle turns tighter (steady radius)",
        "the tendon-drive vehicle overshoots less in the 20/20 zig-zag",
        "the tendon-drive vehicle completes the change of heading faster (time to the first 20°)",
    ];
    for f in findings {
        let cells = row_cells(&html, &format!("<tr><td>{f}</td>"));
        let (tendon, prop): (f64, f64) = (cells[2].parse().unwrap(), cells[3].parse().unwrap());
        // Faster: the propeller's speed is the larger. Tighter, less overshoot, a quicker
        // change of heading: the tendon drive's radius, overshoot or time is the smaller.
        // Each finding holds when the propeller's number is the larger.
        let holds = prop > tendon;
        assert_eq!(cells[4], if holds { "yes" } else { "no" }, "{f}: {cells:?}");
    }
    // The tendon vehicle's overshoot is given with its range over the execute phases.
    assert!(html.contains(" … "), "phase range missing");
    // Provenance with tag, range and source; the shared hull shown once; model version, step
    // sizes and run time.
    assert!(html.contains("calibrated to the Seed"));
    assert!(
        html.contains("the hull, shared by every vehicle: <code>data/hulls/robosalmon.toml</code>")
    );
    assert!(html.contains("[0.55, 1]"));
    // The values the calibration leaned on are listed: at an end of their ranges.
    assert!(html.contains("lie at an end of their stated range"));
    assert!(html.contains("<code>thrust.lighthill_beta</code> = 0.5008 in [0.5, 1]"));
    assert!(html.contains(&format!("robosalmon-model/{}", env!("CARGO_PKG_VERSION"))));
    assert!(html.contains("dt_vehicle_s") && html.contains("wall clock"));
    // Stored tables: the report rebuilds from them alone, byte for byte.
    for f in [
        "comparison.json",
        "metrics.csv",
        "traces.parquet",
        "traces.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    std::fs::remove_file(out.join("report.html")).unwrap();
    std::fs::remove_file(out.join("fig09_turning_circle.svg")).unwrap();
    run_ok(&["report", &o]);
    let again = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(again == html, "the rebuilt report differs");
    assert!(out.join("fig09_turning_circle.svg").is_file());
    // The resolved vehicle files simulate.
    let v = out.join("vehicles/1_tendon_drive.toml");
    let sim = tmp.path().join("sim");
    run_ok(&[
        "simulate",
        "--vehicle",
        &v.to_string_lossy(),
        "--maneuver",
        "step",
        "--out",
        &sim.to_string_lossy(),
    ]);
}

#[test]
fn compare_takes_any_vehicle_files_labels_and_manoeuvres() {
    let tmp = tempfile::tempdir().unwrap();
    // A self-contained copy of the default (its hull inline) with a wider fin.
    let text = robosalmon::config::VehicleConfig::load("tendon", &[])
        .unwrap()
        .annotated_toml();
    let wide = tmp.path().join("wide_fin.toml");
    std::fs::write(
        &wide,
        text.replace(
            "fin_span_m = { value = 0.12,",
            "fin_span_m = { value = 0.15,",
        ),
    )
    .unwrap();
    assert!(std::fs::read_to_string(&wide)
        .unwrap()
        .contains("fin_span_m = { value = 0.15,"));
    let out = tmp.path().join("cmp");
    let o = out.to_string_lossy().into_owned();
    run_ok(&[
        "compare",
        "tendon",
        &wide.to_string_lossy(),
        "propeller",
        "--labels",
        "baseline,wide fin,propeller",
        "--maneuvers",
        "surge,turn",
        "--out",
        &o,
    ]);
    let html = check_report(
        &out,
        &[
            "fig05_tail_kinematics",
            "fig08_surge_speed",
            "fig09_turning_circle",
        ],
    );
    assert!(!html.contains("fig10_zigzag") && !html.contains("fig03_servo_step"));
    let r = row(&html, "surge.steady_surge_speed_m_s");
    assert_eq!(
        r.len(),
        6,
        "the unit, three values and two differences: {r:?}"
    );
    assert_eq!(r[0], "m/s");
    // The parameter that differs is listed with both values.
    let d = row(&html, "tail.fin_span_m");
    assert_eq!(&d[..2], &["0.12", "0.15"], "{d:?}");
    assert!(!html.contains("Against the Seed"));
    // A missing vehicle: one line, non-zero exit, nothing written.
    let bad = tmp.path().join("bad");
    let o = robosalmon(&[
        "compare",
        "tendon",
        "no/such/vehicle.toml",
        "--out",
        &bad.to_string_lossy(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no/such/vehicle.toml") && err.trim().lines().count() == 1,
        "{err}"
    );
    assert!(!bad.exists());
}

#[test]
fn every_study_kind_writes_a_report_that_rebuilds_from_its_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &[&str]); 4] = [
        (
            "pid_tuning",
            "20",
            &["convergence", "parallel_coordinates", "fig03_servo_step"],
        ),
        (
            "pareto_speed_turning",
            "40",
            &[
                "pareto",
                "pareto_0_2",
                "parallel_coordinates",
                "fig09_turning_circle",
            ],
        ),
        (
            "hydro_sweep",
            "21",
            &[
                "parallel_coordinates",
                "scatter_surge_steady_surge_speed_m_s",
                "morris_surge_steady_surge_speed_m_s",
            ],
        ),
        (
            "fit_surge",
            "",
            &[
                "fit_surge_1_00hz_u_m_s",
                "residual_surge_1_00hz_u_m_s",
                "correlation",
                "profile_thrust_lighthill_beta",
                "fig08_surge_speed",
            ],
        ),
    ];
    for (name, budget, figures) in cases {
        let out = tmp.path().join(name);
        let o = out.to_string_lossy().into_owned();
        let mut s = study(name);
        if name == "fit_surge" {
            // The shipped fit at the default steps with two starts of ten iterations each:
            // every figure and table of a fit's report, in a third of the shipped study's time.
            let text: String = std::fs::read_to_string(&s)
                .unwrap()
                .lines()
                // At the default steps the step check is what it is: the refinement the
                // shipped study asks for would halve them three times.
                .filter(|l| !l.starts_with("set = [\"sim.dt_fast_s") && *l != "refine_steps = true")
                .map(|l| match l {
                    "starts = 6" => "starts = 2",
                    "refine = 2" => "refine = 1",
                    "max_iterations = 60" => "max_iterations = 10",
                    l => l,
                })
                .collect::<Vec<_>>()
                .join("\n");
            let copy = tmp.path().join("fit_surge.toml");
            std::fs::write(&copy, text).unwrap();
            s = copy.to_string_lossy().into_owned();
        }
        let mut args = vec!["run", s.as_str(), "--out", o.as_str()];
        if !budget.is_empty() {
            args.extend(["--budget", budget]);
        }
        run_ok(&args);
        let html = check_report(&out, figures);
        match name {
            "pid_tuning" => {
                // The best design against the baseline, and the design variables.
                assert!(html.contains("Baseline against the best design"));
                let r = row(&html, "servo.pid.kd_v_s_per_rad");
                assert_eq!(r.len(), 2, "{r:?}");
                assert!(html.contains("design variable"));
            }
            "hydro_sweep" => assert!(html.contains("μ*")),
            "pareto_speed_turning" => {
                // Scatter (no coloured line joins the front), readable metric names with
                // units, coloured by the third objective with its scale, the compromise marked.
                for (stem, x, y, colour) in [
                    (
                        "pareto",
                        "steady surge speed (m/s)",
                        "steady turn radius (m)",
                        "mean power (W)",
                    ),
                    (
                        "pareto_0_2",
                        "steady surge speed (m/s)",
                        "mean power (W)",
                        "steady turn radius (m)",
                    ),
                    (
                        "pareto_1_2",
                        "steady turn radius (m)",
                        "mean power (W)",
                        "steady surge speed (m/s)",
                    ),
                ] {
                    let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
                    let texts: Vec<String> = svg_texts(&svg).into_iter().map(|t| t.2).collect();
                    for want in [x, y, colour, "chosen compromise", "non-dominated"] {
                        assert!(
                            texts.iter().any(|t| t == want),
                            "{stem}: no {want:?} in {texts:?}"
                        );
                    }
                    assert!(
                        svg.split("<polyline")
                            .skip(1)
                            .all(|p| p.contains("stroke=\"#000000\"")),
                        "{stem}: a coloured line"
                    );
                }
                // Real units and signs: the speeds on the axis are positive m/s.
                let svg = std::fs::read_to_string(out.join("pareto.svg")).unwrap();
                // Every successful design that violates the drift constraint is drawn hollow
                // (and once more in the legend), none of the feasible ones.
                let csv = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
                let head = common::cli::csv_cells(csv.lines().next().unwrap());
                let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
                let (status, violation) = (col("status"), col("violation"));
                let infeasible = csv
                    .lines()
                    .skip(1)
                    .map(common::cli::csv_cells)
                    .filter(|c| {
                        c[status] == "ok" && c[violation].parse::<f64>().unwrap_or(0.0) > 0.0
                    })
                    .count();
                let hollow = svg
                    .split("<circle")
                    .skip(1)
                    .filter(|c| c.split('>').next().unwrap_or("").contains("fill=\"none\""))
                    .count();
                assert_eq!(
                    hollow,
                    infeasible + 1,
                    "hollow markers against infeasible rows"
                );
                let (xt, _) = ticks(&svg);
                assert!(xt.iter().all(|t| t.1 > 0.0 && t.1 < 2.0), "{xt:?}");
            }
            "fit_surge" => {
                assert!(html.contains("95 % interval (profile)"));
                let r = row(&html, "thrust.lighthill_beta");
                assert!(r[4].starts_with('['), "{r:?}");
                assert!(html.contains("Initial against fitted vehicle"));
            }
            _ => {}
        }
        std::fs::remove_file(out.join("report.html")).unwrap();
        std::fs::remove_file(out.join("report.md")).unwrap();
        run_ok(&["report", &o]);
        let again = std::fs::read_to_string(out.join("report.html")).unwrap();
        assert!(again == html, "{name}: the rebuilt report differs");
    }
}

#[test]
fn report_and_comparison_files_reject_bad_input_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    // Not an output folder.
    let o = robosalmon(&["report", &tmp.path().to_string_lossy()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("not a robosalmon output folder") && err.trim().lines().count() == 1,
        "{err}"
    );
    // A comparison file with an unknown key names the file and its line.
    let f = tmp.path().join("cmp.toml");
    std::fs::write(
        &f,
        "kind = \"comparison\"\nname = \"x\"\ncolour = \"red\"\n[[vehicles]]\nfile = \"tendon\"\n",
    )
    .unwrap();
    let o = robosalmon(&[
        "run",
        &f.to_string_lossy(),
        "--out",
        &tmp.path().join("x").to_string_lossy(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cmp.toml:3") && err.contains("colour"),
        "{err}"
    );
    assert!(!tmp.path().join("x").exists());
    // A manoeuvre that does not exist.
    std::fs::write(
        &f,
        "kind = \"comparison\"\nname = \"x\"\nmaneuvers = [\"loop\"]\n[[vehicles]]\nfile = \"tendon\"\n",
    )
    .unwrap();
    let o = robosalmon(&["run", &f.to_string_lossy()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("cmp.toml:3") && err.contains("loop"),
        "{err}"
    );
}

/// The SVG's text elements: (x, y, text), in document order.
fn svg_texts(svg: &str) -> Vec<(f64, f64, String)> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|t| {
            let (head, rest) = t.split_once('>')?;
            let head = format!(" {head}");
            let attr = |name: &str| -> Option<f64> {
                let v = head.split(&format!(" {name}=\"")).nth(1)?;
                v.split('"').next()?.parse().ok()
            };
            let body = rest.split("</text>").next()?.trim();
            Some((attr("x")?, attr("y")?, body.to_string()))
        })
        .collect()
}

/// Tick labels: (pixel position along the axis, value).
type Ticks = Vec<(f64, f64)>;

/// The numeric tick labels of the x axis (the largest group sharing one y) and of the y
/// axis (the largest group sharing one x): (pixel position along the axis, value).
fn ticks(svg: &str) -> (Ticks, Ticks) {
    let nums: Vec<(f64, f64, f64)> = svg_texts(svg)
        .into_iter()
        .filter_map(|(x, y, t)| t.parse::<f64>().ok().map(|v| (x, y, v)))
        .collect();
    let group = |key: fn(&(f64, f64, f64)) -> f64, along: fn(&(f64, f64, f64)) -> f64| {
        let mut best: Vec<(f64, f64)> = Vec::new();
        for p in &nums {
            let g: Vec<(f64, f64)> = nums
                .iter()
                .filter(|q| (key(q) - key(p)).abs() < 0.5)
                .map(|q| (along(q), q.2))
                .collect();
            if g.len() > best.len() {
                best = g;
            }
        }
        best
    };
    (group(|p| p.1, |p| p.0), group(|p| p.0, |p| p.1))
}

#[test]
fn comparison_figures_frame_the_circles_average_the_heading_and_caption_the_settings() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("seed");
    let o = out.to_string_lossy().into_owned();
    run_ok(&["run", &study("seed_comparison"), "--out", &o]);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Fig. 9: framed on the circles (not the 30 s approach from the origin), equal scales.
    let svg = std::fs::read_to_string(out.join("fig09_turning_circle.svg")).unwrap();
    let (xt, yt) = ticks(&svg);
    assert!(xt.len() >= 3 && yt.len() >= 3, "{xt:?} {yt:?}");
    // The tracks the figure should frame: both vehicles' turns from 1 s before the execute
    // (the shipped 30 s approach cut), as traces.csv holds them.
    let traces = std::fs::read_to_string(out.join("traces.csv")).unwrap();
    let mut lines = traces.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (cm, ct, cx, cy) = (col("maneuver"), col("t_s"), col("x_m"), col("y_m"));
    let (mut north, mut east) = ((f64::MAX, f64::MIN), (f64::MAX, f64::MIN));
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        if f[cm] != "turn" || f[ct].parse::<f64>().unwrap() < 29.0 {
            continue;
        }
        let (x, y) = (f[cx].parse::<f64>().unwrap(), f[cy].parse::<f64>().unwrap());
        north = (north.0.min(x), north.1.max(x));
        east = (east.0.min(y), east.1.max(y));
    }
    let extent = (north.1 - north.0).max(east.1 - east.0);
    assert!(extent > 2.0, "north {north:?} east {east:?}");
    let span = |t: &[(f64, f64)]| {
        let v = t.iter().map(|p| p.1);
        v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
    };
    // Each axis shows its tracks (ticks over at least 70 % of their extent) and no more
    // than 1.6 times the larger extent (equal scales widen the narrower axis; a frame that
    // kept the approach from the origin would show the whole 30 s run).
    for (axis, t, (lo, hi)) in [("east", &xt, east), ("north", &yt, north)] {
        assert!(
            span(t) >= 0.7 * (hi - lo) && span(t) <= 1.6 * extent,
            "{axis} ticks {t:?}, tracks {lo}…{hi} m, larger extent {extent} m"
        );
    }
    // Pixels per metre along x and along y agree (y pixels grow downwards).
    let scale = |t: &[(f64, f64)]| {
        let (a, b) = (t[0], t[t.len() - 1]);
        ((b.0 - a.0) / (b.1 - a.1)).abs()
    };
    let (sx, sy) = (scale(&xt), scale(&yt));
    assert!(
        (sx - sy).abs() <= 0.03 * sx,
        "{sx} vs {sy} px/m: {xt:?} {yt:?}"
    );
    // Fig. 10: the cycle-averaged heading over the raw one (light), the switching headings
    // from the vehicles' settings (±20° about the averaged heading at the first execute).
    let svg = std::fs::read_to_string(out.join("fig10_zigzag.svg")).unwrap();
    assert!(svg.contains("switching heading"));
    assert_eq!(
        svg.matches("opacity=\"0.35\"").count(),
        2,
        "one raw line per vehicle"
    );
    assert!(html.contains("20/20 zig-zag after a straight approach of 30 s"));
    assert!(html.contains("±20° about the averaged heading at the first execute"));
    // Captions from the settings: the tail-beat frequency, the motor voltage, the rudder.
    assert!(html.contains("tendon drive: 1 Hz tail beat / propeller: 12 V on the propeller motor"));
    assert!(html.contains("propeller: 20° of rudder"));
    assert!(html.contains("Servo response to ±30° steps"));
    // Print resolution: the PNG is twice the SVG in each direction.
    let png = std::fs::read(out.join("fig10_zigzag.png")).unwrap();
    let dim = |k: usize| u32::from_be_bytes(png[k..k + 4].try_into().unwrap());
    assert_eq!((dim(16), dim(20)), (1600, 1200));
}
