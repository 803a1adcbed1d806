//! End-to-end tests of the commands people reach for: `keys`, `metrics`, `init`, `compare
//! --set`, `synth`'s default folder, and a copied binary that works with no data folder (the
//! embedded defaults). Each bad input gives one error line, a non-zero exit and no output.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

use common::cli::{robosalmon, run_ok};

/// The binary run in `cwd` (not the crate's folder).
fn in_folder(bin: &Path, cwd: &Path, args: &[&str]) -> Output {
    Command::new(bin)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs")
}

/// The first line of `text` that starts with `head` (after indentation).
fn line_starting<'t>(text: &'t str, head: &str) -> &'t str {
    text.lines()
        .find(|l| l.trim_start().starts_with(head))
        .unwrap_or_else(|| panic!("no line starting with {head:?} in {text}"))
}

/// The file `dir/name` holding `text`.
fn written(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Asserts a failure with exactly one line on stderr, and returns it.
fn one_error_line(o: &Output) -> String {
    assert!(!o.status.success(), "expected a failure");
    let err = String::from_utf8_lossy(&o.stderr).trim_end().to_string();
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    err
}

#[test]
fn a_copied_binary_runs_from_an_empty_folder_on_its_embedded_defaults() {
    let d = tempfile::tempdir().unwrap();
    let bin = d.path().join("robosalmon");
    std::fs::copy(env!("CARGO_BIN_EXE_robosalmon"), &bin).unwrap();
    let cwd = d.path().join("work");
    std::fs::create_dir(&cwd).unwrap();
    let ok = |args: &[&str]| {
        let o = in_folder(&bin, &cwd, args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8(o.stdout).unwrap()
    };
    let out = ok(&["simulate", "--vehicle", "tendon", "--maneuver", "surge"]);
    assert!(out.contains("steady_surge_speed_m_s"), "{out}");
    let vehicle =
        std::fs::read_to_string(cwd.join("reports/simulate-tendon-surge/vehicle.toml")).unwrap();
    assert!(
        !vehicle.contains(env!("CARGO_MANIFEST_DIR")),
        "a machine path"
    );
    // The propeller vehicle needs its embedded table.
    ok(&["simulate", "--vehicle", "propeller", "--maneuver", "step"]);
    let keys = ok(&["keys", "tendon"]);
    assert!(
        keys.contains("(embedded default)/data/vehicles/tendon.toml"),
        "{keys}"
    );
    // `init` writes the defaults, which then win over the embedded ones.
    ok(&["init", "."]);
    let tendon = cwd.join("data/vehicles/tendon.toml");
    let text = std::fs::read_to_string(&tendon).unwrap();
    std::fs::write(
        &tendon,
        text.replace("value = 0.025, tag", "value = 0.03, tag"),
    )
    .unwrap();
    let keys = ok(&["keys", "tendon", "--format", "tsv"]);
    let offset = line_starting(&keys, "tendon.offset_m\t");
    assert!(
        offset.contains("\t0.03\t") && offset.contains("data/vehicles/tendon.toml:"),
        "{offset}"
    );
    assert!(!keys.contains("embedded default"), "{keys}");
}

#[test]
fn keys_lists_value_unit_tag_range_and_where_each_is_written() {
    let out = run_ok(&["keys", "tendon", "--set", "tendon.offset_m=0.03"]);
    let mut lines = out.lines();
    assert!(lines.next().unwrap().starts_with("tendon (")); // the title
    let header: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    assert_eq!(
        header,
        ["KEY", "VALUE", "UNIT", "TAG", "RANGE", "FROM", "SOURCE"]
    );
    let row = |k: &str| {
        line_starting(&out, &format!("{k} "))
            .split_whitespace()
            .collect::<Vec<_>>()
    };
    let arm = row("tendon.arm_radius_m");
    assert_eq!(&arm[1..6], ["0.02487", "m", "E", "[0.01,", "0.025]"]);
    assert!(arm[6].starts_with("tendon.toml:"), "{arm:?}");
    assert_eq!(&row("tendon.offset_m")[1..3], ["0.03", "m"]);
    assert!(row("tendon.offset_m").contains(&"--set"));
    assert!(row("hull.ballast_kg")
        .iter()
        .any(|c| c.starts_with("robosalmon.toml:")));
    // The derived mass and net buoyancy are listed with what they derive from.
    let mass = row("hull.mass_kg");
    assert_eq!(&mass[2..4], ["kg", "D"], "{mass:?}");
    let displaced = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.30 * 0.075 * 0.075;
    approx::assert_relative_eq!(
        mass[1].parse::<f64>().unwrap(),
        displaced,
        max_relative = 1e-12
    );
    assert!(out.lines().any(|l| l.starts_with("hull.mass_kg")
        && l.contains("derived from hull.semi_major_m, hull.semi_minor_m, hull.ballast_kg, environment.water_density_kg_m3")), "{out}");
    let net = row("hull.net_buoyancy_n");
    assert_eq!(
        (net[1].parse::<f64>().unwrap(), &net[2..4]),
        (0.0, &["N", "D"][..])
    );
    // Keys the file leaves to the program's default say so.
    assert!(out.lines().any(|l| l.ends_with(" default")), "{out}");
    let tsv = run_ok(&["keys", "propeller", "--format", "tsv"]);
    assert!(tsv.lines().all(|l| l.split('\t').count() == 7), "{tsv}");
}

#[test]
fn keys_refuses_an_unknown_vehicle_or_key_in_one_line() {
    let e = one_error_line(&robosalmon(&["keys", "tendom"]));
    assert!(
        e.contains("tendom") && e.contains("`tendon`, `propeller`"),
        "{e}"
    );
    let e = one_error_line(&robosalmon(&[
        "keys",
        "tendon",
        "--set",
        "tendon.arm_radus_m=0.02",
    ]));
    assert!(
        e.contains("did you mean `tendon.arm_radius_m`?") && e.contains("robosalmon keys tendon"),
        "{e}"
    );
}

#[test]
fn metrics_lists_every_metric_with_unit_and_definition() {
    let out = run_ok(&["metrics"]);
    assert!(out.starts_with("METRIC"), "{out}");
    let surge = line_starting(&out, "surge.steady_surge_speed_m_s ");
    assert!(
        surge.contains(" m/s ") && surge.contains("Cycle-averaged"),
        "{surge}"
    );
    let n: usize = robosalmon::maneuver::Maneuver::ALL
        .iter()
        .map(|m| m.metric_names().len())
        .sum();
    assert_eq!(out.lines().count(), n + 1);
    let turn = run_ok(&["metrics", "turn", "--format", "tsv"]);
    assert!(
        turn.lines().skip(1).all(|l| l.starts_with("turn.")),
        "{turn}"
    );
    let e = one_error_line(&robosalmon(&["metrics", "zig"]));
    assert!(e.contains("zig"), "{e}");
}

#[test]
fn an_unknown_metric_in_a_study_names_the_closest_in_one_short_line() {
    let d = tempfile::tempdir().unwrap();
    let study = written(
        d.path(),
        "bad.toml",
        &common::cli::SMALL_STUDY.replace(
            "surge.steady_surge_speed_m_s",
            "surge.steady_surge_sped_m_s",
        ),
    );
    let out = d.path().join("out");
    let o = robosalmon(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = one_error_line(&o);
    assert!(
        e.contains("unknown metric `surge.steady_surge_sped_m_s`; did you mean `surge.steady_surge_speed_m_s`? (run `robosalmon metrics` for the list)"),
        "{e}"
    );
    assert!(e.len() < 300, "{e}");
    assert!(!out.exists());
}

#[test]
fn init_refuses_a_folder_holding_any_of_its_files_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("p");
    std::fs::create_dir_all(dir.join("data")).unwrap();
    std::fs::write(dir.join("data/motors.csv"), "mine").unwrap();
    let e = one_error_line(&robosalmon(&["init", dir.to_str().unwrap()]));
    assert!(e.contains("data/motors.csv: already exists"), "{e}");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "only data/ is there"
    );
    assert_eq!(std::fs::read_dir(dir.join("data")).unwrap().count(), 1);
    assert_eq!(
        std::fs::read_to_string(dir.join("data/motors.csv")).unwrap(),
        "mine"
    );
}

/// The steady surge speed of each vehicle in a comparison's printed table.
fn steady_speeds(stdout: &str) -> Vec<f64> {
    line_starting(stdout, "surge.steady_surge_speed_m_s")
        .split_whitespace()
        .skip(2) // the name and the unit
        .map(|x| x.parse().unwrap())
        .collect()
}

#[test]
fn compare_set_changes_every_vehicle_with_the_key_and_only_those() {
    let d = tempfile::tempdir().unwrap();
    let out = |n: &str| d.path().join(n).to_string_lossy().into_owned();
    let base = run_ok(&[
        "compare",
        "tendon",
        "propeller",
        "--maneuvers",
        "surge",
        "--out",
        &out("a"),
    ]);
    // A metric that does not apply is a dash with its reason, never 0.
    let md = std::fs::read_to_string(d.path().join("a/report.md")).unwrap();
    assert!(
        md.contains("propeller — surge.servo_amplitude_deg: does not apply"),
        "{md}"
    );
    // A tendon key applies to the tendon vehicle only: the propeller vehicle has none.
    let set = run_ok(&[
        "compare",
        "tendon",
        "propeller",
        "--maneuvers",
        "surge",
        "--set",
        "tendon.arm_radius_m=0.012",
        "--out",
        &out("b"),
    ]);
    let (b, s) = (steady_speeds(&base), steady_speeds(&set));
    assert!(s[0] < 0.9 * b[0], "tendon not slowed: {b:?} → {s:?}");
    assert!(
        (s[1] - b[1]).abs() < 1e-12,
        "propeller changed: {b:?} → {s:?}"
    );
    let e = one_error_line(&robosalmon(&[
        "compare",
        "tendon",
        "propeller",
        "--set",
        "tendon.arm_radus_m=0.02",
        "--out",
        &out("c"),
    ]));
    assert!(e.contains("did you mean `tendon.arm_radius_m`?"), "{e}");
    assert!(!d.path().join("c").exists());
}

#[test]
fn a_comparison_file_applies_its_set_then_each_vehicles_own() {
    let d = tempfile::tempdir().unwrap();
    let file = written(
        d.path(),
        "c.toml",
        "kind = \"comparison\"\nname = \"c\"\nmaneuvers = [\"surge\"]\nset = [\"tendon.arm_radius_m=0.012\"]\n\n[[vehicles]]\nlabel = \"slow\"\nfile = \"tendon\"\n\n[[vehicles]]\nlabel = \"own\"\nfile = \"tendon\"\nset = [\"tendon.arm_radius_m=0.02487\"]\n",
    );
    let out = d.path().join("out");
    let s = steady_speeds(&run_ok(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let base = run_ok(&[
        "simulate",
        "--vehicle",
        "tendon",
        "--maneuver",
        "surge",
        "--out",
        d.path().join("sim").to_str().unwrap(),
    ]);
    let speed: f64 = line_starting(&base, "surge.steady_surge_speed_m_s")
        .split_whitespace()
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    assert!(s[0] < 0.9 * speed, "the comparison's set: {s:?} vs {speed}");
    assert!(
        (s[1] - speed).abs() < 1e-3,
        "the vehicle's own set wins: {s:?} vs {speed}"
    );
}

#[test]
fn synth_writes_under_reports_by_default() {
    let d = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_robosalmon");
    let o = in_folder(Path::new(bin), d.path(), &["synth", "--noise", "0"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["surge_runs.csv", "turn_run.csv", "truth.toml"] {
        assert!(
            d.path().join("reports/synth-tendon").join(f).is_file(),
            "{f}"
        );
    }
}

/// A comparison flags runs whose metrics do not mean what their names say, on the console and
/// in its report: a servo horn 1° off centre makes the tendon vehicle veer during the zig-zag's
/// straight approach; the propeller vehicle (no such key) is not flagged.
#[test]
fn a_comparison_reports_the_validity_warnings_of_its_runs() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("cmp");
    let stdout = run_ok(&[
        "compare",
        "tendon",
        "propeller",
        "--set",
        "drive.trim_deg=1",
        "--maneuvers",
        "zigzag",
        "--out",
        out.to_str().unwrap(),
    ]);
    let flagged: Vec<&str> = stdout.lines().filter(|l| l.contains("drifted")).collect();
    assert_eq!(flagged.len(), 1, "{stdout}");
    assert!(flagged[0].starts_with("warning: tendon — zigzag: the heading drifted"));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Validity warnings"), "{md}");
    assert!(md.contains("tendon — zigzag: the heading drifted"));
}

#[test]
fn american_spellings_are_read_and_a_name_short_of_a_word_or_section_finds_the_full_one() {
    let d = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = d.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    // `kind = "optimize"` and `goal = "maximize"` / `"minimize"` run as their British forms.
    for goal in ["maximize", "minimize"] {
        let text = format!("kind = \"optimize\"\n{}", common::cli::SMALL_STUDY)
            .replace("budget = 10", "budget = 5")
            .replace("goal = \"maximise\"", &format!("goal = \"{goal}\""));
        let study = write(&format!("{goal}.toml"), &text);
        let out = d.path().join(format!("out-{goal}"));
        run_ok(&["run", &study, "--out", &out.to_string_lossy()]);
        assert!(out.join("summary.json").is_file());
    }
    // A metric short of a word gets the full name, not a neighbour that swaps a word.
    for (given, meant) in [
        ("surge.steady_speed", "surge.steady_surge_speed_m_s"),
        ("turn.turn_radius_m", "turn.steady_turn_radius_m"),
    ] {
        let study = write(
            "metric.toml",
            &common::cli::SMALL_STUDY.replace("surge.steady_surge_speed_m_s", given),
        );
        let out = d.path().join("out-metric");
        let e = one_error_line(&robosalmon(&[
            "run",
            &study,
            "--out",
            &out.to_string_lossy(),
        ]));
        assert!(
            e.contains(&format!(
                "unknown metric `{given}`; did you mean `{meant}`?"
            )),
            "{e}"
        );
        assert!(!out.exists());
    }
    // A key given without its section.
    let out = d.path().join("out-key");
    let out = out.to_string_lossy();
    let mut args: Vec<&str> =
        "simulate --vehicle tendon --maneuver step --set fin_span_m=0.1 --out"
            .split(' ')
            .collect();
    args.push(&out);
    let e = one_error_line(&robosalmon(&args));
    assert!(e.contains("did you mean `tail.fin_span_m`?"), "{e}");
}
