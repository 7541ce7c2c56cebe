//! `synergy sweep` on the fixtures: the grid's tables, a failing cell that does not stop the
//! rest, and resuming without retraining finished cells.

use std::path::Path;

use synergy_tests::{fixture, repo_root, stderr, stdout, synergy};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The folder of the cell whose id is `id` (the folder adds the start of the cell's key).
fn cell_dir(out: &Path, id: &str) -> std::path::PathBuf {
    let found: Vec<_> = std::fs::read_dir(out.join("cells"))
        .expect("cells")
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&format!("{id}-")))
        })
        .collect();
    assert_eq!(found.len(), 1, "{id}: {found:?}");
    found[0].clone()
}

#[test]
fn a_sweep_writes_its_tables_records_failures_and_resumes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("sweep");
    let (icub, shadow) = (fixture("icub.csv"), fixture("shadow.csv"));
    // d_z = 10 is beyond the iCub's 9 joints: its PCA cell fails, everything else runs.
    let args = [
        "sweep",
        // A fixture has too few grasps per object to hold a share out.
        "--holdout",
        "0",
        "--data",
        s(&icub),
        "--data",
        s(&shadow),
        "--models",
        "pca,original,metric3-nearest-neighbour",
        "--dz",
        "2,10",
        "--epochs",
        "30",
        "--pairs",
        "6",
        "--jobs",
        "2",
        "--out",
        s(&out),
    ];
    let o = synergy(args);
    assert_eq!(
        o.status.code(),
        Some(1),
        "a failed cell makes the sweep exit 1:\n{}",
        stderr(&o)
    );
    let err = stderr(&o);
    assert!(err.contains("sweep: 12 cells on 2 workers"), "{err}");
    assert!(
        err.contains("icub pca d_z=10 kl=0.001 seed 0: FAILED: PCA: PCA latent size must be 1..=9"),
        "{err}"
    );
    assert!(stdout(&o).contains("12 cells (1 failed)"), "{}", stdout(&o));

    let results = std::fs::read_to_string(out.join("results.csv")).expect("results.csv");
    let lines: Vec<&str> = results.lines().collect();
    assert_eq!(lines.len(), 13, "{results}");
    assert!(lines[0].starts_with(
        "hand,dataset,model,dz,kl,seed,status,epochs_run,converged,reconstruction_mse_deg2,variance_kept,collapsed,silhouette_object,silhouette_grasp_type,pairs,smoothness_real-neighbours"
    ));
    let width = lines[0].split(',').count();
    for l in &lines {
        assert_eq!(
            l.split(',').count(),
            width,
            "a row without the header's columns: {l}"
        );
    }
    for col in [
        "unreachable_a-star",
        "off_target_a-star",
        "smoothness_on_target_interpolation",
    ] {
        assert!(lines[0].split(',').any(|h| h == col), "{col}: {}", lines[0]);
    }
    assert_eq!(lines.iter().filter(|l| l.contains(",failed,")).count(), 1);
    let rec = std::fs::read_to_string(out.join("reconstruction_shadow_kl0.001.csv"))
        .expect("figure table");
    assert_eq!(
        rec.lines().next(),
        Some("dz,pca,original,metric3-nearest-neighbour")
    );
    assert_eq!(rec.lines().count(), 3);
    assert!(out.join("smoothness_icub_a-star_kl0.001.csv").exists());
    let cell = cell_dir(&out, "shadow-original-dz2-kl0.001-s0");
    assert!(
        cell.join("model").join("manifest.json").exists() && cell.join("evaluation.json").exists()
    );

    // The report: every figure as a plot and a table, the failed cell listed.
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(
        report.contains("## Figure 1: icub, reconstruction MSE (deg²) against d_z"),
        "{report}"
    );
    assert_eq!(
        report.matches("## Figure ").count(),
        44,
        "2 hands × (reconstruction + variance kept + 2 silhouettes + 5 algorithms × (all, on target, left out) + 3 models' smoothness)"
    );
    assert!(report.contains("## Collapse diagnostics"), "{report}");
    // How the trainings ended: 30 epochs is too short for a plateau of patience 200.
    assert!(
        report.contains("Training: 0 of 8 CVAE cells stopped on their plateau, 8 ran to the epoch cap; epochs run: median 30, 30 to 30. At the cap: `icub-original-dz2-kl0.001-s0-"),
        "{report}"
    );
    assert!(out.join("model_original_shadow_kl0.001.png").exists());
    assert!(
        report.contains("- `icub-pca-dz10-kl0.001-s0-")
            && report.contains("`: PCA: PCA latent size must be 1..=9"),
        "{report}"
    );
    let png = out.join("smoothness_a-star_shadow_kl0.001.png");
    let img = image::open(&png).expect("plot").to_rgb8();
    let blue = img.pixels().filter(|p| p.0 == [31, 119, 180]).count();
    assert!(blue > 200, "the first series is drawn: {blue} pixels");
    let o = synergy(["report", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("shadow, KL weight 0.001: mean accumulated smoothness, a-star (deg)"),
        "{}",
        stdout(&o)
    );
    let o = synergy(["report", s(dir.path())]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("results.json: cannot read the sweep results"),
        "{}",
        stderr(&o)
    );

    // Resume: finished cells are skipped (their files untouched), the failed one runs again.
    let before = std::fs::metadata(cell.join("cell.json"))
        .and_then(|m| m.modified())
        .expect("mtime");
    // An interrupted cell (no cell.json) is run again too.
    let half = cell_dir(&out, "icub-original-dz2-kl0.001-s0");
    std::fs::remove_file(half.join("cell.json")).expect("remove");
    let o = synergy(args);
    let err = stderr(&o);
    assert_eq!(err.matches("already done").count(), 10, "{err}");
    assert!(
        err.contains("icub original d_z=2 kl=0.001 seed 0: MSE"),
        "{err}"
    );
    assert!(
        err.contains("icub pca d_z=10 kl=0.001 seed 0: FAILED"),
        "{err}"
    );
    let after = std::fs::metadata(cell.join("cell.json"))
        .and_then(|m| m.modified())
        .expect("mtime");
    assert_eq!(before, after, "a finished cell was redone");
    // Numbers are identical (the re-run cell is deterministic); only its wall time differs.
    let without_time = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                let n = f.len();
                f.remove(n - 2);
                f.join(",")
            })
            .collect()
    };
    let again = std::fs::read_to_string(out.join("results.csv")).expect("results");
    assert_eq!(
        without_time(&again),
        without_time(&results),
        "resumed results differ"
    );
}

