//! Where the workbench's own files live at run time: the bundled datasets, the bundled hand
//! files and the fetched runtime (MuJoCo and the published hand models).
//!
//! Two layouts exist. A **checkout** is the source tree the program was built in: `data/`,
//! `hands/files/` and `.deps/` (filled by `scripts/setup`). An **install** is the folder
//! `scripts/install` writes, `PREFIX/lib/synergy/`: the program itself, the shipped plugins,
//! `data/`, `hands/files/` and `deps/`, marked by a file named [`INSTALL_MARKER`].
//!
//! The home is, in order: `$SYNERGY_HOME` when set (either layout), the running program's own
//! folder when it holds the install marker, else the checkout the program was built in. So a
//! binary copied out of its checkout keeps using that checkout, and an installed one needs
//! neither its checkout nor any environment variable.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The file `scripts/install` writes into an install's home (its first line names the version
/// and source commit installed).
pub const INSTALL_MARKER: &str = "INSTALLED";

/// The environment variable that names the home explicitly.
pub const HOME_VAR: &str = "SYNERGY_HOME";

/// Which layout a home has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// The source tree: runtime in `.deps/`.
    Checkout,
    /// Written by `scripts/install`: runtime in `deps/`.
    Install,
}

/// The home folder of this process and its layout.
#[derive(Clone, Debug)]
pub struct Home {
    /// The folder.
    pub root: PathBuf,
    /// Its layout.
    pub layout: Layout,
}

impl Home {
    /// The bundled datasets' folder.
    pub fn data(&self) -> PathBuf {
        self.root.join("data")
    }

    /// The bundled hand files' folder (their model files are read from here and from
    /// [`Home::deps`]).
    pub fn hand_files(&self) -> PathBuf {
        self.root.join("hands").join("files")
    }

    /// The fetched runtime: MuJoCo and the published hand models (`deps:` model roots).
    pub fn deps(&self) -> PathBuf {
        match self.layout {
            Layout::Checkout => self.root.join(".deps"),
            Layout::Install => self.root.join("deps"),
        }
    }

    /// What to do when part of the runtime is missing.
    pub fn setup_hint(&self) -> String {
        match self.layout {
            Layout::Checkout => {
                "run scripts/setup, which fetches the published hand models".to_string()
            }
            Layout::Install => format!(
                "the install at {} is incomplete; run scripts/install again from a checkout \
                 of the workbench",
                self.root.display()
            ),
        }
    }
}

/// The layout of a folder: an install when it holds the marker or a `deps/` folder, else a
/// checkout.
fn layout_of(root: &Path) -> Layout {
    if root.join(INSTALL_MARKER).is_file() || root.join("deps").is_dir() {
        Layout::Install
    } else {
        Layout::Checkout
    }
}

/// Resolve the home from an explicit setting, the program's folder and the build's checkout
/// (separate from [`home`] so that the order can be tested without touching the process).
pub fn resolve(explicit: Option<PathBuf>, exe_dir: Option<PathBuf>, checkout: PathBuf) -> Home {
    if let Some(root) = explicit.filter(|p| !p.as_os_str().is_empty()) {
        let layout = layout_of(&root);
        return Home { root, layout };
    }
    if let Some(dir) = exe_dir.filter(|d| d.join(INSTALL_MARKER).is_file()) {
        return Home {
            root: dir,
            layout: Layout::Install,
        };
    }
    Home {
        root: checkout,
        layout: Layout::Checkout,
    }
}

/// The build's checkout: the parent of this crate's folder.
fn build_checkout() -> PathBuf {
    let hands = Path::new(env!("CARGO_MANIFEST_DIR"));
    hands.parent().unwrap_or(hands).to_path_buf()
}

/// The home of this process, resolved once.
pub fn home() -> &'static Home {
    static HOME: OnceLock<Home> = OnceLock::new();
    HOME.get_or_init(|| {
        let exe_dir = std::env::current_exe()
            .ok()
            .and_then(|e| e.canonicalize().ok())
            .and_then(|e| e.parent().map(Path::to_path_buf));
        resolve(
            std::env::var_os(HOME_VAR).map(PathBuf::from),
            exe_dir,
            build_checkout(),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_home_is_the_setting_then_an_install_beside_the_program_then_the_checkout() {
        let tmp = std::env::temp_dir().join(format!("synergy-home-{}", std::process::id()));
        let install = tmp.join("lib/synergy");
        std::fs::create_dir_all(install.join("deps")).unwrap();
        std::fs::write(install.join(INSTALL_MARKER), "0.1.0\n").unwrap();
        let plain = tmp.join("bin");
        std::fs::create_dir_all(&plain).unwrap();
        let checkout = PathBuf::from("/src/synergy");

        // An install beside the program is found without any setting, with `deps/`.
        let h = resolve(None, Some(install.clone()), checkout.clone());
        assert_eq!(
            (h.root.clone(), h.layout),
            (install.clone(), Layout::Install)
        );
        assert_eq!(h.deps(), install.join("deps"));
        assert!(
            h.setup_hint().contains("scripts/install"),
            "{}",
            h.setup_hint()
        );

        // A program without the marker beside it uses its checkout, with `.deps/` (the
        // negative control of the marker).
        let h = resolve(None, Some(plain.clone()), checkout.clone());
        assert_eq!(
            (h.root.clone(), h.layout),
            (checkout.clone(), Layout::Checkout)
        );
        assert_eq!(h.deps(), checkout.join(".deps"));
        assert_eq!(h.data(), checkout.join("data"));
        assert_eq!(h.hand_files(), checkout.join("hands/files"));
        assert!(h.setup_hint().contains("scripts/setup"));

        // The setting wins over both, and an empty one counts as unset.
        let h = resolve(Some(install.clone()), Some(plain.clone()), checkout.clone());
        assert_eq!((h.root, h.layout), (install.clone(), Layout::Install));
        let h = resolve(Some(checkout.clone()), Some(install.clone()), plain.clone());
        assert_eq!((h.root, h.layout), (checkout.clone(), Layout::Checkout));
        let h = resolve(
            Some(PathBuf::new()),
            Some(install.clone()),
            checkout.clone(),
        );
        assert_eq!(h.root, install);
        std::fs::remove_dir_all(&tmp).ok();
    }
}
