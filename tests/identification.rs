//! Identification on synthetic data with known parameters: recovery within the 95 % intervals,
//! intervals that narrow with less noise, and their coverage over seeded repetitions.

use crate::common;

use std::path::Path;

use robosalmon::config::VehicleConfig;
use robosalmon::ident::data::{Channel, InputKind};
use robosalmon::ident::model::{runs_csv, synth, SynthRun};
use robosalmon::ident::{fit, Identification};

const TRUE_BETA: f64 = 0.9;

fn truth() -> VehicleConfig {
    VehicleConfig::load("tendon", &[format!("thrust.lighthill_beta={TRUE_BETA}")]).unwrap()
}

/// Two short forward runs: cheap enough to fit many times.
fn cheap_plan() -> Vec<SynthRun> {
    [0.6, 1.0]
        .iter()
        .map(|&f| SynthRun {
            id: format!("surge_{f}"),
            duration_s: 20.0,
            rate_hz: 10.0,
            inputs: vec![(InputKind::TailFreq, f)],
            channels: vec![(Channel::U, 0.01)],
        })
        .collect()
}

fn study_text(sigma: f64) -> String {
    format!(
        r#"name = "t"
kind = "identify"
vehicle = "tendon"
data = ["runs.csv"]
starts = 0
refine = 1
max_iterations = 30
[channels]
u_m_s = {{ sigma = {sigma} }}
[[parameters]]
key = "thrust.lighthill_beta"
lower = 0.5
upper = 1.0
"#
    )
}

/// Fits β to one seeded synthetic data set; returns (estimate, 95 % half-width).
fn fit_beta(dir: &Path, seed: u64, noise: f64) -> (f64, f64) {
    let runs = synth(&truth(), &cheap_plan(), seed, noise).unwrap();
    std::fs::write(dir.join("runs.csv"), runs_csv(&runs)).unwrap();
    let path = dir.join("fit.toml");
    let id = Identification::from_text(&path, &study_text(0.01 * noise)).unwrap();
    let f = fit(&id).unwrap();
    (f.best.theta[0], f.uncertainty.ci95[0])
}

#[test]
#[ignore = "slow tier: repeated seeded fits (about 30 s)"]
fn the_interval_covers_the_truth_in_about_95_percent_of_repetitions() {
    let tmp = tempfile::tempdir().unwrap();
    let reps = 60;
    let covered = (0..reps)
        .filter(|&s| {
            let (b, h) = fit_beta(tmp.path(), 1000 + s, 1.0);
            (b - TRUE_BETA).abs() <= h
        })
        .count();
    let rate = covered as f64 / reps as f64;
    // 95 % nominal; the brief asks for 90–99 % (measured with these seeds: 57/60).
    assert!((0.90..=0.99).contains(&rate), "coverage {covered}/{reps}");
}

#[test]
fn the_interval_narrows_with_less_noise_and_still_covers_the_truth() {
    let tmp = tempfile::tempdir().unwrap();
    let (b1, h1) = fit_beta(tmp.path(), 0, 1.0);
    let (b2, h2) = fit_beta(tmp.path(), 0, 0.1);
    assert!((b1 - TRUE_BETA).abs() <= h1, "β {b1} ± {h1}");
    assert!((b2 - TRUE_BETA).abs() <= h2, "β {b2} ± {h2}");
    // The half-width scales with the noise: 10× less noise, ≈ 10× narrower.
    approx::assert_relative_eq!(h1 / h2, 10.0, max_relative = 0.1);
}

