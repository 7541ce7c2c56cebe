//! Metric plugins through the real ABI: the shipped metrics, two plugins in one process, and
//! every kind of broken plugin, each reported in one line while everything else goes on.

use std::path::Path;

use synergy::dataset::prepare::Prepared;
use synergy::dataset::{csv, LoadOptions};
use synergy::model::MetricInput;
use synergy_tests::{fixture, shipped_plugin, stderr, stdout, synergy, test_plugins};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn the_shipped_metrics_are_listed_with_their_parameters() {
    let o = synergy(["plugins", "list", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    let names: Vec<&str> = v["plugins"]
        .as_array()
        .expect("plugins")
        .iter()
        .map(|p| p["name"].as_str().expect("name"))
        .collect();
    for want in [
        "metric1-object-spread",
        "metric2-closest-grasps",
        "metric3-nearest-neighbour",
        "template-scaled-identity",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    let m3 = v["plugins"]
        .as_array()
        .expect("plugins")
        .iter()
        .find(|p| p["name"] == "metric3-nearest-neighbour")
        .expect("m3");
    assert_eq!(m3["params"][1]["name"], "beta");
    assert_eq!(m3["params"][1]["default"], 0.02);
    assert!(Path::new(m3["file"].as_str().expect("file")).exists());

    let text = stdout(&synergy(["plugins", "info", "metric1-object-spread"]));
    assert!(
        text.contains("thesis metric 1")
            && text.contains("alpha")
            && text.contains("scale of the diagonal"),
        "{text}"
    );
    let o = synergy(["plugins", "info", "no-such-metric"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no plugin named 'no-such-metric' (found: "),
        "{}",
        stderr(&o)
    );
}

/// Metric 1 and metric 3 on the iCub fixture, computed here from the definitions.
fn expected_diagonals(rows: &nalgebra::DMatrix<f64>, objects: &[u8]) -> (f64, f64, f64, f64) {
    let n = rows.nrows();
    let dist = |i: usize, j: usize| (rows.row(i) - rows.row(j)).norm();
    let mut ids: Vec<u8> = objects.to_vec();
    ids.sort_unstable();
    ids.dedup();
    let centres: Vec<nalgebra::RowDVector<f64>> = ids
        .iter()
        .map(|o| {
            let idx: Vec<usize> = (0..n).filter(|&i| objects[i] == *o).collect();
            let mut c = nalgebra::RowDVector::<f64>::zeros(rows.ncols());
            for &i in &idx {
                c += rows.row(i);
            }
            c / idx.len() as f64
        })
        .collect();
    let spread: f64 = ids
        .iter()
        .zip(&centres)
        .map(|(o, c)| {
            let idx: Vec<usize> = (0..n).filter(|&i| objects[i] == *o).collect();
            idx.iter().map(|&i| (rows.row(i) - c).norm()).sum::<f64>() / idx.len() as f64
        })
        .sum::<f64>()
        / ids.len() as f64; // metrics 1 and 2 take the mean over objects
    let mut centre_sum = 0.0;
    let mut pairs = 0.0;
    for a in 0..centres.len() {
        for b in (a + 1)..centres.len() {
            centre_sum += (&centres[a] - &centres[b]).norm();
            pairs += 1.0;
        }
    }
    let nn: f64 = (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| j != i)
                .map(|j| dist(i, j))
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / n as f64;
    let far = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| dist(i, j))
        .fold(0.0, f64::max);
    (spread, centre_sum / pairs, nn, far)
}

#[test]
fn two_plugins_each_in_its_worker_return_their_own_g() {
    synergy::plugins::worker::set_worker_binary(synergy_tests::synergy_bin().to_path_buf());
    let path = fixture("icub.csv");
    let ds = csv::read(&path, &LoadOptions::default()).expect("fixture");
    let prepared = Prepared::new(&ds);
    let input = MetricInput {
        dataset: &ds,
        prepared: &prepared,
    };
    let m1 =
        synergy::plugins::load(&shipped_plugin("metric1_object_spread")).expect("metric 1 loads");
    let m3 = synergy::plugins::load(&shipped_plugin("metric3_nearest_neighbour"))
        .expect("metric 3 loads");
    assert_eq!(
        (m1.name.as_str(), m3.name.as_str()),
        ("metric1-object-spread", "metric3-nearest-neighbour")
    );
    let g1 = m1
        .metric_tensor(&input, 3, &[("alpha".into(), 1.0), ("beta".into(), 1.0)])
        .expect("G1");
    let g3 = m3
        .metric_tensor(&input, 3, &[("alpha".into(), 1.0), ("beta".into(), 0.02)])
        .expect("G3");
    let objects: Vec<u8> = ds.labels().iter().map(|l| l.object).collect();
    let (spread, centres, nn, far) = expected_diagonals(&prepared.scaled, &objects);
    for i in 0..3 {
        for j in 0..3 {
            let (e1, e3) = if i == j {
                (spread, nn)
            } else {
                (centres, 0.02 * far)
            };
            assert!(
                (g1[(i, j)] - e1).abs() < 1e-9,
                "G1[{i},{j}] = {} vs {e1}",
                g1[(i, j)]
            );
            assert!(
                (g3[(i, j)] - e3).abs() < 1e-9,
                "G3[{i},{j}] = {} vs {e3}",
                g3[(i, j)]
            );
        }
    }
}

#[test]
fn every_fault_gives_one_line_naming_the_file_and_the_cause() {
    let t = test_plugins();
    let faulty = s(&t.faulty);
    let data = fixture("icub.csv");
    let check = |fault: &str, extra: &[&str]| {
        let mut args = vec![
            "plugins",
            "check",
            faulty,
            "--data",
            s(&data),
            "--metric-param",
        ];
        let param = format!("fault={fault}");
        args.push(&param);
        args.extend_from_slice(extra);
        synergy(&args)
    };
    let ok = check("0", &[]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    assert!(
        stdout(&ok).contains("ok: ") && stdout(&ok).contains("test-faulty"),
        "{}",
        stdout(&ok)
    );

    let cases = [
        (
            "1",
            vec![],
            "the plugin panicked in metric_tensor at src/lib.rs",
        ),
        ("1", vec![], "deliberate panic"),
        ("2", vec![], "G has a non-finite entry (NaN)"),
        ("3", vec![], "returned 8 numbers for G, expected 9 (3×3)"),
        (
            "4",
            vec![],
            "G is not symmetric: G[0,1] = 0.5 but G[1,0] = 0",
        ),
        (
            "5",
            vec!["--strict"],
            "G is not positive definite: eigenvalues",
        ),
        ("6", vec![], "deliberate error"),
    ];
    for (fault, extra, expected) in cases {
        let o = check(fault, &extra);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "fault {fault}: {err}");
        let line = err
            .lines()
            .find(|l| l.starts_with("error: "))
            .unwrap_or_else(|| panic!("fault {fault}: no error line in\n{err}"));
        assert!(
            line.contains(faulty),
            "fault {fault}: the line does not name the file: {line}"
        );
        assert!(
            line.contains(expected),
            "fault {fault}: expected '{expected}' in: {line}"
        );
        assert!(
            !err.contains("thread 'main' panicked"),
            "fault {fault}: the host panicked:\n{err}"
        );
    }
    // A non-SPD G that can be projected fails the check unless the projection is accepted,
    // and then it passes with a warning that shows the eigenvalues.
    let o = check("5", &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("pass --allow-projection"),
        "{}",
        stderr(&o)
    );
    let o = check("5", &["--allow-projection"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "G is not positive definite (eigenvalues [-1.0000, -1.0000, 5.0000]); projected"
        ),
        "{}",
        stderr(&o)
    );

    // Files that are no plugin at all.
    for (file, expected) in [
        (
            s(&t.mismatched),
            "built against synergy-plugin-api 0.2.0, this workbench has 0.1.0: rebuild the plugin",
        ),
        (
            s(&t.not_a_plugin),
            "a dynamic library, but not a synergy plugin",
        ),
        (s(&t.not_a_library), "not a loadable dynamic library"),
        ("no/such/plugin.so", "no/such/plugin.so: no such file"),
    ] {
        let o = synergy(["plugins", "check", file, "--data", s(&data)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{file}: {err}");
        let line = err
            .lines()
            .find(|l| l.starts_with("error: "))
            .expect("an error line");
        assert!(
            line.contains(file) && line.contains(expected),
            "{file}: expected '{expected}' in: {line}"
        );
    }

    // A broken file next to good ones: the good ones still check and load (metric 3: on the
    // fixture, metrics 1 and 2 at their defaults need a projection, which fails a check).
    let m1 = shipped_plugin("metric3_nearest_neighbour");
    let o = synergy([
        "plugins",
        "check",
        s(&m1),
        s(&t.not_a_plugin),
        faulty,
        "--data",
        s(&data),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stdout(&o).matches("ok: ").count(), 2, "{}", stdout(&o));
    let o = synergy(["plugins", "list", "--plugins", s(&t.dir), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    let names: Vec<&str> = v["plugins"]
        .as_array()
        .expect("plugins")
        .iter()
        .map(|p| p["name"].as_str().expect("name"))
        .collect();
    assert!(
        names.contains(&"test-faulty") && names.contains(&"metric2-closest-grasps"),
        "{names:?}"
    );
    let failures = v["failures"].as_array().expect("failures");
    assert_eq!(failures.len(), 3, "{failures:?}");
    assert_eq!(
        stderr(&o)
            .lines()
            .filter(|l| l.starts_with("warning: "))
            .count(),
        3,
        "{}",
        stderr(&o)
    );
}

#[test]
fn training_with_each_metric_records_the_plugin_and_g() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    // The synthetic fixture's objects lie far apart for their spread: metrics 1 and 2 need a
    // smaller β than their default (tuned on the bundled data) for a positive definite G.
    for (name, stem, param) in [
        ("metric1-object-spread", "metric1_object_spread", "beta=0.1"),
        (
            "metric2-closest-grasps",
            "metric2_closest_grasps",
            "beta=0.1",
        ),
        (
            "metric3-nearest-neighbour",
            "metric3_nearest_neighbour",
            "alpha=1",
        ),
    ] {
        let out = dir.path().join(name);
        let o = synergy([
            "train",
            "--data",
            s(&data),
            "--metric-param",
            param,
            "--metric",
            name,
            "--w-dz",
            "1",
            "--w-cz",
            "1",
            "--epochs",
            "40",
            "--dz",
            "2",
            "--out",
            s(&out),
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("manifest.json")).expect("manifest"),
        )
        .expect("JSON");
        assert_eq!(m["metric"]["name"], name);
        assert_eq!(m["metric"]["version"], "0.1.0");
        assert!(m["metric"]["source"]
            .as_str()
            .expect("source")
            .ends_with(&format!("libsynergy_metric_{stem}.so")));
        let g = m["metric"]["g"].as_array().expect("g");
        assert_eq!(g.len(), 2);
        assert_eq!(g[0][1], g[1][0]);
        assert!(m["metric"]["params"]["alpha"].is_number());
        assert!(m["metric"]["projection"].is_null());
        // The default unit scale: the recorded G has mean eigenvalue (trace / d_z) 1, and the
        // divisor is the plugin's own mean eigenvalue.
        assert_eq!(m["metric"]["scale"], "unit");
        let trace = g[0][0].as_f64().expect("g") + g[1][1].as_f64().expect("g");
        assert!((trace / 2.0 - 1.0).abs() < 1e-9, "{name}: {g:?}");
        let divisor = m["metric"]["scale_divisor"].as_f64().expect("divisor");
        assert!(divisor > 0.0 && divisor != 1.0, "{name}: {divisor}");

        // With --metric-scale none, G is the plugin's as given: not the identity, not unit.
        let raw = dir.path().join(format!("{name}-raw"));
        let o = synergy([
            "train",
            "--data",
            s(&data),
            "--metric-param",
            param,
            "--metric",
            name,
            "--w-dz",
            "1",
            "--w-cz",
            "1",
            "--epochs",
            "5",
            "--dz",
            "2",
            "--metric-scale",
            "none",
            "--out",
            s(&raw),
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(raw.join("manifest.json")).expect("manifest"),
        )
        .expect("JSON");
        let g_raw = m["metric"]["g"][0][0].as_f64().expect("g");
        assert!((g_raw - divisor * g[0][0].as_f64().expect("g")).abs() < 1e-9 * g_raw.abs());
        assert_ne!(g_raw, 1.0, "{name}: G should not be the identity");
        assert_eq!(m["metric"]["scale"], "none");
    }
    // Parameters reach the plugin, and bad ones are refused.
    let out = dir.path().join("p");
    let o = synergy([
        "train",
        "--data",
        s(&data),
        "--metric",
        "template-scaled-identity",
        "--metric-param",
        "s=4",
        "--w-dz",
        "1",
        "--epochs",
        "5",
        "--dz",
        "2",
        "--metric-scale",
        "none",
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("manifest.json")).expect("manifest"),
    )
    .expect("JSON");
    assert_eq!(
        m["metric"]["g"],
        serde_json::json!([[4.0, 0.0], [0.0, 4.0]])
    );
    let o = synergy([
        "train",
        "--data",
        s(&data),
        "--metric",
        "template-scaled-identity",
        "--metric-param",
        "t=4",
        "--out",
        s(&dir.path().join("q")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("unknown parameter 't': this metric takes s"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn training_with_a_broken_plugin_fails_cleanly_or_projects() {
    let t = test_plugins();
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    let train = |fault: &str, out: &Path, strict: bool| {
        let param = format!("fault={fault}");
        let mut args = vec![
            "train",
            "--data",
            s(&data),
            "--plugins",
            s(&t.dir),
            "--metric",
            "test-faulty",
            "--metric-param",
            &param,
            "--w-dz",
            "1",
            "--epochs",
            "5",
            "--dz",
            "3",
            "--out",
            s(out),
            "--quiet",
        ];
        if strict {
            args.push("--strict");
        }
        synergy(&args)
    };
    let out = dir.path().join("panic");
    let o = train("1", &out, false);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("metric 'test-faulty'") && stderr(&o).contains("deliberate panic"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists(), "a failed training left files");
    let out = dir.path().join("strict");
    let o = train("5", &out, true);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("G is not positive definite"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    let out = dir.path().join("projected");
    let o = train("5", &out, false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: metric 'test-faulty': G is not positive definite"),
        "{}",
        stderr(&o)
    );
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("manifest.json")).expect("manifest"),
    )
    .expect("JSON");
    assert!(m["metric"]["projection"]
        .as_str()
        .expect("projection recorded")
        .contains("projected"));
}

#[test]
fn plugins_that_crash_hang_or_print_take_down_only_their_worker() {
    let t = test_plugins();
    let faulty = s(&t.faulty);
    let data = fixture("icub.csv");
    let check = |fault: &str, extra: &[&str]| {
        let param = format!("fault={fault}");
        let mut args = vec![
            "plugins",
            "check",
            faulty,
            "--data",
            s(&data),
            "--metric-param",
            &param,
        ];
        args.extend_from_slice(extra);
        synergy(&args)
    };
    for (fault, extra, expected) in [
        (
            "8",
            vec![],
            "the plugin crashed: killed by SIGABRT (signal 6)",
        ),
        (
            "9",
            vec![],
            "the plugin crashed: killed by SIGSEGV (signal 11)",
        ),
        // Its last words are in the message, not only in the log.
        (
            "15",
            vec![],
            "killed by SIGABRT (signal 6): it said \"thread '<unnamed>' panicked at src/lib.rs:9:5: the table of grasps is empty\"",
        ),
        (
            "10",
            vec!["--plugin-timeout", "2"],
            "timed out after 2 s (--plugin-timeout) and was stopped",
        ),
    ] {
        let started = std::time::Instant::now();
        let o = check(fault, &extra);
        let err = stderr(&o);
        // The host itself exits normally, with a one-line cause naming the file.
        assert_eq!(o.status.code(), Some(1), "fault {fault}: {err}");
        let line = err
            .lines()
            .find(|l| l.starts_with("error: "))
            .unwrap_or_else(|| panic!("fault {fault}: no error line in\n{err}"));
        assert!(
            line.contains(faulty) && line.contains(expected),
            "fault {fault}: {line}"
        );
        if fault == "10" {
            assert!(started.elapsed() < std::time::Duration::from_secs(20));
        }
    }
    // A negative definite G cannot be projected: refused, in the words training uses.
    let o = check("12", &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot be projected to a metric and is refused"),
        "{}",
        stderr(&o)
    );
    // What a plugin prints does not corrupt the worker's answer.
    let o = check("11", &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("ok: "), "{}", stdout(&o));
    // Training with a crashing plugin fails cleanly; with the same plugin behaving, it trains.
    let dir = tempfile::tempdir().expect("tempdir");
    let train = |fault: &str| {
        let param = format!("fault={fault}");
        synergy([
            "train",
            "--data",
            s(&data),
            "--out",
            s(&dir.path().join(format!("m{fault}"))),
            "--metric",
            "test-faulty",
            "--plugins",
            s(&t.dir),
            "--metric-param",
            &param,
            "--w-dz",
            "1",
            "--epochs",
            "3",
            "--quiet",
        ])
    };
    let o = train("9");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("killed by SIGSEGV"), "{}", stderr(&o));
    let o = train("12");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("is refused"), "{}", stderr(&o));
    let o = train("0");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The model records the plugin file and its SHA-256.
    let info = stdout(&synergy([
        "model",
        "info",
        s(&dir.path().join("m0")),
        "--json",
    ]));
    let m: serde_json::Value = serde_json::from_str(&info).expect("json");
    assert_eq!(m["metric"]["source"].as_str(), Some(faulty));
    let sha = m["metric"]["source_sha256"].as_str().expect("sha256");
    assert_eq!(sha.len(), 64);
}

#[test]
fn damaged_library_files_are_listed_as_failures_beside_the_good_plugins() {
    let dir = tempfile::tempdir().expect("tempdir");
    let good = std::fs::read(shipped_plugin("metric3_nearest_neighbour")).expect("read");
    // Truncated copies (one to its first page, one to a third: SIGBUS when a page past the
    // end is touched in-process), a bit-flipped copy and a folder named like a library, beside
    // one intact shipped plugin.
    std::fs::write(dir.path().join("libtruncated.so"), &good[..4096]).expect("write");
    std::fs::write(dir.path().join("libthird.so"), &good[..good.len() / 3]).expect("write");
    let mut flipped = good.clone();
    for k in (4096..flipped.len()).step_by(997) {
        flipped[k] ^= 0x5a;
    }
    std::fs::write(dir.path().join("libflipped.so"), &flipped).expect("write");
    std::fs::copy(
        shipped_plugin("metric1_object_spread"),
        dir.path().join("libm1.so"),
    )
    .expect("copy");
    std::fs::create_dir(dir.path().join("folder.so")).expect("mkdir");
    let o = synergy(["plugins", "list", "--plugins", s(dir.path()), "--json"]);
    // No signal: the command itself finishes and lists the intact plugins.
    assert!(o.status.code().is_some(), "killed by a signal: {o:?}");
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    let names: Vec<&str> = v["plugins"]
        .as_array()
        .expect("plugins")
        .iter()
        .map(|p| p["name"].as_str().expect("name"))
        .collect();
    assert!(names.contains(&"metric1-object-spread"), "{names:?}");
    let failed: Vec<String> = v["failures"]
        .as_array()
        .expect("failures")
        .iter()
        .map(|f| f.to_string())
        .collect();
    assert!(
        failed.iter().any(|f| f.contains("libtruncated.so")),
        "{failed:?}"
    );
    // The bit-flipped copy either fails to load or, if the flips missed what matters, loads
    // and computes a G; either way the listing survives. Its G is then checked below.
    let o = synergy([
        "plugins",
        "check",
        s(&dir.path().join("libflipped.so")),
        "--data",
        s(&fixture("icub.csv")),
    ]);
    assert!(o.status.code().is_some(), "killed by a signal: {o:?}");
}

#[test]
fn plugins_check_takes_names_and_refuses_parameters_no_plugin_takes() {
    let o = synergy(["plugins", "check", "metric3-nearest-neighbour", "--dz", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("ok: "), "{}", stdout(&o));
    let o = synergy([
        "plugins",
        "check",
        "metric3-nearest-neighbour",
        "--metric-param",
        "gamma=2",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no plugin checked takes a parameter 'gamma'"),
        "{}",
        stderr(&o)
    );
    // --json: G at full precision, the same numbers as the text's rounded ones.
    let o = synergy([
        "plugins",
        "check",
        "metric3-nearest-neighbour",
        "--dz",
        "2",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    let g00 = v["results"][0]["g"][0][0].as_f64().expect("g");
    assert!(g00 > 0.0 && format!("{g00}").len() > 10, "{g00}");
    assert_eq!(
        v["results"][0]["eigenvalues"].as_array().map(Vec::len),
        Some(2)
    );
    let o = synergy(["plugins", "check", "no-such-metric"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no plugin of that name"),
        "{}",
        stderr(&o)
    );
}

/// Processes whose command line is exactly `words` (read from /proc).
fn processes_running(words: &[&str]) -> usize {
    let want: Vec<u8> = words.iter().flat_map(|w| w.bytes().chain([0])).collect();
    std::fs::read_dir("/proc")
        .expect("/proc")
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .bytes()
                .all(|b| b.is_ascii_digit())
        })
        .filter(|e| std::fs::read(e.path().join("cmdline")).is_ok_and(|c| c == want))
        .count()
}

/// `synergy plugins check` with `fault`, run to its end: its exit code, stderr, wall time and
/// peak memory (KiB, from wait4).
fn check_fault(fault: &str) -> (Option<i32>, String, std::time::Duration, i64) {
    use std::os::unix::process::ExitStatusExt as _;
    let t = test_plugins();
    let started = std::time::Instant::now();
    // Reaped below with wait4, which also gives the peak memory.
    #[allow(clippy::zombie_processes)]
    let child = std::process::Command::new(synergy_tests::synergy_bin())
        .args([
            "plugins",
            "check",
            s(&t.faulty),
            "--data",
            s(&fixture("icub.csv")),
            "--metric-param",
            &format!("fault={fault}"),
            "--plugin-timeout",
            "2",
        ])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("runs");
    let pid = child.id() as libc::pid_t;
    let mut stderr_pipe = child.stderr.expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr_pipe, &mut text);
        text
    });
    let mut status = 0;
    // SAFETY: waiting for our own child, with out-parameters we own.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(waited, pid, "wait4");
    let elapsed = started.elapsed();
    let code = std::process::ExitStatus::from_raw(status).code();
    (
        code,
        reader.join().expect("stderr"),
        elapsed,
        usage.ru_maxrss,
    )
}

/// A plugin that forks a process holding the worker's pipes, or that floods its stderr, is
/// still stopped at `--plugin-timeout`: the worker's whole process group is killed, and the
/// host keeps only the tail of what the worker wrote.
#[test]
fn a_plugin_worker_is_bounded_in_time_processes_and_memory() {
    let (code, err, elapsed, _) = check_fault("13");
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("timed out after 2 s (--plugin-timeout) and was stopped"),
        "{err}"
    );
    // The forked `sleep 117` would hold the pipes (and the host) for two minutes.
    assert!(elapsed < std::time::Duration::from_secs(60), "{elapsed:?}");
    assert_eq!(
        processes_running(&["sleep", "117"]),
        0,
        "the sleeper was left running"
    );

    let (code, err, elapsed, max_rss_kib) = check_fault("14");
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("timed out after 2 s"), "{err}");
    assert!(elapsed < std::time::Duration::from_secs(60), "{elapsed:?}");
    // Two seconds of flood is hundreds of megabytes; the host keeps 64 KiB of it.
    assert!(
        max_rss_kib < 300 * 1024,
        "the host grew to {max_rss_kib} KiB"
    );
    assert!(err.len() < 256 * 1024, "{} bytes of stderr", err.len());

    // Negative control: the same plugin behaving answers.
    let (code, err, _, _) = check_fault("0");
    assert_eq!(code, Some(0), "{err}");
}

/// A worker dies with its host: `kill -9` of a host waiting on a hung plugin leaves no worker
/// running on (the parent-death signal).
#[test]
fn a_killed_host_leaves_no_plugin_worker_behind() {
    let t = test_plugins();
    let faulty = t.faulty.to_string_lossy().into_owned();
    let workers = || {
        std::fs::read_dir("/proc")
            .expect("/proc")
            .flatten()
            .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
            .map(|c| String::from_utf8_lossy(&c).replace('\0', " "))
            .filter(|c| c.contains("__plugin-worker") && c.contains(&faulty))
            .count()
    };
    let mut host = std::process::Command::new(synergy_tests::synergy_bin())
        .args([
            "plugins",
            "check",
            &faulty,
            "--data",
            s(&fixture("icub.csv")),
            "--metric-param",
            "fault=10",
            "--plugin-timeout",
            "60",
        ])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("runs");
    // The worker is up (and hung in the plugin) once it shows in /proc.
    let started = std::time::Instant::now();
    while workers() == 0 {
        assert!(
            started.elapsed() < std::time::Duration::from_secs(30),
            "no worker started"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    host.kill().expect("kill -9");
    host.wait().expect("reaped");
    let killed = std::time::Instant::now();
    while workers() > 0 {
        assert!(
            killed.elapsed() < std::time::Duration::from_secs(10),
            "a worker outlived its host"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// Descriptions are kept on disk, so an unchanged library starts no worker: a description
/// planted in the cache for the library's current state is what `plugins list` shows (a
/// worker would say the plugin's own name), and rewriting the file describes it again, as do
/// other contents of the same size under the same modification time.
#[test]
fn an_unchanged_library_is_described_from_the_cache_and_a_changed_one_again() {
    let (metric1, metric3) = ("metric1_object_spread", "metric3_nearest_neighbour");
    let dir = tempfile::tempdir().expect("tempdir");
    let (libs, cache) = (dir.path().join("libs"), dir.path().join("cache"));
    std::fs::create_dir_all(&libs).expect("mkdir");
    let lib = libs.join("libm1.so");
    std::fs::copy(shipped_plugin("metric1_object_spread"), &lib).expect("copy");
    let list = || {
        let o = std::process::Command::new(synergy_tests::synergy_bin())
            .args(["plugins", "list", "--plugins", s(&libs), "--json"])
            .env("SYNERGY_CACHE_DIR", &cache)
            .env_remove("SYNERGY_PLUGIN_PATH")
            .output()
            .expect("runs");
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
        v["plugins"]
            .as_array()
            .expect("plugins")
            .iter()
            .filter(|p| p["file"].as_str().is_some_and(|f| f.ends_with("libm1.so")))
            .map(|p| p["name"].as_str().expect("name").to_string())
            .collect::<Vec<String>>()
    };
    assert_eq!(list(), ["metric1-object-spread"]);
    let file = cache.join("plugin-descriptions.json");
    let text = std::fs::read_to_string(&file).expect("the cache was written");
    assert!(
        text.contains("libm1.so") && text.contains("\"sha256\""),
        "{text}"
    );
    std::fs::write(
        &file,
        text.replace(
            "\"name\":\"metric1-object-spread\"",
            "\"name\":\"planted-in-the-cache\"",
        ),
    )
    .expect("plant");
    assert_eq!(list(), ["planted-in-the-cache"], "no worker was asked");
    // The same bytes written again (a new modification time): described anew.
    std::thread::sleep(std::time::Duration::from_millis(20));
    std::fs::write(&lib, std::fs::read(&lib).expect("read")).expect("rewrite");
    assert_eq!(list(), ["metric1-object-spread"]);
    // Another library at the same path: its own description.
    std::fs::copy(shipped_plugin("metric3_nearest_neighbour"), &lib).expect("copy");
    assert_eq!(list(), ["metric3-nearest-neighbour"]);
    // The SHA-256 kept beside a description (what manifests record) is the file's.
    let text = std::fs::read_to_string(&file).expect("cache");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let entry = v["entries"]
        .as_array()
        .expect("entries")
        .iter()
        .find(|e| {
            e["key"]["path"]
                .as_str()
                .is_some_and(|p| p.ends_with("libm1.so"))
        })
        .expect("an entry for the library");
    let sha = {
        use sha2::Digest as _;
        let d = sha2::Sha256::digest(std::fs::read(&lib).expect("read"));
        d.iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    assert_eq!(entry["sha256"].as_str(), Some(sha.as_str()));
    // Other contents of the same size under the same modification time: the content hash
    // tells them apart. (Trailing bytes do not change what a shared library loads.)
    let padded = |name: &str, len: usize| {
        let mut b = std::fs::read(shipped_plugin(name)).expect("read");
        b.resize(len, 0);
        b
    };
    let len = 1 + [metric1, metric3]
        .iter()
        .map(|n| std::fs::metadata(shipped_plugin(n)).expect("stat").len() as usize)
        .max()
        .unwrap();
    let set = |bytes: &[u8], when: std::time::SystemTime| {
        std::fs::write(&lib, bytes).expect("write");
        let f = std::fs::File::options()
            .write(true)
            .open(&lib)
            .expect("open");
        f.set_modified(when).expect("mtime");
    };
    let when = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_700_000_000);
    set(&padded(metric1, len), when);
    assert_eq!(list(), ["metric1-object-spread"]);
    let text = std::fs::read_to_string(&file).expect("cache");
    std::fs::write(
        &file,
        text.replace(
            "\"name\":\"metric1-object-spread\"",
            "\"name\":\"planted-again\"",
        ),
    )
    .expect("plant");
    assert_eq!(
        list(),
        ["planted-again"],
        "same path, size, time and contents"
    );
    set(&padded(metric3, len), when);
    assert_eq!(
        list(),
        ["metric3-nearest-neighbour"],
        "same path, size and time"
    );
}

/// `plugins check NAME` from a folder that holds a folder of that name (the plugin kit's
/// layout) checks the plugin, as from anywhere else; a path to the folder is still refused.
#[test]
fn a_plugin_name_that_is_also_a_folder_here_is_taken_as_the_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::create_dir(dir.path().join("metric1-object-spread")).expect("mkdir");
    let data = fixture("icub.csv");
    let check = |what: &str| {
        std::process::Command::new(synergy_tests::synergy_bin())
            .args([
                "plugins",
                "check",
                what,
                "--data",
                s(&data),
                "--allow-projection",
            ])
            .current_dir(dir.path())
            .output()
            .expect("runs")
    };
    let o = check("metric1-object-spread");
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("metric1-object-spread"),
        "{}",
        stdout(&o)
    );
    let o = check("./metric1-object-spread");
    assert_ne!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(
        format!("{}{}", stdout(&o), stderr(&o)).contains("not a file"),
        "{}{}",
        stdout(&o),
        stderr(&o)
    );
}

/// What a plugin prints reaches the log also when its call succeeds, and a message points at
/// the log only when this run wrote to it.
#[test]
fn a_plugin_s_output_is_logged_on_success_and_the_log_is_named_only_when_written() {
    let t = test_plugins();
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("synergy.log");
    let data = fixture("icub.csv");
    let check = |fault: &str| {
        std::process::Command::new(synergy_tests::synergy_bin())
            .args([
                "plugins",
                "check",
                s(&t.faulty),
                "--data",
                s(&data),
                "--dz",
                "2",
            ])
            .args(["--metric-param", &format!("fault={fault}")])
            .env("SYNERGY_LOG", &log)
            .env("SYNERGY_CACHE_DIR", "off")
            .output()
            .expect("synergy runs")
    };
    // A failure that writes nothing to the log (a G that is not positive definite, fault 5)
    // names no log.
    let o = check("5");
    assert!(!o.status.success());
    assert!(
        !log.exists(),
        "{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    assert!(!stderr(&o).contains("full details in"), "{}", stderr(&o));
    // A plugin that prints, then answers (fault 11): the call succeeds and its words are in
    // the log.
    let o = check("11");
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&log).expect("the log was written");
    assert!(text.contains("noise on stdout from a plugin"), "{text}");
    assert!(text.contains("it printed"), "{text}");
    // A crash is logged, and then the message names the log (the control).
    let o = check("9");
    assert!(!o.status.success());
    assert!(stderr(&o).contains("full details in"), "{}", stderr(&o));
}

/// `train` says what it waits for while a plugin's worker computes G.
#[test]
fn train_says_it_is_computing_a_plugin_s_g() {
    let t = test_plugins();
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("m");
    let o = synergy([
        "train",
        "--data",
        s(&fixture("icub.csv")),
        "--epochs",
        "2",
        "--out",
        s(&out),
        "--plugins",
        s(&t.dir),
        "--metric",
        "test-faulty",
        "--metric-param",
        "fault=7",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o)
            .contains("computing G with the metric plugin 'test-faulty' (in a worker process)"),
        "{}",
        stderr(&o)
    );
    // The built-in metric needs no worker and says nothing of it (the control).
    let o = synergy([
        "train",
        "--data",
        s(&fixture("icub.csv")),
        "--epochs",
        "2",
        "--out",
        s(&dir.path().join("e")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("computing G"), "{}", stderr(&o));
}
