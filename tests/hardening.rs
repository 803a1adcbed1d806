//! Fault tests of every command (issue 11): output folders that cannot destroy anything, the
//! lock, resource limits, a journal that knows when it was damaged, checksummed stored tables,
//! and one clear line for every bad input. Every case of the "Why" list is here; each
//! checks that nothing is lost or overwritten, the exit status, and that stderr is one line.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::cli::{journal_lines, study, study_args, table_without_wall_time, wait_for_journal};

const BIN: &str = env!("CARGO_BIN_EXE_robosalmon");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Runs the binary in `cwd`.
fn rs_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs")
}

/// Runs the binary in the crate's folder.
fn rs(args: &[&str]) -> Output {
    rs_in(Path::new(ROOT), args)
}

fn strs(a: &[String]) -> Vec<&str> {
    a.iter().map(String::as_str).collect()
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts a failure with exit code `code` and exactly one stderr line of at most ~300
/// characters; returns it.
fn fails_with(o: &Output, code: i32) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "exit status; stderr: {err}");
    // Warning lines (values outside their stated ranges) may precede the one error line.
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with("warning: "))
        .collect();
    assert_eq!(lines.len(), 1, "not one line: {err}");
    assert!(
        lines[0].chars().count() <= 305,
        "line too long ({}): {err}",
        lines[0].len()
    );
    lines[0].to_string()
}

fn fails(o: &Output) -> String {
    fails_with(o, 1)
}

/// Every file under `dir` with its content (what must survive a refused command).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// No temporary folder or lock of this program anywhere under `dir`.
fn no_leftovers(dir: &Path) {
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            assert!(
                !name.contains(".tmp-")
                    && !name.starts_with(".robosalmon-staging")
                    && !name.starts_with(".robosalmon-previous")
                    && name != ".robosalmon.lock",
                "left behind: {}",
                e.path().display()
            );
            if e.path().is_dir() {
                stack.push(e.path());
            }
        }
    }
}

fn tendon_file() -> PathBuf {
    Path::new(ROOT).join("data/vehicles/tendon.toml")
}

