//! A finished result is never lost (issue 26): a second run into a folder that holds an output
//! is refused unless `--replace` (or `--resume`) says otherwise, and a default folder is left
//! alone with the run written beside it; a refused `--resume` changes nothing in the folder,
//! so `report` still works on it; an input that never ends (a device) is refused at once; and
//! a design variable on a key that holds text is refused before any output exists.
//!
//! Every refusal is checked the same way: exit status 1, one line on stderr naming the way
//! out, and the folder byte for byte as it was.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::cli::{journal_lines, wait_for_journal, SMALL_STUDY};

const BIN: &str = env!("CARGO_BIN_EXE_robosalmon");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn rs_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit status 1 and one error line (warnings aside); returns it.
fn refused(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "exit status; stderr: {err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with("warning: "))
        .collect();
    assert_eq!(lines.len(), 1, "not one line: {err}");
    lines[0].to_string()
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            // The lock of a killed run is stale: a later run takes it over and releases it,
            // which is not a change to what the folder holds.
            if e.file_name()
                .to_string_lossy()
                .starts_with(".robosalmon.lock")
            {
                continue;
            }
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

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        let q = to.join(e.file_name());
        if p.is_dir() {
            copy_dir(&p, &q);
        } else {
            std::fs::copy(&p, &q).unwrap();
        }
    }
}

/// A quick study (20 s forward runs) with `budget` evaluations and no `out`.
fn quick_study(budget: usize) -> String {
    SMALL_STUDY.replace(
        "budget = 10\n",
        &format!(
            "budget = {budget}\nset = [\"maneuvers.surge.duration_s=20\", \"maneuvers.surge.window_s=4\"]\n"
        ),
    )
}

fn evaluations(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("evaluations.csv"))
        .unwrap()
        .lines()
        .count()
        - 1
}

#[test]
fn a_finished_output_is_replaced_only_with_replace_and_a_default_folder_gets_a_new_name() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let study = d.join("study.toml");
    std::fs::write(&study, quick_study(6)).unwrap();
    let out = d.join("s");
    let run = |extra: &[&str]| {
        let mut a = vec![
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        rs_in(d, &a)
    };
    ok(&run(&[]));
    assert_eq!(evaluations(&out), 6);
    let before = snapshot(&out);
    // A quick test run into the same folder: refused, nothing changed.
    let line = refused(&run(&["--budget", "3"]));
    assert!(
        line.contains("finished output of `run`")
            && line.contains("--replace")
            && line.contains("another --out"),
        "{line}"
    );
    assert_eq!(snapshot(&out), before);
    // With --replace it replaces.
    ok(&run(&["--budget", "3", "--replace"]));
    assert_eq!(evaluations(&out), 3);
    // --resume and --replace together make no sense.
    let line = refused(&run(&["--resume", "--replace"]));
    assert!(line.contains("contradict"), "{line}");
    // A default folder: the second run goes beside it, and says where.
    ok(&rs_in(d, &["run", "study.toml", "--budget", "2"]));
    let first = d.join("reports/t");
    let kept = snapshot(&first);
    let note = ok(&rs_in(d, &["run", "study.toml", "--budget", "3"]));
    assert!(
        note.contains("reports/t holds the finished output of `run`")
            && note.contains("writes reports/t-2"),
        "{note}"
    );
    assert_eq!(snapshot(&first), kept);
    assert_eq!(evaluations(&d.join("reports/t-2")), 3);
    assert_eq!(evaluations(&first), 2);
}

#[test]
fn simulate_synth_and_compare_refuse_to_replace_a_finished_output() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let quick = "maneuvers.step.hold_s=0.2";
    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "simulate",
            [
                "simulate",
                "--vehicle",
                "tendon",
                "--maneuver",
                "step",
                "--set",
                quick,
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            "compare",
            [
                "compare",
                "tendon",
                "propeller",
                "--maneuvers",
                "step",
                "--set",
                quick,
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            "synth",
            ["synth", "--noise", "0"].map(String::from).to_vec(),
        ),
    ];
    for (command, args) in cases {
        let out = d.join(command);
        let mut a: Vec<String> = args.clone();
        a.extend(["--out".to_string(), s(&out)]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        ok(&rs_in(d, &a));
        let before = snapshot(&out);
        let line = refused(&rs_in(d, &a));
        assert!(
            line.contains(&format!("finished output of `{command}`")) && line.contains("--replace"),
            "{command}: {line}"
        );
        assert_eq!(snapshot(&out), before, "{command}");
        let mut again = a.clone();
        again.push("--replace");
        ok(&rs_in(d, &again));
    }
}

#[test]
fn an_interrupted_study_is_continued_with_resume_or_restarted_with_replace_never_silently() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let study = d.join("study.toml");
    std::fs::write(&study, quick_study(400)).unwrap();
    let out = d.join("s");
    let args = [
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(d)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The header and at least two evaluations, then SIGKILL.
    wait_for_journal(&out.join("journal.jsonl"), 3, Duration::from_secs(60));
    child.kill().ok();
    child.wait().unwrap();
    let done = journal_lines(&out.join("journal.jsonl"));
    assert!((3..401).contains(&done), "{done} journal lines");
    let before = snapshot(&out);
    let line = refused(&rs_in(d, &args));
    assert!(
        line.contains("interrupted") && line.contains("--resume") && line.contains("--replace"),
        "{line}"
    );
    assert_eq!(snapshot(&out), before);
    // --resume finishes it, keeping every evaluation the killed run journaled.
    let mut resume = args.to_vec();
    resume.push("--resume");
    ok(&rs_in(d, &resume));
    assert_eq!(evaluations(&out), 400);
}

