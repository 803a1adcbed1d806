//! The evaluation journal: a header line, then one JSON object per completed evaluation.
//!
//! Each line is the entry's JSON, a tab and the FNV-1a checksum of that JSON, written with a
//! single `write` call on an unbuffered, append-mode file, so a process killed at any instant
//! leaves only complete lines plus at most one torn last line, which [`Journal::open_resume`]
//! drops (and truncates, and reports) before appending. A damaged line anywhere else (an
//! edited digit, flipped bytes, a line from another run) makes resume refuse, naming the line. Floats are written
//! in shortest round-trip form, so a replayed metric is the same bits as the evaluated one.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::{DesignKey, EvalFailure, Record, Status};
use crate::optim::Point;

/// The first line: identifies the study the journal belongs to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Journal format version ([`FORMAT`]); resume refuses a journal of another version.
    pub robosalmon_journal: u32,
    /// Fingerprint of the resolved study and model version.
    pub fingerprint: String,
}

/// One journal line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JournalEntry {
    /// Position of the evaluation in the study (0-based), as in [`Record::index`].
    #[serde(rename = "i")]
    pub index: usize,
    /// The design's key (bit patterns of its values), matched against the point asked on resume.
    pub key: DesignKey,
    /// Continuous genes of the point, each in [0, 1].
    #[serde(rename = "u")]
    pub unit: Vec<f64>,
    /// Level index of each categorical gene of the point.
    #[serde(rename = "l")]
    pub level: Vec<usize>,
    /// True when the evaluation succeeded; false when `failure` says why not.
    pub ok: bool,
    /// Why it failed, tagged by class (`{"class": "diverged", …}`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<EvalFailure>,
    /// Index of the earlier evaluation this one was answered from (cache hit); absent when
    /// simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<usize>,
    /// Metrics (`null` for NaN or ±∞).
    #[serde(rename = "m")]
    pub metrics: Vec<Option<f64>>,
    /// Cost told to the optimiser (for readers; recomputed on replay).
    #[serde(default)]
    pub cost: Option<f64>,
    /// Violation of each constraint (for readers; recomputed on replay).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub violations: Vec<Option<f64>>,
    /// Wall time (s).
    pub wall_s: f64,
}

impl JournalEntry {
    /// From a record.
    #[must_use]
    pub fn from_record(r: &Record) -> Self {
        let failure = match &r.status {
            Status::Ok => None,
            Status::Failed(f) => Some(f.clone()),
        };
        Self {
            index: r.index,
            key: r.key.clone(),
            unit: r.point.unit.clone(),
            level: r.point.level.clone(),
            ok: failure.is_none(),
            failure,
            from: r.cached_from,
            metrics: r
                .metrics
                .iter()
                .map(|&m| m.is_finite().then_some(m))
                .collect(),
            cost: r
                .outcome
                .penalised
                .is_finite()
                .then_some(r.outcome.penalised),
            violations: r
                .violations
                .iter()
                .map(|&v| v.is_finite().then_some(v))
                .collect(),
            wall_s: r.wall_s,
        }
    }

    /// Metrics with `null` as NaN.
    #[must_use]
    pub fn metrics(&self) -> Vec<f64> {
        self.metrics.iter().map(|m| m.unwrap_or(f64::NAN)).collect()
    }

    /// The point that was evaluated, rebuilt from the stored genes and levels.
    #[must_use]
    pub fn point(&self) -> Point {
        Point {
            unit: self.unit.clone(),
            level: self.level.clone(),
        }
    }
}

/// Journal format version: 2 adds a checksum to every line; 3 keys designs by bit patterns
/// and stores failures tagged by class.
pub const FORMAT: u32 = 3;

/// One journal line: the JSON text, a tab, and the FNV-1a 64-bit checksum of the JSON in 16
/// hex digits (JSON never holds a raw tab, so the last tab splits them).
fn line_of(json: &str) -> String {
    format!("{json}\t{:016x}\n", crate::math::fnv1a(json.as_bytes()))
}

/// The JSON of a line whose checksum matches, or why not.
fn checked(line: &str) -> Result<&str, &'static str> {
    let body = line.strip_suffix('\n').ok_or("torn (no end of line)")?;
    let (json, sum) = body.rsplit_once('\t').ok_or("no checksum")?;
    let want = u64::from_str_radix(sum, 16).map_err(|_| "no checksum")?;
    if sum.len() != 16 || crate::math::fnv1a(json.as_bytes()) != want {
        return Err("checksum mismatch (the line was changed or damaged)");
    }
    Ok(json)
}

/// What resuming found.
#[derive(Debug)]
pub struct Resumed {
    /// The journal, open for appending.
    pub journal: Journal,
    /// Its complete entries, in order.
    pub entries: Vec<JournalEntry>,
    /// A damaged last line that was dropped: (line number, why).
    pub dropped: Option<(usize, String)>,
}

/// An open journal.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

