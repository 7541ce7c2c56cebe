//! A hand is a file: a copied hand file under a new name is a new hand, found on
//! `$SYNERGY_HAND_PATH`, that every job runs on with no rebuild.

use std::path::Path;
use std::process::{Command, Output};

use synergy_tests::{repo_root, stderr, stdout, synergy_bin};

/// `synergy` with the hand search path set to `hands` (or unset).
fn run(hands: Option<&Path>, args: &[&str]) -> Output {
    let mut cmd = Command::new(synergy_bin());
    cmd.args(args)
        .current_dir(repo_root())
        .stdin(std::process::Stdio::null())
        .env_remove("SYNERGY_HAND_PATH");
    if let Some(h) = hands {
        cmd.env("SYNERGY_HAND_PATH", h);
    }
    cmd.output().expect("synergy runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn a_copied_hand_file_runs_generate_train_eval_simulate_render_with_no_rebuild() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let hands = tmp.path().join("hands");
    let bundled = repo_root().join("hands/files");
    // The Inspire hand's file as `myhand.toml`, its columns renamed so that datasets of it are
    // told from the Inspire's by their header. Its model is found under `deps:`, so the file
    // alone is the hand.
    let mut text = std::fs::read_to_string(bundled.join("inspire.toml")).expect("inspire.toml");
    for col in [
        "little",
        "ring",
        "middle",
        "index",
        "thumb_bend",
        "thumb_rotation",
    ] {
        let (from, to) = (format!("name = \"{col}\""), format!("name = \"my_{col}\""));
        assert!(text.contains(&from), "{from}");
        text = text.replace(&from, &to);
    }
    text = text.replace("name = \"Inspire\"", "name = \"My hand\"");
    std::fs::create_dir_all(&hands).expect("mkdir");
    std::fs::write(hands.join("myhand.toml"), text).expect("write");

    // The negative control: without the search path the hand does not exist.
    let data = tmp.path().join("my.csv");
    let gen = [
        "data",
        "generate",
        "--hand",
        "myhand",
        "--count",
        "60",
        "--seed",
        "1",
        "--out",
        s(&data),
    ];
    let o = run(None, &gen);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("unknown hand 'myhand': expected one of icub, inspire, shadow"),
        "{}",
        stderr(&o)
    );

    let h = Some(hands.as_path());
    let o = run(h, &["hands", "list"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o)
            .lines()
            .any(|l| l.trim_start().starts_with("myhand ") && l.contains("My hand")),
        "{}",
        stdout(&o)
    );
    let o = run(h, &["hands", "check", "myhand"]);
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));

    let o = run(h, &gen);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&data).expect("dataset");
    assert!(
        csv.starts_with("object,grasp,my_little,my_ring,my_middle,my_index,my_thumb_bend,"),
        "{}",
        &csv[..80]
    );
    assert_eq!(csv.lines().count(), 61, "60 grasps and the header");

    let model = tmp.path().join("model");
    let o = run(
        h,
        &[
            "train",
            "--data",
            s(&data),
            "--out",
            s(&model),
            "--dz",
            "2",
            "--epochs",
            "30",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(
        h,
        &[
            "eval",
            "--model",
            s(&model),
            "--data",
            s(&data),
            "--pairs",
            "4",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(
        h,
        &[
            "simulate",
            "--data",
            s(&data),
            "--pairs",
            "2",
            "--seed",
            "1",
            "--json",
        ],
    );
    // Judged replays (a failed regrasp exits 1, a broken run 2).
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["pairs"].as_array().map(Vec::len), Some(2), "{v}");

    let frames = tmp.path().join("frames");
    let o = run(
        h,
        &[
            "render",
            "--data",
            s(&data),
            "--grasp",
            "0",
            "--out",
            s(&frames),
            "--width",
            "160",
            "--height",
            "120",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(frames.join("frame_000.png")).expect("a frame");
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 2000,
        "{} bytes",
        png.len()
    );
}

#[test]
fn a_broken_hand_file_is_reported_and_the_others_stay_usable() {
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::write(
        tmp.path().join("broken.toml"),
        "name = \"Broken\"\nlicence = \"x\"\nsource = \"x\"\ncoupling = \"x\"\n[model]\nroot = 3\n",
    )
    .expect("write");
    let o = run(Some(tmp.path()), &["hands", "list"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("icub") && out.contains("shadow"), "{out}");
    assert!(
        out.contains(&format!(
            "not loaded: {}:6: invalid type: integer `3`, expected a string",
            tmp.path().join("broken.toml").display()
        )),
        "{out}"
    );
    let o = run(Some(tmp.path()), &["hands", "check"]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
}

#[test]
fn search_path_problems_are_named() {
    let tmp = tempfile::tempdir().expect("tempdir");
    // --hands needs a folder; refused before anything runs.
    let missing = tmp.path().join("no-such");
    let o = run(None, &["--hands", s(&missing), "hands", "list"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "error: --hands: {}: not a folder of hand files",
            missing.display()
        )),
        "{}",
        stderr(&o)
    );
    // A second file of a bundled id is ignored and said so; a folder of the variable that
    // cannot be read is listed too.
    let dup = tmp.path().join("dup");
    std::fs::create_dir_all(&dup).expect("mkdir");
    std::fs::copy(
        repo_root().join("hands/files/shadow.toml"),
        dup.join("icub.toml"),
    )
    .expect("copy");
    let path = std::env::join_paths([dup.clone(), missing.clone()]).expect("path");
    let o = Command::new(synergy_bin())
        .args(["hands", "list"])
        .env("SYNERGY_HAND_PATH", path)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains(&format!(
            "not loaded: {}:1: hand 'icub' is defined already by",
            dup.join("icub.toml").display()
        )),
        "{out}"
    );
    assert!(
        out.contains(&format!(
            "not loaded: {}:1: cannot read the folder",
            missing.display()
        )),
        "{out}"
    );
    assert!(
        out.lines()
            .any(|l| l.trim_start().starts_with("icub ") && l.contains("bundled")),
        "the bundled iCub is kept: {out}"
    );
}
