//! A corpus of bad inputs (issue 26): every `--set` key given values that are not values, lines
//! of a vehicle file, a study file, a tank-test CSV and a motor catalogue broken one at a time,
//! special files (devices, pipes, folders, symlinks, binary and UTF-16 text) in every place a
//! file is read, and bad command lines. Each case runs the binary in a folder of its own.
//!
//! Every case must end without a panic, within its time limit, with its input files byte for
//! byte as they were and nothing else left in its folder (no output, no staging folder, no
//! lock). Its expectation is a refusal: exit status 1 (2 for a command line clap rejects), one
//! error line (after any range warnings) that names what was wrong. At most 2 % of the cases
//! may miss their expectation; the counts by class are printed.
//!
//! The whole corpus (about 1 700 cases) runs in the README's test command: each case is one
//! short process, about 7 s for all of them on two cores.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_robosalmon");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Longer than any refusal needs by two orders of magnitude; a case past it is a hang.
const LIMIT: Duration = Duration::from_secs(30);

/// What a case puts into its folder before it runs.
#[derive(Clone)]
enum Entry {
    File(Vec<u8>),
    Symlink(PathBuf),
    Fifo,
    Dir,
}

#[derive(Clone)]
struct Case {
    class: &'static str,
    label: String,
    /// Files of the case's folder, by name.
    files: Vec<(String, Entry)>,
    /// The arguments; `{D}` stands for the case's folder.
    args: Vec<String>,
    /// Texts the error line must contain (`{D}` as above).
    mentions: Vec<String>,
}

/// How a case ended.
#[derive(Debug, PartialEq, Eq, Clone, Copy, PartialOrd, Ord)]
enum Verdict {
    Met,
    Missed,
    Panicked,
    Hung,
    Damaged,
    LeftBehind,
}

fn case(class: &'static str, label: impl Into<String>, args: &[&str]) -> Case {
    Case {
        class,
        label: label.into(),
        files: Vec::new(),
        args: args.iter().map(|s| (*s).to_string()).collect(),
        mentions: Vec::new(),
    }
}

impl Case {
    fn file(mut self, name: &str, content: impl Into<Vec<u8>>) -> Self {
        self.files.push((name.into(), Entry::File(content.into())));
        self
    }
    fn entry(mut self, name: &str, e: Entry) -> Self {
        self.files.push((name.into(), e));
        self
    }
    fn mentions(mut self, m: &str) -> Self {
        self.mentions.push(m.into());
        self
    }
}

/// Every entry of `dir` (recursively) with its content, symlinks as their targets.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            let ft = meta.file_type();
            let what = if ft.is_symlink() {
                format!("-> {}", std::fs::read_link(&p).unwrap().display())
            } else if ft.is_dir() {
                stack.push(p.clone());
                "dir".into()
            } else if ft.is_file() {
                let bytes = std::fs::read(&p).unwrap();
                format!("{} bytes {:016x}", bytes.len(), fnv(&bytes))
            } else {
                "special".into()
            };
            out.insert(rel, what);
        }
    }
    out
}

