//! Regrasps as the CLI and the TUI run them: a sequence of joint targets replayed in MuJoCo
//! from a recorded grasp (posture and object pose), judged against the recorded goal grasp
//! (contact throughout, held at the end, goal reached), optionally rendered to PNG frames.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use synergy_hands::grasp::{GraspScene, Replay};
use synergy_hands::judge::{judge, Goal, Verdict};
use synergy_hands::render::Frame;

use crate::dataset::Dataset;

/// A regrasp to perform: from recorded grasp `start` to recorded grasp `goal` of one dataset,
/// judged with `tolerance_deg` (degrees RMS) at both ends ([`synergy_hands::judge`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    /// The grasp the hand starts in (posture and object pose).
    pub start: usize,
    /// The grasp it must end in.
    pub goal: usize,
    /// Goal (and start) tolerance, degrees RMS.
    pub tolerance_deg: f64,
}

/// Decoded path rows (degrees) as joint targets, clamped to the hand's joint ranges: a decoder
/// may overshoot a limit slightly, and the simulated hand cannot go there either.
pub fn targets_within_limits(ds: &Dataset, grasps: &DMatrix<f64>) -> Vec<Vec<f64>> {
    grasps
        .row_iter()
        .map(|r| {
            r.iter()
                .zip(ds.spec().joints)
                .map(|(v, j)| v.clamp(j.min_deg, j.max_deg))
                .collect()
        })
        .collect()
}

/// The scene of grasp `start`'s object, with its recorded object pose.
fn scene_of(ds: &Dataset, start: usize) -> Result<(GraspScene, [f64; 7]), String> {
    let poses = ds.poses().ok_or(
        "the dataset has no object poses (obj_* columns): a regrasp starts from a recorded grasp",
    )?;
    let object = synergy_hands::object(ds.labels()[start].object).ok_or("unknown object")?;
    Ok((GraspScene::new(ds.hand(), object)?, poses[start]))
}

/// Replay `targets` (degrees) for `task` and judge it.
pub fn replay(ds: &Dataset, task: Task, targets: &[Vec<f64>]) -> Result<(Verdict, Replay), String> {
    let (mut scene, pose) = scene_of(ds, task.start)?;
    let replay = scene.replay(ds.grasp(task.start), &pose, targets);
    let held = held_goal(ds, &mut scene, task.goal)?;
    Ok((verdict(ds, task, targets, &replay, &held), replay))
}

/// The posture the simulated hand settles in holding grasp `goal` from its recorded state
/// ([`GraspScene::held_posture`]); `scene` is reused when it holds the goal's object.
pub fn held_goal(ds: &Dataset, scene: &mut GraspScene, goal: usize) -> Result<Vec<f64>, String> {
    let poses = ds.poses().ok_or("the dataset has no object poses")?;
    if scene.object_id() == ds.labels()[goal].object {
        Ok(scene.held_posture(ds.grasp(goal), &poses[goal]))
    } else {
        let (mut other, pose) = scene_of(ds, goal)?;
        Ok(other.held_posture(ds.grasp(goal), &pose))
    }
}

/// Judge a replay of `targets` for `task`; `held_goal` is [`held_goal`] of the task's goal.
pub fn verdict(
    ds: &Dataset,
    task: Task,
    targets: &[Vec<f64>],
    replay: &Replay,
    held_goal: &[f64],
) -> Verdict {
    judge(
        replay,
        targets,
        ds.grasp(task.start),
        &Goal {
            recorded: ds.grasp(task.goal),
            held: held_goal,
        },
        task.tolerance_deg,
    )
}

/// A rendered replay.
#[derive(Debug)]
pub struct Rendered {
    /// How the replay ended, with its measurements.
    pub verdict: Verdict,
    /// What the replay observed.
    pub replay: Replay,
    /// The frames: the start grasp, then one after every control step.
    pub frames: Vec<Frame>,
    /// Where they were written, in order.
    pub files: Vec<PathBuf>,
}