/// The default tendon vehicle as one self-contained file (the shared hull inline, every
/// annotation kept), for copies written elsewhere.
fn tendon_text() -> String {
    robosalmon::config::VehicleConfig::load(&s(&tendon_file()), &[])
        .unwrap()
        .annotated_toml()
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

fn simulate(vehicle: &str, maneuver: &str, out: &Path, sets: &[&str]) -> Output {
    let mut a = vec![
        "simulate".to_string(),
        "--vehicle".into(),
        vehicle.into(),
        "--maneuver".into(),
        maneuver.into(),
        "--out".into(),
        s(out),
    ];
    for x in sets {
        a.push("--set".into());
        a.push((*x).to_string());
    }
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    rs(&a)
}

/// As [`simulate`], replacing what `out` holds (`--replace`).
fn resimulate(vehicle: &str, maneuver: &str, out: &Path, sets: &[&str]) -> Output {
    let mut args = vec![
        "simulate".to_string(),
        "--vehicle".into(),
        vehicle.into(),
        "--maneuver".into(),
        maneuver.into(),
        "--out".into(),
        s(out),
        "--replace".into(),
    ];
    for x in sets {
        args.push("--set".into());
        args.push((*x).to_string());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    rs(&args)
}

/// A short manoeuvre setting, so the CLI tests stay quick.
const QUICK: &str = "maneuvers.step.hold_s=0.2";

#[test]
fn out_at_the_current_folder_an_input_folder_a_file_or_a_foreign_folder_is_refused_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // 1. `--out .` in a folder of the user's files.
    let work = d.join("work");
    std::fs::create_dir(&work).unwrap();
    std::fs::write(work.join("notes.txt"), "mine").unwrap();
    let before = snapshot(&work);
    let e = fails(&rs_in(
        &work,
        &[
            "simulate",
            "--vehicle",
            "tendon",
            "--maneuver",
            "step",
            "--out",
            ".",
            "--set",
            QUICK,
        ],
    ));
    assert!(
        e.contains("did not write it") && e.contains("pick another --out"),
        "{e}"
    );
    assert_eq!(snapshot(&work), before);
    no_leftovers(d);
    // 2. `--out` the folder that holds the vehicle file (simulate, compare, synth).
    let vdir = d.join("vehicles");
    std::fs::create_dir(&vdir).unwrap();
    let v = vdir.join("mine.toml");
    std::fs::write(&v, tendon_text()).unwrap();
    let before = snapshot(&vdir);
    for args in [
        vec![
            "simulate",
            "--vehicle",
            &s(&v),
            "--maneuver",
            "step",
            "--out",
            &s(&vdir),
        ],
        vec!["compare", &s(&v), "tendon", "--out", &s(&vdir)],
        vec!["synth", "--vehicle", &s(&v), "--out", &s(&vdir)],
    ] {
        let e = fails(&rs(&args));
        assert!(
            e.contains("holds the input file") && e.contains("mine.toml"),
            "{args:?}: {e}"
        );
    }
    // … and a folder above it.
    let e = fails(&simulate(&s(&v), "step", d, &[QUICK]));
    assert!(e.contains("holds the input file"), "{e}");
    assert_eq!(snapshot(&vdir), before);
    // 3. `run STUDY --out` the study's own folder.
    let sdir = d.join("study");
    std::fs::create_dir(&sdir).unwrap();
    let sf = sdir.join("s.toml");
    std::fs::write(&sf, good_study()).unwrap();
    let before = snapshot(&sdir);
    let e = fails(&rs(&["run", &s(&sf), "--out", &s(&sdir)]));
    assert!(
        e.contains("holds the input file") && e.contains("s.toml"),
        "{e}"
    );
    assert_eq!(snapshot(&sdir), before);
    // 4. `--out` a file, and a folder under a file.
    let f = d.join("a_file");
    std::fs::write(&f, "x").unwrap();
    let e = fails(&simulate("tendon", "step", &f, &[QUICK]));
    assert!(e.contains("a_file") && e.contains("is a file"), "{e}");
    let e = fails(&simulate("tendon", "step", &f.join("sub"), &[QUICK]));
    assert!(e.contains("a_file") && e.contains("is a file"), "{e}");
    assert_eq!(std::fs::read(&f).unwrap(), b"x");
    // 5. A non-empty folder that this program did not write.
    let foreign = d.join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("results.csv"), "a,b\n").unwrap();
    let before = snapshot(&foreign);
    let e = fails(&rs(&["synth", "--out", &s(&foreign)]));
    assert!(
        e.contains("foreign") && e.contains("did not write it"),
        "{e}"
    );
    assert_eq!(snapshot(&foreign), before);
    no_leftovers(d);
}

#[test]
fn replacing_an_output_removes_only_what_it_held_and_a_failed_run_keeps_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    ok(&simulate("tendon", "step", &out, &[QUICK]));
    assert!(out.join("fin_angle.svg").is_file() && out.join("robosalmon-output.json").is_file());
    std::fs::write(out.join("my_notes.txt"), "keep me").unwrap();
    // A propeller run replaces it: the tendon-only figures go, the user's file stays.
    ok(&resimulate("propeller", "step", &out, &[QUICK]));
    assert!(!out.join("fin_angle.svg").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("my_notes.txt")).unwrap(),
        "keep me"
    );
    let marker: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("robosalmon-output.json")).unwrap())
            .unwrap();
    assert_eq!(marker["command"], "simulate");
    assert!(marker["files"]["metrics.json"]["fnv1a64"].is_string());
    assert!(!marker["entries"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e == "my_notes.txt"));
    // A failed run (a diverging simulation) leaves the previous output as it was.
    let before = snapshot(&out);
    let e = fails(&resimulate(
        "tendon",
        "surge",
        &out,
        &["hull.surge_drag_coefficient=1e7"],
    ));
    assert!(e.contains("non-finite"), "{e}");
    assert_eq!(snapshot(&out), before);
    no_leftovers(tmp.path());
    // A study that fails (aborts at its first evaluation) into that folder puts it back too.
    let sf = tmp.path().join("abort.toml");
    std::fs::write(
        &sf,
        good_study().replace(
            "budget = 10",
            "budget = 10\ntime_limit_s = 0.000001\non_failure = \"abort\"",
        ),
    )
    .unwrap();
    let e = fails(&rs(&["run", &s(&sf), "--out", &s(&out), "--replace"]));
    assert!(e.contains("on_failure = \"abort\""), "{e}");
    assert_eq!(snapshot(&out), before);
    no_leftovers(tmp.path());
    // A new output that would overwrite a file the user put there is refused.
    std::fs::write(out.join("fin_angle.svg"), "the user's figure").unwrap();
    let before = snapshot(&out);
    let e = fails(&resimulate("tendon", "step", &out, &[QUICK]));
    assert!(
        e.contains("fin_angle.svg") && e.contains("not written by robosalmon"),
        "{e}"
    );
    assert_eq!(snapshot(&out), before);
    no_leftovers(tmp.path());
    // A failed run into a new folder leaves nothing.
    let fresh = tmp.path().join("fresh");
    fails(&simulate(
        "tendon",
        "surge",
        &fresh,
        &["hull.surge_drag_coefficient=1e7"],
    ));
    assert!(!fresh.exists());
}

