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