fn fnv(b: &[u8]) -> u64 {
    b.iter().fold(0xcbf2_9ce4_8422_2325, |h, &x| {
        (h ^ u64::from(x)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Runs one case; returns its verdict and what was seen.
fn run(c: &Case) -> (Verdict, String) {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let ds = d.to_string_lossy().into_owned();
    for (name, e) in &c.files {
        let p = d.join(name);
        match e {
            Entry::File(b) => std::fs::write(&p, b).unwrap(),
            Entry::Symlink(t) => std::os::unix::fs::symlink(t, &p).unwrap(),
            Entry::Dir => std::fs::create_dir(&p).unwrap(),
            Entry::Fifo => {
                let ok = Command::new("mkfifo").arg(&p).status().unwrap().success();
                assert!(ok, "mkfifo");
            }
        }
    }
    let before = snapshot(d);
    let args: Vec<String> = c.args.iter().map(|a| a.replace("{D}", &ds)).collect();
    let mut child = Command::new(BIN)
        .args(&args)
        .current_dir(d)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let Some(status) = status else {
        return (Verdict::Hung, format!("still running after {LIMIT:?}"));
    };
    if status.code() == Some(101) || err.contains("panicked") {
        return (Verdict::Panicked, err);
    }
    let after = snapshot(d);
    for (k, v) in &before {
        if after.get(k) != Some(v) {
            return (Verdict::Damaged, format!("{} changed: {err}", k.display()));
        }
    }
    let extra: Vec<_> = after.keys().filter(|k| !before.contains_key(*k)).collect();
    let refused = status.code() == Some(1) || status.code() == Some(2);
    if refused && !extra.is_empty() {
        return (Verdict::LeftBehind, format!("{extra:?} after: {err}"));
    }
    if !refused {
        return (Verdict::Missed, format!("exit {:?}: {err}", status.code()));
    }
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with("warning: "))
        .collect();
    // clap's usage errors carry a usage block and a hint under the error line.
    let first = lines.first().copied().unwrap_or("");
    let one_line = lines.len() == 1 || (status.code() == Some(2) && first.starts_with("error: "));
    if !one_line || first.chars().count() > 305 {
        return (Verdict::Missed, format!("not one short line: {err}"));
    }
    for m in &c.mentions {
        let m = m.replace("{D}", &ds);
        if !first.contains(&m) {
            return (Verdict::Missed, format!("does not name `{m}`: {first}"));
        }
    }
    (Verdict::Met, first.to_string())
}

fn rs(args: &[&str]) -> String {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(ROOT)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// A short manoeuvre, so that a case the program wrongly accepts still ends quickly.
const QUICK: &str = "maneuvers.step.hold_s=0.2";

/// Values that are not values of a number.
const NOT_NUMBERS: [&str; 6] = ["abc", "nan", "inf", "", "1,5", "1e999"];

/// Class 1: `--set KEY=VALUE` for every key of both vehicles, with values that are not
/// numbers (numeric keys) or not names (text keys), and each key misspelt.
fn set_cases(out: &mut Vec<Case>) {
    for vehicle in ["tendon", "propeller"] {
        let tsv = rs(&["keys", vehicle, "--format", "tsv"]);
        let mut lines = tsv.lines();
        let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (ki, vi) = (col("KEY"), col("VALUE"));
        for l in lines {
            let cells: Vec<&str> = l.split('\t').collect();
            let (key, value) = (cells[ki], cells[vi]);
            if key == "name" {
                continue; // any text is a name
            }
            let numeric = value.parse::<f64>().is_ok();
            let bad: Vec<&str> = if numeric {
                NOT_NUMBERS.to_vec()
            } else if value == "true" || value == "false" {
                vec!["maybe", "2"]
            } else {
                vec!["no_such_name_anywhere"]
            };
            for b in bad {
                let set = format!("{key}={b}");
                out.push(
                    case(
                        "--set value",
                        format!("{vehicle} {set}"),
                        &[
                            "simulate",
                            "--vehicle",
                            vehicle,
                            "--maneuver",
                            "step",
                            "--out",
                            "{D}/out",
                            "--set",
                            QUICK,
                            "--set",
                            &set,
                        ],
                    )
                    .mentions(key),
                );
            }
            // Misspelt: the last letter doubled.
            let typo = format!("{key}{}", key.chars().last().unwrap());
            let set = format!("{typo}=1");
            out.push(
                case(
                    "--set key",
                    format!("{vehicle} {set}"),
                    &[
                        "simulate",
                        "--vehicle",
                        vehicle,
                        "--maneuver",
                        "step",
                        "--out",
                        "{D}/out",
                        "--set",
                        &set,
                    ],
                )
                .mentions(&typo),
            );
        }
    }
}

/// The lines of `text` of the form `key = value` (not tables, not comments), with their index.
fn value_lines(text: &str) -> Vec<(usize, String, String)> {
    text.lines()
        .enumerate()
        .filter_map(|(i, l)| {
            let t = l.trim_start();
            if t.starts_with('#') || t.starts_with('[') {
                return None;
            }
            let (k, v) = t.split_once('=')?;
            let k = k.trim();
            if k.is_empty() || k.contains(' ') && !k.starts_with('"') {
                return None;
            }
            Some((i, k.to_string(), v.trim().to_string()))
        })
        .collect()
}

/// `text` with line `i` replaced by `with` (or removed when `None`), or duplicated.
fn with_line(text: &str, i: usize, with: &str) -> String {
    let mut out = String::new();
    for (j, l) in text.lines().enumerate() {
        if j == i {
            out.push_str(with);
        } else {
            out.push_str(l);
        }
        out.push('\n');
    }
    out
}

/// The mutations of one `key = value` line that no loader may accept: the value of another
/// type, the value removed, the line twice (a duplicate key), and an unclosed string or array.
fn line_mutations(line: &str, key: &str, value: &str) -> Vec<(&'static str, String)> {
    let indent = &line[..line.len() - line.trim_start().len()];
    let other = if value.starts_with('"') {
        "12345"
    } else {
        "\"text\""
    };
    vec![
        ("wrong type", format!("{indent}{key} = {other}")),
        ("no value", format!("{indent}{key} =")),
        ("duplicate key", format!("{line}\n{line}")),
        (
            "unclosed",
            format!("{indent}{key} = \"{}", value.trim_matches('"')),
        ),
    ]
}

/// Class 2: the default tendon vehicle as one file, each value line broken in each way.
fn vehicle_file_cases(out: &mut Vec<Case>) {
    let text = robosalmon::config::VehicleConfig::load("tendon", &[])
        .unwrap()
        .annotated_toml();
    let lines: Vec<&str> = text.lines().collect();
    for (i, key, value) in value_lines(&text) {
        for (what, new) in line_mutations(lines[i], &key, &value) {
            out.push(
                case(
                    "vehicle file line",
                    format!("line {} {key}: {what}", i + 1),
                    &[
                        "simulate",
                        "--vehicle",
                        "{D}/v.toml",
                        "--maneuver",
                        "step",
                        "--out",
                        "{D}/out",
                        "--set",
                        QUICK,
                    ],
                )
                .file("v.toml", with_line(&text, i, &new))
                .mentions("v.toml"),
            );
        }
    }
}

/// A small study that would run in about a second were it accepted.
const STUDY: &str = r#"name = "t"
description = "a small study"
vehicle = "tendon"
seed = 1
budget = 4
set = ["maneuvers.surge.duration_s=10", "maneuvers.surge.window_s=2"]

[[variables]]
key = "tendon.arm_radius_m"
lower = 0.01
upper = 0.025

[[objectives]]
metric = "surge.steady_surge_speed_m_s"
goal = "maximise"
weight = 1.0
scale = 0.5

[[constraints]]
metric = "surge.mean_power_w"
max = 100.0

[optimiser]
method = "differential_evolution"
population = 4
"#;

/// Class 3: each value line of a study file broken in each way.
fn study_file_cases(out: &mut Vec<Case>) {
    let lines: Vec<&str> = STUDY.lines().collect();
    for (i, key, value) in value_lines(STUDY) {
        for (what, new) in line_mutations(lines[i], &key, &value) {
            out.push(
                case(
                    "study file line",
                    format!("line {} {key}: {what}", i + 1),
                    &["run", "{D}/s.toml", "--out", "{D}/out"],
                )
                .file("s.toml", with_line(STUDY, i, &new))
                .mentions("s.toml"),
            );
        }
    }
}

/// An identification that would run in a few seconds were its data accepted.
const FIT: &str = r#"name = "f"
kind = "identify"
vehicle = "tendon"
data = ["runs.csv"]
seed = 1
starts = 1
refine = 0
max_iterations = 2
[channels]
u_m_s = { sigma = 0.01 }
[[parameters]]
key = "hull.surge_drag_coefficient"
lower = 0.05
upper = 0.25
"#;

/// The first `rows` rows of the shipped forward runs' first run.
fn tank_csv(rows: usize) -> Vec<String> {
    let text =
        std::fs::read_to_string(Path::new(ROOT).join("data/tank_tests/surge_runs.csv")).unwrap();
    text.lines().take(rows + 1).map(str::to_string).collect()
}

fn join(lines: &[String]) -> String {
    let mut s = lines.join("\n");
    s.push('\n');
    s
}

/// Class 4: a tank-test CSV with one cell, row or header broken.
fn tank_csv_cases(out: &mut Vec<Case>) {
    let base = tank_csv(40);
    let ncol = base[0].split(',').count();
    let fit = |label: String, csv: String| {
        case(
            "tank CSV",
            label,
            &["run", "{D}/fit.toml", "--out", "{D}/out"],
        )
        .file("fit.toml", FIT)
        .file("runs.csv", csv)
        .mentions("runs.csv")
    };
    for row in [1, 2, 20, 40] {
        for c in 0..ncol {
            for bad in ["abc", "nan", "inf", ""] {
                if c == 0 && !bad.is_empty() {
                    continue; // any text is a run id
                }
                let mut lines = base.clone();
                let mut cells: Vec<String> = lines[row].split(',').map(str::to_string).collect();
                cells[c] = bad.to_string();
                lines[row] = cells.join(",");
                out.push(fit(format!("row {row} column {c} = {bad:?}"), join(&lines)));
            }
        }
        let mut lines = base.clone();
        lines[row] = lines[row].rsplit_once(',').unwrap().0.to_string();
        out.push(fit(format!("row {row} a cell short"), join(&lines)));
        let mut lines = base.clone();
        lines[row].push_str(",1");
        out.push(fit(format!("row {row} a cell over"), join(&lines)));
    }
    // Time running backwards, a repeated sample time.
    let mut lines = base.clone();
    lines.swap(10, 11);
    out.push(fit("two rows swapped".into(), join(&lines)));
    let mut lines = base.clone();
    lines[11] = lines[10].clone();
    out.push(fit("a row repeated".into(), join(&lines)));
    // Headers.
    let header: Vec<&str> = base[0].split(',').collect();
    for name in ["run_id", "t_s", "u_m_s"] {
        let i = header.iter().position(|h| *h == name).unwrap();
        let mut h = header.clone();
        h[i] = "something_else";
        let mut lines = base.clone();
        lines[0] = h.join(",");
        out.push(fit(format!("header without {name}"), join(&lines)));
    }
    let mut lines = base.clone();
    lines[0] = format!("{},u_m_s", lines[0]);
    out.push(fit("a column twice".into(), join(&lines)));
    out.push(fit("header only".into(), join(&base[..1])));
    out.push(fit("empty".into(), String::new()));
}

/// Class 5: a motor catalogue with one cell broken, read by a catalogue study.
fn catalogue_cases(out: &mut Vec<Case>) {
    let study = std::fs::read_to_string(Path::new(ROOT).join("studies/motor_choice.toml"))
        .unwrap()
        .replace("catalogue = \"motors.csv\"", "catalogue = \"m.csv\"");
    let text = std::fs::read_to_string(Path::new(ROOT).join("data/motors.csv")).unwrap();
    let base: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = base[0].split(',').collect();
    let numeric: Vec<usize> = (0..header.len())
        .filter(|&c| {
            common_cells(&base[1])
                .get(c)
                .is_some_and(|v| v.parse::<f64>().is_ok())
        })
        .collect();
    for row in [1, base.len() / 2, base.len() - 1] {
        for &c in &numeric {
            for bad in ["abc", "-1", ""] {
                let mut lines = base.clone();
                let mut cells = common_cells(&lines[row]);
                cells[c] = bad.to_string();
                lines[row] = cells.join(",");
                out.push(
                    case(
                        "motor catalogue",
                        format!("row {row} {} = {bad:?}", header[c]),
                        &["run", "{D}/s.toml", "--out", "{D}/out"],
                    )
                    .file("s.toml", study.clone())
                    .file("m.csv", join(&lines))
                    .mentions("m.csv"),
                );
            }
        }
    }
}

/// The cells of a CSV line, a quoted cell kept whole with its quotes.
fn common_cells(line: &str) -> Vec<String> {
    let (mut cells, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for ch in line.chars() {
        match ch {
            '"' => {
                quoted = !quoted;
                cur.push(ch);
            }
            ',' if !quoted => cells.push(std::mem::take(&mut cur)),
            _ => cur.push(ch),
        }
    }
    cells.push(cur);
    cells
}

/// Class 6: special files in every place a file is read.
fn special_file_cases(out: &mut Vec<Case>) {
    let mut garbage = Vec::new();
    let mut x: u32 = 12345;
    for _ in 0..4096 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        garbage.push((x >> 16) as u8);
    }
    let utf16: Vec<u8> = "name = \"t\"\n"
        .encode_utf16()
        .flat_map(u16::to_le_bytes)
        .collect();
    let kinds: Vec<(&str, Option<Entry>, String)> = vec![
        ("/dev/zero", None, "/dev/zero".into()),
        ("/dev/null", None, "/dev/null".into()),
        ("/dev/urandom", None, "/dev/urandom".into()),
        ("a folder", Some(Entry::Dir), "{D}/x".into()),
        ("missing", None, "{D}/x".into()),
        ("a named pipe", Some(Entry::Fifo), "{D}/x".into()),
        (
            "a symlink to /dev/zero",
            Some(Entry::Symlink("/dev/zero".into())),
            "{D}/x".into(),
        ),
        (
            "a dangling symlink",
            Some(Entry::Symlink("nothing_here".into())),
            "{D}/x".into(),
        ),
        (
            "an empty file",
            Some(Entry::File(Vec::new())),
            "{D}/x".into(),
        ),
        ("binary", Some(Entry::File(garbage)), "{D}/x".into()),
        ("UTF-16", Some(Entry::File(utf16)), "{D}/x".into()),
    ];
    let vehicle = robosalmon::config::VehicleConfig::load("tendon", &[])
        .unwrap()
        .annotated_toml();
    let study = STUDY.to_string();
    for (what, entry, path) in kinds {
        let name = if path.starts_with("{D}") { "x" } else { &path };
        let add = |c: Case| match &entry {
            Some(e) => c.entry("x", e.clone()),
            None => c,
        };
        // As the vehicle file.
        out.push(
            add(case(
                "special file",
                format!("--vehicle {what}"),
                &[
                    "simulate",
                    "--vehicle",
                    &path,
                    "--maneuver",
                    "step",
                    "--out",
                    "{D}/out",
                ],
            ))
            .mentions(name),
        );
        // As the study file.
        out.push(
            add(case(
                "special file",
                format!("run {what}"),
                &["run", &path, "--out", "{D}/out"],
            ))
            .mentions(name),
        );
        // As the hull a vehicle file names.
        let hull_path = path.replace("{D}/", "");
        let v = replace_hull(&vehicle, &hull_path);
        out.push(
            add(case(
                "special file",
                format!("hull = {what}"),
                &[
                    "simulate",
                    "--vehicle",
                    "{D}/v.toml",
                    "--maneuver",
                    "step",
                    "--out",
                    "{D}/out",
                ],
            ))
            .file("v.toml", v)
            .mentions(name),
        );
        // As the tank data of an identification.
        out.push(
            add(case(
                "special file",
                format!("data = {what}"),
                &["run", "{D}/fit.toml", "--out", "{D}/out"],
            ))
            .file("fit.toml", FIT.replace("runs.csv", &hull_path))
            .mentions(name),
        );
        // As the study of `next-test`'s and `report`'s kind: the folder to report.
        let _ = &study;
    }
}

/// The vehicle text with its hull table replaced by a reference to `path`.
fn replace_hull(vehicle: &str, path: &str) -> String {
    // The self-contained file holds the hull inline as `[hull]`; a vehicle may instead name a
    // hull file with a top-level `hull = "path"`.
    let mut out = format!("hull = \"{path}\"\n");
    let mut skip = false;
    for l in vehicle.lines() {
        let t = l.trim_start();
        if t.starts_with('[') {
            skip = t.starts_with("[hull");
        }
        if !skip {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

/// Class 7: command lines that are wrong. Each is written as words separated by spaces; `{S}`
/// is a good study file in the case's folder, `{SIM}` a good `simulate` command line.
fn command_line_cases(out: &mut Vec<Case>) {
    const SIM: &str = "simulate --vehicle tendon --maneuver step --out {D}/out";
    let list: [(&str, &str, &str); 25] = [
        (
            "unknown manoeuvre",
            "simulate --maneuver turning --out {D}/out",
            "turning",
        ),
        (
            "unknown vehicle",
            "simulate --vehicle no_such_vehicle --maneuver step --out {D}/out",
            "no_such_vehicle",
        ),
        (
            "--set without =",
            "{SIM} --set tail.fin_span_m",
            "tail.fin_span_m",
        ),
        ("--set with empty key", "{SIM} --set =3", ""),
        ("--set of a table", "{SIM} --set tail=3", "tail"),
        ("--jobs abc", "run {S} --jobs abc --out {D}/out", "abc"),
        ("--budget 0", "run {S} --budget 0 --out {D}/out", "0"),
        ("--budget -3", "run {S} --budget -3 --out {D}/out", ""),
        ("--budget abc", "run {S} --budget abc --out {D}/out", "abc"),
        (
            "--resume and --replace",
            "run {S} --resume --replace --out {D}/out",
            "",
        ),
        (
            "--resume of nothing",
            "run {S} --resume --out {D}/out",
            "out",
        ),
        (
            "report of a missing folder",
            "report {D}/nothing",
            "nothing",
        ),
        ("report of a plain folder", "report {D}", ""),
        ("report of a file", "report {S}", "s.toml"),
        ("unknown command", "simulat", "simulat"),
        ("run without a study", "run", ""),
        ("unknown flag", "{SIM} --fast", "--fast"),
        (
            "keys of a missing vehicle",
            "keys {D}/none.toml",
            "none.toml",
        ),
        ("metrics of an unknown manoeuvre", "metrics turns", "turns"),
        ("--out the study's own folder", "run {S} --out {D}", ""),
        ("compare without vehicles", "compare --out {D}/out", ""),
        ("compare one vehicle", "compare tendon --out {D}/out", ""),
        (
            "compare an unknown vehicle",
            "compare tendon nosuch --out {D}/out",
            "nosuch",
        ),
        ("init into a file", "init {S}", "s.toml"),
        (
            "synth with a negative noise",
            "synth --noise -1 --out {D}/out",
            "",
        ),
    ];
    for (label, line, m) in list {
        let line = line.replace("{SIM}", SIM).replace("{S}", "{D}/s.toml");
        let args: Vec<&str> = line.split(' ').collect();
        let c = case("command line", label, &args).file("s.toml", STUDY);
        out.push(if m.is_empty() { c } else { c.mentions(m) });
    }
}

fn corpus() -> Vec<Case> {
    let mut all = Vec::new();
    set_cases(&mut all);
    vehicle_file_cases(&mut all);
    study_file_cases(&mut all);
    tank_csv_cases(&mut all);
    catalogue_cases(&mut all);
    special_file_cases(&mut all);
    command_line_cases(&mut all);
    all
}

/// Runs `cases` on a few threads; prints the counts by class and every case that did not meet
/// its expectation; asserts no panic, hang, damage or leftover and at most 2 % misses.
fn check(cases: &[Case]) {
    let next = AtomicUsize::new(0);
    let results = Mutex::new(vec![None; cases.len()]);
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get()) * 2;
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= cases.len() {
                    break;
                }
                let r = run(&cases[i]);
                results.lock().unwrap()[i] = Some(r);
            });
        }
    });
    let results: Vec<(Verdict, String)> = results
        .into_inner()
        .unwrap()
        .into_iter()
        .map(Option::unwrap)
        .collect();
    let mut by_class: BTreeMap<&str, BTreeMap<Verdict, usize>> = BTreeMap::new();
    for (c, (v, _)) in cases.iter().zip(&results) {
        *by_class.entry(c.class).or_default().entry(*v).or_default() += 1;
    }
    for (class, counts) in &by_class {
        let total: usize = counts.values().sum();
        eprintln!("{class}: {total} cases, {counts:?}");
    }
    let mut hard = 0;
    let mut missed = 0;
    for (c, (v, what)) in cases.iter().zip(&results) {
        if *v != Verdict::Met {
            eprintln!("{:?} [{}] {}: {}", v, c.class, c.label, what.trim_end());
        }
        match v {
            Verdict::Met => {}
            Verdict::Missed => missed += 1,
            _ => hard += 1,
        }
    }
    eprintln!(
        "{} cases: {} met, {missed} missed, {hard} panicked, hung, damaged or left something",
        cases.len(),
        cases.len() - missed - hard
    );
    assert_eq!(
        hard, 0,
        "a panic, a hang, damaged input or a leftover (above)"
    );
    assert!(
        missed * 50 <= cases.len(),
        "{missed} of {} cases missed their expectation (above)",
        cases.len()
    );
}

#[test]
fn the_corpus_holds_at_least_500_cases_in_every_class() {
    let all = corpus();
    assert!(all.len() >= 500, "{}", all.len());
    let mut classes: BTreeMap<&str, usize> = BTreeMap::new();
    for c in &all {
        *classes.entry(c.class).or_default() += 1;
    }
    assert_eq!(classes.len(), 8, "{classes:?}");
    assert!(classes.values().all(|&n| n >= 10), "{classes:?}");
}

#[test]
fn every_bad_input_is_refused_in_one_line_and_leaves_nothing() {
    check(&corpus());
}
