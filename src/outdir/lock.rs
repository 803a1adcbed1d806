//! The lock of an output folder: one run at a time. The lock file [`super::LOCK`] is created
//! exclusively and holds the PID, host, start time and process start tick of its run; a lock
//! left by a process that is no longer running on this host (dead, or a zombie) is taken
//! over, one from another host never is.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{oerr, OutError, LOCK};

/// This machine's name (for the lock).
fn host() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// State and start time (clock ticks since boot) of process `pid` (Linux): the start time
/// tells a live process from a new one that reuses a dead one's PID.
fn process_stat(pid: u32) -> Option<(char, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields 3 and 22; the command name (field 2) may hold spaces, so count after its `)`.
    let mut after = stat[stat.rfind(')')? + 1..].split_whitespace();
    let state = after.next()?.chars().next()?;
    Some((state, after.nth(18)?.parse().ok()?))
}

fn process_start(pid: u32) -> Option<u64> {
    process_stat(pid).map(|s| s.1)
}

/// Whether `pid` (with start time `start`, if known) is a live process (a zombie, killed but
/// not yet reaped, is not); `None` when this platform cannot tell.
fn alive(pid: u32, start: Option<u64>) -> Option<bool> {
    if !Path::new("/proc/self/stat").exists() {
        return None;
    }
    match process_stat(pid) {
        None => Some(false),
        Some(('Z' | 'X' | 'x', _)) => Some(false),
        Some((_, s)) => Some(start.is_none_or(|x| x == s)),
    }
}

/// Seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ`.
#[must_use]
pub fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Howard Hinnant's civil-from-days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// What a lock file holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct LockInfo {
    pid: u32,
    host: String,
    started: String,
    #[serde(default)]
    process_start: Option<u64>,
    command: String,
}

/// A held lock; released (the file removed) on drop.
#[derive(Debug)]
pub(super) struct Lock {
    path: PathBuf,
    info: LockInfo,
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Remove it only while it is still ours.
        let ours = std::fs::read_to_string(&self.path)
            .ok()
            .and_then(|t| serde_json::from_str::<LockInfo>(&t).ok())
            .is_some_and(|i| i == self.info);
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

pub(super) fn acquire(dir: &Path, command: &str) -> Result<(Lock, Option<String>), OutError> {
    let path = dir.join(LOCK);
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let info = LockInfo {
        pid: std::process::id(),
        host: host(),
        started: utc(now),
        process_start: process_start(std::process::id()),
        command: command.to_string(),
    };
    let text = serde_json::to_string(&info).map_err(|e| oerr(&path, e))? + "\n";
    let mut took_over = None;
    for _ in 0..3 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut f) => {
                f.write_all(text.as_bytes())
                    .and_then(|()| f.sync_all())
                    .map_err(|e| oerr(&path, e))?;
                return Ok((Lock { path, info }, took_over));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(oerr(&path, e)),
        }
        let old_text = std::fs::read_to_string(&path).unwrap_or_default();
        let old: Option<LockInfo> = serde_json::from_str(&old_text).ok();
        let stale = match &old {
            Some(o) if o.host == info.host => alive(o.pid, o.process_start) == Some(false),
            Some(o) => {
                return Err(oerr(
                    dir,
                    format!(
                        "in use by process {} on host {} since {} (lock file {LOCK}); if no such run is going on, remove the lock file",
                        o.pid, o.host, o.started
                    ),
                ))
            }
            // Empty or unreadable: a process killed between creating and writing it.
            None => true,
        };
        if !stale {
            let o = old.as_ref();
            return Err(oerr(
                dir,
                format!(
                    "in use by another robosalmon run (process {}, `{}`, since {}): wait for it to finish or pick another --out",
                    o.map_or(0, |o| o.pid),
                    o.map_or("?", |o| o.command.as_str()),
                    o.map_or("?", |o| o.started.as_str())
                ),
            ));
        }
        // Take the stale lock over: move it aside (only one process can), check it is the one
        // we judged stale, and try again to create ours.
        let aside = dir.join(format!("{LOCK}.stale-{}", info.pid));
        if std::fs::rename(&path, &aside).is_ok() {
            let moved = std::fs::read_to_string(&aside).unwrap_or_default();
            if moved == old_text {
                let _ = std::fs::remove_file(&aside);
                took_over = Some(old.map_or_else(
                    || "took over an empty lock file left by a killed run".to_string(),
                    |o| {
                        format!(
                            "took over the lock of process {} (`{}`, started {}), which is no longer running",
                            o.pid, o.command, o.started
                        )
                    },
                ));
            } else {
                // Someone else's fresh lock: put it back.
                let _ = std::fs::rename(&aside, &path);
            }
        }
    }
    Err(oerr(
        dir,
        "in use by another robosalmon run (its lock file keeps changing): pick another --out",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dead_or_unreaped_process_is_not_alive() {
        assert_eq!(alive(std::process::id(), None), Some(true));
        let start = process_start(std::process::id());
        assert_eq!(alive(std::process::id(), start.map(|s| s + 1)), Some(false));
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        // Exited but not yet waited for: a zombie.
        let t0 = std::time::Instant::now();
        while process_stat(pid).is_some_and(|s| s.0 != 'Z')
            && t0.elapsed() < std::time::Duration::from_secs(10)
        {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(alive(pid, None), Some(false));
        child.wait().unwrap();
        assert_eq!(alive(pid, None), Some(false));
    }
}
