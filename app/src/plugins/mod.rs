//! The metric-plugin host: find plugin libraries, describe each, and turn the one the user
//! picks into a [`crate::model::Metric`].
//!
//! The workbench never loads a plugin into its own process: every description and every G is
//! asked of a short-lived worker process ([`worker`]) that loads the library through the stable
//! ABI ([`library`]). A library that fails to load, crashes, hangs or misbehaves is reported
//! with its file and a one-line cause ([`LoadError`]), the full text goes to the log, and the
//! others work as usual.

mod library;
mod metric;
pub mod worker;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use synergy_plugin_api::{ParamKind, ParamSpec};

pub use metric::{dataset_message, resolve_params, PluginMetric};

/// The environment variable with extra plugin folders (colon-separated).
pub const PATH_VAR: &str = "SYNERGY_PLUGIN_PATH";

/// A plugin library as its worker described it, ready to call (each call in a worker).
#[derive(Clone)]
pub struct Plugin {
    /// The library file.
    pub path: PathBuf,
    /// Its name (`--metric NAME`).
    pub name: String,
    /// Its own version.
    pub version: String,
    /// What it computes.
    pub description: String,
    /// Its parameters.
    pub params: Vec<ParamSpec>,
    /// SHA-256 (hex) of the library file as described.
    pub sha256: String,
}

impl std::fmt::Debug for Plugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Plugin")
            .field("path", &self.path)
            .field("name", &self.name)
            .field("version", &self.version)
            .finish()
    }
}

/// Why a library could not be used as a plugin: a one-line cause and the full details.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {summary}", path.display())]
pub struct LoadError {
    /// The file.
    pub path: PathBuf,
    /// One line: what is wrong.
    pub summary: String,
    /// Everything the loader said.
    pub details: String,
}

impl LoadError {
    pub(crate) fn new(path: &Path, summary: impl Into<String>, details: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            summary: summary.into(),
            details: details.into(),
        }
    }
}

/// The version of the plugin interface this workbench was built with.
pub fn interface_version() -> &'static str {
    synergy_plugin_api::INTERFACE_VERSION
}

/// Describe one plugin library, in a worker process ([`worker`]): its name, version,
/// description and parameters, or why it is not a usable plugin. Descriptions are cached by
/// path, size, modification time and content hash, so a rebuilt file at the same path is
/// described anew.
pub fn load(path: &Path) -> Result<Plugin, LoadError> {
    let meta =
        std::fs::metadata(path).map_err(|e| LoadError::new(path, "no such file", e.to_string()))?;
    if !meta.is_file() {
        return Err(LoadError::new(
            path,
            "not a file",
            "plugins are library files",
        ));
    }
    let bytes =
        std::fs::read(path).map_err(|e| LoadError::new(path, "cannot be read", e.to_string()))?;
    let sha256 = {
        use sha2::Digest as _;
        sha2::Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    };
    let key = (
        path.to_path_buf(),
        meta.len(),
        meta.modified().ok(),
        sha256.clone(),
    );
    static CACHE: std::sync::Mutex<Vec<(CacheKey, Result<Plugin, LoadError>)>> =
        std::sync::Mutex::new(Vec::new());
    if let Some(hit) = CACHE
        .lock()
        .ok()
        .and_then(|c| c.iter().find(|(k, _)| *k == key).map(|(_, v)| v.clone()))
    {
        return hit;
    }
    let described = match worker::call(path, &worker::Request::Describe, None) {
        Ok(worker::Response::Described(d)) => Ok(Plugin {
            path: path.to_path_buf(),
            name: d.name,
            version: d.version,
            description: d.description,
            params: d.params.iter().map(worker::ParamInfo::spec).collect(),
            sha256,
        }),
        Ok(worker::Response::LoadFailed { summary, details }) => {
            Err(LoadError::new(path, summary, details))
        }
        Ok(other) => Err(LoadError::new(
            path,
            "the plugin worker gave an unexpected answer",
            format!("{other:?}"),
        )),
        Err(f) => Err(LoadError::new(path, f.summary, f.details)),
    };
    let described = described.and_then(check_params);
    // Faults that depend on the moment (a timeout, a stop) are not remembered.
    let lasting = !matches!(&described, Err(e) if e.summary.contains("timed out") || e.summary.contains("stopped"));
    if let (true, Ok(mut cache)) = (lasting, CACHE.lock()) {
        cache.retain(|(k, _)| k.0 != key.0);
        cache.push((key, described.clone()));
    }
    described
}

type CacheKey = (PathBuf, u64, Option<std::time::SystemTime>, String);

/// A plugin whose parameter declarations make sense.
fn check_params(plugin: Plugin) -> Result<Plugin, LoadError> {
    for p in &plugin.params {
        let bad_range = !(p.min <= p.default && p.default <= p.max);
        let bad_int = p.kind == ParamKind::Integer && p.default.fract() != 0.0;
        if bad_range || bad_int || p.name.is_empty() {
            return Err(LoadError::new(
                &plugin.path,
                format!(
                    "declares an invalid parameter '{}' (default {} outside {}..={} or not whole)",
                    p.name, p.default, p.min, p.max
                ),
                format!("{p:?}"),
            ));
        }
    }
    Ok(plugin)
}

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
