//! Output folders that cannot destroy anything, one run at a time.
//!
//! Every command that writes (`simulate`, `run`, `synth`, `compare`, `report`) claims its
//! output folder through [`Output::claim`]:
//!
//! - **What `--out` may be.** A new folder, an empty one, or one this program wrote earlier,
//!   recognised by its marker file [`MARKER`] (command, version, and the entries that output
//!   holds). Anything else (a file, a folder of someone else's files, a folder that holds an
//!   input file of the command) is refused before any work starts.
//! - **Replacing removes only what the previous output held.** Files a user put into an
//!   output folder stay; a new output that would overwrite one of them is refused.
//! - **Atomic.** Most commands write into a staging folder inside `--out` and swap its entries
//!   in at the end ([`Output::commit`]); a study writes in place (its journal must be durable
//!   while it runs) after moving the previous output aside, and puts it back if the run fails.
//!   A failure leaves the previous output as it was and no temporary folder behind.
//! - **One run per folder.** A lock file [`LOCK`] created exclusively holds the PID, host and
//!   start time; a second command into the same folder is refused at once. A lock left by a
//!   dead process on this host is taken over (and [`Output::took_over`] says so).
//! - **Checksums.** When an output is complete its marker lists every file with its size and
//!   FNV-1a checksum, written last; [`Output::claim_existing`] (`report DIR`) refuses a folder
//!   whose stored tables no longer match.
//!
//! The lock is in `lock.rs`, the marker and its checks in `marker.rs`; this file keeps the
//! claiming, staging and swapping (a fifth of it is their unit tests).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Component, Path, PathBuf};

mod lock;
mod marker;

pub use lock::utc;
use lock::{acquire, Lock};
pub use marker::{file_sum, read_marker, verify, FileSum, Marker};
use marker::{sums, verify_vehicle_files, write_marker};

/// The marker file of an output folder.
pub const MARKER: &str = "robosalmon-output.json";
/// The lock file of a folder in use.
pub const LOCK: &str = ".robosalmon.lock";
const STAGING: &str = ".robosalmon-staging-";
const PREVIOUS: &str = ".robosalmon-previous-";

/// A refused or failed output folder: the path and what is wrong, in one line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct OutError {
    /// The folder or file concerned.
    pub path: PathBuf,
    /// What is wrong, and what to do.
    pub message: String,
}

fn oerr(path: &Path, message: impl std::fmt::Display) -> OutError {
    OutError {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// Our own bookkeeping entries (never part of an output, never foreign).
fn is_ours(name: &str) -> bool {
    name == MARKER
        || name == LOCK
        || name.starts_with(LOCK)
        || name.starts_with(STAGING)
        || name.starts_with(PREVIOUS)
        || name == format!("{MARKER}.tmp~")
}

/// Top-level entry names of a folder (sorted).
fn entries(dir: &Path) -> Result<BTreeSet<String>, OutError> {
    let rd = std::fs::read_dir(dir).map_err(|e| oerr(dir, e))?;
    let mut out = BTreeSet::new();
    for e in rd {
        let e = e.map_err(|e| oerr(dir, e))?;
        out.insert(e.file_name().to_string_lossy().into_owned());
    }
    Ok(out)
}

/// Makes a folder's entries durable (best effort: not every platform can open a folder).
fn sync_dir(dir: &Path) {
    if let Ok(f) = std::fs::File::open(dir) {
        let _ = f.sync_all();
    }
}

/// The absolute, normalised form of `p` (symbolic links of its existing part resolved), for
/// comparing an output folder that may not exist yet with the inputs' folders.
fn absolute(p: &Path) -> PathBuf {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    // Lexical normalisation first (a `..` after a missing folder), then resolve the longest
    // existing prefix.
    let mut norm = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                norm.pop();
            }
            Component::CurDir => {}
            c => norm.push(c.as_os_str()),
        }
    }
    let mut existing = norm.clone();
    let mut rest = Vec::new();
    while !existing.exists() {
        match existing.file_name() {
            Some(n) => rest.push(n.to_os_string()),
            None => break,
        }
        if !existing.pop() {
            break;
        }
    }
    let mut out = std::fs::canonicalize(&existing).unwrap_or(existing);
    for n in rest.into_iter().rev() {
        out.push(n);
    }
    out
}

