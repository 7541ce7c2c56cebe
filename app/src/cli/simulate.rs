//! `synergy simulate`: replay regrasps in MuJoCo from a recorded grasp and judge them.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use clap::Args;
use serde_json::json;
use synergy_hands::grasp::{ReplayExtent, ReplayStep};
use synergy_hands::judge::{Verdict, DEFAULT_GOAL_TOLERANCE_DEG};

use super::table::Table;
use super::{LoadArgs, Status};
use crate::dataset::Dataset;
use crate::eval::SimulatedPair;
use crate::regrasp::{
    baseline_targets, ramp, Baseline, GoalCriterion, GoalReference, GoalTest, Task,
};

/// `synergy simulate` arguments.
#[derive(Debug, Args)]
pub(super) struct SimulateArgs {
    /// Dataset with object poses (default: the bundled iCub dataset).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    load: LoadArgs,
    /// Replay the joint-space interpolation from grasp I to grasp J (0-based rows).
    #[arg(long, value_name = "I,J", value_delimiter = ',', conflicts_with_all = ["sequence", "pairs"])]
    from_pair: Option<Vec<usize>>,
    /// Replay joint targets from a CSV or JSON file (the hand's joint names; degrees).
    #[arg(long, requires_all = ["start", "goal"], conflicts_with = "pairs")]
    sequence: Option<PathBuf>,
    /// The grasp a --sequence starts from (its posture and object pose).
    #[arg(long)]
    start: Option<usize>,
    /// The grasp a --sequence must end in (judged with --goal-tolerance).
    #[arg(long)]
    goal: Option<usize>,
    /// How close (degrees RMS over the hand's joints) the executed final posture must be to
    /// the recorded goal grasp, and a path's first target to the recorded start.
    #[arg(long, value_name = "DEGREES", default_value_t = DEFAULT_GOAL_TOLERANCE_DEG, value_parser = super::goal_tolerance)]
    goal_tolerance: f64,
    /// What reaching the goal means: `identity` (within the tolerance and nearer to the goal
    /// than to every other recorded grasp of the object, each as the hand holds it) or
    /// `tolerance` (within the tolerance only, which a nearby grasp also passes).
    #[arg(long, value_enum, default_value = "identity")]
    goal_test: GoalTest,
    /// The identity test's weight of the object's position in the palm: an end state's
    /// distance from a grasp is √(joint RMS² + (W · position mm)²), in degrees per millimetre
    /// (0: the joint posture alone).
    #[arg(long, value_name = "W", default_value_t = crate::regrasp::DEFAULT_POSE_WEIGHT, value_parser = super::pose_weight)]
    goal_pose_weight: f64,
    /// The identity test's decision margin (degrees RMS): the end counts as the goal only if
    /// every other grasp of the object is farther from it than the goal by at least this (0:
    /// nearest wins).
    #[arg(long, value_name = "DEGREES", default_value_t = 0.0, value_parser = super::goal_tolerance)]
    goal_margin: f64,
    /// Where the goal (and, with the identity test, every other grasp of its object) is held
    /// from when the end is compared with it: `recorded` (each grasp from its own recorded
    /// object pose) or `in-place` (each grasp from where this replay's path left the hand and
    /// the object, so that the comparison differs in the grasp only; the default; every grasp
    /// of the object is settled per replay, about 3.5× the replay's time).
    #[arg(long, value_enum, default_value_t = crate::regrasp::GoalReference::default())]
    goal_reference: GoalReference,
    /// Physics overrides, `key=value,…`: `friction=` the object's μ (default 1), `mass=` a
    /// multiple of its mass (1), `squeeze=` degrees past a held posture (15), `gravity=push`
    /// (the default: the object's weight pushed along −z during a replay), `off`, `palm-up` or
    /// `sideways` (real gravity), `settle=` seconds per control step (0.2); MuJoCo's solver:
    /// `solver=newton` (default), `cg` or `pgs`, `iterations=` (100), `tolerance=` (1e-8),
    /// `cone=elliptic` (default) or `pyramidal`. Recorded in the output and, when not default,
    /// in cell keys.
    #[arg(long, value_name = "K=V,...", default_value = "default", value_parser = super::physics)]
    physics: synergy_hands::grasp::Physics,
    /// With --pairs and no --model: the joint-space path replayed, the interpolation between
    /// the recorded grasps, a negative control (stay, open, random, other-object, wrong-grasp)
    /// or the one-step jump (a reference: does the simulator reward smoothness at all?).
    #[arg(
        long,
        value_enum,
        default_value = "interpolation",
        conflicts_with = "model"
    )]
    control: Baseline,
    /// Replay the interpolations of this many seeded same-object pairs and report the rate.
    #[arg(long, value_parser = super::pair_count)]
    pairs: Option<usize>,
    /// With --pairs: replay the pairs' paths decoded by this model instead of joint-space
    /// interpolation.
    #[arg(long, requires = "pairs")]
    model: Option<PathBuf>,
    /// With --model: the path algorithm (real-neighbours, latent-neighbours, a-star,
    /// interpolation, geodesic).
    #[arg(long, default_value = "interpolation")]
    algorithm: crate::eval::paths::Algorithm,
    #[command(flatten)]
    geodesic: super::GeodesicArgs,
    /// Points of an interpolation or geodesic path (both ends included).
    #[arg(long, default_value_t = 9, value_parser = super::path_steps)]
    steps: usize,
    /// Seed of the pair draw (and of the random control's postures).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// With --pairs: draw the pairs among this share (0–0.9) of each object's grasps held out
    /// (the split `train --holdout` and sweeps use), stratified by object and distance,
    /// trivial pairs set apart (default with --model: the model's own split).
    #[arg(long, value_name = "SHARE", requires = "pairs", value_parser = super::holdout_share)]
    holdout: Option<f64>,
    /// Seed of the --holdout split.
    #[arg(long, value_name = "SEED", default_value_t = 0, requires = "holdout")]
    split_seed: u64,
    /// With a held-out split: draw the pairs among the grasps trained on instead, the
    /// calibration set disjoint from every test pair (for choosing a tolerance).
    #[arg(long, requires = "pairs")]
    calibration: bool,
    /// Also write the replay as frames and a contact sheet into DIR (with --pairs, each pair's
    /// into DIR/pair_A_B/).
    #[arg(long, value_name = "DIR")]
    render: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl SimulateArgs {
    /// The goal criterion these flags give.
    fn criterion(&self) -> GoalCriterion {
        GoalCriterion {
            tolerance_deg: self.goal_tolerance,
            test: self.goal_test,
            pose_weight: self.goal_pose_weight,
            margin_deg: self.goal_margin,
            reference: self.goal_reference,
            physics: self.physics,
        }
    }
}

