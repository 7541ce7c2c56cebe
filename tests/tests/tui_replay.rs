//! The terminal workbench driven by key scripts on the headless terminal (`synergy tui
//! --replay`): every screen, a training to completion, a pair in the latent view, a simulated
//! and rendered regrasp with real PNGs, and the error paths where the TUI reports and goes on.

use std::path::{Path, PathBuf};
use std::process::Output;

use synergy_tests::{fixture, hand_pixels, repo_root, stderr, stdout, synergy, test_plugins};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// [`replay`] with environment variables set (`Some`) or removed (`None`) for the program.
fn replay_env(dir: &Path, script: &str, size: &str, env: &[(&str, Option<&str>)]) -> Output {
    std::fs::write(dir.join("script.keys"), script).expect("write script");
    let mut cmd = std::process::Command::new(synergy_tests::synergy_bin());
    cmd.args([
        "tui",
        "--replay",
        s(&dir.join("script.keys")),
        "--size",
        size,
    ])
    .args([
        "--dump",
        s(&dir.join("screens")),
        "--out",
        s(&dir.join("runs")),
    ])
    .current_dir(repo_root());
    for (k, v) in env {
        match v {
            Some(v) => cmd.env(k, v),
            None => cmd.env_remove(k),
        };
    }
    cmd.output().expect("synergy runs")
}

/// Replay `script` (written to DIR/script.keys) with extra arguments; runs and renders go to
/// DIR/runs, screens to DIR/screens.
fn replay(dir: &Path, script: &str, size: &str, extra: &[&str]) -> Output {
    let file = dir.join("script.keys");
    std::fs::write(&file, script).expect("write script");
    let mut args: Vec<String> = vec![
        "tui".into(),
        "--replay".into(),
        s(&file).into(),
        "--size".into(),
        size.into(),
        "--dump".into(),
        s(&dir.join("screens")).into(),
        "--out".into(),
        s(&dir.join("runs")).into(),
    ];
    args.extend(extra.iter().map(|a| a.to_string()));
    synergy(args)
}

fn screen(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join("screens").join(format!("{name}.txt")))
        .unwrap_or_else(|e| panic!("screen {name}: {e}"))
}

#[track_caller]
fn assert_ok(o: &Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "stdout:\n{}\nstderr:\n{}",
        stdout(o),
        stderr(o)
    );
}

#[test]
fn the_tour_script_visits_every_screen_on_the_bundled_dataset() {
    // The README's example script, as shipped.
    let dir = tempfile::tempdir().expect("tempdir");
    let script = std::fs::read_to_string(repo_root().join("tests/replay/tour.keys"))
        .expect("tests/replay/tour.keys");
    let o = replay(dir.path(), &script, "120x40", &[]);
    assert_ok(&o);
    let ds = screen(dir.path(), "dataset");
    assert!(ds.contains("data/icub.csv"), "{ds}");
    assert!(ds.contains("grasps N 536"), "{ds}");
    assert!(ds.contains("Grasps per object (20 of 20)"), "{ds}");
    assert!(ds.contains("thumb_oppose"), "{ds}");
    let help = screen(dir.path(), "help");
    assert!(help.contains("open a dataset file"), "{help}");
    assert!(help.contains("Ctrl-C"), "{help}");
}

#[test]
fn a_malformed_dataset_is_listed_and_the_session_keeps_the_old_one() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("bad.csv");
    let good = std::fs::read_to_string(fixture("icub.csv")).expect("fixture");
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    // Row 3: a word for an angle; row 5: one field short.
    lines[3] = lines[3].replacen(|c: char| c.is_ascii_digit(), "x", 1);
    let mut short: Vec<&str> = lines[5].split(',').collect();
    short.pop();
    lines[5] = short.join(",");
    std::fs::write(&bad, lines.join("\n") + "\n").expect("write");
    let script = format!(
        "o\nC-u\ntype {}\nEnter\nwait\ndump after-bad\nassert could not be loaded\n\
         assert grasps N 536\nx\nassert-not could not be loaded\n\
         o\nC-u\ntype {}\nEnter\nwait\nassert grasps N 40\nb\nwait\nassert Inspire\nb\nwait\nassert Shadow\nb\nwait\nassert iCub\n",
        bad.display(),
        fixture("icub.csv").display()
    );
    let o = replay(dir.path(), &script, "120x40", &[]);
    assert_ok(&o);
    // The same file on the command line: the session opens on the bundled dataset and lists
    // the problems.
    let o = replay(
        dir.path(),
        "assert grasps N 536\nassert could not be loaded\nassert opened the bundled iCub dataset instead\n",
        "120x40",
        &["--data", s(&bad)],
    );
    assert_ok(&o);
    let after = screen(dir.path(), "after-bad");
    assert!(after.contains("bad.csv:4"), "{after}");
    assert!(after.contains("bad.csv:6"), "{after}");
    assert!(
        after.contains("problem(s); the dataset in use is unchanged"),
        "{after}"
    );
}

/// The workbench opens before its plugins are described: with a library that takes 3 s to load
/// (its constructor sleeps, as a hung one would until the time limit) and no description
/// cached, the first screens are drawn at once and say the plugins are coming (the status
/// line, the Metrics list and its title); keys wait for them, and then the plugin is listed.
/// The control: the library loading at once, from the same empty cache, is listed by the first
/// key.
#[test]
fn the_workbench_opens_before_its_plugins_are_described() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plugins = dir.path().join("plugins");
    std::fs::create_dir_all(&plugins).expect("mkdir");
    std::fs::copy(&test_plugins().faulty, plugins.join("libfaulty.so")).expect("copy");
    let script = "assert describing the plugins…\ndump first\n2\nassert test-faulty\n\
         assert-not describing\ndump listed\n";
    let run = |script: &str, load_ms: &str, cache: &str| {
        std::fs::write(dir.path().join("script.keys"), script).expect("write script");
        let mut cmd = std::process::Command::new(synergy_tests::synergy_bin());
        cmd.args([
            "tui",
            "--replay",
            s(&dir.path().join("script.keys")),
            "--size",
            "100x30",
        ])
        .args(["--dump", s(&dir.path().join("screens"))])
        .args(["--out", s(&dir.path().join("runs"))])
        .args(["--plugins", s(&plugins)])
        .env("SYNERGY_TEST_FAULTY_LOAD_MS", load_ms)
        .env("SYNERGY_CACHE_DIR", dir.path().join(cache))
        .current_dir(repo_root());
        cmd.output().expect("synergy runs")
    };
    let o = run(script, "3000", "cache-slow");
    assert_ok(&o);
    let first = screen(dir.path(), "first");
    assert!(first.contains("1 Dataset"), "{first}");
    let listed = screen(dir.path(), "listed");
    assert!(
        listed.contains("misbehaves on request") || listed.contains("test-faulty"),
        "{listed}"
    );
    // Loading at once: by the first key the plugins are there (the script's assertions hold
    // after the key; its first one, before any key, may or may not see them coming).
    let o = run(
        "2\nassert test-faulty\nassert-not describing\n",
        "0",
        "cache-quick",
    );
    assert_ok(&o);
}

