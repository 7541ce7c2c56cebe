//! `synergy sample` through the real binary, in real MuJoCo scenes: the generative test ranks
//! its own reference rows and a barely trained model apart from a converged one.

use std::path::Path;

use synergy_tests::{stderr, stdout, synergy};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn sample(model: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["sample", "--model", s(model), "--per-object", "8", "--json"];
    args.extend_from_slice(extra);
    let o = synergy(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("postures held to the test"),
        "progress: {}",
        stderr(&o)
    );
    serde_json::from_str(&stdout(&o)).expect("JSON report")
}

fn source<'a>(r: &'a serde_json::Value, prefix: &str) -> &'a serde_json::Value {
    r["sources"]
        .as_array()
        .expect("sources")
        .iter()
        .find(|x| x["name"].as_str().is_some_and(|n| n.starts_with(prefix)))
        .unwrap_or_else(|| panic!("no {prefix} row in {r}"))
}

fn ci(v: &serde_json::Value) -> (f64, f64) {
    (
        v["valid_ci"][0].as_f64().expect("a number"),
        v["valid_ci"][1].as_f64().expect("a number"),
    )
}

fn share(v: &serde_json::Value) -> f64 {
    v["valid"].as_f64().expect("a number") / v["tested"].as_f64().expect("a number")
}

/// The floor (uniform random postures) lies far below the ceiling (held-out grasps), their
/// Wilson intervals apart; a model stopped after 20 epochs holds far fewer of its samples than
/// a converged one (the negative control of the model row: the test is not a constant).
#[test]
fn the_sample_test_ranks_floors_ceiling_and_training_apart() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = synergy_tests::repo_root().join("data/icub.csv");
    let mut reports = Vec::new();
    for epochs in ["20", "1500"] {
        let out = dir.path().join(format!("e{epochs}"));
        let o = synergy([
            "train",
            "--data",
            s(&icub),
            "--out",
            s(&out),
            "--dz",
            "5",
            "--epochs",
            epochs,
            "--early-stop",
            "200",
            "--holdout",
            "0.2",
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let sheet = dir.path().join(format!("sheet-{epochs}.png"));
        reports.push(sample(&out, &["--sheet", s(&sheet)]));
    }
    // The converged model's sheet: a tile per object with a held sample, the hand in each
    // (checked by its colour, not by the file's existence alone).
    let (hand, w, h) = synergy_tests::hand_pixels(&dir.path().join("sheet-1500.png"));
    assert!(w >= 320 * 4 && h >= 240 * 4, "{w}×{h}: a tile per object");
    assert!(
        hand > (w * h / 50) as usize,
        "{hand} hand pixels of {}",
        w * h
    );
    let (short, converged) = (&reports[0], &reports[1]);
    let ceiling = ci(source(converged, "ref: held-out"));
    let floor = ci(source(converged, "ref: uniform"));
    assert!(
        floor.1 < ceiling.0,
        "floor {floor:?} against ceiling {ceiling:?}"
    );
    let (a, b) = (
        share(source(short, "model")),
        share(source(converged, "model")),
    );
    assert!(b - a > 0.15, "20 epochs {a:.2}, converged {b:.2}");
    // The references do not depend on the model: the same rows from both reports.
    assert_eq!(
        source(short, "ref: uniform"),
        source(converged, "ref: uniform")
    );
    // The paired comparison of the two reference extremes says so.
    let verdict = converged["comparisons"]
        .as_array()
        .expect("comparisons")
        .iter()
        .find(|c| {
            c["first"]
                .as_str()
                .expect("a name")
                .starts_with("ref: held-out")
                && c["second"]
                    .as_str()
                    .expect("a name")
                    .starts_with("ref: uniform")
        })
        .expect("ceiling against floor");
    assert_eq!(verdict["verdict"], "better", "{verdict}");
}

/// A model trained on every grasp has no held-out ceiling: refused, with the fix named.
#[test]
fn a_model_without_a_split_is_refused_with_the_fix() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("m");
    let fixture = synergy_tests::fixture("icub.csv");
    let o = synergy([
        "train",
        "--data",
        s(&fixture),
        "--out",
        s(&out),
        "--epochs",
        "2",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = synergy(["sample", "--model", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("train with --holdout SHARE"),
        "{}",
        stderr(&o)
    );
}
