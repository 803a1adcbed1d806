//! Property-based tests of every loader (issue 11): random and mutated vehicle files, `--set`
//! strings, study and identification files, catalogues, propeller tables, tank-test CSV and
//! Parquet, and journals. Each input gives an error or a valid value, never a panic; every
//! error text is one line; a value that loads is valid (a vehicle loads again from its own
//! resolved file, a tank run has finite values and increasing times).
//!
//! Seeded and bounded (fixed RNG seed, no failure files): the same inputs every run, about a
//! minute in all. `fuzz/` holds `cargo fuzz` targets for long runs of the same parsers.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

use robosalmon::config::VehicleConfig;
use robosalmon::maneuver::Maneuver;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Counts of inputs that loaded and that failed, to check that a test explores both.
#[derive(Default)]
struct Tally(std::cell::Cell<(u32, u32)>);

impl Tally {
    fn ok(&self) {
        let (a, b) = self.0.get();
        self.0.set((a + 1, b));
    }
    fn err(&self, e: &str) {
        one_line(e);
        let (a, b) = self.0.get();
        self.0.set((a, b + 1));
    }
    /// Both outcomes occurred at least `min` times each.
    fn both(&self, what: &str, min: u32) {
        let (a, b) = self.0.get();
        eprintln!("{what}: {a} loaded, {b} refused");
        assert!(a >= min && b >= min, "{what}: {a} loaded, {b} refused");
    }
}

fn runner(cases: u32, seed: u64) -> TestRunner {
    TestRunner::new(Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 256,
        ..Config::default()
    })
}

/// An error text must be one line.
fn one_line(e: &str) {
    assert!(
        !e.contains('\n') && !e.contains('\r'),
        "error text is not one line: {e:?}"
    );
}

fn file(rel: &str) -> (PathBuf, String) {
    let p = Path::new(ROOT).join(rel);
    let t = std::fs::read_to_string(&p).unwrap();
    (p, t)
}

/// Numbers that break naive loaders.
const WEIRD: [&str; 16] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e309",
    "-1",
    "0",
    "-0.0",
    "1e-320",
    "9999999999999999999",
    "0x10",
    "1e9",
    "-1e9",
    "\"7\"",
    "true",
    "[1, 2]",
];

/// Text that breaks naive parsers: quotes, brackets, line breaks, invisible characters.
fn junk() -> impl Strategy<Value = String> {
    prop::collection::vec(
        prop_oneof![
            Just("\n".to_string()),
            Just("\"".to_string()),
            Just("=".to_string()),
            Just("[".to_string()),
            Just("]".to_string()),
            Just(",".to_string()),
            Just("#".to_string()),
            Just("\u{feff}".to_string()),
            Just("\u{200b}".to_string()),
            Just(".".to_string()),
            "[a-z_]{1,8}".prop_map(|s| s),
            "-?[0-9]{1,4}(\\.[0-9]{1,3})?(e-?[0-9]{1,3})?".prop_map(|s| s),
            Just("é".to_string()),
        ],
        1..8,
    )
    .prop_map(|v| v.concat())
}

/// One edit of a text.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the k-th number (as a fraction of the count) with this text.
    Number(f64, String),
    /// Delete `len` characters at a position.
    Delete(f64, usize),
    /// Insert text at a position.
    Insert(f64, String),
    /// Duplicate a line.
    DupLine(f64),
    /// Delete a line.
    DelLine(f64),
}

fn edit() -> impl Strategy<Value = Edit> {
    let number = prop_oneof![
        prop::sample::select(WEIRD.to_vec()).prop_map(str::to_string),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        (-1000i64..1000).prop_map(|x| x.to_string()),
    ];
    prop_oneof![
        4 => (0.0..1.0f64, number).prop_map(|(k, s)| Edit::Number(k, s)),
        1 => (0.0..1.0f64, 1usize..20).prop_map(|(k, n)| Edit::Delete(k, n)),
        1 => (0.0..1.0f64, junk()).prop_map(|(k, s)| Edit::Insert(k, s)),
        1 => (0.0..1.0f64).prop_map(Edit::DupLine),
        1 => (0.0..1.0f64).prop_map(Edit::DelLine),
    ]
}

fn char_boundary(t: &str, frac: f64) -> usize {
    let mut k = ((t.len() as f64) * frac) as usize;
    while k < t.len() && !t.is_char_boundary(k) {
        k += 1;
    }
    k.min(t.len())
}

