//! Bad input a careless or hostile user types, refused with the allowed range or the reason
//! instead of hanging, running away or being quietly bent: one test per defect of the
//! hardening round, at the CLI or key-script level.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use synergy_tests::{fixture, repo_root, stderr, stdout, synergy, synergy_bin};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[track_caller]
fn refused(args: &[&str], says: &str) {
    let o = synergy(args);
    assert_ne!(o.status.code(), Some(0), "{args:?} should be refused");
    assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
}

#[test]
fn a_named_pipe_or_a_device_is_not_read_as_a_dataset() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fifo = dir.path().join("g.csv");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let zero = dir.path().join("z.csv");
    std::os::unix::fs::symlink("/dev/zero", &zero).expect("symlink");
    for (file, what) in [(&fifo, "a named pipe"), (&zero, "a device")] {
        let started = Instant::now();
        // Without the check, the pipe blocks forever and /dev/zero reads until memory runs out.
        let mut child = Command::new(synergy_bin())
            .args(["data", "check", s(file)])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        while child.try_wait().expect("wait").is_none() {
            if started.elapsed() > Duration::from_secs(30) {
                let _ = child.kill();
                panic!("data check {} still runs after 30 s", file.display());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let o = child.wait_with_output().expect("output");
        assert_eq!(o.status.code(), Some(1));
        let e = stderr(&o) + &stdout(&o);
        assert!(
            e.contains(&format!("this is {what}, not a regular file")),
            "{e}"
        );
    }
}

#[test]
fn eval_refuses_a_training_file_that_changed_and_finds_it_from_any_folder() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = dir.path().join("train.csv");
    std::fs::copy(fixture("icub.csv"), &data).expect("copy");
    let model = dir.path().join("m");
    // Trained with a relative --data from the data's folder ...
    let o = Command::new(synergy_bin())
        .current_dir(dir.path())
        .args([
            "train",
            "--data",
            "train.csv",
            "--out",
            "m",
            "--epochs",
            "5",
            "--quiet",
        ])
        .stdin(Stdio::null())
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // ... and evaluated from the repository root, without --data: the manifest's path is
    // absolute, so the same file is found.
    let o = synergy(["eval", "--model", s(&model), "--pairs", "3"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The file changes (a row dropped): refused, unless asked for.
    let text = std::fs::read_to_string(&data).expect("read");
    let mut lines: Vec<&str> = text.lines().collect();
    lines.pop();
    std::fs::write(&data, lines.join("\n") + "\n").expect("write");
    refused(
        &["eval", "--model", s(&model), "--pairs", "3"],
        "has changed since the model was trained",
    );
    let o = synergy([
        "eval",
        "--model",
        s(&model),
        "--pairs",
        "3",
        "--allow-changed-data",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn key_scripts_fail_after_a_quit_accept_a_bom_and_bound_sizes_and_timeouts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = |name: &str, script: &[u8]| {
        let file = dir.path().join(name);
        std::fs::write(&file, script).expect("write");
        synergy([
            "tui",
            "--replay",
            s(&file),
            "--out",
            s(&dir.path().join("runs")),
        ])
    };
    // An assertion after `q` could never have been checked: the script fails there.
    let o = run("quit.keys", b"q\nassert NOT THERE\n");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("quit.keys:2"), "{}", stderr(&o));
    assert!(stderr(&o).contains("already quit"), "{}", stderr(&o));
    // The control: the same assertion before the quit fails as an assertion.
    let o = run("before.keys", b"assert NOT THERE\nq\n");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("assertion failed"), "{}", stderr(&o));
    // A byte-order mark (as some editors write) is not a key.
    let o = run("bom.keys", "\u{feff}assert Dataset\nq\n".as_bytes());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Sizes and times a user can type are bounded, each refused with its range.
    let o = run("big.keys", b"resize 65535x65535\n");
    assert_ne!(o.status.code(), Some(0));
    assert!(
        stderr(&o).contains("from 20x5 to 1000x500"),
        "{}",
        stderr(&o)
    );
    // `timeout` bounds a later wait-for.
    let started = Instant::now();
    let o = run("timeout.keys", b"timeout 1\nwait-for NEVER SHOWN\n");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("within 1 s"), "{}", stderr(&o));
    assert!(started.elapsed() < Duration::from_secs(60));
}

#[test]
fn counts_and_sizes_are_refused_outside_their_range() {
    let icub = fixture("icub.csv");
    let d = s(&icub);
    refused(
        &["simulate", "--data", d, "--pairs", "0"],
        "expected a number of pairs from 1 to 100000",
    );
    refused(
        &[
            "render",
            "--data",
            d,
            "--from-pair",
            "0,1",
            "--steps",
            "1",
            "--out",
            "/tmp/x",
        ],
        "from 2 to 1000",
    );
    refused(
        &[
            "render", "--data", d, "--grasp", "0", "--steps", "100000", "--out", "/tmp/x",
        ],
        "from 2 to 1000",
    );
    refused(
        &["eval", "--model", "/nonexistent", "--steps", "0"],
        "from 2 to 1000",
    );
    // A negative number is a value to check, not an unknown flag.
    let dir = tempfile::tempdir().expect("tempdir");
    refused(
        &[
            "train",
            "--data",
            d,
            "--out",
            s(&dir.path().join("m")),
            "--lr",
            "-1",
        ],
        "learning rate must be positive, got -1",
    );
    refused(
        &[
            "sweep",
            "--data",
            d,
            "--out",
            s(&dir.path().join("sw")),
            "--plugins",
            "/no/such/folder",
        ],
        "no folder '/no/such/folder'",
    );
}

#[test]
fn regrasps_keep_their_object_and_algorithms_are_listed_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = repo_root().join("data").join("icub.csv");
    let d = s(&data);
    // Grasps 0 and 1 of the bundled iCub data hold different objects.
    refused(
        &[
            "render",
            "--data",
            d,
            "--from-pair",
            "0,1",
            "--out",
            s(&dir.path().join("r")),
        ],
        "hold different objects",
    );
    refused(
        &["simulate", "--data", d, "--from-pair", "0,1"],
        "hold different objects",
    );
    let model = dir.path().join("m");
    let o = synergy([
        "train",
        "--data",
        d,
        "--out",
        s(&model),
        "--model",
        "pca",
        "--dz",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    refused(
        &[
            "eval",
            "--model",
            s(&model),
            "--algorithms",
            "a-star,a-star",
        ],
        "names a-star twice",
    );
}

#[test]
fn a_render_into_a_used_folder_leaves_no_stale_frames_and_spares_other_files() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("frames");
    let shadow = fixture("shadow.csv");
    let render = |steps: &str| {
        synergy([
            "render",
            "--data",
            s(&shadow),
            "--from-pair",
            "0,4",
            "--steps",
            steps,
            "--width",
            "64",
            "--height",
            "48",
            "--out",
            s(&out),
        ])
    };
    let o = render("5");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.join("frame_004.png").exists());
    let o = render("3");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.join("frame_002.png").exists());
    assert!(
        !out.join("frame_003.png").exists(),
        "a stale frame of the first render"
    );
    assert!(
        !out.join("frame_004.png").exists(),
        "a stale frame of the first render"
    );
    // A folder with other files is not a render folder: refused, the file kept.
    std::fs::write(out.join("notes.txt"), "keep").expect("write");
    let o = render("3");
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("notes.txt"), "{}", stderr(&o));
    assert!(out.join("notes.txt").exists());
}

