//! The shipped data files, embedded in the binary, and where a data file a user names is found.
//!
//! The shipped vehicles (`tendon`, `propeller`, `remus100_fossen`, `remus100_prestero`), their
//! hulls, the propeller tables, the motor
//! catalogue, the synthetic tank tests and the example studies are compiled into the program,
//! so a copied or installed binary works from any folder. `robosalmon init DIR` writes them
//! out for editing ([`FILES`]).
//!
//! A data file named inside another file (a vehicle's `hull` and `propulsion.table`, a study's
//! vehicles, `catalogue` and `data`) is looked for, in this order:
//!
//! 1. relative to the folder of the file that names it (an embedded file's own references are
//!    to its embedded neighbours);
//! 2. in the current folder's `data/` folder, under the name with any leading `../` and `data/`
//!    removed (`../hulls/robosalmon.toml` → `data/hulls/robosalmon.toml`,
//!    `tank_tests/surge_runs.csv` → `data/tank_tests/surge_runs.csv`);
//! 3. among the embedded defaults, under that same `data/…` name.
//!
//! A vehicle named on the command line or in a study as `tendon` or `propeller` is
//! `data/vehicles/<name>.toml`: that file in the current folder, else the embedded default.
//! Any other command-line path is taken as it is, except that a `data/…` path that does not
//! exist names the embedded file of that name.
//!
//! An embedded file's path is written `(embedded default)/data/…`: every message and every
//! provenance record that names it says so, and such a path names the embedded file wherever
//! it is read again (a resolved vehicle file refers to its table that way).

use std::path::{Component, Path, PathBuf};

/// The first component of an embedded file's path.
pub const EMBEDDED: &str = "(embedded default)";

/// The names of the shipped vehicles, each `data/vehicles/<name>.toml`.
pub const SHIPPED_VEHICLES: [&str; 4] = [
    "tendon",
    "propeller",
    "remus100_fossen",
    "remus100_prestero",
];

macro_rules! embed {
    ($($name:literal),+ $(,)?) => {
        &[$(($name, include_str!(concat!("../", $name)))),+]
    };
}

/// Every embedded file as (path in the repository, text): what `robosalmon init` writes.
pub const FILES: &[(&str, &str)] = embed![
    "data/README.md",
    "data/vehicles/tendon.toml",
    "data/vehicles/propeller.toml",
    "data/vehicles/remus100_fossen.toml",
    "data/vehicles/remus100_prestero.toml",
    "data/hulls/robosalmon.toml",
    "data/hulls/remus100_fossen.toml",
    "data/hulls/remus100_prestero.toml",
    "data/propellers/b_series_z3_pd1.0_ae0.50.csv",
    "data/propellers/b_series_z3_pd1.2_ae0.50.csv",
    "data/propellers/wageningen_b_series_coefficients.txt",
    "data/motors.csv",
    "data/tank_tests/README.md",
    "data/tank_tests/surge_runs.csv",
    "data/tank_tests/turn_run.csv",
    "data/tank_tests/truth.toml",
    "data/tank_tests/remus100_turns.csv",
    "data/tank_tests/remus100_truth.toml",
    "studies/calibrate_to_seed.toml",
    "studies/fit_remus100_yaw.toml",
    "studies/fit_surge.toml",
    "studies/hydro_sweep.toml",
    "studies/motor_choice.toml",
    "studies/next_test_remus100.toml",
    "studies/next_test_surge.toml",
    "studies/pareto_speed_turning.toml",
    "studies/pid_tuning.toml",
    "studies/remus100_rudder.toml",
    "studies/robust_tendon_geometry.toml",
    "studies/robust_vs_nominal.toml",
    "studies/seed_comparison.toml",
    "studies/seed_comparison_uncertain.toml",
    "studies/tendon_geometry.toml",
];