/// `--seeds` trains every CVAE cell once per seed (PCA once); the tables show mean ± std over
/// the seeds and the figure CSVs a `_std` column. The pairs are the same for every seed. With
/// one seed (the control) there is no ± and no `_std` column.
#[test]
fn seeds_train_each_cell_per_seed_and_tables_show_their_spread() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = fixture("icub.csv");
    let run = |out: &Path, seeds: &str| {
        let o = synergy([
            "sweep",
            // A fixture has too few grasps per object to hold a share out.
            "--holdout",
            "0",
            "--data",
            s(&icub),
            "--models",
            "pca,original",
            "--dz",
            "2",
            "--epochs",
            "40",
            "--pairs",
            "4",
            "--jobs",
            "2",
            "--seeds",
            seeds,
            "--out",
            s(out),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        o
    };
    let three = dir.path().join("three");
    let o = run(&three, "0,1,2");
    assert!(stderr(&o).contains("sweep: 4 cells"), "{}", stderr(&o));
    let results = std::fs::read_to_string(three.join("results.csv")).expect("results");
    assert_eq!(results.lines().count(), 1 + 4, "{results}");
    let rec = std::fs::read_to_string(three.join("reconstruction_icub_kl0.001.csv")).expect("csv");
    assert_eq!(
        rec.lines().next(),
        Some("dz,pca,pca_std,original,original_std")
    );
    let row: Vec<f64> = rec
        .lines()
        .nth(1)
        .expect("row")
        .split(',')
        .map(|v| v.parse().expect("number"))
        .collect();
    // PCA is deterministic and trained once: no spread; three CVAE seeds differ.
    assert_eq!(row[2], 0.0);
    assert!(row[4] > 0.0, "{rec}");
    assert!(stdout(&o).contains(" ± "), "{}", stdout(&o));
    let report = std::fs::read_to_string(three.join("report.md")).expect("report");
    assert!(report.contains(" ± "), "{report}");
    assert!(cell_dir(&three, "icub-original-dz2-kl0.001-s2")
        .join("model")
        .exists());
    let pairs = std::fs::read_to_string(three.join("pairs_icub.csv")).expect("pairs");
    assert_eq!(pairs.lines().filter(|l| !l.starts_with('#')).count(), 1 + 4);

    let one = dir.path().join("one");
    let o = run(&one, "0");
    let rec = std::fs::read_to_string(one.join("reconstruction_icub_kl0.001.csv")).expect("csv");
    assert_eq!(rec.lines().next(), Some("dz,pca,original"));
    assert!(!stdout(&o).contains(" ± "), "{}", stdout(&o));
}

/// A cell is reused only when everything that determines it is the same: rerunning a folder
/// with other epochs retrains every CVAE cell (PCA, which has no epochs, is reused), and two
/// datasets of one hand get their own cells and rows.
#[test]
fn resume_never_reuses_a_cell_whose_settings_or_data_changed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("sweep");
    let icub = fixture("icub.csv");
    let run = |data: &[&Path], epochs: &str| {
        let mut args = vec!["sweep".to_string()];
        args.extend(["--holdout".to_string(), "0".to_string()]);
        for d in data {
            args.extend(["--data".to_string(), s(d).to_string()]);
        }
        args.extend(
            [
                "--models",
                "pca,original",
                "--dz",
                "2",
                "--epochs",
                epochs,
                "--pairs",
                "4",
                "--jobs",
                "2",
                "--out",
                s(&out),
            ]
            .map(String::from),
        );
        let o = synergy(args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        stderr(&o)
    };
    run(&[&icub], "20");
    let err = run(&[&icub], "20");
    assert_eq!(err.matches("already done").count(), 2, "{err}");
    let err = run(&[&icub], "30");
    assert_eq!(
        err.matches("already done").count(),
        1,
        "only PCA is reused: {err}"
    );
    assert!(
        err.contains("icub original d_z=2 kl=0.001 seed 0: MSE"),
        "{err}"
    );

    // Another dataset of the same hand: a third of the rows left out.
    let text = std::fs::read_to_string(&icub).expect("fixture");
    let other = dir.path().join("other.csv");
    let kept: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(k, _)| *k == 0 || k % 3 != 0)
        .map(|(_, l)| l)
        .collect();
    std::fs::write(&other, kept.join("\n") + "\n").expect("write");
    let err = run(&[&icub, &other], "30");
    assert_eq!(err.matches("already done").count(), 2, "{err}");
    let results = std::fs::read_to_string(out.join("results.csv")).expect("results");
    let rows: Vec<&str> = results.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "{results}");
    assert_eq!(
        rows.iter().filter(|r| r.contains("other.csv")).count(),
        2,
        "{results}"
    );
    let pca_folders = std::fs::read_dir(out.join("cells"))
        .expect("cells")
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with("icub-pca-dz2-kl0.001-s0-")
        })
        .count();
    assert_eq!(pca_folders, 2);
    // Each dataset's test pairs in a file of its own.
    assert!(out.join("pairs_icub.csv").exists() && out.join("pairs_other.csv").exists());
}