#[test]
fn metrics_show_plugins_broken_libraries_and_g_as_parameters_change() {
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = test_plugins();
    // The test folder comes first: euclidean, test-faulty, then the shipped plugins.
    // Down to metric1, set alpha = 2 (then an out-of-range value, refused), grow d_z; then
    // the faulty test plugin: a panic and a non-SPD G are reported, and the session goes on.
    // G is computed off the UI thread: `wait` lets it arrive before an assertion reads it,
    // and a plugin that takes 3 s (fault 7) leaves the keys working meanwhile.
    let script = "2\nassert Libraries that failed to load\nassert not_a_library\n\
         j j\nassert m1-object-spread\nEnter\nC-u\ntype 2\nEnter\nassert alpha        2\n\
         wait\ndump metric1\nEnter\nC-u\ntype -5\nEnter\nassert is outside 0..=1000000\nEsc\n\
         + +\nassert d_z = 5\nwait\nassert SPD: yes\n\
         k\nassert test-faulty\nEnter\nC-u\ntype 1\nEnter\n\
         wait\nassert the metric failed\nEnter\nC-u\ntype 5\nEnter\nwait\nassert SPD: no\n\
         Enter\nC-u\ntype 0\nEnter\nwait\nassert SPD: yes\n\
         Enter\nC-u\ntype 7\nEnter\nassert computing G\nassert misbehaves on request\nj\nassert-not misbehaves on request\n\
         k\nwait\nassert SPD: yes\n\
         Enter\nC-u\ntype 2\nEnter\nwait\nassert training refuses\n\
         3\nassert test-faulty\ns\nwait\nassert failed: metric 'test-faulty'\n\
         assert G has a non-finite entry\n2\nassert test-faulty\n";
    let o = replay(dir.path(), script, "120x40", &["--plugins", s(&broken.dir)]);
    assert_ok(&o);
    let m = screen(dir.path(), "metric1");
    // metric1 at alpha = 2, beta = 1 on the bundled iCub data, d_z = 3: G's diagonal is
    // 2 × the off-diagonal + 1 … checked only loosely here (unit tests check the maths):
    // symmetric, three eigenvalues, SPD.
    assert!(m.contains("eigenvalues"), "{m}");
    assert!(m.contains("SPD: yes"), "{m}");
}

#[test]
fn train_read_results_pick_a_pair_simulate_and_render() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = dir.path().join("export.csv");
    let script = format!(
        "3\nj j Enter\nC-u\ntype 150\nEnter\nassert epochs   150\n\
         s\nwait\nassert finished: see the run below\ndump train\n\
         4\nassert run 1\nl l l l l s\nassert sorted by MSE\nx\nC-u\ntype {}\nEnter\n\
         assert wrote 1 rows\nx\nC-u\ntype {}\nEnter\nassert exists and was kept\ndump results\n\
         o\nEnter\nassert (78 cells)\nassert sweep  shadow\nj\nassert Sweep cell\n\
         5\nr\nassert Paths\nassert a-star\nassert geodesic\ndump latent\n\
         6\na a\nassert using the geodesic path\ns\nwait\nassert simulated:\ndump simulated\n\
         r\nwait\nassert frames rendered\n] ]\ndump rendered\n",
        csv.display(),
        csv.display()
    );
    let o = replay(
        dir.path(),
        &script,
        "120x40",
        &["--data", s(&fixture("icub.csv"))],
    );
    assert_ok(&o);
    // The second export kept the first file and took the next free name.
    assert!(csv.exists() && dir.path().join("export-2.csv").exists());
    let train = screen(dir.path(), "train");
    assert!(train.contains("epoch 150/150"), "{train}");
    // The model was saved with its evaluation.
    let runs: Vec<PathBuf> = std::fs::read_dir(dir.path().join("runs"))
        .expect("runs")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("manifest.json").exists())
        .collect();
    assert_eq!(runs.len(), 1, "{runs:?}");
    assert!(runs[0].join("eval/smoothness.csv").exists());
    let loss = std::fs::read_to_string(runs[0].join("loss.csv")).expect("loss.csv");
    assert_eq!(loss.lines().count(), 151, "header and 150 epochs");
    assert!(runs[0].join("loss.png").exists());
    let exported = std::fs::read_to_string(&csv).expect("exported CSV");
    assert!(
        exported.starts_with("source,hand,dataset,model,dz,kl,seed,status,epochs_run"),
        "{exported}"
    );
    assert!(
        exported.contains("icub.csv,euclidean,3,0.001,0,done,150,false,"),
        "{exported}"
    );
    let sim = screen(dir.path(), "simulated");
    assert!(
        sim.contains("success: held by") || sim.contains("failure:"),
        "{sim}"
    );
    assert!(sim.contains("goal ") && sim.contains("° RMS away"), "{sim}");
    if sim.contains("failure: contact lost") || sim.contains("failure: dropped") {
        // The failing step is marked on the joint chart.
        assert!(sim.contains("replay failed"), "{sim}");
    }
    // The frames exist and show the hand.
    let renders = dir.path().join("runs/renders");
    let folder = std::fs::read_dir(&renders)
        .expect("renders")
        .flatten()
        .next()
        .expect("a render folder")
        .path();
    let frames: Vec<PathBuf> = (0..)
        .map(|k| folder.join(format!("frame_{k:03}.png")))
        .take_while(|p| p.exists())
        .collect();
    assert!(frames.len() >= 2, "{frames:?}");
    for f in &frames {
        assert!(
            hand_pixels(f).0 > 320 * 240 / 100,
            "{} shows no hand",
            f.display()
        );
    }
    assert!(folder.join("sheet.png").exists());
    let shown = screen(dir.path(), "rendered");
    assert!(
        shown.contains(&format!("Frame 3/{}", frames.len())),
        "{shown}"
    );
    assert!(shown.contains('▀'), "no half-block preview:\n{shown}");
}