/// One way a `--resume` can be refused: what to damage, and how to undo it (so that the
/// folder's stored tables match their checksums again and `report` can be tried).
struct Damage {
    name: &'static str,
    apply: fn(&Path, &Path),
}

fn edit_journal(out: &Path, f: impl FnOnce(Vec<String>) -> Vec<String>) {
    let p = out.join("journal.jsonl");
    let lines: Vec<String> = std::fs::read_to_string(&p)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    let mut text = f(lines).join("\n");
    text.push('\n');
    std::fs::write(p, text).unwrap();
}

/// The first digit of `line` after its first `:` changed.
fn edit_digit(line: &str) -> String {
    let at = line.find(':').unwrap_or(0);
    let (a, b) = line.split_at(at);
    let pos = b.find(|c: char| c.is_ascii_digit()).unwrap();
    let mut b = b.to_string();
    let c = b.as_bytes()[pos];
    let new = if c == b'9' { '0' } else { char::from(c + 1) };
    b.replace_range(pos..=pos, &new.to_string());
    format!("{a}{b}")
}

const DAMAGES: &[Damage] = &[
    Damage {
        name: "an edited digit",
        apply: |out, _| {
            edit_journal(out, |mut l| {
                l[2] = edit_digit(&l[2]);
                l
            })
        },
    },
    Damage {
        name: "a duplicated line",
        apply: |out, _| {
            edit_journal(out, |mut l| {
                let x = l[2].clone();
                l.insert(3, x);
                l
            })
        },
    },
    Damage {
        name: "a dropped checksum",
        apply: |out, _| {
            edit_journal(out, |mut l| {
                let cut = l[2]
                    .rfind('\t')
                    .or_else(|| l[2].rfind(' '))
                    .unwrap_or(l[2].len() / 2);
                l[2].truncate(cut);
                l
            })
        },
    },
    Damage {
        name: "CRLF line ends",
        apply: |out, _| {
            let p = out.join("journal.jsonl");
            let t = std::fs::read_to_string(&p).unwrap().replace('\n', "\r\n");
            std::fs::write(p, t).unwrap();
        },
    },
    Damage {
        name: "NUL bytes",
        apply: |out, _| {
            let p = out.join("journal.jsonl");
            let mut b = std::fs::read(&p).unwrap();
            let mid = b.len() / 3;
            b.splice(mid..mid, [0u8; 16]);
            std::fs::write(p, b).unwrap();
        },
    },
    Damage {
        name: "a deleted header",
        apply: |out, _| edit_journal(out, |l| l[1..].to_vec()),
    },
    Damage {
        name: "a journal of a different study",
        apply: |out, other| {
            std::fs::copy(other.join("journal.jsonl"), out.join("journal.jsonl")).unwrap();
        },
    },
    Damage {
        name: "a deleted journal",
        apply: |out, _| std::fs::remove_file(out.join("journal.jsonl")).unwrap(),
    },
];

#[test]
fn a_refused_resume_leaves_the_folder_byte_identical_and_report_still_works() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let study = d.join("study.toml");
    std::fs::write(&study, quick_study(6)).unwrap();
    let base = d.join("base");
    ok(&rs_in(d, &["run", "study.toml", "--out", "base"]));
    // Another study (another seed of the optimiser) for a foreign journal.
    let other_study = d.join("other.toml");
    std::fs::write(
        &other_study,
        quick_study(6).replace("name = \"t\"\n", "name = \"t\"\nseed = 99\n"),
    )
    .unwrap();
    let other = d.join("other");
    ok(&rs_in(d, &["run", "other.toml", "--out", "other"]));
    let journal = std::fs::read(base.join("journal.jsonl")).unwrap();
    let mut classes = 0;
    for damage in DAMAGES {
        let case = d.join(format!("case-{classes}"));
        copy_dir(&base, &case);
        (damage.apply)(&case, &other);
        let before = snapshot(&case);
        let line = refused(&rs_in(
            d,
            &["run", "study.toml", "--out", &s(&case), "--resume"],
        ));
        assert!(line.contains("journal"), "{}: {line}", damage.name);
        assert_eq!(
            snapshot(&case),
            before,
            "{}: the folder changed",
            damage.name
        );
        // Undo the damage: the marker was never touched, so `report` works.
        std::fs::write(case.join("journal.jsonl"), &journal).unwrap();
        ok(&rs_in(d, &["report", &s(&case)]));
        classes += 1;
    }
    // A changed study (a new seed, a new bound): the fingerprint refuses it.
    for (k, edit) in [
        ("name = \"t\"\n", "name = \"t\"\nseed = 7\n"),
        ("upper = 0.025\n", "upper = 0.024\n"),
    ]
    .into_iter()
    .enumerate()
    {
        let case = d.join(format!("changed-{k}"));
        copy_dir(&base, &case);
        let changed = d.join(format!("changed-{k}.toml"));
        std::fs::write(&changed, quick_study(6).replace(edit.0, edit.1)).unwrap();
        let before = snapshot(&case);
        let line = refused(&rs_in(
            d,
            &["run", &s(&changed), "--out", &s(&case), "--resume"],
        ));
        assert!(line.contains("different study"), "{line}");
        assert_eq!(
            snapshot(&case),
            before,
            "a changed study: the folder changed"
        );
        ok(&rs_in(d, &["report", &s(&case)]));
        classes += 1;
    }
    assert_eq!(classes, DAMAGES.len() + 2);
}

