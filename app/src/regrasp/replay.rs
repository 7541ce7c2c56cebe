//! One regrasp replayed and judged: a sequence of joint targets driven in MuJoCo from a
//! recorded grasp (posture and object pose), judged against the recorded goal grasp (contact
//! throughout, held at the end, goal reached).

use nalgebra::DMatrix;
use synergy_hands::grasp::{GraspScene, Replay};
use synergy_hands::judge::{judge, Goal, Verdict};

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
pub(super) fn scene_of(ds: &Dataset, start: usize) -> Result<(GraspScene, [f64; 7]), String> {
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