#[test]
fn training_can_be_cancelled_and_quitting_asks_while_a_job_runs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script =
        "3\nj j Enter\nC-u\ntype 1000000\nEnter\ns\nwait-for epoch\ns\nassert a job is running\n\
         q\nassert Quit and cancel it? y / n\nn\nassert-not Quit and cancel\n\
         c\nwait\nassert stopped: training was cancelled\n\
         j j j j Enter\nC-u\ntype 0,64\nEnter\nassert hidden: '0,64' is not\n";
    let o = replay(
        dir.path(),
        script,
        "120x40",
        &["--data", s(&fixture("icub.csv"))],
    );
    assert_ok(&o);
}

#[test]
fn screens_fit_80x24_and_follow_resizes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "assert 1 Dataset\nassert grasps N 536\nassert o open dataset · b open bundled\nassert ? all keys\n\
         2\nassert euclidean\n3\nassert Settings\n\
         4\nassert MSE\n5\nassert No run yet\n6\nassert No pair yet\n\
         resize 200x50\nassert iCub · N=536 · ? help\nresize 50x12\nassert The terminal is 50×12\nresize 79x24\nassert needs at least 80×24\n\
         resize 80x24\nassert 6 Regrasp\n";
    let o = replay(dir.path(), script, "80x24", &[]);
    assert_ok(&o);
}

#[test]
fn a_failed_assertion_exits_nonzero_with_the_line_and_the_screen() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = replay(dir.path(), "2\nassert no such text\n", "100x30", &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("script.keys:2: `assert no such text`: assertion failed"),
        "{err}"
    );
    assert!(err.contains("--- screen (100×30) ---"), "{err}");
    assert!(
        err.contains("Metrics (the highlighted one trains)"),
        "{err}"
    );
    // A script that does not parse is refused before anything runs, naming the line.
    let o = replay(dir.path(), "assert-not 1 Dataset\n", "100x30", &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("script.keys:1: `assert-not 1 Dataset`: assertion failed: the screen contains \"1 Dataset\""),
        "{}",
        stderr(&o)
    );
    let o = replay(dir.path(), "2\nTab Entr\n", "100x30", &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("script.keys:2: unknown key 'Entr'"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn mistakes_are_reported_in_the_status_line_and_the_session_goes_on() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A short run first (for the latent view), then one wrong move per screen, then a long
    // training that a second job may not interrupt; the last line's `wait` times out.
    let script = "3\nj j Enter\nC-u\ntype 30\nEnter\ns\nwait\n\
         5\nEnter Enter\nassert the goal must differ from the start\nEsc\nassert start cleared\n\
         2\nEnter\nassert the euclidean metric (G = I) has no parameters\n\
         1\no\nC-u\nEnter\nassert no file given\nEsc\n\
         4\no\nC-u\ntype /no/such/sweep\nEnter\nassert cannot read the sweep results\nEsc\n\
         3\nk\nEnter\nC-u\ntype 0\nEnter\nassert d_z: '0' is not a latent size in 1..=64\nEsc\n\
         j Enter\nC-u\ntype 0\nEnter\nassert epochs: '0' is not a number of epochs from 1 to 1000000\nEsc\n\
         j Enter\nC-u\ntype -1\nEnter\nassert w_KL: '-1' is not a finite weight >= 0\nEsc\n\
         j j j j Enter\nC-u\ntype 0\nEnter\nassert lr: '0' is not a positive learning rate\nEsc\n\
         j Enter\nC-u\ntype x\nEnter\nassert seed: 'x' is not a whole number >= 0\nEsc\n\
         k k k k k k Enter\nC-u\ntype 1000000\nEnter\ns\nwait-for epoch\n\
         1\nb\nassert a job is running (training run 2\nassert grasps N 40\n\
         wait 0.2\n";
    let o = replay(
        dir.path(),
        script,
        "120x40",
        &["--data", s(&fixture("icub.csv"))],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    // Every step before the last passed: the failure is the last line's.
    let last = script.lines().count();
    assert!(
        err.contains(&format!(
            "script.keys:{last}: `wait 0.2`: the job still runs after 0.2 s"
        )),
        "{err}"
    );
}

#[test]
fn the_screens_before_a_run_say_what_to_do_first() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script =
        "4\nx\nC-u\ntype out.csv\nEnter\nassert nothing to export: train a run or open a sweep\nEsc\n\
         5\nj\nassert no run yet: train one on the Train screen\n\
         6\ns\nassert no path: pick a pair on the Latent screen\n";
    let o = replay(dir.path(), script, "120x40", &[]);
    assert_ok(&o);
    assert!(!dir.path().join("out.csv").exists());
}

#[test]
fn without_a_terminal_the_workbench_says_what_to_run_instead() {
    // The test harness gives no terminal (stdin is null, stdout a pipe).
    let o = synergy(Vec::<&str>::new());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("the workbench needs a terminal (stdin and stdout are not one): run a subcommand (synergy --help), or replay a key script with synergy tui --replay FILE"),
        "{}",
        stderr(&o)
    );
    let o = synergy(["tui", "--replay", "/no/such/script.keys"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot read the key script /no/such/script.keys"),
        "{}",
        stderr(&o)
    );
}

/// A run trained with w_KL = 5 collapses: the status line and the Results screen say so in
/// words; the default weight (the control) is not flagged.
#[test]
fn a_collapsed_run_is_flagged_in_the_status_line_and_the_results() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "3\nj j Enter\nC-u\ntype 200\nEnter\nj Enter\nC-u\ntype 5\nEnter\ns\nwait\n\
         assert COLLAPSED: decode(μ) keeps\n4\nassert  collapsed\n\
         3\nEnter\nC-u\ntype 0.001\nEnter\ns\nwait\nassert-not COLLAPSED: decode\ndump healthy\n";
    let o = replay(dir.path(), script, "200x50", &[]);
    assert_ok(&o);
}

