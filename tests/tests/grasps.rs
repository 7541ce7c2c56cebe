//! The bundled datasets are physically real: every grasp holds when re-simulated from the
//! file alone, and the generator is deterministic.

use std::collections::BTreeMap;
use std::path::Path;

use synergy::dataset::{csv, numpy, LoadOptions};
use synergy_hands::grasp::GraspScene;
use synergy_tests::{repo_root, stderr, stdout, synergy};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn every_bundled_grasp_holds_when_resimulated() {
    for (file, n) in [("icub.csv", 536), ("shadow.csv", 438), ("inspire.csv", 400)] {
        let path = repo_root().join("data").join(file);
        let ds = csv::read(&path, &LoadOptions::default()).expect("bundled dataset is valid");
        assert_eq!(ds.len(), n, "{file}");
        let poses = ds.poses().expect("bundled datasets carry object poses");
        let mut scenes: BTreeMap<u8, GraspScene> = BTreeMap::new();
        let mut failures = Vec::new();
        for (i, pose) in poses.iter().enumerate() {
            let object = ds.labels()[i].object;
            let scene = scenes.entry(object).or_insert_with(|| {
                GraspScene::new(ds.hand(), synergy_hands::object(object).expect("object"))
                    .expect("scene")
            });
            let hold = scene.resimulate(ds.grasp(i), pose);
            if !hold.held() {
                failures.push(format!("row {i}: {hold:?}"));
            }
        }
        assert!(
            failures.is_empty(),
            "{file}: {} grasps no longer hold:\n{}",
            failures.len(),
            failures.join("\n")
        );
        // The NumPy pair beside it holds the same grasps.
        let pair = numpy::read(
            &repo_root().join("data").join(file.trim_end_matches(".csv")),
            &LoadOptions::default(),
        )
        .expect("bundled NumPy pair");
        assert_eq!(pair, ds, "{file}: CSV and NumPy pair differ");
    }
}

#[test]
fn generation_is_seeded_and_reports_what_it_kept() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b, c) = (
        dir.path().join("a.csv"),
        dir.path().join("b.csv"),
        dir.path().join("c.csv"),
    );
    for (out, seed) in [(&a, "5"), (&b, "5"), (&c, "6")] {
        let o = synergy([
            "data",
            "generate",
            "--hand",
            "shadow",
            "--count",
            "24",
            "--seed",
            seed,
            "--out",
            s(out),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(
            stdout(&o).contains("Shadow grasps") && stdout(&o).contains("% accepted"),
            "{}",
            stdout(&o)
        );
    }
    let read = |p: &Path| std::fs::read(p).expect("generated file");
    assert_eq!(read(&a), read(&b), "the same seed gave different grasps");
    assert_ne!(read(&a), read(&c), "another seed gave the same grasps");
    let o = synergy(["data", "check", s(&a)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("with object poses"));
    let o = synergy([
        "data",
        "generate",
        "--hand",
        "shadow",
        "--count",
        "4",
        "--out",
        s(&a),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("exists: pass --force"),
        "{}",
        stderr(&o)
    );
}