/// Replay `targets` for `task`, rendering a `width`×`height` frame at the start and after
/// every step, and write them to `dir` (created) as `frame_NNN.png` plus `sheet.png`.
/// `on_progress(done, total)` hears of every frame rendered.
pub fn render_replay(
    ds: &Dataset,
    task: Task,
    targets: &[Vec<f64>],
    dir: &Path,
    (width, height): (u32, u32),
    on_progress: &mut dyn FnMut(usize, usize),
) -> Result<Rendered, String> {
    let (mut scene, pose) = scene_of(ds, task.start)?;
    let mut renderer = scene.renderer(width, height).map_err(|e| e.to_string())?;
    let (replay, frames) = scene
        .replay_frames_with_progress(
            ds.grasp(task.start),
            &pose,
            targets,
            &mut renderer,
            on_progress,
        )
        .map_err(|e| e.to_string())?;
    let files = write_frames(dir, &frames, &mut |_, _, _| {})?;
    let held = held_goal(ds, &mut scene, task.goal)?;
    Ok(Rendered {
        verdict: verdict(ds, task, targets, &replay, &held),
        replay,
        frames,
        files,
    })
}

/// Write frames to `dir` (created) as `frame_000.png`, … and a contact sheet `sheet.png` (for
/// a single frame too); `on_saved(k, total, file)` hears of each frame file written, in the
/// order they finish (frames are encoded on every core).
pub fn write_frames(
    dir: &Path,
    frames: &[Frame],
    on_saved: &mut dyn FnMut(usize, usize, &Path),
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let files: Vec<PathBuf> = (0..frames.len())
        .map(|k| dir.join(format!("frame_{k:03}.png")))
        .collect();
    synergy_hands::render::save_pngs(frames, &files, &mut |k| {
        on_saved(k, frames.len(), &files[k])
    })
    .map_err(|e| e.to_string())?;
    // A contact sheet for every render, a single frame too (shrunk like the others).
    if !frames.is_empty() {
        let cols = (frames.len() as f64).sqrt().ceil() as usize;
        if let Some(sheet) = synergy_hands::render::contact_sheet(frames, cols, 2) {
            sheet
                .save_png(&dir.join("sheet.png"))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(files)
}

/// Joint-space paths that use no model: the straight interpolation between the recorded
/// grasps (the positive control) and four negative controls, each a ramp from the start grasp
/// that a sound success test must reject.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Baseline {
    /// Straight joint-space line from the start grasp to the goal grasp.
    Interpolation,
    /// Stay at the start grasp (never moves toward the goal).
    Stay,
    /// Open the hand: every joint ramps to 0° (clamped into its range).
    Open,
    /// Ramp to a posture drawn uniformly inside the joint ranges (seeded per pair).
    Random,
    /// Ramp to the grasp of another object farthest from the start grasp.
    OtherObject,
}

impl Baseline {
    /// The command-line name.
    pub fn id(self) -> &'static str {
        match self {
            Baseline::Interpolation => "interpolation",
            Baseline::Stay => "stay",
            Baseline::Open => "open",
            Baseline::Random => "random",
            Baseline::OtherObject => "other-object",
        }
    }
}

/// `n` (at least 2) evenly spaced postures from `from` to `to`, both ends included.
pub fn ramp(from: &[f64], to: &[f64], n: usize) -> Vec<Vec<f64>> {
    let n = n.max(2);
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            from.iter()
                .zip(to)
                .map(|(x, y)| (1.0 - t) * x + t * y)
                .collect()
        })
        .collect()
}

/// The joint targets of `baseline` for the pair (a, b), `steps` points; `seed` drives the
/// random posture.
pub fn baseline_targets(
    ds: &Dataset,
    baseline: Baseline,
    (a, b): (usize, usize),
    steps: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    use rand::{Rng, SeedableRng};
    let start = ds.grasp(a);
    let end: Vec<f64> = match baseline {
        Baseline::Interpolation => ds.grasp(b).to_vec(),
        Baseline::Stay => start.to_vec(),
        Baseline::Open => ds
            .spec()
            .joints
            .iter()
            .map(|j| 0f64.clamp(j.min_deg, j.max_deg))
            .collect(),
        Baseline::Random => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
                seed ^ ((a as u64) << 32) ^ (b as u64).rotate_left(16),
            );
            ds.spec()
                .joints
                .iter()
                .map(|j| rng.gen_range(j.min_deg..=j.max_deg))
                .collect()
        }
        Baseline::OtherObject => {
            let object = ds.labels()[a].object;
            let dist = |i: usize| synergy_hands::judge::distance_deg(ds.grasp(i), start);
            (0..ds.len())
                .filter(|&i| ds.labels()[i].object != object)
                .max_by(|&i, &j| dist(i).total_cmp(&dist(j)))
                .map_or_else(|| start.to_vec(), |i| ds.grasp(i).to_vec())
        }
    };
    ramp(start, &end, steps)
}
