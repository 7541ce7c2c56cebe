//! The fault suite: `train` and `sweep` stopped at injected points (`SYNERGY_FAULT`, an abort
//! as a kill would stop them) leave the old result or the new one intact, never neither; two
//! writers of one folder are refused while the first holds it.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use synergy_tests::{fixture, stderr, stdout, synergy, synergy_bin};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn train_with(fault: Option<&str>, out: &Path, seed: &str, force: bool) -> Output {
    let mut cmd = Command::new(synergy_bin());
    cmd.args([
        "train",
        "--data",
        s(&fixture("icub.csv")),
        "--out",
        s(out),
        "--epochs",
        "20",
        "--seed",
        seed,
        "--quiet",
    ]);
    if force {
        cmd.arg("--force");
    }
    if let Some(f) = fault {
        cmd.env("SYNERGY_FAULT", f);
    }
    cmd.stdin(Stdio::null()).output().expect("synergy runs")
}

/// The model in `out`, checked as `model info` checks it: its training seed.
fn model_seed(out: &Path) -> Option<u64> {
    let o = synergy(["model", "info", s(out), "--json"]);
    if o.status.code() != Some(0) {
        return None;
    }
    let m: serde_json::Value = serde_json::from_str(&stdout(&o)).ok()?;
    m["training"]["seed"].as_u64()
}

#[test]
fn a_kill_during_a_forced_save_leaves_the_old_model_or_the_new_one() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("model");
    let o = train_with(None, &out, "1", false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(model_seed(&out), Some(1));
    // Killed after the new weights are written but before the folder is complete, and after
    // it is complete but before it is swapped in: the old model stays, whole.
    for point in ["train-saved", "folder-staged"] {
        let o = train_with(Some(point), &out, "2", true);
        assert_ne!(
            o.status.code(),
            Some(0),
            "{point}: the fault should stop it"
        );
        assert!(stderr(&o).contains(point), "{}", stderr(&o));
        assert_eq!(model_seed(&out), Some(1), "after a kill at {point}");
    }
    // Killed just after the swap: the new model is in place, whole.
    let o = train_with(Some("folder-swapped"), &out, "3", true);
    assert_ne!(o.status.code(), Some(0));
    assert_eq!(model_seed(&out), Some(3));
    // The next train cleans the leftovers and works; only the model and its lock remain.
    let o = train_with(None, &out, "4", true);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(model_seed(&out), Some(4));
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, vec![".model.lock".to_string(), "model".to_string()]);
}