#[test]
fn a_plugin_file_replaced_with_cp_is_seen_on_reload_and_nothing_crashes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let user = dir.path().join("user-plugins");
    std::fs::create_dir(&user).expect("mkdir");
    let installed = user.join("libuser.so");
    std::fs::copy(synergy_tests::shipped_plugin("template"), &installed).expect("install");
    let faulty = test_plugins().faulty.clone();
    // While the script sleeps, the "rebuilt" plugin is copied over the installed file in
    // place (cp, not an atomic rename: what the author kit's install step does); `r` reloads.
    let screens = dir.path().join("screens");
    let watcher = {
        let (screens, installed) = (screens.clone(), installed.clone());
        std::thread::spawn(move || {
            let started = std::time::Instant::now();
            while !screens.join("before.txt").exists() {
                assert!(started.elapsed().as_secs() < 120, "the script never dumped");
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            std::fs::write(&installed, std::fs::read(&faulty).expect("read")).expect("cp");
        })
    };
    let script = "2\nwait\nassert template-scaled-identity\ndump before\nsleep 1500\n\
                  r\nwait\nassert test-faulty\nassert plugin(s) loaded, 0 failed\ndump after\nq\n";
    // Wide enough for the file column (it is left out when the names need the room).
    let o = replay(dir.path(), script, "200x50", &["--plugins", s(&user)]);
    watcher.join().expect("watcher");
    assert_ok(&o);
    let after = screen(dir.path(), "after");
    assert!(after.contains("libuser.so"), "{after}");
}

#[test]
fn a_dataset_still_loading_is_abandoned_with_esc_and_the_next_job_can_start() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 100 000 rows (~19 MB): long enough to load that Esc, pressed at once, finds it running.
    let text = std::fs::read_to_string(repo_root().join("data").join("icub.csv")).expect("data");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    let rows: Vec<&str> = lines.collect();
    let mut big = String::with_capacity(20_000_000);
    big.push_str(header);
    for i in 0..100_000 {
        big.push('\n');
        big.push_str(rows[i % rows.len()]);
    }
    big.push('\n');
    let file = dir.path().join("big.csv");
    std::fs::write(&file, big).expect("write");
    let script = format!(
        "1\no\nC-u\ntype {}\nEnter\nEsc\nassert the dataset in use is unchanged\n\
         assert N=536\no\nC-u\ntype {}\nEnter\nwait\nassert N=40\n",
        file.display(),
        fixture("icub.csv").display()
    );
    let o = replay(dir.path(), &script, "120x40", &[]);
    assert_ok(&o);
}

#[test]
fn runs_of_later_sessions_get_new_numbers_and_folders() {
    let dir = tempfile::tempdir().expect("tempdir");
    for session in 1..=2 {
        // The screen names the run by its folder's number (it used to say "run 1" for run-2).
        let script = format!(
            "3\nj j Enter\nC-u\ntype 20\nEnter\ns\nwait\nassert run {session} finished\nq\n"
        );
        let o = replay(
            dir.path(),
            &script,
            "120x40",
            &["--data", s(&fixture("icub.csv"))],
        );
        assert_ok(&o);
        let runs: Vec<String> = std::fs::read_dir(dir.path().join("runs"))
            .expect("runs")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("run-"))
            .collect();
        assert_eq!(runs.len(), session, "{runs:?}");
        assert!(
            runs.iter()
                .any(|n| n.starts_with(&format!("run-{session}-"))),
            "{runs:?}"
        );
    }
}

#[test]
fn a_refused_value_keeps_its_prompt_open_and_the_next_keys_edit_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    // "64,0" is refused; what is typed next goes into the prompt (it used to run as commands:
    // the "4" switched to the Results screen). Readline keys edit it: C-a, C-k, C-w.
    let script = "3\nj j j j j j Enter\nassert hidden: comma-separated positive widths\n\
         C-u\ntype 64,0\nEnter\nassert hidden: '64,0' is not\n\
         assert 64,0\nC-w\ntype 48\nEnter\nassert-not Results (\nassert hidden   64,48\n\
         k k k k Enter\nassert epochs: a number of epochs from 1 to 1000000\nC-a\nC-k\ntype 40\nEnter\n\
         assert epochs   40\n";
    let o = replay(dir.path(), script, "120x40", &[]);
    assert_ok(&o);
}

#[test]
fn edited_parameters_survive_a_plugin_reload() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "2\nj j\nassert m1-object-spread\nEnter\nC-u\ntype 2\nEnter\n\
         assert alpha        2\nr\nwait\nassert plugin(s) loaded\nassert alpha        2\n";
    let o = replay(dir.path(), script, "120x40", &[]);
    assert_ok(&o);
}

#[test]
fn results_page_jump_and_filter_a_sweep() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grid = repo_root().join("docs/results/study/grid");
    let script = format!(
        "4\no\nC-u\ntype {}\nEnter\nassert opened 78 cells\n\
         assert ━ shadow m3-nearest-neighbour\nassert ━ icub original\nassert  m1-object-spread \n\
         /\ntype shadow\nEnter\nassert 43 of 86 rows contain 'shadow'\nassert filter 'shadow': 43 rows\n\
         assert-not sweep  icub\nl l l s\nassert sorted by d_z (ascending)\n\
         G\nassert Reference row\nassert shadow stay: the same test pairs\ng\nassert -dz2-kl\n\
         PageDown\nassert -dz5-kl\nEnd\nassert Reference row\nHome\nassert -dz2-kl\n\
         /\nC-u\nEnter\nassert all 86 rows shown\nassert-not filter 'shadow'\nassert sweep  icub\n\
         /\ntype a-filter-long-enough-to-need-two-rows-of-the-status-line-at-120-columns-so-that-it-wraps-onto-a-second-row-end\nEnter\n\
         assert onto-a-second-row-end'\n",
        s(&grid)
    );
    let o = replay(dir.path(), &script, "120x40", &[]);
    assert_ok(&o);
    // At 80×24 the filter shows in the title, applies as it is typed, Esc in the prompt
    // goes back to the filter before it, and Esc on the screen clears it.
    let script = format!(
        "4\no\nC-u\ntype {}\nEnter\nassert opened 78 cells\n\
         /\ntype shad\nassert filter 'shad': 43 rows\ntype ow\nEnter\nassert filter 'shadow': 43 rows\n\
         /\nC-u\ntype icu\nassert filter 'icu': 43 rows\nEsc\nassert filter 'shadow': 43 rows\n\
         Esc\nassert filter cleared\nassert-not filter 'shadow'\n",
        s(&grid)
    );
    let o = replay(dir.path(), &script, "80x24", &[]);
    assert_ok(&o);
}

