//! The binary's commands, one module each, and what they share: claiming an output folder,
//! the out-of-range warnings, the exit-code verdicts and the one-line error. The clap
//! definitions and the dispatch are in `main.rs`; everything else lives in the library.

pub mod args;
pub mod checks;
pub mod compare;
pub mod identify;
pub mod info;
pub mod next_test;
pub mod run;
pub mod simulate;
pub mod synth;

use std::path::PathBuf;

use robosalmon::outdir::{held, Existing, Output};

#[cfg(feature = "mpi")]
pub use robosalmon::eval::mpi::Cluster;

/// Without the `mpi` feature there is never a cluster (the type has no values).
#[cfg(not(feature = "mpi"))]
pub enum Cluster {}

/// Rank 0 of an MPI job (always true without MPI, where there is no job).
pub fn is_coordinator(c: &Cluster) -> bool {
    #[cfg(feature = "mpi")]
    {
        c.is_coordinator()
    }
    #[cfg(not(feature = "mpi"))]
    {
        match *c {}
    }
}

/// A run that finished but whose result is not a success: the exit code says which
/// (docs/guide.md, "Exit codes").
#[derive(Debug)]
pub struct Verdict {
    /// The process's exit code.
    pub code: u8,
    /// What the user is told (one line).
    pub message: String,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Verdict {}

/// Exit code: the study finished, but no design satisfies its constraints.
pub const EXIT_INFEASIBLE: u8 = 3;
/// Exit code: the study finished, but every evaluation failed.
pub const EXIT_ALL_FAILED: u8 = 4;

/// How a writing command treats an output already in its folder: `--resume`, `--replace` or
/// (neither) refuse it.
pub fn existing(resume: bool, replace: bool) -> anyhow::Result<Existing> {
    match (resume, replace) {
        (true, true) => anyhow::bail!(
            "--resume and --replace contradict each other: --resume continues the output in the folder, --replace starts again"
        ),
        (true, false) => Ok(Existing::Resume),
        (false, true) => Ok(Existing::Replace),
        (false, false) => Ok(Existing::Refuse),
    }
}

/// Claims the output folder (see `robosalmon::outdir`): `given` (`--out`), else `default`.
/// Without `--replace` or `--resume`, a default folder that holds an output is left alone and
/// the run goes beside it (`<default>-2`, `-3`, …, with a note saying so); a given one is
/// refused in one line. Tells the user when a stale lock was taken over.
pub fn claim(
    given: Option<PathBuf>,
    default: PathBuf,
    command: &str,
    inputs: &[PathBuf],
    existing: Existing,
) -> anyhow::Result<Output> {
    let dir = match given {
        Some(d) => d,
        None if existing == Existing::Refuse => beside(default)?,
        None => default,
    };
    let out = Output::claim(&dir, command, inputs, existing)?;
    if let Some(note) = out.took_over() {
        eprintln!(
            "{}",
            robosalmon::error::one_line(&format!("note: {}: {note}", dir.display()))
        );
    }
    Ok(out)
}

/// `base`, or when it holds an output, the first `base-N` that does not exist yet.
fn beside(base: PathBuf) -> anyhow::Result<PathBuf> {
    let Some(h) = held(&base)? else {
        return Ok(base);
    };
    let name = base
        .as_os_str()
        .to_string_lossy()
        .trim_end_matches('/')
        .to_string();
    let free = (2..10_000)
        .map(|n| PathBuf::from(format!("{name}-{n}")))
        .find(|p| std::fs::symlink_metadata(p).is_err())
        .ok_or_else(|| {
            anyhow::anyhow!("{name}: no free name beside it (tried -2 … -9999): pick --out")
        })?;
    let what = if h.complete {
        format!("the finished output of `{}`", h.command)
    } else {
        format!(
            "an unfinished output of `{}` (--resume continues it)",
            h.command
        )
    };
    eprintln!(
        "{}",
        robosalmon::error::one_line(&format!(
            "note: {} holds {what}; this run writes {} instead (--replace replaces it, --out picks a folder)",
            base.display(),
            free.display()
        ))
    );
    Ok(free)
}

/// Values outside their stated ranges: one warning line each on stderr, or under `--strict`
/// an error naming the first.
pub fn out_of_range(strict: bool, warnings: &[String]) -> anyhow::Result<()> {
    match warnings.first() {
        Some(first) if strict => anyhow::bail!(
            "--strict: {first}{}",
            if warnings.len() > 1 {
                format!(" (and {} more)", warnings.len() - 1)
            } else {
                String::new()
            }
        ),
        _ => {
            for w in warnings {
                eprintln!("warning: {w}");
            }
            Ok(())
        }
    }
}

/// The error as one line: each cause appended once (a cause already quoted by its parent is
/// not repeated), invisible characters escaped, at most ~300 characters.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut s = e.to_string();
    for c in e.chain().skip(1) {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
    }
    robosalmon::error::one_line(&format!("error: {s}"))
}

/// Tells the user why the command line was refused and returns the exit code: help and
/// version are printed in full (exit 0); anything else is clap's message as one line (its
/// valid values, its suggestion and the missing arguments' names kept; the usage block and
/// the pointer to `--help` replaced by "(see --help)"), exit 2.
pub fn refused(e: &clap::Error) -> u8 {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.use_stderr() { 2 } else { 0 };
    }
    let message = clap_message(&e.render().to_string());
    eprintln!(
        "{}",
        robosalmon::error::one_line(&format!("{message} (see --help)"))
    );
    2
}

/// Clap's rendered error as one line: every line before the usage block, trimmed; a line
/// that continues the one before (after a colon, or a bracketed list) joined with a space,
/// the others (a tip) with "; ". Starts with "error: ".
fn clap_message(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if !out.is_empty() {
            out.push_str(if out.ends_with(':') || line.starts_with('[') {
                " "
            } else {
                "; "
            });
        }
        out.push_str(line);
    }
    if out.is_empty() {
        out.push_str("error");
    }
    if out.starts_with("error:") {
        out
    } else {
        format!("error: {out}")
    }
}
