//! One regrasp replayed and judged: a sequence of joint targets driven in MuJoCo from a
//! recorded grasp (posture and object pose), judged against the recorded goal grasp (contact
//! throughout, held at the end, goal reached).

use nalgebra::DMatrix;
use synergy_hands::grasp::{GraspScene, HeldState, Physics, Replay};
use synergy_hands::judge::{judge, rms_deg, Goal, Nearest, Verdict};
use synergy_hands::mjcf::Quality;

use crate::dataset::Dataset;

/// A regrasp to perform: from recorded grasp `start` to recorded grasp `goal` of one dataset,
/// judged with `tolerance_deg` (degrees RMS) at both ends ([`synergy_hands::judge`]) and, with
/// [`GoalTest::Identity`], required to end in the goal grasp rather than another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    /// The grasp the hand starts in (posture and object pose).
    pub start: usize,
    /// The grasp it must end in.
    pub goal: usize,
    /// Goal (and start) tolerance, degrees RMS.
    pub tolerance_deg: f64,
    /// Whether the end must also be identified as the goal grasp.
    pub goal_test: GoalTest,
    /// The identity test's weight of the object's position ([`identity_distance`]).
    pub pose_weight: f64,
    /// The identity test's decision margin (degrees RMS): every other grasp must be farther
    /// from the end than the goal by at least this.
    pub margin_deg: f64,
    /// Where the goal and its neighbours are held from when the end is judged against them.
    pub reference: GoalReference,
    /// The physics the replay, the held goal and its neighbours are simulated under.
    pub physics: Physics,
}

/// How a regrasp's end is judged against its goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalCriterion {
    /// Goal (and start) tolerance, degrees RMS.
    pub tolerance_deg: f64,
    /// Whether the end must also be identified as the goal grasp.
    pub test: GoalTest,
    /// The identity test's weight of the object's position ([`identity_distance`]).
    pub pose_weight: f64,
    /// The identity test's decision margin ([`Task::margin_deg`]).
    pub margin_deg: f64,
    /// Where the grasps the end is judged against are held from ([`Task::reference`]).
    pub reference: GoalReference,
    /// The physics everything is simulated under ([`Task::physics`]).
    pub physics: Physics,
}

impl GoalCriterion {
    /// Within `tolerance_deg` and identified as the goal, with the default pose weight.
    pub fn identity(tolerance_deg: f64) -> Self {
        Self {
            tolerance_deg,
            test: GoalTest::Identity,
            pose_weight: DEFAULT_POSE_WEIGHT,
            margin_deg: 0.0,
            reference: GoalReference::default(),
            physics: Physics::default(),
        }
    }
}

/// Default of the identity test's pose weight (degrees RMS of joint posture per millimetre of
/// object position).
pub const DEFAULT_POSE_WEIGHT: f64 = 0.0;

/// How far a regrasp's end state (`posture`, object `pose`) is from a grasp as the hand holds
/// it, for the identity test: √(joint RMS² + (w · position mm)²), the joint posture in degrees
/// RMS and the object's position in the palm in millimetres, `w` degrees per millimetre. The
/// object's rotation is left out: on the symmetric objects (spheres, cylinders) it says
/// nothing of the grasp.
pub fn identity_distance(posture: &[f64], pose: &[f64; 7], held: &HeldState, w: f64) -> f64 {
    let joints = rms_deg(posture, &held.posture);
    let mm = 1000.0
        * (0..3)
            .map(|i| (pose[i] - held.pose[i]).powi(2))
            .sum::<f64>()
            .sqrt();
    (joints.powi(2) + (w * mm).powi(2)).sqrt()
}

impl Task {
    /// From `start` to `goal`, judged by `criterion`.
    pub fn judged_by(start: usize, goal: usize, criterion: GoalCriterion) -> Self {
        Self {
            start,
            goal,
            tolerance_deg: criterion.tolerance_deg,
            goal_test: criterion.test,
            pose_weight: criterion.pose_weight,
            margin_deg: criterion.margin_deg,
            reference: criterion.reference,
            physics: criterion.physics,
        }
    }