/// `a/./b/../c` → `a/c`, without looking at the disk (a `..` past the start is kept).
fn lexical(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if out
                    .components()
                    .next_back()
                    .is_some_and(|l| matches!(l, Component::Normal(_))) =>
            {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// `data/vehicles/../hulls/x.toml` → `data/hulls/x.toml`, for messages, where that is the
/// same file (no symbolic link in between); else the path as joined.
fn tidy(joined: PathBuf) -> PathBuf {
    let normal = lexical(&joined);
    match (normal.canonicalize(), joined.canonicalize()) {
        (Ok(a), Ok(b)) if a == b => normal,
        _ => joined,
    }
}

/// Whether `path` names an embedded file (`(embedded default)/…`).
#[must_use]
pub fn is_embedded(path: &Path) -> bool {
    path.components().next() == Some(Component::Normal(EMBEDDED.as_ref()))
}

/// The text of the embedded file that `path` names (`(embedded default)/data/…`), if any.
#[must_use]
pub fn embedded(path: &Path) -> Option<&'static str> {
    if !is_embedded(path) {
        return None;
    }
    let inner = lexical(path);
    let inner = inner.strip_prefix(EMBEDDED).ok()?;
    FILES
        .iter()
        .find(|(name, _)| Path::new(name) == inner)
        .map(|(_, text)| *text)
}

/// The path of the embedded file `name` (`data/…`), as messages show it.
#[must_use]
pub fn embedded_path(name: &str) -> PathBuf {
    Path::new(EMBEDDED).join(name)
}

/// `tendon` → `data/vehicles/tendon.toml`; `None` for any other name.
#[must_use]
pub fn shipped_vehicle(name: &str) -> Option<String> {
    SHIPPED_VEHICLES
        .contains(&name)
        .then(|| format!("data/vehicles/{name}.toml"))
}

/// The shipped vehicle name (`tendon`) of a vehicle path, if it is one of theirs: the
/// embedded file or `data/vehicles/<name>.toml` of the current folder.
#[must_use]
pub fn shipped_name(path: &Path) -> Option<&'static str> {
    let inner = lexical(path);
    let inner = inner.strip_prefix(EMBEDDED).unwrap_or(&inner);
    SHIPPED_VEHICLES
        .into_iter()
        .find(|n| shipped_vehicle(n).is_some_and(|p| inner == Path::new(&p)))
}

/// The `data/…` name a reference falls back to: leading `./`, `../` and `data/` removed.
fn data_name(name: &Path) -> PathBuf {
    let rest: PathBuf = lexical(name)
        .components()
        .skip_while(|c| matches!(c, Component::ParentDir | Component::CurDir))
        .collect();
    let rest = rest
        .strip_prefix("data")
        .map_or(rest.clone(), Path::to_path_buf);
    Path::new("data").join(rest)
}

/// Where the data file `name` is, named in a file in the folder `beside` (`None`: on the
/// command line), in the order of the module doc. When it is nowhere, the first place looked
/// (so the error names the path as the user wrote it).
#[must_use]
pub fn locate(beside: Option<&Path>, name: &str) -> PathBuf {
    let named = Path::new(name);
    if named.is_absolute() || is_embedded(named) {
        return named.to_path_buf();
    }
    let first = match beside {
        Some(dir) if is_embedded(dir) => lexical(&dir.join(named)),
        Some(dir) => tidy(dir.join(named)),
        None => named.to_path_buf(),
    };
    if embedded(&first).is_some() || (!is_embedded(&first) && present(&first)) {
        return first;
    }
    let data = data_name(named);
    let from_command_line = beside.is_none();
    if from_command_line && !named.starts_with("data") {
        return first;
    }
    if !from_command_line && present(&data) {
        return data;
    }
    let inside = embedded_path(&data.to_string_lossy());
    if embedded(&inside).is_some() {
        return inside;
    }
    first
}

/// Whether something other than a folder is at `p` (a file, a device, a pipe, a symlink even
/// if dangling): the search stops there and the reader says precisely why it cannot be read,
/// rather than the search passing it by and reporting the file missing.
#[must_use]
pub fn present(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| !m.is_dir())
}

/// Copies a data file (embedded or on disk) to `dst`.
///
/// # Errors
/// The operating-system error of reading or writing.
pub fn copy(src: &Path, dst: &Path) -> std::io::Result<()> {
    match embedded(src) {
        Some(text) => std::fs::write(dst, text),
        None => std::fs::copy(src, dst).map(|_| ()),
    }
}

/// Why `init` wrote nothing.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InitError {
    /// A file it would write is already there (or something that is not a folder is where a
    /// folder must be).
    #[error("{}: already exists; init never overwrites a file (nothing was written)", .0.display())]
    Exists(PathBuf),
    /// A file or folder could not be made; what was written before is removed again.
    #[error("{}: cannot write: {source} (nothing was kept)", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
}