#[test]
fn a_second_run_into_a_locked_folder_is_refused_and_a_stale_lock_is_taken_over() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    ok(&simulate("tendon", "step", &out, &[QUICK]));
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_default();
    // A live process holds it (this test's own process).
    let lock = out.join(".robosalmon.lock");
    std::fs::write(
        &lock,
        format!(
            "{{\"pid\":{},\"host\":\"{host}\",\"started\":\"2026-01-01T00:00:00Z\",\"command\":\"run\"}}\n",
            std::process::id()
        ),
    )
    .unwrap();
    let t0 = Instant::now();
    let e = fails(&resimulate("tendon", "step", &out, &[QUICK]));
    assert!(e.contains("in use by another robosalmon run"), "{e}");
    assert!(
        t0.elapsed() < Duration::from_secs(30),
        "did not refuse at once"
    );
    // A dead process's lock on this host is taken over, and the user told.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    std::fs::write(
        &lock,
        format!(
            "{{\"pid\":{dead},\"host\":\"{host}\",\"started\":\"2026-01-01T00:00:00Z\",\"command\":\"run\"}}\n"
        ),
    )
    .unwrap();
    let o = resimulate("tendon", "step", &out, &[QUICK]);
    ok(&o);
    let note = String::from_utf8_lossy(&o.stderr);
    assert!(
        note.contains("took over the lock of process") && note.lines().count() == 1,
        "{note}"
    );
    assert!(!lock.exists(), "the lock was not released");
    // Another host's lock is never taken over.
    std::fs::write(
        &lock,
        format!("{{\"pid\":{dead},\"host\":\"elsewhere\",\"started\":\"2026-01-01T00:00:00Z\",\"command\":\"run\"}}\n"),
    )
    .unwrap();
    let e = fails(&resimulate("tendon", "step", &out, &[QUICK]));
    assert!(e.contains("on host elsewhere"), "{e}");
    std::fs::remove_file(&lock).unwrap();
}

#[test]
#[ignore = "slow tier: two 48-evaluation studies at once (about 10 s)"]
fn two_concurrent_runs_into_one_folder_do_not_mix() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let args = study_args("tendon_geometry", "48", &out, Some("1"), false);
    let first = Command::new(BIN)
        .args(&args)
        .current_dir(ROOT)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let journal = out.join("journal.jsonl");
    wait_for_journal(&journal, 3, Duration::from_secs(60));
    let e = fails(&rs(&strs(&args)));
    assert!(e.contains("in use by another robosalmon run"), "{e}");
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(journal_lines(&journal), 49, "one header and 48 evaluations");
    assert_eq!(table_without_wall_time(&out).len(), 49);
}

/// [`common::cli::SMALL_STUDY`] with a 20 s forward run, so that it runs quickly.
fn good_study() -> String {
    common::cli::SMALL_STUDY.replace(
        "budget = 10\n",
        "budget = 10\nset = [\"maneuvers.surge.duration_s=20\", \"maneuvers.surge.window_s=4\"]\n",
    )
}

/// Writes a study file into `dir` and runs it into `dir/out`.
fn run_study(dir: &Path, text: &str, extra: &[&str]) -> Output {
    let p = dir.join("study.toml");
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let mut a = vec!["run".to_string(), s(&p), "--out".into(), s(&out)];
    a.extend(extra.iter().map(|x| (*x).to_string()));
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    rs(&a)
}

