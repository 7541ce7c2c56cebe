//! Plugin descriptions kept on disk, so that a command or the TUI starts no worker for a
//! library it has described before.
//!
//! An entry is keyed by the library's canonical path, size, modification time and SHA-256, so
//! a changed or replaced file is described again; the file also records the plugin interface
//! version and the workbench's version, and a file of another is ignored. Only successful
//! descriptions are kept (a library that failed is asked again next time), and only
//! descriptions: every G is still computed in a worker. The cache is
//! `$SYNERGY_CACHE_DIR/plugin-descriptions.json` (`$XDG_CACHE_HOME/synergy`, else
//! `~/.cache/synergy`); `SYNERGY_CACHE_DIR=off` turns it off. A cache that cannot be read or
//! written is passed over: it only saves time.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::worker::Description;

/// The cache file's name in its folder.
pub const FILE: &str = "plugin-descriptions.json";

/// Entries kept at most (the oldest go first).
const MAX_ENTRIES: usize = 512;

/// The folder of the cache, or none when it is turned off or no home is known.
pub fn dir() -> Option<PathBuf> {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    if let Some(d) = var("SYNERGY_CACHE_DIR") {
        return (d != "off").then(|| PathBuf::from(d));
    }
    var("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| var("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .map(|d| d.join("synergy"))
}

/// What identifies one state of a library file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Key {
    /// Canonical path.
    pub path: String,
    /// Bytes.
    pub size: u64,
    /// Modification time, nanoseconds since the Unix epoch.
    pub mtime_ns: u64,
    /// SHA-256 of the contents (hex).
    pub sha256: String,
}

impl Key {
    /// The key of a file as it is now, with its contents' hash.
    pub fn of(path: &Path, meta: &std::fs::Metadata, sha256: &str) -> Self {
        let mtime_ns = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
        Self {
            path: std::fs::canonicalize(path)
                .unwrap_or_else(|_| path.to_path_buf())
                .display()
                .to_string(),
            size: meta.len(),
            mtime_ns,
            sha256: sha256.to_string(),
        }
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Entry {
    key: Key,
    description: Description,
}

#[derive(Debug, Serialize, Deserialize)]
struct CacheFile {
    interface: String,
    workbench: String,
    entries: Vec<Entry>,
}

fn read(file: &Path) -> Vec<Entry> {
    let Ok(text) = std::fs::read_to_string(file) else {
        return Vec::new();
    };
    match serde_json::from_str::<CacheFile>(&text) {
        Ok(c)
            if c.interface == super::plugin::interface_version()
                && c.workbench == env!("CARGO_PKG_VERSION") =>
        {
            c.entries
        }
        _ => Vec::new(),
    }
}

/// The cached description of a library in this state, if there is one.
pub fn get(key: &Key) -> Option<Description> {
    let file = dir()?.join(FILE);
    read(&file)
        .into_iter()
        .find(|e| e.key == *key)
        .map(|e| e.description)
}

/// Keep a description (replacing any other state of the same path).
pub fn put(key: &Key, description: &Description) {
    // Libraries are described on several threads at once: one read-modify-write at a time in
    // a process, so none of its entries is lost (another process may still overwrite the
    // file; an entry lost so is described again next time).
    static WRITING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = WRITING.lock();
    let Some(dir) = dir() else { return };
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    let file = dir.join(FILE);
    let mut entries = read(&file);
    entries.retain(|e| e.key.path != key.path);
    entries.push(Entry {
        key: key.clone(),
        description: description.clone(),
    });
    if entries.len() > MAX_ENTRIES {
        entries.drain(..entries.len() - MAX_ENTRIES);
    }
    let cache = CacheFile {
        interface: super::plugin::interface_version().to_string(),
        workbench: env!("CARGO_PKG_VERSION").to_string(),
        entries,
    };
    if let Ok(text) = serde_json::to_string(&cache) {
        // Written whole through a temporary sibling: a reader never sees half a file, and two
        // processes writing at once leave one of their files (an entry lost is described again).
        let _ = crate::dataset::write_atomically(&file, text.as_bytes());
    }
}