#[test]
fn small_generations_work_and_their_table_counts_what_was_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("g.csv");
    let o = synergy([
        "data",
        "generate",
        "--hand",
        "icub",
        "--count",
        "5",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = std::fs::read_to_string(&out)
        .expect("written")
        .lines()
        .count()
        - 1;
    assert!(rows >= 5, "{rows} rows");
    let text = stdout(&o);
    assert!(
        text.contains(&format!("{rows} iCub grasps ({rows} kept")),
        "{text}"
    );
}

/// A CVAE trained 3 epochs on the fixture into `dir/m`.
fn tiny_model(dir: &Path) -> std::path::PathBuf {
    let model = dir.join("m");
    let o = synergy([
        "train",
        "--data",
        s(&fixture("icub.csv")),
        "--out",
        s(&model),
        "--epochs",
        "3",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    model
}

#[test]
fn model_info_is_plain_text_and_huge_numbers_stay_short() {
    let dir = tempfile::tempdir().expect("tempdir");
    let model = tiny_model(dir.path());
    let info = stdout(&synergy(["model", "info", s(&model)]));
    for debug in ["Some(", "[64, 64]", "{\""] {
        assert!(
            !info.contains(debug),
            "Rust debug text '{debug}' in:\n{info}"
        );
    }
    assert!(
        info.contains("64, 64 (tanh hidden, sigmoid output)"),
        "{info}"
    );
    // A pose value of 1e308 is written as 1e308, not 309 digits, and reads back exactly.
    let text = std::fs::read_to_string(repo_root().join("data").join("icub.csv")).expect("data");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    let row = lines.next().expect("row");
    let mut fields: Vec<&str> = row.split(',').collect();
    let last = fields.len() - 1;
    fields[last - 4] = "1e308"; // obj_pz: the loader checks poses only for being finite
    let odd = dir.path().join("odd.csv");
    // Two grasps of the object, as every object needs for test pairs.
    std::fs::write(&odd, format!("{header}\n{}\n{row}\n", fields.join(","))).expect("write");
    let back = dir.path().join("back.csv");
    let o = synergy(["data", "convert", s(&odd), s(&back)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let written = std::fs::read_to_string(&back).expect("converted");
    assert!(written.contains(",1e308,"), "{written}");
    assert!(written.lines().all(|l| l.len() < 1000));
}

#[test]
fn the_workbench_takes_the_dataset_options_of_every_reader() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = dir.path().join("s.keys");
    std::fs::write(&script, "assert Shadow\nassert N=438\nq\n").expect("write");
    // --hand without --data opens that hand's bundled dataset.
    let o = synergy([
        "tui",
        "--replay",
        s(&script),
        "--hand",
        "shadow",
        "--out",
        s(&dir.path().join("runs")),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The control: without it, the iCub's.
    let o = synergy([
        "tui",
        "--replay",
        s(&script),
        "--out",
        s(&dir.path().join("runs")),
    ]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn a_field_that_is_not_a_number_does_not_hide_the_other_problems_of_its_row() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(repo_root().join("data").join("icub.csv")).expect("data");
    let mut rows: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<String> = rows[0].split(',').map(str::to_string).collect();
    let col = |name: &str| header.iter().position(|h| h == name).expect("column");
    let mut f: Vec<String> = rows[4].split(',').map(str::to_string).collect();
    f[col("thumb_oppose")] = "abc".into();
    f[col("pinky")] = "300".into();
    rows[4] = f.join(",");
    let file = dir.path().join("g.csv");
    std::fs::write(&file, rows.join("\n") + "\n").expect("write");
    let o = synergy(["data", "check", s(&file)]);
    let out = stderr(&o) + &stdout(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        out.contains("g.csv:5:4 (thumb_oppose): expected a number, found 'abc'"),
        "{out}"
    );
    assert!(
        out.contains("g.csv:5:11 (pinky): angle 300 is outside the range"),
        "{out}"
    );
    assert!(out.contains("2 problems found"), "{out}");
}

#[test]
fn new_refusals_name_what_was_wrong() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = fixture("icub.csv");
    let out = dir.path().join("sw");
    for (param, says) in [
        ("beta", "--metric-param 'beta': expected NAME=VALUE"),
        (
            "beta=1",
            "--metric-param 'beta=1': no metric column takes it (metric columns: none)",
        ),
    ] {
        refused(
            &[
                "sweep",
                "--data",
                s(&data),
                "--out",
                s(&out),
                "--models",
                "pca,original",
                "--metric-param",
                param,
            ],
            says,
        );
    }
    refused(
        &["plugins", "list", "--plugin-timeout", "0"],
        "expected seconds more than 0 and at most 86400 (a day), got '0'",
    );
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").expect("write");
    refused(
        &["plugins", "list", "--plugins", s(&file)],
        "is not a folder: --plugins takes a folder of plugin libraries",
    );
    refused(
        &[
            "train",
            "--data",
            s(&data),
            "--out",
            s(&file),
            "--epochs",
            "1",
        ],
        "exists and is not a folder",
    );
}

/// A closed stderr (`… 2>&1 | head -2` once head has gone) is not a crash: the error is
/// dropped and the exit code still says the command failed (1), where `eprintln!` panicked
/// with 101. The negative control, an open stderr, gets the message.
#[test]
fn a_closed_stderr_drops_the_message_instead_of_panicking() {
    let run = |stderr: std::process::Stdio| {
        std::process::Command::new(synergy_tests::synergy_bin())
            .args([
                "train",
                "--data",
                "/nonexistent/grasps.csv",
                "--out",
                "/nonexistent/m",
            ])
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(stderr)
            .output()
            .expect("runs")
    };
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let closed = run(writer.into());
    assert_eq!(closed.status.code(), Some(1), "{closed:?}");
    let open = run(std::process::Stdio::piped());
    assert_eq!(open.status.code(), Some(1));
    assert!(
        !open.stderr.is_empty(),
        "the message reaches an open stderr"
    );
}

/// `--jobs 0` and an empty latent range are refused for what they are.
#[test]
fn zero_workers_and_an_empty_latent_range_are_refused_by_name() {
    let data = synergy_tests::fixture("icub.csv");
    let data = data.to_str().expect("utf-8");
    let o = synergy_tests::synergy(["sweep", "--data", data, "--out", "x", "--jobs", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        synergy_tests::stderr(&o).contains("expected a number of workers of at least 1, got '0'"),
        "{}",
        synergy_tests::stderr(&o)
    );
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("s");
    let o = synergy_tests::synergy([
        "sweep",
        "--data",
        data,
        "--out",
        out.to_str().expect("utf-8"),
        "--dz",
        "5..2",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        synergy_tests::stderr(&o)
            .contains("--dz '5..2': an empty range (it starts above its end; write 2..=5)"),
        "{}",
        synergy_tests::stderr(&o)
    );
}

/// A model whose weights hold a NaN (with a manifest that vouches for them) is refused by
/// name, instead of evaluating to "MSE NaN" with exit 0.
#[test]
fn a_model_with_a_non_finite_weight_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let model = tiny_model(dir.path());
    // Negative control: the model as trained evaluates.
    let o = synergy(["eval", "--model", s(&model), "--pairs", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The last f32 of the file becomes NaN; the manifest is given the new hash, so only the
    // value check can catch it.
    let weights = model.join("weights.safetensors");
    let mut bytes = std::fs::read(&weights).expect("weights");
    let n = bytes.len();
    bytes[n - 4..].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(&weights, &bytes).expect("write");
    let manifest = model.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).expect("manifest")).expect("JSON");
    m["weights_sha256"] = synergy::model::checkpoint::sha256_hex(&bytes).into();
    std::fs::write(&manifest, serde_json::to_string_pretty(&m).expect("JSON")).expect("write");
    refused(
        &["eval", "--model", s(&model), "--pairs", "2"],
        "holds a non-finite weight (NaN at element",
    );
}

/// Two files with the same grasps in one sweep are refused before any cell runs (they would
/// be the same cells, written twice at once); a held-out split with too few grasps for the
/// pairs asked says so.
#[test]
fn a_sweep_refuses_one_dataset_given_twice_and_says_when_pairs_run_short() {
    let dir = tempfile::tempdir().expect("tempdir");
    let copy = dir.path().join("copy.csv");
    std::fs::copy(fixture("icub.csv"), &copy).expect("copy");
    let out = dir.path().join("sw");
    refused(
        &[
            "sweep",
            "--data",
            s(&fixture("icub.csv")),
            "--data",
            s(&copy),
            "--models",
            "pca",
            "--dz",
            "2",
            "--out",
            s(&out),
        ],
        "hold the same grasps: give each dataset once",
    );
    assert!(!out.join("cells").exists(), "nothing ran");
    // Negative control, and the note: one of them runs; five grasps per object leave one
    // held out, so no pair can be drawn among them.
    let o = synergy([
        "sweep",
        "--data",
        s(&copy),
        "--models",
        "pca",
        "--dz",
        "2",
        "--pairs",
        "5",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("0 of the 5 test pairs asked for among the held-out grasps"),
        "{}",
        stderr(&o)
    );
}

/// `plugins check t.so` names the file in the current folder, as a shell user means it (dlopen
/// alone would search the library path for a bare name and find nothing).
#[test]
fn a_bare_library_name_is_the_file_in_the_current_folder() {
    let dir = tempfile::tempdir().expect("tempdir");
    let lib = synergy_tests::shipped_plugin("metric3_nearest_neighbour");
    std::fs::copy(&lib, dir.path().join("t.so")).expect("copy");
    let o = Command::new(synergy_bin())
        .current_dir(dir.path())
        .args(["plugins", "check", "t.so"])
        .stdin(Stdio::null())
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("symmetric positive definite"),
        "{}",
        stdout(&o)
    );
    // Negative control: a bare name with no such file is still "no such file".
    let o = Command::new(synergy_bin())
        .current_dir(dir.path())
        .args(["plugins", "check", "u.so"])
        .stdin(Stdio::null())
        .output()
        .expect("runs");
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("u.so: no such file"), "{}", stderr(&o));
}

/// `SYNERGY_SHADOW_HAND=` (set, empty) is as if unset: the model `scripts/setup` fetched is
/// used, instead of "could not load the model: : No such file".
#[test]
fn an_empty_shadow_hand_variable_counts_as_unset() {
    let run = |value: &str| {
        Command::new(synergy_bin())
            .env("SYNERGY_SHADOW_HAND", value)
            .args([
                "simulate",
                "--data",
                repo_root().join("data/shadow.csv").to_str().expect("utf-8"),
                "--from-pair",
                "54,81",
                "--json",
            ])
            .stdin(Stdio::null())
            .output()
            .expect("runs")
    };
    let o = run("");
    assert!(stdout(&o).contains("\"reason\""), "{}", stderr(&o));
    // Negative control: a folder without the model is named in the error.
    let o = run("/no/such/folder");
    assert!(
        stderr(&o).contains("/no/such/folder") && stderr(&o).contains("MuJoCo could not load"),
        "{}",
        stderr(&o)
    );
}

/// A Shadow model whose files are not the published ones (a joint range widened, an actuator's
/// gain ×10¹², the mount moved) is used with a note naming the file and both hashes, on
/// stderr; the control: an unchanged copy and the bundled
/// models of all three hands give no note (so the pinned hashes are the installed files').
#[test]
fn a_changed_hand_model_is_noted_when_used() {
    let dir = tempfile::tempdir().expect("tempdir");
    let assets = repo_root().join(".deps/shadow-hand/assets");
    let render = |root: Option<&Path>, hand: &str, out: &str| {
        let mut cmd = Command::new(synergy_bin());
        cmd.args([
            "render", "--hand", hand, "--grasp", "0", "--width", "64", "--height", "48",
        ])
        .arg("--out")
        .arg(dir.path().join(out))
        .stdin(Stdio::null());
        match root {
            Some(r) => cmd.env("SYNERGY_SHADOW_HAND", r),
            None => cmd.env_remove("SYNERGY_SHADOW_HAND"),
        };
        cmd.output().expect("runs")
    };
    let copy = |name: &str| {
        let to = dir.path().join(name);
        let o = Command::new("cp")
            .arg("-r")
            .arg(&assets)
            .arg(&to)
            .status()
            .expect("cp");
        assert!(o.success());
        to
    };
    let same = copy("same");
    let o = render(Some(&same), "shadow", "r-same");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("note:"), "{}", stderr(&o));
    for hand in ["icub", "shadow", "inspire"] {
        let o = render(None, hand, &format!("r-{hand}"));
        assert_eq!(o.status.code(), Some(0), "{hand}: {}", stderr(&o));
        assert!(!stderr(&o).contains("note:"), "{hand}: {}", stderr(&o));
    }
    for (name, file, from, to) in [
        (
            "range",
            "robot.xml",
            r#"range="-0.489 0.14""#,
            r#"range="-0.489 0.5""#,
        ),
        (
            "gain",
            "shared.xml",
            r#"joint="robot0:FFJ3" ctrlrange="-0.349 0.349" kp="1""#,
            r#"joint="robot0:FFJ3" ctrlrange="-0.349 0.349" kp="1e12""#,
        ),
        (
            "mount",
            "robot.xml",
            r#"name="robot0:hand mount" pos="1 1.25 0.15""#,
            r#"name="robot0:hand mount" pos="1 1.25 0.35""#,
        ),
    ] {
        let root = copy(name);
        let path = root.join("hand").join(file);
        let text = std::fs::read_to_string(&path).expect("read");
        assert!(
            text.contains(from),
            "{name}: the published {file} has {from}"
        );
        std::fs::write(&path, text.replacen(from, to, 1)).expect("write");
        let o = render(Some(&root), "shadow", &format!("r-{name}"));
        let said = stderr(&o);
        let note = format!(
            "note: the Shadow hand's model file {} is not the published one",
            path.display()
        );
        assert!(said.contains(&note), "{name}: {said}");
        assert!(
            said.contains("expected, found") && said.contains("scripts/setup"),
            "{name}: {said}"
        );
        // Said once per process, however often the model is read.
        assert_eq!(said.matches("note:").count(), 1, "{name}: {said}");
    }
}

/// A lock file planted as a link (to someone else's file) is refused by name, and the link's
/// target is left as it was; with the link gone, the same command runs.
/// `train` for 2 epochs of `data` into `out`, quietly: a command that takes an output lock.
fn short_train<'a>(data: &'a Path, out: &'a Path) -> [&'a str; 8] {
    [
        "train",
        "--data",
        s(data),
        "--out",
        s(out),
        "--epochs",
        "2",
        "--quiet",
    ]
}

#[test]
fn a_lock_planted_as_a_link_is_never_followed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, "precious").expect("write");
    let out = dir.path().join("m");
    let link = dir.path().join(".m.lock");
    std::os::unix::fs::symlink(&victim, &link).expect("symlink");
    let data = fixture("icub.csv");
    let train = short_train(&data, &out);
    refused(&train, "is a symbolic link: the lock of");
    assert_eq!(std::fs::read_to_string(&victim).expect("read"), "precious");
    // Nor through a named pipe (it would block, or feed the lock someone's data).
    std::fs::remove_file(&link).expect("unlink");
    let made = Command::new("mkfifo").arg(&link).status().expect("mkfifo");
    assert!(made.success());
    refused(&train, "is not a plain file: the lock of");
    std::fs::remove_file(&link).expect("unlink");
    let o = synergy(train);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).expect("read"), "precious");
}

