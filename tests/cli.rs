//! End-to-end tests of `robosalmon simulate` through the real binary: a successful run writes
//! every output; each bad input gives a one-line error naming the file, key and value, exits
//! non-zero and writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `simulate --vehicle V --maneuver M --out OUT [--set S]...` as arguments.
fn simulate_args(vehicle: &str, maneuver: &str, out: &Path, sets: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "simulate",
        "--vehicle",
        vehicle,
        "--maneuver",
        maneuver,
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.push(out.to_string_lossy().into_owned());
    for s in sets {
        a.push("--set".into());
        a.push(s.to_string());
    }
    a
}

fn robosalmon(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robosalmon"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn default_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/vehicles")
        .join(format!("{name}.toml"))
}

/// A vehicle file written into `dir/vehicles/NAME` beside a copy of the shared hull file it
/// includes (`dir/hulls/robosalmon.toml`), from the default `name`'s text edited by `edit`;
/// the hull text is edited by `hull_edit`.
fn vehicle_copy(
    dir: &Path,
    name: &str,
    file: &str,
    edit: impl Fn(String) -> String,
    hull_edit: impl Fn(String) -> String,
) -> (PathBuf, PathBuf) {
    std::fs::create_dir_all(dir.join("vehicles")).unwrap();
    std::fs::create_dir_all(dir.join("hulls")).unwrap();
    let hull_src = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hulls/robosalmon.toml");
    let hull = dir.join("hulls/robosalmon.toml");
    std::fs::write(&hull, hull_edit(std::fs::read_to_string(hull_src).unwrap())).unwrap();
    let v = dir.join("vehicles").join(file);
    std::fs::write(
        &v,
        edit(std::fs::read_to_string(default_file(name)).unwrap()),
    )
    .unwrap();
    (v, hull)
}

/// Runs a failing command and returns its single error line, after checking that the exit
/// status is non-zero, that nothing but warning lines precede the error, and that the output
/// folder was not created.
fn fails(args: &[String], out: &Path) -> String {
    let o = robosalmon(args);
    assert!(!o.status.success(), "expected failure for {args:?}");
    let all = String::from_utf8(o.stderr).unwrap();
    let err: String = all
        .lines()
        .filter(|l| !l.starts_with("warning: "))
        .collect::<Vec<_>>()
        .join("\n");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {all}");
    assert!(!out.exists(), "output folder written on failure");
    let parent = out.parent().unwrap();
    let leftovers: Vec<_> = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary folder left behind");
    err
}

#[test]
fn simulate_writes_metrics_trajectory_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    for (vehicle, maneuver, keys) in [
        (
            "tendon",
            "turn",
            &["steady_turn_radius_m", "tactical_diameter_m"][..],
        ),
        (
            "propeller",
            "zigzag",
            &["first_overshoot_deg", "first_overshoot_pct"][..],
        ),
        (
            "tendon",
            "surge",
            &["max_surge_speed_m_s", "steady_surge_speed_m_s"][..],
        ),
        (
            "propeller",
            "step",
            &["rise_time_s", "overshoot_pct", "settling_time_s"][..],
        ),
    ] {
        let out = tmp.path().join(format!("{vehicle}-{maneuver}"));
        let o = robosalmon(&simulate_args(vehicle, maneuver, &out, &[]));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8(o.stdout).unwrap();
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(json["maneuver"], maneuver);
        assert!(json["vehicle"].as_str().unwrap().contains("RoboSalmon"));
        for key in keys {
            let v = json["metrics"][key]
                .as_f64()
                .unwrap_or_else(|| panic!("{key} missing or not finite"));
            assert!(v.is_finite());
            assert!(stdout.contains(key), "table lacks {key}");
        }
        let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        let header = csv.lines().next().unwrap();
        for col in [
            "t_s",
            "x_m",
            "y_m",
            "psi_rad",
            "u_m_s",
            "servo_rad",
            "fin_tip_y_m",
            "power_w",
        ] {
            assert!(header.split(',').any(|c| c == col), "missing column {col}");
        }
        assert!(csv.lines().count() > 100);
        assert!(
            std::fs::metadata(out.join("trajectory.parquet"))
                .unwrap()
                .len()
                > 1000
        );
        let mut plots = vec!["servo_angle", "surge_speed", "track", "heading"];
        if vehicle == "tendon" {
            plots.extend(["fin_tip_amplitude", "fin_angle"]);
        }
        for p in plots {
            for ext in ["png", "svg"] {
                let f = out.join(format!("{p}.{ext}"));
                assert!(
                    std::fs::metadata(&f)
                        .map(|m| m.len() > 1000)
                        .unwrap_or(false),
                    "missing plot {}",
                    f.display()
                );
            }
        }
        // The resolved vehicle file runs again as a vehicle file.
        assert!(out.join("vehicle.toml").exists());
    }
}

