//! End-to-end tests of `robosalmon run`: every shipped example study at a reduced budget,
//! thread-count determinism, resume after SIGKILL, and the bad-input errors.

use crate::common;

use std::process::Stdio;
use std::time::Duration;

use common::cli::{
    bin, journal_lines, robosalmon, run_ok, study, summary, table_without_wall_time,
    wait_for_journal,
};

#[test]
#[ignore = "slow tier: five studies at reduced budgets, each run twice (about 20 s)"]
fn every_example_study_runs_at_a_reduced_budget_and_its_best_design_simulates() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("pid_tuning", "40", "convergence.svg"),
        ("tendon_geometry", "24", "convergence.svg"),
        ("motor_choice", "96", "convergence.svg"),
        ("pareto_speed_turning", "40", "pareto.svg"),
        (
            "hydro_sweep",
            "24",
            "morris_surge_steady_surge_speed_m_s.svg",
        ),
    ];
    for (name, budget, plot) in cases {
        let out = tmp.path().join(name);
        let o = out.to_string_lossy().into_owned();
        run_ok(&["run", &study(name), "--budget", budget, "--out", &o]);
        for f in [
            "evaluations.parquet",
            "evaluations.csv",
            "summary.json",
            "study.toml",
            "baseline.toml",
            "journal.jsonl",
            plot,
        ] {
            assert!(out.join(f).is_file(), "{name}: {f} missing");
        }
        let s = summary(&out);
        assert_eq!(s["evaluations"], budget.parse::<u64>().unwrap(), "{name}");
        check_evaluation_columns(&out, name, &s);
        if name == "hydro_sweep" {
            // A DOE without objectives ranks sensitivities and names no best design.
            assert!(s["best"].is_null() && !out.join("best.toml").exists());
            continue;
        }
        assert!(s["best"]["metrics"].is_object(), "{name}: no best design");
        let rows = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
        assert_eq!(rows.lines().count(), budget.parse::<usize>().unwrap() + 1);
        // The best design is a vehicle file the simulator runs.
        let sim = tmp.path().join(format!("{name}-best"));
        run_ok(&[
            "simulate",
            "--vehicle",
            &out.join("best.toml").to_string_lossy(),
            "--maneuver",
            "surge",
            "--out",
            &sim.to_string_lossy(),
        ]);
        // The resolved study repeats the run.
        let again = tmp.path().join(format!("{name}-again"));
        run_ok(&[
            "run",
            &out.join("study.toml").to_string_lossy(),
            "--out",
            &again.to_string_lossy(),
        ]);
        assert_eq!(
            table_without_wall_time(&out),
            table_without_wall_time(&again),
            "{name}: the resolved study did not repeat the run"
        );
    }
    // The DOE ranks every variable for every response.
    let s = summary(&tmp.path().join("hydro_sweep"));
    let sens = s["sensitivity"].as_array().unwrap();
    assert_eq!(sens.len(), 3);
    assert_eq!(sens[0]["ranking"].as_array().unwrap().len(), 7);
}

