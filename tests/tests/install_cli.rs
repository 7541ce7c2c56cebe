//! `scripts/install`: the installed program runs from the filesystem root with no environment
//! variable, uses only its install (program, plugins, data, hand models, MuJoCo), says what is
//! missing when part of the install is removed, and an install never replaces what it did not
//! write.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use synergy_tests::{repo_root, stderr, stdout, synergy_bin};

/// A fresh prefix under the system's temporary folder (outside the checkout, so nothing can be
/// found relative to it).
fn prefix(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("synergy-install-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

fn install(prefix: &Path, extra: &[&str]) -> Output {
    // The binary the tests use is built first, so the install's build (the same selection) has
    // nothing to do.
    synergy_bin();
    Command::new(repo_root().join("scripts/install"))
        .arg("--prefix")
        .arg(prefix)
        .arg("--debug")
        .args(extra)
        .output()
        .expect("scripts/install runs")
}

/// Run the installed launcher from `/` with an empty environment.
fn installed(prefix: &Path, args: &[&str]) -> Output {
    Command::new(prefix.join("bin/synergy"))
        .args(args)
        .env_clear()
        .current_dir("/")
        .stdin(std::process::Stdio::null())
        .output()
        .expect("the installed synergy runs")
}

fn ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed ({:?}):\n{}\n{}",
        o.status,
        stdout(o),
        stderr(o)
    );
    stdout(o)
}

#[test]
fn an_installed_workbench_runs_from_the_root_with_nothing_set_and_names_what_is_missing() {
    let p = prefix("run");
    let o = install(&p, &[]);
    ok(&o, "scripts/install");
    let home = p.join("lib/synergy");
    let marker = std::fs::read_to_string(home.join("INSTALLED")).expect("the install marker");
    assert!(marker.starts_with("synergy "), "{marker}");

    // The program loads MuJoCo from the install, not from the checkout it was built in.
    let trace = Command::new(home.join("synergy"))
        .env_clear()
        .env("LD_TRACE_LOADED_OBJECTS", "1")
        .output()
        .expect("the loader traces the program");
    let libs = stdout(&trace);
    let mujoco = libs
        .lines()
        .find(|l| l.contains("libmujoco"))
        .unwrap_or_else(|| panic!("no libmujoco in\n{libs}"));
    assert!(
        mujoco.contains(&*home.join("deps/mujoco/lib").to_string_lossy()),
        "{mujoco}"
    );

    let shown = ok(
        &installed(&p, &["hands", "show", "shadow"]),
        "hands show shadow",
    );
    assert!(shown.contains("Shadow hand: 21 dataset joints"), "{shown}");
    let listed = ok(&installed(&p, &["plugins", "list"]), "plugins list");
    for name in [
        "metric1-object-spread",
        "metric2-closest-grasps",
        "metric3-nearest-neighbour",
    ] {
        let line = listed
            .lines()
            .find(|l| l.contains(name))
            .unwrap_or_else(|| panic!("{listed}"));
        assert!(line.contains(&*home.to_string_lossy()), "{line}");
    }

    let work = p.join("work");
    let model = work.join("model");
    let m = model.to_str().unwrap();
    let trained = installed(
        &p,
        &[
            "train",
            "--epochs",
            "3",
            "--metric",
            "metric3-nearest-neighbour",
            "--out",
            m,
        ],
    );
    ok(&trained, "train on the bundled data");
    assert!(model.join("weights.safetensors").is_file());
    let sim = ok(
        &installed(&p, &["simulate", "--pairs", "2"]),
        "simulate --pairs 2",
    );
    assert!(sim.contains("of 2 regrasps"), "{sim}");
    let frames = work.join("render");
    let rendered = installed(
        &p,
        &["render", "--grasp", "0", "--out", frames.to_str().unwrap()],
    );
    ok(&rendered, "render --grasp 0");
    let png = image::open(frames.join("frame_000.png"))
        .expect("a PNG frame")
        .to_rgb8();
    let first = png.get_pixel(0, 0);
    let differing = png.pixels().filter(|p| *p != first).count();
    assert!(
        differing * 10 > png.len() / 3,
        "a frame of one colour: {differing} pixels differ"
    );

    // A removed hand model is named with the install's own remedy.
    let icub = home.join("deps/icub-hand");
    let aside = home.join("deps/icub-hand.aside");
    std::fs::rename(&icub, &aside).unwrap();
    let missing = installed(
        &p,
        &[
            "render",
            "--grasp",
            "0",
            "--out",
            work.join("r2").to_str().unwrap(),
        ],
    );
    std::fs::rename(&aside, &icub).unwrap();
    assert!(!missing.status.success());
    let e = stderr(&missing);
    assert!(
        e.contains(&*icub.to_string_lossy()) && e.contains("run scripts/install again"),
        "{e}"
    );

    // A removed MuJoCo runtime is named by the launcher, not left to the loader; with it back
    // the same command runs (the control).
    let runtime = home.join("deps/mujoco");
    let aside = home.join("deps/mujoco.aside");
    std::fs::rename(&runtime, &aside).unwrap();
    let missing = installed(&p, &["--version"]);
    std::fs::rename(&aside, &runtime).unwrap();
    assert_eq!(missing.status.code(), Some(127));
    let e = stderr(&missing);
    assert!(
        e.contains("the MuJoCo runtime is missing")
            && e.contains("libmujoco.so.3.17.0")
            && e.contains("scripts/install --prefix"),
        "{e}"
    );
    ok(
        &installed(&p, &["--version"]),
        "--version with the runtime back",
    );

    // Man pages and completions came with it; uninstall removes all of it.
    assert!(p.join("share/man/man1/synergy-train.1").is_file());
    assert!(p
        .join("share/bash-completion/completions/synergy")
        .is_file());
    ok(
        &install(&p, &["--uninstall"]),
        "scripts/install --uninstall",
    );
    assert!(!home.exists() && !p.join("bin/synergy").exists());
    assert!(!p.join("share/man/man1/synergy-train.1").exists());
    let _ = std::fs::remove_dir_all(&p);
}

#[test]
fn an_install_never_replaces_a_folder_or_program_it_did_not_write() {
    let p = prefix("foreign");
    let home = p.join("lib/synergy");
    std::fs::create_dir_all(&home).unwrap();
    std::fs::write(home.join("notes.txt"), "mine").unwrap();
    let o = install(&p, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("is not a Synergy Workbench install"),
        "{}",
        stderr(&o)
    );
    let o = install(&p, &["--uninstall"]);
    assert!(!o.status.success());
    assert_eq!(
        std::fs::read_to_string(home.join("notes.txt")).unwrap(),
        "mine"
    );

    std::fs::remove_dir_all(&home).unwrap();
    std::fs::create_dir_all(p.join("bin")).unwrap();
    std::fs::write(p.join("bin/synergy"), "#!/bin/sh\necho someone else's\n").unwrap();
    let o = install(&p, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("is not the workbench's launcher"),
        "{}",
        stderr(&o)
    );
    assert!(std::fs::read_to_string(p.join("bin/synergy"))
        .unwrap()
        .contains("someone else's"));
    // An unknown argument is refused with the usage.
    let o = install(&p, &["--prefx"]);
    assert!(
        !o.status.success() && stderr(&o).contains("unknown argument '--prefx'"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&p);
}
