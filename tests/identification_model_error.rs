//! Identification when the model is wrong: data from a vehicle that differs from the fitted
//! model in one modelling choice the free parameters cannot absorb, fitted with the shipped
//! `fit_surge` set-up (hull C_D, fin C_D and Lighthill β from five forward runs).
//!
//! The check: misfit is detected in at least 90 % of the noise seeds, and the headline
//! interval (the resampling one under misfit) covers the true β in at least 80 % of them.
//! The same set-up on data of the fitted model itself raises no misfit and keeps the
//! linearised interval as the headline. Both checks run over 40 seeds in the slow tier
//! (`cargo test --release -- --ignored`, which CI runs), printing the rates the table of docs/guide.md
//! quotes (docs/model.md §10.7); the fast tier has the cheaper identification tests of
//! `tests/identification.rs`.

use std::path::Path;

use robosalmon::config::VehicleConfig;
use robosalmon::ident::data::{Channel, InputKind};
use robosalmon::ident::model::{runs_csv, synth, SynthRun};
use robosalmon::ident::{fit, Identification};

/// The truth of the shipped synthetic data: hull C_D, fin C_D, β.
const TRUTH: [f64; 3] = [0.22, 1.15, 0.9];

const KEYS: [&str; 3] = [
    "hull.surge_drag_coefficient",
    "thrust.fin_drag_coefficient",
    "thrust.lighthill_beta",
];

/// The vehicle that makes the data: the truth, plus `extra` (the model error).
fn data_vehicle(extra: &[&str]) -> VehicleConfig {
    let mut sets: Vec<String> = KEYS
        .iter()
        .zip(TRUTH)
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    sets.extend(extra.iter().map(|s| (*s).to_string()));
    VehicleConfig::load("tendon", &sets).unwrap()
}

/// The shipped plan's five forward runs, 30 s at 10 Hz (a little cheaper than the shipped
/// 40 s at 20 Hz).
fn plan() -> Vec<SynthRun> {
    [0.4, 0.55, 0.7, 0.85, 1.0]
        .iter()
        .map(|&f| SynthRun {
            id: format!("surge_{f:.2}hz"),
            duration_s: 30.0,
            rate_hz: 10.0,
            inputs: vec![(InputKind::TailFreq, f)],
            channels: vec![(Channel::U, 0.01)],
        })
        .collect()
}

const STUDY: &str = r#"name = "model_error"
kind = "identify"
vehicle = "tendon"
data = ["runs.csv"]
seed = 3
starts = 2
refine = 1
max_iterations = 40
[channels]
u_m_s = { sigma = 0.01 }
[[parameters]]
key = "hull.surge_drag_coefficient"
lower = 0.05
upper = 0.25
[[parameters]]
key = "thrust.fin_drag_coefficient"
lower = 1.1
upper = 1.3
[[parameters]]
key = "thrust.lighthill_beta"
lower = 0.5
upper = 1.0
"#;

/// What one seeded fit gives.
struct Outcome {
    misfit: bool,
    /// Per parameter: whether the headline and the linearised interval cover the truth, and
    /// the width ratio of the resampling to the linearised interval.
    headline_covers: [bool; 3],
    linear_covers: [bool; 3],
    width_ratio: [f64; 3],
    headline_kind: String,
}

fn one(dir: &Path, vehicle: &VehicleConfig, seed: u64) -> Outcome {
    let runs = synth(vehicle, &plan(), seed, 1.0).unwrap();
    std::fs::write(dir.join("runs.csv"), runs_csv(&runs)).unwrap();
    let id = Identification::from_text(&dir.join("fit.toml"), STUDY).unwrap();
    let f = fit(&id).unwrap();
    let r = f.resampling.as_ref().expect("five runs are resampled");
    let mut out = Outcome {
        misfit: f.goodness.misfit,
        headline_covers: [false; 3],
        linear_covers: [false; 3],
        width_ratio: [0.0; 3],
        headline_kind: f.headline[2].kind.clone(),
    };
    for (k, truth) in TRUTH.iter().enumerate() {
        let h = f.headline[k].ci95;
        out.headline_covers[k] = (h[0]..=h[1]).contains(truth);
        out.linear_covers[k] = (f.best.theta[k] - truth).abs() <= f.uncertainty.ci95[k];
        out.width_ratio[k] = (r.ci95[k][1] - r.ci95[k][0]) / (2.0 * f.uncertainty.ci95[k]);
    }
    out
}

/// Rates over `seeds`: (misfit detected, headline covers per parameter, linearised covers
/// per parameter, median width ratio per parameter), printed for the record.
fn rates(label: &str, extra: &[&str], seeds: u64) -> (f64, [f64; 3], [f64; 3], [f64; 3]) {
    use rayon::prelude::*;
    let tmp = tempfile::tempdir().unwrap();
    let vehicle = data_vehicle(extra);
    // The seeds in parallel, each in its own folder (a fit alone keeps two cores about 80 %
    // busy); each outcome depends on its seed only.
    let outcomes: Vec<Outcome> = (0..seeds)
        .into_par_iter()
        .map(|s| {
            let dir = tmp.path().join(s.to_string());
            std::fs::create_dir(&dir).unwrap();
            one(&dir, &vehicle, 500 + s)
        })
        .collect();
    let n = outcomes.len() as f64;
    let frac = |f: &dyn Fn(&Outcome) -> bool| outcomes.iter().filter(|o| f(o)).count() as f64 / n;
    let misfit = frac(&|o| o.misfit);
    let head = [0, 1, 2].map(|k| frac(&|o| o.headline_covers[k]));
    let lin = [0, 1, 2].map(|k| frac(&|o| o.linear_covers[k]));
    let ratio = [0, 1, 2].map(|k| {
        let mut v: Vec<f64> = outcomes.iter().map(|o| o.width_ratio[k]).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    });
    eprintln!(
        "{label}: {seeds} seeds; misfit {:.0} %; headline covers C_D {:.0} %, fin {:.0} %, β {:.0} % (β headline: {}); linearised covers {:.0} / {:.0} / {:.0} %; median width resampling / linearised {:.2} / {:.2} / {:.2}",
        100.0 * misfit,
        100.0 * head[0],
        100.0 * head[1],
        100.0 * head[2],
        outcomes[0].headline_kind,
        100.0 * lin[0],
        100.0 * lin[1],
        100.0 * lin[2],
        ratio[0],
        ratio[1],
        ratio[2]
    );
    (misfit, head, lin, ratio)
}

