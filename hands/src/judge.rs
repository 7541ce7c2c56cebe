//! Whether a replayed regrasp did what it was asked (thesis §5.4): the object never leaves
//! the grasp, it is still held at the end, *and* the hand ends in the goal grasp.
//!
//! A replay ([`crate::grasp::Replay`]) only records what happened; [`judge`] compares it
//! with the recorded start and goal grasps. Success needs all of:
//!
//! 1. the path's first target is within the tolerance of the recorded start (a path that
//!    begins elsewhere makes the hand jump away from the grasp it holds);
//! 2. at least [`MIN_FINGERS`] fingers touch the object throughout every control step, and the
//!    object never moves more than [`DROP_M`] from where it started;
//! 3. the final hold test passes (two fingers, drift under [`crate::grasp::MAX_DRIFT_M`]);
//! 4. the executed final posture is within the tolerance of the recorded goal grasp.
//!
//! Distances between postures are RMS over the hand's dataset joints, in degrees. The first
//! condition that fails, in this order, is the outcome; every measurement is kept either way.

use serde::Serialize;

use crate::grasp::{Replay, ReplayStep, DROP_M};

/// Fingers that must touch the object at every moment of a regrasp.
pub const MIN_FINGERS: usize = 2;

/// Default tolerance (degrees RMS over the hand's joints) between the executed final posture
/// and the goal as the hand holds it, and between a path's first target and the recorded start.
///
/// Chosen on calibration pairs, never on the pairs it judges: 100 same-object pairs per bundled
/// hand drawn among the grasps a model trains on (the default 20 % split, seed 0; pairs within
/// the then tolerance of 10° set apart), disjoint from every held-out test pair; the tolerance
/// where the joint-space line passes most often beyond the better of the wrong-grasp and stay
/// controls, the smallest on a tie (successes of 100, iCub / Shadow, identity test;
/// `synergy simulate --pairs 100 --holdout 0.2 --calibration --control C --goal-tolerance 10`;
/// every sweep recomputes the choice on its own calibration pairs, `calibrated_tolerance`).
/// On the Shadow hand that is 12.5°, the default; on the real iCub hand (its dataset since
/// 2026-12-20) 15°, where its line gains 2 more pairs than the wrong grasp:
///
/// | tolerance | 7.5° | 10° | 12.5° | 15° | 20° |
/// |---|---|---|---|---|---|
/// | line | 11 / 22 | 20 / 28 | 23 / 30 | 25 / 30 | 25 / 31 |
/// | wrong grasp | 7 / 8 | 9 / 12 | 10 / 13 | 10 / 13 | 10 / 14 |
/// | stay | 0 / 0 | 0 / 0 | 0 / 0 | 0 / 0 | 0 / 0 |
/// | line − best control | 4 / 14 | 11 / 16 | 13 / **17** | **15** / 17 | 15 / 17 |
pub const DEFAULT_GOAL_TOLERANCE_DEG: f64 = 12.5;

/// The grasp a regrasp must end in.
#[derive(Debug, Clone, Copy)]
pub struct Goal<'a> {
    /// The recorded goal grasp (dataset joints, degrees).
    pub recorded: &'a [f64],
    /// The posture the simulated hand settles in when it holds the recorded goal grasp from
    /// its recorded state ([`crate::grasp::GraspScene::held_posture`]). The replay's squeeze
    /// closes unblocked joints past their recorded angle, so even a hand that holds the goal
    /// grasp exactly ends 4° (iCub) to 10° (Shadow) RMS from the recorded angles.
    pub held: &'a [f64],
}

/// Root mean square of the difference of two postures (degrees).
pub fn rms_deg(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let n = a.len().max(1) as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt()
}