#[test]
fn a_study_whose_evaluations_all_fail_or_are_all_infeasible_exits_non_zero() {
    let tmp = tempfile::tempdir().unwrap();
    // Every evaluation passes its wall-clock limit: exit 4, the reasons kept in the table.
    let e = fails_with(
        &run_study(
            tmp.path(),
            &good_study().replace("budget = 10", "budget = 10\ntime_limit_s = 0.000001"),
            &[],
        ),
        4,
    );
    assert!(
        e.contains("every evaluation failed (10 of 10") && e.contains("wall-clock"),
        "{e}"
    );
    let out = tmp.path().join("out");
    // Each failed row names its failure class; its metrics, objective and cost are null
    // (empty), never infinite.
    let csv = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |c: &str| head.iter().position(|h| *h == c).unwrap();
    for line in lines {
        let cells = common::cli::csv_cells(line);
        assert_eq!(cells[at("failure")], "time_limit", "{line}");
        for c in [
            "surge.steady_surge_speed_m_s",
            "maximise:surge.steady_surge_speed_m_s",
            "cost",
        ] {
            assert_eq!(cells[at(c)], "", "{c}: {line}");
        }
        assert!(!line.contains("inf"), "{line}");
    }
    // No design meets the constraint: exit 3, "no feasible design", the least-violating marked.
    let tmp = tempfile::tempdir().unwrap();
    let text = format!(
        "{}\n[[constraints]]\nmetric = \"surge.mean_power_w\"\nmax = 0.001\n",
        good_study()
    );
    let o = run_study(tmp.path(), &text, &[]);
    let e = fails_with(&o, 3);
    assert!(e.contains("no feasible design"), "{e}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("no feasible design"));
    let out = tmp.path().join("out");
    let best = std::fs::read_to_string(out.join("best.toml")).unwrap();
    assert!(best.starts_with("# NO FEASIBLE DESIGN"), "{best}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["best_feasible"], false);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("No feasible design"));
}

/// Journal lines as text.
fn lines(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap()
        .split_inclusive('\n')
        .map(str::to_string)
        .collect()
}

/// Changes one digit inside the metrics of a journal line.
fn edit_digit(line: &str) -> String {
    let m = line.find("\"m\":[").unwrap() + 5;
    let k = m + line[m..].find(|c: char| c.is_ascii_digit()).unwrap();
    let mut b = line.as_bytes().to_vec();
    b[k] = if b[k] == b'7' { b'8' } else { b'7' };
    String::from_utf8(b).unwrap()
}

#[test]
fn a_damaged_journal_is_detected_in_each_way() {
    let tmp = tempfile::tempdir().unwrap();
    let budget = "24";
    let full = tmp.path().join("full");
    let run = |out: &Path, resume: bool| {
        rs(&strs(&study_args(
            "tendon_geometry",
            budget,
            out,
            None,
            resume,
        )))
    };
    ok(&run(&full, false));
    let reference = table_without_wall_time(&full);
    let journal = full.join("journal.jsonl");
    let original = lines(&journal);
    assert_eq!(original.len(), 25);
    let restore = |j: &[String]| std::fs::write(&journal, j.concat()).unwrap();
    // 1. One edited digit in a metric of a middle line: refused, naming the line.
    let mut j = original.clone();
    j[10] = edit_digit(&j[10]);
    restore(&j);
    let e = fails(&run(&full, true));
    assert!(
        e.contains("journal.jsonl:11") && e.contains("checksum mismatch"),
        "{e}"
    );
    // 2. A line missing in the middle (an evaluation that had not finished when a parallel
    // run was killed looks the same): that evaluation is run again, same table.
    let mut j = original.clone();
    j.remove(5);
    restore(&j);
    ok(&run(&full, true));
    assert_eq!(table_without_wall_time(&full), reference);
    // 3. A line written twice (two runs interleaving): refused.
    let mut j = original.clone();
    j.insert(8, original[7].clone());
    restore(&j);
    let e = fails(&run(&full, true));
    assert!(
        e.contains("journal.jsonl:9") && e.contains("a second journal entry"),
        "{e}"
    );
    // 4. Bytes flipped in the header: refused.
    let mut j = original.clone();
    j[0] = j[0].replace("fingerprint", "fingerprimt");
    restore(&j);
    let e = fails(&run(&full, true));
    assert!(e.contains("journal.jsonl:1"), "{e}");
    // 5. A torn last line (a write cut short): dropped, reported, run again; same table.
    let mut j = original[..15].to_vec();
    j.push(original[15][..original[15].len() / 2].to_string());
    restore(&j);
    let o = run(&full, true);
    let stdout = ok(&o);
    assert!(
        stdout.contains("dropped the damaged last line 16"),
        "{stdout}"
    );
    assert_eq!(table_without_wall_time(&full), reference);
    // 6. An edited digit in the last line: dropped and reported too, the evaluation repeated.
    let mut j = original.clone();
    let last = j.len() - 1;
    j[last] = edit_digit(&j[last]);
    restore(&j);
    let stdout = ok(&run(&full, true));
    assert!(
        stdout.contains("dropped the damaged last line 25"),
        "{stdout}"
    );
    assert_eq!(table_without_wall_time(&full), reference);
    assert_eq!(lines(&journal).len(), original.len());
    // 7. Torn inside its header (killed before the first evaluation): resumes, and again.
    restore(&[original[0][..20].to_string()]);
    let stdout = ok(&run(&full, true));
    assert!(
        stdout.contains("dropped the damaged last line 1"),
        "{stdout}"
    );
    assert_eq!(table_without_wall_time(&full), reference);
    ok(&run(&full, true));
    assert_eq!(lines(&journal).len(), 25);
    // 8. A journal of the old format (no checksums): refused.
    restore(
        &original
            .iter()
            .map(|l| format!("{}\n", l.trim_end().rsplit_once('\t').unwrap().0))
            .collect::<Vec<_>>(),
    );
    let e = fails(&run(&full, true));
    assert!(
        e.contains("journal.jsonl:") && e.contains("no checksum"),
        "{e}"
    );
}

#[test]
#[ignore = "slow tier: four seeded kills and a resume (about 15 s)"]
fn seeded_sigkills_at_random_moments_then_resume_give_the_uninterrupted_result() {
    use rand::{Rng, SeedableRng};
    let tmp = tempfile::tempdir().unwrap();
    let budget = "60";
    // A run that is not resumed starts again over what a killed run left: `--replace`.
    let args = |out: &Path, resume: bool| {
        let mut a = study_args("tendon_geometry", budget, out, Some("2"), resume);
        if !resume && out.exists() {
            a.push("--replace".into());
        }
        a
    };
    let full = tmp.path().join("full");
    ok(&rs(&strs(&args(&full, false))));
    let reference = table_without_wall_time(&full);
    let killed = tmp.path().join("killed");
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let mut resume = false;
    let mut kills = 0;
    for _ in 0..4 {
        // Kill after a seeded delay: anywhere from start-up to the end of the run.
        let delay = Duration::from_millis(rng.random_range(20..600));
        let mut child = Command::new(BIN)
            .args(args(&killed, resume))
            .current_dir(ROOT)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(delay);
        let finished = child.try_wait().unwrap().is_some();
        child.kill().ok(); // SIGKILL
        child.wait().unwrap();
        if finished {
            break;
        }
        kills += 1;
        // A run killed before it wrote its journal's header has nothing to resume.
        resume = killed.join("journal.jsonl").is_file();
    }
    assert!(kills >= 1, "no run was killed");
    ok(&rs(&strs(&args(
        &killed,
        killed.join("journal.jsonl").is_file(),
    ))));
    assert_eq!(table_without_wall_time(&killed), reference);
    no_leftovers(tmp.path());
}

#[test]
fn report_refuses_a_folder_whose_stored_tables_changed() {
    let tmp = tempfile::tempdir().unwrap();
    let study_text = common::cli::FIT_ONE_RUN.replace(
        "[channels]",
        "starts = 0\nrefine = 1\nmax_iterations = 2\n[channels]",
    );
    let p = tmp.path().join("fit.toml");
    std::fs::write(&p, study_text).unwrap();
    let out = tmp.path().join("out");
    ok(&rs(&["run", &s(&p), "--out", &s(&out)]));
    // The report rebuilds from intact tables …
    ok(&rs(&["report", &s(&out)]));
    // … and refuses once a byte of residuals.parquet is flipped.
    let f = out.join("residuals.parquet");
    let mut b = std::fs::read(&f).unwrap();
    let k = b.len() / 2;
    b[k] ^= 0x20;
    std::fs::write(&f, &b).unwrap();
    let html = std::fs::read(out.join("report.html")).unwrap();
    let e = fails(&rs(&["report", &s(&out)]));
    assert!(
        e.contains("residuals.parquet") && e.contains("changed since robosalmon wrote it"),
        "{e}"
    );
    assert_eq!(std::fs::read(out.join("report.html")).unwrap(), html);
    // The fitted vehicle file loads again.
    robosalmon::config::VehicleConfig::load(&s(&out.join("fit.toml")), &[]).unwrap();
}

#[test]
fn runaway_inputs_are_refused_before_any_work_with_key_value_and_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (sets, key) in [
        (
            &["maneuvers.surge.duration_s=1e9"][..],
            "maneuvers.surge.duration_s",
        ),
        (&["sim.dt_fast_s=1e-12"][..], "sim.dt_fast_s"),
        (
            &["maneuvers.turn.approach_s=500"][..],
            "maneuvers.turn.approach_s",
        ),
        (
            &["maneuvers.zigzag.approach_s=70"][..],
            "maneuvers.zigzag.approach_s",
        ),
        (
            &["maneuvers.turn.approach_s=89.99"][..],
            "maneuvers.turn.approach_s",
        ),
        (&["maneuvers.step.hold_s=1e-9"][..], "maneuvers.step.hold_s"),
        (&["maneuvers.step.hold_s=0"][..], "maneuvers.step.hold_s"),
        (
            &["sim.dt_vehicle_s=0.005", "maneuvers.surge.duration_s=80000"][..],
            "maneuvers.surge.duration_s",
        ),
        (
            &[
                "sim.dt_fast_s=0.00001",
                "sim.dt_vehicle_s=0.01",
                "maneuvers.surge.duration_s=20000",
            ][..],
            "maneuvers.surge.duration_s",
        ),
    ] {
        let t0 = Instant::now();
        let e = fails(&simulate("tendon", "surge", &out, sets));
        let value: f64 = sets
            .last()
            .unwrap()
            .split('=')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            e.contains(key)
                && (e.contains(&format!("= {value}")) || e.contains(&format!("= {value:e}"))),
            "{sets:?}: {e}"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "{sets:?}: not refused before the work"
        );
        assert!(!out.exists());
    }
    // A population of 10⁸ is refused at once.
    let e = fails(&run_study(
        tmp.path(),
        &good_study().replace("population = 5", "population = 100000000"),
        &[],
    ));
    assert!(
        e.contains("optimiser.population") && e.contains("at most 100000"),
        "{e}"
    );
    // A tank file whose last time is 10⁹ s.
    let csv = tmp.path().join("long.csv");
    std::fs::write(&csv, "t_s,u_m_s,tail_freq_hz\n0,0,1\n1000000000,0.5,1\n").unwrap();
    let e = fails(&run_study(tmp.path(), &common::cli::fit_file(&csv), &[]));
    assert!(
        e.contains("long.csv: row 3, column `t_s`") && e.contains("one simulated day"),
        "{e}"
    );
}

