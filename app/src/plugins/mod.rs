//! The metric-plugin host: find plugin libraries, load each through the stable ABI, and turn
//! the one the user picks into a [`crate::model::Metric`].
//!
//! Every library is loaded on its own (`RawLibrary::load_at` + `lib_header_from_raw_library` +
//! `init_root_module`), not through abi_stable's `RootModule::load_from_file`, which caches one
//! module per interface type and would hand back the first plugin for every path. A library
//! that fails to load is reported with its file and a one-line cause ([`LoadError`]), the full
//! text goes to the log, and the others load as usual. Libraries are never unloaded: abi_stable
//! hands out `'static` references into them.

mod metric;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use abi_stable::library::{lib_header_from_raw_library, LibraryError, RawLibrary};
use synergy_plugin_api::{MetricMod_Ref, ParamKind, ParamSpec};

pub use metric::{resolve_params, PluginMetric};

/// The environment variable with extra plugin folders (colon-separated).
pub const PATH_VAR: &str = "SYNERGY_PLUGIN_PATH";

/// A plugin loaded and ready to call.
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
    module: MetricMod_Ref,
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
    fn new(path: &Path, summary: impl Into<String>, details: impl Into<String>) -> Self {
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

/// Load one plugin library.
pub fn load(path: &Path) -> Result<Plugin, LoadError> {
    if !path.exists() {
        return Err(LoadError::new(
            path,
            "no such file",
            "the file does not exist",
        ));
    }
    let raw = RawLibrary::load_at(path)
        .map_err(|e| LoadError::new(path, "not a loadable dynamic library", e.to_string()))?;
    // SAFETY: the library stays loaded for the life of the process (`forget` below), so the
    // 'static header and module references it hands out never dangle.
    let header =
        unsafe { lib_header_from_raw_library(&raw) }.map_err(|e| {
            match e {
        LibraryError::GetSymbolError { .. } => LoadError::new(
            path,
            "a dynamic library, but not a synergy plugin (it exports no abi_stable root module)",
            e.to_string(),
        ),
        other => LoadError::new(path, "built with an incompatible abi_stable", other.to_string()),
    }
        })?;
    let module = header
        .init_root_module::<MetricMod_Ref>()
        .map_err(|e| match &e {
            LibraryError::IncompatibleVersionNumber { actual_version, .. } => LoadError::new(
                path,
                format!(
                    "built against synergy-plugin-api {actual_version}, this workbench has {}: \
                     rebuild the plugin",
                    interface_version()
                ),
                e.to_string(),
            ),
            LibraryError::AbiInstability(_) => {
                let details = e.to_string();
                let summary = match other_api_version(&details) {
                    Some(v) => format!(
                        "built against synergy-plugin-api {v}, this workbench has {}: rebuild the plugin",
                        interface_version()
                    ),
                    None => "its plugin interface types differ from this workbench's (ABI layout \
                             mismatch): rebuild the plugin"
                        .to_string(),
                };
                LoadError::new(path, summary, details)
            }
            _ => LoadError::new(
                path,
                "the plugin's root module failed to initialise",
                e.to_string(),
            ),
        })?;
    std::mem::forget(raw);

    let params = match (module.params())() {
        abi_stable::std_types::RResult::ROk(p) => p.into_vec(),
        abi_stable::std_types::RResult::RErr(e) => {
            return Err(LoadError::new(
                path,
                format!("could not list its parameters: {e}"),
                e.to_string(),
            ))
        }
    };
    for p in &params {
        let bad_range = !(p.min <= p.default && p.default <= p.max);
        let bad_int = p.kind == ParamKind::Integer && p.default.fract() != 0.0;
        if bad_range || bad_int || p.name.is_empty() {
            return Err(LoadError::new(
                path,
                format!(
                    "declares an invalid parameter '{}' (default {} outside {}..={} or not whole)",
                    p.name, p.default, p.min, p.max
                ),
                format!("{p:?}"),
            ));
        }
    }
    Ok(Plugin {
        path: path.to_path_buf(),
        name: (module.name())().into_string(),
        version: (module.version())().into_string(),
        description: (module.description())().into_string(),
        params,
        module,
    })
}

/// The synergy-plugin-api version other than ours named in an abi_stable layout report.
fn other_api_version(details: &str) -> Option<String> {
    const MARK: &str = "package:'synergy-plugin-api' version:'";
    details
        .match_indices(MARK)
        .filter_map(|(at, _)| details[at + MARK.len()..].split('\'').next())
        .find(|v| *v != interface_version())
        .map(str::to_string)
}

/// The folders searched, in order: `extra` (from `--plugins`), `$SYNERGY_PLUGIN_PATH`, and the
/// running executable's folder.
pub fn search_path(extra: &[PathBuf]) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = extra.to_vec();
    if let Ok(var) = std::env::var(PATH_VAR) {
        dirs.extend(var.split(':').filter(|s| !s.is_empty()).map(PathBuf::from));
    }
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

/// Load every candidate in the search path. Failures are logged in full and collected.
pub fn discover(extra: &[PathBuf]) -> Discovery {
    let mut found = Discovery::default();
    for dir in search_path(extra) {
        for file in candidates(&dir) {
            match load(&file) {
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
    }
    found
}