/// Byte ranges of the numeric literals of `t` (digits with an optional sign and decimals).
fn numbers(t: &str) -> Vec<(usize, usize)> {
    let b = t.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start_ok = i == 0 || matches!(b[i - 1], b' ' | b'=' | b'[' | b',');
        if start_ok
            && (b[i].is_ascii_digit()
                || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
        {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+' | b'_'))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut t = text.to_string();
    for e in edits {
        match e {
            Edit::Number(k, s) => {
                let nums = numbers(&t);
                if nums.is_empty() {
                    continue;
                }
                let (a, b) = nums[((nums.len() as f64 * k) as usize).min(nums.len() - 1)];
                t.replace_range(a..b, s);
            }
            Edit::Delete(k, n) => {
                let a = char_boundary(&t, *k);
                let mut b = (a + n).min(t.len());
                while b < t.len() && !t.is_char_boundary(b) {
                    b += 1;
                }
                t.replace_range(a..b, "");
            }
            Edit::Insert(k, s) => {
                let a = char_boundary(&t, *k);
                t.insert_str(a, s);
            }
            Edit::DupLine(k) | Edit::DelLine(k) => {
                let mut lines: Vec<&str> = t.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let i = ((lines.len() as f64 * k) as usize).min(lines.len() - 1);
                if matches!(e, Edit::DupLine(_)) {
                    lines.insert(i, lines[i]);
                } else {
                    lines.remove(i);
                }
                t = lines.join("\n") + "\n";
            }
        }
    }
    t
}

/// A vehicle that loads must be valid: it loads again from its resolved file, and a short
/// manoeuvre runs or fails with an error (never a panic).
fn check_vehicle(path: &Path, cfg: &VehicleConfig) {
    let again = VehicleConfig::from_text(path, &cfg.resolved_toml(), &[])
        .unwrap_or_else(|e| panic!("a loaded vehicle's resolved file does not load: {e}"));
    assert_eq!(again.resolved_toml(), cfg.resolved_toml());
    if cfg.maneuvers.step.hold_s <= 1.0 && cfg.sim.dt_fast_s >= 1e-3 {
        if let Err(e) = cfg.run(Maneuver::Step) {
            one_line(&e.to_string());
        }
    }
}

#[test]
fn mutated_vehicle_files_load_or_fail_in_one_line() {
    for (rel, seed) in [
        ("data/vehicles/tendon.toml", 1),
        ("data/vehicles/propeller.toml", 2),
    ] {
        let (path, text) = file(rel);
        let tally = Tally::default();
        runner(2000, seed)
            .run(&prop::collection::vec(edit(), 1..4), |edits| {
                let t = apply(&text, &edits);
                match VehicleConfig::from_text(&path, &t, &[]) {
                    Ok(cfg) => {
                        tally.ok();
                        check_vehicle(&path, &cfg);
                    }
                    Err(e) => tally.err(&e.to_string()),
                }
                Ok(())
            })
            .unwrap();
        tally.both(rel, 10);
    }
}

#[test]
fn random_set_strings_apply_or_fail_in_one_line() {
    let (path, text) = file("data/vehicles/tendon.toml");
    let base = VehicleConfig::from_text(&path, &text, &[]).unwrap();
    let tree: toml::Table = toml::from_str(&base.resolved_toml()).unwrap();
    let all: Vec<String> = robosalmon::config::leaves(&tree)
        .into_iter()
        .map(|(k, _)| k)
        .collect();
    let key = prop_oneof![
        4 => prop::sample::select(all),
        1 => junk(),
    ];
    let value = prop_oneof![
        prop::sample::select(WEIRD.to_vec()).prop_map(str::to_string),
        any::<f64>().prop_map(|x| format!("{x}")),
        (0.0..100.0f64).prop_map(|x| format!("{x}")),
        junk(),
    ];
    let set = (key, prop::bool::weighted(0.95), value).prop_map(|(k, eq, v)| {
        if eq {
            format!("{k}={v}")
        } else {
            format!("{k}{v}")
        }
    });
    let tally = Tally::default();
    runner(3000, 3)
        .run(&prop::collection::vec(set, 1..4), |sets| {
            match VehicleConfig::from_text(&path, &text, &sets) {
                Ok(cfg) => {
                    tally.ok();
                    check_vehicle(&path, &cfg);
                    // A value holding a line break never loads.
                    assert!(!sets.iter().any(|s| s
                        .split_once('=')
                        .is_some_and(|(_, v)| v.trim().contains('\n'))));
                }
                Err(e) => tally.err(&e.to_string()),
            }
            Ok(())
        })
        .unwrap();
    tally.both("--set", 10);
}

#[test]
fn mutated_study_files_load_or_fail_in_one_line() {
    use robosalmon::study::Study;
    for (name, seed) in [
        ("tendon_geometry", 4),
        ("motor_choice", 5),
        ("hydro_sweep", 6),
        ("pareto_speed_turning", 7),
        ("pid_tuning", 8),
    ] {
        let (path, text) = file(&format!("studies/{name}.toml"));
        let tally = Tally::default();
        runner(400, seed)
            .run(&prop::collection::vec(edit(), 1..4), |edits| {
                let t = apply(&text, &edits);
                match Study::from_text(&path, &t, None) {
                    Ok(s) => {
                        tally.ok();
                        assert!(s.file.budget >= 1);
                        assert!(!s.design_space.variables.is_empty());
                    }
                    Err(e) => tally.err(&e.to_string()),
                }
                Ok(())
            })
            .unwrap();
        tally.both(name, 3);
    }
}

#[test]
fn mutated_identification_files_load_or_fail_in_one_line() {
    let (path, text) = file("studies/fit_surge.toml");
    let tally = Tally::default();
    runner(500, 9)
        .run(&prop::collection::vec(edit(), 1..4), |edits| {
            let t = apply(&text, &edits);
            match robosalmon::ident::Identification::from_text(&path, &t) {
                Ok(id) => {
                    tally.ok();
                    assert!(!id.runs.is_empty() && !id.initial.is_empty());
                }
                Err(e) => tally.err(&e.to_string()),
            }
            Ok(())
        })
        .unwrap();
    tally.both("fit_surge", 5);
}

#[test]
fn mutated_catalogues_and_propeller_tables_parse_or_fail_in_one_line() {
    let (path, text) = file("data/motors.csv");
    runner(1000, 10)
        .run(&prop::collection::vec(edit(), 1..5), |edits| {
            let t = apply(&text, &edits);
            match robosalmon::study::catalogue::Catalogue::parse(&path, &t) {
                Ok(c) => {
                    for row in &c.rows {
                        for col in &c.columns {
                            if let Ok(x) = c.number(row, col) {
                                assert!(x.is_finite());
                            }
                        }
                    }
                }
                Err(e) => one_line(&e.to_string()),
            }
            Ok(())
        })
        .unwrap();
    let (path, text) = file("data/propellers/b_series_z3_pd1.2_ae0.50.csv");
    runner(1000, 11)
        .run(&prop::collection::vec(edit(), 1..5), |edits| {
            let t = apply(&text, &edits);
            if let Err(e) = robosalmon::model::propeller::PropellerTable::parse(&path, &t) {
                one_line(&e.to_string());
            }
            Ok(())
        })
        .unwrap();
}

fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (-10.0..100.0f64).prop_map(|x| format!("{x}")),
        1 => prop::sample::select(WEIRD.to_vec()).prop_map(str::to_string),
        1 => Just(String::new()),
        1 => "[a-z]{1,5}".prop_map(|s| s),
    ]
}