/// Refuse targets beyond a joint's range (0.5° tolerance), naming the step and the joint.
fn check_limits(ds: &Dataset, targets: &[Vec<f64>]) -> anyhow::Result<()> {
    for (k, t) in targets.iter().enumerate() {
        for (v, j) in t.iter().zip(ds.spec().joints) {
            if *v < j.min_deg - 0.5 || *v > j.max_deg + 0.5 {
                bail!(
                    "joint limit: step {k} sets {} = {v}, outside {}..{} degrees",
                    j.name,
                    j.min_deg,
                    j.max_deg
                );
            }
        }
    }
    Ok(())
}

/// A verdict as JSON: success, reason, the failing step, and every measurement.
pub(crate) fn verdict_json(v: Option<&Verdict>) -> serde_json::Value {
    match v {
        Some(v) => json!({
            "success": v.outcome.success(),
            "reason": v.outcome.reason(),
            "step": v.outcome.step(),
            "text": v.outcome.to_string(),
            "measures": v.measures,
        }),
        None => json!({"success": false, "reason": "unreachable", "step": null,
            "text": "failure: unreachable (the algorithm found no path)", "measures": null}),
    }
}

fn pair_json(ds: &Dataset, p: &SimulatedPair) -> serde_json::Value {
    json!({"a": p.a, "b": p.b, "object": ds.labels()[p.a].object,
        "outcome": verdict_json(p.verdict.as_ref())})
}