/// Euclidean distance of two postures (degrees).
pub fn distance_deg(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The rotation angle between two unit quaternions w x y z (degrees).
pub fn rotation_deg(q0: &[f64], q1: &[f64]) -> f64 {
    let dot: f64 = q0.iter().zip(q1).map(|(a, b)| a * b).sum();
    2.0 * dot.abs().min(1.0).acos().to_degrees()
}

/// How a regrasp ended: success, or the first criterion it failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum ReplayOutcome {
    /// Every criterion held.
    Success,
    /// The path's first target is `deg_rms` from the recorded start grasp.
    StartJump {
        /// Distance, degrees RMS.
        deg_rms: f64,
    },
    /// Fewer than [`MIN_FINGERS`] fingers touched the object during control step `step`.
    ContactLost {
        /// The control step (0-based).
        step: usize,
        /// The fewest fingers seen during it.
        fingers: usize,
    },
    /// MuJoCo found the physics diverging (bad accelerations) during control step `step` and
    /// reset the state: nothing after it is a measurement.
    Unstable {
        /// The control step (0-based).
        step: usize,
    },
    /// The object moved more than [`DROP_M`] from where it started, at control step `step`.
    Dropped {
        /// The control step (0-based).
        step: usize,
    },
    /// The final hold test failed.
    NotHeld {
        /// Fingers touching the object after the test.
        fingers: usize,
        /// The object's largest drift during the test (millimetres).
        drift_mm: f64,
    },
    /// The executed final posture is `deg_rms` from the recorded goal grasp.
    GoalMissed {
        /// Distance, degrees RMS.
        deg_rms: f64,
    },
    /// The hand ends within the tolerance of the goal, but nearer to another recorded grasp
    /// of the object ([`Verdict::identified`]): it reached *a* grasp, not the one asked for.
    WrongGrasp {
        /// The dataset index of the grasp it ended nearest to.
        nearest: usize,
        /// Its distance from that grasp as the hand holds it (degrees RMS).
        deg_rms: f64,
        /// Its distance from the goal as the hand holds it (degrees RMS).
        goal_deg_rms: f64,
    },
}

impl ReplayOutcome {
    /// Whether the regrasp succeeded.
    pub fn success(&self) -> bool {
        *self == ReplayOutcome::Success
    }

    /// A short machine-readable reason (`success`, `start-jump`, `unstable`, `contact-lost`,
    /// `dropped`, `not-held`, `goal-missed`, `wrong-grasp`).
    pub fn reason(&self) -> &'static str {
        match self {
            ReplayOutcome::Success => "success",
            ReplayOutcome::StartJump { .. } => "start-jump",
            ReplayOutcome::Unstable { .. } => "unstable",
            ReplayOutcome::ContactLost { .. } => "contact-lost",
            ReplayOutcome::Dropped { .. } => "dropped",
            ReplayOutcome::NotHeld { .. } => "not-held",
            ReplayOutcome::GoalMissed { .. } => "goal-missed",
            ReplayOutcome::WrongGrasp { .. } => "wrong-grasp",
        }
    }

    /// The control step a failure happened at, for those that have one.
    pub fn step(&self) -> Option<usize> {
        match self {
            ReplayOutcome::ContactLost { step, .. }
            | ReplayOutcome::Dropped { step }
            | ReplayOutcome::Unstable { step } => Some(*step),
            _ => None,
        }
    }
}

impl std::fmt::Display for ReplayOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReplayOutcome::Success => write!(
                f,
                "success: held by {MIN_FINGERS}+ fingers at every step and at the end, goal reached"
            ),
            ReplayOutcome::StartJump { deg_rms } => write!(
                f,
                "failure: start jump {deg_rms:.1}° RMS from the recorded start"
            ),
            ReplayOutcome::ContactLost { step, fingers } => write!(
                f,
                "failure: contact lost at step {step} ({fingers} finger(s) touching)"
            ),
            ReplayOutcome::Dropped { step } => write!(f, "failure: dropped at step {step}"),
            ReplayOutcome::Unstable { step } => write!(
                f,
                "failure: the simulation went unstable at step {step} (MuJoCo reset it)"
            ),
            ReplayOutcome::NotHeld { fingers, drift_mm } => write!(
                f,
                "failure: not held at the end ({fingers} finger(s), drifted {drift_mm:.1} mm in the hold test)"
            ),
            ReplayOutcome::GoalMissed { deg_rms } => {
                write!(f, "failure: goal missed by {deg_rms:.1}° RMS")
            }
            ReplayOutcome::WrongGrasp {
                nearest,
                deg_rms,
                goal_deg_rms,
            } => write!(
                f,
                "failure: wrong grasp: ended {deg_rms:.1}° RMS from grasp {nearest}, {} the goal ({goal_deg_rms:.1}°)",
                if deg_rms < goal_deg_rms {
                    "nearer than to"
                } else {
                    "too near to tell it from"
                }
            ),
        }
    }
}