/// The model error: the data's servo position loop is softer than the model's (PID
/// k_p 70 V/rad and k_d 3 V·s/rad, both inside their stated ranges, instead of 90 and 1), so
/// the tail's amplitude and phase differ with frequency in a way no drag or thrust
/// coefficient reproduces.
const SOFT_SERVO: [&str; 2] = ["servo.pid.kp_v_per_rad=70", "servo.pid.kd_v_s_per_rad=3"];

fn check_model_error(seeds: u64) {
    let (misfit, head, lin, ratio) = rates("soft servo", &SOFT_SERVO, seeds);
    assert!(misfit >= 0.9, "misfit detected in {:.0} %", 100.0 * misfit);
    assert!(
        head[2] >= 0.8,
        "β headline coverage {:.0} %",
        100.0 * head[2]
    );
    // The linearised interval alone is overconfident here: that is what the test is for.
    assert!(lin[2] < head[2], "{lin:?} vs {head:?}");
    assert!(ratio[2] > 1.5, "{ratio:?}");
}

fn check_own_model(seeds: u64) {
    let (misfit, head, _, _) = rates("own model", &[], seeds);
    assert!(misfit <= 0.2, "false misfit in {:.0} %", 100.0 * misfit);
    assert!(head.iter().all(|&h| h >= 0.7), "{head:?}");
}

#[test]
#[ignore = "slow tier: 40 seeds per case (about 70 s on two cores)"]
fn coverage_under_model_error_over_40_seeds() {
    check_model_error(40);
    check_own_model(40);
}

/// The shipped study itself, `studies/fit_surge.toml` unchanged but for its data path (and without its step refinement), on the
/// softer-servo data made like the shipped runs (five 40 s runs at 20 Hz, 0.3125 / 1.5625 ms
/// steps, seed 2026): it reports misfit, and its headline β interval, the jackknife's, is several
/// times wider than the linearised one (which misses the truth here) and covers it.
#[test]
#[ignore = "slow tier: the shipped study at its 1.25 / 6.25 ms steps (about 10 s)"]
fn fit_surge_on_data_from_a_softer_servo_reports_misfit_and_covers_beta() {
    let tmp = tempfile::tempdir().unwrap();
    let mut sets: Vec<String> = KEYS
        .iter()
        .zip(TRUTH)
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    sets.extend(SOFT_SERVO.iter().map(|s| (*s).to_string()));
    sets.extend([
        "sim.dt_fast_s=0.0003125".into(),
        "sim.dt_vehicle_s=0.0015625".into(),
    ]);
    let truth = VehicleConfig::load("tendon", &sets).unwrap();
    let plan: Vec<SynthRun> = robosalmon::ident::model::default_plan()
        .into_iter()
        .filter(|r| r.id.starts_with("surge"))
        .collect();
    let runs = synth(&truth, &plan, 2026, 1.0).unwrap();
    std::fs::write(tmp.path().join("runs.csv"), runs_csv(&runs)).unwrap();
    let study = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/fit_surge.toml"),
    )
    .unwrap()
    .replace("tank_tests/surge_runs.csv", "runs.csv")
    // At the study's starting steps only: refining them under misfit (the standard errors
    // are small, so a step's error is many of them) would take minutes and is not what this
    // test checks.
    .replace("refine_steps = true\n", "");
    let id = Identification::from_text(&tmp.path().join("fit_surge.toml"), &study).unwrap();
    let f = fit(&id).unwrap();
    let h = f.headline[2].ci95;
    let lb: Vec<f64> = f.goodness.blocks.iter().map(|b| b.ljung_box_z).collect();
    // For the record (docs/guide.md quotes these).
    eprintln!(
        "fit_surge on softer-servo data: χ²/ν {:.3}; hull C_D {:.4}, fin C_D {:.4}, β {:.4} ± {:.4} (linearised), headline {} [{:.4}, {:.4}]; Ljung–Box z {:.1}–{:.1}; {} evaluations in {:.1} s; {}",
        f.goodness.reduced_chi2,
        f.best.theta[0],
        f.best.theta[1],
        f.best.theta[2],
        f.uncertainty.ci95[2],
        f.headline[2].kind,
        h[0],
        h[1],
        lb.iter().copied().fold(f64::INFINITY, f64::min),
        lb.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        f.evaluations,
        f.wall_s,
        f.goodness.verdict
    );
    assert!(f.goodness.misfit, "{}", f.goodness.verdict);
    assert!((h[0]..=h[1]).contains(&TRUTH[2]), "β headline {h:?}");
    assert!(h[1] - h[0] > 3.0 * 2.0 * f.uncertainty.ci95[2], "{h:?}");
    assert!(f.headline[2].kind.starts_with("jackknife"));
}