/// Writes every embedded file ([`FILES`]) under `dir` (`dir/data/…`, `dir/studies/…`) for
/// editing, and returns their paths. All or nothing: every target is checked before the first
/// is written, a file is created only where none is (never overwritten, even by a race), and
/// after a failed write the files and folders made so far are removed again.
///
/// # Errors
/// [`InitError::Exists`] naming the first file in the way; [`InitError::Write`].
pub fn init(dir: &Path) -> Result<Vec<PathBuf>, InitError> {
    for (name, _) in FILES {
        let target = dir.join(name);
        if target.symlink_metadata().is_ok() {
            return Err(InitError::Exists(target));
        }
        if let Some(blocker) = target
            .ancestors()
            .skip(1)
            .find(|a| a.symlink_metadata().is_ok_and(|m| !m.is_dir()))
        {
            return Err(InitError::Exists(blocker.to_path_buf()));
        }
    }
    let mut made_dirs: Vec<PathBuf> = Vec::new();
    let mut written: Vec<PathBuf> = Vec::new();
    let result = FILES.iter().try_for_each(|(name, text)| {
        let target = dir.join(name);
        let fail = |path: &Path| {
            let path = path.to_path_buf();
            move |source| InitError::Write { path, source }
        };
        if let Some(parent) = target.parent() {
            let missing: Vec<PathBuf> = parent
                .ancestors()
                .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
                .map(Path::to_path_buf)
                .collect();
            std::fs::create_dir_all(parent).map_err(fail(parent))?;
            made_dirs.extend(missing.into_iter().rev());
        }
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|e| {
                if e.kind() == std::io::ErrorKind::AlreadyExists {
                    InitError::Exists(target.clone())
                } else {
                    fail(&target)(e)
                }
            })?;
        written.push(target.clone());
        std::io::Write::write_all(&mut f, text.as_bytes()).map_err(fail(&target))
    });
    match result {
        Ok(()) => Ok(written),
        Err(e) => {
            for p in written.iter().rev() {
                let _ = std::fs::remove_file(p);
            }
            for d in made_dirs.iter().rev() {
                let _ = std::fs::remove_dir(d);
            }
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_data_file_and_study_is_embedded_as_it_is() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for (name, text) in FILES {
            let on_disk = std::fs::read_to_string(root.join(name)).unwrap();
            assert_eq!(&on_disk, text, "{name}");
        }
        for dir in ["data/vehicles", "data/hulls", "data/propellers", "studies"] {
            for e in std::fs::read_dir(root.join(dir)).unwrap() {
                let name = format!("{dir}/{}", e.unwrap().file_name().to_string_lossy());
                assert!(FILES.iter().any(|(n, _)| *n == name), "{name} not embedded");
            }
        }
    }

    #[test]
    fn init_writes_every_file_once_and_refuses_to_overwrite_any() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("project");
        let written = init(&dir).unwrap();
        assert_eq!(written.len(), FILES.len());
        assert!(matches!(init(&dir), Err(InitError::Exists(_))));
        let other = d.path().join("other");
        let tendon = other.join("data/vehicles/tendon.toml");
        std::fs::create_dir_all(tendon.parent().unwrap()).unwrap();
        std::fs::write(&tendon, "edited").unwrap();
        let e = init(&other).unwrap_err().to_string();
        assert!(e.contains("tendon.toml: already exists"), "{e}");
        assert!(!other.join("data/README.md").exists(), "nothing written");
        assert!(!other.join("studies").exists(), "no folder made");
        assert_eq!(std::fs::read_to_string(&tendon).unwrap(), "edited");
    }

    #[test]
    fn references_resolve_beside_then_in_data_then_embedded() {
        let e = embedded_path("data/vehicles");
        assert_eq!(
            locate(Some(&e), "../hulls/robosalmon.toml"),
            embedded_path("data/hulls/robosalmon.toml")
        );
        let nowhere = tempfile::tempdir().unwrap();
        // The tests run in the crate's folder, whose data/ holds the defaults.
        assert_eq!(
            locate(Some(nowhere.path()), "../hulls/robosalmon.toml"),
            Path::new("data/hulls/robosalmon.toml")
        );
        std::fs::write(nowhere.path().join("motors.csv"), "x").unwrap();
        assert_eq!(
            locate(Some(nowhere.path()), "motors.csv"),
            nowhere.path().join("motors.csv")
        );
        assert_eq!(
            locate(Some(nowhere.path()), "no_such.csv"),
            nowhere.path().join("no_such.csv")
        );
        assert_eq!(locate(None, "x/no_such.toml"), Path::new("x/no_such.toml"));
        assert_eq!(
            shipped_name(&embedded_path("data/vehicles/propeller.toml")),
            Some("propeller")
        );
        assert!(embedded(&embedded_path("data/vehicles/../motors.csv")).is_some());
        assert!(embedded(Path::new("data/motors.csv")).is_none());
    }
}
