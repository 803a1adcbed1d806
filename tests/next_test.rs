//! "Which tank test next" (`kind = "next_test"`), end to end: a straight run of a symmetric
//! torpedo AUV carries no information about its yaw coefficients and ranks last below every
//! turn; the shipped surge study runs from a fresh fit, names its top candidate, writes its
//! files, and repeats bit for bit with the same seed whatever the thread count; and a missing
//! fit folder or an unknown candidate key is one line naming the file and key.
//! (The information update itself has its known-answer tests in `ident::next_test::information`.)

use crate::common;

use std::path::{Path, PathBuf};

use common::cli::{run_ok, study};
use robosalmon::ident::next_test::{predict, NextTest};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Fits the shipped identification `name` into `dir/fit` and returns that folder.
fn fit_into(dir: &Path, name: &str) -> PathBuf {
    let out = dir.join("fit");
    run_ok(&["run", &study(name), "--out", &out.to_string_lossy()]);
    out
}

/// The shipped study `name`, with its identification, fit folder and truth given as absolute
/// paths (the fit in `fit`), written into `dir`.
fn shipped_with_fit(dir: &Path, name: &str, fit: &Path) -> PathBuf {
    let text = std::fs::read_to_string(study(name)).unwrap();
    let studies = Path::new(ROOT).join("studies");
    let text: String = text
        .lines()
        .map(|l| {
            let abs =
                |key: &str, rel: &str| format!("{key} = {:?}", studies.join(rel).to_string_lossy());
            let value = |l: &str| l.split('"').nth(1).unwrap_or("").to_string();
            if l.starts_with("identification = ") {
                abs("identification", &value(l))
            } else if l.starts_with("truth = ") {
                abs("truth", &value(l))
            } else if l.starts_with("fit = ") {
                format!("fit = {:?}", fit.to_string_lossy())
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text + "\n").unwrap();
    p
}

#[test]
fn a_straight_run_tells_nothing_about_yaw_and_ranks_below_every_turn() {
    let tmp = tempfile::tempdir().unwrap();
    let fit = fit_into(tmp.path(), "fit_remus100_yaw");
    let path = shipped_with_fit(tmp.path(), "next_test_remus100", &fit);
    let nt = NextTest::load(&path).unwrap();
    let pred = predict(&nt).unwrap();
    let straight = nt
        .file
        .candidates
        .iter()
        .position(|c| c.label.starts_with("straight"))
        .unwrap();
    // Last, below every turn.
    assert_eq!(*pred.order.last().unwrap(), straight, "{:?}", pred.order);
    let s = &pred.candidates[straight];
    for (c, other) in pred.candidates.iter().enumerate() {
        if c != straight {
            assert!(other.score > 100.0 * s.score.abs(), "{}", other.label);
        }
    }
    // With the rudder amidships the hull stays on its course: the yaw time constant and the
    // rudder's lift slope are not seen, and their widths stay as they are. Tolerance 10⁻³
    // relative: the new samples raise the degrees of freedom (t₀.₉₇₅ moves by ~10⁻⁴) and the
    // propeller's torque rolls the hull a little, which couples a trace of yaw (measured score
    // 2·10⁻⁵ nats).
    for (now, next) in pred.width95.iter().zip(&s.width95) {
        approx::assert_relative_eq!(*next, *now, max_relative = 1e-3);
    }
    assert!(s.score.abs() < 1e-3, "score {}", s.score);
}

#[test]
#[ignore = "slow tier: the shipped study twice (about 40 s)"]
fn the_shipped_surge_study_ranks_checks_and_repeats_with_the_same_seed() {
    let tmp = tempfile::tempdir().unwrap();
    let fit = fit_into(tmp.path(), "fit_surge");
    let path = shipped_with_fit(tmp.path(), "next_test_surge", &fit);
    let p = path.to_string_lossy().into_owned();
    let one = tmp.path().join("one");
    let stdout = run_ok(&["run", &p, "--out", &one.to_string_lossy(), "--jobs", "1"]);
    assert!(stdout.contains("check of"), "{stdout}");
    for f in [
        "ranking.csv",
        "summary.json",
        "report.html",
        "report.md",
        "widths.svg",
    ] {
        assert!(one.join(f).is_file(), "{f} missing");
    }
    let s = common::cli::summary(&one);
    assert_eq!(s["kind"], "next_test");
    // D-optimal: the best candidate is the one whose predicted covariance has the smallest
    // determinant, i.e. (for nearly uncorrelated gains) the smallest product of its predicted
    // widths; the ranking's first row must be that one, and its score the largest. (With the
    // Seed's "wedge" fin drag this was the one run at another stroke, which alone separated the
    // hull's drag from the fin's; with the fin's resistive force it is the turn.)
    let cands = s["candidates"].as_array().unwrap();
    let score = |c: &serde_json::Value| c["score"].as_f64().unwrap();
    let product = |c: &serde_json::Value| -> f64 {
        c["predicted_width95"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_f64().unwrap())
            .product()
    };
    let best = cands.iter().find(|c| c["rank"] == 1).unwrap();
    assert!(cands.iter().all(|c| score(c) <= score(best)), "{cands:?}");
    let smallest = cands.iter().map(product).fold(f64::MAX, f64::min);
    assert!(product(best) <= 1.05 * smallest, "{cands:?}");
    assert_eq!(s["top"][0], best["label"]);
    assert_eq!(s["top"].as_array().unwrap().len(), 3);
    assert_eq!(s["candidates"].as_array().unwrap().len(), 7);
    // The achieved widths are within 2 % of the predicted ones (measured: 0.5 %; the rest is
    // the refit's noise draw), and every predicted width of the top candidate is narrower
    // than now.
    let c = &s["check"];
    for i in 0..3 {
        let (pw, aw, now) = (
            c["predicted_width95"][i].as_f64().unwrap(),
            c["achieved_width95"][i].as_f64().unwrap(),
            s["current_width95"][i].as_f64().unwrap(),
        );
        approx::assert_relative_eq!(aw, pw, max_relative = 0.02);
        assert!(pw < now, "parameter {i}: {pw} vs {now}");
    }
    let ranking = std::fs::read_to_string(one.join("ranking.csv")).unwrap();
    assert_eq!(ranking.lines().count(), 8, "{ranking}");
    assert!(ranking.starts_with("rank,label,kind,score,samples,current_width95:hull."));
    // Same seed, another thread count: the same ranking and check, bit for bit.
    let two = tmp.path().join("two");
    run_ok(&["run", &p, "--out", &two.to_string_lossy(), "--jobs", "2"]);
    assert_eq!(
        ranking,
        std::fs::read_to_string(two.join("ranking.csv")).unwrap()
    );
    let without_times = |dir: &Path| {
        let mut v = common::cli::summary(dir);
        v["wall_time_s"] = serde_json::Value::Null;
        v["check"]["wall_time_s"] = serde_json::Value::Null;
        v
    };
    assert_eq!(without_times(&one), without_times(&two));
    // The report rebuilds from the stored tables.
    run_ok(&["report", &one.to_string_lossy()]);
}

#[test]
fn a_missing_fit_or_an_unknown_key_is_one_line_naming_file_and_key() {
    let studies = Path::new(ROOT).join("studies");
    let good = format!(
        "name = \"n\"\nkind = \"next_test\"\nidentification = {:?}\nfit = \"no_such_fit\"\ncriterion = \"d_optimal\"\nseed = 1\n[[candidates]]\nlabel = \"a\"\nkind = \"surge\"\ntail_freq_hz = 0.5\nduration_s = 10.0\nsample_rate_hz = 10.0\n",
        studies.join("fit_surge.toml").to_string_lossy()
    );
    let e = common::cli::refused_run(&good, None);
    assert!(
        e.contains("DIR/bad.toml:4: `fit`: no finished identification in `DIR/no_such_fit`")
            && e.contains("robosalmon run")
            && e.contains("fit_surge.toml --out DIR/no_such_fit"),
        "{e}"
    );
    let e = common::cli::refused_run(
        &good.replace("tail_freq_hz = 0.5", "tail_frequency_hz = 0.5"),
        None,
    );
    assert!(
        e.contains("DIR/bad.toml:10: unknown field `tail_frequency_hz`"),
        "{e}"
    );
    let e = common::cli::refused_run(&good.replace("\"d_optimal\"", "\"e_optimal\""), None);
    assert!(
        e.contains("DIR/bad.toml:5") && e.contains("e_optimal"),
        "{e}"
    );
}

#[test]
fn a_candidate_that_does_not_suit_the_vehicle_is_one_line_naming_its_key() {
    let tmp = tempfile::tempdir().unwrap();
    let fit = fit_into(tmp.path(), "fit_remus100_yaw");
    let good = format!(
        "name = \"n\"\nkind = \"next_test\"\nidentification = {:?}\nfit = {:?}\ncriterion = \"a_optimal\"\nseed = 1\n[[candidates]]\nlabel = \"a\"\nkind = \"turn\"\npropeller_rpm = 1000.0\nrudder_deg = 10.0\nduration_s = 10.0\nsample_rate_hz = 5.0\n",
        Path::new(ROOT)
            .join("studies/fit_remus100_yaw.toml")
            .to_string_lossy(),
        fit.to_string_lossy()
    );
    // The good file runs (A-optimal this time) and ranks its one candidate.
    let out = tmp.path().join("out");
    run_ok(&[
        "run",
        &write(tmp.path(), &good),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(common::cli::summary(&out)["criterion"], "a_optimal");
    let e = common::cli::refused_run(
        &good.replace("propeller_rpm = 1000.0", "tail_freq_hz = 1.0"),
        None,
    );
    assert!(
        e.contains("DIR/bad.toml:8: `candidates[0].tail_freq_hz`: is not an input of this identification's Auv vehicle"),
        "{e}"
    );
    let e = common::cli::refused_run(&good.replace("rudder_deg = 10.0", "rudder_deg = 0.0"), None);
    assert!(
        e.contains("`candidates[0].rudder_deg`: 0: a turn needs a finite, non-zero angle"),
        "{e}"
    );
    let e = common::cli::refused_run(
        &good.replace("duration_s = 10.0", "duration_s = -1.0"),
        None,
    );
    assert!(
        e.contains("`candidates[0].duration_s`: -1: must be a finite number > 0"),
        "{e}"
    );
}

fn write(dir: &Path, text: &str) -> String {
    let p = dir.join("good.toml");
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}