/// What a regrasp measured, whatever its outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measures {
    /// The path's first target against the recorded start (degrees RMS).
    pub start_jump_deg_rms: f64,
    /// The path's last target against the recorded goal (degrees RMS): how far the path
    /// itself (e.g. a decoded one) misses the goal, before any physics.
    pub target_goal_error_deg_rms: f64,
    /// The executed final posture against the goal as the hand holds it ([`Goal::held`];
    /// degrees RMS): the success criterion.
    pub goal_error_deg_rms: f64,
    /// The executed final posture against the recorded goal angles (degrees RMS).
    pub recorded_goal_error_deg_rms: f64,
    /// Fewest fingers touching the object during any control step.
    pub min_fingers: usize,
    /// The control step where that minimum was first seen.
    pub min_fingers_step: usize,
    /// The object's displacement in the palm from its recorded start pose to the end (mm).
    pub displacement_mm: f64,
    /// The object's rotation in the palm from its recorded start pose to the end (degrees).
    pub rotation_deg: f64,
    /// Deepest interpenetration of the object with the hand during the replay (mm).
    pub max_penetration_mm: f64,
    /// The largest total normal force on the object during the replay (N).
    pub max_grip_force_n: f64,
    /// The mean over control steps of each step's largest total normal force (N).
    pub mean_grip_force_n: f64,
    /// Fingers holding the object after the final hold test.
    pub hold_fingers: usize,
    /// The object's largest drift during the final hold test (mm).
    pub hold_drift_mm: f64,
    /// The recorded grasp of the object whose held posture the end posture is nearest to,
    /// the goal among them, when the identity test ran ([`Verdict::identified`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearest: Option<Nearest>,
    /// Whether the object stayed in the hand: no instability, drop or lost contact during the
    /// replay, and held by the final hold test (the criteria no tolerance changes).
    pub kept_hold: bool,
    /// With the identity test: whether the nearest grasp was the goal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub identified: Option<bool>,
}

/// A recorded grasp and the end posture's distance from it as the hand holds it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Nearest {
    /// The grasp's dataset index.
    pub grasp: usize,
    /// Distance (degrees RMS).
    pub deg_rms: f64,
}

/// A judged regrasp.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Success or the first failed criterion.
    pub outcome: ReplayOutcome,
    /// The measurements.
    pub measures: Measures,
}

/// How control step `k` fails the regrasp, if it does (criterion 2): an unstable step, a drop
/// or lost contact. Such a failure is the outcome whatever follows it (only the start jump,
/// known before any physics, comes first), which is what lets a replay stop there
/// ([`crate::grasp::ReplayExtent::UntilFailure`]).
pub fn step_failure(k: usize, s: &ReplayStep) -> Option<ReplayOutcome> {
    if s.unstable {
        Some(ReplayOutcome::Unstable { step: k })
    } else if s.drift > DROP_M {
        Some(ReplayOutcome::Dropped { step: k })
    } else if s.min_fingers < MIN_FINGERS {
        Some(ReplayOutcome::ContactLost {
            step: k,
            fingers: s.min_fingers,
        })
    } else {
        None
    }
}

