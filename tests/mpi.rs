//! Studies under MPI (`cargo test --release --features mpi --test mpi`; needs Open MPI's
//! `mpirun`): every study kind run on 3 ranks (rank 0 coordinating, two evaluating, on however
//! many cores there are: `--oversubscribe`) gives the single-process run's evaluations table and
//! best design; a study whose worker rank is killed mid-run resumes, with or without MPI, to
//! the uninterrupted result, losing and repeating nothing.

#[allow(dead_code)] // not every test file uses every helper
mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::cli::{journal_lines, run_ok, study, summary, table_without_wall_time};

fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}

/// `mpirun -n <ranks> --oversubscribe robosalmon <args>`.
fn mpirun(ranks: usize, args: &[&str]) -> Command {
    let mut c = Command::new("mpirun");
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c.args(["-n", &ranks.to_string(), "--oversubscribe"]);
    if is_root() {
        c.arg("--allow-run-as-root");
    }
    // Shared memory and loopback only: no network interfaces probed.
    c.args(["--mca", "btl", "self,vader"]);
    c.arg(env!("CARGO_BIN_EXE_robosalmon"));
    c.args(args);
    c
}

fn mpirun_ok(ranks: usize, args: &[&str]) -> String {
    let o = mpirun(ranks, args)
        .output()
        .expect("mpirun runs (Debian: openmpi-bin; `.ci/run` installs it)");
    assert!(
        o.status.success(),
        "mpirun -n {ranks} {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn same_results(a: &Path, b: &Path, what: &str) {
    assert_eq!(
        table_without_wall_time(a),
        table_without_wall_time(b),
        "{what}: evaluations differ"
    );
    let best = |d: &Path| std::fs::read_to_string(d.join("best.toml")).ok();
    assert_eq!(best(a), best(b), "{what}: best design differs");
}

#[test]
fn every_study_kind_on_three_ranks_equals_the_single_process_run() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, budget) in [
        ("tendon_geometry", "48"),      // differential evolution
        ("pid_tuning", "40"),           // argmin particle swarm
        ("pareto_speed_turning", "80"), // NSGA-II
        ("hydro_sweep", "24"),          // Morris DOE
        ("motor_choice", "96"),         // enumeration with an inner Nelder-Mead
    ] {
        let one = tmp.path().join(format!("{name}-1"));
        let three = tmp.path().join(format!("{name}-3"));
        run_ok(&[
            "run",
            &study(name),
            "--budget",
            budget,
            "--out",
            &one.to_string_lossy(),
        ]);
        let out = mpirun_ok(
            3,
            &[
                "run",
                &study(name),
                "--budget",
                budget,
                "--out",
                &three.to_string_lossy(),
            ],
        );
        // Only rank 0 reports.
        assert_eq!(out.matches("wrote ").count(), 1, "{out}");
        same_results(&one, &three, name);
        let s = summary(&three);
        assert_eq!(s["evaluations"], budget.parse::<u64>().unwrap());
    }
    // Identification: the multi-start on the workers, the refinement on rank 0. The shipped
    // `fit_surge` with its six starts (what the workers share) and a shorter refinement: one
    // Levenberg–Marquardt run of at most 5 iterations and no profile, which is rank 0's work.
    let text = std::fs::read_to_string(study("fit_surge")).unwrap();
    let cheap: String = text
        .lines()
        .map(|l| match l {
            "refine = 2" => "refine = 1",
            "max_iterations = 60" => "max_iterations = 5",
            l if l.starts_with("profile = ") => "profile = []",
            l => l,
        })
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(cheap.contains("max_iterations = 5") && cheap.contains("profile = []"));
    let fit = tmp.path().join("fit_surge.toml");
    std::fs::write(&fit, cheap).unwrap();
    let fit = fit.to_string_lossy();
    let one = tmp.path().join("fit-1");
    let three = tmp.path().join("fit-3");
    run_ok(&["run", &fit, "--out", &one.to_string_lossy()]);
    mpirun_ok(3, &["run", &fit, "--out", &three.to_string_lossy()]);
    let (a, b) = (summary(&one), summary(&three));
    assert_eq!(a["parameters"], b["parameters"]);
    assert_eq!(a["start_costs"], b["start_costs"]);
    assert_eq!(a["cost"], b["cost"]);
}