/// A lock that cannot be made names what is in the way: a file where a folder should be (not
/// "File exists" of the folder), or the lock file itself in a folder that takes no new files
/// (not the folder as if it were missing). The control: the same `--out` beside, in a
/// folder, trains.
#[test]
fn a_lock_that_cannot_be_made_names_what_is_in_the_way() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("afile");
    std::fs::write(&file, "").expect("write");
    let data = fixture("icub.csv");
    for out in [file.join("m"), file.join("x").join("m")] {
        refused(
            &short_train(&data, &out),
            &format!(
                "{} is a file, not a folder: {} cannot be made inside it",
                file.display(),
                out.display()
            ),
        );
    }
    refused(
        &short_train(&data, Path::new("/proc/m")),
        "cannot create /proc/.m.lock, the lock of /proc/m",
    );
    let o = synergy(short_train(&data, &dir.path().join("m")));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// An `--out` that is a symbolic link to a folder means that folder: its lock is the folder's
/// (a process writing there refuses the command before it trains, naming its pid), the model
/// lands in the folder and the link stays a link to it. The control: the same command with no
/// one writing the folder runs. A link to nothing is refused by name.
#[test]
fn an_out_through_a_symbolic_link_is_the_folder_it_links_to() {
    let dir = tempfile::tempdir().expect("tempdir");
    let folder = dir.path().join("models");
    std::fs::create_dir(&folder).expect("mkdir");
    let link = dir.path().join("latest");
    std::os::unix::fs::symlink(&folder, &link).expect("symlink");
    let data = fixture("icub.csv");
    let train = short_train(&data, &link);
    {
        let _held = synergy::folder::FolderLock::acquire(&folder).expect("lock");
        refused(&train, &format!("pid {}", std::process::id()));
        assert!(!folder.join("manifest.json").exists());
    }
    let o = synergy(train);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(folder.join("manifest.json").exists() && folder.join("weights.safetensors").exists());
    let meta = std::fs::symlink_metadata(&link).expect("the link");
    assert!(
        meta.file_type().is_symlink(),
        "the link was replaced by a folder"
    );
    assert_eq!(std::fs::read_link(&link).expect("target"), folder);
    // A second train replaces the folder's model through the link as well (with --force, as
    // for the folder itself: the control of the link being the folder).
    refused(&train, "already holds a model: pass --force");
    let forced: Vec<&str> = train.iter().copied().chain(["--force"]).collect();
    let o = synergy(forced);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&link)
        .expect("the link")
        .file_type()
        .is_symlink());

    let dangling = dir.path().join("nowhere");
    std::os::unix::fs::symlink(dir.path().join("missing"), &dangling).expect("symlink");
    let mut to_nowhere = train;
    to_nowhere[4] = s(&dangling);
    refused(&to_nowhere, "which cannot be reached");
    assert!(!dir.path().join("missing").exists());
    // Nor a link to a file, which stays as it was.
    let file = dir.path().join("notes.txt");
    std::fs::write(&file, "mine").expect("write");
    let to_file = dir.path().join("to-file");
    std::os::unix::fs::symlink(&file, &to_file).expect("symlink");
    refused(&short_train(&data, &to_file), "which is not a folder");
    assert_eq!(std::fs::read_to_string(&file).expect("read"), "mine");
}