    /// From `start` to `goal` within `tolerance_deg`, identified as the goal.
    pub fn new(start: usize, goal: usize, tolerance_deg: f64) -> Self {
        Self {
            start,
            goal,
            tolerance_deg,
            goal_test: GoalTest::Identity,
            pose_weight: DEFAULT_POSE_WEIGHT,
            margin_deg: 0.0,
            reference: GoalReference::default(),
            physics: Physics::default(),
        }
    }
}

/// Where the grasps a regrasp's end is compared with are held from: the goal (for the
/// tolerance) and, with the identity test, the other grasps of its object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalReference {
    /// Each grasp from its own recorded state: its posture with the object at its recorded
    /// pose ([`GraspScene::held_state`], simulated once per process). A regrasp does not move
    /// the object to the goal's recorded pose, so even an exact path to the goal can end far
    /// from this: the joint-space line then passes only about twice as often as a ramp to
    /// the wrong grasp (`docs/results/goal-reference.md`). The default until 2026-12-22.
    Recorded,
    /// Each grasp from where this regrasp's path left the hand and the object
    /// ([`GraspScene::held_state_from`]): the object's placement is the same for the end and
    /// for every grasp it is compared with, so only the grasp differs. Every grasp of the
    /// object is settled for every replay that kept its hold (no bound prunes them here), so a
    /// judge costs a few times its replay. The default: the line passes tens of times as
    /// often as the wrong grasp.
    #[default]
    InPlace,
}

impl GoalReference {
    /// The name on the command line (`recorded`, `in-place`).
    pub fn name(&self) -> &'static str {
        match self {
            GoalReference::Recorded => "recorded",
            GoalReference::InPlace => "in-place",
        }
    }

    /// Whether this is [`GoalReference::Recorded`], which cell keys do not name (it was the
    /// default when the keys of earlier results were made).
    pub fn is_recorded(&self) -> bool {
        *self == GoalReference::Recorded
    }
}

/// What "the hand ended in the goal grasp" means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalTest {
    /// Within the tolerance of the goal *and* nearer to it than to every other recorded
    /// grasp of the object (each as the hand holds it): the goal is identified.
    #[default]
    Identity,
    /// Within the tolerance of the goal only: a grasp near the goal also passes (the test
    /// before the identity check, kept to show what the check removes).
    Tolerance,
}

/// The goal tolerances (degrees RMS) of every success-versus-tolerance curve.
pub const TOLERANCE_CURVE_DEG: [f64; 8] = [3.0, 5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0];

/// How far a grasp as the hand holds it can be from its recorded angles (degrees RMS): the
/// squeeze aims flexion joints [`synergy_hands::grasp::SQUEEZE_DEG`] past them, and a margin
/// for joints the contact pushes. A grasp whose recorded angles are farther than this plus the
/// best distance so far from an end posture cannot be nearer to it (triangle inequality), so
/// the identity test simulates only grasps within that bound.
pub const HELD_OFFSET_BOUND_DEG: f64 = synergy_hands::grasp::SQUEEZE_DEG + 5.0;