#[test]
fn a_second_writer_of_one_folder_is_refused_with_the_first_ones_pid() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("model");
    let mut first = Command::new(synergy_bin())
        .args([
            "train",
            "--data",
            s(&fixture("icub.csv")),
            "--out",
            s(&out),
            "--epochs",
            "1000000",
            "--quiet",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let lock = dir.path().join(".model.lock");
    let pid = first.id().to_string();
    let started = Instant::now();
    while std::fs::read_to_string(&lock).unwrap_or_default() != pid {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the first train never took the lock"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let second = train_with(None, &out, "0", true);
    let _ = first.kill();
    let _ = first.wait();
    assert_ne!(second.status.code(), Some(0));
    let e = stderr(&second);
    assert!(
        e.contains("being written by another synergy process"),
        "{e}"
    );
    assert!(e.contains(&format!("pid {pid}")), "{e}");
    // Once the first is gone (killed: the kernel drops its lock), the folder is free again.
    let o = train_with(None, &out, "0", false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn an_unusable_out_is_refused_before_training() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A file where the parent folder should be: refused at once, not after training.
    let file = dir.path().join("plain-file");
    std::fs::write(&file, "x").expect("write");
    let started = Instant::now();
    let o = Command::new(synergy_bin())
        .args([
            "train",
            "--data",
            s(&fixture("icub.csv")),
            "--out",
            s(&file.join("model")),
            "--epochs",
            "1000000",
        ])
        .stdin(Stdio::null())
        .output()
        .expect("runs");
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("plain-file"), "{}", stderr(&o));
    // A million epochs would take many minutes; the refusal comes before the first.
    assert!(started.elapsed() < Duration::from_secs(60));
    // A folder with someone's files and no model is not replaced.
    let busy = dir.path().join("notes");
    std::fs::create_dir(&busy).expect("mkdir");
    std::fs::write(busy.join("thesis.tex"), "keep me").expect("write");
    let o = train_with(None, &busy, "0", true);
    assert_ne!(o.status.code(), Some(0));
    assert!(
        stderr(&o).contains("holds files but no model"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(busy.join("thesis.tex")).expect("kept"),
        "keep me"
    );
}

#[test]
fn a_sweep_killed_between_a_cells_model_and_its_result_resumes_to_the_same_results() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = |out: &Path, fault: Option<&str>| {
        let mut cmd = Command::new(synergy_bin());
        cmd.args([
            "sweep",
            // A fixture has too few grasps per object to hold a share out.
            "--holdout",
            "0",
            "--data",
            s(&fixture("icub.csv")),
            "--models",
            "pca,original",
            "--dz",
            "2",
            "--epochs",
            "10",
            "--jobs",
            "1",
            "--pairs",
            "4",
            "--out",
            s(out),
        ]);
        if let Some(f) = fault {
            cmd.env("SYNERGY_FAULT", f);
        }
        cmd.stdin(Stdio::null()).output().expect("runs")
    };
    let (killed, clean) = (dir.path().join("killed"), dir.path().join("clean"));
    let o = sweep(&killed, Some("sweep-cell-model"));
    assert_ne!(o.status.code(), Some(0), "the fault should stop it");
    assert!(!killed.join("results.csv").exists());
    let o = sweep(&killed, None);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = sweep(&clean, None);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Same numbers as an uninterrupted sweep (the seconds column aside).
    let rows = |p: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(p.join("results.csv")).expect("results");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        let drop = ["seconds", "dataset"];
        lines
            .map(|l| {
                l.split(',')
                    .zip(&header)
                    .filter(|(_, h)| !drop.contains(h))
                    .map(|(v, _)| v)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    };
    assert_eq!(rows(&killed), rows(&clean));
    assert_eq!(rows(&clean).len(), 2);
}

/// A render is written whole: killed after its frames are staged, the earlier render stays as
/// it was (all its frames, its sheet); the next render cleans the leftovers and replaces it.
/// A second render into a folder another one is writing is refused with the holder's pid.
#[test]
fn a_killed_render_leaves_the_earlier_render_whole() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("frames");
    let render = |steps: &str, fault: Option<&str>| {
        let mut cmd = std::process::Command::new(synergy_tests::synergy_bin());
        cmd.args([
            "render",
            "--data",
            "data/icub.csv",
            "--from-pair",
            "0,13",
            "--steps",
            steps,
            "--width",
            "64",
            "--height",
            "48",
            "--out",
        ])
        .arg(&out)
        .current_dir(synergy_tests::repo_root());
        if let Some(f) = fault {
            cmd.env("SYNERGY_FAULT", f);
        }
        cmd.output().expect("runs")
    };
    let frames = || -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&out)
            .expect("list")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let o = render("4", None);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let first = frames();
    let first_bytes = std::fs::read(out.join("frame_004.png")).expect("frame");
    let o = render("2", Some("folder-staged"));
    assert_ne!(o.status.code(), Some(0), "the fault should stop it");
    assert_eq!(frames(), first, "the earlier render, whole");
    assert_eq!(
        std::fs::read(out.join("frame_004.png")).expect("frame"),
        first_bytes
    );
    let o = render("2", None);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        frames(),
        [
            "frame_000.png",
            "frame_001.png",
            "frame_002.png",
            "sheet.png"
        ]
    );
    let mut beside: Vec<String> = std::fs::read_dir(dir.path())
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    beside.sort();
    assert_eq!(beside, [".frames.lock", "frames"], "no staging leftovers");

    // A writer holding the folder: a second render is refused, naming it.
    let lock = synergy::folder::FolderLock::acquire(&out).expect("lock");
    let o = render("2", None);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("pid {}", std::process::id())),
        "{}",
        stderr(&o)
    );
    drop(lock);
}