/// A 10 MB field is quoted cut, with its length, not whole: the message stays short. The
/// control: a short bad field is quoted whole.
#[test]
fn a_huge_bad_field_is_quoted_cut_with_its_length() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(fixture("icub.csv")).expect("fixture");
    let lines: Vec<&str> = text.lines().collect();
    let header = lines
        .iter()
        .position(|l| l.starts_with("object,"))
        .expect("header");
    let row: Vec<&str> = lines[header + 1].split(',').collect();
    let huge = "9x".repeat(5 * 1024 * 1024);
    for (name, field, says) in [
        ("huge.csv", huge.as_str(), "…' (10485760 bytes)"),
        ("short.csv", "abc", "expected a number, found 'abc'"),
    ] {
        let mut bad = row.clone();
        bad[3] = field;
        let mut out: Vec<String> = lines[..=header].iter().map(|l| l.to_string()).collect();
        out.push(bad.join(","));
        let file = dir.path().join(name);
        std::fs::write(&file, out.join("\n") + "\n").expect("write");
        let o = synergy(["data", "check", s(&file)]);
        assert_eq!(o.status.code(), Some(1), "{name}");
        let said = stdout(&o) + &stderr(&o);
        assert!(
            said.contains(says),
            "{name}: {}",
            &said[..said.len().min(400)]
        );
        assert!(
            said.len() < 4096,
            "{name}: {} bytes of messages",
            said.len()
        );
    }
}

