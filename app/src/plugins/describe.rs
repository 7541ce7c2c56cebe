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
    let unreadable = |e: std::io::Error| LoadError::new(path, "cannot be read", e.to_string());
    let content = super::cache::content_hash(path).map_err(unreadable)?;
    let key = (
        path.to_path_buf(),
        meta.len(),
        meta.modified().ok(),
        content.clone(),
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
    let disk_key = super::cache::Key::of(path, &meta, &content);
    let (answer, sha256) = match super::cache::get(&disk_key) {
        Some((d, sha256)) => (Ok(worker::Response::Described(d)), sha256),
        None => {
            let sha256 = sha256_of(path).map_err(unreadable)?;
            let answer = worker::call(path, &worker::Request::Describe, None);
            if let Ok(worker::Response::Described(d)) = &answer {
                if check_params(plugin_of(path, d.clone(), sha256.clone())).is_ok() {
                    super::cache::put(&disk_key, d, &sha256);
                }
            }
            (answer, sha256)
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

/// Hand a file's contents to `chunk` piece by piece through one small buffer: libraries are
/// hashed at every start, and reading each whole into fresh memory cost more than hashing it.
pub(super) fn read_through(path: &Path, chunk: &mut dyn FnMut(&[u8])) -> std::io::Result<()> {
    use std::io::Read as _;
    let mut file = std::fs::File::open(path)?;
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        match file.read(&mut buf) {
            Ok(0) => return Ok(()),
            Ok(n) => chunk(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

/// The SHA-256 (hex) of a file's contents.
fn sha256_of(path: &Path) -> std::io::Result<String> {
    use sha2::Digest as _;
    let mut hasher = sha2::Sha256::new();
    read_through(path, &mut |c| hasher.update(c))?;
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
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