fn jerr(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

impl Journal {
    /// Starts a new journal: the header is written to a temporary file, synced, and renamed
    /// into place before any evaluation, so a journal always starts with a whole header.
    ///
    /// # Errors
    /// The file cannot be created.
    pub fn create(path: &Path, fingerprint: &str) -> Result<Self, String> {
        let header = Header {
            robosalmon_journal: FORMAT,
            fingerprint: fingerprint.to_string(),
        };
        let json = serde_json::to_string(&header).map_err(|e| e.to_string())?;
        let tmp = path.with_extension("jsonl.tmp~");
        let mut file = File::create(&tmp).map_err(|e| jerr(&tmp, e))?;
        file.write_all(line_of(&json).as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(|e| jerr(&tmp, e))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(|e| jerr(path, e))?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| jerr(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// Opens an existing journal to resume: checks every line's checksum and the header's
    /// fingerprint, reads every entry, drops a damaged last line (a torn write; reported in
    /// [`Resumed::dropped`]), and reopens for appending.
    ///
    /// # Errors
    /// A missing journal, a different fingerprint, or a damaged line before the last (named
    /// by its number).
    pub fn open_resume(path: &Path, fingerprint: &str) -> Result<Resumed, String> {
        let bytes = crate::error::read_input(path).map_err(|e| {
            format!(
                "{}: cannot resume: {e} (run with --replace instead of --resume to start again)",
                path.display()
            )
        })?;
        let mut lines: Vec<&[u8]> = bytes.split_inclusive(|&b| b == b'\n').collect();
        let total = lines.len();
        let mut dropped = None;
        // The last line may be torn or damaged by the write that was cut short: drop it.
        if let Some(last) = lines.last() {
            let text = std::str::from_utf8(last).unwrap_or("");
            if let Err(why) = checked(text) {
                dropped = Some((total, why.to_string()));
                lines.pop();
            }
        }
        let good_len: u64 = lines.iter().map(|l| l.len() as u64).sum();
        let mut entries = Vec::new();
        let mut seen = std::collections::HashSet::new();
        let mut header_ok = false;
        for (k, raw) in lines.iter().enumerate() {
            let n = k + 1;
            let text = std::str::from_utf8(raw)
                .map_err(|_| format!("{}:{n}: damaged journal line: not UTF-8; the journal cannot be resumed (run with --replace instead of --resume to start again)", path.display()))?;
            let json = checked(text).map_err(|why| {
                format!(
                    "{}:{n}: damaged journal line: {why}; the journal cannot be resumed (run with --replace instead of --resume to start again)",
                    path.display()
                )
            })?;
            if n == 1 {
                let h: Header = serde_json::from_str(json).map_err(|e| {
                    format!("{}:1: not a robosalmon journal header: {e}", path.display())
                })?;
                if h.robosalmon_journal != FORMAT {
                    return Err(format!(
                        "{}: journal format {} was written by another version of robosalmon (this one reads format {FORMAT}); run with --replace instead of --resume to start again",
                        path.display(),
                        h.robosalmon_journal
                    ));
                }
                if h.fingerprint != fingerprint {
                    return Err(format!(
                        "{}: the journal belongs to a different study or model version \
                         (fingerprint {} ≠ {fingerprint}); run with --replace instead of --resume to start again",
                        path.display(),
                        crate::error::shown(&h.fingerprint)
                    ));
                }
                header_ok = true;
            } else {
                let e: JournalEntry = serde_json::from_str(json).map_err(|err| {
                    format!("{}:{n}: damaged journal line: {err}", path.display())
                })?;
                // Entries of one batch arrive in completion order, but each index once.
                if !seen.insert(e.index) {
                    return Err(format!(
                        "{}:{n}: a second journal entry for evaluation {} (two runs wrote into one journal?); the journal cannot be resumed (run with --replace instead of --resume to start again)",
                        path.display(),
                        e.index
                    ));
                }
                entries.push(e);
            }
        }
        if !header_ok {
            // Only a torn header: no evaluation was ever recorded. Start the journal again.
            if dropped.is_none() && total == 0 {
                dropped = Some((1, "empty journal".into()));
            }
            let journal = Self::create(path, fingerprint)?;
            return Ok(Resumed {
                journal,
                entries,
                dropped,
            });
        }
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| jerr(path, e))?;
        if good_len < bytes.len() as u64 {
            file.set_len(good_len)
                .and_then(|()| file.sync_all())
                .map_err(|e| jerr(path, e))?;
        }
        Ok(Resumed {
            journal: Self {
                path: path.to_path_buf(),
                file: Mutex::new(file),
            },
            entries,
            dropped,
        })
    }

    /// Appends one entry (one `write` call).
    ///
    /// # Errors
    /// A write error.
    pub fn append(&self, e: &JournalEntry) -> Result<(), String> {
        let json = serde_json::to_string(e).map_err(|e| e.to_string())?;
        let line = line_of(&json);
        let mut f = self
            .file
            .lock()
            .map_err(|_| "journal lock poisoned".to_string())?;
        f.write_all(line.as_bytes())
            .map_err(|err| format!("{}: {err}", self.path.display()))
    }

    /// Flushes to disk.
    ///
    /// # Errors
    /// A sync error.
    pub fn sync(&self) -> Result<(), String> {
        let f = self
            .file
            .lock()
            .map_err(|_| "journal lock poisoned".to_string())?;
        f.sync_data()
            .map_err(|err| format!("{}: {err}", self.path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_carries_the_checksum_of_its_json() {
        let l = line_of("{\"a\":1}");
        assert_eq!(checked(&l), Ok("{\"a\":1}"));
        assert!(checked(&l.replace('1', "2")).is_err());
        assert!(checked(l.trim_end()).is_err());
    }
}
