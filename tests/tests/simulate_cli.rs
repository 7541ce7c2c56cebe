//! `synergy simulate`: regrasps replayed in MuJoCo from the bundled grasps.

use std::path::Path;

use synergy_tests::{fixture, repo_root, stderr, stdout, synergy};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn regrasps_are_judged_by_contact_with_the_reason_for_failures() {
    let icub = repo_root().join("data/icub.csv");
    // A same-object pair from the seeded draw replays to success.
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--pairs",
        "6",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    // Measured: 2 of these 6 succeed; the others fail with their reason (contact lost, goal
    // missed), each a judged outcome.
    assert!(v["successful"].as_u64().expect("count") >= 1, "{v}");
    let ok = v["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .find(|p| p["outcome"]["success"] == true)
        .expect("a successful pair");
    let (a, b) = (ok["a"].as_u64().expect("a"), ok["b"].as_u64().expect("b"));

    let pair = format!("{a},{b}");
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--from-pair",
        &pair,
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["steps"].as_array().map(Vec::len), Some(9));
    assert!(v["steps"][0]["fingers"].as_u64() >= Some(2), "{v}");

    // Opening the hand completely loses the object: a failure with its step and reason. A
    // sequence is judged against a goal grasp, so --goal is required.
    let dir = tempfile::tempdir().expect("tempdir");
    let seq = dir.path().join("open.csv");
    std::fs::write(&seq, "hand_finger,thumb_oppose,thumb_proximal,thumb_distal,index_proximal,index_distal,middle_proximal,middle_distal,pinky\n0,0,0,0,0,0,0,0,0\n0,0,0,0,0,0,0,0,0\n0,0,0,0,0,0,0,0,0\n").expect("write");
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--sequence",
        s(&seq),
        "--start",
        &a.to_string(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--goal is required: {}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("--goal"), "{}", stderr(&o));
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--sequence",
        s(&seq),
        "--start",
        &a.to_string(),
        "--goal",
        &b.to_string(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let text = stdout(&o);
    assert!(
        text.contains("failure: start jump")
            || text.contains("failure: contact lost at step")
            || text.contains("failure: dropped at step"),
        "{text}"
    );

    // The same opening as JSON: arrays in column order, or objects by joint name.
    let json = dir.path().join("open.json");
    let names = [
        "hand_finger",
        "thumb_oppose",
        "thumb_proximal",
        "thumb_distal",
        "index_proximal",
        "index_distal",
        "middle_proximal",
        "middle_distal",
        "pinky",
    ];
    let by_name: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .map(|n| (n.to_string(), serde_json::json!(0.0)))
        .collect();
    std::fs::write(
        &json,
        serde_json::json!([[0, 0, 0, 0, 0, 0, 0, 0, 0], by_name]).to_string(),
    )
    .expect("write");
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--sequence",
        s(&json),
        "--start",
        &a.to_string(),
        "--goal",
        &b.to_string(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["steps"].as_array().map(Vec::len), Some(2), "{v}");
    std::fs::write(&json, "[[1, 2]]").expect("write");
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--sequence",
        s(&json),
        "--start",
        "0",
        "--goal",
        "1",
    ]);
    assert!(
        stderr(&o).contains("open.json: target 0 has 2 angles, the iCub hand has 9"),
        "{}",
        stderr(&o)
    );

    // Bad inputs: a target beyond a joint limit, a malformed sequence, an index out of range,
    // a dataset without object poses.
    std::fs::write(&seq, "hand_finger,thumb_oppose,thumb_proximal,thumb_distal,index_proximal,index_distal,middle_proximal,middle_distal,pinky\n0,0,0,0,0,0,0,0,300\n").expect("write");
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--sequence",
        s(&seq),
        "--start",
        "0",
        "--goal",
        "1",
    ]);
    assert!(
        stderr(&o).contains("joint limit: step 0 sets pinky = 300, outside 0..270 degrees"),
        "{}",
        stderr(&o)
    );
    std::fs::write(&seq, "hand_finger,thumb_oppose\n1,x\n").expect("write");
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--sequence",
        s(&seq),
        "--start",
        "0",
        "--goal",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no column 'thumb_proximal'"),
        "{}",
        stderr(&o)
    );
    let o = synergy(["simulate", "--data", s(&icub), "--from-pair", "0,9999"]);
    assert!(
        stderr(&o).contains("grasp index 9999 is out of range"),
        "{}",
        stderr(&o)
    );
    let o = synergy([
        "simulate",
        "--data",
        s(&fixture("shadow.csv")),
        "--from-pair",
        "0,1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("the dataset has no object poses"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn model_paths_replay_in_simulation_and_sweeps_record_the_rate() {
    let dir = tempfile::tempdir().expect("tempdir");
    let icub = repo_root().join("data/icub.csv");
    let model = dir.path().join("pca");
    let o = synergy([
        "train",
        "--data",
        s(&icub),
        "--model",
        "pca",
        "--dz",
        "4",
        "--out",
        s(&model),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = synergy([
        "simulate",
        "--data",
        s(&icub),
        "--model",
        s(&model),
        "--pairs",
        "4",
        "--algorithm",
        "a-star",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["pairs"].as_array().map(Vec::len), Some(4));
    let ok = v["successful"].as_u64().expect("count") + v["failed"].as_u64().expect("count");
    assert_eq!(ok, 4);

    // --render writes each pair's replay; --hand picks the bundled dataset of that hand.
    let frames = dir.path().join("frames");
    let o = synergy([
        "simulate",
        "--hand",
        "shadow",
        "--pairs",
        "1",
        "--seed",
        "2",
        "--render",
        s(&frames),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let pair = std::fs::read_dir(&frames)
        .expect("frames")
        .flatten()
        .next()
        .expect("a pair folder")
        .path();
    assert!(pair
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with("pair_")));
    assert!(pair.join("sheet.png").exists() && pair.join("frame_009.png").exists());
    let o = synergy([
        "render",
        "--hand",
        "shadow",
        "--grasp",
        "1",
        "--camera",
        "top",
        "--out",
        s(&dir.path().join("cam")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no camera 'top' in the scene: expected one of front, side"),
        "{}",
        stderr(&o)
    );

    let out = dir.path().join("sweep");
    let o = synergy([
        "sweep",
        "--data",
        s(&icub),
        "--models",
        "pca",
        "--dz",
        "3",
        "--pairs",
        "4",
        "--simulate",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("regrasps succeeded in simulation"),
        "{}",
        stderr(&o)
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).expect("results");
    let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).expect("row").split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "simulation_success_pct")
        .expect("column");
    let pct: f64 = row[col].parse().expect("a percentage");
    assert!((0.0..=100.0).contains(&pct));
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(report.contains("regrasp success in simulation"), "{report}");
    assert!(report.contains("Table 5.1"), "{report}");
    assert!(out.join("pairs_icub.csv").exists());
    // Reference rows beside the model: the line, the jump and the controls on the same 4
    // pairs, with the model paired against the line.
    let refs: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("references.json")).expect("references"),
    )
    .expect("JSON");
    let paths: Vec<&str> = refs
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| r["path"].as_str().expect("path"))
        .collect();
    // The test pairs, then (with the default held-out split) the calibration pairs.
    assert_eq!(
        paths,
        ["interpolation", "jump", "wrong-grasp", "stay"].repeat(2)
    );
    for r in refs.as_array().expect("rows") {
        assert_eq!(
            r["tally"]["outcomes"].as_array().expect("outcomes").len(),
            4
        );
    }
    assert!(
        report.contains("Reference rows: the same test pairs with no model"),
        "{report}"
    );
    assert!(
        report.contains("| icub | joint-space line (no model) |"),
        "{report}"
    );
    assert!(report.contains("Δ vs line (95 % CI)"), "{report}");
    // A resumed sweep reuses them (the file is unchanged, byte for byte).
    let before = std::fs::read(out.join("references.json")).expect("references");
    let o = synergy([
        "sweep",
        "--data",
        s(&icub),
        "--models",
        "pca",
        "--dz",
        "3",
        "--pairs",
        "4",
        "--simulate",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(out.join("references.json")).expect("references"),
        before
    );
}

/// The success test must reject paths that do not perform the regrasp: staying at the start,
/// opening the hand, going to a random posture or to another object's grasp all fail for
/// nearly every pair, each with its reason; the joint-space interpolation between the recorded
/// grasps succeeds for most. Judged by the tolerance alone (`--goal-test tolerance`): under the
/// identity test the line itself rarely ends in its goal grasp (see
/// `the_goal_test_tells_the_goal_from_its_nearest_neighbour`).
#[test]
fn negative_controls_fail_and_interpolation_succeeds() {
    let run = |hand: &str, control: &str| -> serde_json::Value {
        let o = synergy([
            "simulate",
            "--hand",
            hand,
            "--pairs",
            "30",
            "--control",
            control,
            "--goal-test",
            "tolerance",
            // The figures below were measured at the tolerance and goal reference of that
            // time.
            "--goal-tolerance",
            "10",
            "--goal-reference",
            "recorded",
            "--json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        serde_json::from_str(&stdout(&o)).expect("JSON")
    };
    let reasons = |v: &serde_json::Value| -> Vec<String> {
        v["pairs"]
            .as_array()
            .expect("pairs")
            .iter()
            .map(|p| p["outcome"]["reason"].as_str().expect("reason").to_string())
            .collect()
    };
    for hand in ["icub", "shadow"] {
        let interp = run(hand, "interpolation");
        let ok = interp["successful"].as_u64().expect("count");
        // Measured: 16 / 22 of 30 (iCub / Shadow).
        assert!(ok >= 14, "{hand}: interpolation succeeded for only {ok}/30");
        for (control, expected) in [
            // Staying put misses the goal; now and then the start grasp itself, replayed
            // with targets at its recorded angles, loses a finger's contact first.
            ("stay", &["goal-missed", "not-held", "contact-lost"][..]),
            (
                "open",
                &["contact-lost", "dropped", "not-held", "goal-missed"][..],
            ),
            (
                "random",
                &["goal-missed", "contact-lost", "dropped", "not-held"][..],
            ),
            (
                "other-object",
                &["goal-missed", "contact-lost", "dropped", "not-held"][..],
            ),
        ] {
            let v = run(hand, control);
            let ok = v["successful"].as_u64().expect("count");
            // Measured: stay 7 / 6, open 0 / 0, random 0 / 0, other-object 2 / 0 of 30 (iCub /
            // Shadow); the stay pairs that pass have grasps within the tolerance of each other
            // as the hand holds them (same-type grasps of one object differ by the jitter).
            assert!(ok <= 8, "{hand} {control}: {ok}/30 succeeded");
            for r in reasons(&v).iter().filter(|r| *r != "success") {
                assert!(
                    expected.contains(&r.as_str()),
                    "{hand} {control}: reason {r}"
                );
            }
            assert!(ok < interp["successful"].as_u64().expect("count"));
            if control == "stay" {
                let missed = reasons(&v).iter().filter(|r| *r == "goal-missed").count();
                assert!(missed >= 20, "{hand} stay: only {missed} goal misses");
            }
        }
    }
    // A tolerance that is not a non-negative number of degrees is refused by every command
    // that takes one, before any work.
    for cmd in [
        &["simulate", "--pairs", "2"][..],
        &["eval", "--model", "/no/such/model"][..],
        &["sweep", "--data", "x.csv", "--out", "y"][..],
    ] {
        let mut args = cmd.to_vec();
        args.push("--goal-tolerance=-1");
        let o = synergy(&args);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}");
        assert!(
            stderr(&o).contains(
                "expected a non-negative number of degrees (RMS over the hand's joints), got '-1'"
            ),
            "{cmd:?}: {}",
            stderr(&o)
        );
    }
    // Staying still is a goal miss with the distance named.
    let o = synergy([
        "simulate",
        "--hand",
        "icub",
        "--pairs",
        "3",
        "--control",
        "stay",
    ]);
    assert!(
        stdout(&o).contains("failure: goal missed by"),
        "{}",
        stdout(&o)
    );
    // Judged by the tolerance alone, a looser tolerance lets a standing hand "succeed": the
    // tolerance is what decides there. The identity test still fails it: the hand ends in
    // the start grasp, nearer to it than to the goal.
    let stay_at = |goal_test: &str| -> serde_json::Value {
        serde_json::from_str(&stdout(&synergy([
            "simulate",
            "--hand",
            "icub",
            "--pairs",
            "30",
            "--control",
            "stay",
            "--goal-tolerance",
            "90",
            "--goal-test",
            goal_test,
            "--json",
        ])))
        .expect("JSON")
    };
    let v = stay_at("tolerance");
    assert!(v["successful"].as_u64() >= Some(25), "{v}");
    let v = stay_at("identity");
    assert!(v["successful"].as_u64() <= Some(3), "{v}");
}

/// Pairs replayed in parallel (one scene per object group) give exactly what one scene
/// replaying them in turn gives: every replay starts from a reset state.
#[test]
fn parallel_replays_equal_sequential_ones() {
    use synergy::dataset::{csv, prepare::draw_pairs, LoadOptions};
    use synergy::eval::{simulate_all, simulate_targets};
    use synergy::regrasp::{ramp, Task};
    use synergy_hands::grasp::ReplayExtent;
    let ds = csv::read(&repo_root().join("data/icub.csv"), &LoadOptions::default()).expect("data");
    let tasks: Vec<(Task, Option<Vec<Vec<f64>>>)> = draw_pairs(ds.labels(), 10, 3)
        .into_iter()
        .map(|(a, b)| {
            (
                Task::new(a, b, 10.0),
                Some(ramp(ds.grasp(a), ds.grasp(b), 5)),
            )
        })
        .collect();
    let parallel = simulate_all(&ds, tasks.clone(), ReplayExtent::Whole).expect("parallel");
    let mut scenes = std::collections::BTreeMap::new();
    // In reverse, so each scene also meets its pairs in another order.
    let mut sequential: Vec<_> = tasks
        .into_iter()
        .rev()
        .map(|(task, t)| {
            simulate_targets(
                &ds,
                &mut scenes,
                task,
                t.expect("targets"),
                ReplayExtent::Whole,
            )
            .expect("runs")
        })
        .collect();
    sequential.reverse();
    assert_eq!(parallel.len(), 10);
    assert_eq!(parallel, sequential);
    // Negative control: other targets give other verdicts, so the equality above means something.
    let a = parallel[0].a;
    let other = simulate_targets(
        &ds,
        &mut scenes,
        Task::new(a, parallel[0].b, 10.0),
        vec![ds.grasp(a).iter().map(|v| v * 0.5).collect()],
        ReplayExtent::Whole,
    )
    .expect("runs");
    assert_ne!(other.verdict, parallel[0].verdict);
}

/// A sweep replays until the first failing step (`ReplayExtent::UntilFailure`); on every pair of
/// the shipped study (both hands' `pairs_*.csv`), for the joint-space line and the one-step
/// jump, that gives each replay's outcome — failure reason and its numbers —, success and
/// passing tolerance exactly as the whole replay does, while the replays that failed on the
/// way run fewer steps and no hold test. Reusing a replay of identical targets gives the
/// replay itself. The first pairs of each hand are judged in place (the default: a failure on
/// the way is final under either reference), the others against recorded states (in place
/// costs about 3.5× the replay time).
#[test]
fn a_replay_stopped_at_its_failing_step_keeps_the_whole_replays_verdict() {
    use synergy::dataset::{csv, LoadOptions};
    use synergy::eval::simulate_all;
    use synergy::regrasp::{baseline_targets, simulate_all_reusing, Baseline, GoalReference, Task};
    const IN_PLACE_PAIRS: usize = 15;
    use synergy_hands::grasp::ReplayExtent;
    let mut stopped = 0;
    let mut compared = 0;
    for hand in ["icub", "shadow"] {
        let root = repo_root();
        let ds = csv::read(
            &root.join(format!("data/{hand}.csv")),
            &LoadOptions::default(),
        )
        .expect("data");
        let pairs_csv = root.join(format!("docs/results/study/grid/pairs_{hand}.csv"));
        let pairs: Vec<(usize, usize)> = std::fs::read_to_string(&pairs_csv)
            .expect("the study's pairs")
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("a,"))
            .map(|l| {
                let f: Vec<usize> = l.split(',').map(|v| v.parse().expect("index")).collect();
                (f[0], f[1])
            })
            .collect();
        assert_eq!(pairs.len(), 100, "{}", pairs_csv.display());
        for baseline in [Baseline::Interpolation, Baseline::Jump] {
            let tasks: Vec<_> = pairs
                .iter()
                .enumerate()
                .map(|(i, &(a, b))| {
                    let targets = baseline_targets(&ds, baseline, (a, b), 9, 0);
                    let mut task = Task::new(a, b, 12.5);
                    assert_eq!(task.reference, GoalReference::InPlace, "the default");
                    if i >= IN_PLACE_PAIRS {
                        task.reference = GoalReference::Recorded;
                    }
                    (task, Some(targets))
                })
                .collect();
            let whole = simulate_all(&ds, tasks.clone(), ReplayExtent::Whole).expect("whole");
            let short =
                simulate_all(&ds, tasks.clone(), ReplayExtent::UntilFailure).expect("stopped");
            for (w, s) in whole.iter().zip(&short) {
                let (wv, sv) = (w.verdict.as_ref().unwrap(), s.verdict.as_ref().unwrap());
                let what = format!("{hand} {baseline:?} {}→{}", w.a, w.b);
                assert_eq!(wv.outcome, sv.outcome, "{what}");
                assert_eq!(w.success(), s.success(), "{what}");
                assert_eq!(
                    wv.passing_tolerance_deg().map(f64::to_bits),
                    sv.passing_tolerance_deg().map(f64::to_bits),
                    "{what}"
                );
                // A replay that failed on the way stops at that step; any other is whole.
                match wv.outcome.step() {
                    Some(k) if wv.outcome.reason() != "start-jump" => {
                        assert_eq!(sv.measures.hold_fingers, 0, "{what}: no hold test");
                        assert!(k < w.targets.len(), "{what}");
                        stopped += usize::from(k + 1 < w.targets.len());
                    }
                    _ => assert_eq!(wv, sv, "{what}: a replay that did not fail on the way"),
                }
                compared += 1;
            }
            // Reuse: a task with the same targets takes the replay made (planted with a grip
            // no simulation gives, to show it was taken, not made again); one bit of
            // difference in the targets replays it.
            let mut done: Vec<_> = tasks
                .iter()
                .map(|t| t.0)
                .zip(short.iter().cloned())
                .collect();
            done.truncate(3);
            for (_, p) in &mut done {
                p.verdict.as_mut().unwrap().measures.max_grip_force_n = -1.0;
            }
            let mut few = tasks[..3].to_vec();
            let t = few[2].1.as_mut().unwrap();
            t[0][0] = f64::from_bits(t[0][0].to_bits() ^ 1);
            let again =
                simulate_all_reusing(&ds, few, ReplayExtent::UntilFailure, &done).expect("reused");
            let grip = |p: &synergy::regrasp::SimulatedPair| {
                p.verdict.as_ref().unwrap().measures.max_grip_force_n
            };
            assert_eq!(
                again[..2],
                done.iter().map(|d| d.1.clone()).collect::<Vec<_>>()[..2]
            );
            assert!(grip(&again[2]) >= 0.0, "{:?}", again[2]);
        }
    }
    assert_eq!(compared, 400);
    // Negative control of the saving: some replays did stop before their last step.
    assert!(stopped >= 20, "only {stopped} replays stopped early");
}

/// Successes of `simulate --pairs 30` on the bundled iCub data for a joint-space path and a
/// goal test, with `more` arguments, read from the JSON.
fn successes_with(control: &str, goal_test: &str, more: &[&str]) -> usize {
    let mut args = vec![
        "simulate",
        "--data",
        "data/icub.csv",
        "--pairs",
        "30",
        "--control",
        control,
        "--goal-test",
        goal_test,
        "--json",
    ];
    args.extend(more);
    let o = synergy(args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["pairs"].as_array().map(Vec::len), Some(30));
    let reference = if more.contains(&"recorded") {
        "recorded"
    } else {
        "in-place"
    };
    assert_eq!(
        v["goal_reference"], reference,
        "the JSON records the reference"
    );
    v["successful"].as_u64().expect("successful") as usize
}

/// [`successes_with`] on the training pairs, goals held from their recorded states.
fn successes_of(control: &str, goal_test: &str) -> usize {
    successes_with(control, goal_test, &["--goal-reference", "recorded"])
}

/// The goal test identifies the grasp: staying put passes at most 10 % of the 30 pairs and a
/// ramp to the goal's nearest other grasp of the same object at most 20 % (on the real iCub
/// hand, whose coupled fingers settle some grasps of an object within a few degrees of each
/// other: 5 of 30, the line 9); without the identity check (`--goal-test tolerance`, the
/// negative control) the wrong grasp passes again, about as often as the goal itself (23, 23).
#[test]
fn the_goal_test_tells_the_goal_from_its_nearest_neighbour() {
    let wrong = successes_of("wrong-grasp", "identity");
    let stay = successes_of("stay", "identity");
    let line = successes_of("interpolation", "identity");
    assert!(wrong <= 6, "wrong grasp passed {wrong} of 30");
    assert!(stay <= 3, "stay passed {stay} of 30");
    assert!(
        line >= wrong,
        "the line ({line}) below the wrong grasp ({wrong})"
    );
    let wrong_tolerance = successes_of("wrong-grasp", "tolerance");
    let line_tolerance = successes_of("interpolation", "tolerance");
    assert!(
        wrong_tolerance >= 3 * wrong.max(1) && 2 * wrong_tolerance >= line_tolerance,
        "without the identity check the wrong grasp should pass again: {wrong_tolerance} of 30 \
         (the line {line_tolerance})"
    );
}

/// Successes of `simulate --pairs 30 --holdout 0.2` (the held-out test pairs of the bundled
/// iCub data) for a joint-space path and a goal test, under the default goal reference: in
/// place ([`successes_with`] checks the JSON says so).
fn in_place_successes_of(control: &str, goal_test: &str) -> usize {
    successes_with(control, goal_test, &["--holdout", "0.2"])
}

/// With the goal and its neighbours held from where the replay's path left the hand and the
/// object (`--goal-reference in-place`), the identity test separates the goal from its nearest
/// other grasp: the ramp to that grasp passes at most 10 % of the 30 held-out pairs while the
/// line passes at least 3× as often (the recorded reference: 2.1–2.3×, the object's placement
/// confounding the grasp). Negative control: without the identity check (`--goal-test
/// tolerance`) the wrong grasp passes again.
#[test]
fn goals_held_in_place_tell_the_goal_from_its_nearest_neighbour() {
    let line = in_place_successes_of("interpolation", "identity");
    let wrong = in_place_successes_of("wrong-grasp", "identity");
    assert!(wrong <= 3, "wrong grasp passed {wrong} of 30");
    assert!(
        line >= 3 * wrong.max(1),
        "the line ({line}) under 3× the wrong grasp ({wrong})"
    );
    let wrong_tolerance = in_place_successes_of("wrong-grasp", "tolerance");
    assert!(
        wrong_tolerance >= 3 * wrong.max(1) && 2 * wrong_tolerance >= line,
        "without the identity check the wrong grasp should pass again: {wrong_tolerance} of 30 \
         (the line {line})"
    );
}

/// `simulate --from-pair … --render DIR` writes the replay's frames and contact sheet (it
/// used to write nothing and say nothing); the frames show the hand.
#[test]
fn a_single_replay_renders_its_frames_when_asked() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("frames");
    let o = synergy(["simulate", "--from-pair", "130,285", "--render", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("frames and their contact sheet to"),
        "{}",
        stderr(&o)
    );
    assert!(out.join("sheet.png").is_file());
    let (hand, w, h) = synergy_tests::hand_pixels(&out.join("frame_000.png"));
    assert!(
        hand > (w * h) as usize / 100,
        "{hand} hand pixels of {w}×{h}"
    );
    // --calibration needs a split to draw among its trained grasps.
    let o = synergy(["simulate", "--pairs", "2", "--calibration"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--calibration draws among the grasps a split trains on"),
        "{}",
        stderr(&o)
    );
    // Negative control: without --render, no frames are spoken of.
    let o = synergy(["simulate", "--from-pair", "130,285"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("contact sheet"), "{}", stderr(&o));
}

/// `--physics` changes the simulation and says so: a frictionless object slips out of nearly
/// every joint-space regrasp of the line, which under the default physics succeeds on most of
/// the same 30 held-out pairs (the control); the JSON records the setting, and the text
/// closes with the replays' penetration and grip force.
/// `simulate --pairs N --holdout 0.2 --physics P --json` on the bundled iCub data: the
/// line over N held-out pairs under that physics, as JSON.
fn held_out_line_json(pairs: &str, physics: &str) -> serde_json::Value {
    let o = synergy([
        "simulate",
        "--data",
        "data/icub.csv",
        "--pairs",
        pairs,
        "--holdout",
        "0.2",
        "--physics",
        physics,
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("JSON")
}

#[test]
fn a_frictionless_object_fails_every_regrasp_and_the_physics_is_recorded() {
    let run = |physics: &str| held_out_line_json("30", physics);
    let default = run("default");
    let frictionless = run("friction=0");
    assert_eq!(default["physics"], "default");
    assert_eq!(frictionless["physics"], "friction=0");
    let ok = |v: &serde_json::Value| v["successful"].as_u64().expect("a count");
    // Measured in place (the default reference): 1 of 30 frictionless objects stays wedged
    // through the hold test (0 against recorded states); the sensitivity study's control
    // allows 10 %.
    assert!(ok(&default) >= 4, "default physics: {}", ok(&default));
    assert!(
        ok(&frictionless) <= 3 && ok(&default) >= 4 * ok(&frictionless).max(1),
        "frictionless successes: {} (default {})",
        ok(&frictionless),
        ok(&default)
    );
    // Every replay says how hard the hand gripped.
    let grips: Vec<f64> = default["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .filter_map(|p| p["outcome"]["measures"]["max_grip_force_n"].as_f64())
        .collect();
    assert_eq!(grips.len(), 30, "a grip force per replay");
    assert!(grips.iter().all(|g| g.is_finite() && *g >= 0.0) && grips.iter().any(|g| *g > 1.0));

    let o = synergy([
        "simulate",
        "--data",
        "data/icub.csv",
        "--pairs",
        "3",
        "--physics",
        "friction=0.5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("largest grip force median"),
        "{}",
        stdout(&o)
    );
    assert!(
        stdout(&o).contains("physics friction=0.5"),
        "{}",
        stdout(&o)
    );

    let o = synergy([
        "simulate",
        "--data",
        "data/icub.csv",
        "--pairs",
        "3",
        "--physics",
        "gravity=down",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("gravity=down: expected push, off, palm-up or sideways"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_solver_settings_change_the_replays_and_naming_the_defaults_does_not() {
    let run = |physics: &str| held_out_line_json("4", physics);
    let default = run("default");
    // MuJoCo's own defaults, named: the same scene, the same numbers.
    let named = run("solver=newton,iterations=100,tolerance=1e-8,cone=elliptic");
    assert_eq!(named["physics"], "default");
    assert_eq!(named["pairs"], default["pairs"]);
    // Pyramidal cones approximate the friction cone: other contact forces, other replays.
    let pyramidal = run("cone=pyramidal");
    assert_eq!(pyramidal["physics"], "cone=pyramidal");
    let grips = |v: &serde_json::Value| -> Vec<f64> {
        v["pairs"]
            .as_array()
            .expect("pairs")
            .iter()
            .filter_map(|p| p["outcome"]["measures"]["max_grip_force_n"].as_f64())
            .collect()
    };
    assert_eq!(grips(&pyramidal).len(), 4);
    assert_ne!(grips(&pyramidal), grips(&default));

    let o = synergy([
        "simulate",
        "--data",
        "data/icub.csv",
        "--pairs",
        "1",
        "--physics",
        "solver=dual",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("solver=dual: expected newton, cg or pgs"),
        "{}",
        stderr(&o)
    );
}