/// The evaluations table of a study names its objective columns `<goal>:<metric>` and holds
/// the metric there in its own units; a failed row has null metrics and a failure class, a
/// successful one none; nothing is infinite; only the kind's columns are there; and
/// `evaluations.columns.md` describes every column.
fn check_evaluation_columns(out: &std::path::Path, name: &str, s: &serde_json::Value) {
    use polars::prelude::*;
    let df = ParquetReader::new(std::fs::File::open(out.join("evaluations.parquet")).unwrap())
        .finish()
        .unwrap();
    let has = |c: &str| df.column(c).is_ok();
    let (cost, pareto, best) = match name {
        "pareto_speed_turning" => (false, true, true),
        "hydro_sweep" => (false, false, false),
        _ => (true, false, true),
    };
    assert_eq!(
        (has("cost"), has("pareto"), has("best")),
        (cost, pareto, best),
        "{name}: cost, pareto, best columns"
    );
    assert!(!has("objective_0") && !has("reason"), "{name}: old columns");
    let f64s = |c: &str| -> Vec<Option<f64>> {
        let col = df.column(c).unwrap().cast(&DataType::Float64).unwrap();
        col.f64().unwrap().iter().collect()
    };
    let strs = |c: &str| -> Vec<Option<String>> {
        let col = df.column(c).unwrap();
        col.str()
            .unwrap()
            .iter()
            .map(|x| x.map(String::from))
            .collect()
    };
    let (status, failure) = (strs("status"), strs("failure"));
    // Validity warnings: null, or one or more messages joined by "; ".
    assert!(
        strs("warnings").iter().flatten().all(|w| !w.is_empty()),
        "{name}: an empty warnings cell is not null"
    );
    let metrics: Vec<String> = s["layout"]["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap().to_string())
        .collect();
    for (i, st) in status.iter().enumerate() {
        let failed = st.as_deref().unwrap().contains("failed");
        assert_eq!(failure[i].is_some(), failed, "{name}: row {i}");
        if failed {
            assert!(
                metrics.iter().all(|m| f64s(m)[i].is_none()),
                "{name}: row {i}"
            );
        }
    }
    for c in df.columns() {
        if c.dtype() == &DataType::Float64 {
            assert!(
                c.f64().unwrap().iter().flatten().all(f64::is_finite),
                "{name}: `{}` holds a non-finite value",
                c.name()
            );
        }
    }
    for o in s["layout"]["objectives"].as_array().unwrap() {
        let (goal, metric) = (o["goal"].as_str().unwrap(), o["metric"].as_str().unwrap());
        let col = format!("{goal}:{metric}");
        assert_eq!(f64s(&col), f64s(metric), "{name}: {col}");
    }
    let dict = std::fs::read_to_string(out.join("evaluations.columns.md")).unwrap();
    for c in df.get_column_names() {
        assert!(
            dict.contains(&format!("| `{c}` |")),
            "{name}: `{c}` not described"
        );
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("one");
    let b = tmp.path().join("two");
    for (dir, jobs) in [(&a, "1"), (&b, "2")] {
        run_ok(&[
            "run",
            &study("tendon_geometry"),
            "--budget",
            "36",
            "--jobs",
            jobs,
            "--out",
            &dir.to_string_lossy(),
        ]);
    }
    assert_eq!(table_without_wall_time(&a), table_without_wall_time(&b));
    assert_eq!(
        std::fs::read_to_string(a.join("best.toml")).unwrap(),
        std::fs::read_to_string(b.join("best.toml")).unwrap()
    );
}

#[test]
#[ignore = "slow tier: kills and resumes a study (about 15 s)"]
fn a_killed_study_resumes_without_losing_or_repeating_evaluations() {
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full");
    let killed = tmp.path().join("killed");
    let budget = "96";
    run_ok(&[
        "run",
        &study("tendon_geometry"),
        "--budget",
        budget,
        "--jobs",
        "2",
        "--out",
        &full.to_string_lossy(),
    ]);
    let mut child = bin()
        .args([
            "run",
            &study("tendon_geometry"),
            "--budget",
            budget,
            "--jobs",
            "1",
            "--out",
            &killed.to_string_lossy(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let journal = killed.join("journal.jsonl");
    wait_for_journal(&journal, 30, Duration::from_secs(60));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = journal_lines(&journal) - 1;
    assert!((29..96).contains(&done), "killed after {done} evaluations");
    assert!(!killed.join("summary.json").exists());
    run_ok(&[
        "run",
        &study("tendon_geometry"),
        "--budget",
        budget,
        "--resume",
        "--out",
        &killed.to_string_lossy(),
    ]);
    let s = summary(&killed);
    let replayed = s["replayed_from_journal"].as_u64().unwrap();
    let simulated = s["simulated_this_run"].as_u64().unwrap();
    let hits = s["cache_hits"].as_u64().unwrap();
    assert!(
        replayed as usize >= done - 1,
        "replayed {replayed} of {done}"
    );
    assert_eq!(
        replayed + simulated + hits,
        96,
        "an evaluation was lost or repeated"
    );
    assert_eq!(
        table_without_wall_time(&full),
        table_without_wall_time(&killed)
    );
    assert_eq!(
        std::fs::read_to_string(full.join("best.toml")).unwrap(),
        std::fs::read_to_string(killed.join("best.toml")).unwrap()
    );
    // A journal from another study is refused.
    let o = robosalmon(&[
        "run",
        &study("pid_tuning"),
        "--resume",
        "--out",
        &killed.to_string_lossy(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("different study"));
}

/// Writes a study into a temporary folder and runs it; returns the one-line error.
fn bad_study(text: &str, extra: Option<(&str, &str)>) -> String {
    common::cli::refused_run(text, extra)
}

const GOOD: &str = common::cli::SMALL_STUDY;

#[test]
fn bad_studies_fail_with_one_line_naming_file_line_and_key() {
    let e = bad_study(
        &GOOD.replace("budget = 10", "budget = 10\nbugdet = 3"),
        None,
    );
    assert!(
        e.contains("DIR/bad.toml:4") && e.contains("unknown field `bugdet`"),
        "{e}"
    );
    let e = bad_study(&GOOD.replace("lower = 0.01", "lower = 0.05"), None);
    assert!(
        e.contains("DIR/bad.toml:7: `variables[0].lower`: lower 0.05 must be below upper 0.025"),
        "{e}"
    );
    let e = bad_study(
        &GOOD.replace("surge.steady_surge_speed_m_s", "surge.top_speed"),
        None,
    );
    assert!(
        e.contains("DIR/bad.toml:11: `objectives[0].metric`: unknown metric `surge.top_speed`"),
        "{e}"
    );
    let e = bad_study(
        &GOOD.replace("tendon.arm_radius_m", "tendon.arm_length_m"),
        None,
    );
    assert!(
        e.contains("bad.toml:6: `variables[0].key`") && e.contains("arm_length_m"),
        "{e}"
    );
    let e = bad_study(&GOOD.replace("population = 5", "population = 2"), None);
    assert!(e.contains("optimiser.population"), "{e}");
    let e = bad_study(
        &GOOD.replace("differential_evolution", "simulated_annealing"),
        None,
    );
    assert!(e.contains("unknown method `simulated_annealing`"), "{e}");
    // A catalogue row with a missing value.
    let cat = "name,kind,resistance_ohm,gear_ratios\nA,motor,0.3,5;11\nB,motor,,11\n";
    let text = GOOD
        .replace(
            "[[variables]]\nkey = \"tendon.arm_radius_m\"\nlower = 0.01\nupper = 0.025",
            "[[variables]]\ntype = \"catalogue\"\nname = \"motor\"\ncatalogue = \"m.csv\"\n[variables.set]\n\"servo.motor.resistance_ohm\" = \"resistance_ohm\"",
        );
    let e = bad_study(&text, Some(("m.csv", cat)));
    assert_eq!(
        e.trim_end(),
        "error: DIR/m.csv: row 3, column `resistance_ohm`: missing value"
    );
}

#[test]
fn the_joint_calibration_runs_both_vehicles_on_one_hull() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cal");
    run_ok(&[
        "run",
        &study("calibrate_to_seed"),
        "--budget",
        "24",
        "--out",
        &out.to_string_lossy(),
    ]);
    let s = summary(&out);
    // Four targets, each with the closest any evaluation came to it.
    assert_eq!(s["closest_to_target"].as_array().unwrap().len(), 4);
    // One baseline and one best vehicle file per vehicle, loading again, with one hull.
    let load = |f: &str| {
        robosalmon::config::VehicleConfig::load(&out.join(f).to_string_lossy(), &[]).unwrap()
    };
    let hull = |c: &robosalmon::config::VehicleConfig| {
        let t: toml::Table = toml::from_str(&c.resolved_toml()).unwrap();
        t["hull"].clone()
    };
    let (bt, bp) = (load("best_tendon.toml"), load("best_propeller.toml"));
    assert_eq!(hull(&bt), hull(&bp));
    assert_eq!(
        hull(&load("baseline_tendon.toml")),
        hull(&load("baseline_propeller.toml"))
    );
    // The written files keep every range: the best design lies inside all of them.
    assert!(
        bt.warnings.is_empty() && bp.warnings.is_empty(),
        "{:?} {:?}",
        bt.warnings,
        bp.warnings
    );
    assert!(bt
        .annotation("hull.cross_flow_drag_coefficient")
        .is_some_and(|a| a.range.is_some()));
}

/// The defaults are the joint calibration's result (docs/results.md, "Calibration to the Seed") on the
/// model before its lifting surfaces took their inflow angle and its tail its resistive forces
/// (docs/model.md §5.4, §2.4.6). On the model as it is, none of the Seed's four numbers is
/// reached: the propeller vehicle's stabilisers' stalled normal force now stands normal to the
/// plate (radius 1.35 → 1.94 m, overshoot 42 → 34 %), and the tendon drive's fin lost the
/// Seed's "wedge" drag for the resistive forces of its own motion (radius 1.09 → 1.30 m,
/// overshoot 9.1 → −0.5 %, and it swims at 0.82 m/s, faster than the propeller vehicle's
/// 0.62 m/s, so the Seed's "the propeller vehicle is faster" does not hold), until the
/// calibration is repeated inside corrected ranges. The misses are listed here, so that a
/// recalibration that reaches them, or a change that loses another number or finding, fails
/// this test until docs/results.md's findings are updated.
const MISSED_UNTIL_RECALIBRATED: [(robosalmon::config::VehicleKind, &str); 4] = [
    (
        robosalmon::config::VehicleKind::Tendon,
        "turn.steady_turn_radius_m",
    ),
    (
        robosalmon::config::VehicleKind::Tendon,
        "zigzag.first_overshoot_pct",
    ),
    (
        robosalmon::config::VehicleKind::Propeller,
        "turn.steady_turn_radius_m",
    ),
    (
        robosalmon::config::VehicleKind::Propeller,
        "zigzag.first_overshoot_pct",
    ),
];

/// The Seed's findings that do not hold on the model as it is (see above).
const NOT_HELD_UNTIL_RECALIBRATED: [&str; 2] =
    ["surge.max_surge_speed_m_s", "surge.steady_surge_speed_m_s"];

#[test]
fn the_calibrated_defaults_reach_the_seeds_numbers_and_findings() {
    use robosalmon::config::VehicleKind;
    use robosalmon::seed::{compare, number_verdict, SEED_VALUES};
    let rows = compare().unwrap();
    for sv in &SEED_VALUES {
        let r = rows.iter().find(|r| r.metric == sv.metric).unwrap();
        let model = match sv.kind {
            VehicleKind::Tendon => r.ours_tendon,
            VehicleKind::Propeller => r.ours_propeller,
            VehicleKind::Auv => continue,
        };
        let (reached, text) = number_verdict(sv, model, robosalmon::seed::phase_range(r, sv.kind));
        let missed = MISSED_UNTIL_RECALIBRATED.contains(&(sv.kind, sv.metric));
        assert_eq!(reached, !missed, "{:?} {}: {text}", sv.kind, sv.metric);
    }
    let orderings: Vec<_> = rows
        .iter()
        .filter_map(|r| r.ordering.map(|o| (r.metric, o)))
        .collect();
    assert_eq!(orderings.len(), 5);
    for (metric, (_, holds)) in &orderings {
        let not_held = NOT_HELD_UNTIL_RECALIBRATED.contains(metric);
        assert_eq!(*holds, !not_held, "{metric}: {orderings:?}");
    }
}

/// A study warns about results not to take at face value: a best design on a bound (surge
/// speed grows with fin span, so its maximum lies at the upper end of the range searched),
/// and failures above 5 % (here the designs whose turn may not be extended far enough to
/// complete a revolution fail).
#[test]
fn a_study_flags_a_best_design_at_a_bound_and_a_high_failure_rate() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(
        &file,
        r#"name = "bounds"
vehicle = "tendon"
seed = 1
budget = 24
set = ["maneuvers.turn.duration_s=40", "maneuvers.execute_phases=1"]
maneuvers = ["surge", "turn"]
on_failure = "worst"
[[variables]]
key = "tail.fin_span_m"
lower = 0.06
upper = 0.10
[[variables]]
key = "maneuvers.turn.max_duration_s"
lower = 40
upper = 200
[[objectives]]
metric = "surge.steady_surge_speed_m_s"
goal = "maximise"
[optimiser]
method = "particle_swarm"
"#,
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = robosalmon(&[
        "run",
        &file.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let w = summary(&out)["warnings"].clone();
    let w: Vec<String> = serde_json::from_value(w).unwrap();
    assert!(
        w.iter()
            .any(|x| x.contains("tail.fin_span_m") && x.contains("upper bound")),
        "{w:?}\n{stdout}"
    );
    assert!(
        w.iter()
            .any(|x| x.contains("evaluations") && x.contains("maneuver_failed")),
        "{w:?}"
    );
    assert!(
        stdout.contains("warning: best design: tail.fin_span_m"),
        "{stdout}"
    );
}

/// A suite writes an index of its members (`index.md`, `index.html`, `index.json`): each
/// member's study file, output folder, status and headline result.
#[test]
fn a_suite_writes_an_index_of_its_member_studies() {
    let tmp = tempfile::tempdir().unwrap();
    let quick = common::cli::SMALL_STUDY.replace(
        "budget = 10\n",
        "budget = 10\nset = [\"maneuvers.surge.duration_s=20\", \"maneuvers.surge.window_s=4\"]\n",
    );
    std::fs::write(tmp.path().join("first.toml"), &quick).unwrap();
    std::fs::write(
        tmp.path().join("second.toml"),
        quick.replace("name = \"t\"", "name = \"t2\""),
    )
    .unwrap();
    let suite = tmp.path().join("suite.toml");
    std::fs::write(
        &suite,
        "name = \"s\"\nkind = \"suite\"\ndescription = \"two quick studies\"\nstudies = [\"first.toml\", \"second.toml\"]\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let stdout = run_ok(&[
        "run",
        &suite.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(stdout.contains("index.html"), "{stdout}");
    let ix: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    assert_eq!(ix["suite"], "s");
    let members = ix["members"].as_array().unwrap();
    assert_eq!(members.len(), 2);
    for (m, stem) in members.iter().zip(["first", "second"]) {
        assert_eq!(m["out"], stem);
        assert_eq!(m["status"], "finished");
        assert!(out.join(stem).join("report.html").is_file());
        let h = m["headline"].as_str().unwrap();
        assert!(h.contains("surge.steady_surge_speed_m_s"), "{h}");
    }
    let md = std::fs::read_to_string(out.join("index.md")).unwrap();
    assert!(
        md.contains("| study | output folder | status | headline result |"),
        "{md}"
    );
    assert!(md.contains("`first/report.md`"), "{md}");
    assert!(out.join("index.html").is_file());
}

/// Every study file shipped in `studies/` (found by listing the folder, so a new one is
/// included without a change here) parses and runs end to end at a tiny budget: one
/// generation of an optimiser, four samples of a comparison's uncertain parameters, an
/// identification with one start and a few iterations. Each writes its report.
#[test]
fn every_shipped_study_file_parses_and_runs_at_a_tiny_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 15, "{names:?}");
    std::fs::create_dir(tmp.path().join("studies")).unwrap();
    std::os::unix::fs::symlink(dir.parent().unwrap().join("data"), tmp.path().join("data"))
        .unwrap();
    for name in &names {
        let stem = name.trim_end_matches(".toml");
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        // Cheaper settings, each a whole-line edit of the shipped text (a missing line is no
        // edit): identifications start once, iterate a little at the default steps and skip
        // their profiles and the step refinement; uncertain designs take two samples.
        let small: String = text
            .lines()
            .map(|l| {
                let key = l.split('=').next().unwrap_or("").trim();
                match key {
                    "starts" => "starts = 1".to_string(),
                    "refine" => "refine = 0".to_string(),
                    "max_iterations" => "max_iterations = 3".to_string(),
                    "profile" | "refine_steps" => String::new(),
                    "samples" => "samples = 2".to_string(),
                    "set" if l.contains("sim.dt_fast_s") => String::new(),
                    _ => l.to_string(),
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        // The copies sit in a `studies` folder beside `data` (a link to the shipped data) and
        // `reports`, as in a project `robosalmon init` makes: a next-test study finds its fit's
        // finished output at `../reports/<fit>` (the fits sort before it) and its truth in
        // `../data`.
        let copy = tmp.path().join("studies").join(name);
        std::fs::write(&copy, &small).unwrap();
        let budget = match stem {
            "motor_choice" => "96",
            "hydro_sweep" => "16",
            "pareto_speed_turning" => "40",
            "pid_tuning" => "20",
            s if s.starts_with("seed_comparison") || s == "robust_vs_nominal" => "4",
            _ => "12",
        };
        let out = tmp.path().join("reports").join(stem);
        let o = robosalmon(&[
            "run",
            &copy.to_string_lossy(),
            "--budget",
            budget,
            "--out",
            &out.to_string_lossy(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        // On the model as it is the calibration's ordering constraints (the propeller vehicle
        // faster, the fish turning tighter) are met together by no design of a dozen
        // (MISSED_UNTIL_RECALIBRATED above): the study says so and keeps the least-violating
        // designs, which is what this run checks.
        if stem == "calibrate_to_seed" && !o.status.success() {
            assert!(
                err.contains("no feasible design")
                    && ["best_tendon.toml", "best_propeller.toml"]
                        .iter()
                        .all(|f| err.contains(f) && out.join(f).is_file()),
                "{name}: {err}"
            );
            continue;
        }
        assert!(o.status.success(), "{name}: {err}");
        assert!(
            out.join("robosalmon-output.json").is_file(),
            "{name}: no output marker"
        );
        let has_report = out.join("report.html").is_file() || out.join("index.md").is_file();
        assert!(has_report, "{name}: no report");
    }
}