#[test]
fn dataset_lists_scroll_one_at_a_time_and_stop_at_their_end() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A file with 13 problems, one per line, for the problems panel.
    let mut bad = String::from("object,grasp,hand_finger,thumb_oppose,thumb_proximal,thumb_distal,index_proximal,index_distal,middle_proximal,middle_distal,pinky\n");
    for k in 0..13 {
        bad.push_str(&format!("1,1,{},0,0,0,0,0,0,0,0\n", 100 + k));
    }
    let file = dir.path().join("bad.csv");
    std::fs::write(&file, bad).expect("write");
    let j30 = vec!["j"; 30].join(" ");
    let script = format!(
        "assert ▸ Objects 1–\n{j30}\nassert –20 of 20\n\
         assert Yellow Box Large Side\nassert-not Ball Medium\nassert hand_finger\n\
         l\nassert j/k scroll the grasp types\nl\nassert ▸ Joint ranges\n{j30}\nassert pinky\n\
         o\nC-u\ntype {}\nEnter\nwait\nassert could not be loaded\n\
         l\nassert ▸ \nassert (1..\n{j30}\nassert ..13 of 13, h/l\nassert angle 112\nassert-not angle 100 \n",
        s(&file)
    );
    let o = replay(dir.path(), &script, "80x24", &[]);
    assert_ok(&o);
}

#[test]
fn the_mouse_opens_tabs_and_its_wheel_moves_in_lists() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grid = repo_root().join("docs/results/study/grid");
    // " 1 Dataset │ 2 Metrics │ 3 Train │ 4 Results …": column 14 is "2 Metrics", 11 the divider,
    // 38 "4 Results".
    let script = format!(
        "click 14 0\nassert euclidean\nclick 11 0\nassert euclidean\nclick 38 0\nassert MSE°²\n\
         o\nC-u\ntype {}\nEnter\nassert opened 78 cells\nassert j/k selects a row\n\
         scroll down\nassert-not j/k selects a row\nassert cell icub-\n\
         click 10 5\nassert cell icub-pca-dz9-\n\
         click 3 0\nassert ▸ Grasps per object\nscroll down 100 10\nassert ▸ Joint ranges\n",
        s(&grid)
    );
    let o = replay(dir.path(), &script, "120x40", &[]);
    assert_ok(&o);
    // A bad mouse line names its line and what it takes.
    let o = replay(dir.path(), "scroll sideways\n", "120x40", &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("`scroll` takes up or down"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_9_by_9_g_is_printed_as_the_width_allows_and_never_wrapped() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Metric 1 at d_z = 9: at 80×24 its eigenvalues stand for it; at 120×40 one decimal fits;
    // names stay whole and distinct either way.
    let script = "2\nj\nwait\n+ + + + + + +\nwait\nassert d_z = 9\nassert m1-object-spread \n\
         assert m3-nearest-neighbour \nassert G is 9×9: too wide to print here\nassert eigenvalues\n\
         resize 120x40\nassert-not too wide\nassert   0.4  0.3  0.3  0.3  0.3  0.3  0.3  0.3  0.3\n\
         assert SPD: yes\n";
    let o = replay(dir.path(), script, "80x24", &[]);
    assert_ok(&o);
}

#[test]
fn a_run_of_an_earlier_session_opens_as_a_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let runs = dir.path().join("runs");
    let model = runs.join("run-7-pca");
    let o = synergy([
        "train",
        "--data",
        s(&fixture("icub.csv")),
        "--out",
        s(&model),
        "--model",
        "pca",
        "--dz",
        "3",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let script = format!(
        "4\nm\nC-u\ntype {}\nEnter\nwait\nassert opened run 7 from\nassert run 7\n\
         m\nC-u\ntype {}\nEnter\nassert is open already, as run 7\nEsc\n\
         m\nC-u\ntype {}\nEnter\nassert is open already, as run 7\nEsc\n\
         m\nC-u\ntype {}\nEnter\nwait\nassert cannot read the model manifest\n\
         5\nassert Run 7 codes\n\
         4\nb\nassert run and sweep folder(s) found\nassert pca icub d_z 3\nassert sweep of 78 cells\n\
         assert sweep of 72 cells\nEsc\nassert-not Runs and sweeps in\n\
         b\nj\nEnter\nassert opened\nassert-not Runs and sweeps in\n",
        s(&model),
        s(&model),
        // The same folder spelled another way (as Tab completion or a user might).
        s(&runs.join("..").join("runs").join(".").join("run-7-pca")),
        s(dir.path())
    );
    let o = replay(
        dir.path(),
        &script,
        "120x40",
        &["--data", s(&fixture("icub.csv"))],
    );
    assert_ok(&o);
}

#[test]
fn results_at_80x24_show_whole_columns_and_say_how_many_are_off_screen() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grid = repo_root().join("docs/results/study/grid");
    // Chosen column first: moving to `interp` (column 10) brings it on screen.
    let script = format!(
        "4\no\nC-u\ntype {}\nEnter\nassert 6 more columns: h/l\nassert latent-nb \n\
         assert-not interp\nassert sweep  icub   pca \n\
         l l l l l l l l l\nassert interp\nassert 6 more columns: h/l\n\
         l\nassert geodesic\nassert 6 more columns: h/l\n",
        s(&grid)
    );
    let o = replay(dir.path(), &script, "80x24", &[]);
    assert_ok(&o);
}

#[test]
fn c_stops_a_training_from_another_screen() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The stop lands within a step: the "cancelling…" note may already be replaced by the
    // outcome when the frame after `c` is drawn, so the outcome is what is asserted.
    let script = "3\nj j Enter\nC-u\ntype 1000000\nEnter\ns\nwait-for epoch\n\
         4\nc\nwait\nassert training run 1 (euclidean, d_z = 3) stopped: training was cancelled\n\
         c\nassert-not cancelling\n";
    let o = replay(
        dir.path(),
        script,
        "120x40",
        &["--data", s(&fixture("icub.csv"))],
    );
    assert_ok(&o);
}