/// Runs the binary, killing it if it has not finished after `limit` (a hang is a failure,
/// not a wait).
fn run_bounded(cwd: &Path, args: &[&str], limit: Duration) -> (Output, Duration) {
    let t0 = Instant::now();
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > limit {
            child.kill().ok();
            let o = child.wait_with_output().unwrap();
            panic!(
                "`robosalmon {}` still running after {limit:?}: {}",
                args.join(" "),
                String::from_utf8_lossy(&o.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let elapsed = t0.elapsed();
    (child.wait_with_output().unwrap(), elapsed)
}

#[test]
#[cfg(unix)]
fn devices_as_vehicle_hull_study_tank_file_and_catalogue_are_refused_at_once() {
    use std::os::unix::fs::symlink;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let tendon =
        std::fs::read_to_string(Path::new(ROOT).join("data/vehicles/tendon.toml")).unwrap();
    let mut cases: Vec<(String, Vec<String>)> = Vec::new();
    for dev in ["/dev/zero", "/dev/urandom"] {
        let tag = dev.trim_start_matches("/dev/");
        // The vehicle itself.
        cases.push((
            format!("--vehicle {dev}"),
            vec![
                "simulate".into(),
                "--vehicle".into(),
                dev.into(),
                "--maneuver".into(),
                "step".into(),
            ],
        ));
        cases.push((format!("keys {dev}"), vec!["keys".into(), dev.into()]));
        // A hull file that is a device (named directly, and through a link).
        let v = d.join(format!("hull_{tag}.toml"));
        std::fs::write(
            &v,
            tendon.replace(
                "hull = \"../hulls/robosalmon.toml\"",
                &format!("hull = \"{dev}\""),
            ),
        )
        .unwrap();
        cases.push((format!("hull = {dev}"), vec!["keys".into(), s(&v)]));
        // The study file.
        cases.push((format!("run {dev}"), vec!["run".into(), dev.into()]));
        // A tank-test file and a catalogue, as links with the right extension.
        let tank = d.join(format!("tank_{tag}.csv"));
        symlink(dev, &tank).unwrap();
        let fit = d.join(format!("fit_{tag}.toml"));
        std::fs::write(&fit, common::cli::fit_file(&tank)).unwrap();
        cases.push((
            format!("tank file {dev}"),
            vec!["run".into(), s(&fit), "--out".into(), s(&d.join("o"))],
        ));
        let cat = d.join(format!("motors_{tag}.csv"));
        symlink(dev, &cat).unwrap();
        let motor = std::fs::read_to_string(Path::new(ROOT).join("studies/motor_choice.toml"))
            .unwrap()
            .replace(
                "catalogue = \"motors.csv\"",
                &format!("catalogue = {:?}", s(&cat)),
            );
        assert!(motor.contains(&s(&cat)));
        let mc = d.join(format!("motor_{tag}.toml"));
        std::fs::write(&mc, motor).unwrap();
        cases.push((
            format!("catalogue {dev}"),
            vec!["run".into(), s(&mc), "--out".into(), s(&d.join("o"))],
        ));
    }
    for (what, args) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (o, took) = run_bounded(d, &a, Duration::from_secs(20));
        let line = refused(&o);
        assert!(line.contains("not a regular file"), "{what}: {line}");
        eprintln!("{what}: refused in {took:.2?}: {line}");
        assert!(!d.join("o").exists(), "{what}: an output was left");
    }
}

#[test]
fn a_real_variable_on_a_text_key_is_refused_with_its_line_before_any_output() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = quick_study(6).replace(
        "[[objectives]]",
        "[[variables]]\nkey = \"hull.added_mass_coriolis\"\nlower = 0.0\nupper = 1.0\n\n[[objectives]]",
    );
    let line_no = text
        .lines()
        .position(|l| l.contains("hull.added_mass_coriolis"))
        .unwrap()
        + 1;
    std::fs::write(d.join("study.toml"), &text).unwrap();
    let line = refused(&rs_in(d, &["run", "study.toml", "--out", "o"]));
    assert!(
        line.contains("hull.added_mass_coriolis")
            && line.contains("not a number")
            && line.contains(&format!("study.toml:{line_no}")),
        "{line}"
    );
    assert!(!d.join("o").exists(), "an output folder was made");
    assert!(!d.join("reports").exists());
}