/// The process ids of the ranks `mpirun` (pid `launcher`) started, by rank.
fn ranks_of(launcher: u32) -> Vec<(usize, u32)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid …: the command may hold spaces, so split after ')'.
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        if ppid != Some(launcher) {
            continue;
        }
        let env = std::fs::read(format!("/proc/{pid}/environ")).unwrap_or_default();
        for var in env.split(|&b| b == 0) {
            if let Some(r) = std::str::from_utf8(var)
                .ok()
                .and_then(|v| v.strip_prefix("OMPI_COMM_WORLD_RANK="))
            {
                if let Ok(r) = r.parse() {
                    out.push((r, pid));
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// Runs `tendon_geometry` on 3 ranks, SIGKILLs rank 1 after `after` evaluations, and returns
/// how many the journal holds.
fn killed_run(out: &Path, budget: &str, after: usize) -> usize {
    let mut child = mpirun(
        3,
        &[
            "run",
            &study("tendon_geometry"),
            "--budget",
            budget,
            "--out",
            &out.to_string_lossy(),
        ],
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .expect("mpirun runs");
    let journal = out.join("journal.jsonl");
    let t0 = Instant::now();
    while journal_lines(&journal) < after + 1 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let ranks = ranks_of(child.id());
    let (_, pid) = ranks
        .iter()
        .find(|(r, _)| *r == 1)
        .copied()
        .unwrap_or_else(|| panic!("rank 1 not found among {ranks:?}"));
    let killed = Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    // MPI ends the whole job when one rank dies.
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the job did not end after a rank died"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(
        !status.success(),
        "the job should fail when a rank is killed"
    );
    assert!(
        !out.join("summary.json").exists(),
        "the study finished before the kill"
    );
    journal_lines(&journal) - 1
}

fn check_resumed(full: &Path, resumed: &Path, done: usize, budget: u64) {
    let s = summary(resumed);
    let replayed = s["replayed_from_journal"].as_u64().unwrap();
    let simulated = s["simulated_this_run"].as_u64().unwrap();
    let hits = s["cache_hits"].as_u64().unwrap();
    // Every complete journal line is replayed (a torn last line, if any, is simulated again).
    assert!(
        replayed as usize + 1 >= done,
        "replayed {replayed} of {done}"
    );
    assert_eq!(
        replayed + simulated + hits,
        budget,
        "an evaluation was lost or repeated"
    );
    // The journal now holds each evaluation exactly once.
    let text = std::fs::read_to_string(resumed.join("journal.jsonl")).unwrap();
    let mut idx: Vec<u64> = text
        .lines()
        .skip(1)
        .map(|l| {
            // Each line is the entry's JSON, a tab and its checksum.
            let json = l.rsplit_once('\t').map_or(l, |(j, _)| j);
            serde_json::from_str::<serde_json::Value>(json).unwrap()["i"]
                .as_u64()
                .unwrap()
        })
        .collect();
    idx.sort_unstable();
    assert_eq!(idx, (0..budget).collect::<Vec<_>>(), "journal indices");
    same_results(full, resumed, "resumed");
}

#[test]
fn a_study_whose_worker_rank_is_killed_resumes_with_or_without_mpi() {
    let tmp = tempfile::tempdir().unwrap();
    let budget = "240";
    let full = tmp.path().join("full");
    run_ok(&[
        "run",
        &study("tendon_geometry"),
        "--budget",
        budget,
        "--out",
        &full.to_string_lossy(),
    ]);
    let resume = |out: &Path| {
        let s = study("tendon_geometry");
        let o = out.to_string_lossy().into_owned();
        [
            s,
            "--budget".into(),
            budget.into(),
            "--resume".into(),
            "--out".into(),
            o,
        ]
    };
    // Resume without MPI.
    let a = tmp.path().join("a");
    let done = killed_run(&a, budget, 60);
    assert!((60..240).contains(&done), "killed after {done} evaluations");
    let args = resume(&a);
    let args: Vec<&str> = std::iter::once("run")
        .chain(args.iter().map(String::as_str))
        .collect();
    run_ok(&args);
    check_resumed(&full, &a, done, 240);
    // Resume on two ranks (one worker).
    let b = tmp.path().join("b");
    let done = killed_run(&b, budget, 90);
    assert!((90..240).contains(&done), "killed after {done} evaluations");
    let args = resume(&b);
    let args: Vec<&str> = std::iter::once("run")
        .chain(args.iter().map(String::as_str))
        .collect();
    mpirun_ok(2, &args);
    check_resumed(&full, &b, done, 240);
}