/// [`HELD_OFFSET_BOUND_DEG`] under a physics' squeeze.
pub fn held_offset_bound_deg(physics: &Physics) -> f64 {
    physics.squeeze_deg + (HELD_OFFSET_BOUND_DEG - synergy_hands::grasp::SQUEEZE_DEG)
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

/// The scene of grasp `start`'s object under `physics`, with its recorded object pose.
pub(super) fn scene_of(
    ds: &Dataset,
    start: usize,
    physics: Physics,
) -> Result<(GraspScene, [f64; 7]), String> {
    let poses = ds.poses().ok_or(
        "the dataset has no object poses (obj_* columns): a regrasp starts from a recorded grasp",
    )?;
    let object = synergy_hands::object(ds.labels()[start].object).ok_or("unknown object")?;
    let scene = GraspScene::with_physics(ds.hand(), object, Quality::Fast, physics)?;
    Ok((scene, poses[start]))
}

/// Replay `targets` (degrees) for `task` and judge it.
pub fn replay(ds: &Dataset, task: Task, targets: &[Vec<f64>]) -> Result<(Verdict, Replay), String> {
    let (mut scene, pose) = scene_of(ds, task.start, task.physics)?;
    let replay = scene.replay(ds.grasp(task.start), &pose, targets);
    Ok((verdict(ds, &mut scene, task, targets, &replay)?, replay))
}

/// Where the simulated hand settles holding grasp `goal` from its recorded state (posture and
/// object pose, [`GraspScene::held_state`]); `scene` is reused when it holds the goal's object.
pub fn held_state(ds: &Dataset, scene: &mut GraspScene, goal: usize) -> Result<HeldState, String> {
    let poses = ds.poses().ok_or("the dataset has no object poses")?;
    if scene.object_id() == ds.labels()[goal].object {
        Ok(scene.held_state(ds.grasp(goal), &poses[goal]))
    } else {
        let (mut other, pose) = scene_of(ds, goal, scene.physics())?;
        Ok(other.held_state(ds.grasp(goal), &pose))
    }
}

/// Judge a replay of `targets` for `task` in `scene` (which it ran in): the goal as the hand
/// holds it, and with [`GoalTest::Identity`] the grasp of the object the end is nearest to.
pub fn verdict(
    ds: &Dataset,
    scene: &mut GraspScene,
    task: Task,
    targets: &[Vec<f64>],
    replay: &Replay,
) -> Result<Verdict, String> {
    if let (GoalReference::InPlace, Some(end)) = (task.reference, replay.path_end.as_ref()) {
        return Ok(verdict_in_place(ds, scene, task, targets, replay, end));
    }
    // Here too a replay stopped at its failing step (no path end to hold grasps from): its
    // outcome is that failure under either reference, its goal distances the recorded ones,
    // and it ended there, so there is no end grasp to identify.
    let held = held_state(ds, scene, task.goal)?;
    let v = judged_against(ds, task, targets, replay, &held);
    if task.goal_test == GoalTest::Tolerance || replay.stopped_at.is_some() {
        return Ok(v);
    }
    let own = identity_distance(
        &replay.end_posture,
        &replay.end_pose,
        &held,
        task.pose_weight,
    );
    let others = nearer_candidates(ds, scene, task, replay, own)?;
    Ok(v.identified_by(task.goal, own, &others, task.margin_deg))
}

/// [`judge`] of `replay` for `task`, with the goal as the hand holds it in `held`.
fn judged_against(
    ds: &Dataset,
    task: Task,
    targets: &[Vec<f64>],
    replay: &Replay,
    held: &HeldState,
) -> Verdict {
    judge(
        replay,
        targets,
        ds.grasp(task.start),
        &Goal {
            recorded: ds.grasp(task.goal),
            held: &held.posture,
        },
        task.tolerance_deg,
    )
}

/// [`verdict`] with [`GoalReference::InPlace`]: the goal, and with the identity test every other
/// grasp of its object, held from the state the replay's path ended in.
fn verdict_in_place(
    ds: &Dataset,
    scene: &mut GraspScene,
    task: Task,
    targets: &[Vec<f64>],
    replay: &Replay,
    end: &synergy_hands::grasp::PathEnd,
) -> Verdict {
    let held = scene.held_state_from(end, ds.grasp(task.goal));
    let v = judged_against(ds, task, targets, replay, &held);
    // Only a replay that kept its hold can pass; the others' outcome is already final.
    if task.goal_test == GoalTest::Tolerance || !v.measures.kept_hold {
        return v;
    }
    let distance = |h: &HeldState| {
        identity_distance(&replay.end_posture, &replay.end_pose, h, task.pose_weight)
    };
    let own = distance(&held);
    let object = ds.labels()[task.goal].object;
    let others: Vec<Nearest> = (0..ds.len())
        .filter(|&g| g != task.goal && ds.labels()[g].object == object)
        .map(|g| Nearest {
            grasp: g,
            deg_rms: distance(&scene.held_state_from(end, ds.grasp(g))),
        })
        .collect();
    v.identified_by(task.goal, own, &others, task.margin_deg)
}

/// The other grasps of the goal's object that could be nearer to the replay's end than the
/// goal (at `goal_distance`, [`identity_distance`]), each with its distance from the end as
/// the hand holds it; grasps whose recorded angles are too far to be nearer are not simulated
/// ([`HELD_OFFSET_BOUND_DEG`]: the pose term only adds to a distance, so the joint bound holds).
fn nearer_candidates(
    ds: &Dataset,
    scene: &mut GraspScene,
    task: Task,
    replay: &Replay,
    goal_distance: f64,
) -> Result<Vec<Nearest>, String> {
    let (goal, end) = (task.goal, &replay.end_posture);
    let poses = ds.poses().ok_or("the dataset has no object poses")?;
    let object = ds.labels()[goal].object;
    let mut by_recorded: Vec<(f64, usize)> = (0..ds.len())
        .filter(|&g| g != goal && ds.labels()[g].object == object)
        .map(|g| (rms_deg(end, ds.grasp(g)), g))
        .collect();
    by_recorded.sort_by(|a, b| a.0.total_cmp(&b.0));
    // A grasp within the margin of the best so far decides too.
    let mut best = goal_distance + task.margin_deg;
    let mut out = Vec::new();
    for (recorded, g) in by_recorded {
        if recorded - held_offset_bound_deg(&task.physics) > best {
            break;
        }
        let held = if scene.object_id() == object {
            scene.held_state(ds.grasp(g), &poses[g])
        } else {
            held_state(ds, scene, g)?
        };
        let d = identity_distance(end, &replay.end_pose, &held, task.pose_weight);
        best = best.min(d + task.margin_deg);
        out.push(Nearest {
            grasp: g,
            deg_rms: d,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-place reference of the grasp a path ended at is that replay's own end (within
    /// 3° RMS: 50 more steps of settling), it is the same on a second settling (the saved
    /// state is the whole integration state), and another grasp of the object settled from
    /// the same state ends elsewhere (control: the reference depends on the grasp).
    #[test]
    fn a_path_ends_in_its_own_in_place_reference() {
        let hand = synergy_hands::Hand::named("icub").expect("bundled");
        let ds = crate::dataset::load(&crate::dataset::bundled(hand), &Default::default())
            .expect("bundled data");
        let object = ds.labels()[0].object;
        let same: Vec<usize> = (0..ds.len())
            .filter(|&g| ds.labels()[g].object == object)
            .collect();
        // The line from grasp 0 to its nearest other grasp of the object: likely held.
        let (a, b) = (
            same[0],
            *same[1..]
                .iter()
                .min_by(|x, y| {
                    rms_deg(ds.grasp(same[0]), ds.grasp(**x))
                        .total_cmp(&rms_deg(ds.grasp(same[0]), ds.grasp(**y)))
                })
                .expect("another grasp"),
        );
        let far = *same
            .iter()
            .max_by(|x, y| {
                rms_deg(ds.grasp(b), ds.grasp(**x)).total_cmp(&rms_deg(ds.grasp(b), ds.grasp(**y)))
            })
            .expect("a grasp");
        let targets = crate::regrasp::ramp(ds.grasp(a), ds.grasp(b), 9);
        let (mut scene, pose) = scene_of(&ds, a, Physics::default()).expect("scene");
        let replay = scene.replay(ds.grasp(a), &pose, &targets);
        let end = replay
            .path_end
            .as_ref()
            .expect("a whole replay keeps its path's end");
        let own = scene.held_state_from(end, ds.grasp(b));
        let again = scene.held_state_from(end, ds.grasp(b));
        assert_eq!(own, again, "settling from a saved state is repeatable");
        let d_own = rms_deg(&replay.end_posture, &own.posture);
        assert!(
            d_own < 3.0,
            "the end is {d_own:.2}° RMS from its own reference"
        );
        let other = scene.held_state_from(end, ds.grasp(far));
        let d_other = rms_deg(&replay.end_posture, &other.posture);
        assert!(
            d_other > d_own + 5.0,
            "grasp {far} settled from the same state: {d_other:.2}° against {d_own:.2}°"
        );
    }
}
