//! The workbench's log file: full details of what one-line messages summarise.
//!
//! Lines go to `$SYNERGY_LOG` when set, else `$XDG_STATE_HOME/synergy/synergy.log`, else
//! `~/.local/state/synergy/synergy.log`. Logging never fails a command: a log that cannot be
//! written is skipped.

use std::io::Write as _;
use std::path::PathBuf;

/// Where the log is written.
pub fn path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SYNERGY_LOG") {
        return Some(PathBuf::from(p));
    }
    let state = std::env::var_os("XDG_STATE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")))?;
    Some(state.join("synergy").join("synergy.log"))
}

/// Whether this process has written to the log: a message may point at the log only then.
static WRITTEN: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The log's path when this process wrote an entry to it, for "full details in …".
pub fn written() -> Option<PathBuf> {
    WRITTEN
        .load(std::sync::atomic::Ordering::Relaxed)
        .then(path)
        .flatten()
}

/// Append an entry (with the time, seconds since the Unix epoch).
pub fn write(entry: &str) {
    let Some(path) = path() else { return };
    if let Some(dir) = path.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
    {
        if writeln!(f, "[{secs}] {entry}").is_ok() {
            WRITTEN.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
}
