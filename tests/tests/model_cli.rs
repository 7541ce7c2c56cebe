//! `synergy train / model info / encode / decode / reconstruct` on the fixtures, through the
//! real binary: training quality, determinism, checkpoints and their refusals.

use std::path::Path;

use synergy_tests::{fixture, stderr, stdout, synergy};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Train into `dir/name` with extra arguments; returns the parsed `--json` summary.
fn train(dir: &Path, name: &str, data: &str, extra: &[&str]) -> serde_json::Value {
    let out = dir.join(name);
    let mut args = vec![
        "train",
        "--data",
        data,
        "--out",
        s(&out),
        "--json",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let o = synergy(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "train {extra:?} failed:\n{}",
        stderr(&o)
    );
    serde_json::from_str(&stdout(&o)).expect("JSON summary")
}

#[test]
fn cvae_training_lowers_the_loss_and_reconstructs_well_below_the_variance() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = fixture("icub.csv");
    let v = train(
        dir.path(),
        "m",
        s(&icub),
        &[
            "--dz", "3", "--w-dz", "0.5", "--w-cz", "0.5", "--epochs", "800", "--seed", "1",
        ],
    );
    let first = &v["outcome"]["first_terms"];
    let last = &v["outcome"]["final_terms"];
    for term in ["mse", "dz", "cz", "total"] {
        let (a, b) = (
            first[term].as_f64().expect(term),
            last[term].as_f64().expect(term),
        );
        assert!(b < 0.5 * a, "{term}: first {a}, last {b}");
    }
    // KL starts near 0 (q ≈ the prior at initialisation) and rises as the codes come to carry
    // information; it stays small at this weight (6.7 nats measured with the summed
    // reconstruction term over 3 latent dimensions).
    let (kl0, kl) = (
        first["kl"].as_f64().expect("kl"),
        last["kl"].as_f64().expect("kl"),
    );
    assert!(
        kl0 < 1.0 && kl > kl0 && kl < 10.0,
        "KL first {kl0}, last {kl}"
    );
    let mse = v["reconstruction_mse_deg2"].as_f64().expect("mse");
    let var = v["data_variance_deg2"].as_f64().expect("variance");
    assert!(
        mse < 0.15 * var,
        "reconstruction MSE {mse} deg² vs data variance {var} deg²"
    );

    let info = synergy(["model", "info", "--json", s(&dir.path().join("m"))]);
    let m: serde_json::Value = serde_json::from_str(&stdout(&info)).expect("manifest JSON");
    assert_eq!(m["kind"], "cvae");
    assert_eq!(m["hand"], "icub");
    assert_eq!(m["sizes"]["dz"], 3);
    assert_eq!(m["sizes"]["c"], 8);
    assert_eq!(m["metric"]["name"], "euclidean");
    assert_eq!(
        m["metric"]["g"],
        serde_json::json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    );
    assert_eq!(m["loss_weights"]["dz"], 0.5);
    assert_eq!(m["training"]["seed"], 1);
    assert_eq!(m["dataset"]["n"], 40);
    assert_eq!(m["dataset"]["sha256"].as_str().map(str::len), Some(64));
    let text = stdout(&synergy(["model", "info", s(&dir.path().join("m"))]));
    assert!(
        text.contains("kind            cvae") && text.contains("G  ["),
        "{text}"
    );
}

#[test]
fn the_same_seed_gives_bit_identical_weights() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("shadow.csv");
    let args = [
        "--dz", "2", "--epochs", "60", "--batch", "16", "--w-dz", "1", "--seed", "9",
    ];
    train(dir.path(), "a", s(&data), &args);
    train(dir.path(), "b", s(&data), &args);
    let mut other = args;
    other[9] = "10";
    train(dir.path(), "c", s(&data), &other);
    let w =
        |n: &str| std::fs::read(dir.path().join(n).join("weights.safetensors")).expect("weights");
    assert_eq!(w("a"), w("b"), "same seed, different weights");
    assert_ne!(w("a"), w("c"), "another seed, same weights");
    // Every epoch's loss terms are kept beside the model, the same for the same seed.
    let loss =
        |n: &str| std::fs::read_to_string(dir.path().join(n).join("loss.csv")).expect("loss.csv");
    assert_eq!(loss("a").lines().count(), 61, "{}", loss("a"));
    assert!(loss("a").starts_with("epoch,mse,kl,dz,cz,total\n1,"));
    assert_eq!(loss("a"), loss("b"));
    assert!(dir.path().join("a/loss.png").exists());
}

