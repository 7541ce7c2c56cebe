//! Output folders that survive concurrent writers and kills.
//!
//! - [`FolderLock`]: one writer per output folder (a model or a sweep), held for the whole job.
//!   The lock is an advisory `flock` on a hidden sibling file `.<name>.lock` that records the
//!   holder's pid; the kernel drops it when the holder exits, however it exits.
//! - [`replace_folder`]: a folder is written whole into a hidden sibling, every file and the
//!   folder fsynced, and then exchanged with the old one in one `renameat2(RENAME_EXCHANGE)`,
//!   so a kill at any point leaves the old folder or the new one under the name, never neither
//!   and never a mix.
//! - [`fault_point`]: the fault-injection hook the tests use to stop a writer between steps.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The environment variable that names a fault point at which the process aborts (tests).
pub const FAULT_ENV: &str = "SYNERGY_FAULT";

/// Abort the process here when `$SYNERGY_FAULT` names this point: how the fault tests stop a
/// writer between two steps as a kill would (no destructors, no clean-up).
pub fn fault_point(name: &str) {
    if std::env::var(FAULT_ENV).is_ok_and(|v| v == name) {
        crate::stderr_line!("synergy: fault injected at '{name}' ({FAULT_ENV})");
        std::process::abort();
    }
}

/// The folder an output path means: itself, or, when it is a symbolic link, the folder the
/// link points to (so that its lock and its swap are those of the folder written, the one
/// another process writing there holds, and the link stays a link). A link to nothing, or to
/// something that is not a folder, is refused.
pub fn resolve_link(dir: &Path) -> Result<PathBuf, String> {
    if !std::fs::symlink_metadata(dir).is_ok_and(|m| m.file_type().is_symlink()) {
        return Ok(dir.to_path_buf());
    }
    match std::fs::canonicalize(dir) {
        Ok(target) if target.is_dir() => Ok(target),
        Ok(target) => Err(format!(
            "{} is a symbolic link to {}, which is not a folder",
            dir.display(),
            target.display()
        )),
        Err(e) => Err(format!(
            "{} is a symbolic link to {}, which cannot be reached ({e}): make the folder or remove the link",
            dir.display(),
            std::fs::read_link(dir).map_or("?".into(), |t| t.display().to_string())
        )),
    }
}

/// The parent folder of `dir` (`.` for a bare name) and `dir`'s file name.
fn split(dir: &Path) -> Result<(PathBuf, String), String> {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| format!("{}: not a folder name", dir.display()))?;
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// An exclusive hold on an output folder for as long as it lives.
#[derive(Debug)]
pub struct FolderLock {
    _file: File,
    path: PathBuf,
}

