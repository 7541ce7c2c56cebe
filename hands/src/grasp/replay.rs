//! A regrasp replayed in a scene: from a recorded grasp through joint targets, with what each
//! step observed.

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};

use super::scene::*;

/// Object displacement that counts as dropped (metres).
pub const DROP_M: f64 = 0.05;

/// Simulation steps of settling per control step under the default physics (0.2 s; see
/// [`super::Physics::settle_steps`]).
pub const SETTLE_STEPS: usize = 100;

/// One control step of a replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayStep {
    /// Fewest fingers touching the object during the step.
    pub min_fingers: usize,
    /// Fingers touching it at the end of the step.
    pub fingers: usize,
    /// Object displacement from the start at the end of the step (metres).
    pub drift: f64,
    /// Deepest interpenetration of the object with the hand seen during the step (metres).
    pub penetration: f64,
    /// The largest total normal force on the object seen during the step (newtons): how
    /// hard the hand grips.
    pub grip_force: f64,
    /// Whether MuJoCo found the physics diverging during the step and reset the state
    /// (its bad-acceleration warning): the step's other numbers then measure nothing.
    pub unstable: bool,
}

/// Everything a replay observed; [`crate::judge::judge`] decides whether it succeeded.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// One record per control step (target).
    pub steps: Vec<ReplayStep>,
    /// The object's recorded pose the replay started from (palm frame).
    pub start_pose: [f64; 7],
    /// The hand's executed posture at the end, after the final hold test (dataset joints,
    /// degrees).
    pub end_posture: Vec<f64>,
    /// The object's pose after the last step, before the final hold test (palm frame).
    pub end_pose: [f64; 7],
    /// The hold test run from the final state, squeezing the last target.
    pub hold: Hold,
    /// The control step a [`ReplayExtent::UntilFailure`] replay stopped at because it failed
    /// there ([`crate::judge::step_failure`]): the steps after it and the hold test were not
    /// run (`hold` then holds nothing), and the end pose and posture are that step's.
    pub stopped_at: Option<usize>,
    /// The simulation as the path left it, just before the final hold test (none when the
    /// replay stopped before its end): where [`GraspScene::held_state_from`] settles other
    /// grasps, with the object where this regrasp put it.
    pub path_end: Option<PathEnd>,
}

/// A replay's simulation state at the end of its path, before the final hold test: MuJoCo's
/// integration state (`mj_getState`, `mjSTATE_INTEGRATION`) of the scene it ran in.
#[derive(Debug, Clone, PartialEq)]
pub struct PathEnd {
    /// The scene's hash ([`GraspScene`]'s `scene_hash`): a state only restores in its scene.
    scene: u64,
    state: Vec<f64>,
}

/// The part of MuJoCo's state a [`PathEnd`] keeps: everything integration reads (time,
/// positions, velocities, controls, applied forces, warm start).
const PATH_END_STATE: u32 = mujoco_rs::mujoco_c::mjtState::mjSTATE_INTEGRATION as u32;

/// How much of a replay to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReplayExtent {
    /// Every control step and the final hold test: every measurement of the whole replay.
    #[default]
    Whole,
    /// Stop at the first control step that fails the regrasp ([`crate::judge::step_failure`]):
    /// its outcome, failure reason and passing tolerance (none) are those of the whole
    /// replay, since such a failure is final; only measurements after it are missing. What a
    /// sweep replays, which keeps nothing else of a failed replay.
    UntilFailure,
}

/// Where a hand holding a recorded grasp settles ([`GraspScene::held_state`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HeldState {
    /// The posture (dataset joints, degrees).
    pub posture: Vec<f64>,
    /// The object's pose in the palm frame (position in metres, quaternion w x y z).
    pub pose: [f64; 7],
}

/// Held postures already simulated, shared by every scene of the process: every judge of a
/// sweep — many cells replaying the same goals against the same neighbours — simulates each
/// grasp once.
static HELD: super::memo::Memo<HeldState> = super::memo::Memo::new();

