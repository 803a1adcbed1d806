//! The marker of an output folder ([`super::MARKER`]): what command wrote it, with which
//! version, and every file it holds with its size and FNV-1a checksum, written last; and the
//! checks a later command makes against it (stored tables unchanged, vehicle files loading).

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{oerr, sync_dir, OutError, MARKER};

/// Files a report rebuild writes again: not checked against the manifest.
fn regenerated(rel: &str) -> bool {
    let name = rel.rsplit('/').next().unwrap_or(rel);
    name == "report.html"
        || name == "report.md"
        || Path::new(name)
            .extension()
            .is_some_and(|x| x == "png" || x == "svg")
}

/// Size and checksum of one stored file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileSum {
    /// Size (bytes).
    pub bytes: u64,
    /// FNV-1a 64-bit checksum of the content, as 16 hex digits.
    pub fnv1a64: String,
}

/// The marker file's content.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Marker {
    /// Format version (1).
    pub robosalmon_output: u32,
    /// The command that wrote the folder (`simulate`, `run`, `synth`, `compare`, `report`).
    pub command: String,
    /// Model version that wrote the folder ([`crate::config::MODEL_VERSION`]).
    pub version: String,
    /// False while a run writes in place (a study); true once every file is listed.
    pub complete: bool,
    /// Top-level entries this output holds (complete outputs).
    #[serde(default)]
    pub entries: Vec<String>,
    /// Top-level entries that were there before and are not this program's (a run in place).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub foreign: Vec<String>,
    /// Every file of the output (relative path, `/`-separated) with its checksum; written last.
    #[serde(default)]
    pub files: BTreeMap<String, FileSum>,
}

/// FNV-1a 64-bit over a file, streamed.
///
/// # Errors
/// The file cannot be read.
pub fn file_sum(path: &Path) -> Result<FileSum, OutError> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| oerr(path, e))?;
    let mut h = crate::math::FNV1A_OFFSET;
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = f.read(&mut buf).map_err(|e| oerr(path, e))?;
        if n == 0 {
            break;
        }
        bytes += n as u64;
        h = crate::math::fnv1a_update(h, &buf[..n]);
    }
    Ok(FileSum {
        bytes,
        fnv1a64: format!("{h:016x}"),
    })
}

/// Reads the marker of `dir`, if it has one.
///
/// # Errors
/// A marker that cannot be read or parsed.
pub fn read_marker(dir: &Path) -> Result<Option<Marker>, OutError> {
    let p = dir.join(MARKER);
    match crate::error::read_input(&p) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| oerr(&p, format!("damaged marker file: {e}"))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(oerr(&p, e)),
    }
}

pub(super) fn write_marker(dir: &Path, m: &Marker) -> Result<(), OutError> {
    let p = dir.join(MARKER);
    let tmp = dir.join(format!("{MARKER}.tmp~"));
    let text = serde_json::to_string_pretty(m).map_err(|e| oerr(&p, e))? + "\n";
    let mut f = std::fs::File::create(&tmp).map_err(|e| oerr(&tmp, e))?;
    f.write_all(text.as_bytes())
        .and_then(|()| f.sync_all())
        .map_err(|e| oerr(&tmp, e))?;
    drop(f);
    std::fs::rename(&tmp, &p).map_err(|e| oerr(&p, e))?;
    sync_dir(dir);
    Ok(())
}

/// Checksums of every file under the top-level `entries` of `dir`.
pub(super) fn sums(
    dir: &Path,
    entries: &BTreeSet<String>,
) -> Result<BTreeMap<String, FileSum>, OutError> {
    let mut out = BTreeMap::new();
    let mut stack: Vec<(PathBuf, String)> =
        entries.iter().map(|e| (dir.join(e), e.clone())).collect();
    while let Some((p, rel)) = stack.pop() {
        let m = std::fs::symlink_metadata(&p).map_err(|e| oerr(&p, e))?;
        if m.is_dir() {
            for e in std::fs::read_dir(&p).map_err(|e| oerr(&p, e))? {
                let e = e.map_err(|e| oerr(&p, e))?;
                let name = e.file_name().to_string_lossy().into_owned();
                stack.push((e.path(), format!("{rel}/{name}")));
            }
        } else if m.is_file() {
            out.insert(rel, file_sum(&p)?);
        }
    }
    Ok(out)
}

/// Checks every stored file listed in the marker (all but the report and figures, which a
/// rebuild writes again) against its checksum.
///
/// # Errors
/// The first missing or changed file.
pub fn verify(dir: &Path, marker: &Marker) -> Result<(), OutError> {
    for (rel, want) in &marker.files {
        if regenerated(rel) {
            continue;
        }
        let p = dir.join(rel);
        if !p.is_file() {
            return Err(oerr(
                &p,
                format!(
                    "missing: it is listed in {MARKER}; re-run the command that wrote this folder"
                ),
            ));
        }
        let got = file_sum(&p)?;
        if got != *want {
            return Err(oerr(
                &p,
                format!(
                    "changed since robosalmon wrote it ({} bytes, checksum {}; {MARKER} records {} bytes, checksum {}): the report would not show what was computed; re-run the command that wrote this folder",
                    got.bytes, got.fnv1a64, want.bytes, want.fnv1a64
                ),
            ));
        }
    }
    Ok(())
}

/// Every vehicle file (a `.toml` whose `kind` is `tendon` or `propeller`) under the `entries`
/// of `dir` must load again: an output is never a file the next command refuses.
pub(super) fn verify_vehicle_files(dir: &Path, entries: &BTreeSet<String>) -> Result<(), OutError> {
    let mut stack: Vec<PathBuf> = entries.iter().map(|e| dir.join(e)).collect();
    while let Some(p) = stack.pop() {
        if p.is_dir() {
            for e in std::fs::read_dir(&p).map_err(|e| oerr(&p, e))?.flatten() {
                stack.push(e.path());
            }
            continue;
        }
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue;
        };
        let is_vehicle = toml::from_str::<toml::Table>(&text).ok().is_some_and(|t| {
            matches!(
                t.get("kind").and_then(toml::Value::as_str),
                Some("tendon" | "propeller")
            )
        });
        if is_vehicle {
            crate::config::VehicleConfig::from_text(&p, &text, &[]).map_err(|err| {
                oerr(
                    &p,
                    format!("the vehicle file this run wrote does not load again: {err}"),
                )
            })?;
        }
    }
    Ok(())
}