/// A sequence over the cap is refused before anything is simulated, with its length and the
/// fix; one at the cap's scale below it (the control) reads.
#[test]
fn an_overlong_sequence_is_refused_with_its_length() {
    let dir = tempfile::tempdir().expect("tempdir");
    let spec = synergy_hands::Hand::named("icub").expect("bundled").spec();
    let header = spec.joint_names().collect::<Vec<_>>().join(",");
    let row = spec
        .joints
        .iter()
        .map(|j| format!("{}", j.min_deg))
        .collect::<Vec<_>>()
        .join(",");
    let file = dir.path().join("long.csv");
    let body: String =
        std::iter::repeat_n(format!("{row}\n"), synergy::sequence::MAX_TARGETS + 1).collect();
    std::fs::write(&file, format!("{header}\n{body}")).expect("write");
    let o = synergy([
        "simulate",
        "--data",
        "data/icub.csv",
        "--sequence",
        s(&file),
        "--start",
        "0",
        "--goal",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("10001 targets, at most 10000"),
        "{}",
        stderr(&o)
    );
    let short = dir.path().join("short.csv");
    std::fs::write(&short, format!("{header}\n{row}\n{row}\n")).expect("write");
    let o = synergy([
        "simulate",
        "--data",
        "data/icub.csv",
        "--sequence",
        s(&short),
        "--start",
        "0",
        "--goal",
        "1",
    ]);
    assert!(!stderr(&o).contains("at most 10000"), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("fewest fingers"),
        "replayed: {}",
        stdout(&o)
    );
}
