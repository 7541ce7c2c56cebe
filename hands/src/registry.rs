//! The hands of a process: every hand file on the search path, read once.
//!
//! The search path, in order: the bundled hand files (`hands/files/`, compiled into the
//! binary), each folder of `$SYNERGY_HAND_PATH` (separated by `:`), then each folder given to
//! [`add_search_dir`] (the CLI's `--hands DIR`). A hand's id is its file name; the first file
//! of an id wins and a later one is reported as a problem, as is a file that does not parse
//! (the other hands stay usable).

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::{Mutex, OnceLock};

use crate::handfile::{self, HandFileError};
use crate::spec::Hand;

/// The bundled hand files, compiled in (their model files are read from `hands/files/` or
/// `.deps/` at run time).
const BUNDLED: [(&str, &str); 3] = [
    ("icub.toml", include_str!("../files/icub.toml")),
    ("inspire.toml", include_str!("../files/inspire.toml")),
    ("shadow.toml", include_str!("../files/shadow.toml")),
];

/// The hands of the process.
pub struct Registry {
    /// Every hand that loaded, ordered by id.
    pub hands: Vec<Hand>,
    /// Hand files that did not load.
    pub problems: Vec<HandFileError>,
    /// The folders searched after the bundled files.
    pub dirs: Vec<PathBuf>,
}

static EXTRA: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static REGISTRY: OnceLock<Registry> = OnceLock::new();

/// Add a folder of hand files to the search path. Must come before the first use of any
/// hand (the CLI calls it while reading its arguments).
pub fn add_search_dir(dir: &Path) -> Result<(), String> {
    if REGISTRY.get().is_some() {
        return Err("the hands are already loaded: --hands must come first".into());
    }
    if !dir.is_dir() {
        return Err(format!("{}: not a folder of hand files", dir.display()));
    }
    EXTRA
        .lock()
        .map_err(|_| "hand search path poisoned".to_string())?
        .push(dir.to_path_buf());
    Ok(())
}

/// The folders of `$SYNERGY_HAND_PATH` (empty entries skipped).
pub fn env_dirs() -> Vec<PathBuf> {
    std::env::var_os("SYNERGY_HAND_PATH")
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// The process's hands, loaded on first use.
pub fn registry() -> &'static Registry {
    REGISTRY.get_or_init(load)
}

fn load() -> Registry {
    let mut specs = Vec::new();
    let mut problems = Vec::new();
    let bundled = handfile::bundled_dir();
    for (name, text) in BUNDLED {
        match handfile::parse(&bundled.join(name), text, true) {
            Ok(s) => specs.push(s),
            Err(e) => problems.push(e),
        }
    }
    let mut dirs = env_dirs();
    dirs.extend(EXTRA.lock().map(|v| v.clone()).unwrap_or_default());
    for dir in &dirs {
        let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
            Ok(rd) => rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect(),
            Err(e) => {
                problems.push(HandFileError {
                    file: dir.clone(),
                    line: 1,
                    field: String::new(),
                    message: format!("cannot read the folder: {e}"),
                });
                continue;
            }
        };
        files.sort();
        for file in files {
            match handfile::read(&file) {
                Ok(s) => specs.push(s),
                Err(e) => problems.push(e),
            }
        }
    }
    let mut hands: Vec<Hand> = Vec::new();
    for spec in specs {
        if let Some(first) = hands.iter().find(|h| h.id() == spec.id) {
            problems.push(HandFileError {
                file: spec.file.clone(),
                line: 1,
                field: String::new(),
                message: format!(
                    "hand '{}' is defined already by {}; this file is ignored",
                    spec.id,
                    first.spec().file.display()
                ),
            });
            continue;
        }
        hands.push(Hand::new(Box::leak(Box::new(spec))));
    }
    hands.sort();
    Registry {
        hands,
        problems,
        dirs,
    }
}

impl Hand {
    /// Every hand on the search path, ordered by id.
    pub fn all() -> Vec<Hand> {
        crate::registry::registry().hands.clone()
    }

    /// The default hand: the first bundled hand in id order (the iCub). The bundled hand
    /// files are compiled in and tested, so there always is one.
    pub fn default_hand() -> Hand {
        let all = Hand::all();
        all.iter()
            .copied()
            .find(|h| h.spec().bundled)
            .or_else(|| all.first().copied())
            .expect("the bundled hand files parse (tested)")
    }

    /// The hand with this id (its file name without `.toml`).
    pub fn named(id: &str) -> Result<Hand, UnknownHand> {
        id.parse()
    }
}

/// The error of naming a hand that no hand file defines.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown hand '{name}': expected one of {known}")]
pub struct UnknownHand {
    /// The name given.
    pub name: String,
    /// The known ids, comma-separated.
    pub known: String,
}

impl FromStr for Hand {
    type Err = UnknownHand;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.trim().to_ascii_lowercase();
        let all = Hand::all();
        all.iter()
            .copied()
            .find(|h| h.id() == wanted)
            .ok_or_else(|| UnknownHand {
                name: s.to_string(),
                known: all.iter().map(|h| h.id()).collect::<Vec<_>>().join(", "),
            })
    }
}
