//! `examples/python/`: a model folder read from Python (numpy only) decodes codes to the same
//! grasps as `synergy decode`, for a CVAE and a PCA model.
//!
//! numpy comes from `.deps/python` (fetched by `scripts/setup`, step 6) or the system's
//! Python; without either the test says it is skipped and why.

use std::path::{Path, PathBuf};
use std::process::Command;

use synergy_tests::{repo_root, stderr, stdout, synergy};

/// `python3` with numpy importable (and the PYTHONPATH that makes it so), or why not.
fn python_with_numpy() -> Result<Option<PathBuf>, String> {
    let deps = repo_root().join(".deps/python");
    for path in [Some(deps), None] {
        let mut cmd = Command::new("python3");
        cmd.args(["-c", "import numpy"]);
        if let Some(p) = &path {
            if !p.is_dir() {
                continue;
            }
            cmd.env("PYTHONPATH", p);
        }
        match cmd.output() {
            Ok(o) if o.status.success() => return Ok(path),
            Ok(_) => {}
            Err(e) => return Err(format!("python3 cannot run: {e}")),
        }
    }
    Err("numpy is not importable (scripts/setup could not fetch it into .deps/python)".into())
}

/// A CSV of numbers after its header, row by row.
fn numbers(text: &str) -> (String, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let head = lines.next().expect("a header").to_string();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(|c| c.parse::<f64>().expect(c)).collect())
        .collect();
    (head, rows)
}

fn run_ok(args: &[&str]) -> String {
    let o = synergy(args);
    assert!(o.status.success(), "synergy {args:?}: {}", stderr(&o));
    stdout(&o)
}

fn python_decode(pythonpath: &Option<PathBuf>, model: &Path, codes: &Path) -> String {
    let mut cmd = Command::new("python3");
    cmd.arg(repo_root().join("examples/python/decode.py"))
        .arg(model)
        .arg(codes);
    if let Some(p) = pythonpath {
        cmd.env("PYTHONPATH", p);
    }
    let o = cmd.output().expect("python3 runs");
    assert!(
        o.status.success(),
        "decode.py: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("decode.py prints UTF-8")
}

/// The largest difference of the joint columns, in degrees and as a share of each joint's
/// range (the spans of the model's manifest), between two decodes with the same header.
fn largest_difference(a: &str, b: &str, spans: &[f64]) -> (f64, f64) {
    let ((ha, ra), (hb, rb)) = (numbers(a), numbers(b));
    assert_eq!(ha, hb, "the same columns");
    assert_eq!(ra.len(), rb.len(), "the same rows");
    let labels = ha.split(',').count() - spans.len();
    let (mut deg, mut unit) = (0.0f64, 0.0f64);
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(
            x[..labels],
            y[..labels],
            "the same object (and grasp) labels"
        );
        for (j, span) in spans.iter().enumerate() {
            let d = (x[labels + j] - y[labels + j]).abs();
            deg = deg.max(d);
            unit = unit.max(d / span);
        }
    }
    (deg, unit)
}

#[test]
fn the_python_example_decodes_codes_as_synergy_decode_does() {
    let pythonpath = match python_with_numpy() {
        Ok(p) => p,
        Err(why) => {
            eprintln!("SKIPPED the Python example's test: {why}");
            return;
        }
    };
    let dir = std::env::temp_dir().join(format!("synergy-python-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let data = repo_root()
        .join("data/shadow.csv")
        .to_string_lossy()
        .into_owned();
    let train = |kind: &str, seed: &str, out: &str| {
        run_ok(&[
            "train", "--data", &data, "--model", kind, "--dz", "3", "--epochs", "40", "--seed",
            seed, "--out", out,
        ])
    };
    train("cvae", "0", &path("cvae"));
    train("cvae", "1", &path("cvae-seed1"));
    train("pca", "0", &path("pca"));

    for model in ["cvae", "pca"] {
        let codes = run_ok(&["encode", "--model", &path(model), "--data", &data]);
        std::fs::write(dir.join(format!("{model}-codes.csv")), &codes).unwrap();
        // The same codes without the grasp and σ columns, which decode does not need.
        let bare: String = codes
            .lines()
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                format!("{},{}\n", c[0], c[2..5].join(","))
            })
            .collect();
        std::fs::write(dir.join(format!("{model}-bare.csv")), bare).unwrap();
        let manifest: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(model).join("manifest.json")).unwrap(),
        )
        .unwrap();
        let spans: Vec<f64> = manifest["scale_span_deg"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(spans.len(), 21);

        for codes in [format!("{model}-codes.csv"), format!("{model}-bare.csv")] {
            let codes = dir.join(codes);
            let ours = run_ok(&[
                "decode",
                "--model",
                &path(model),
                "--codes",
                &codes.to_string_lossy(),
            ]);
            let theirs = python_decode(&pythonpath, &dir.join(model), &codes);
            let (deg, unit) = largest_difference(&ours, &theirs, &spans);
            // The CVAE computes in f32, whose resolution at a 180° joint's far end is 1.1e-5°:
            // hence 1e-5 of each joint's range, and 1e-4° in degrees.
            assert!(
                unit <= 1e-5 && deg <= 1e-4,
                "{model} {}: largest difference {deg}° ({unit} of a range)",
                codes.display()
            );
        }
    }

    // The negative control: another seed's decoder, on the same codes, is told apart.
    let codes = dir.join("cvae-codes.csv");
    let ours = run_ok(&[
        "decode",
        "--model",
        &path("cvae"),
        "--codes",
        &codes.to_string_lossy(),
    ]);
    let other = python_decode(&pythonpath, &dir.join("cvae-seed1"), &codes);
    let spans = vec![1.0; 21];
    let (deg, _) = largest_difference(&ours, &other, &spans);
    assert!(deg > 1.0, "another model's decode differs by only {deg}°");
    let _ = std::fs::remove_dir_all(&dir);
}
