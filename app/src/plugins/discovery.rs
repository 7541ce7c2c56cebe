//! Where plugins are looked for, and every candidate there described.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::describe::load;
use super::plugin::{LoadError, Plugin, PATH_VAR};

/// The per-user plugin folder, searched without any setting: `$XDG_DATA_HOME/synergy/plugins`,
/// by default `~/.local/share/synergy/plugins`.
pub fn user_folder() -> Option<PathBuf> {
    let data = std::env::var_os("XDG_DATA_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))?;
    Some(data.join("synergy").join("plugins"))
}

/// The folders searched, in order: `extra` (from `--plugins`), `$SYNERGY_PLUGIN_PATH`, the
/// per-user folder ([`user_folder`]), and the running executable's folder.
pub fn search_path(extra: &[PathBuf]) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = extra.to_vec();
    if let Ok(var) = std::env::var(PATH_VAR) {
        dirs.extend(var.split(':').filter(|s| !s.is_empty()).map(PathBuf::from));
    }
    dirs.extend(user_folder());
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        dirs.push(dir);
    }
    dirs.dedup();
    dirs
}

/// The plugin candidates in a folder: `*.so` (`*.dylib`, `*.dll`) files, sorted by name.
pub fn candidates(dir: &Path) -> Vec<PathBuf> {
    let ext = std::env::consts::DLL_EXTENSION;
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
}

/// What discovery found.
#[derive(Debug, Default)]
pub struct Discovery {
    /// Loaded plugins, first occurrence of each name.
    pub plugins: Vec<Arc<Plugin>>,
    /// Libraries that failed to load.
    pub failures: Vec<LoadError>,
    /// Plugins whose name an earlier folder already provided (path, name).
    pub shadowed: Vec<(PathBuf, String)>,
}

impl Discovery {
    /// The plugin with this name.
    pub fn find(&self, name: &str) -> Option<Arc<Plugin>> {
        self.plugins.iter().find(|p| p.name == name).cloned()
    }
}

/// Describe every candidate in the search path, four workers at a time. Failures are logged
/// in full and collected; the first plugin of each name wins, later ones are listed as
/// shadowed.
pub fn discover(extra: &[PathBuf]) -> Discovery {
    let files: Vec<PathBuf> = search_path(extra)
        .iter()
        .flat_map(|dir| candidates(dir))
        .collect();
    let mut described: Vec<Option<Result<Plugin, LoadError>>> = vec![None; files.len()];
    for (chunk, slots) in files.chunks(4).zip(described.chunks_mut(4)) {
        std::thread::scope(|scope| {
            for (file, slot) in chunk.iter().zip(slots.iter_mut()) {
                scope.spawn(move || *slot = Some(load(file)));
            }
        });
    }
    let mut found = Discovery::default();
    for (file, result) in files.into_iter().zip(described) {
        match result.unwrap_or_else(|| Err(LoadError::new(&file, "not described", ""))) {
            Ok(p) if found.plugins.iter().any(|q| q.name == p.name) => {
                found.shadowed.push((file, p.name));
            }
            Ok(p) => found.plugins.push(Arc::new(p)),
            Err(e) => {
                crate::log::write(&format!(
                    "plugin {}: {}\n{}",
                    e.path.display(),
                    e.summary,
                    e.details
                ));
                found.failures.push(e);
            }
        }
    }
    found
}