#[test]
fn pca_at_full_rank_reconstructs_exactly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    let v = train(dir.path(), "p", s(&data), &["--model", "pca", "--dz", "9"]);
    assert!(v["reconstruction_mse_deg2"].as_f64().expect("mse") < 1e-18);
    let v = train(dir.path(), "p2", s(&data), &["--model", "pca", "--dz", "2"]);
    assert!(v["reconstruction_mse_deg2"].as_f64().expect("mse") > 1.0);
    let o = synergy([
        "train",
        "--data",
        s(&data),
        "--model",
        "pca",
        "--dz",
        "10",
        "--out",
        s(&dir.path().join("bad")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("PCA: PCA latent size must be 1..=9 (the data size), got 10"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn encode_decode_reconstruct_round_trip_through_saved_models() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    train(dir.path(), "m", s(&data), &["--dz", "2", "--epochs", "200"]);
    let model = dir.path().join("m");
    let codes = dir.path().join("codes.csv");
    let o = synergy([
        "encode",
        "--model",
        s(&model),
        "--data",
        s(&data),
        "--out",
        s(&codes),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&codes).expect("codes");
    assert!(text.starts_with("object,grasp,z1,z2,s1,s2\n"), "{text}");
    assert_eq!(text.lines().count(), 41);

    // decode(encode(x)) is the reconstruction, written twice by two commands.
    let decoded = dir.path().join("decoded.csv");
    let o = synergy([
        "decode",
        "--model",
        s(&model),
        "--codes",
        s(&codes),
        "--out",
        s(&decoded),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rec = dir.path().join("rec.csv");
    let o = synergy([
        "reconstruct",
        "--model",
        s(&model),
        "--data",
        s(&data),
        "--out",
        s(&rec),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(err["per_joint_deg2"].as_array().map(Vec::len), Some(9));
    let numbers = |p: &Path| -> Vec<f64> {
        std::fs::read_to_string(p)
            .expect("csv")
            .lines()
            .skip(1)
            .flat_map(|l| {
                l.split(',')
                    .skip(2)
                    .take(9)
                    .map(|v| v.parse::<f64>().expect("number"))
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (a, b) = (numbers(&decoded), numbers(&rec));
    assert_eq!(a.len(), 360);
    for (x, y) in a.iter().zip(&b) {
        // The codes file round-trips μ exactly; reconstruct clamps to the joint range.
        assert!(
            (x - y).abs() < 1e-9 || (*y == 0.0 || *y >= 90.0),
            "{x} vs {y}"
        );
    }
    // The reconstruction is itself a valid dataset.
    assert_eq!(synergy(["data", "check", s(&rec)]).status.code(), Some(0));
    // A model refuses another hand's data.
    let o = synergy([
        "encode",
        "--model",
        s(&model),
        "--data",
        s(&fixture("shadow.csv")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(
            "the model is for the icub hand (9 joints) but the dataset is shadow (21 joints)"
        ),
        "{}",
        stderr(&o)
    );
    // Codes of the wrong width are refused with the place.
    std::fs::write(&codes, "object,z1\n1,0.5\n").expect("write");
    let o = synergy(["decode", "--model", s(&model), "--codes", s(&codes)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o)
            .contains("codes.csv:1: the header has no 'z2' column (the model's latent size is 2)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn damaged_or_mismatched_checkpoints_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    train(dir.path(), "a", s(&data), &["--dz", "2", "--epochs", "20"]);
    train(
        dir.path(),
        "b",
        s(&data),
        &["--dz", "2", "--epochs", "20", "--seed", "5"],
    );
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let info = |d: &Path| synergy(["model", "info", s(d)]);
    assert_eq!(info(&a).status.code(), Some(0));

    // Truncated weights.
    let w = a.join("weights.safetensors");
    let bytes = std::fs::read(&w).expect("weights");
    std::fs::write(&w, &bytes[..bytes.len() / 2]).expect("truncate");
    let o = info(&a);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("weights.safetensors: the weights do not belong to this manifest"),
        "{}",
        stderr(&o)
    );
    // Weights of another model with the same shapes.
    std::fs::copy(b.join("weights.safetensors"), &w).expect("copy");
    assert!(stderr(&info(&a)).contains("do not belong to this manifest"));
    // A damaged manifest.
    std::fs::write(a.join("manifest.json"), "{ not json").expect("write");
    assert!(stderr(&info(&a)).contains("manifest.json: not a synergy model manifest"));
    // A manifest whose sizes do not fit its weights (hash recomputed so only shapes disagree).
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("manifest.json")).expect("manifest"))
            .expect("json");
    m["sizes"]["hidden"] = serde_json::json!([32, 64]);
    std::fs::write(b.join("manifest.json"), m.to_string()).expect("write");
    let o = info(&b);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o)
            .contains("tensor 'enc.in.x.w' has shape [9, 64], the manifest's sizes need [9, 32]"),
        "{}",
        stderr(&o)
    );
    // No model at all.
    assert!(stderr(&info(&dir.path().join("none"))).contains("cannot read the model manifest"));
    // Training refuses to overwrite without --force.
    let o = synergy(["train", "--data", s(&data), "--out", s(&b), "--epochs", "1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("already holds a model: pass --force"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_training_settings_are_refused_with_the_setting_named() {
    let data = fixture("icub.csv");
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("m");
    let cases: [(&[&str], &str); 7] = [
        (&["--dz", "0"], "latent size must be 1..=64, got 0"),
        (&["--lr", "0"], "learning rate must be positive, got 0"),
        (&["--batch", "1"], "batch size must be at least 2"),
        (
            &["--hidden", "64,0"],
            "hidden sizes must be one or more positive widths",
        ),
        (&["--w-dz=-1"], "w-dz must be a finite weight >= 0, got -1"),
        (&["--metric", "riemann"], "unknown metric 'riemann'"),
        (
            &["--early-stop", "10", "--min-gain", "1.5"],
            "min-gain must be a relative gain in 0..1, got 1.5",
        ),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["train", "--data", s(&data), "--out", s(&out)];
        args.extend_from_slice(extra);
        let o = synergy(&args);
        assert_eq!(o.status.code(), Some(1), "{extra:?}");
        assert!(stderr(&o).contains(expected), "{extra:?}: {}", stderr(&o));
        assert!(!out.exists(), "{extra:?} left files behind");
    }
}

#[test]
fn eval_writes_tables_for_every_algorithm() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("shadow.csv");
    train(dir.path(), "p", s(&data), &["--model", "pca", "--dz", "3"]);
    let model = dir.path().join("p");
    let o = synergy([
        "eval",
        "--model",
        s(&model),
        "--pairs",
        "12",
        "--seed",
        "4",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    for alg in [
        "real-neighbours",
        "latent-neighbours",
        "a-star",
        "interpolation",
        "geodesic",
    ] {
        let st = &v["smoothness"][alg];
        assert_eq!(st["count"], 12, "{alg}: {st}");
        assert!(
            st["min"].as_f64() <= st["median"].as_f64()
                && st["median"].as_f64() <= st["max"].as_f64()
        );
    }
    // A PCA decoder is linear: the straight latent line is the shortest decoded path, so
    // interpolation is never beaten by a greedy walk.
    let mean = |a: &str| v["smoothness"][a]["mean"].as_f64().expect("mean");
    assert!(mean("interpolation") <= mean("real-neighbours") + 1e-9);
    assert!(mean("interpolation") <= mean("a-star") + 1e-9);
    let eval_dir = model.join("eval");
    let csv = std::fs::read_to_string(eval_dir.join("smoothness.csv")).expect("smoothness.csv");
    assert!(
        csv.starts_with("algorithm,pairs,count,mean,median,std,min,max,unreachable,off_target,mean_on_target,end_to_end_mean,ratio_mean,"),
        "{csv}"
    );
    // Every reached pair's end-to-end smoothness is at least the direct distance (triangle
    // inequality), and the interpolation of a linear decoder is exactly on its line.
    for alg in ["a-star", "interpolation"] {
        let s = &v["summary"][alg];
        assert_eq!(s["pairs"], 12, "{s}");
        assert!(
            s["ratio"]["min"].as_f64().expect("ratio") >= 1.0 - 1e-9,
            "{s}"
        );
        let off = s["off_target"].as_u64().expect("count");
        let on = s["smoothness_on_target"]["count"].as_u64().unwrap_or(0);
        assert_eq!(on + off + s["unreachable"].as_u64().expect("u"), 12, "{s}");
    }
    assert_eq!(
        std::fs::read_to_string(eval_dir.join("pairs.csv"))
            .expect("pairs")
            .lines()
            .count(),
        1 + 12 * 5
    );
    assert!(std::fs::read_to_string(eval_dir.join("reconstruction.csv"))
        .expect("rec")
        .contains("THJ1,"));
    // The same seed gives the same pairs and numbers.
    let again = synergy([
        "eval",
        "--model",
        s(&model),
        "--pairs",
        "12",
        "--seed",
        "4",
        "--json",
    ]);
    assert_eq!(stdout(&again), stdout(&o));
    let o = synergy(["eval", "--model", s(&model), "--algorithms", "dijkstra"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown path algorithm 'dijkstra'"),
        "{}",
        stderr(&o)
    );
}

/// A KL weight of 5 on the per-element MSE drives μ to the prior: decode(μ, c) keeps nothing
/// of the within-object variance, and train, model info and eval all say COLLAPSED; the same
/// training with the default weight is not flagged (the control).
#[test]
fn a_collapsing_model_is_flagged_everywhere_and_a_healthy_one_is_not() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = synergy_tests::repo_root().join("data/icub.csv");
    for (name, kl, collapsed) in [("collapsed", "5", true), ("healthy", "0.001", false)] {
        let out = dir.path().join(name);
        let o = synergy([
            "train",
            "--data",
            s(&icub),
            "--out",
            s(&out),
            "--dz",
            "3",
            "--epochs",
            "300",
            "--w-kl",
            kl,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(
            stdout(&o).contains("COLLAPSED"),
            collapsed,
            "{}",
            stdout(&o)
        );
        let info = stdout(&synergy(["model", "info", s(&out)]));
        assert_eq!(info.contains("COLLAPSED"), collapsed, "{info}");
        assert!(info.contains("silhouette of μ"), "{info}");
        let o = synergy([
            "eval",
            "--model",
            s(&out),
            "--pairs",
            "4",
            "--algorithms",
            "interpolation",
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
        assert_eq!(v["collapse"]["collapsed"].as_bool(), Some(collapsed), "{v}");
        let kept = v["collapse"]["variance_kept"].as_f64().expect("share");
        let by_object = v["clustering"]["by_object"].as_f64().expect("silhouette");
        assert!((-1.0..=1.0).contains(&by_object), "{by_object}");
        assert!(
            if collapsed { kept < 0.05 } else { kept > 0.5 },
            "{name}: {kept}"
        );
    }
}

/// `--early-stop` stops on a plateau of the total loss, not at the patience: a run with
/// patience 30 goes well past epoch 30 and says it converged; with a cap too short for a
/// plateau (the control) it runs every epoch and says so.
#[test]
fn early_stop_ends_on_a_plateau_and_says_whether_it_converged() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = fixture("icub.csv");
    let run = |name: &str, epochs: &str| {
        let out = dir.path().join(name);
        let o = synergy([
            "train",
            "--data",
            s(&icub),
            "--out",
            s(&out),
            "--dz",
            "2",
            "--epochs",
            epochs,
            "--early-stop",
            "30",
            "--lr",
            "1e-2",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("manifest.json")).expect("manifest"),
        )
        .expect("JSON");
        (stdout(&o), m["outcome"].clone())
    };
    let (text, outcome) = run("plateau", "20000");
    let epochs = outcome["epochs_run"].as_u64().expect("epochs");
    assert!(epochs > 60 && epochs < 20000, "{outcome}");
    assert_eq!(outcome["stopped_early"], true);
    assert!(
        text.contains("converged: the total loss reached a plateau"),
        "{text}"
    );
    let (text, outcome) = run("capped", "25");
    assert_eq!(outcome["epochs_run"], 25);
    assert_eq!(outcome["stopped_early"], false);
    assert!(
        text.contains("not converged: the epoch cap came first"),
        "{text}"
    );
}

/// Run `synergy` with its address space capped at `limit_kb` (bash's `ulimit -v`).
fn synergy_capped(limit_kb: u64, args: &[&str]) -> std::process::Output {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -v {limit_kb} && exec '{}' {}",
            synergy_tests::synergy_bin().display(),
            quoted.join(" ")
        ))
        .stdin(std::process::Stdio::null())
        .output()
        .expect("bash runs")
}

#[test]
fn memory_stays_linear_in_the_grasps_without_pair_terms_and_bounded_with_them() {
    // 7 000 rows: an N × N f64 distance matrix alone is 392 MB, over the 200 MB cap, and the
    // training used to build it even with D_z off. With D_z on, full-batch pair terms would
    // take ~4.6 GB; steps are bounded mini-batches instead and fit in 1 GB.
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(fixture("icub.csv")).expect("fixture");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().expect("header");
    let rows: Vec<&str> = lines.collect();
    let mut big = String::from(header);
    for i in 0..7_000 {
        big.push('\n');
        big.push_str(rows[i % rows.len()]);
    }
    big.push('\n');
    let data = dir.path().join("big.csv");
    std::fs::write(&data, big).expect("write");
    let plain = dir.path().join("plain");
    let o = synergy_capped(
        200_000,
        &[
            "train",
            "--data",
            s(&data),
            "--out",
            s(&plain),
            "--epochs",
            "1",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let paired = dir.path().join("paired");
    let o = synergy_capped(
        1_000_000,
        &[
            "train",
            "--data",
            s(&data),
            "--out",
            s(&paired),
            "--epochs",
            "1",
            "--w-dz",
            "1",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("7000 grasps train in mini-batches of 2048"),
        "{}",
        stderr(&o)
    );
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(paired.join("manifest.json")).expect("manifest"),
    )
    .expect("json");
    assert_eq!(manifest["training"]["batch"], 2048);
    // The control: under a 40 MB cap the same training fails, so the cap really bites (the
    // program and its libraries take most of that; OSMesa is no longer among them).
    let o = synergy_capped(
        40_000,
        &[
            "train",
            "--data",
            s(&data),
            "--out",
            s(&dir.path().join("tiny")),
            "--epochs",
            "1",
        ],
    );
    assert_ne!(o.status.code(), Some(0), "a 40 MB cap should not be enough");
}

/// `train --holdout` keeps a stratified share of the grasps out of training and records the
/// split; `eval` measures reconstruction on both sides of it. The held-out grasps are
/// reconstructed worse than the trained ones (a real generalisation gap); without
/// `--holdout` (the negative control) nothing is held out and eval says nothing of it.
#[test]
fn a_held_out_split_is_recorded_and_measured() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    let held = train(
        dir.path(),
        "held",
        s(&data),
        &[
            "--dz",
            "3",
            "--epochs",
            "300",
            "--holdout",
            "0.25",
            "--split-seed",
            "4",
        ],
    );
    assert_eq!(held["holdout"]["fraction"], 0.25);
    assert_eq!(held["holdout"]["seed"], 4);
    let trained_mse = held["reconstruction_mse_deg2"].as_f64().expect("mse");
    let held_mse = held["held_out_reconstruction_mse_deg2"]
        .as_f64()
        .expect("held-out mse");
    assert!(
        held_mse > trained_mse,
        "held out {held_mse} vs trained {trained_mse}"
    );
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("held/manifest.json")).expect("manifest"),
    )
    .expect("JSON");
    assert_eq!(manifest["holdout"]["seed"], 4);
    let ev = |name: &str| -> serde_json::Value {
        let o = synergy([
            "eval",
            "--model",
            s(&dir.path().join(name)),
            "--pairs",
            "3",
            "--algorithms",
            "interpolation",
            "--json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        serde_json::from_str(&stdout(&o)).expect("JSON")
    };
    let e = ev("held");
    let h = &e["held_out"];
    let n = manifest["dataset"]["n"].as_u64().expect("n");
    let k = h["grasps"].as_u64().expect("held-out grasps");
    // A quarter of each object's grasps, rounded per object.
    assert!((k as f64 - 0.25 * n as f64).abs() <= 20.0, "{k} of {n}");
    assert!((h["training"]["mse_deg2"].as_f64().expect("mse") - trained_mse).abs() < 1e-9);
    assert!((h["held_out"]["mse_deg2"].as_f64().expect("mse") - held_mse).abs() < 1e-9);
    assert!(h["gap_deg2"].as_f64().expect("gap") > 0.0);
    let plain = train(
        dir.path(),
        "plain",
        s(&data),
        &["--dz", "3", "--epochs", "300"],
    );
    assert!(plain["holdout"].is_null());
    assert!(ev("plain").get("held_out").is_none());
    // A share out of range is refused with what is expected.
    let o = synergy([
        "train",
        "--data",
        s(&data),
        "--out",
        s(&dir.path().join("bad")),
        "--holdout",
        "0.95",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--holdout 0.95: expected a share of the grasps between 0 and 0.9"),
        "{}",
        stderr(&o)
    );
}

/// `train --validation` keeps a share of the trained grasps out of the gradient and stops on
/// their reconstruction error: the manifest records the share, the best epoch and its error
/// (equal to the lowest value of `loss.csv`'s validation column), the summary says which
/// epoch the model is, and the run ends `--early-stop` epochs after that best. Control: the
/// same run without it watches the training loss, has no best epoch and no column. Shares out
/// of range are refused with what is expected.
#[test]
fn validation_grasps_decide_when_to_stop_and_which_epoch_is_kept() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    let common = [
        "--dz",
        "2",
        "--epochs",
        "3000",
        "--lr",
        "1e-2",
        "--early-stop",
        "40",
        "--holdout",
        "0.2",
    ];
    let out = dir.path().join("validated");
    let mut args = vec!["train", "--data", s(&data), "--out", s(&out)];
    args.extend_from_slice(&common);
    args.extend(["--validation", "0.25"]);
    let o = synergy(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("manifest.json")).expect("manifest"),
    )
    .expect("JSON");
    assert_eq!(manifest["training"]["validation"], 0.25);
    let o = &manifest["outcome"];
    let best = o["best_epoch"].as_u64().expect("best epoch");
    assert_eq!(o["stopped_early"], true, "{o}");
    assert_eq!(o["epochs_run"].as_u64(), Some(best + 40), "{o}");
    let csv = std::fs::read_to_string(dir.path().join("validated/loss.csv")).expect("loss.csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("epoch,mse,kl,dz,cz,total,validation_mse_deg2")
    );
    let curve: Vec<f64> = lines
        .map(|l| {
            l.rsplit(',')
                .next()
                .expect("column")
                .parse()
                .expect("number")
        })
        .collect();
    let lowest = curve.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(o["validation_mse_deg2"].as_f64(), Some(lowest));
    assert_eq!(curve[best as usize - 1], lowest);
    // The summary in words.
    assert!(
        text.contains("converged: the validation error reached a plateau")
            && text.contains(&format!("the model is epoch {best}'s")),
        "{text}"
    );
    // Control: without --validation.
    let plain = train(dir.path(), "plain", s(&data), &common);
    assert!(plain["outcome"].get("best_epoch").is_none(), "{plain}");
    let csv = std::fs::read_to_string(dir.path().join("plain/loss.csv")).expect("loss.csv");
    assert!(csv.starts_with("epoch,mse,kl,dz,cz,total\n"), "{csv}");
    // A share that rounds to no grasp of any object says so and stops as without it.
    let out = dir.path().join("tiny");
    let o = synergy([
        "train",
        "--data",
        s(&data),
        "--out",
        s(&out),
        "--epochs",
        "5",
        "--validation",
        "0.01",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a validation share of 0.01 leaves no validation grasps"),
        "{}",
        stderr(&o)
    );
    assert!(!stdout(&o).contains("the model is epoch"), "{}", stdout(&o));
    for bad in ["0", "0.6", "x"] {
        let o = synergy([
            "train",
            "--data",
            s(&data),
            "--out",
            s(&dir.path().join("bad")),
            "--validation",
            bad,
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("expected a share of the trained grasps above 0 and at most 0.5"),
            "{}",
            stderr(&o)
        );
    }
}

/// `train --force` replaces a model folder whole, so it refuses one that also holds what the
/// model did not write (eval/ from `synergy eval`, a user's notes), naming them and keeping
/// them; a folder of model files alone (the negative control) is replaced.
#[test]
fn a_forced_train_keeps_what_is_not_the_models() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    let model = dir.path().join("m");
    let args = |force: bool| {
        let mut a = vec![
            "train",
            "--data",
            s(&data),
            "--out",
            s(&model),
            "--epochs",
            "20",
            "--quiet",
        ];
        if force {
            a.push("--force");
        }
        a
    };
    assert_eq!(synergy(args(false)).status.code(), Some(0));
    let o = synergy(args(true));
    assert_eq!(
        o.status.code(),
        Some(0),
        "model files alone: {}",
        stderr(&o)
    );
    let o = synergy([
        "eval",
        "--model",
        s(&model),
        "--pairs",
        "2",
        "--algorithms",
        "interpolation",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::write(model.join("notes.txt"), "mine").expect("write");
    let o = synergy(args(true));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("and it also holds eval/, notes.txt, which the model did not write"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(model.join("notes.txt")).expect("kept"),
        "mine"
    );
    assert!(model.join("eval/evaluation.json").is_file(), "eval/ kept");
}

/// `--joint-scale degrees` weighs each joint's error by its range: the thesis' w_KL = 5, which
/// collapses the latent on the [0, 1] scale (the control, as above), trains a healthy model;
/// the manifest records the scale, and the default writes nothing (keys stay as they were).
#[test]
fn the_thesis_kl_weight_collapses_on_the_unit_scale_but_not_in_degrees() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = synergy_tests::repo_root().join("data/icub.csv");
    for (scale, collapsed) in [("unit", true), ("degrees", false), ("radians", true)] {
        let out = dir.path().join(scale);
        let o = synergy([
            "train",
            "--data",
            s(&icub),
            "--out",
            s(&out),
            "--dz",
            "3",
            "--epochs",
            "300",
            "--w-kl",
            "5",
            "--joint-scale",
            scale,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(
            stdout(&o).contains("COLLAPSED"),
            collapsed,
            "{scale}: {}",
            stdout(&o)
        );
        let manifest: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("manifest.json")).expect("manifest"),
        )
        .expect("JSON");
        let recorded = &manifest["training"]["joint_scale"];
        if scale == "unit" {
            assert!(recorded.is_null(), "{recorded}");
        } else {
            assert_eq!(recorded.as_str(), Some(scale), "{manifest}");
        }
    }
    let o = synergy([
        "train",
        "--data",
        s(&icub),
        "--out",
        s(&dir.path().join("x")),
        "--joint-scale",
        "inches",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("unit, degrees, radians"),
        "{}",
        stderr(&o)
    );
}