impl GraspScene {
    /// Replay a regrasp: start from a recorded grasp (posture and object pose), then drive the
    /// hand through `targets` (dataset joints, degrees), settling [`SETTLE_STEPS`] per target,
    /// with the object's weight pulling it down (-z) throughout.
    pub fn replay(&mut self, start: &[f64], pose: &[f64; 7], targets: &[Vec<f64>]) -> Replay {
        self.replay_observed(start, pose, targets, ReplayExtent::Whole, &mut |_| true)
    }

    /// [`GraspScene::replay`] run to `extent`.
    pub fn replay_to(
        &mut self,
        start: &[f64],
        pose: &[f64; 7],
        targets: &[Vec<f64>],
        extent: ReplayExtent,
    ) -> Replay {
        self.replay_observed(start, pose, targets, extent, &mut |_| true)
    }

    /// [`GraspScene::replay`], rendering a frame at the start and after every control step and
    /// handing each to `on_frame` as it is rendered (a long render at a large size would not
    /// fit in memory kept whole);
    /// when it returns `false` the replay stops there with
    /// [`crate::render::RenderError::Stopped`] (frames handed so far, of `targets.len() + 1`).
    pub fn replay_streamed(
        &mut self,
        start: &[f64],
        pose: &[f64; 7],
        targets: &[Vec<f64>],
        renderer: &mut crate::render::Renderer,
        on_frame: &mut dyn FnMut(crate::render::Frame) -> bool,
    ) -> Result<Replay, crate::render::RenderError> {
        let mut failure = None;
        let mut done = 0;
        let total = targets.len() + 1;
        let replay = self.replay_observed(start, pose, targets, ReplayExtent::Whole, &mut |data| {
            match renderer.render_data(data) {
                Ok(f) => {
                    done += 1;
                    // `false` from the caller stops the replay at this frame.
                    if !on_frame(f) {
                        failure = Some(crate::render::RenderError::Stopped(done, total));
                    }
                }
                Err(e) => failure = Some(e),
            }
            failure.is_none()
        });
        match failure {
            Some(e) => Err(e),
            None => Ok(replay),
        }
    }

    /// The posture the hand settles in when it holds the recorded grasp (`degrees`, object at
    /// `pose`) as a replay ends: re-simulated with the squeeze rule, then through the hold test
    /// ([`GraspScene::resimulate`]). Joints the object does not block close past the recorded
    /// angle, so this, not the recorded grasp, is what a replay that reached the grasp ends in.
    pub fn held_posture(&mut self, degrees: &[f64], pose: &[f64; 7]) -> Vec<f64> {
        self.held_state(degrees, pose).posture
    }

    /// [`GraspScene::held_posture`] with the object's pose (palm frame) the hold ends in.
    pub fn held_state(&mut self, degrees: &[f64], pose: &[f64; 7]) -> HeldState {
        let key = (
            self.scene_hash,
            degrees.iter().chain(pose).map(|v| v.to_bits()).collect(),
        );
        HELD.get_or(key, || {
            self.resimulate(degrees, pose);
            self.held_here()
        })
    }

    /// Where the hand settles holding the recorded grasp `degrees` from the state a replay's
    /// path ended in ([`Replay::path_end`], which must come from this scene): the object where
    /// that regrasp left it, the hand driven to the grasp's squeeze targets, then through the
    /// hold test, as [`GraspScene::resimulate`] does from a grasp's recorded state. For the
    /// grasp the path ended at, this is the replay's own end up to 50 steps' more settling.
    ///
    /// # Panics
    /// If `end` comes from another scene (a caller's mistake: its state would not fit).
    pub fn held_state_from(&mut self, end: &PathEnd, degrees: &[f64]) -> HeldState {
        assert_eq!(
            end.scene, self.scene_hash,
            "a replay's path end is restored in the scene it ran in"
        );
        self.data
            .set_state(&end.state, PATH_END_STATE)
            .expect("a path end of this scene has its state's size");
        self.squeeze_and_hold(degrees);
        self.held_here()
    }

    /// The hand's posture and the object's pose now, as a [`HeldState`].
    fn held_here(&self) -> HeldState {
        HeldState {
            posture: self.posture(),
            pose: self.object_pose(),
        }
    }

