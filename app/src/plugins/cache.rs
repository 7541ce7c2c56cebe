//! Plugin descriptions kept on disk, so that a command or the TUI starts no worker for a
//! library it has described before.
//!
//! An entry is keyed by the library's canonical path, size, modification time and a hash of
//! its contents (XXH3-128: the libraries are hashed at every start, and SHA-256 took a fifth
//! of `plugins list`), so a changed or replaced file is described again; it keeps the
//! library's SHA-256 beside the description (what manifests and sweep plans record), computed
//! when the entry was made. The file also records the plugin interface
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
    /// XXH3-128 of the contents (hex).
    pub content_xxh3: String,
}

impl Key {
    /// The key of a file as it is now, with its contents' hash ([`content_hash`]).
    pub fn of(path: &Path, meta: &std::fs::Metadata, content_xxh3: &str) -> Self {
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
            content_xxh3: content_xxh3.to_string(),
        }
    }
}

/// The XXH3-128 of a file's contents (hex), read through one small buffer.
pub fn content_hash(path: &Path) -> std::io::Result<String> {
    let mut hasher = xxhash_rust::xxh3::Xxh3::new();
    super::describe::read_through(path, &mut |chunk| hasher.update(chunk))?;
    Ok(format!("{:032x}", hasher.digest128()))
}

#[derive(Debug, Serialize, Deserialize)]
struct Entry {
    key: Key,
    description: Description,
    /// The library's SHA-256 (hex).
    sha256: String,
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

/// The cached description of a library in this state and its SHA-256, if there are some.
pub fn get(key: &Key) -> Option<(Description, String)> {
    let file = dir()?.join(FILE);
    snapshot(&file, None)
        .iter()
        .find(|e| e.key == *key)
        .map(|e| (e.description.clone(), e.sha256.clone()))
}

/// The cache file's entries as this process last read or wrote them: a search path's
/// libraries are looked up on several threads at once, and each would parse the whole file
/// again. `update` replaces them (after a write). A description added by another process
/// since is missed until the next start, which only costs a worker.
fn snapshot(file: &Path, update: Option<Vec<Entry>>) -> std::sync::Arc<Vec<Entry>> {
    type Snapshot = Option<(PathBuf, std::sync::Arc<Vec<Entry>>)>;
    static SNAPSHOT: std::sync::Mutex<Snapshot> = std::sync::Mutex::new(None);
    let mut held = SNAPSHOT.lock().unwrap_or_else(|e| e.into_inner());
    match (update, &*held) {
        (Some(entries), _) => {
            let entries = std::sync::Arc::new(entries);
            *held = Some((file.to_path_buf(), entries.clone()));
            entries
        }
        (None, Some((path, entries))) if path == file => entries.clone(),
        (None, _) => {
            let entries = std::sync::Arc::new(read(file));
            *held = Some((file.to_path_buf(), entries.clone()));
            entries
        }
    }
}

/// Keep a description and the library's SHA-256 (replacing any other state of the same path).
pub fn put(key: &Key, description: &Description, sha256: &str) {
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
        sha256: sha256.to_string(),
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
        if crate::dataset::write_atomically(&file, text.as_bytes()).is_ok() {
            snapshot(&file, Some(cache.entries));
        }
    }
}
