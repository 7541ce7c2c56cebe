//! The results folders a user has: model folders (`manifest.json`) and sweep folders
//! (`results.json`) found under some roots, and tables exported beside them without
//! overwriting anything. The TUI's run browser and export call these; they draw, this reads
//! and writes.

use std::path::{Path, PathBuf};

use crate::model::checkpoint::Manifest;
use crate::sweep::CellResult;

/// What a found folder holds.
pub enum Holds {
    /// A model folder: its manifest, or why it could not be read.
    Model(Result<Box<Manifest>, String>),
    /// A sweep folder: its results, or why they could not be read.
    Sweep(Result<Vec<CellResult>, String>),
}

/// A results folder found.
pub struct FoundFolder {
    /// The folder.
    pub dir: PathBuf,
    /// What it holds.
    pub holds: Holds,
}

/// Model and sweep folders directly under `roots` (and the roots themselves), newest first
/// (ties by path), each read.
pub fn find(roots: &[PathBuf]) -> Vec<FoundFolder> {
    let mut dirs: Vec<(std::time::SystemTime, PathBuf)> = Vec::new();
    for root in roots {
        let children = std::fs::read_dir(root)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path());
        for d in std::iter::once(root.clone()).chain(children) {
            if d.join("manifest.json").is_file() || d.join("results.json").is_file() {
                let when = std::fs::metadata(&d)
                    .and_then(|m| m.modified())
                    .unwrap_or(std::time::UNIX_EPOCH);
                if !dirs.iter().any(|(_, x)| *x == d) {
                    dirs.push((when, d));
                }
            }
        }
    }
    dirs.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    dirs.into_iter()
        .map(|(_, dir)| {
            let holds = if dir.join("manifest.json").is_file() {
                Holds::Model(
                    std::fs::read_to_string(dir.join("manifest.json"))
                        .map_err(|e| e.to_string())
                        .and_then(|t| {
                            serde_json::from_str::<Manifest>(&t)
                                .map(Box::new)
                                .map_err(|e| format!("not a model manifest: {e}"))
                        }),
                )
            } else {
                Holds::Sweep(crate::sweep::read_results(&dir))
            };
            FoundFolder { dir, holds }
        })
        .collect()
}

/// The N of a run folder named `run-N-…` (the folder is the run's identity).
pub fn run_number(folder_name: &str) -> Option<usize> {
    folder_name
        .strip_prefix("run-")?
        .split('-')
        .next()?
        .parse()
        .ok()
}

/// The number after the highest `run-N-…` folder in `dir` and every number in `taken`: run
/// numbers are never reused across sessions.
pub fn next_run_number(dir: &Path, taken: impl IntoIterator<Item = usize>) -> usize {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| run_number(&e.file_name().to_string_lossy()))
        .chain(taken)
        .max()
        .unwrap_or(0)
        + 1
}

/// `path` if nothing is there, else the first free `stem-2.ext`, `stem-3.ext`, ….
pub fn free_name(path: &Path) -> PathBuf {
    if !path.exists() {
        return path.to_path_buf();
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    (2..)
        .map(|k| path.with_file_name(format!("{stem}-{k}{ext}")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| path.to_path_buf())
}

/// Write `text` to `path` (its folder created), or to the next free name when `path` exists,
/// which keeps its content; returns the file written.
pub fn export_without_overwriting(path: &Path, text: &str) -> Result<PathBuf, String> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    let target = free_name(path);
    crate::dataset::write_atomically(&target, text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", target.display()))?;
    Ok(target)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exports_never_overwrite_and_find_sees_model_and_sweep_folders() {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("sub/out.csv");
        assert_eq!(export_without_overwriting(&file, "a\n"), Ok(file.clone()));
        let second = export_without_overwriting(&file, "b\n").expect("writes");
        assert_eq!(second, dir.path().join("sub/out-2.csv"));
        assert_eq!(std::fs::read_to_string(&file).expect("kept"), "a\n");
        assert_eq!(std::fs::read_to_string(&second).expect("new"), "b\n");
        // A folder with a broken manifest and one with a results file are both found, each
        // saying what it holds; a plain folder is not.
        std::fs::create_dir_all(dir.path().join("m")).expect("mkdir");
        std::fs::write(dir.path().join("m/manifest.json"), "{").expect("write");
        std::fs::create_dir_all(dir.path().join("s")).expect("mkdir");
        std::fs::write(dir.path().join("s/results.json"), "[]").expect("write");
        let found = find(&[dir.path().to_path_buf()]);
        assert_eq!(found.len(), 2);
        for f in &found {
            match &f.holds {
                Holds::Model(m) => {
                    assert!(f.dir.ends_with("m"));
                    assert!(m
                        .as_ref()
                        .is_err_and(|e| e.starts_with("not a model manifest")));
                }
                Holds::Sweep(r) => {
                    assert!(f.dir.ends_with("s"));
                    assert_eq!(r.as_ref().map(Vec::len), Ok(0));
                }
            }
        }
    }
}