#[test]
fn accepted_silently_no_more() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // `synth --noise nan`, `run --budget -1`: one line, clap's usage exit code.
    let e = fails_with(&rs(&["synth", "--noise", "nan", "--out", &s(&out)]), 2);
    assert!(e.contains("noise") && e.contains("[0, 100]"), "{e}");
    let e = fails_with(&rs(&["run", &study("pid_tuning"), "--budget", "-1"]), 2);
    assert!(e.contains("--budget") || e.contains("budget"), "{e}");
    // A `--set` value with a newline does not lose the rest.
    let e = fails(&simulate(
        "tendon",
        "step",
        &out,
        &["hull.mass_kg=7\nhull.semi_major_m=9"],
    ));
    assert!(e.contains("line break") && e.contains("\\n"), "{e}");
    // `--set kind=propeller` cannot make an unloadable vehicle file.
    let e = fails(&simulate("tendon", "step", &out, &["kind=propeller"]));
    assert!(e.contains("`kind` cannot be changed"), "{e}");
    // `compare` with one vehicle.
    let e = fails(&rs(&["compare", "tendon", "--out", &s(&out)]));
    assert!(e.contains("two or more vehicles"), "{e}");
    // A comparison file with one vehicle.
    let c = tmp.path().join("c.toml");
    std::fs::write(
        &c,
        "kind = \"comparison\"\nname = \"x\"\n[[vehicles]]\nfile = \"tendon\"\n",
    )
    .unwrap();
    let e = fails(&rs(&["run", &s(&c), "--out", &s(&out)]));
    assert!(e.contains("two or more vehicles"), "{e}");
    // NaN and infinity in a vehicle file or a `--set`.
    let e = fails(&simulate("tendon", "step", &out, &["hull.mass_kg=nan"]));
    assert!(e.contains("not a finite number"), "{e}");
    let text = tendon_text().replace("[hull]\n", "[hull]\nBAD\n");
    let line = text.lines().position(|l| l == "BAD").unwrap() + 1;
    let next = text.lines().nth(line).unwrap().to_string();
    let key = next.split('=').next().unwrap().trim().to_string();
    let v = tmp.path().join("v.toml");
    std::fs::write(
        &v,
        text.replace(&format!("BAD\n{next}"), &format!("{key} = inf")),
    )
    .unwrap();
    let e = fails(&simulate(&s(&v), "step", &out, &[]));
    assert!(
        e.contains(&format!("hull.{key}")) && e.contains("finite"),
        "{e}"
    );
    assert!(!out.exists());
    no_leftovers(tmp.path());
}