#[test]
fn the_results_say_which_row_is_chosen() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grid = repo_root().join("docs/results/study/grid");
    let script = format!(
        "4\nassert-not /86\no\nC-u\ntype {}\nEnter\nj j j\nassert row 3/86\nG\nassert row 86/86\n",
        s(&grid)
    );
    let o = replay(dir.path(), &script, "120x40", &[]);
    assert_ok(&o);
}

#[test]
fn the_latent_key_names_every_object_when_it_has_the_room() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A PCA run (field 0 toggles the model), then the Latent screen at 200×50 and at 80×24.
    // PCA says which settings it does not read (epochs and on), CVAE none (the control).
    let script = "3\nassert-not (unused)\nEnter\nassert epochs   500 (unused)\nassert seed     0 (unused)\n\
         assert-not d_z      3 (unused)\ns\nwait\n5\nassert codes\nassert • Pen\nassert • Cube Small\n\
         resize 80x24\nassert-not • Pen\nassert Run 1 codes\n";
    let o = replay(
        dir.path(),
        script,
        "200x50",
        &["--data", s(&fixture("icub.csv"))],
    );
    assert_ok(&o);
}

/// The marks `+` (held) and `x` (not held) inside the Latent plot of a dumped screen (left of
/// the plot's right border, between its top and bottom rows).
fn sample_marks(screen: &str) -> (usize, usize) {
    let rows: Vec<&str> = screen.lines().collect();
    let plot: Vec<String> = rows
        .iter()
        .skip(2)
        .take_while(|r| !r.starts_with('└'))
        .map(|r| r.chars().skip(1).take_while(|&c| c != '│').collect())
        .collect();
    let count = |m: char| plot.iter().map(|r| r.matches(m).count()).sum();
    (count('+'), count('x'))
}

/// `held K of N` from the Prior samples panel.
fn held_of(screen: &str) -> (usize, usize) {
    let at = screen.find("│held ").expect("a samples panel");
    let words: Vec<&str> = screen[at + "│".len()..]
        .split_whitespace()
        .take(4)
        .collect();
    let num = |w: &str| w.parse::<usize>().unwrap_or_else(|_| panic!("{words:?}"));
    (num(words[1]), num(words[3]))
}

#[test]
fn latent_samples_grasps_from_the_prior_and_holds_each_in_mujoco() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A CVAE run on the bundled iCub data, then `s` on the Latent screen twice (seeds 1 and 2), another object
    // (the samples are of the Ball Big only), back, and a third draw stopped with `c`.
    let script = "3\nj j Enter\nC-u\ntype 1000\nEnter\ns\nwait\n5\ns\nwait\n\
         assert Prior samples · seed 1\nassert grasps of the Ball Big from run 1's prior (seed 1)\n\
         dump first\ns\nwait\nassert Prior samples · seed 2\ndump second\n\
         l\nassert-not Prior samples\nh\nassert Prior samples · seed 2\n\
         s\nc\nwait\nassert stopped after\n";
    let o = replay(dir.path(), script, "120x40", &[]);
    assert_ok(&o);
    let first = screen(dir.path(), "first");
    let (held, n) = held_of(&first);
    assert_eq!(n, 20, "{first}");
    // Every sample is drawn; two in one character cell show as one mark.
    let (plus, cross) = sample_marks(&first);
    assert!(
        plus <= held && cross <= n - held,
        "{plus} + and {cross} x for {held} of {n}:\n{first}"
    );
    assert!(plus + cross >= 10 && held > 0 && plus > 0, "{first}");
    assert!(first.contains("+ sample held") && first.contains("x sample not held"));
    // Another seed draws other codes: the plot differs (the control of the seeding).
    let second = screen(dir.path(), "second");
    let plot = |s: &str| s.lines().skip(2).take(30).collect::<Vec<_>>().join("\n");
    assert_ne!(plot(&first), plot(&second));
    // The same seed in a new session gives the same codes and verdicts.
    let again = tempfile::tempdir().expect("tempdir");
    let o = replay(
        again.path(),
        "3\nj j Enter\nC-u\ntype 1000\nEnter\ns\nwait\n5\ns\nwait\ndump first\n",
        "120x40",
        &[],
    );
    assert_ok(&o);
    let repeat = screen(again.path(), "first");
    assert_eq!(plot(&first), plot(&repeat));
    assert_eq!(held_of(&first), held_of(&repeat));
}

#[test]
fn many_broken_plugin_files_scroll_in_their_panel() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plugins = dir.path().join("plugins");
    std::fs::create_dir_all(&plugins).expect("mkdir");
    for k in 0..6 {
        std::fs::write(plugins.join(format!("libbroken{k}.so")), b"not a library").expect("write");
    }
    let script = "2\nwait\nassert Failed to load: 1 of 6, PgDn/PgUp\n\
         PageDown PageDown\nassert Failed to load: 3 of 6\nassert libbroken2\nassert-not libbroken0\n\
         PageDown PageDown PageDown PageDown PageDown\nassert 6 of 6\nPageUp\nassert 5 of 6\n";
    let o = replay(dir.path(), script, "80x24", &["--plugins", s(&plugins)]);
    assert_ok(&o);
}

#[test]
fn a_run_whose_dataset_changed_since_is_refused_when_opened() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Trained on a copy of the fixture that is then changed (one angle).
    let data = dir.path().join("icub.csv");
    std::fs::copy(fixture("icub.csv"), &data).expect("copy");
    let model = dir.path().join("runs").join("run-4-pca");
    let o = synergy([
        "train",
        "--data",
        s(&data),
        "--out",
        s(&model),
        "--model",
        "pca",
        "--dz",
        "2",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&data).expect("read");
    let changed = text.replacen("\n1,", "\n2,", 1);
    assert_ne!(text, changed, "the fixture has a row of object 1");
    std::fs::write(&data, changed).expect("write");
    let script = format!(
        "4\nm\nC-u\ntype {}\nEnter\nwait\nassert which has changed since\nassert-not opened run 4\n",
        s(&model)
    );
    let o = replay(
        dir.path(),
        &script,
        "120x40",
        &["--data", s(&fixture("shadow.csv"))],
    );
    assert_ok(&o);
}