/// `synergy study` runs the grid and the KL study as two sweeps and writes a report whose
/// findings table holds each thesis finding with a computed verdict and our numbers.
#[test]
fn a_study_runs_both_parts_and_judges_the_thesis_findings() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("study");
    let icub = synergy_tests::repo_root().join("data/icub.csv");
    let o = synergy([
        "study",
        "--data",
        s(&icub),
        "--out",
        s(&out),
        "--seeds",
        "0",
        "--dz",
        "2",
        "--kl",
        "10,15",
        "--epochs",
        "20",
        "--pairs",
        "4",
        "--jobs",
        "2",
        "--sample-per-object",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.join("grid/results.csv").exists() && out.join("kl/results.csv").exists());
    // The KL study once per joint scale, the loss in degrees recorded in its cells' keys.
    assert!(out.join("kl-degrees/results.csv").exists());
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(
        report.contains("| thesis finding | reproduced? | paired comparisons (Δ, bootstrap 95 % CI over pairs and cells, verdict) |"),
        "{report}"
    );
    let rows: Vec<&str> = report
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains("| **"))
        .collect();
    // The thesis' seven, the KL finding on the second scale, the collapse finding on each,
    // and the sample test's.
    assert_eq!(rows.len(), 11, "{report}");
    assert!(
        report.contains("(metric 3; loss on the degrees joint scale)"),
        "{report}"
    );
    assert!(report.contains("## KL weight and joint scale"), "{report}");
    assert!(out.join("kl_reconstruction_icub.png").exists());
    // The sample test: every grid column at the one latent size, both draws, beside the
    // reference rows, each run kept.
    assert!(
        report.contains("## Sampling grasps (the generative test)"),
        "{report}"
    );
    assert!(
        report.contains("| ref: uniform random postures (floor) | — |"),
        "{report}"
    );
    assert!(
        report.contains("| metric3-nearest-neighbour | posterior |"),
        "{report}"
    );
    let kept = std::fs::read_dir(out.join("sample"))
        .expect("sample runs")
        .count();
    assert_eq!(kept, 15, "5 columns × 2 draws, and a sheet per column");
    assert!(report.contains("Sample sheets of icub"), "{report}");
    assert!(
        report.contains("| Beyond the thesis: geodesic paths are not less smooth"),
        "{report}"
    );
    // Verdicts come from intervals: yes, no or not shown, never "partly".
    for r in &rows {
        assert!(
            r.contains("| **yes** |")
                || r.contains("| **no** |")
                || r.contains("| **not shown** |"),
            "{r}"
        );
    }
    assert!(
        report.contains("icub reconstruction at w_KL 15 − at 10: "),
        "{report}"
    );
    // Test pairs among the held-out grasps (the default split), a generalisation gap per
    // model, and success ranked beside the reference rows and the calibration that picks the
    // tolerance.
    assert!(
        report.contains("among the 20 % of each object's grasps held out"),
        "{report}"
    );
    assert!(report.contains("## Generalisation gap"), "{report}");
    assert!(report.contains("| icub | original | 1 |"), "{report}");
    assert!(report.contains("### icub"), "{report}");
    assert!(
        report.contains("| joint-space line (no model) | — | "),
        "{report}"
    );
    assert!(report.contains("Calibration pairs of icub"), "{report}");
    let refs: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("grid/references.json")).expect("references"),
    )
    .expect("JSON");
    let refs = refs.as_array().expect("rows");
    assert_eq!(
        refs.len(),
        8,
        "4 paths on the test and on the calibration pairs"
    );
    assert_eq!(refs.iter().filter(|r| r["calibration"] == true).count(), 4);
    // The simulated grid replays the geodesic's paths beside interpolation's, and its report
    // compares them.
    let grid: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("grid/results.json")).expect("grid results"),
    )
    .expect("JSON");
    for cell in grid.as_array().expect("cells") {
        assert_eq!(cell["simulation"]["pairs"], 4, "{cell}");
        assert_eq!(cell["geodesic_simulation"]["pairs"], 4, "{cell}");
        assert!(
            cell["smoothness_mean"]["geodesic"].as_f64().is_some(),
            "{cell}"
        );
    }
    let grid_report = std::fs::read_to_string(out.join("grid/report.md")).expect("grid report");
    assert!(
        grid_report.contains("## Geodesic paths against interpolation and A*"),
        "{grid_report}"
    );
    assert!(
        grid_report.contains("| icub | original | 2 | 0.001 | 1 |"),
        "{grid_report}"
    );
    let kl = std::fs::read_to_string(out.join("kl/results.csv")).expect("kl results");
    assert_eq!(kl.lines().count(), 1 + 2, "{kl}");
}