#[test]
fn every_vehicle_file_any_command_writes_loads_again() {
    use robosalmon::config::VehicleConfig;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let load = |p: PathBuf| {
        VehicleConfig::load(&s(&p), &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    };
    for v in ["tendon", "propeller"] {
        let out = d.join(format!("sim-{v}"));
        ok(&simulate(v, "step", &out, &[QUICK, "hull.ballast_kg=0.05"]));
        load(out.join("vehicle.toml"));
    }
    let out = d.join("cmp");
    ok(&rs(&[
        "compare",
        "tendon",
        "propeller",
        "--maneuvers",
        "step",
        "--out",
        &s(&out),
    ]));
    for e in std::fs::read_dir(out.join("vehicles")).unwrap().flatten() {
        load(e.path());
    }
    let out = d.join("synth");
    ok(&rs(&["synth", "--out", &s(&out), "--noise", "0"]));
    load(out.join("truth.toml"));
    let out = d.join("motor");
    ok(&rs(&[
        "run",
        &study("motor_choice"),
        "--budget",
        "96",
        "--out",
        &s(&out),
    ]));
    load(out.join("best.toml"));
    load(out.join("baseline.toml"));
    for e in std::fs::read_dir(out.join("comparison/vehicles"))
        .unwrap()
        .flatten()
    {
        load(e.path());
    }
}

#[test]
fn messages_name_the_right_file_and_key_once_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // A huge semi-major axis blames that key, once.
    let e = fails(&simulate(
        "tendon",
        "step",
        &out,
        &["hull.semi_major_m=1e30"],
    ));
    assert!(
        e.contains("`hull.semi_major_m` = 1e30") && !e.contains("hull.mass_kg"),
        "{e}"
    );
    assert_eq!(e.matches("hull.semi_major_m").count(), 1, "{e}");
    // A problem of a data file names the data file, not the study.
    let csv = tmp.path().join("runs.csv");
    std::fs::write(&csv, "t_s,u_m_s,tail_freq_hz\n0,0,50\n1,0.5,50\n").unwrap();
    let id = common::cli::fit_file(&csv);
    let e = fails(&run_study(tmp.path(), &id, &[]));
    assert!(
        e.contains("runs.csv") && !e.contains("study.toml") && e.contains("drive.max_tail_freq_hz"),
        "{e}"
    );
    // A UTF-8 BOM at the start of a CSV or TOML file is accepted.
    std::fs::write(
        &csv,
        "\u{feff}t_s,u_m_s,tail_freq_hz\n0,0,1\n0.5,0.1,1\n1,0.2,1\n",
    )
    .unwrap();
    let ds = robosalmon::ident::data::load(&csv, false).unwrap();
    assert_eq!(ds.runs[0].t_s.len(), 3);
    let v = tmp.path().join("bom.toml");
    std::fs::write(&v, format!("\u{feff}{}", tendon_text())).unwrap();
    ok(&simulate(&s(&v), "step", &out, &[QUICK]));
    let p = tmp.path().join("bom_study.toml");
    std::fs::write(&p, format!("\u{feff}{}", good_study())).unwrap();
    robosalmon::study::Study::load(&p).unwrap();
    // An invisible character in a column name is shown escaped.
    std::fs::write(&csv, "t_s,u_m_s\u{200b}\n0,0\n1,0.2\n").unwrap();
    let e = robosalmon::ident::data::load(&csv, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("u_m_s\\u{200b}"), "{e}");
    // A 10 MB header gives one short line.
    let big = tmp.path().join("big.csv");
    std::fs::write(&big, format!("t_s,{}\n0,0\n", "x".repeat(10_000_000))).unwrap();
    let e = fails(&run_study(
        tmp.path(),
        &id.replace("runs.csv", "big.csv"),
        &[],
    ));
    assert!(e.contains("big.csv") && e.contains('…'), "{e}");
    // An OS error names its path.
    let f = tmp.path().join("plain");
    std::fs::write(&f, "x").unwrap();
    let e = fails(&rs(&["report", &s(&f.join("x"))]));
    assert!(e.contains("plain"), "{e}");
    let e = fails(&rs(&["run", &s(&f.join("study.toml"))]));
    assert!(e.contains("plain"), "{e}");
}

