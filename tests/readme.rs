//! The README and the documents it sends a user to work as written. Every fenced block of
//! README.md, docs/guide.md, docs/results.md and docs/limitations.md is checked, in that
//! order, by its info string:
//!
//! - `sh`: each command runs, in order, in a fresh folder set up by `robosalmon init` (the
//!   built-in data files and example studies), and must succeed. `cargo run --release -- ARGS`
//!   runs this build's binary with ARGS; a `run` without `--budget` gets `--budget 6`, so
//!   the long studies stay quick (their full runs are the README's measured results); such a
//!   cut run may end in "no feasible design" (exit code 3), which counts as finished.
//!   `cargo test --release` (and its slow tier, `-- --ignored`) is this very test run and is
//!   not repeated.
//! - `sh mpi`: needs the `mpi` feature and `mpirun`; `tests/mpi.rs` runs those commands'
//!   equivalents in CI, so here they are only required to name the binary and a shipped study.
//! - `toml`: a whole file. A vehicle file (`kind = "tendon"` / `"propeller"`) must load
//!   (`robosalmon keys`); a study, comparison or identification file must run (budget 6).
//! - `toml partial`: an excerpt; it must be valid TOML.
//! - `text`: output or a listing; not run.
//!
//! A block with any other info string fails the test, so a new block cannot go unchecked.

use std::path::Path;
use std::process::Command;

/// One fenced block: its file, its first line's number, its info string and its text.
struct Block {
    file: &'static str,
    line: usize,
    info: String,
    body: String,
}

fn blocks(file: &'static str, readme: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, l) in readme.lines().enumerate() {
        if let Some(rest) = l.strip_prefix("```") {
            match open.take() {
                Some(b) => out.push(b),
                None => {
                    open = Some(Block {
                        file,
                        line: i + 1,
                        info: rest.trim().to_string(),
                        body: String::new(),
                    });
                }
            }
        } else if let Some(b) = open.as_mut() {
            b.body.push_str(l);
            b.body.push('\n');
        }
    }
    assert!(open.is_none(), "{file}: a fenced block is not closed");
    out
}

/// The commands of a shell block: continuation lines joined, comments and blank lines
/// dropped, each split into words (double and single quotes group).
fn commands(body: &str) -> Vec<Vec<String>> {
    let joined = body.replace("\\\n", " ");
    let mut out = Vec::new();
    for line in joined.lines() {
        let mut words = Vec::new();
        let mut word = String::new();
        let mut quote: Option<char> = None;
        let mut has_word = false;
        for c in line.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), c) => word.push(c),
                (None, '"' | '\'') => {
                    quote = Some(c);
                    has_word = true;
                }
                (None, '#') if !has_word => break,
                (None, c) if c.is_whitespace() => {
                    if has_word {
                        words.push(std::mem::take(&mut word));
                        has_word = false;
                    }
                }
                (None, c) => {
                    word.push(c);
                    has_word = true;
                }
            }
        }
        if has_word {
            words.push(word);
        }
        if !words.is_empty() {
            out.push(words);
        }
    }
    out
}

fn robosalmon(cwd: &Path, args: &[String], what: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_robosalmon"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs");
    let err = String::from_utf8_lossy(&o.stderr);
    // A study cut to a few evaluations may find no design that meets its constraints: that is
    // a finished run (it writes its outputs and says so, exit code 3), not a broken command.
    // The calibration to the Seed does so on the model as it is (docs/results.md).
    let cut_short = args.first().is_some_and(|a| a == "run")
        && args.iter().any(|a| a == "--budget")
        && o.status.code() == Some(3)
        && err.contains("no feasible design");
    assert!(
        o.status.success() || cut_short,
        "{what}: `robosalmon {}` failed:\n{err}",
        args.join(" ")
    );
}

/// `args` with `--budget 6` appended to a `run` that has none.
fn quick(mut args: Vec<String>) -> Vec<String> {
    if args.first().is_some_and(|a| a == "run") && !args.iter().any(|a| a == "--budget") {
        args.extend(["--budget".to_string(), "6".to_string()]);
    }
    args
}

fn run_shell(cwd: &Path, b: &Block) {
    for cmd in commands(&b.body) {
        let what = format!("{}:{}", b.file, b.line);
        let words: Vec<&str> = cmd.iter().map(String::as_str).collect();
        match words.as_slice() {
            ["cargo", "run", "--release", "--", ..] => {
                robosalmon(cwd, &quick(cmd[4..].to_vec()), &what);
            }
            ["cargo", "test", "--release"] => {}
            // The slow tier: this test is part of it.
            ["cargo", "test", "--release", "--", "--ignored"] => {}
            _ => panic!("{what}: no rule to check `{}`", cmd.join(" ")),
        }
    }
}