#[test]
fn the_workbench_runs_on_the_inspire_hand_a_hand_by_file_alone() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "1\nassert Inspire\ndump dataset\n\
                  3\nj j Enter\nC-u\ntype 120\nEnter\nassert epochs   120\n\
                  s\nwait\nassert finished: see the run below\n\
                  5\nr\nassert Paths\n\
                  6\ns\nwait\nassert simulated:\ndump simulated\n\
                  r\nwait\nassert frames rendered\ndump rendered\n";
    let data = repo_root().join("data/inspire.csv");
    let o = replay(dir.path(), script, "120x40", &["--data", s(&data)]);
    assert_ok(&o);
    let shown = screen(dir.path(), "dataset");
    assert!(shown.contains("thumb_rotation"), "{shown}");
    let sim = screen(dir.path(), "simulated");
    assert!(sim.contains("goal ") && sim.contains("° RMS away"), "{sim}");
    let folder = std::fs::read_dir(dir.path().join("runs/renders"))
        .expect("renders")
        .flatten()
        .next()
        .expect("a render folder")
        .path();
    let first = folder.join("frame_000.png");
    assert!(
        hand_pixels(&first).0 > 320 * 240 / 100,
        "{} shows no hand",
        first.display()
    );
}

#[test]
fn ctrl_c_quits_at_once_with_the_interrupted_exit_code() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = replay(dir.path(), "2\nC-c\n", "100x30", &[]);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    // The control: q quits normally.
    let o = replay(dir.path(), "2\nq\n", "100x30", &[]);
    assert_ok(&o);
}

#[test]
fn an_epoch_count_past_a_million_is_refused_where_it_is_typed() {
    // Refused with the reason, the old value kept and the field asked again; a million is
    // taken. The CLI refuses the same count.
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "3\nj j Enter\nC-u\ntype 100000000\nEnter\n\
                  assert epochs: '100000000' is not a number of epochs from 1 to 1000000\n\
                  assert epochs   500\n\
                  assert a number of epochs from 1 to 1000000\n\
                  C-u\ntype 1000000\nEnter\nassert epochs   1000000\n";
    let o = replay(dir.path(), script, "120x40", &[]);
    assert_ok(&o);
    let o = synergy([
        "train",
        "--data",
        "data/icub.csv",
        "--out",
        s(&dir.path().join("m")),
        "--epochs",
        "100000000",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("expected a number of epochs from 1 to 1000000, got '100000000'"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn at_80x24_the_second_of_two_problems_and_the_help_overlay_s_last_line_can_be_reached() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Two problems from one header typo; the second, with the did-you-mean, wraps over
    // several rows.
    let good = std::fs::read_to_string(fixture("icub.csv")).expect("fixture");
    let typo: String = good
        .lines()
        .map(|l| {
            if l.starts_with("object,") {
                l.replacen("thumb_oppose", "thumb_opose", 1)
            } else {
                l.to_string()
            }
        })
        .map(|l| l + "\n")
        .collect();
    let file = dir.path().join("typo.csv");
    std::fs::write(&file, typo).expect("write");
    let script = format!(
        "o\nC-u\ntype {}\nEnter\nwait\nassert could not be loaded\nl\nl\nl\n\
         assert 1..1 of 2\nj\nassert 2..2 of 2\n\
         assert 'thumb_oppose'?)\nj\nassert 2..2 of 2\nk\nassert 1..1 of 2\n\
         4\n?\nassert lines 1–\nassert-not Arrows and vim keys\nassert study (Enter opens)\n\
         G\nassert Arrows and vim keys\ng\nassert Results screen\nEsc\nassert-not Help ·\n",
        s(&file)
    );
    let o = replay(dir.path(), &script, "80x24", &[]);
    assert_ok(&o);
    // The negative control: at 120x40 everything fits, so neither list needs a position.
    let o = replay(
        dir.path(),
        &format!(
            "o\nC-u\ntype {}\nEnter\nwait\nassert 'thumb_oppose'?)\nassert-not 1..1 of 2\n4\n?\nassert Arrows and vim keys\nassert-not lines 1–\n",
            s(&file)
        ),
        "120x40",
        &[],
    );
    assert_ok(&o);
}

#[test]
fn the_key_bar_labels_are_whole_at_any_width() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Labels that were cut from their descriptions ("r render path's", "g/G first or").
    let script = "4\nassert g/G first/last row · / filter · o open sweep\nassert-not first or ·\n\
                  6\nassert r render PNGs · [ / ] previous/next frame · a next algorithm\n\
                  assert-not path's ·\n";
    let o = replay(dir.path(), script, "200x50", &[]);
    assert_ok(&o);
}

#[test]
fn under_no_color_the_five_paths_are_told_apart_by_letter_and_a_pair_keeps_its_marks() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "3\nj j Enter\nC-u\ntype 60\nEnter\ns\nwait\n5\nr\nwait\ndump latent\n\
                  assert S start grasp\nassert T goal grasp\n\
                  Enter\nassert the last pair's paths are cleared\nassert-not T goal grasp\n\
                  l\nassert cleared: a regrasp keeps its object\n";
    let o = replay_env(dir.path(), script, "120x40", &[("NO_COLOR", Some("1"))]);
    assert_ok(&o);
    let latent = screen(dir.path(), "latent");
    // The paths table and the key name each algorithm with its letter.
    for row in [
        "R real-neighbours",
        "L latent-neighbours",
        "A a-star",
        "I interpolation",
        "G geodesic",
    ] {
        assert!(latent.contains(row), "no '{row}' in\n{latent}");
    }
    // Each letter is drawn on the plot itself: a lone capital among the plot's dots.
    let plot: Vec<Vec<char>> = latent
        .lines()
        .skip(2)
        .map(|l| l.chars().skip(1).take_while(|c| *c != '│').collect())
        .collect();
    for letter in ['R', 'L', 'A', 'I', 'G', 'S'] {
        let alone = plot.iter().any(|row| {
            row.iter().enumerate().any(|(i, c)| {
                *c == letter
                    && !row.get(i + 1).is_some_and(|n| n.is_ascii_alphanumeric())
                    && !(i > 0 && row[i - 1].is_ascii_alphanumeric())
            })
        });
        assert!(alone, "no lone '{letter}' on the plot in\n{latent}");
    }
}

#[test]
fn c_stops_a_render_at_its_next_frame_and_nothing_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "3\nj j Enter\nC-u\ntype 40\nEnter\ns\nwait\n5\nr\nwait\n6\nr\nc\nwait\n\
                  assert stopped after\nassert nothing was written\nassert-not frames rendered\n\
                  r\nwait\nassert frames rendered\n";
    let o = replay(dir.path(), script, "120x40", &[]);
    assert_ok(&o);
    // The stopped render left no folder; the second one (the control) wrote its frames.
    let renders: Vec<_> = std::fs::read_dir(dir.path().join("runs/renders"))
        .expect("the renders folder")
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(renders.len(), 1, "{renders:?}");
    assert!(renders[0].join("sheet.png").is_file(), "{renders:?}");
}