fn check_dataset(ds: &robosalmon::ident::data::Dataset) {
    for r in &ds.runs {
        assert!(r.t_s.len() >= 2);
        assert!(
            r.t_s.windows(2).all(|w| w[1] > w[0]),
            "times do not increase"
        );
        assert!(r.t_s.iter().all(|t| t.is_finite()));
        for v in r.measured.values().chain(r.inputs.values()) {
            assert_eq!(v.len(), r.t_s.len());
            assert!(v.iter().all(|x| x.is_finite()));
        }
    }
}

/// A cell of column `name` in row `i`: mostly valid, sometimes not.
fn tank_cell(name: &'static str, i: usize) -> BoxedStrategy<String> {
    let valid = match name {
        "t_s" => Just(format!("{}", i as f64 * 0.1)).boxed(),
        "run_id" => prop::sample::select(vec!["a", "b"])
            .prop_map(str::to_string)
            .boxed(),
        "tail_freq_hz" => (0.1..2.0f64).prop_map(|x| format!("{x}")).boxed(),
        _ => (-10.0..10.0f64).prop_map(|x| format!("{x}")).boxed(),
    };
    prop_oneof![12 => valid, 1 => cell()].boxed()
}

#[test]
fn random_tank_csv_loads_valid_runs_or_fails_in_one_line() {
    let extras = [
        "psi_deg",
        "tail_freq_hz",
        "run_id",
        "x_m",
        "speed",
        "u_m_s",
        "psi_rad",
    ];
    let table = (
        prop::collection::vec(any::<bool>(), extras.len()),
        0usize..12,
        any::<bool>(),
        prop::option::weighted(0.1, 0usize..12),
    )
        .prop_flat_map(move |(pick, n, drop, short)| {
            let mut header: Vec<&'static str> = vec!["t_s", "u_m_s"];
            for (x, p) in extras.iter().zip(pick) {
                if p && !(*x == "u_m_s" && header.contains(x)) {
                    header.push(x);
                }
            }
            let h = header.clone();
            let rows: Vec<BoxedStrategy<Vec<String>>> = (0..n)
                .map(|i| {
                    h.iter()
                        .map(|c| tank_cell(c, i))
                        .collect::<Vec<_>>()
                        .prop_map(move |mut r| {
                            if short == Some(i) {
                                r.pop();
                            }
                            r
                        })
                        .boxed()
                })
                .collect();
            (Just(header), rows, Just(drop))
        });
    let path = Path::new("runs.csv");
    let tally = Tally::default();
    runner(4000, 12)
        .run(&table, |(header, rows, drop)| {
            let mut text = header.join(",") + "\n";
            for r in rows {
                text.push_str(&r.join(","));
                text.push('\n');
            }
            match robosalmon::ident::data::parse_csv(path, &text, drop) {
                Ok(ds) => {
                    tally.ok();
                    check_dataset(&ds);
                }
                Err(e) => tally.err(&e.to_string()),
            }
            Ok(())
        })
        .unwrap();
    tally.both("random tank CSV", 10);
    // Mutations of the shipped runs.
    let (path, text) = file("data/tank_tests/surge_runs.csv");
    runner(1000, 13)
        .run(&prop::collection::vec(edit(), 1..4), |edits| {
            match robosalmon::ident::data::parse_csv(&path, &apply(&text, &edits), false) {
                Ok(ds) => check_dataset(&ds),
                Err(e) => one_line(&e.to_string()),
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn random_tank_parquet_loads_valid_runs_or_refuses_other_types_by_name() {
    use polars::prelude::*;
    #[derive(Debug, Clone)]
    enum Col {
        F(Vec<Option<f64>>),
        I(Vec<Option<i64>>),
        B(Vec<bool>),
        S(Vec<String>),
    }
    let n = 4usize;
    let col = prop_oneof![
        6 => prop::collection::vec(prop::option::weighted(0.97, prop_oneof![20 => -1.0..5.0f64, 1 => Just(f64::NAN), 1 => Just(f64::INFINITY), 1 => Just(1e12)]), n).prop_map(Col::F),
        2 => prop::collection::vec(prop::option::weighted(0.97, 0i64..3), n).prop_map(Col::I),
        1 => prop::collection::vec(any::<bool>(), n).prop_map(Col::B),
        1 => prop::collection::vec("[a-c0-9.]{0,3}", n).prop_map(Col::S),
    ];
    let t = prop_oneof![
        6 => Just(Col::F((0..n).map(|i| Some(i as f64 * 0.5)).collect())),
        1 => col.clone(),
    ];
    let extra = ["u_m_s", "run_id", "tail_freq_hz", "psi_rad"];
    let table = (
        t,
        prop::collection::vec((prop::sample::select(extra.to_vec()), col), 1..4),
    )
        .prop_map(|(t, rest)| {
            let mut v = vec![("t_s", t)];
            v.extend(rest);
            v
        });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("runs.parquet");
    let tally = Tally::default();
    runner(800, 14)
        .run(&table, |cols| {
            let mut seen = Vec::new();
            let mut columns = Vec::new();
            for (name, c) in &cols {
                if seen.contains(name) {
                    continue;
                }
                seen.push(*name);
                columns.push(match c {
                    Col::F(v) => Column::new((*name).into(), v.clone()),
                    Col::I(v) => Column::new((*name).into(), v.clone()),
                    Col::B(v) => Column::new((*name).into(), v.clone()),
                    Col::S(v) => Column::new((*name).into(), v.clone()),
                });
            }
            let mut df = DataFrame::new(n, columns).unwrap();
            robosalmon::report::table::write_parquet(&mut df, &path).unwrap();
            // The first column of each name is the one written.
            let written: Vec<&(&str, Col)> = seen
                .iter()
                .filter_map(|n| cols.iter().find(|(m, _)| m == n))
                .collect();
            let other_type = written.iter().any(|(name, c)| {
                matches!(c, Col::B(_)) || (matches!(c, Col::S(_)) && *name != "run_id")
            });
            match robosalmon::ident::data::load(&path, false) {
                Ok(ds) => {
                    tally.ok();
                    assert!(
                        !other_type,
                        "a bool or text column was accepted: {written:?}"
                    );
                    check_dataset(&ds);
                }
                Err(e) => {
                    tally.err(&e.to_string());
                    if other_type {
                        assert!(e.to_string().contains("is of type"), "{e}");
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    tally.both("random tank Parquet", 5);
}

#[test]
fn mutated_journals_resume_or_fail_in_one_line() {
    use robosalmon::eval::Journal;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("journal.jsonl");
    // A journal of three entries, written by the journal itself.
    let j = Journal::create(&path, "abc").unwrap();
    for i in 0..3 {
        j.append(&robosalmon::eval::JournalEntry {
            index: i,
            key: robosalmon::eval::DesignKey(vec![i as u64]),
            unit: vec![0.25 * i as f64],
            level: vec![],
            ok: true,
            failure: None,
            from: None,
            metrics: vec![Some(1.5), None],
            cost: Some(2.0),
            violations: vec![],
            wall_s: 0.01,
        })
        .unwrap();
    }
    drop(j);
    let good = std::fs::read(&path).unwrap();
    let mutation = prop::collection::vec((0.0..1.0f64, any::<u8>(), 0u8..3), 1..4);
    runner(2000, 15)
        .run(&mutation, |edits| {
            let mut b = good.clone();
            for (k, byte, how) in edits {
                let i = ((b.len() as f64 * k) as usize).min(b.len().saturating_sub(1));
                match how {
                    0 if !b.is_empty() => b[i] = byte,
                    1 => b.truncate(i),
                    _ => b.insert(i, byte),
                }
            }
            std::fs::write(&path, &b).unwrap();
            match Journal::open_resume(&path, "abc") {
                Ok(r) => {
                    // Whatever it kept is a prefix of the good entries, in order.
                    for (i, e) in r.entries.iter().enumerate() {
                        assert_eq!(e.index, i);
                        assert_eq!(e.key, robosalmon::eval::DesignKey(vec![i as u64]));
                    }
                    assert!(r.entries.len() == 3 || r.dropped.is_some() || b.len() < good.len());
                }
                Err(e) => one_line(&e),
            }
            Ok(())
        })
        .unwrap();
}

/// A duration near the edges that matter: zero, one step, just below, at and beyond `around`.
fn edge(around: f64) -> BoxedStrategy<f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => Just(1e-9),
        1 => Just(0.005),
        1 => Just(0.025),
        1 => Just(around - 0.03),
        1 => Just(around - 0.01),
        1 => Just(around),
        1 => Just(around + 1.0),
        1 => Just(500.0),
        40 => (0.05 * around..0.95 * around).boxed(),
    ]
    .boxed()
}

#[test]
#[ignore = "slow tier: every manoeuvre at the edges of its durations (about 11 s)"]
fn manoeuvres_at_the_edges_of_their_durations_run_or_fail_in_one_line() {
    let vehicles: Vec<(PathBuf, String)> = ["tendon", "propeller"]
        .iter()
        .map(|v| file(&format!("data/vehicles/{v}.toml")))
        .collect();
    let case = (
        0usize..2,
        (0.5..8.0f64).prop_flat_map(|d| (Just(d), edge(d))),
        (0.5..8.0f64).prop_flat_map(|d| (Just(d), edge(d))),
        (0.2..8.0f64).prop_flat_map(|d| (Just(d), edge(d))),
        edge(0.5),
        prop_oneof![Just(1e-3), 1.0..30.0f64, Just(180.0), Just(200.0)],
    );
    let tally = Tally::default();
    runner(400, 16)
        .run(&case, |(v, turn, zigzag, surge, hold, heading)| {
            let (path, text) = &vehicles[v];
            let sets = vec![
                format!("maneuvers.turn.duration_s={}", turn.0),
                format!("maneuvers.turn.approach_s={}", turn.1),
                format!("maneuvers.zigzag.duration_s={}", zigzag.0),
                format!("maneuvers.zigzag.approach_s={}", zigzag.1),
                format!("maneuvers.surge.duration_s={}", surge.0),
                format!("maneuvers.surge.window_s={}", surge.1),
                format!("maneuvers.step.hold_s={hold}"),
                format!("maneuvers.zigzag.heading_deg={heading}"),
            ];
            match VehicleConfig::from_text(path, text, &sets) {
                Ok(cfg) => {
                    for m in Maneuver::ALL {
                        match cfg.run(m) {
                            Ok(_) => tally.ok(),
                            Err(e) => tally.err(&e.to_string()),
                        }
                    }
                }
                Err(e) => tally.err(&e.to_string()),
            }
            Ok(())
        })
        .unwrap();
    tally.both("manoeuvre durations", 10);
}
