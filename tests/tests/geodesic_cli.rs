//! The `geodesic` path algorithm through the real binary: `eval`, `simulate` and `render` on a
//! CVAE trained on the bundled iCub data, with negative controls (no iterations gives the
//! straight line back; a linear PCA decoder has nothing to shorten).

use std::path::Path;

use synergy_tests::{hand_pixels, repo_root, stderr, stdout, synergy};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn train(dir: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let out = dir.join(name);
    let data = repo_root().join("data/icub.csv");
    let mut args = vec![
        "train",
        "--data",
        s(&data),
        "--out",
        s(&out),
        "--quiet",
        "--dz",
        "3",
    ];
    args.extend_from_slice(extra);
    let o = synergy(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    out
}

fn eval(model: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "eval",
        "--model",
        s(model),
        "--out",
        s(out),
        "--pairs",
        "12",
        "--algorithms",
        "interpolation,geodesic",
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = synergy(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("JSON")
}

fn mean(v: &serde_json::Value, alg: &str) -> f64 {
    v["smoothness"][alg]["mean"].as_f64().expect("mean")
}

#[test]
fn geodesics_shorten_decoded_paths_and_run_everywhere_paths_do() {
    let dir = tempfile::tempdir().expect("tempdir");
    let model = train(dir.path(), "cvae", &["--epochs", "200"]);
    let v = eval(&model, &dir.path().join("ev"), &[]);
    let (line, geo) = (mean(&v, "interpolation"), mean(&v, "geodesic"));
    assert!(geo < line, "geodesic {geo} vs interpolation {line}");
    // Per pair: the energy never rises, the ends are interpolation's, and the report is there.
    let pairs = v["pairs"].as_array().expect("pairs");
    let of = |alg: &str| -> Vec<&serde_json::Value> {
        pairs.iter().filter(|p| p["algorithm"] == alg).collect()
    };
    let (lines, geos) = (of("interpolation"), of("geodesic"));
    assert_eq!((lines.len(), geos.len()), (12, 12));
    let mut moved = 0;
    for (l, g) in lines.iter().zip(&geos) {
        let r = &g["geodesic"];
        let (before, after) = (
            r["energy_before"].as_f64().expect("e0"),
            r["energy_after"].as_f64().expect("e1"),
        );
        assert!(after <= before, "{r}");
        assert!(
            (r["smoothness_before"].as_f64().expect("s0") - l["smoothness"].as_f64().expect("s"))
                .abs()
                < 1e-9,
            "the geodesic starts on interpolation's line: {r}"
        );
        for end in ["start_error_deg", "goal_error_deg"] {
            assert!(
                (g["ends"][end].as_f64().expect("end") - l["ends"][end].as_f64().expect("end"))
                    .abs()
                    < 1e-4,
                "{end} moved: {g}"
            );
        }
        moved += usize::from(r["iterations"].as_u64().expect("iterations") > 0);
    }
    assert!(moved >= 10, "only {moved} of 12 paths were optimised");
    let summary = &v["summary"]["geodesic"]["geodesic"];
    assert!(summary["energy_after"]["mean"].as_f64() < summary["energy_before"]["mean"].as_f64());
    // pairs.csv carries the optimisation's columns for the geodesic rows only.
    let csv = std::fs::read_to_string(dir.path().join("ev/pairs.csv")).expect("pairs.csv");
    assert!(csv
        .lines()
        .next()
        .expect("header")
        .ends_with("energy_before,energy_after,smoothness_before,iterations,converged"));
    assert!(csv
        .lines()
        .filter(|l| l.contains(",interpolation,"))
        .all(|l| l.ends_with(",,,,")));

    // Negative control: with no iterations the geodesic is the straight line, number for number.
    let v0 = eval(
        &model,
        &dir.path().join("ev0"),
        &["--geodesic-iterations", "0"],
    );
    assert!((mean(&v0, "geodesic") - mean(&v0, "interpolation")).abs() < 1e-12);

    // The table names what the optimisation did.
    let o = synergy([
        "eval",
        "--model",
        s(&model),
        "--out",
        s(&dir.path().join("ev1")),
        "--pairs",
        "6",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("  geodesic "), "{text}");
    assert!(text.contains("geodesic: curve energy "), "{text}");
    assert!(text.contains("of 6 converged"), "{text}");

    // Simulation replays the geodesic's decoded paths.
    let o = synergy([
        "simulate",
        "--pairs",
        "3",
        "--model",
        s(&model),
        "--algorithm",
        "geodesic",
        "--json",
    ]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    let sim: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(sim["pairs"].as_array().map(Vec::len), Some(3), "{sim}");
    assert!(sim["paths"]
        .as_str()
        .expect("paths")
        .starts_with("geodesic paths decoded by"));

    // Render draws it: one frame per target plus the start, showing the hand, and not the
    // same frames as the interpolation of the same pair (the paths differ).
    let pair = format!(
        "{},{}",
        pairs[0]["a"].as_u64().expect("a"),
        pairs[0]["b"].as_u64().expect("b")
    );
    let render = |alg: &str| {
        let out = dir.path().join(format!("render-{alg}"));
        let o = synergy([
            "render",
            "--from-pair",
            &pair,
            "--model",
            s(&model),
            "--algorithm",
            alg,
            "--steps",
            "5",
            "--width",
            "160",
            "--height",
            "120",
            "--out",
            s(&out),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        out
    };
    let (g, l) = (render("geodesic"), render("interpolation"));
    let (hand, w, h) = hand_pixels(&g.join("frame_003.png"));
    assert_eq!((w, h), (160, 120));
    assert!(hand > 100, "{hand} hand pixels");
    assert!(!g.join("frame_006.png").exists() && g.join("frame_005.png").exists());
    let bytes = |d: &Path| std::fs::read(d.join("frame_003.png")).expect("frame");
    assert_ne!(
        bytes(&g),
        bytes(&l),
        "geodesic and interpolation frames are identical"
    );
    // A pair of two objects is refused in words.
    let other = pairs
        .iter()
        .find(|p| p["object"] != pairs[0]["object"])
        .expect("pairs of two objects");
    let mixed = format!("{},{}", pairs[0]["a"], other["a"]);
    let o = synergy([
        "render",
        "--from-pair",
        &mixed,
        "--model",
        s(&model),
        "--algorithm",
        "geodesic",
        "--out",
        s(&dir.path().join("bad")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("hold different objects"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn under_pca_the_geodesic_is_the_straight_line() {
    // PCA decodes linearly, so the straight latent line already has the least energy: the
    // geodesic must come back unchanged (to rounding).
    let dir = tempfile::tempdir().expect("tempdir");
    let model = train(dir.path(), "pca", &["--model", "pca"]);
    let v = eval(
        &model,
        &dir.path().join("ev"),
        &["--geodesic-data-weight", "0"],
    );
    let (line, geo) = (mean(&v, "interpolation"), mean(&v, "geodesic"));
    assert!((geo - line).abs() <= 1e-6 * line, "{geo} vs {line}");
}

#[test]
fn bad_geodesic_settings_are_refused_with_what_was_expected() {
    for (flag, value, expected) in [
        (
            "--geodesic-tolerance",
            "2",
            "expected a relative improvement between 0 and 1 (e.g. 1e-4); got '2'",
        ),
        (
            "--geodesic-tolerance",
            "0",
            "expected a relative improvement between 0 and 1 (e.g. 1e-4); got '0'",
        ),
        (
            "--geodesic-data-weight",
            "-1",
            "expected a weight of 0 or more; got '-1'",
        ),
        (
            "--geodesic-data-weight",
            "inf",
            "expected a weight of 0 or more; got 'inf'",
        ),
        ("--geodesic-init", "spline", "invalid value 'spline'"),
    ] {
        let o = synergy(["eval", "--model", "no-such-model", flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        assert!(
            stderr(&o).contains(expected),
            "{flag} {value}: {}",
            stderr(&o)
        );
    }
    // Negative control: good values pass the flags and stop at the missing model instead.
    let o = synergy([
        "eval",
        "--model",
        "no-such-model",
        "--geodesic-tolerance",
        "1e-6",
        "--geodesic-data-weight",
        "0.5",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("no-such-model"), "{}", stderr(&o));
}