/// Judge `replay`, which drove the hand through `targets` from the grasp `start`, against
/// `goal`, with `tolerance_deg` (degrees RMS) for both ends.
pub fn judge(
    replay: &Replay,
    targets: &[Vec<f64>],
    start: &[f64],
    goal: &Goal<'_>,
    tolerance_deg: f64,
) -> Verdict {
    let start_jump_deg_rms = targets.first().map_or(0.0, |t| rms_deg(t, start));
    let target_goal_error_deg_rms = targets.last().map_or(0.0, |t| rms_deg(t, goal.recorded));
    let goal_error_deg_rms = rms_deg(&replay.end_posture, goal.held);
    let recorded_goal_error_deg_rms = rms_deg(&replay.end_posture, goal.recorded);
    let (min_fingers_step, min_fingers) = replay
        .steps
        .iter()
        .map(|s| s.min_fingers)
        .enumerate()
        .min_by_key(|(_, f)| *f)
        .unwrap_or((0, replay.hold.fingers));
    let dp: f64 = (0..3)
        .map(|i| (replay.end_pose[i] - replay.start_pose[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let measures = Measures {
        start_jump_deg_rms,
        target_goal_error_deg_rms,
        goal_error_deg_rms,
        recorded_goal_error_deg_rms,
        min_fingers,
        min_fingers_step,
        displacement_mm: dp * 1000.0,
        rotation_deg: rotation_deg(&replay.start_pose[3..], &replay.end_pose[3..]),
        max_penetration_mm: replay
            .steps
            .iter()
            .map(|s| s.penetration)
            .fold(0.0, f64::max)
            * 1000.0,
        max_grip_force_n: replay
            .steps
            .iter()
            .map(|s| s.grip_force)
            .fold(0.0, f64::max),
        mean_grip_force_n: replay.steps.iter().map(|s| s.grip_force).sum::<f64>()
            / replay.steps.len().max(1) as f64,
        hold_fingers: replay.hold.fingers,
        hold_drift_mm: replay.hold.drift * 1000.0,
        nearest: None,
        kept_hold: false,
        identified: None,
    };
    let during = replay
        .steps
        .iter()
        .enumerate()
        .find_map(|(k, s)| step_failure(k, s));
    let mut measures = measures;
    measures.kept_hold = during.is_none() && replay.hold.held();
    let outcome = if start_jump_deg_rms > tolerance_deg {
        ReplayOutcome::StartJump {
            deg_rms: start_jump_deg_rms,
        }
    } else if let Some(o) = during {
        o
    } else if !replay.hold.held() {
        ReplayOutcome::NotHeld {
            fingers: replay.hold.fingers,
            drift_mm: replay.hold.drift * 1000.0,
        }
    } else if goal_error_deg_rms > tolerance_deg {
        ReplayOutcome::GoalMissed {
            deg_rms: goal_error_deg_rms,
        }
    } else {
        ReplayOutcome::Success
    };
    Verdict { outcome, measures }
}

impl Verdict {
    /// The smallest tolerance (degrees RMS) this replay succeeds at: the larger of its start
    /// jump and goal error when it kept its hold (and, with the identity test, ended in the
    /// goal grasp); `None` when it fails at every tolerance. A replay succeeds at tolerance
    /// `t` exactly when this is `Some(p)` with `p ≤ t`, so one replay gives a whole
    /// success-versus-tolerance curve.
    pub fn passing_tolerance_deg(&self) -> Option<f64> {
        let m = &self.measures;
        (m.kept_hold && m.identified != Some(false))
            .then(|| m.start_jump_deg_rms.max(m.goal_error_deg_rms))
    }

    /// The identity test: the regrasp to grasp `goal` must end in that grasp, nearer to it
    /// than to any other recorded grasp of the object. `own` is the end state's distance from
    /// the goal as the hand holds it and `others` those of the other grasps that could be
    /// nearer, all in one measure (the caller's: joint posture in degrees RMS, possibly with
    /// the object's position). A success ended nearer to another grasp becomes
    /// [`ReplayOutcome::WrongGrasp`]; the nearest grasp is recorded either way.
    pub fn identified(self, goal: usize, own: f64, others: &[Nearest]) -> Self {
        self.identified_by(goal, own, others, 0.0)
    }

    /// [`Verdict::identified`] with a decision margin: the end is the goal only if every other
    /// grasp is farther than the goal by at least `margin` (degrees RMS); an end about as
    /// near to another grasp is not told from it.
    pub fn identified_by(mut self, goal: usize, own: f64, others: &[Nearest], margin: f64) -> Self {
        let own = Nearest {
            grasp: goal,
            deg_rms: own,
        };
        let other = others
            .iter()
            .copied()
            .filter(|n| n.grasp != goal)
            .min_by(|a, b| a.deg_rms.total_cmp(&b.deg_rms));
        let nearest = match other {
            Some(o) if o.deg_rms < own.deg_rms => o,
            _ => own,
        };
        // Strict, so that with no margin the goal wins a tie, as before there was one.
        let rival = other.filter(|o| o.deg_rms - own.deg_rms < margin);
        self.measures.nearest = Some(nearest);
        self.measures.identified = Some(rival.is_none());
        if let (true, Some(rival)) = (self.outcome.success(), rival) {
            self.outcome = ReplayOutcome::WrongGrasp {
                nearest: rival.grasp,
                deg_rms: rival.deg_rms,
                goal_deg_rms: own.deg_rms,
            };
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::Hold;

    fn step(min_fingers: usize, drift: f64) -> ReplayStep {
        ReplayStep {
            min_fingers,
            fingers: min_fingers,
            drift,
            penetration: 0.001,
            grip_force: 2.0,
            unstable: false,
        }
    }

    fn replay(steps: Vec<ReplayStep>, end: Vec<f64>, hold: Hold) -> Replay {
        Replay {
            steps,
            start_pose: [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            // 3 cm along x, and a quarter turn about z.
            end_pose: [
                0.03,
                0.0,
                0.0,
                (std::f64::consts::FRAC_PI_4).cos(),
                0.0,
                0.0,
                (std::f64::consts::FRAC_PI_4).sin(),
            ],
            end_posture: end,
            hold,
            stopped_at: None,
            path_end: None,
        }
    }

    fn both(goal: &[f64]) -> Goal<'_> {
        Goal {
            recorded: goal,
            held: goal,
        }
    }

    const HELD: Hold = Hold {
        fingers: 3,
        drift: 0.002,
    };

    #[test]
    fn known_distances() {
        // (3, 4) apart on two joints: distance 5, RMS 5/√2.
        assert!((distance_deg(&[0.0, 0.0], &[3.0, 4.0]) - 5.0).abs() < 1e-12);
        assert!((rms_deg(&[0.0, 0.0], &[3.0, 4.0]) - 5.0 / 2f64.sqrt()).abs() < 1e-12);
        // q and −q are the same rotation.
        assert!(rotation_deg(&[1.0, 0.0, 0.0, 0.0], &[-1.0, 0.0, 0.0, 0.0]).abs() < 1e-9);
    }

    #[test]
    fn each_criterion_fails_with_its_reason_in_order() {
        let start = vec![0.0; 4];
        let goal = vec![20.0; 4];
        let path = vec![start.clone(), vec![10.0; 4], goal.clone()];
        let good = replay(vec![step(3, 0.0); 3], vec![21.0; 4], HELD);
        let v = judge(&good, &path, &start, &both(&goal), 5.0);
        assert_eq!(v.outcome, ReplayOutcome::Success);
        assert!((v.measures.goal_error_deg_rms - 1.0).abs() < 1e-12);
        assert!((v.measures.displacement_mm - 30.0).abs() < 1e-9);
        assert!((v.measures.rotation_deg - 90.0).abs() < 1e-9);
        assert!((v.measures.max_penetration_mm - 1.0).abs() < 1e-9);

        // The hand never moves: held throughout, but 20° RMS from the goal.
        let still = replay(vec![step(3, 0.0); 3], start.clone(), HELD);
        let v = judge(&still, &vec![start.clone(); 3], &start, &both(&goal), 5.0);
        assert_eq!(v.outcome, ReplayOutcome::GoalMissed { deg_rms: 20.0 });
        assert_eq!(v.outcome.to_string(), "failure: goal missed by 20.0° RMS");

        // One finger during step 1 is a lost grasp, even if the end is right.
        let slip = replay(
            vec![step(3, 0.0), step(1, 0.0), step(2, 0.0)],
            goal.clone(),
            HELD,
        );
        let v = judge(&slip, &path, &start, &both(&goal), 5.0);
        assert_eq!(
            v.outcome,
            ReplayOutcome::ContactLost {
                step: 1,
                fingers: 1
            }
        );
        assert_eq!(
            (v.measures.min_fingers, v.measures.min_fingers_step),
            (1, 1)
        );

        // Drift beyond DROP_M is a drop, reported before a later contact loss.
        let drop = replay(
            vec![step(2, DROP_M + 0.01), step(0, 0.1)],
            goal.clone(),
            HELD,
        );
        assert_eq!(
            judge(&drop, &path, &start, &both(&goal), 5.0).outcome,
            ReplayOutcome::Dropped { step: 0 }
        );

        // A step where MuJoCo reset the diverging physics: nothing after it counts, even a
        // replay that looks held and on target.
        let mut blown = vec![step(3, 0.0); 3];
        blown[1].unstable = true;
        let v = judge(
            &replay(blown, goal.clone(), HELD),
            &path,
            &start,
            &both(&goal),
            5.0,
        );
        assert_eq!(v.outcome, ReplayOutcome::Unstable { step: 1 });
        assert_eq!(v.outcome.reason(), "unstable");

        // A failed final hold test.
        let loose = Hold {
            fingers: 1,
            drift: 0.02,
        };
        let v = judge(
            &replay(vec![step(2, 0.0)], goal.clone(), loose),
            &path,
            &start,
            &both(&goal),
            5.0,
        );
        assert_eq!(v.outcome.reason(), "not-held");

        // A path that starts 10° RMS away jumps, whatever follows.
        let away = vec![vec![10.0; 4], goal.clone()];
        let v = judge(&good, &away, &start, &both(&goal), 5.0);
        assert_eq!(v.outcome, ReplayOutcome::StartJump { deg_rms: 10.0 });
        // ... and is accepted under a looser tolerance.
        assert_eq!(
            judge(&good, &away, &start, &both(&goal), 10.5).outcome,
            ReplayOutcome::Success
        );
    }

    /// One replay's passing tolerance is where judging it flips from failure to success, at
    /// both ends; a replay that lost its hold, or ended in another grasp, passes at none.
    #[test]
    fn passing_tolerance_is_where_the_verdict_flips() {
        let start = vec![0.0; 4];
        let goal = vec![20.0; 4];
        // Starts 3° RMS off and ends 2° RMS off: it passes from 3° on.
        let path = vec![vec![3.0; 4], goal.clone()];
        let good = replay(vec![step(3, 0.0)], vec![22.0; 4], HELD);
        let p = judge(&good, &path, &start, &both(&goal), 1.0)
            .passing_tolerance_deg()
            .expect("it kept its hold");
        assert!((p - 3.0).abs() < 1e-12);
        assert!(judge(&good, &path, &start, &both(&goal), p)
            .outcome
            .success());
        assert!(!judge(&good, &path, &start, &both(&goal), p - 1e-9)
            .outcome
            .success());
        // Ends 8° RMS off: the goal error sets it.
        let far = replay(vec![step(3, 0.0)], vec![28.0; 4], HELD);
        let v = judge(&far, &path, &start, &both(&goal), 5.0);
        assert_eq!(v.outcome.reason(), "goal-missed");
        assert_eq!(v.passing_tolerance_deg(), Some(8.0));
        // Negative controls: a lost contact fails at every tolerance, and so does an end
        // identified as another grasp (even one that failed on its tolerance).
        let slip = replay(vec![step(1, 0.0)], goal.clone(), HELD);
        assert_eq!(
            judge(&slip, &path, &start, &both(&goal), 50.0).passing_tolerance_deg(),
            None
        );
        let other = Nearest {
            grasp: 3,
            deg_rms: 1.0,
        };
        assert_eq!(v.identified(7, 8.0, &[other]).passing_tolerance_deg(), None);
    }

    /// The identity test: a success nearer to another grasp is a wrong grasp, one nearest to
    /// its goal stays a success, and a failure stays the failure it was.
    #[test]
    fn a_success_nearer_to_another_grasp_is_a_wrong_grasp() {
        let start = vec![0.0; 4];
        let goal = vec![20.0; 4];
        let held = Hold {
            fingers: 3,
            drift: 0.001,
        };
        // Ends 2° RMS from the goal.
        let end: Vec<f64> = vec![22.0; 4];
        let path = vec![start.clone(), goal.clone()];
        let v = judge(
            &replay(vec![step(3, 0.0)], end, held),
            &path,
            &start,
            &both(&goal),
            5.0,
        );
        assert!(v.outcome.success());
        let near = |grasp, deg_rms| Nearest { grasp, deg_rms };
        let wrong = v.clone().identified(7, 2.0, &[near(3, 1.5), near(4, 6.0)]);
        assert_eq!(
            wrong.outcome,
            ReplayOutcome::WrongGrasp {
                nearest: 3,
                deg_rms: 1.5,
                goal_deg_rms: 2.0
            }
        );
        assert_eq!(wrong.outcome.reason(), "wrong-grasp");
        let right = v.clone().identified(7, 2.0, &[near(4, 6.0)]);
        assert!(right.outcome.success());
        assert_eq!(right.measures.nearest, Some(near(7, 2.0)));
        // The goal listed among the others changes nothing.
        assert!(v
            .clone()
            .identified(7, 2.0, &[near(7, 0.0)])
            .outcome
            .success());
        // With a margin, a grasp farther than the goal but by less than the margin is not told
        // from it; one farther by more is.
        let close = v.clone().identified_by(7, 2.0, &[near(4, 2.5)], 1.0);
        assert_eq!(close.outcome.reason(), "wrong-grasp");
        assert!(
            close
                .outcome
                .to_string()
                .contains("too near to tell it from the goal"),
            "{}",
            close.outcome
        );
        assert_eq!(close.measures.nearest, Some(near(7, 2.0)));
        assert!(v
            .clone()
            .identified_by(7, 2.0, &[near(4, 2.5)], 0.4)
            .outcome
            .success());
        let failed = judge(
            &replay(vec![step(1, 0.0)], vec![22.0; 4], held),
            &path,
            &start,
            &both(&goal),
            5.0,
        );
        assert_eq!(
            failed.clone().identified(7, 2.0, &[near(3, 1.5)]).outcome,
            failed.outcome
        );
    }
}
