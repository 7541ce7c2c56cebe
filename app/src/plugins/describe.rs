//! One library described, in a worker process, and its parameter declarations checked.

use std::path::{Path, PathBuf};
use synergy_plugin_api::ParamKind;

use super::plugin::{LoadError, Plugin};
use super::worker;

/// Describe one plugin library, in a worker process ([`worker`]): its name, version,
/// description and parameters, or why it is not a usable plugin. Descriptions are cached by
/// path, size, modification time and content hash, in the process and on disk
/// ([`super::cache`]), so a rebuilt file at the same path is described anew.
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
    // On disk: a library described by an earlier run in this state needs no worker.
    let disk_key = super::cache::Key::of(path, &meta, &sha256);
    let answer = match super::cache::get(&disk_key) {
        Some(d) => Ok(worker::Response::Described(d)),
        None => {
            let answer = worker::call(path, &worker::Request::Describe, None);
            if let Ok(worker::Response::Described(d)) = &answer {
                if check_params(plugin_of(path, d.clone(), sha256.clone())).is_ok() {
                    super::cache::put(&disk_key, d);
                }
            }
            answer
        }
    };
    let described = match answer {
        Ok(worker::Response::Described(d)) => Ok(plugin_of(path, d, sha256)),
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

fn plugin_of(path: &Path, d: worker::Description, sha256: String) -> Plugin {
    Plugin {
        path: path.to_path_buf(),
        name: d.name,
        version: d.version,
        description: d.description,
        params: d.params.iter().map(worker::ParamInfo::spec).collect(),
        sha256,
    }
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
