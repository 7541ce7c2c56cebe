//! What a plugin is to the host: a described library, or why a library is not one.

use std::path::{Path, PathBuf};
use synergy_plugin_api::ParamSpec;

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