/// Refuses an output folder that equals or contains the folder of an input file.
///
/// # Errors
/// One line naming the input and the folder.
pub fn check_inputs(out: &Path, inputs: &[PathBuf]) -> Result<(), OutError> {
    let o = absolute(out);
    // A built-in file is in no folder: nothing written can overwrite it.
    for input in inputs.iter().filter(|i| !crate::defaults::is_embedded(i)) {
        let a = absolute(input);
        let folder = a.parent().unwrap_or(&a);
        if folder.starts_with(&o) {
            return Err(oerr(
                out,
                format!(
                    "this output folder holds the input file {}; writing here could overwrite it: pick another --out",
                    crate::error::shown_path(input)
                ),
            ));
        }
    }
    Ok(())
}

/// The files a loaded vehicle was read from: the vehicle file and its propeller table.
#[must_use]
pub fn vehicle_inputs(cfg: &crate::config::VehicleConfig) -> Vec<PathBuf> {
    let mut v = vec![cfg.path.clone()];
    if let Some(t) = cfg
        .tree()
        .get("propulsion")
        .and_then(|p| p.get("table"))
        .and_then(toml::Value::as_str)
    {
        let p = Path::new(t);
        v.push(if p.is_absolute() {
            p.to_path_buf()
        } else {
            cfg.path.parent().unwrap_or(Path::new("")).join(p)
        });
    }
    // The shared hull file it includes.
    v.extend(cfg.hull_file().map(Path::to_path_buf));
    v
}

/// What a claim may do with a finished or interrupted output already in the folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it (the default): a finished result is never replaced by accident.
    Refuse,
    /// Replace it (`--replace`): only what that output held is removed.
    Replace,
    /// Continue it (`--resume`): the folder must hold an output of the same command.
    Resume,
}

/// What an output folder already holds, as a claim without `--replace` sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Held {
    /// The command that wrote it.
    pub command: String,
    /// Whether that run finished.
    pub complete: bool,
}

/// The output `dir` holds, if any: a marker whose output still has an entry there (or an
/// interrupted run's marker with anything of its own beside it). A folder with no marker,
/// or whose output was emptied, holds nothing to lose.
///
/// # Errors
/// A damaged marker.
pub fn held(dir: &Path) -> Result<Option<Held>, OutError> {
    if !dir.is_dir() {
        return Ok(None);
    }
    let Some(m) = read_marker(dir)? else {
        return Ok(None);
    };
    let present = entries(dir)?;
    let holds = if m.complete {
        m.entries.iter().any(|e| present.contains(e))
    } else {
        present
            .iter()
            .any(|e| !is_ours(e) && !m.foreign.contains(e))
    };
    Ok(holds.then_some(Held {
        command: m.command,
        complete: m.complete,
    }))
}

/// The one-line refusal of a claim without `--replace` on a folder that holds `h`.
fn refusal(dir: &Path, h: &Held) -> OutError {
    if h.complete {
        oerr(
            dir,
            format!(
                "holds the finished output of `{}`; nothing was changed: pass --replace to replace it, or pick another --out",
                h.command
            ),
        )
    } else if h.command == "run" {
        oerr(
            dir,
            "holds an interrupted `run` output; nothing was changed: pass --resume to finish it, or --replace to start again",
        )
    } else {
        oerr(
            dir,
            format!(
                "holds an unfinished output of `{}`; nothing was changed: pass --replace to replace it, or pick another --out",
                h.command
            ),
        )
    }
}

/// How a claimed folder is written.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Mode {
    /// Into a staging folder, swapped in by `commit`.
    Staged,
    /// In place; `trash` holds the previous output, moved aside.
    InPlace { resumed: bool },
}

