//! Helpers for the end-to-end tests: run the real `synergy` binary on real files.
//!
//! The binary is (re)built once per test process by the cargo that builds the tests,
//! so a plain `cargo test --workspace` never runs a stale binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// A file under `tests/fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    repo_root().join("tests").join("fixtures").join(name)
}

/// The target profile folder the tests run from (`target/debug`).
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test binary>
    exe.parent()
        .and_then(Path::parent)
        .expect("test binary sits in target/<profile>/deps")
        .to_path_buf()
}

/// Path to an up-to-date `synergy` binary.
pub fn synergy_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let dir = profile_dir();
        let mut cmd = Command::new(env!("CARGO"));
        cmd.current_dir(repo_root())
            // The same selection as scripts/test's build, so features resolve the same way and
            // this is a no-op there (building `-p synergy` alone would rebuild a variant).
            .args(["build", "--quiet", "--workspace", "--all-targets"]);
        if dir.file_name().is_some_and(|n| n == "release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("cargo runs");
        assert!(status.success(), "building the synergy binary failed");
        let bin = dir.join("synergy");
        assert!(bin.exists(), "no binary at {}", bin.display());
        bin
    })
}

/// Run `synergy` with arguments, from the repository root, with no stdin.
pub fn synergy<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(synergy_bin())
        .args(args)
        .current_dir(repo_root())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("synergy runs")
}

/// A finished run's stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A finished run's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Deliberately broken plugin files, built once per test process into `target/test-plugins`
/// (away from `target/debug`, where the workbench looks for plugins).
#[derive(Debug)]
pub struct TestPlugins {
    /// `tests/plugins/faulty`: misbehaves according to its `fault` parameter.
    pub faulty: PathBuf,
    /// The same plugin built against a copy of plugin-api with another version (0.2.0).
    pub mismatched: PathBuf,
    /// The faulty plugin rebuilt with another default for `fault` (7 instead of 0): a plugin
    /// author's next build, for reloads (in a folder of its own, not [`TestPlugins::dir`]).
    pub faulty_default_7: PathBuf,
    /// `tests/plugins/not-a-plugin`: a dynamic library without a root module.
    pub not_a_plugin: PathBuf,
    /// A file named like a library that holds text.
    pub not_a_library: PathBuf,
    /// The folder holding all of the above.
    pub dir: PathBuf,
}

fn cargo_build(manifest: &Path, target: &Path) {
    let status = Command::new(env!("CARGO"))
        .args(["build", "--quiet", "--manifest-path"])
        .arg(manifest)
        .arg("--target-dir")
        .arg(target)
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building {} failed", manifest.display());
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for entry in std::fs::read_dir(from).expect("read dir").flatten() {
        let p = entry.path();
        let name = entry.file_name();
        if name == "target" || name == "Cargo.lock" {
            continue;
        }
        if p.is_dir() {
            copy_dir(&p, &to.join(&name));
        } else {
            std::fs::copy(&p, to.join(&name)).expect("copy");
        }
    }
}