    /// How many times MuJoCo has reset this state for diverging accelerations
    /// (`mjWARN_BADQACC`) since the last reset of the data.
    pub(super) fn instability_resets(&self) -> i32 {
        self.data.ffi().warning[mujoco_rs::mujoco_c::mjtWarning::mjWARN_BADQACC as usize].number
    }

    /// Deepest interpenetration of the object with anything (metres, 0 when none).
    pub(super) fn object_penetration(&self) -> f64 {
        let bodyid = self.model.geom_bodyid();
        self.data
            .contact()
            .iter()
            .filter(|c| {
                bodyid[c.geom[0] as usize] as usize == self.object_body
                    || bodyid[c.geom[1] as usize] as usize == self.object_body
            })
            .map(|c| -c.dist)
            .fold(0.0, f64::max)
    }

    /// The total normal force of every contact on the object (newtons).
    pub(super) fn object_normal_force(&self) -> f64 {
        let bodyid = self.model.geom_bodyid();
        self.data
            .contact()
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                bodyid[c.geom[0] as usize] as usize == self.object_body
                    || bodyid[c.geom[1] as usize] as usize == self.object_body
            })
            // The contact frame's first axis is the normal.
            .map(|(i, _)| self.data.contact_force(i)[0].abs())
            .sum()
    }

    pub(super) fn replay_observed(
        &mut self,
        start: &[f64],
        pose: &[f64; 7],
        targets: &[Vec<f64>],
        extent: ReplayExtent,
        observe: &mut dyn FnMut(&mut MjData<Arc<MjModel>>) -> bool,
    ) -> Replay {
        self.set_state(start, pose);
        self.set_targets(&self.squeeze(start));
        self.step(50);
        let origin = self.object_pos();
        // Gravity as a push of the object's weight along −z, unless the physics says otherwise
        // (off, or real gravity in the scene).
        let weight = self.mass * 9.81;
        if self.physics.gravity == super::physics::Gravity::Push {
            self.data.xfrc_applied_mut()[self.object_body] = [0.0, 0.0, -weight, 0.0, 0.0, 0.0];
        }
        // `observe` returning false ends the replay early (a stopped render: its result is
        // dropped, so the steps left and the hold test are not run).
        let mut go_on = observe(&mut self.data);
        let mut steps = Vec::with_capacity(targets.len());
        let mut stopped_at = None;
        for t in targets {
            if !go_on || stopped_at.is_some() {
                break;
            }
            self.set_targets(&self.squeeze(t));
            let mut min_fingers = usize::MAX;
            let mut penetration: f64 = 0.0;
            let mut grip_force: f64 = 0.0;
            let resets = self.instability_resets();
            for _ in 0..self.physics.settle_steps() / 10 {
                self.step(10);
                min_fingers = min_fingers.min(self.finger_contacts());
                penetration = penetration.max(self.object_penetration());
                grip_force = grip_force.max(self.object_normal_force());
            }
            let p = self.object_pos();
            let drift = ((p[0] - origin[0]).powi(2)
                + (p[1] - origin[1]).powi(2)
                + (p[2] - origin[2]).powi(2))
            .sqrt();
            let step = ReplayStep {
                min_fingers,
                fingers: self.finger_contacts(),
                drift,
                penetration,
                grip_force,
                unstable: self.instability_resets() > resets,
            };
            if extent == ReplayExtent::UntilFailure
                && crate::judge::step_failure(steps.len(), &step).is_some()
            {
                stopped_at = Some(steps.len());
            }
            steps.push(step);
            go_on = observe(&mut self.data);
        }
        self.data.xfrc_applied_mut()[self.object_body] = [0.0; 6];
        let end_pose = self.object_pose();
        let whole = go_on && stopped_at.is_none();
        let path_end = whole.then(|| PathEnd {
            scene: self.scene_hash,
            state: self.data.state(PATH_END_STATE).into_vec(),
        });
        let hold = if whole {
            self.hold_test()
        } else {
            super::scene::Hold {
                fingers: 0,
                drift: f64::INFINITY,
            }
        };
        let end_posture = self.posture();
        Replay {
            steps,
            start_pose: *pose,
            end_posture,
            end_pose,
            hold,
            stopped_at,
            path_end,
        }
    }
}