#[test]
fn shards_split_the_cells_and_report_merges_them_into_the_whole_sweep() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = fixture("icub.csv");
    let sweep = |out: &Path, shard: Option<&str>| {
        let mut args = vec![
            "sweep",
            // A fixture has too few grasps per object to hold a share out.
            "--holdout",
            "0",
            "--data",
            s(&icub),
            "--models",
            "pca,original",
            "--dz",
            "2,3",
            "--epochs",
            "20",
            "--pairs",
            "4",
            "--jobs",
            "1",
            "--out",
            s(out),
        ];
        if let Some(sh) = shard {
            args.extend(["--shard", sh]);
        }
        let o = synergy(args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        stderr(&o)
    };
    let whole = dir.path().join("whole");
    sweep(&whole, None);
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert!(sweep(&a, Some("1/2")).contains("shard 1/2: 2 of 4 cells"));
    assert!(sweep(&b, Some("2/2")).contains("shard 2/2: 2 of 4 cells"));
    let keys = |d: &Path| -> Vec<String> {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join("results.json")).expect("results.json"),
        )
        .expect("JSON");
        let mut k: Vec<String> = v
            .as_array()
            .expect("cells")
            .iter()
            .map(|c| c["key"].as_str().expect("key").to_string())
            .collect();
        k.sort();
        k
    };
    let (ka, kb) = (keys(&a), keys(&b));
    assert!(ka.iter().all(|k| !kb.contains(k)), "the shards overlap");
    // Merged (b given twice: a cell is kept once), the shards are the whole sweep.
    let merged = dir.path().join("merged");
    let o = synergy(["report", s(&merged), "--merge", s(&a), s(&b), s(&b)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("4 of the plan's 4 cells from 3 shard folder(s) merged"),
        "{}",
        stderr(&o)
    );
    assert_eq!(keys(&merged), keys(&whole));
    for f in [
        "report.md",
        "results.csv",
        "reconstruction_icub_kl0.001.csv",
        "pairs_icub.csv",
    ] {
        assert!(merged.join(f).is_file(), "{f} missing");
    }
    assert_eq!(
        std::fs::read_to_string(merged.join("reconstruction_icub_kl0.001.csv")).expect("csv"),
        std::fs::read_to_string(whole.join("reconstruction_icub_kl0.001.csv")).expect("csv"),
        "the merged figure table is the whole sweep's"
    );
    // A shard outside 1..=N is refused with what is expected.
    let o = synergy([
        "sweep",
        "--data",
        s(&icub),
        "--models",
        "pca",
        "--out",
        s(&dir.path().join("x")),
        "--shard",
        "3/2",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("'3/2' is not a shard K/N with 1 <= K <= N"),
        "{}",
        stderr(&o)
    );
    // A shard folder that is not a sweep's is named with what is wrong.
    let o = synergy([
        "report",
        s(&dir.path().join("m2")),
        "--merge",
        s(&dir.path().join("nope")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot read the sweep's plan"),
        "{}",
        stderr(&o)
    );
    let o = synergy(["study", "--out", s(&dir.path().join("y")), "--shard", "0/3"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("'0/3' is not a shard K/N"),
        "{}",
        stderr(&o)
    );
}

/// Every file under `root`, by path relative to it, with wall times zeroed: JSON `"seconds"`
/// fields (and the file records that hash them) and the `seconds` column of `results.csv`
/// are the only things two runs of one plan may differ in.
fn folder_contents(root: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut std::collections::BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).expect("readable").flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let name = p
                .strip_prefix(root)
                .expect("under root")
                .to_string_lossy()
                .into_owned();
            let bytes = std::fs::read(&p).expect("readable");
            let bytes = if name.ends_with(".json") {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).expect("JSON");
                without_wall_times(&mut v);
                serde_json::to_vec(&v).expect("JSON")
            } else if name == "results.csv" {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                let mut lines = text.lines();
                let header: Vec<&str> = lines.next().expect("header").split(',').collect();
                let col = header
                    .iter()
                    .position(|h| *h == "seconds")
                    .expect("seconds");
                let mut out = header.join(",");
                for l in lines {
                    let mut f: Vec<&str> = l.split(',').collect();
                    f[col] = "0";
                    out.push('\n');
                    out.push_str(&f.join(","));
                }
                out.into_bytes()
            } else {
                bytes
            };
            out.insert(name, bytes);
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(root, root, &mut out);
    out
}

/// Wall times zeroed (`seconds`), and a cell's records of its files dropped: they hash
/// files that hold wall times.
fn without_wall_times(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("files");
            for (k, x) in m.iter_mut() {
                if k == "seconds" {
                    *x = serde_json::json!(0);
                } else {
                    without_wall_times(x);
                }
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(without_wall_times),
        _ => {}
    }
}

/// One home for a sweep's folder: `synergy sweep` and `synergy::sweep::execute` called from
/// the library give the same files for the same plan (wall times aside), and a cell's model
/// folder holds what `synergy train` writes (the model and its loss history).
#[test]
fn the_cli_and_the_library_write_the_same_sweep_folder() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (cli_out, lib_out) = (dir.path().join("cli"), dir.path().join("lib"));
    let data = fixture("icub.csv");
    let out = synergy([
        "sweep",
        // A fixture has too few grasps per object to hold a share out.
        "--holdout",
        "0",
        "--data",
        s(&data),
        "--models",
        "pca,original",
        "--dz",
        "2,3",
        "--epochs",
        "30",
        "--pairs",
        "4",
        "--jobs",
        "2",
        "--out",
        s(&cli_out),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut spec = synergy::sweep::SweepSpec::new(vec![data.clone()], lib_out.clone());
    spec.models = vec![
        synergy::sweep::ModelSpec::Pca,
        synergy::sweep::ModelSpec::Original,
    ];
    spec.dzs = vec![2, 3];
    spec.train.epochs = 30;
    spec.eval.pairs = 4;
    spec.train.holdout = None;
    spec.jobs = 2;
    let results = synergy::sweep::execute(&spec, &synergy::sweep::spec::Quiet).expect("runs");
    assert_eq!(results.len(), 4);
    let (a, b) = (folder_contents(&cli_out), folder_contents(&lib_out));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    for (name, bytes) in &a {
        assert!(bytes == &b[name], "{name} differs");
    }
    // The model folders hold the model and, for the CVAE, its loss history.
    let cvae = cell_dir(&cli_out, "icub-original-dz2-kl0.001-s0").join("model");
    for f in [
        "manifest.json",
        "weights.safetensors",
        "loss.csv",
        "loss.png",
    ] {
        assert!(cvae.join(f).is_file(), "{f} missing in {}", cvae.display());
    }
    // Negative control: another plan (another pair count) is another folder.
    spec.eval.pairs = 5;
    spec.out = dir.path().join("other");
    synergy::sweep::execute(&spec, &synergy::sweep::spec::Quiet).expect("runs");
    assert_ne!(folder_contents(&spec.out), a);
}

/// A small sweep of the iCub fixture into `out` with extra flags (20 epochs unless they say
/// otherwise); its stderr.
fn small_sweep(out: &Path, extra: &[&str]) -> String {
    let icub = fixture("icub.csv");
    let mut args = vec![
        "sweep",
        // A fixture has too few grasps per object to hold a share out.
        "--holdout",
        "0",
        "--data",
        s(&icub),
        "--models",
        "pca,original",
        "--dz",
        "2",
        "--pairs",
        "4",
        "--jobs",
        "1",
        "--out",
        s(out),
    ];
    if !extra.contains(&"--epochs") {
        args.extend(["--epochs", "20"]);
    }
    args.extend_from_slice(extra);
    let o = synergy(args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    stderr(&o)
}

/// `report --merge` merges only slices of one plan: a slice of another command line, a missing
/// slice, a cell with two different results and a crafted name are refused, each named; a
/// partial merge is allowed on request and says so in its report.
#[test]
fn a_merge_checks_what_it_merges() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |n: &str| dir.path().join(n);
    small_sweep(&p("s1"), &["--shard", "1/2"]);
    small_sweep(&p("s2"), &["--shard", "2/2"]);
    small_sweep(&p("s2-epochs"), &["--shard", "2/2", "--epochs", "21"]);
    let merge = |into: &str, shards: &[&str], extra: &[&str]| {
        let mut args = vec![
            "report".to_string(),
            s(&p(into)).to_string(),
            "--merge".into(),
        ];
        args.extend(shards.iter().map(|x| s(&p(x)).to_string()));
        args.extend(extra.iter().map(|x| x.to_string()));
        synergy(args)
    };
    // Negative control: the two slices of one plan merge.
    let o = merge("whole", &["s1", "s2"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!std::fs::read_to_string(p("whole/report.md"))
        .expect("report")
        .contains("Partial merge"));
    // Another command line: refused, naming the setting.
    let o = merge("m1", &["s1", "s2-epochs"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is a slice of another sweep"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("train.epochs: 20 → 21"),
        "{}",
        stderr(&o)
    );
    assert!(!p("m1").exists(), "nothing written");
    // A missing slice: refused, naming it; with --allow-partial, merged and said.
    let o = merge("m2", &["s1"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1 of the plan's 2 cells are missing: shard(s) 2/2 not given"),
        "{}",
        stderr(&o)
    );
    let o = merge("m2", &["s1"], &["--allow-partial"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("partial merge: 1 cells missing"),
        "{}",
        stderr(&o)
    );
    let report = std::fs::read_to_string(p("m2/report.md")).expect("report");
    assert!(
        report.contains("Partial merge: 1 of the plan's 2 cells are missing"),
        "{report}"
    );
    // One cell, two results: refused.
    let results = p("s2/results.json");
    let text = std::fs::read_to_string(&results).expect("results");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    v[0]["reconstruction_mse_deg2"] = serde_json::json!(1.0);
    std::fs::create_dir_all(p("s2-copy")).expect("mkdir");
    std::fs::copy(p("s2/plan.json"), p("s2-copy/plan.json")).expect("copy");
    std::fs::write(p("s2-copy/results.json"), v.to_string()).expect("write");
    let o = merge("m3", &["s1", "s2", "s2-copy"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("has different results in"),
        "{}",
        stderr(&o)
    );
    // A cell no plan of this sweep has (another key): refused, named.
    let mut foreign = v.clone();
    foreign[0]["key"] = serde_json::json!("0".repeat(64));
    std::fs::write(p("s2-copy/results.json"), foreign.to_string()).expect("write");
    let o = merge("m5", &["s1", "s2-copy"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("(key 000000000000) is not a cell of the sweep's plan"),
        "{}",
        stderr(&o)
    );
    // A plan file that is not one: refused, named.
    std::fs::write(p("s2-copy/plan.json"), "{").expect("write");
    let o = merge("m6", &["s1", "s2-copy"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a sweep plan"), "{}", stderr(&o));
    std::fs::copy(p("s2/plan.json"), p("s2-copy/plan.json")).expect("copy");
    // A crafted hand name that would write outside the merge folder: refused.
    v[0]["cell"]["hand"] = serde_json::json!("x/../../../esc");
    std::fs::write(p("s2-copy/results.json"), v.to_string()).expect("write");
    let o = merge("m4", &["s1", "s2-copy"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is not a plain file name"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("esc").exists() && !p("m4").exists());
}

/// A finished cell is reused only while its files are as it recorded them: truncated weights
/// make it run again (and say so); untouched, it is "already done".
#[test]
fn a_damaged_cell_is_run_again() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("sweep");
    small_sweep(&out, &[]);
    let again = small_sweep(&out, &[]);
    assert_eq!(again.matches("already done").count(), 2, "{again}");
    let weights = cell_dir(&out, "icub-original-dz2-kl0.001-s0").join("model/weights.safetensors");
    let len = std::fs::metadata(&weights).expect("weights").len();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(&weights)
        .expect("open");
    f.set_len(len / 2).expect("truncate");
    let third = small_sweep(&out, &[]);
    assert!(
        third.contains(&format!(
            "icub-original-dz2-kl0.001-s0 was finished, but model/weights.safetensors has {} bytes, {len} were recorded: running it again",
            len / 2
        )),
        "{third}"
    );
    assert_eq!(third.matches("already done").count(), 1, "{third}");
    assert_eq!(std::fs::metadata(&weights).expect("weights").len(), len);
}

/// A plugin library rebuilt in place (another file) makes its metric's cells run again, and
/// only those: the cell key holds the library's content hash.
#[test]
fn a_rebuilt_plugin_makes_its_cells_stale() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plugins = dir.path().join("plugins");
    std::fs::create_dir_all(&plugins).expect("mkdir");
    let lib = plugins.join(
        synergy_tests::shipped_plugin("metric3_nearest_neighbour")
            .file_name()
            .expect("a file"),
    );
    std::fs::copy(
        synergy_tests::shipped_plugin("metric3_nearest_neighbour"),
        &lib,
    )
    .expect("copy");
    let out = dir.path().join("sweep");
    let run = || {
        let icub = fixture("icub.csv");
        let o = synergy([
            "sweep",
            // A fixture has too few grasps per object to hold a share out.
            "--holdout",
            "0",
            "--data",
            s(&icub),
            "--models",
            "pca,metric3-nearest-neighbour",
            "--dz",
            "2",
            "--epochs",
            "20",
            "--pairs",
            "4",
            "--jobs",
            "1",
            "--plugins",
            s(&plugins),
            "--out",
            s(&out),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        stderr(&o)
    };
    run();
    // Negative control: the same library, both cells reused.
    assert_eq!(run().matches("already done").count(), 2);
    // "Rebuilt": the same code, another file (a byte appended past the ELF's end still loads).
    let mut bytes = std::fs::read(&lib).expect("read");
    bytes.push(0);
    std::fs::write(&lib, bytes).expect("write");
    let third = run();
    assert_eq!(third.matches("already done").count(), 1, "{third}");
    assert!(
        third.contains("pca d_z=2 kl=0.001 seed 0: already done"),
        "{third}"
    );
}

/// The verdict machinery on sweeps of the bundled iCub data (held-out test pairs, the default
/// split): a deliberately degraded model (20 epochs, collapsed) is ranked worse than a trained
/// one with an interval that excludes 0; two seeds of one configuration show no difference
/// that matters; folders on other test pairs are refused rather than compared. (Simulated
/// success says the same, measured in the README's *Can the study rank models?*; smoothness
/// alone cannot: a collapsed model's paths are short.)
#[test]
fn compare_ranks_a_degraded_model_worse_and_two_seeds_alike() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = synergy_tests::repo_root().join("data/icub.csv");
    let sweep = |name: &str, seed: &str, epochs: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "sweep",
            "--data",
            s(&icub),
            "--models",
            "original",
            "--dz",
            "3",
            "--seed",
            seed,
            "--epochs",
            epochs,
            "--out",
            s(&out),
        ];
        args.extend_from_slice(extra);
        let o = synergy(args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        out
    };
    let trained = sweep("trained", "0", "600", &[]);
    let other_seed = sweep("seed1", "1", "600", &[]);
    let degraded = sweep("degraded", "0", "20", &[]);
    let compare = |a: &Path, b: &Path| -> Vec<serde_json::Value> {
        let o = synergy(["compare", s(a), s(b), "--json"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        serde_json::from_str::<serde_json::Value>(&stdout(&o))
            .expect("JSON")
            .as_array()
            .expect("rows")
            .clone()
    };
    let row = |rows: &[serde_json::Value], measure: &str| {
        rows.iter()
            .find(|r| r["measure"] == measure)
            .unwrap_or_else(|| panic!("no {measure} in {rows:?}"))
            .clone()
    };
    // Reconstruction of the same held-out grasps: the degraded model is worse, by far.
    let held = "held-out reconstruction (deg² per grasp)";
    let worse = row(&compare(&degraded, &trained), held);
    assert_eq!(worse["pairs"], 112, "the held-out iCub grasps: {worse}");
    assert_eq!(worse["verdict"], "worse", "{worse}");
    assert!(worse["ci95"][0].as_f64().expect("lo") > 0.0, "{worse}");
    // Negative control: the same comparison the other way round is "better".
    assert_eq!(
        row(&compare(&trained, &degraded), held)["verdict"],
        "better"
    );
    // Two seeds: their paths between the same 100 test pairs, end to end, differ by less
    // than the margin.
    let alike = row(
        &compare(&trained, &other_seed),
        "end-to-end smoothness, interpolation",
    );
    assert_eq!(alike["pairs"], 100, "{alike}");
    assert_eq!(alike["verdict"], "no-detectable-difference", "{alike}");

    // Another pair draw: nothing to pair, so nothing is compared.
    let elsewhere = sweep("elsewhere", "0", "20", &["--pair-seed", "1"]);
    let o = synergy(["compare", s(&trained), s(&elsewhere)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("drew different test pairs"),
        "{}",
        stderr(&o)
    );
    // Another split: other held-out grasps, said before the pairs are looked at.
    let all = sweep("all", "0", "20", &["--holdout", "0"]);
    let o = synergy(["compare", s(&trained), s(&all)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("hold other grasps out of training"),
        "{}",
        stderr(&o)
    );
    // Named columns neither folder has: nothing to compare, said so.
    let o = synergy([
        "compare",
        s(&trained),
        s(&other_seed),
        "--first-model",
        "pca",
        "--second-model",
        "original",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("have no column in common"),
        "{}",
        stderr(&o)
    );
}

/// `synergy sensitivity` reruns the slice under each physics setting (default first, the
/// frictionless control last), each a sweep whose cells record the setting, and reports per
/// setting with the command that reruns it and whether each verdict holds across settings.
#[test]
fn sensitivity_reruns_the_slice_under_each_physics_with_a_frictionless_control() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("physics");
    let icub = synergy_tests::repo_root().join("data/icub.csv");
    let o = synergy([
        "sensitivity",
        "--data",
        s(&icub),
        "--out",
        s(&out),
        "--physics",
        "mass=2",
        "--dz",
        "3",
        "--seeds",
        "0",
        "--pairs",
        "4",
        "--jobs",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for folder in ["default", "mass-2", "friction-0"] {
        assert!(out.join(folder).join("results.csv").exists(), "{folder}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    for row in ["| `default` |", "| `mass=2` |", "| `friction=0` | 0 % |"] {
        assert!(report.contains(row), "{row}: {report}");
    }
    assert!(
        report.contains("--simulate --physics mass=2 --goal-reference in-place --out"),
        "{report}"
    );
    assert!(report.contains("| icub | original vs line |"), "{report}");
    assert!(
        report.contains("Negative control (`friction=0`): every row at or below 10 %, passed."),
        "{report}"
    );
    // The setting is in the cells' keys: the default sweep's cells and the mass sweep's differ.
    let keys = |f: &str| -> Vec<String> {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(f).join("results.json")).expect("results"),
        )
        .expect("JSON");
        v.as_array()
            .expect("rows")
            .iter()
            .map(|r| r["key"].as_str().expect("key").to_string())
            .collect()
    };
    let (a, b) = (keys("default"), keys("mass-2"));
    assert_eq!(a.len(), b.len());
    assert!(a.iter().all(|k| !b.contains(k)), "{a:?} {b:?}");
}

/// No run shrinks a results folder: a slice of the shipped study, or a sweep with fewer
/// models, into a folder holding more cells is refused before it trains anything, and the
/// folder's tables are left as they were.
#[test]
fn a_run_that_would_drop_rows_of_a_results_folder_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let study = dir.path().join("study");
    let shipped = repo_root().join("docs/results/study/grid");
    let grid = study.join("grid");
    std::fs::create_dir_all(&grid).expect("mkdir");
    for f in ["results.json", "results.csv", "plan.json", "report.md"] {
        std::fs::copy(shipped.join(f), grid.join(f)).expect("copy");
    }
    let before = std::fs::read(grid.join("results.csv")).expect("results");
    let o = synergy([
        "study",
        "--out",
        s(&study),
        "--seeds",
        "0,1,2",
        "--dz",
        "2,5,9",
        "--shard",
        "1/200",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("holds the results of 77 cell(s) this run does not plan (of 78 there"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(grid.join("results.csv")).expect("results"),
        before
    );
    assert!(!grid.join("cells").exists(), "nothing was trained");

    // A sweep, then the same folder with one model fewer: refused; with the same models under
    // another setting (a rerun of every row) it goes on (resume_never_reuses_... above).
    let out = dir.path().join("sweep");
    let sweep = |models: &str| {
        synergy([
            "sweep",
            "--holdout",
            "0",
            "--data",
            s(&fixture("icub.csv")),
            "--models",
            models,
            "--dz",
            "2",
            "--epochs",
            "20",
            "--pairs",
            "4",
            "--out",
            s(&out),
        ])
    };
    let o = sweep("pca,original");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = sweep("pca");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("holds the results of 1 cell(s) this run does not plan (of 2 there; the first: icub-original-dz2-kl0.001-s0 on icub.csv)"),
        "{}",
        stderr(&o)
    );
    let rows = std::fs::read_to_string(out.join("results.csv")).expect("results");
    assert_eq!(rows.lines().count(), 3, "{rows}");
}