/// Failures counted by reason, e.g. "12 goal-missed, 3 contact-lost".
pub(crate) fn reasons_text(pairs: &[SimulatedPair]) -> String {
    let mut by: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    for p in pairs.iter().filter(|p| !p.success()) {
        *by.entry(p.reason()).or_default() += 1;
    }
    let mut list: Vec<(&str, usize)> = by.into_iter().collect();
    list.sort_by(|x, y| y.1.cmp(&x.1).then(x.0.cmp(y.0)));
    list.iter()
        .map(|(r, n)| format!("{n} {r}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Each replayed pair's frames and contact sheet, in DIR/pair_A_B/.
fn render_pairs(
    ds: &Dataset,
    pairs: &[SimulatedPair],
    dir: &Path,
    criterion: GoalCriterion,
) -> anyhow::Result<()> {
    ds.poses().context("the dataset has no object poses")?;
    // One writer for the folder; each pair's render replaces its subfolder whole.
    let _lock = crate::folder::FolderLock::acquire(dir).map_err(anyhow::Error::msg)?;
    for p in pairs.iter().filter(|p| !p.targets.is_empty()) {
        let out = dir.join(format!("pair_{}_{}", p.a, p.b));
        let task = Task::judged_by(p.a, p.b, criterion);
        crate::regrasp::render_replay(
            ds,
            task,
            &p.targets,
            &out,
            (640, 480),
            false,
            &mut |_, _| true,
        )
        .map_err(anyhow::Error::msg)?;
    }
    crate::stderr_line!(
        "wrote the frames of {} pair(s) to {}",
        pairs.len(),
        dir.display()
    );
    Ok(())
}

/// The replays' deepest penetrations and grip forces (median and largest over replays), and
/// the physics they ran under.
fn contact_summary(
    simulated: &[crate::regrasp::SimulatedPair],
    physics: &synergy_hands::grasp::Physics,
) -> String {
    let of = |f: &dyn Fn(&Verdict) -> f64| -> (f64, f64) {
        let mut v: Vec<f64> = simulated
            .iter()
            .filter_map(|p| p.verdict.as_ref().map(f))
            .collect();
        v.sort_by(f64::total_cmp);
        match v.len() {
            0 => (f64::NAN, f64::NAN),
            n => (v[n / 2], v[n - 1]),
        }
    };
    let pen = of(&|v| v.measures.max_penetration_mm);
    let grip = of(&|v| v.measures.max_grip_force_n);
    format!(
        "per replay: deepest penetration median {:.1} mm (largest {:.1}), largest grip force median {:.2} N (largest {:.2}); physics {physics}",
        pen.0, pen.1, grip.0, grip.1
    )
}

fn measure_cells(v: Option<&Verdict>) -> Vec<String> {
    match v {
        Some(v) => {
            let m = &v.measures;
            vec![
                format!("{:.1}", m.start_jump_deg_rms),
                format!("{:.1}", m.goal_error_deg_rms),
                m.min_fingers.to_string(),
                format!("{:.1}", m.displacement_mm),
                format!("{:.1}", m.rotation_deg),
                format!("{:.1}", m.max_penetration_mm),
                format!("{:.2}", m.max_grip_force_n),
            ]
        }
        None => vec!["-".into(); MEASURE_HEADERS.len()],
    }
}

const MEASURE_HEADERS: [&str; 7] = [
    ">start °RMS",
    ">goal °RMS",
    ">min fingers",
    ">moved mm",
    ">turned °",
    ">pen. mm",
    ">grip N",
];

fn run_pairs(
    args: &SimulateArgs,
    ds: &Dataset,
    n: usize,
    out: &mut dyn Write,
) -> anyhow::Result<Status> {
    let tol = args.goal_tolerance;
    let criterion = args.criterion();
    let model = match &args.model {
        Some(dir) => {
            Some(crate::model::checkpoint::TrainedModel::load(dir).map_err(anyhow::Error::msg)?)
        }
        None => None,
    };
    let holdout = match args.holdout {
        Some(fraction) => Some(crate::dataset::Holdout {
            fraction,
            seed: args.split_seed,
        }),
        None => model.as_ref().and_then(|m| m.manifest.holdout),
    };
    let pairs = match (holdout, args.calibration) {
        (Some(h), true) => {
            crate::dataset::pairs::calibration_pairs(ds, &h, n, args.seed, tol).pairs
        }
        (None, true) => bail!(
            "--calibration draws among the grasps a split trains on: give --holdout SHARE (or a --model trained with one)"
        ),
        (h, false) => crate::dataset::pairs::test_pairs(ds, h.as_ref(), n, args.seed, tol).1.pairs,
    };
    let simulated = match &model {
        Some(m) => {
            let settings = crate::eval::paths::PathSettings {
                steps: args.steps,
                geodesic: args.geodesic.settings(),
                ..Default::default()
            };
            let tasks =
                crate::eval::path_tasks(m, ds, args.algorithm, &settings, &pairs, criterion)
                    .map_err(anyhow::Error::msg)?;
            // Whole replays: every replay's measurements are reported.
            crate::eval::simulate_all(ds, tasks, ReplayExtent::Whole).map_err(anyhow::Error::msg)?
        }
        None => {
            let tasks = pairs
                .iter()
                .map(|&(a, b)| {
                    let targets = baseline_targets(ds, args.control, (a, b), args.steps, args.seed);
                    let task = Task::judged_by(a, b, criterion);
                    (task, Some(targets))
                })
                .collect();
            crate::eval::simulate_all(ds, tasks, ReplayExtent::Whole).map_err(anyhow::Error::msg)?
        }
    };
    if let Some(dir) = &args.render {
        render_pairs(ds, &simulated, dir, criterion)?;
    }
    let ok = simulated.iter().filter(|p| p.success()).count();
    // One replay's passing tolerance gives its verdict at every tolerance.
    let passing: Vec<Option<f64>> = simulated
        .iter()
        .map(|p| p.verdict.as_ref().and_then(|v| v.passing_tolerance_deg()))
        .collect();
    let curve: Vec<(f64, usize)> = crate::regrasp::TOLERANCE_CURVE_DEG
        .iter()
        .map(|&t| {
            (
                t,
                passing.iter().filter(|p| p.is_some_and(|p| p <= t)).count(),
            )
        })
        .collect();
    let what = match &args.model {
        Some(dir) => format!("{} paths decoded by {}", args.algorithm.id(), dir.display()),
        None if args.control == Baseline::Interpolation => "joint-space interpolations".to_string(),
        None => format!("negative control '{}'", args.control.id()),
    };
    if args.json {
        let list: Vec<_> = simulated.iter().map(|p| pair_json(ds, p)).collect();
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&json!({
                "paths": what,
                "physics": args.physics.to_string(),
                "goal_reference": args.goal_reference,
                "goal_tolerance_deg_rms": tol,
                "pairs": list,
                "successful": ok,
                "failed": simulated.len() - ok,
                "unreachable": simulated.iter().filter(|p| p.verdict.is_none()).count(),
                "successful_by_tolerance_deg": curve
                    .iter()
                    .map(|(t, k)| json!({"tolerance_deg": t, "successful": k}))
                    .collect::<Vec<_>>(),
            }))?
        )?;
    } else {
        let mut headers = vec![">a", ">b", ">object"];
        headers.extend(MEASURE_HEADERS);
        headers.push("outcome");
        let mut t = Table::new(&headers);
        for p in &simulated {
            let mut row = vec![
                p.a.to_string(),
                p.b.to_string(),
                ds.labels()[p.a].object.to_string(),
            ];
            row.extend(measure_cells(p.verdict.as_ref()));
            row.push(p.outcome_text());
            t.row(row);
        }
        write!(out, "{t}")?;
        let failures = reasons_text(&simulated);
        writeln!(
            out,
            "{ok} of {} regrasps ({what}) succeeded ({:.0}%, goal tolerance {tol}° RMS){}",
            simulated.len(),
            100.0 * ok as f64 / simulated.len().max(1) as f64,
            if failures.is_empty() {
                String::new()
            } else {
                format!("; failures: {failures}")
            }
        )?;
        writeln!(
            out,
            "successful by goal tolerance (degrees RMS): {}",
            curve
                .iter()
                .map(|(t, k)| format!("{t}° {k}"))
                .collect::<Vec<_>>()
                .join(", ")
        )?;
        writeln!(out, "{}", contact_summary(&simulated, &args.physics))?;
        if args.goal_reference == GoalReference::InPlace {
            writeln!(
                out,
                "goals (and their neighbours) held in place: from where each replay's path left the hand and the object"
            )?;
        }
    }
    Ok(Status::Done)
}

pub(super) fn run(args: SimulateArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let Some((path, ds)) = super::load_or_bundled(&args.data, &args.load)? else {
        return Ok(Status::Failed);
    };
    let index = |i: usize| super::grasp_index(&ds, &path, i);
    if let Some(n) = args.pairs {
        return run_pairs(&args, &ds, n, out);
    }
    let (task, targets) = match (&args.from_pair, &args.sequence) {
        (Some(p), _) if p.len() == 2 => {
            let (a, b) = (index(p[0])?, index(p[1])?);
            super::same_object(&ds, a, b)?;
            ((a, b), ramp(ds.grasp(a), ds.grasp(b), args.steps))
        }
        (Some(_), _) => bail!("--from-pair takes two grasp indices, I,J"),
        (None, Some(file)) => (
            (
                index(args.start.unwrap_or(0))?,
                index(args.goal.unwrap_or(0))?,
            ),
            crate::sequence::read(file, ds.spec())?,
        ),
        (None, None) => {
            bail!("give --from-pair I,J, --sequence FILE --start I --goal J, or --pairs N")
        }
    };
    check_limits(&ds, &targets)?;
    let task = Task::judged_by(task.0, task.1, args.criterion());
    let (verdict, replay) =
        crate::regrasp::replay(&ds, task, &targets).map_err(anyhow::Error::msg)?;
    if let Some(dir) = &args.render {
        let _lock = crate::folder::FolderLock::acquire(dir).map_err(anyhow::Error::msg)?;
        let r = crate::regrasp::render_replay(
            &ds,
            task,
            &targets,
            dir,
            (640, 480),
            false,
            &mut |_, _| true,
        )
        .map_err(anyhow::Error::msg)?;
        crate::stderr_line!(
            "wrote {} frames and their contact sheet to {}",
            r.files.len(),
            dir.display()
        );
    }
    if args.json {
        let list: Vec<_> = replay.steps.iter().map(step_json).collect();
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&json!({
                "start": task.start,
                "goal": task.goal,
                "goal_tolerance_deg_rms": task.tolerance_deg,
                "physics": task.physics.to_string(),
                "outcome": verdict_json(Some(&verdict)),
                "steps": list,
                "end_posture_deg": replay.end_posture,
            }))?
        )?;
    } else {
        let mut t = Table::new(&[
            ">step",
            ">fewest fingers",
            ">fingers at end",
            ">drift mm",
            ">pen. mm",
            ">grip N",
        ]);
        for (k, s) in replay.steps.iter().enumerate() {
            t.row(vec![
                k.to_string(),
                s.min_fingers.to_string(),
                s.fingers.to_string(),
                format!("{:.1}", s.drift * 1000.0),
                format!("{:.1}", s.penetration * 1000.0),
                format!("{:.2}", s.grip_force),
            ]);
        }
        write!(out, "{t}")?;
        let m = &verdict.measures;
        writeln!(
            out,
            "start jump {:.1}° RMS, path end {:.1}° RMS and executed end {:.1}° RMS from goal grasp {}, fewest fingers {} (step {}), object moved {:.1} mm and turned {:.1}°, deepest penetration {:.1} mm, final hold {} finger(s) / {:.1} mm",
            m.start_jump_deg_rms,
            m.target_goal_error_deg_rms,
            m.goal_error_deg_rms,
            task.goal,
            m.min_fingers,
            m.min_fingers_step,
            m.displacement_mm,
            m.rotation_deg,
            m.max_penetration_mm,
            m.hold_fingers,
            m.hold_drift_mm
        )?;
        writeln!(out, "{}", verdict.outcome)?;
    }
    Ok(if verdict.outcome.success() {
        Status::Done
    } else {
        Status::Failed
    })
}

fn step_json(s: &ReplayStep) -> serde_json::Value {
    json!({"min_fingers": s.min_fingers, "fingers": s.fingers, "drift_m": s.drift,
        "penetration_m": s.penetration, "grip_force_n": s.grip_force})
}