#[test]
fn resolved_vehicle_file_reproduces_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    let o = robosalmon(&simulate_args(
        "propeller",
        "surge",
        &a,
        &["hull.surge_drag_coefficient=0.2"],
    ));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = robosalmon(&simulate_args(
        a.join("vehicle.toml").to_str().unwrap(),
        "surge",
        &b,
        &[],
    ));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ja: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("metrics.json")).unwrap()).unwrap();
    let jb: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(ja["metrics"], jb["metrics"], "same file, same numbers");
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let tmp = tempfile::tempdir().unwrap();
    // In the vehicle file ...
    let (file, _) = vehicle_copy(
        tmp.path(),
        "tendon",
        "bad.toml",
        |t| t.replace("[tendon]\n", "[tendon]\ntendon_colour = 3\n"),
        |h| h,
    );
    let text = std::fs::read_to_string(&file).unwrap();
    let out = tmp.path().join("out");
    let err = fails(
        &simulate_args(file.to_str().unwrap(), "surge", &out, &[]),
        &out,
    );
    let line = text
        .lines()
        .position(|l| l.starts_with("tendon_colour"))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("bad.toml:{line}:")), "{err}");
    assert!(err.contains("unknown field `tendon_colour`"), "{err}");
    // ... and in the hull file it includes, which the error then names.
    let (file, hull) = vehicle_copy(
        tmp.path(),
        "tendon",
        "good.toml",
        |t| t,
        |h| h.replace("semi_minor_m =", "hull_colour = 3\nsemi_minor_m ="),
    );
    let err = fails(
        &simulate_args(file.to_str().unwrap(), "surge", &out, &[]),
        &out,
    );
    let line = std::fs::read_to_string(&hull)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("hull_colour"))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("robosalmon.toml:{line}:")), "{err}");
    assert!(err.contains("unknown field `hull_colour`"), "{err}");
}

#[test]
fn non_physical_values_name_the_key_and_value() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (set, key, value) in [
        ("hull.ballast_kg=-8", "hull.ballast_kg", "-8"),
        ("hull.semi_major_m=0", "hull.semi_major_m", "0"),
        ("tail.fin_span_m=0.9", "tail.fin_span_m", "0.9"),
        ("sim.dt_vehicle_s=0.0123", "sim.dt_vehicle_s", "0.0123"),
    ] {
        let err = fails(&simulate_args("tendon", "turn", &out, &[set]), &out);
        assert!(err.contains("tendon.toml"), "{err}");
        assert!(err.contains(&format!("`{key}` = {value}")), "{err}");
    }
}

#[test]
fn set_on_a_missing_key_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let err = fails(
        &simulate_args("propeller", "turn", &out, &["rudder.chord_m=0.05"]),
        &out,
    );
    assert!(
        err.contains("propeller.toml") && err.contains("rudder.chord_m"),
        "{err}"
    );
    let err = fails(
        &simulate_args("propeller", "turn", &out, &["rudder.area_m2=big"]),
        &out,
    );
    assert!(err.contains("rudder.area_m2=big"), "{err}");
}

#[test]
fn a_diverging_simulation_is_reported_not_written() {
    // An absurd drag coefficient makes the surge equation stiff far beyond the RK4 stability
    // limit at the default step: the state overflows and the run must stop with an error.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let err = fails(
        &simulate_args(
            "tendon",
            "surge",
            &out,
            &["hull.surge_drag_coefficient=1e7"],
        ),
        &out,
    );
    assert!(
        err.contains("tendon.toml") && err.contains("non-finite"),
        "{err}"
    );
}