#[test]
fn a_g_stopped_with_esc_leaves_no_other_g_under_the_plugin_s_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = test_plugins();
    // test-faulty at fault 0 (a valid G) first, then fault 10 (30 s in its constructor):
    // Esc stops it, and the fault-0 G must not stand in for it.
    let script = "2\nj\nassert test-faulty\nEnter\nC-u\ntype 0\nEnter\nwait\nassert SPD: yes\n\
                  Enter\nC-u\ntype 10\nEnter\nassert computing G\nEsc\n\
                  assert stopped computing G after\nassert no G for test-faulty\nassert-not SPD: yes\n\
                  Enter\nC-u\ntype 0\nEnter\nwait\nassert SPD: yes\nassert-not no G for\n";
    let o = replay(dir.path(), script, "120x40", &["--plugins", s(&broken.dir)]);
    assert_ok(&o);
}

#[test]
fn a_reload_shows_a_rebuilt_plugin_s_new_default_and_says_when_the_chosen_one_is_gone() {
    let dir = tempfile::tempdir().expect("tempdir");
    let user = dir.path().join("user-plugins");
    std::fs::create_dir(&user).expect("mkdir");
    let installed = user.join("libuser.so");
    let plugins = test_plugins();
    std::fs::copy(&plugins.faulty, &installed).expect("install");
    let rebuilt = plugins.faulty_default_7.clone();
    // The author rebuilds (the new build's default for `fault` is 7) while the script sleeps,
    // then deletes the file.
    let screens = dir.path().join("screens");
    let watcher = {
        let (screens, installed) = (screens.clone(), installed.clone());
        std::thread::spawn(move || {
            let started = std::time::Instant::now();
            let wait_for = |name: &str| {
                while !screens.join(name).exists() {
                    assert!(
                        started.elapsed().as_secs() < 120,
                        "the script never dumped {name}"
                    );
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
            };
            wait_for("before.txt");
            std::fs::write(&installed, std::fs::read(&rebuilt).expect("read")).expect("cp");
            wait_for("rebuilt.txt");
            std::fs::remove_file(&installed).expect("rm");
        })
    };
    let script = "2\nj\nassert test-faulty\nassert fault        0\ndump before\nsleep 1500\n\
                  r\nwait\nassert plugin(s) loaded, 0 failed\nassert fault        7\ndump rebuilt\nsleep 1500\n\
                  r\nassert test-faulty is no longer on the plugin search path\n\
                  3\nassert euclidean\n";
    let o = replay(dir.path(), script, "120x40", &["--plugins", s(&user)]);
    watcher.join().expect("watcher");
    assert_ok(&o);
}

#[test]
fn a_screen_s_note_does_not_follow_to_the_next_screen() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = "l\nassert j/k scroll the grasp types\n2\nassert-not j/k scroll the grasp types\n\
                  1\nl\nassert j/k scroll the joints\nTab\nassert-not j/k scroll the joints\n";
    let o = replay(dir.path(), script, "120x40", &[]);
    assert_ok(&o);
}

#[test]
fn without_a_utf8_locale_or_on_the_linux_console_plots_draw_blocks_not_braille() {
    let braille = |c: char| ('\u{2801}'..='\u{28ff}').contains(&c);
    for (lang, term, want_braille) in [
        ("C", "xterm", false),
        ("C.UTF-8", "linux", false),
        ("C.UTF-8", "xterm", true),
    ] {
        let dir = tempfile::tempdir().expect("tempdir");
        let o = replay_env(
            dir.path(),
            "3\nj j Enter\nC-u\ntype 30\nEnter\ns\nwait\ndump train\n",
            "120x40",
            &[
                ("LANG", Some(lang)),
                ("LC_ALL", None),
                ("LC_CTYPE", None),
                ("TERM", Some(term)),
            ],
        );
        assert_ok(&o);
        let train = screen(dir.path(), "train");
        assert_eq!(
            train.chars().any(braille),
            want_braille,
            "LANG={lang} TERM={term}:\n{train}"
        );
        if !want_braille {
            assert!(
                train.contains('█'),
                "LANG={lang} TERM={term}: no blocks\n{train}"
            );
        }
    }
}

#[test]
fn c_stops_a_training_that_waits_on_a_slow_plugin_s_g_at_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = test_plugins();
    // test-faulty at fault 10 takes 30 s for its G; the limit is 300 s. `c` kills the worker
    // (the message says the user stopped it, not that it timed out).
    let script = "2\nj\nassert test-faulty\nEnter\nC-u\ntype 10\nEnter\n3\ns\n\
                  wait-for computing G with the metric plugin\nc\nwait\n\
                  assert stopped by the user\nassert-not timed out\n";
    let o = replay(
        dir.path(),
        script,
        "120x40",
        &["--plugins", s(&broken.dir), "--plugin-timeout", "300"],
    );
    assert_ok(&o);
}