#[test]
fn parquet_columns_of_other_types_are_refused_by_name_and_type() {
    let dir = Path::new(ROOT).join("tests/data/parquet");
    for (t, shown) in [
        ("bool", "Boolean"),
        ("decimal", "Decimal"),
        ("list", "List"),
        ("timestamp", "Timestamp"),
        ("dictionary", "Dictionary"),
        ("string", "Utf8"),
    ] {
        let e = robosalmon::ident::data::load(&dir.join(format!("u_{t}.parquet")), false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("column `u_m_s`") && e.contains(shown) && !e.contains('\n'),
            "{t}: {e}"
        );
    }
    let ds = robosalmon::ident::data::load(&dir.join("good_mixed.parquet"), false).unwrap();
    assert_eq!(ds.runs[0].id, "a");
    approx::assert_abs_diff_eq!(ds.runs[0].t_s[2], 2.0, epsilon = 0.0);
}

#[test]
fn a_full_disk_leaves_the_previous_output_intact_and_nothing_behind() {
    let tmp = tempfile::tempdir().unwrap();
    // The size of one output, in whole pages as a tmpfs counts it.
    let probe = tmp.path().join("probe");
    ok(&simulate("tendon", "step", &probe, &[QUICK]));
    let pages: u64 = snapshot(&probe)
        .values()
        .map(|v| (v.len() as u64).div_ceil(4096) * 4096)
        .sum();
    // A file system with room for one output and a half: the second must run out of space.
    let mnt = tmp.path().join("small");
    std::fs::create_dir(&mnt).unwrap();
    let kib = pages * 3 / 2 / 1024 + 16;
    let mounted = Command::new("mount")
        .args([
            "-t",
            "tmpfs",
            "-o",
            &format!("size={kib}k"),
            "tmpfs",
            &s(&mnt),
        ])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success());
    if !mounted {
        // CI runs as root and sets ROBOSALMON_REQUIRE_TMPFS=1: there the skip is a failure.
        assert!(
            std::env::var_os("ROBOSALMON_REQUIRE_TMPFS").is_none_or(|v| v != "1"),
            "cannot mount a small tmpfs, and ROBOSALMON_REQUIRE_TMPFS=1 requires this test"
        );
        eprintln!("note: skipped: cannot mount a small tmpfs here (needs root; ROBOSALMON_REQUIRE_TMPFS=1 makes this a failure)");
        return;
    }
    struct Unmount(PathBuf);
    impl Drop for Unmount {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(&self.0).status();
        }
    }
    let _unmount = Unmount(mnt.clone());
    let out = mnt.join("out");
    ok(&simulate("tendon", "step", &out, &[QUICK]));
    let before = snapshot(&out);
    let e = fails(&rs(&[
        "simulate",
        "--vehicle",
        "tendon",
        "--maneuver",
        "step",
        "--set",
        QUICK,
        "--out",
        &s(&out),
        "--replace",
    ]));
    assert!(e.contains("No space left on device"), "{e}");
    assert_eq!(snapshot(&out), before, "the previous output changed");
    no_leftovers(&mnt);
}