/// A claimed output folder.
#[derive(Debug)]
pub struct Output {
    dir: PathBuf,
    command: String,
    created: bool,
    mode: Option<Mode>,
    /// The previous output's marker text and entries.
    previous: Option<(String, BTreeSet<String>)>,
    /// Entries that are not this program's.
    foreign: BTreeSet<String>,
    staging: Option<PathBuf>,
    trash: Option<PathBuf>,
    resumable: bool,
    done: bool,
    /// The marker was rewritten by a commit that did not finish.
    marker_dirty: bool,
    took_over: Option<String>,
    lock: Option<Lock>,
}

impl Output {
    /// Claims `dir` for `command`, whose inputs are `inputs`: refuses a file, a folder that
    /// is neither empty nor this program's output, a folder holding an input, and (unless
    /// `existing` says to replace or resume it) a folder holding a finished or interrupted
    /// output; creates it if needed and locks it.
    ///
    /// # Errors
    /// One line naming the folder and what to do.
    pub fn claim(
        dir: &Path,
        command: &str,
        inputs: &[PathBuf],
        existing: Existing,
    ) -> Result<Self, OutError> {
        if dir.as_os_str().is_empty() {
            return Err(oerr(dir, "empty output folder name"));
        }
        check_inputs(dir, inputs)?;
        let mut created = false;
        match std::fs::metadata(dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(oerr(
                    dir,
                    "exists and is a file, not a folder: pick another --out",
                ))
            }
            Err(e) => {
                // Refuse a parent that is a file before creating anything.
                if let Some(bad) = dir
                    .ancestors()
                    .skip(1)
                    .find(|a| !a.as_os_str().is_empty() && a.exists() && !a.is_dir())
                {
                    return Err(oerr(
                        bad,
                        "is a file, so the output folder cannot be created under it: pick another --out",
                    ));
                }
                if e.kind() != std::io::ErrorKind::NotFound {
                    return Err(oerr(dir, e));
                }
                std::fs::create_dir_all(dir).map_err(|e| oerr(dir, e))?;
                created = true;
            }
        }
        let marker_text = crate::error::read_input(&dir.join(MARKER))
            .ok()
            .and_then(|b| String::from_utf8(b).ok());
        let marker = read_marker(dir)?;
        let present = entries(dir)?;
        let previous: BTreeSet<String> = match &marker {
            Some(m) if m.complete => m
                .entries
                .iter()
                .filter(|e| present.contains(*e))
                .cloned()
                .collect(),
            Some(m) => present
                .iter()
                .filter(|e| !is_ours(e) && !m.foreign.contains(*e))
                .cloned()
                .collect(),
            None => {
                let theirs: Vec<&String> = present.iter().filter(|e| !is_ours(e)).collect();
                if let Some(first) = theirs.first() {
                    return Err(oerr(
                        dir,
                        format!(
                            "is not empty ({} {}, e.g. `{}`) and has no {MARKER}, so robosalmon did not write it: pick another --out, or empty or remove this folder",
                            theirs.len(),
                            if theirs.len() == 1 { "entry" } else { "entries" },
                            crate::error::shown(first)
                        ),
                    ));
                }
                BTreeSet::new()
            }
        };
        let foreign = present
            .iter()
            .filter(|e| !is_ours(e) && !previous.contains(*e))
            .cloned()
            .collect();
        let (lock, took_over) = acquire(dir, command).inspect_err(|_| {
            if created {
                let _ = std::fs::remove_dir(dir);
            }
        })?;
        let out = Self {
            dir: dir.to_path_buf(),
            command: command.to_string(),
            created,
            mode: None,
            previous: marker_text.map(|t| (t, previous)),
            foreign,
            staging: None,
            trash: None,
            resumable: false,
            done: false,
            marker_dirty: false,
            took_over,
            lock: Some(lock),
        };
        // Under the lock (a second run into a busy folder is told so by `acquire`), and
        // before anything is cleaned up: a finished or interrupted result stays unless the
        // user asked to replace or resume it. `out` drops with the refusal, releasing the lock.
        if existing == Existing::Refuse {
            if let Some(h) = held(dir)? {
                return Err(refusal(dir, &h));
            }
        }
        // Temporary folders of runs that were killed (we hold the lock: nobody uses them).
        for e in &present {
            if e.starts_with(STAGING) || e.starts_with(&format!("{LOCK}.stale-")) {
                let p = dir.join(e);
                let _ = std::fs::remove_dir_all(&p).or_else(|_| std::fs::remove_file(&p));
            }
        }
        Ok(out)
    }

    /// Claims a complete output folder to update it in place (`report DIR`): it must carry
    /// a complete marker and its stored tables must match their checksums.
    ///
    /// # Errors
    /// Not an output folder, an incomplete one, or a file that changed since it was written.
    pub fn claim_existing(dir: &Path, command: &str) -> Result<Self, OutError> {
        if !dir.is_dir() {
            return Err(oerr(dir, "not a folder"));
        }
        let Some(marker) = read_marker(dir)? else {
            return Err(oerr(
                dir,
                format!("not a robosalmon output folder (it has no {MARKER})"),
            ));
        };
        if !marker.complete {
            return Err(oerr(
                dir,
                format!(
                    "the run that writes this folder has not finished (`{}`): resume it first",
                    marker.command
                ),
            ));
        }
        verify(dir, &marker)?;
        let mut out = Self::claim(dir, command, &[], Existing::Replace)?;
        // Re-read under the lock (another run may have finished meanwhile).
        let marker = read_marker(dir)?.unwrap_or(marker);
        verify(dir, &marker)?;
        // The folder stays the output of the command that wrote it (`run` can resume it).
        out.command = marker.command;
        out.mode = Some(Mode::InPlace { resumed: true });
        out.resumable = true;
        Ok(out)
    }

    /// The output folder (`--out`) this handle claimed; not the staging folder inside it.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A note for the user when a stale lock was taken over.
    #[must_use]
    pub fn took_over(&self) -> Option<&str> {
        self.took_over.as_deref()
    }

    /// The command that wrote the previous output, if any.
    ///
    /// # Errors
    /// A damaged marker.
    pub fn previous_command(&self) -> Result<Option<String>, OutError> {
        Ok(read_marker(&self.dir)?.map(|m| m.command))
    }

    /// The staging folder to write the whole output into (created on first call).
    ///
    /// # Errors
    /// The folder cannot be created.
    pub fn staging(&mut self) -> Result<PathBuf, OutError> {
        if let Some(s) = &self.staging {
            return Ok(s.clone());
        }
        let s = self.dir.join(format!("{STAGING}{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&s);
        std::fs::create_dir(&s).map_err(|e| oerr(&s, e))?;
        self.mode = Some(Mode::Staged);
        self.staging = Some(s.clone());
        Ok(s)
    }

    /// Starts writing in place (a study): a fresh run moves the previous output aside (it is
    /// put back if the run fails, and removed when it succeeds); a resumed run keeps what
    /// is there. Returns the folder.
    ///
    /// # Errors
    /// Moving the previous output, or writing the marker.
    pub fn in_place(&mut self, resume: bool) -> Result<PathBuf, OutError> {
        let entries_now = entries(&self.dir)?;
        if resume {
            self.check_resumable()?;
        } else if let Some((_, prev)) = &self.previous {
            let trash = self.dir.join(format!("{PREVIOUS}{}", std::process::id()));
            // A killed run with this PID may have left one behind.
            let _ = std::fs::remove_dir_all(&trash);
            std::fs::create_dir(&trash).map_err(|e| oerr(&trash, e))?;
            if let Err(e) = move_all(prev, &self.dir, &trash) {
                let _ = std::fs::remove_dir(&trash);
                return Err(e);
            }
            self.trash = Some(trash.clone());
            // An older previous output of a killed run: that run was replacing it.
            for e in &entries_now {
                if e.starts_with(PREVIOUS) && self.dir.join(e) != trash {
                    let _ = std::fs::remove_dir_all(self.dir.join(e));
                }
            }
        }
        self.mode = Some(Mode::InPlace { resumed: resume });
        write_marker(&self.dir, &self.in_progress())?;
        Ok(self.dir.clone())
    }

    /// Refuses a `--resume` of a folder that holds no output of this command, touching
    /// nothing (a caller checks its journal next, also before anything is written).
    ///
    /// # Errors
    /// One line naming the folder.
    pub fn check_resumable(&self) -> Result<(), OutError> {
        let m = read_marker(&self.dir)?;
        if m.as_ref().is_none_or(|m| m.command != self.command) {
            return Err(oerr(
                &self.dir,
                format!(
                    "nothing to resume: this folder holds no `{}` output (run without --resume)",
                    self.command
                ),
            ));
        }
        Ok(())
    }

    /// The marker of an output being written: everything but the foreign entries is ours.
    fn in_progress(&self) -> Marker {
        Marker {
            robosalmon_output: 1,
            command: self.command.clone(),
            version: crate::config::MODEL_VERSION.to_string(),
            complete: false,
            entries: Vec::new(),
            foreign: self.foreign.iter().cloned().collect(),
            files: BTreeMap::new(),
        }
    }

    /// From now on a failure keeps what was written in place (so `--resume` can finish it)
    /// instead of removing it, unless it replaced a previous output.
    pub fn set_resumable(&mut self) {
        self.resumable = true;
    }

    /// Swaps the staged output into place, removing only the previous output's entries, then
    /// writes the marker with every file's checksum.
    ///
    /// # Errors
    /// A staged entry would overwrite a file this program did not write, or the file system
    /// fails; the previous output is then left as it was.
    pub fn commit(mut self) -> Result<(), OutError> {
        let staging = self
            .staging
            .clone()
            .ok_or_else(|| oerr(&self.dir, "nothing was written (no staging folder)"))?;
        let new = entries(&staging)?;
        verify_vehicle_files(&staging, &new)?;
        let old: BTreeSet<String> = self
            .previous
            .as_ref()
            .map(|p| p.1.clone())
            .unwrap_or_default();
        if let Some(clash) = new.iter().find(|n| self.foreign.contains(*n)) {
            return Err(oerr(
                &self.dir.join(clash),
                "exists and was not written by robosalmon: the new output would overwrite it; move it away or pick another --out",
            ));
        }
        // While entries move, the marker claims the union, so a crash leaves nothing
        // unaccounted for.
        let mut during = self.in_progress();
        write_marker(&self.dir, &during)?;
        self.marker_dirty = true;
        let trash = self.dir.join(format!("{PREVIOUS}{}", std::process::id()));
        // A killed run with this PID may have left one behind.
        let _ = std::fs::remove_dir_all(&trash);
        std::fs::create_dir(&trash).map_err(|e| oerr(&trash, e))?;
        self.trash = Some(trash.clone());
        move_all(&old, &self.dir, &trash)?;
        if let Err(e) = move_all(&new, &staging, &self.dir) {
            let _ = move_all(&old, &trash, &self.dir);
            return Err(e);
        }
        during.complete = true;
        during.foreign.clear();
        during.entries = new.iter().cloned().collect();
        let written = sums(&self.dir, &new).and_then(|files| {
            during.files = files;
            write_marker(&self.dir, &during)
        });
        if let Err(e) = written {
            // Put everything back as it was (a full disk, say).
            let _ = move_all(&new, &self.dir, &staging);
            let _ = move_all(&old, &trash, &self.dir);
            return Err(e);
        }
        self.done = true;
        let _ = std::fs::remove_dir_all(&staging);
        self.staging = None;
        self.trash = None;
        remove_previous(&self.dir);
        Ok(())
    }

    /// Ends a run in place: lists what the folder now holds (all but the foreign entries)
    /// with checksums in a complete marker, and removes the previous output moved aside.
    ///
    /// # Errors
    /// Reading the files or writing the marker.
    pub fn finish(mut self) -> Result<(), OutError> {
        let now = entries(&self.dir)?;
        let mine: BTreeSet<String> = now
            .iter()
            .filter(|e| !is_ours(e) && !self.foreign.contains(*e))
            .cloned()
            .collect();
        verify_vehicle_files(&self.dir, &mine)?;
        let m = Marker {
            complete: true,
            entries: mine.iter().cloned().collect(),
            foreign: Vec::new(),
            files: sums(&self.dir, &mine)?,
            ..self.in_progress()
        };
        write_marker(&self.dir, &m)?;
        self.done = true;
        self.trash = None;
        remove_previous(&self.dir);
        Ok(())
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if self.done {
            return;
        }
        if let Some(s) = self.staging.take() {
            let _ = std::fs::remove_dir_all(s);
        }
        if let Some(Mode::InPlace { resumed: false }) = self.mode {
            let keep = self.resumable && self.trash.is_none();
            if !keep {
                // Remove what this run wrote, put the previous output back.
                if let Ok(now) = entries(&self.dir) {
                    for e in now {
                        if !is_ours(&e) && !self.foreign.contains(&e) {
                            let p = self.dir.join(&e);
                            let _ =
                                std::fs::remove_dir_all(&p).or_else(|_| std::fs::remove_file(&p));
                        }
                    }
                }
                if let Some(t) = self.trash.take() {
                    if let Ok(old) = entries(&t) {
                        for e in old {
                            let _ = std::fs::rename(t.join(&e), self.dir.join(&e));
                        }
                    }
                    let _ = std::fs::remove_dir(&t);
                }
                restore_marker(&self.dir, self.previous.as_ref().map(|p| p.0.as_str()));
            }
        } else {
            if let Some(t) = self.trash.take() {
                // A failed commit already moved everything back.
                let _ = std::fs::remove_dir(&t);
            }
            if self.marker_dirty {
                restore_marker(&self.dir, self.previous.as_ref().map(|p| p.0.as_str()));
            }
        }
        // Release the lock, then remove a folder this run created and left empty.
        self.lock.take();
        if self.created {
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

/// Removes the previous outputs moved aside (this run's, and those of killed runs, which
/// were replacing them).
fn remove_previous(dir: &Path) {
    if let Ok(now) = entries(dir) {
        for e in now.iter().filter(|e| e.starts_with(PREVIOUS)) {
            let _ = std::fs::remove_dir_all(dir.join(e));
        }
    }
}

/// Moves the entries `names` from `from` to `to`; on a failure moves back those already moved.
fn move_all(names: &BTreeSet<String>, from: &Path, to: &Path) -> Result<(), OutError> {
    let mut moved: Vec<&String> = Vec::new();
    for n in names {
        if let Err(e) = std::fs::rename(from.join(n), to.join(n)) {
            for m in moved.iter().rev() {
                let _ = std::fs::rename(to.join(m), from.join(m));
            }
            return Err(oerr(&from.join(n), e));
        }
        moved.push(n);
    }
    Ok(())
}

/// Puts the previous marker back (through a temporary file, so a full disk cannot leave a
/// truncated one), or removes ours when there was none.
fn restore_marker(dir: &Path, previous: Option<&str>) {
    match previous {
        Some(text) => {
            let tmp = dir.join(format!("{MARKER}.tmp~"));
            if std::fs::write(&tmp, text).is_ok() {
                let _ = std::fs::rename(&tmp, dir.join(MARKER));
            } else {
                let _ = std::fs::remove_file(&tmp);
            }
        }
        None => {
            let _ = std::fs::remove_file(dir.join(MARKER));
        }
    }
}

#[cfg(test)]
mod tests;