#[test]
fn a_bad_propeller_table_names_row_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("vehicles/thrust.csv");
    let (file, _) = vehicle_copy(
        tmp.path(),
        "propeller",
        "p.toml",
        |text| {
            text.lines()
                .map(|l| {
                    if l.starts_with("table = ") {
                        "table = \"thrust.csv\"\ntorque_per_thrust_m = 0.005".to_string()
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n")
        },
        |h| h,
    );
    std::fs::write(&table, "rpm,thrust_n\n0,0\n1000,0.2\n1500,\n").unwrap();
    let out = tmp.path().join("out");
    let err = fails(
        &simulate_args(file.to_str().unwrap(), "surge", &out, &[]),
        &out,
    );
    assert!(
        err.contains("thrust.csv: row 4, column `thrust_n`"),
        "{err}"
    );
    // The same file with the cell filled is a valid measured table and runs.
    std::fs::write(&table, "rpm,thrust_n\n0,0\n1000,0.2\n1500,0.45\n2000,0.8\n").unwrap();
    let o = robosalmon(&simulate_args(file.to_str().unwrap(), "surge", &out, &[]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A command line clap refuses: exit status 2 and one stderr line.
fn refused_line(args: &[&str]) -> String {
    let o = robosalmon(&args.iter().map(|a| (*a).to_string()).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    err.trim_end().to_string()
}

#[test]
fn a_refused_command_line_keeps_the_valid_values_the_suggestion_and_the_missing_names() {
    // The valid values and clap's suggestion survive the one-line form.
    let e = refused_line(&["simulate", "--vehicle", "tendon", "--maneuver", "turning"]);
    assert!(e.starts_with("error: invalid value 'turning'"), "{e}");
    assert!(
        e.contains("[possible values: step, surge, turn, zigzag, stability]"),
        "{e}"
    );
    assert!(e.contains("tip: a similar value exists: 'turn'"), "{e}");
    // The missing argument is named, not an empty list.
    let e = refused_line(&["simulate", "--maneuver", "turn"]);
    assert!(e.contains("not provided: --vehicle <VEHICLE>"), "{e}");
    let e = refused_line(&["run"]);
    assert!(e.contains("not provided: <STUDY>"), "{e}");
    // A misspelt command gets its suggestion; every refusal points to --help once.
    let e = refused_line(&["simulat"]);
    assert!(
        e.contains("tip: a similar subcommand exists: 'simulate'"),
        "{e}"
    );
    for e in [e, refused_line(&["run", "s.toml", "--jobs", "abc"])] {
        assert!(
            e.ends_with(" (see --help)") && e.matches("--help").count() == 1,
            "{e}"
        );
        assert!(
            !e.contains("Usage:") && !e.contains("For more information"),
            "{e}"
        );
    }
}

#[test]
fn a_derived_value_cannot_be_set_and_the_refusal_names_its_inputs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for key in ["hull.mass_kg", "hull.net_buoyancy_n"] {
        let err = fails(
            &simulate_args("tendon", "step", &out, &[&format!("{key}=7.5")]),
            &out,
        );
        assert!(err.contains(&format!("`{key}` is derived")), "{err}");
        assert!(
            err.contains("`hull.semi_major_m`")
                && err.contains("`environment.water_density_kg_m3`"),
            "{err}"
        );
    }
    // The tail's derived values likewise, each naming an input it is derived from.
    for (key, input) in [
        ("tail.fin_area_m2", "`tail.fin_span_m`"),
        ("tail.fin_mass_kg", "`tail.fin_thickness_m`"),
        ("tail.centroid_x_m", "`tail.link_length_m`"),
        ("servo.load_inertia_kg_m2", "`tendon.arm_radius_m`"),
    ] {
        let err = fails(
            &simulate_args("tendon", "step", &out, &[&format!("{key}=0.01")]),
            &out,
        );
        assert!(
            err.contains(&format!("`{key}` is derived")) && err.contains(input),
            "{err}"
        );
    }
    // A vehicle file that writes one is refused at its line.
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/vehicles/tendon.toml"),
    )
    .unwrap()
    .replace(
        "hull = \"../hulls/robosalmon.toml\"",
        "hull = \"robosalmon.toml\"",
    );
    // The new line takes the 1-based line number of the span's, which moves down one.
    let line = text
        .lines()
        .position(|l| l.starts_with("fin_span_m"))
        .unwrap()
        + 1;
    let text = text.replacen("fin_span_m", "fin_area_m2 = 0.006\nfin_span_m", 1);
    std::fs::write(tmp.path().join("v.toml"), text).unwrap();
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hulls/robosalmon.toml"),
        tmp.path().join("robosalmon.toml"),
    )
    .unwrap();
    let v = tmp.path().join("v.toml");
    let err = fails(&simulate_args(v.to_str().unwrap(), "step", &out, &[]), &out);
    assert!(
        err.contains(&format!("v.toml:{line}: ")) && err.contains("`tail.fin_area_m2` is derived"),
        "{err}"
    );
    // What it derives from can be set, and the mass follows (listed by `keys`).
    let keys = robosalmon(&[
        "keys".into(),
        "tendon".into(),
        "--set".into(),
        "hull.ballast_kg=0.1".into(),
        "--format".into(),
        "tsv".into(),
    ]);
    assert!(keys.status.success());
    let tsv = String::from_utf8(keys.stdout).unwrap();
    let value = |k: &str| -> f64 {
        tsv.lines()
            .find(|l| l.starts_with(&format!("{k}\t")))
            .and_then(|l| l.split('\t').nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{k} in {tsv}"))
    };
    let displaced = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.30 * 0.075 * 0.075;
    approx::assert_relative_eq!(value("hull.mass_kg"), displaced + 0.1, max_relative = 1e-12);
    approx::assert_relative_eq!(
        value("hull.net_buoyancy_n"),
        -0.1 * 9.81,
        max_relative = 1e-9
    );
}