fn check_mpi(b: &Block) {
    for cmd in commands(&b.body) {
        let line = cmd.join(" ");
        let ok = line.starts_with("cargo build --release --features mpi")
            || ((line.starts_with("mpirun") || line.starts_with("srun"))
                && line.contains("target/release/robosalmon run studies/")
                && cmd
                    .last()
                    .is_some_and(|s| Path::new(env!("CARGO_MANIFEST_DIR")).join(s).is_file()));
        assert!(ok, "{}:{}: unexpected MPI command `{line}`", b.file, b.line);
    }
}

fn check_toml(cwd: &Path, b: &Block, n: usize) {
    let what = format!("{}:{}", b.file, b.line);
    let table: toml::Table = b
        .body
        .parse()
        .unwrap_or_else(|e| panic!("{what}: not valid TOML: {e}"));
    if b.info == "toml partial" {
        return;
    }
    let kind = table
        .get("kind")
        .and_then(|k| k.as_str())
        .unwrap_or("optimise");
    if matches!(kind, "tendon" | "propeller") {
        let file = cwd.join(format!("data/vehicles/readme_{n}.toml"));
        std::fs::write(&file, &b.body).unwrap();
        robosalmon(cwd, &["keys".into(), file.to_string_lossy().into()], &what);
    } else {
        let file = cwd.join(format!("studies/readme_{n}.toml"));
        std::fs::write(&file, &b.body).unwrap();
        let out = cwd.join(format!("reports/readme_{n}"));
        let args = vec![
            "run".to_string(),
            file.to_string_lossy().into(),
            "--out".into(),
            out.to_string_lossy().into(),
        ];
        robosalmon(cwd, &quick(args), &what);
    }
}

/// The README and the documents it sends a user to, in the order their commands run (the
/// guide's fit before its next-test study).
const DOCUMENTS: [&str; 4] = [
    "README.md",
    "docs/guide.md",
    "docs/results.md",
    "docs/limitations.md",
];

#[test]
#[ignore = "slow tier: every command and snippet of the README, studies at budget 6 (about 75 s)"]
fn every_command_and_snippet_of_the_readme_works() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path().join("work");
    robosalmon(
        tmp.path(),
        &["init".into(), cwd.to_string_lossy().into()],
        "init",
    );
    let all: Vec<Block> = DOCUMENTS
        .iter()
        .flat_map(|f| {
            let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(f))
                .unwrap_or_else(|e| panic!("{f}: {e}"));
            blocks(f, &text)
        })
        .collect();
    let (mut shell, mut snippets) = (0, 0);
    for (n, b) in all.iter().enumerate() {
        match b.info.as_str() {
            "sh" => {
                run_shell(&cwd, b);
                shell += 1;
            }
            "sh mpi" => check_mpi(b),
            "toml" | "toml partial" => {
                check_toml(&cwd, b, n);
                snippets += 1;
            }
            "text" => {}
            other => panic!(
                "{}:{}: fenced block with info string `{other}`; use sh, sh mpi, toml, toml partial or text",
                b.file, b.line
            ),
        }
    }
    assert!(
        shell >= 4 && snippets >= 3,
        "{shell} shell blocks, {snippets} TOML"
    );
}

#[test]
fn shell_words_are_split_as_a_shell_would() {
    let c =
        commands("cargo run -- compare a b \\\n  --labels \"x,y z\" # note\n\n# only a comment\n");
    assert_eq!(c.len(), 1);
    assert_eq!(
        c[0],
        ["cargo", "run", "--", "compare", "a", "b", "--labels", "x,y z"]
    );
}

/// The project speaks for itself: no file cites a document outside the repository (the model
/// reference is `docs/model.md`).
#[test]
fn no_file_cites_a_document_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // Spelt in pieces so that this file does not match itself.
    let outside = [["physics", ".md"].concat(), ["../", "shared/"].concat()];
    let mut stack: Vec<std::path::PathBuf> = [
        "README.md",
        "src",
        "tests",
        "docs",
        "studies",
        "data",
        "benches",
        "fuzz",
        ".ci",
    ]
    .iter()
    .map(|p| root.join(p))
    .collect();
    let mut read = 0;
    while let Some(p) = stack.pop() {
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "target") {
                continue;
            }
            stack.extend(std::fs::read_dir(&p).unwrap().map(|e| e.unwrap().path()));
        } else if let Ok(text) = std::fs::read_to_string(&p) {
            read += 1;
            for o in &outside {
                assert!(!text.contains(o.as_str()), "{} cites {o}", p.display());
            }
        }
    }
    assert!(read > 100, "{read} files read");
}
