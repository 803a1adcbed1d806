//! Running the `robosalmon` binary from the crate's folder.

use std::path::Path;
use std::process::{Command, Output};

/// The binary, run in the crate's folder.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_robosalmon"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs the binary with `args` and returns its output.
pub fn robosalmon(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

/// Runs the binary, asserts success and returns its standard output.
pub fn run_ok(args: &[&str]) -> String {
    let o = robosalmon(args);
    assert!(
        o.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// The path of a shipped study file `studies/<name>.toml`.
pub fn study(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(format!("{name}.toml"))
        .to_string_lossy()
        .into_owned()
}

/// The evaluations table without the wall-time column (the one thing that may differ).
pub fn table_without_wall_time(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("evaluations.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_time_s").unwrap();
    text.lines()
        .map(|l| {
            // Reasons may hold commas, but they sit before wall_time_s in quoted cells only in
            // failed rows; compare whole lines minus the wall-time cell by position from the
            // end when quoted, else by split.
            let cells: Vec<&str> = l.split(',').collect();
            if cells.len() == header.len() {
                cells
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != wall)
                    .map(|(_, c)| *c)
                    .collect::<Vec<_>>()
                    .join(",")
            } else {
                l.to_string()
            }
        })
        .collect()
}

/// The folder's `summary.json`.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Lines of a journal file (0 when it does not exist).
pub fn journal_lines(p: &Path) -> usize {
    std::fs::read_to_string(p)
        .map(|t| t.lines().count())
        .unwrap_or(0)
}