impl FolderLock {
    /// Take the lock of `dir` (of the folder it links to, when it is a symbolic link:
    /// [`resolve_link`]), creating `dir`'s parent folders. Fails at once, naming the
    /// holder's pid, when another process holds it; also fails when the parent cannot be
    /// written, which is how a bad `--out` is refused before any work starts.
    pub fn acquire(dir: &Path) -> Result<Self, String> {
        let resolved = resolve_link(dir)?;
        let (parent, name) = split(&resolved)?;
        std::fs::create_dir_all(&parent).map_err(|e| {
            // Name what is in the way: a file where a folder should be says "File exists".
            match parent.ancestors().find(|a| a.exists()) {
                Some(file) if !file.is_dir() => format!(
                    "{} is a file, not a folder: {} cannot be made inside it",
                    file.display(),
                    dir.display()
                ),
                _ => format!("cannot create the folder {}: {e}", parent.display()),
            }
        })?;
        let path = parent.join(format!(".{name}.lock"));
        // Never through a link (someone else's file would be truncated), never anything but a
        // plain file.
        let mut file = {
            use std::os::unix::fs::OpenOptionsExt as _;
            std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC | libc::O_NONBLOCK)
                .open(&path)
        }
        .map_err(|e| {
            if e.raw_os_error() == Some(libc::ELOOP) {
                format!(
                    "{} is a symbolic link: the lock of {} is never followed through one (remove it)",
                    path.display(),
                    dir.display()
                )
            } else {
                format!(
                    "cannot create {}, the lock of {} (the folder it goes in must take new files): {e}",
                    path.display(),
                    dir.display()
                )
            }
        })?;
        if !file.metadata().is_ok_and(|m| m.is_file()) {
            return Err(format!(
                "{} is not a plain file: the lock of {} must be one (remove it)",
                path.display(),
                dir.display()
            ));
        }
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                let holder = holder.trim();
                return Err(format!(
                    "{} is being written by another synergy process{}: wait for it to finish \
                     or choose another folder",
                    dir.display(),
                    if holder.is_empty() {
                        String::new()
                    } else {
                        format!(" (pid {holder})")
                    }
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(format!("cannot lock {}: {e}", path.display()))
            }
        }
        file.set_len(0)
            .and_then(|()| write!(file, "{}", std::process::id()))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(Self { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// fsync every file under `dir` and the folders themselves.
fn sync_tree(dir: &Path) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        if entry.file_type()?.is_dir() {
            sync_tree(&entry.path())?;
        } else {
            File::open(entry.path())?.sync_all()?;
        }
    }
    File::open(dir)?.sync_all()
}

/// Swap two paths atomically (both must exist).
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt as _;
    let c = |p: &Path| {
        std::ffi::CString::new(p.as_os_str().as_bytes())
            .map_err(|_| std::io::Error::from(std::io::ErrorKind::InvalidInput))
    };
    let (a, b) = (c(a)?, c(b)?);
    // SAFETY: both are valid NUL-terminated paths; AT_FDCWD resolves them like open(2) does.
    let rc = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Write the folder `dir` as a whole: `fill` writes its content into a hidden staging sibling,
/// which then takes `dir`'s place atomically (the old content, if any, is removed after; a
/// `dir` that is a symbolic link keeps pointing at the folder, which is the one replaced). On an
/// error nothing under `dir` changes. The caller should hold `dir`'s [`FolderLock`].
pub fn replace_folder(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let dir = &resolve_link(dir)?;
    let (parent, name) = split(dir)?;
    let io = |what: &Path, e: std::io::Error| format!("cannot write {}: {e}", what.display());
    std::fs::create_dir_all(&parent).map_err(|e| io(&parent, e))?;
    // Leftovers of writers that were killed (the lock says no one else is writing now).
    let stale = format!(".{name}.new-");
    if let Ok(entries) = std::fs::read_dir(&parent) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&stale) {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
    let stage = parent.join(format!("{stale}{}", std::process::id()));
    std::fs::create_dir(&stage).map_err(|e| io(&stage, e))?;
    let filled = fill(&stage).and_then(|()| sync_tree(&stage).map_err(|e| io(&stage, e)));
    if let Err(e) = filled {
        let _ = std::fs::remove_dir_all(&stage);
        return Err(e);
    }
    fault_point("folder-staged");
    if dir.exists() {
        match exchange(&stage, dir) {
            Ok(()) => {}
            // A file system without RENAME_EXCHANGE: move the old folder aside first. A kill
            // between the two renames leaves the old folder beside, under `.<name>.old-<pid>`.
            Err(e) if e.raw_os_error() == Some(libc::EINVAL) => {
                let old = parent.join(format!(".{name}.old-{}", std::process::id()));
                std::fs::rename(dir, &old).map_err(|e| io(dir, e))?;
                std::fs::rename(&stage, dir).map_err(|e| io(dir, e))?;
                std::fs::rename(&old, &stage).map_err(|e| io(&old, e))?;
            }
            Err(e) => {
                let _ = std::fs::remove_dir_all(&stage);
                return Err(io(dir, e));
            }
        }
        fault_point("folder-swapped");
        // The stage now holds the old content.
        let _ = std::fs::remove_dir_all(&stage);
    } else {
        std::fs::rename(&stage, dir).map_err(|e| io(dir, e))?;
    }
    File::open(&parent)
        .and_then(|f| f.sync_all())
        .map_err(|e| io(&parent, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_with_the_holders_pid_and_freed_on_drop() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("model");
        let held = FolderLock::acquire(&out).expect("first");
        let again = FolderLock::acquire(&out).expect_err("second");
        assert!(
            again.contains(&format!("pid {}", std::process::id())),
            "{again}"
        );
        drop(held);
        FolderLock::acquire(&out).expect("free again");
    }

    #[test]
    fn a_folder_is_replaced_whole_or_not_at_all() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("m");
        replace_folder(&out, |s| {
            std::fs::write(s.join("a"), "old").map_err(|e| e.to_string())?;
            std::fs::write(s.join("extra"), "old only").map_err(|e| e.to_string())
        })
        .expect("first");
        // A failing fill leaves the old folder as it was and no staging folder behind.
        let err = replace_folder(&out, |s| {
            std::fs::write(s.join("a"), "half").map_err(|e| e.to_string())?;
            Err("disk full".into())
        });
        assert_eq!(err, Err("disk full".into()));
        assert_eq!(std::fs::read_to_string(out.join("a")).expect("a"), "old");
        replace_folder(&out, |s| {
            std::fs::write(s.join("a"), "new").map_err(|e| e.to_string())
        })
        .expect("second");
        assert_eq!(std::fs::read_to_string(out.join("a")).expect("a"), "new");
        // The old folder's other files go with it.
        assert!(!out.join("extra").exists());
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .expect("list")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["m".to_string()], "{names:?}");
    }
}