fn bin(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_robosalmon"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

#[test]
#[ignore = "slow tier: the shipped fit at its fine steps (about 25 s)"]
fn fit_surge_writes_every_output_and_recovers_the_synthetic_truth() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fit");
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/fit_surge.toml");
    let o = bin(&[
        "run",
        &study.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "fit.toml",
        "parameters.csv",
        "residuals.parquet",
        "residuals.csv",
        "correlation.csv",
        "summary.json",
        "fit_surge_1_00hz_u_m_s.svg",
        "profile_thrust_lighthill_beta.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The noise is 0.01 m/s: the fit's RMSE must match it and χ²/ν be ≈ 1.
    let rmse = s["channels"]["u_m_s"]["rmse_si"].as_f64().unwrap();
    approx::assert_relative_eq!(rmse, 0.01, max_relative = 0.05);
    approx::assert_relative_eq!(s["reduced_chi2"].as_f64().unwrap(), 1.0, max_relative = 0.1);
    // Within 3 standard errors of the truth stored beside the data (C_D 0.22, fin 1.15, β 0.9).
    let truth = [0.22, 1.15, 0.9];
    for (p, t) in s["parameters"].as_array().unwrap().iter().zip(truth) {
        let (e, se) = (
            p["estimate"].as_f64().unwrap(),
            p["std_err"].as_f64().unwrap(),
        );
        assert!((e - t).abs() < 3.0 * se, "{}: {e} ± {se} vs {t}", p["key"]);
    }
    // The right model at converged steps: no misfit, step-converged, linearised headline.
    let g = &s["goodness"];
    assert_eq!(g["misfit"], false, "{}", g["verdict"]);
    assert!(g["verdict"].as_str().unwrap().starts_with("no misfit"));
    assert_eq!(g["blocks"].as_array().unwrap().len(), 5);
    assert_eq!(s["step_check"]["converged"], true, "{}", s["step_check"]);
    assert_eq!(s["resampling"]["units"], "5 runs");
    for p in s["parameters"].as_array().unwrap() {
        assert_eq!(p["headline"], "linearised", "{p}");
        assert!(p["resampling_ci95"][0].as_f64().unwrap() < p["estimate"].as_f64().unwrap());
    }
    // A pair correlated beyond ±0.95 is warned about, and only such a pair. With the fin's drag
    // on its own normal velocity (not on u², as the hull's) forward runs tell the two apart
    // better than they did (hull–fin ρ ≈ −0.77, against −0.98 with the Seed's "wedge" drag), so
    // the shipped fit may or may not warn: it must warn exactly when the correlation matrix it
    // wrote has such an entry.
    let corr = std::fs::read_to_string(out.join("correlation.csv")).unwrap();
    let strong = corr.lines().skip(1).enumerate().any(|(i, l)| {
        l.split(',')
            .skip(1)
            .take(i)
            .any(|c| c.parse::<f64>().unwrap().abs() > 0.95)
    });
    let warned = s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("are correlated"));
    assert_eq!(warned, strong, "{corr}");
    // The figures say what they show: the correlation matrix labels its rows and columns with
    // the parameters and has a colour bar on [−1, 1]; the residual panels are in units of σ,
    // not of the channel; every PNG is at print resolution (1600 × 1200).
    let corr = std::fs::read_to_string(out.join("correlation.svg")).unwrap();
    for p in s["parameters"].as_array().unwrap() {
        let key = p["key"].as_str().unwrap();
        assert!(
            corr.matches(key).count() >= 2,
            "{key}: a row and a column label"
        );
    }
    assert!(corr.contains("correlation ρ"), "the colour bar's label");
    let resid = std::fs::read_to_string(out.join("residual_surge_1_00hz_u_m_s.svg")).unwrap();
    assert!(resid.contains("residual / σ"), "the residual axis is in σ");
    assert!(
        !resid.contains("(m/s)"),
        "not labelled in the channel's unit"
    );
    let png = std::fs::read(out.join("correlation.png")).unwrap();
    let (w, h) = (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    );
    assert!(w >= 1600 && h >= 1200, "{w} × {h}");
    // fit.toml is a vehicle file.
    let sim = tmp.path().join("sim");
    let o = bin(&[
        "simulate",
        "--vehicle",
        &out.join("fit.toml").to_string_lossy(),
        "--maneuver",
        "surge",
        "--out",
        &sim.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn bad(text: &str) -> String {
    common::cli::refused_run(text, None)
}

const GOOD: &str = common::cli::FIT_ONE_RUN;

#[test]
fn bad_identification_studies_are_one_line_errors() {
    let e = bad(&GOOD.replace("thrust.lighthill_beta", "thrust.lighthill_gamma"));
    assert!(
        e.contains("DIR/bad.toml:9: `parameters[0].key`") && e.contains("lighthill_gamma"),
        "{e}"
    );
    let e = bad(&GOOD.replace("lower = 0.5", "lower = 0.85"));
    assert!(
        e.contains(
            "DIR/bad.toml:10: `parameters[0]`: the bounds [0.85, 1] exclude the initial value 0.5008"
        ),
        "{e}"
    );
    // A fit searches only inside the stated range of each parameter.
    let e = bad(&GOOD.replace("lower = 0.5", "lower = 0.3"));
    assert!(
        e.contains("bounds [0.3, 1] leave the stated range [0.5, 1] of `thrust.lighthill_beta`"),
        "{e}"
    );
    // One run of one sample per channel is fewer samples than two free parameters.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("one.csv"),
        "t_s,u_m_s,tail_freq_hz\n0,0,1\n0.1,0.01,1\n",
    )
    .unwrap();
    let text = GOOD
        .replace(
            "data = [\"tank_tests/surge_runs.csv\"]",
            &format!(
                "data = [{:?}]",
                tmp.path().join("one.csv").to_string_lossy()
            ),
        )
        .replace("runs = [\"surge_1.00hz\"]\n", "")
        + "[[parameters]]\nkey = \"hull.surge_drag_coefficient\"\nlower = 0.05\nupper = 0.25\n";
    let e = bad(&text);
    assert!(e.contains("2 samples for 2 free parameters"), "{e}");
    let e = bad(&GOOD.replace("u_m_s = {", "u_mph = {"));
    assert!(e.contains("`channels.u_mph`: unknown channel"), "{e}");
}

/// The fit's goodness-of-fit checks: data of the fitted model with the stated noise raise
/// none; a stated σ ten times too small gives χ²/ν ≈ 100 and says so; data from a vehicle
/// whose hull drag differs from the model's (a structural error β cannot absorb) give
/// correlated residuals and say that too.
#[test]
fn a_fit_that_cannot_explain_its_data_is_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    let fit_with = |truth: &VehicleConfig, sigma: f64| {
        let runs = synth(truth, &cheap_plan(), 5, 1.0).unwrap();
        std::fs::write(tmp.path().join("runs.csv"), runs_csv(&runs)).unwrap();
        let id =
            Identification::from_text(&tmp.path().join("fit.toml"), &study_text(sigma)).unwrap();
        let f = fit(&id).unwrap();
        (f.uncertainty.s2, f.warnings)
    };
    let misfit = |w: &[String]| {
        w.iter()
            .filter(|x| x.starts_with("χ²/ν") || x.starts_with("residuals are not white"))
            .cloned()
            .collect::<Vec<_>>()
    };
    let (s2, w) = fit_with(&truth(), 0.01);
    assert!((0.7..1.3).contains(&s2), "χ²/ν = {s2}");
    assert!(misfit(&w).is_empty(), "{w:?}");
    let (s2, w) = fit_with(&truth(), 0.001);
    assert!(s2 > 50.0, "χ²/ν = {s2}");
    assert!(misfit(&w).iter().any(|x| x.contains("is above")), "{w:?}");
    let draggy = VehicleConfig::load(
        "tendon",
        &[
            format!("thrust.lighthill_beta={TRUE_BETA}"),
            "hull.surge_drag_coefficient=0.4".into(),
        ],
    )
    .unwrap();
    let (_, w) = fit_with(&draggy, 0.01);
    assert!(
        misfit(&w)
            .iter()
            .any(|x| x.starts_with("residuals are not white")),
        "{w:?}"
    );
}

#[test]
fn fit_remus100_yaw_recovers_the_synthetic_truth_of_a_torpedo_auv() {
    // The identification runs unchanged on REMUS 100: two synthetic turning runs
    // (data/tank_tests/remus100_turns.csv, truth T_yaw 1.25 s and C_Lδ 0.45 /rad beside it).
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fit");
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/fit_remus100_yaw.toml");
    let o = bin(&[
        "run",
        &study.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    approx::assert_relative_eq!(s["reduced_chi2"].as_f64().unwrap(), 1.0, max_relative = 0.1);
    for (p, t) in s["parameters"].as_array().unwrap().iter().zip([1.25, 0.45]) {
        let (e, se) = (
            p["estimate"].as_f64().unwrap(),
            p["std_err"].as_f64().unwrap(),
        );
        assert!((e - t).abs() < 3.0 * se, "{}: {e} ± {se} vs {t}", p["key"]);
    }
    // Damping and rudder lift trade against each other in a steady turn: the fit says so.
    assert!(s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("correlated")));
}

/// The step check inside the fit: data of the true vehicle at fine steps (0.625 / 3.125 ms),
/// fitted at the vehicle file's 5 / 25 ms, put β several standard errors off. The fit says it is not step-converged; with `refine_steps = true` it
/// halves the steps until the estimate moves by < 0.3 SE, and then covers the truth.
#[test]
fn a_fit_at_too_coarse_steps_says_so_and_refine_steps_refits_finer() {
    use robosalmon::ident::steps::SHIFT_LIMIT_SE;
    let tmp = tempfile::tempdir().unwrap();
    let fine = VehicleConfig::load(
        "tendon",
        &[
            format!("thrust.lighthill_beta={TRUE_BETA}"),
            "sim.dt_fast_s=0.000625".into(),
            "sim.dt_vehicle_s=0.003125".into(),
        ],
    )
    .unwrap();
    let plan: Vec<SynthRun> = [0.5, 0.75, 1.0]
        .iter()
        .map(|&f| SynthRun {
            id: format!("surge_{f}"),
            duration_s: 30.0,
            rate_hz: 20.0,
            inputs: vec![(InputKind::TailFreq, f)],
            channels: vec![(Channel::U, 0.01)],
        })
        .collect();
    let runs = synth(&fine, &plan, 11, 1.0).unwrap();
    std::fs::write(tmp.path().join("runs.csv"), runs_csv(&runs)).unwrap();
    let path = tmp.path().join("fit.toml");
    let coarse = fit(&Identification::from_text(&path, &study_text(0.01)).unwrap()).unwrap();
    let c = &coarse.step_check;
    assert!(!c.converged && c.refinements == 0, "{c:?}");
    let shift = c.levels[0].max_shift_se();
    assert!(shift > 1.0, "{c:?}");
    assert!(
        coarse
            .warnings
            .iter()
            .any(|w| w.starts_with("not step-converged")),
        "{:?}",
        coarse.warnings
    );
    // Whether the residuals can tell depends on the vehicle (with the tail's resistive forces
    // they do, χ²/ν = 1.12 and one channel not white); the step check says so either way.
    let text = study_text(0.01).replace(
        "max_iterations = 30",
        "max_iterations = 30\nrefine_steps = true",
    );
    let refined = fit(&Identification::from_text(&path, &text).unwrap()).unwrap();
    let r = &refined.step_check;
    assert!(r.converged && r.refinements >= 1, "{r:?}");
    assert!(r.levels.last().unwrap().max_shift_se() <= SHIFT_LIMIT_SE);
    let (df, _) = r.steps();
    assert!(df < 0.005 && refined.steps == Some(r.steps()), "{r:?}");
    let h = refined.headline[0].ci95;
    assert!((h[0]..=h[1]).contains(&TRUE_BETA), "β in {h:?}");
    // The first-order shift predicted the refit's move: same sign, within a factor of two.
    let moved = (refined.best.theta[0] - coarse.best.theta[0]) / coarse.uncertainty.std_err[0];
    let predicted = c.levels[0].shift_se[0];
    assert!(
        moved * predicted > 0.0 && (moved / predicted - 1.0).abs() < 1.0,
        "{moved} vs {predicted}"
    );
}

/// The resampling interval over time blocks of a single run, by bootstrap: seeded, and the
/// same on one thread as on two.
#[test]
fn a_block_bootstrap_is_seeded_and_independent_of_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = synth(&truth(), &cheap_plan()[1..], 4, 1.0).unwrap();
    std::fs::write(tmp.path().join("runs.csv"), runs_csv(&runs)).unwrap();
    let text = study_text(0.01)
        + "[resampling]\nmethod = \"bootstrap\"\nunits = \"time_blocks\"\nblocks_per_run = 4\nreplicates = 24\n";
    let id = Identification::from_text(&tmp.path().join("fit.toml"), &text).unwrap();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| fit(&id).unwrap())
    };
    let (a, b) = (on(1), on(2));
    let (ra, rb) = (a.resampling.unwrap(), b.resampling.unwrap());
    assert_eq!(ra.units, "4 time blocks of each of 1 run");
    assert_eq!(ra.estimates.len(), 24);
    assert_eq!(ra.estimates, rb.estimates);
    assert_eq!(ra.ci95, rb.ci95);
    let [lo, hi] = ra.ci95[0];
    assert!(lo < a.best.theta[0] && a.best.theta[0] < hi, "{lo} {hi}");
}
