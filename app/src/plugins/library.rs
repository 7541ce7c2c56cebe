//! In-process loading of one plugin library through the stable ABI. Only the plugin worker
//! process ([`super::worker`]) does this: the workbench itself never `dlopen`s a plugin, so a
//! plugin that aborts, crashes or hangs takes down its worker, not the workbench.
//!
//! Every library is loaded on its own (`RawLibrary::load_at` + `lib_header_from_raw_library` +
//! `init_root_module`), not through abi_stable's `RootModule::load_from_file`, which caches one
//! module per interface type and would hand back the first plugin for every path. The worker
//! lives for one request, so the library is never unloaded while abi_stable's `'static`
//! references into it are in use.

use std::path::Path;

use abi_stable::library::{lib_header_from_raw_library, LibraryError, RawLibrary};
use abi_stable::std_types::{RResult, RSlice, RStr, RString};
use synergy_plugin_api::{DatasetView, MetricMod_Ref, ParamKind, ParamSpec, ParamValue};

use super::{interface_version, LoadError};

/// A plugin library loaded into this process.
pub struct Library {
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

/// Load one plugin library.
pub fn open(path: &Path) -> Result<Library, LoadError> {
    if !path.exists() {
        return Err(LoadError::new(
            path,
            "no such file",
            "the file does not exist",
        ));
    }
    // dlopen searches the library path for a name without a slash ("t.so"); a file named on
    // the command line is the one in the current folder.
    let local;
    let path = if path.parent().is_some_and(|p| p.as_os_str().is_empty()) {
        local = Path::new(".").join(path);
        local.as_path()
    } else {
        path
    };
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
    Ok(Library {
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

impl Library {
    /// Call the plugin for G on a dataset view: d_z × d_z row-major values as returned.
    pub fn metric_tensor(
        &self,
        view: &DatasetView<'_>,
        dz: usize,
        values: &[(String, f64)],
    ) -> Result<Vec<f64>, String> {
        let params: Vec<ParamValue> = values
            .iter()
            .map(|(name, value)| ParamValue {
                name: RString::from(name.as_str()),
                value: *value,
            })
            .collect();
        match (self.module.metric_tensor())(view, dz, RSlice::from_slice(&params)) {
            RResult::ROk(g) => Ok(g.into_vec()),
            RResult::RErr(e) => Err(e.into_string()),
        }
    }
}

/// Names as the ABI passes them.
pub fn rstrs(names: &[String]) -> Vec<RStr<'_>> {
    names.iter().map(|s| RStr::from_str(s)).collect()
}