/// Build (once) and return the broken plugins.
pub fn test_plugins() -> &'static TestPlugins {
    static PLUGINS: OnceLock<TestPlugins> = OnceLock::new();
    PLUGINS.get_or_init(|| {
        let root = repo_root();
        let target = root.join("target").join("test-plugins");
        let out = target.join("out");
        std::fs::create_dir_all(&out).expect("mkdir");
        let so = |stem: &str| format!("lib{stem}.{}", std::env::consts::DLL_EXTENSION);

        cargo_build(&root.join("tests/plugins/faulty/Cargo.toml"), &target);
        let faulty = out.join(so("faulty"));
        std::fs::copy(target.join("debug").join(so("synergy_test_faulty")), &faulty).expect("copy faulty");

        cargo_build(&root.join("tests/plugins/not-a-plugin/Cargo.toml"), &target);
        let not_a_plugin = out.join(so("not_a_plugin"));
        std::fs::copy(target.join("debug").join(so("synergy_test_not_a_plugin")), &not_a_plugin)
            .expect("copy not-a-plugin");

        // The faulty plugin against plugin-api 0.2.0: abi_stable must refuse it.
        let m = target.join("mismatch");
        let _ = std::fs::remove_dir_all(&m);
        copy_dir(&root.join("plugin-api"), &m.join("plugin-api"));
        std::fs::write(
            m.join("plugin-api/Cargo.toml"),
            "[package]\nname = \"synergy-plugin-api\"\nversion = \"0.2.0\"\nedition = \"2021\"\n\n\
             [dependencies]\nabi_stable = { version = \"0.11.3\", default-features = false }\n\n[workspace]\n",
        )
        .expect("write manifest");
        copy_dir(&root.join("tests/plugins/faulty"), &m.join("faulty"));
        let manifest = std::fs::read_to_string(m.join("faulty/Cargo.toml")).expect("manifest");
        // Same target folder, so abi_stable is reused, but a package name of its own: cargo
        // copies a library into target/debug only when it rebuilds it, so two packages of one
        // name would leave whichever was built last under both.
        std::fs::write(
            m.join("faulty/Cargo.toml"),
            manifest
                .replace("../../../plugin-api", "../plugin-api")
                .replace("name = \"synergy-test-faulty\"", "name = \"synergy-test-faulty-mismatched\""),
        )
        .expect("write manifest");
        cargo_build(&m.join("faulty/Cargo.toml"), &target);
        let mismatched = out.join(so("mismatched"));
        std::fs::copy(target.join("debug").join(so("synergy_test_faulty_mismatched")), &mismatched)
            .expect("copy mismatched");

        // The faulty plugin with its parameter's default changed, as an author's rebuild.
        let d = target.join("default-7");
        let _ = std::fs::remove_dir_all(&d);
        copy_dir(&root.join("tests/plugins/faulty"), &d.join("faulty"));
        let manifest = std::fs::read_to_string(d.join("faulty/Cargo.toml")).expect("manifest");
        std::fs::write(
            d.join("faulty/Cargo.toml"),
            manifest
                .replace("../../../plugin-api", &root.join("plugin-api").to_string_lossy())
                .replace("name = \"synergy-test-faulty\"", "name = \"synergy-test-faulty-rebuilt\""),
        )
        .expect("write manifest");
        assert!(
            std::fs::read_to_string(d.join("faulty/Cargo.toml"))
                .is_ok_and(|m| m.contains("synergy-test-faulty-rebuilt")),
            "the faulty plugin's package name is where the test expects"
        );
        let source = std::fs::read_to_string(d.join("faulty/src/lib.rs")).expect("source");
        let changed = source.replace("ParamSpec::integer(\"fault\", 0,", "ParamSpec::integer(\"fault\", 7,");
        assert_ne!(changed, source, "the faulty plugin's default is where the test expects");
        std::fs::write(d.join("faulty/src/lib.rs"), changed).expect("write source");
        cargo_build(&d.join("faulty/Cargo.toml"), &target);
        // Its own folder: beside the others it would be a second `test-faulty` on their path.
        let rebuilt = target.join("rebuilt");
        std::fs::create_dir_all(&rebuilt).expect("mkdir");
        let faulty_default_7 = rebuilt.join(so("faulty"));
        std::fs::copy(target.join("debug").join(so("synergy_test_faulty_rebuilt")), &faulty_default_7)
            .expect("copy faulty-default-7");

        let not_a_library = out.join(so("not_a_library"));
        std::fs::write(&not_a_library, "this is text, not a shared object\n").expect("write");
        TestPlugins {
            faulty,
            mismatched,
            faulty_default_7,
            not_a_plugin,
            not_a_library,
            dir: out,
        }
    })
}

/// Pixels of a PNG that show the hand ([`synergy_hands::render::is_hand_colour`]), and its
/// size.
pub fn hand_pixels(png: &Path) -> (usize, u32, u32) {
    let img = image::open(png)
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", png.display()))
        .to_rgb8();
    let n = img
        .pixels()
        .filter(|p| synergy_hands::render::is_hand_colour(p.0))
        .count();
    (n, img.width(), img.height())
}

/// A shipped plugin library in the workspace's build folder, by crate stem
/// (`metric1_object_spread`).
pub fn shipped_plugin(stem: &str) -> PathBuf {
    synergy_bin();
    profile_dir().join(format!(
        "libsynergy_metric_{stem}.{}",
        std::env::consts::DLL_EXTENSION
    ))
}
