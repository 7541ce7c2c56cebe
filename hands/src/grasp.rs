//! Physically generated grasps: an object is placed in front of the palm (with seeded pose
//! jitter), the fingers close under position control from an open pre-shape toward the grasp
//! type's closed pre-shape until they meet it, and the grasp is kept only if a hold test passes.
//!
//! The hold test frees the object and pushes it with its own weight in six directions (±x,
//! ±y, ±z, 0.25 s each; the scenes have gravity off so the direction can be chosen): it passes
//! when at least two fingers touch the object at the end and the object moved less than
//! [`MAX_DRIFT_M`]. The hand holds a recorded posture by aiming every flexion joint
//! [`SQUEEZE_DEG`] further than the recorded angle ([`squeeze_targets`]); generation keeps only
//! grasps that pass the test when re-simulated this way from the recorded state, so every kept
//! grasp can be re-simulated from the dataset alone.

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};
use mujoco_rs::wrappers::mj_model::MjtObjBase;

use crate::catalogue::{Approach, Object, Shape, OBJECTS};
use crate::mjcf::{scene_with_object, Quality};
use crate::spec::HandKind;

/// Largest object drift during the hold test (metres).
pub const MAX_DRIFT_M: f64 = 0.015;
/// How far past a recorded angle each flexion joint aims to keep its grip (degrees).
pub const SQUEEZE_DEG: f64 = 15.0;
/// Object density (kg/m³): light, hollow-ish household objects.
const DENSITY: f64 = 250.0;

/// Size factor of the object set for a hand (the iCub hand is child-sized).
pub fn object_scale(hand: HandKind) -> f64 {
    match hand {
        HandKind::Shadow => 1.0,
        HandKind::ICub => 0.55,
    }
}

/// Where objects go for a hand: the centre point in front of the palm face (world frame) and
/// the palm body's world position (poses are recorded relative to it; the palm is not rotated).
fn placement(hand: HandKind) -> ([f64; 3], [f64; 3]) {
    match hand {
        // The real hand's palm (openai_shadow::PALM_POS), face at y = -0.0111, knuckles at
        // z 0.095 above it.
        HandKind::Shadow => {
            let p = crate::openai_shadow::PALM_POS;
            ([p[0] + 0.012, p[1] - 0.012, p[2] + 0.115], p)
        }
        // Palm at (0.02, 0, 0.08), face at y ≈ -0.009, fingers along -x from x ≈ -0.03.
        HandKind::ICub => ([-0.045, -0.009, 0.10], [0.02, 0.0, 0.08]),
    }
}

/// MJCF geom attributes and the half-extent along the palm normal (y) of an object, sized for
/// the hand and oriented for its approach.
fn object_geom(o: &Object, hand: HandKind) -> (String, f64, f64) {
    let scale = object_scale(hand);
    let mm = |v: f64| v * scale / 1000.0;
    // A quarter turn in the scene's angle unit: our iCub file is in degrees, the Shadow
    // model's files in radians.
    let quarter = match hand {
        HandKind::ICub => "90".to_string(),
        HandKind::Shadow => std::f64::consts::FRAC_PI_2.to_string(),
    };
    match o.shape {
        Shape::Sphere { diameter_mm } => {
            let r = mm(diameter_mm) / 2.0;
            (
                format!(r#"type="sphere" size="{r}""#),
                r,
                DENSITY * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
            )
        }
        Shape::Cylinder {
            diameter_mm,
            height_mm,
        } => {
            let (r, h) = (mm(diameter_mm) / 2.0, mm(height_mm) / 2.0);
            let mass = DENSITY * std::f64::consts::PI * r * r * 2.0 * h;
            match o.approach {
                // End face toward the palm: the axis along the palm normal.
                Approach::Top => (
                    format!(r#"type="cylinder" size="{r} {h}" euler="{quarter} 0 0""#),
                    h,
                    mass,
                ),
                // Mantle toward the palm: the axis across the palm (x).
                _ => (
                    format!(r#"type="cylinder" size="{r} {h}" euler="0 {quarter} 0""#),
                    r,
                    mass,
                ),
            }
        }
        Shape::Box {
            length_mm,
            width_mm,
            depth_mm,
        } => {
            let (l, w, d) = (mm(length_mm) / 2.0, mm(width_mm) / 2.0, mm(depth_mm) / 2.0);
            let mass = DENSITY * 8.0 * l * w * d;
            // (x, y, z) half-sizes: y is the extent along the palm normal.
            let (x, y, z) = match o.approach {
                Approach::LargeSide => (w, d, l),
                Approach::SmallSide => (d, l, w),
                Approach::MediumSide => (l, w, d),
                _ => (w, d, l),
            };
            (format!(r#"type="box" size="{x} {y} {z}""#), y, mass)
        }
    }
}

/// The grasp types that suit an object (ids of thesis Table A.2).
pub fn suitable_grasps(o: &Object) -> &'static [u8] {
    match (o.shape, o.approach) {
        (Shape::Sphere { .. }, _) => &[1, 2, 4, 5, 7, 8],
        (Shape::Cylinder { diameter_mm, .. }, _) if diameter_mm <= 15.0 => &[3, 4, 6, 7, 8],
        (Shape::Cylinder { .. }, Approach::Top) => &[1, 2, 4, 7, 8],
        (Shape::Cylinder { .. }, _) => &[2, 3, 5, 6, 8],
        (Shape::Box { .. }, _) => &[1, 2, 3, 5, 6, 7],
    }
}

/// Closed pre-shape of a grasp type: per dataset joint, the fraction of its range to aim for.
/// The eight types differ as the grasp taxonomy describes them (Feix et al.): which fingers
/// close and how far, how the distal joints bend against the proximal ones, how far apart the
/// fingers spread and where the thumb goes ([`PRESHAPE_MIN_DISTANCE_DEG`] apart pairwise).
fn closed_preshape(hand: HandKind, grasp: u8) -> Vec<f64> {
    match hand {
        HandKind::Shadow => {
            // Per finger (first, middle, ring, little): J4 spread (0.5 straight), J3 at the
            // knuckle, J2 and J1 at the middle and end joints; the thumb THJ5..THJ1.
            type F = [f64; 4];
            let (ff, mf, rf, lf, th): (F, F, F, F, [f64; 5]) = match grasp {
                // Tripod: thumb, index and middle pads; ring and little half closed.
                1 => (
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.45, 0.45, 0.45],
                    [0.5, 0.4, 0.4, 0.4],
                    [0.7, 0.9, 0.5, 0.5, 0.6],
                ),
                // Palmar pinch: thumb and index pads, the others flexed into the palm.
                2 => (
                    [0.5, 0.9, 0.9, 0.9],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.75, 0.9, 0.5, 0.5, 0.7],
                ),
                // Lateral: the thumb, adducted, presses on the side of the index.
                3 => (
                    [0.5, 0.8, 0.8, 0.8],
                    [0.5, 0.8, 0.8, 0.8],
                    [0.5, 0.8, 0.8, 0.8],
                    [0.5, 0.8, 0.8, 0.8],
                    [0.3, 0.5, 0.5, 0.6, 0.7],
                ),
                // Writing tripod: thumb and index pads, the object resting on the middle
                // finger, which curls with ring and little.
                4 => (
                    [0.65, 0.75, 0.6, 0.6],
                    [0.35, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.65, 0.85, 0.5, 0.4, 0.5],
                ),
                // Parallel extension: flexed knuckles, straight fingers, thumb opposed.
                5 => (
                    [0.5, 0.75, 0.15, 0.15],
                    [0.5, 0.75, 0.15, 0.15],
                    [0.5, 0.75, 0.15, 0.15],
                    [0.5, 0.75, 0.15, 0.15],
                    [0.7, 0.9, 0.5, 0.5, 0.3],
                ),
                // Adduction grip: between the sides of index and middle, spread apart then
                // closing; ring and little curled.
                6 => (
                    [0.2, 0.4, 0.3, 0.3],
                    [0.8, 0.4, 0.3, 0.3],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.4, 0.4, 0.5, 0.5, 0.7],
                ),
                // Tip pinch: index and thumb tips, the others straight.
                7 => (
                    [0.5, 0.7, 0.95, 0.95],
                    [0.5, 0.2, 0.2, 0.2],
                    [0.5, 0.2, 0.2, 0.2],
                    [0.5, 0.2, 0.2, 0.2],
                    [0.75, 0.95, 0.5, 0.5, 0.9],
                ),
                // Lateral tripod: thumb on index and middle sides, ring and little half closed.
                _ => (
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.6, 0.6, 0.6],
                    [0.5, 0.6, 0.6, 0.6],
                    [0.35, 0.55, 0.5, 0.6, 0.75],
                ),
            };
            let mut v = Vec::with_capacity(21);
            for f in [ff, mf, rf, lf] {
                v.extend(f);
            }
            v.extend(th);
            v
        }
        HandKind::ICub => {
            // hand_finger (the fingers' adduction: 0 spread apart, 1 together), thumb
            // oppose/proximal/distal, index proximal/distal, middle proximal/distal, pinky
            // (ring and little together). The adduction grip spreads index and middle apart
            // for the object to sit between them; lateral and parallel extension keep the
            // fingers together.
            let (spread, thumb, index, middle, pinky): (f64, [f64; 3], [f64; 2], [f64; 2], f64) =
                match grasp {
                    1 => (0.5, [0.9, 0.6, 0.6], [0.9, 0.9], [0.9, 0.9], 0.4),
                    2 => (0.5, [0.9, 0.6, 0.7], [0.9, 0.9], [0.95, 0.95], 0.95),
                    3 => (0.9, [0.3, 0.6, 0.6], [0.8, 0.8], [0.8, 0.8], 0.8),
                    4 => (0.3, [0.8, 0.6, 0.5], [0.75, 0.6], [0.95, 0.95], 0.95),
                    5 => (0.9, [0.9, 0.5, 0.3], [0.75, 0.15], [0.75, 0.15], 0.6),
                    6 => (0.1, [0.4, 0.4, 0.5], [0.4, 0.3], [0.4, 0.3], 0.95),
                    7 => (0.5, [0.95, 0.7, 0.9], [0.7, 0.95], [0.2, 0.2], 0.2),
                    _ => (0.7, [0.35, 0.6, 0.7], [0.85, 0.85], [0.85, 0.85], 0.6),
                };
            vec![
                spread, thumb[0], thumb[1], thumb[2], index[0], index[1], middle[0], middle[1],
                pinky,
            ]
        }
    }
}

/// The least RMS difference (degrees over the hand's joints) between the closed pre-shapes of
/// any two grasp types, on either hand (tested).
pub const PRESHAPE_MIN_DISTANCE_DEG: f64 = 10.0;

/// Open pre-shape: fingers nearly straight, thumb part-way opposed.
fn open_preshape(hand: HandKind, closed: &[f64]) -> Vec<f64> {
    match hand {
        HandKind::Shadow => {
            let mut v: Vec<f64> = closed.iter().map(|c| 0.12 * c).collect();
            for j in [0, 4, 8, 12, 18] {
                v[j] = closed[j]; // abduction and THJ3 stay where the grasp wants them
            }
            v[16] = closed[16];
            v[17] = 0.5 * closed[17];
            v
        }
        HandKind::ICub => {
            let mut v: Vec<f64> = closed.iter().map(|c| 0.1 * c).collect();
            v[0] = closed[0];
            v[1] = closed[1];
            v
        }
    }
}

/// Whether a dataset joint closes the hand when its angle grows (abduction joints do not).
fn is_flexion(hand: HandKind, j: usize) -> bool {
    match hand {
        HandKind::Shadow => !matches!(j, 0 | 4 | 8 | 12 | 16 | 18),
        HandKind::ICub => j != 0,
    }
}

/// The targets that hold a recorded posture: flexion joints aim [`SQUEEZE_DEG`] further.
pub fn squeeze_targets(hand: HandKind, degrees: &[f64]) -> Vec<f64> {
    hand.spec()
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let extra = if is_flexion(hand, j) {
                SQUEEZE_DEG
            } else {
                0.0
            };
            (degrees[j] + extra).clamp(joint.min_deg, joint.max_deg)
        })
        .collect()
}

/// A compiled hand + object scene with the ids the tests need.
pub struct GraspScene {
    hand: HandKind,
    object_id: u8,
    model: Arc<MjModel>,
    data: MjData<Arc<MjModel>>,
    object_body: usize,
    object_qpos: usize,
    object_qvel: usize,
    mass: f64,
    centre: [f64; 3],
    palm: [f64; 3],
    /// Joint qpos address of each physical hand joint, by name order of the hand's joints.
    joint_adr: Vec<(&'static str, usize)>,
    /// Actuator index per dataset joint; none where a joint follows another (the Shadow
    /// hand's distal joints, coupled by tendon).
    actuators: Vec<Option<usize>>,
    /// Actuators held at 0 (the Shadow hand's wrist and little-finger metacarpal).
    held: Vec<usize>,
    finger_bodies: Vec<(usize, usize)>,
}

/// The outcome of a hold test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hold {
    /// Fingers touching the object at the end.
    pub fingers: usize,
    /// Largest object displacement from the start of the test (metres).
    pub drift: f64,
}

impl Hold {
    /// Whether the object counts as held.
    pub fn held(&self) -> bool {
        self.fingers >= 2 && self.drift < MAX_DRIFT_M
    }
}

impl GraspScene {
    /// The scene of `hand` with catalogue object `object`, at the rendering quality the
    /// simulations use ([`Quality::Fast`]; physics does not depend on it).
    pub fn new(hand: HandKind, object: &Object) -> Result<Self, String> {
        Self::with_quality(hand, object, Quality::Fast)
    }

    /// [`GraspScene::new`] with the scene's rendering quality chosen, for frames.
    pub fn with_quality(hand: HandKind, object: &Object, quality: Quality) -> Result<Self, String> {
        let (geom, _, mass) = object_geom(object, hand);
        let [r, g, b] = object.colour();
        // The contact softness of MuJoCo Menagerie's hands, so grasps hold without jitter: our
        // iCub scene gives it to every geom by default; on the Shadow model, whose files we
        // leave as published, the object brings it (solmix makes its values win the mix).
        let softness = match hand {
            HandKind::Shadow => r#" solref="0.005 1" solimp="0.5 0.99 0.0001" solmix="1000""#,
            HandKind::ICub => "",
        };
        let body = format!(
            r#"    <body name="object" pos="0 0 0.3"><freejoint name="object"/><geom name="object" {geom} mass="{mass}" rgba="{r} {g} {b} 1" contype="2" conaffinity="1" condim="4" friction="1 0.02 0.002"{softness}/></body>"#
        );
        let xml = scene_with_object(hand, quality, &body).map_err(|e| e.to_string())?;
        let model = Arc::new(MjModel::from_xml_string(&xml).map_err(|e| format!("{e:?}"))?);
        let data = MjData::new(Arc::clone(&model));
        let id = |t: MjtObjBase, n: &str| {
            model
                .name_to_id(t, n)
                .ok_or_else(|| format!("no {n} in the scene"))
        };
        let object_body = id(MjtObjBase::mjOBJ_BODY, "object")?;
        let oj = id(MjtObjBase::mjOBJ_JOINT, "object")?;
        let object_qpos = model.jnt_qposadr()[oj] as usize;
        let object_qvel = model.jnt_dofadr()[oj] as usize;
        let names: Vec<&'static str> = match hand {
            HandKind::Shadow => crate::openai_shadow::JOINTS
                .iter()
                .map(|m| m.model_joint)
                .chain(crate::openai_shadow::HELD)
                .collect(),
            HandKind::ICub => crate::icub::COUPLED_JOINTS
                .iter()
                .filter(|j| j.axis.is_some())
                .map(|j| j.name)
                .collect(),
        };
        let mut joint_adr = Vec::new();
        for n in names {
            joint_adr.push((
                n,
                model.jnt_qposadr()[id(MjtObjBase::mjOBJ_JOINT, n)?] as usize,
            ));
        }
        let mut actuators = Vec::new();
        let mut held = Vec::new();
        match hand {
            HandKind::Shadow => {
                for m in &crate::openai_shadow::JOINTS {
                    actuators.push(model.name_to_id(
                        MjtObjBase::mjOBJ_ACTUATOR,
                        &crate::openai_shadow::actuator_name(m.model_joint),
                    ));
                }
                for h in crate::openai_shadow::HELD {
                    held.push(id(
                        MjtObjBase::mjOBJ_ACTUATOR,
                        &crate::openai_shadow::actuator_name(h),
                    )?);
                }
            }
            HandKind::ICub => {
                for n in hand.spec().joint_names() {
                    actuators.push(Some(id(MjtObjBase::mjOBJ_ACTUATOR, n)?));
                }
            }
        }
        // Each finger's bodies (for counting finger contacts): body id → finger index.
        let mut finger_bodies = Vec::new();
        let prefixes: &[&str] = match hand {
            HandKind::Shadow => &[
                "robot0:ff",
                "robot0:mf",
                "robot0:rf",
                "robot0:lf",
                "robot0:th",
            ],
            HandKind::ICub => &["thumb", "index", "middle", "ring", "little"],
        };
        for b in 0..model.ffi().nbody as usize {
            let Some(name) = body_name(&model, b) else {
                continue;
            };
            let lower = name.to_ascii_lowercase();
            if let Some(f) = prefixes
                .iter()
                .position(|p| lower.starts_with(&p.to_ascii_lowercase()))
            {
                finger_bodies.push((b, f));
            }
        }
        let (centre, palm) = placement(hand);
        Ok(Self {
            hand,
            object_id: object.id,
            model,
            data,
            object_body,
            object_qpos,
            object_qvel,
            mass,
            centre,
            palm,
            joint_adr,
            actuators,
            held,
            finger_bodies,
        })
    }

    /// The catalogue id of the scene's object.
    pub fn object_id(&self) -> u8 {
        self.object_id
    }

    fn object_pos(&self) -> [f64; 3] {
        let q = self.data.qpos();
        [
            q[self.object_qpos],
            q[self.object_qpos + 1],
            q[self.object_qpos + 2],
        ]
    }

    /// Put the hand at `degrees` (dataset joints) with the object at `pose` (palm frame:
    /// position, then unit quaternion w x y z), everything at rest.
    pub fn set_state(&mut self, degrees: &[f64], pose: &[f64; 7]) {
        self.data.reset();
        let joints = self.physical_radians(degrees);
        for (k, (_, adr)) in self.joint_adr.iter().enumerate() {
            self.data.qpos_mut()[*adr] = joints[k];
        }
        let a = self.object_qpos;
        let q = &mut self.data.qpos_mut()[a..a + 7];
        for (i, v) in q.iter_mut().enumerate() {
            *v = if i < 3 {
                self.palm[i] + pose[i]
            } else {
                pose[i]
            };
        }
        self.set_targets(degrees);
        self.data.forward();
    }

    /// Dataset joints → physical joint angles in `joint_adr` order (radians).
    fn physical_radians(&self, degrees: &[f64]) -> Vec<f64> {
        match self.hand {
            HandKind::Shadow => shadow_model_radians(degrees),
            HandKind::ICub => crate::icub::moving_joint_angles(degrees)
                .into_iter()
                .map(|(_, a)| a.to_radians())
                .collect(),
        }
    }

    /// Actuator targets for dataset joints (degrees). iCub actuators drive leader joints: the
    /// axis value goes through the coupling's gain.
    fn set_targets(&mut self, degrees: &[f64]) {
        let targets: Vec<f64> = match self.hand {
            // Onto the model's coupling and ranges; the distal joints have no actuator.
            HandKind::Shadow => shadow_model_radians(degrees),
            HandKind::ICub => {
                let gains = [1.0 / 3.0, 1.0, 1.0, 0.5, 1.0, 0.5, 1.0, 0.5, 1.0 / 3.0];
                let offsets = [-20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
                (0..9)
                    .map(|i| (gains[i] * degrees[i] + offsets[i]).to_radians())
                    .collect()
            }
        };
        for (k, a) in self.actuators.clone().into_iter().enumerate() {
            if let Some(a) = a {
                self.data.ctrl_mut()[a] = targets[k];
            }
        }
        for a in self.held.clone() {
            self.data.ctrl_mut()[a] = 0.0;
        }
    }

    /// The hand's current posture as dataset joints (degrees, clamped to the ranges).
    pub fn posture(&self) -> Vec<f64> {
        let q = |name: &str| -> f64 {
            self.joint_adr
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(0.0, |(_, a)| self.data.qpos()[*a].to_degrees())
        };
        let raw: Vec<f64> = match self.hand {
            HandKind::Shadow => crate::openai_shadow::from_model(|name| Some(q(name).to_radians()))
                .expect("every mapped joint is in the scene"),
            HandKind::ICub => vec![
                3.0 * (20.0 + q("index_0")),
                q("thumb_0"),
                q("thumb_1"),
                q("thumb_2") + q("thumb_3"),
                q("index_1"),
                q("index_2") + q("index_3"),
                q("middle_1"),
                q("middle_2") + q("middle_3"),
                q("ring_1") + q("ring_2") + q("ring_3"),
            ],
        };
        raw.iter()
            .zip(self.hand.spec().joints)
            .map(|(v, j)| v.clamp(j.min_deg, j.max_deg))
            .collect()
    }

    /// The object's pose in the palm frame (position, quaternion w x y z).
    pub fn object_pose(&self) -> [f64; 7] {
        let q = self.data.qpos();
        let a = self.object_qpos;
        [
            q[a] - self.palm[0],
            q[a + 1] - self.palm[1],
            q[a + 2] - self.palm[2],
            q[a + 3],
            q[a + 4],
            q[a + 5],
            q[a + 6],
        ]
    }

    /// Distinct fingers touching the object.
    pub fn finger_contacts(&self) -> usize {
        let mut fingers = [false; 5];
        let bodyid = self.model.geom_bodyid();
        for c in self.data.contact() {
            let (b1, b2) = (
                bodyid[c.geom[0] as usize] as usize,
                bodyid[c.geom[1] as usize] as usize,
            );
            let other = if b1 == self.object_body {
                b2
            } else if b2 == self.object_body {
                b1
            } else {
                continue;
            };
            if let Some((_, f)) = self.finger_bodies.iter().find(|(b, _)| *b == other) {
                fingers[*f] = true;
            }
        }
        fingers.iter().filter(|f| **f).count()
    }

    fn step(&mut self, n: usize) {
        for _ in 0..n {
            self.data.step();
        }
    }

    /// The hold test from the current state.
    pub fn hold_test(&mut self) -> Hold {
        let start = self.object_pos();
        let weight = self.mass * 9.81;
        let mut drift: f64 = 0.0;
        for dir in [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ] {
            let b = self.object_body;
            self.data.xfrc_applied_mut()[b] = [
                dir[0] * weight,
                dir[1] * weight,
                dir[2] * weight,
                0.0,
                0.0,
                0.0,
            ];
            for _ in 0..5 {
                self.step(25);
                let p = self.object_pos();
                drift = drift.max(
                    ((p[0] - start[0]).powi(2)
                        + (p[1] - start[1]).powi(2)
                        + (p[2] - start[2]).powi(2))
                    .sqrt(),
                );
            }
        }
        self.data.xfrc_applied_mut()[self.object_body] = [0.0; 6];
        self.step(25);
        Hold {
            fingers: self.finger_contacts(),
            drift,
        }
    }

    /// One attempt: close from the open to the closed pre-shape around the object placed at
    /// `offset` (metres, from the placement point) with orientation `quat`; then the hold test.
    /// The recorded posture and pose, or `None`.
    fn attempt(
        &mut self,
        closed: &[f64],
        offset: [f64; 3],
        quat: [f64; 4],
        half_depth: f64,
    ) -> Option<(Vec<f64>, [f64; 7])> {
        let spec = self.hand.spec();
        let deg = |fr: &[f64]| -> Vec<f64> {
            fr.iter()
                .zip(spec.joints)
                .map(|(f, j)| j.min_deg + f * j.span_deg())
                .collect()
        };
        let open = deg(&open_preshape(self.hand, closed));
        let closed = deg(closed);
        let mut pose = [0.0; 7];
        for (i, p) in pose.iter_mut().take(3).enumerate() {
            *p = self.centre[i] - self.palm[i] + offset[i];
        }
        pose[1] -= half_depth + 0.004;
        pose[3..].copy_from_slice(&quat);
        self.set_state(&open, &pose);
        // Close over 0.4 s with the object pinned, then let it settle free for 0.2 s.
        let pinned: Vec<f64> = self.data.qpos()[self.object_qpos..self.object_qpos + 7].to_vec();
        for k in 1..=200 {
            let t = k as f64 / 200.0;
            let target: Vec<f64> = open
                .iter()
                .zip(&closed)
                .map(|(o, c)| o + t.min(1.0) * (c - o))
                .collect();
            self.set_targets(&target);
            self.data.step();
            self.data.qpos_mut()[self.object_qpos..self.object_qpos + 7].copy_from_slice(&pinned);
            for v in &mut self.data.qvel_mut()[self.object_qvel..self.object_qvel + 6] {
                *v = 0.0;
            }
        }
        self.step(100);
        if self.finger_contacts() < 2 {
            return None;
        }
        let posture = self.posture();
        let pose = self.object_pose();
        // Keep it only if it also holds when re-simulated from the recorded state alone.
        self.set_state(&posture, &pose);
        self.set_targets(&squeeze_targets(self.hand, &posture));
        self.step(50);
        self.hold_test().held().then_some((posture, pose))
    }

    /// Re-simulate a recorded grasp (posture, pose) with the squeeze rule and run the hold test.
    pub fn resimulate(&mut self, posture: &[f64], pose: &[f64; 7]) -> Hold {
        self.set_state(posture, pose);
        self.set_targets(&squeeze_targets(self.hand, posture));
        self.step(50);
        self.hold_test()
    }
}

impl GraspScene {
    /// A renderer for this scene.
    pub fn renderer(
        &self,
        width: u32,
        height: u32,
    ) -> Result<crate::render::Renderer, crate::render::RenderError> {
        crate::render::Renderer::for_model(&self.model, width, height)
    }

    /// Render the current state (hand and object).
    pub fn frame(
        &mut self,
        r: &mut crate::render::Renderer,
    ) -> Result<crate::render::Frame, crate::render::RenderError> {
        r.render_data(&mut self.data)
    }
}

/// A Shadow dataset posture as the model's joint angles (radians) in
/// [`crate::openai_shadow::JOINTS`] order, then the held joints.
fn shadow_model_radians(degrees: &[f64]) -> Vec<f64> {
    crate::openai_shadow::to_model(degrees)
        .map(|m| m.joints.into_iter().map(|(_, r)| r).collect())
        .expect("a Shadow posture has the hand's 21 angles (checked where it is read)")
}

fn body_name(model: &MjModel, id: usize) -> Option<String> {
    let adr = *model.name_bodyadr().get(id)? as usize;
    let names = model.names();
    let bytes: Vec<u8> = names[adr..]
        .iter()
        .take_while(|c| **c != 0)
        .map(|c| *c as u8)
        .collect();
    String::from_utf8(bytes).ok()
}

/// A generated grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// Object id.
    pub object: u8,
    /// Grasp-type id.
    pub grasp: u8,
    /// Dataset joint angles, degrees.
    pub degrees: Vec<f64>,
    /// Object pose in the palm frame.
    pub pose: [f64; 7],
}

/// Attempts an object gets per grasp of its share before it sits out.
pub const ATTEMPTS_PER_SHARE: usize = 10;

/// Generation counts per (object, grasp type): (kept, rejected).
pub type Tally = std::collections::BTreeMap<(u8, u8), (usize, usize)>;

/// Generate `count` held grasps for `hand`, seeded. Objects take turns, balanced: an object
/// with its share of the count sits out, and so does one that used
/// [`ATTEMPTS_PER_SHARE`] attempts per grasp of its share (a rarely held object gets many
/// tries, a never held one cannot stall the rest). Each attempt draws a suitable grasp
/// type, pre-shape jitter and object pose jitter. `on_progress(kept, attempts)`
/// is called after every attempt. Fails if the acceptance rate is too low to reach `count`
/// within 20 attempts per grasp.
pub fn generate(
    hand: HandKind,
    count: usize,
    seed: u64,
    on_progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<Generated>, Tally), String> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut scenes: Vec<GraspScene> = OBJECTS
        .iter()
        .map(|o| GraspScene::new(hand, o))
        .collect::<Result<_, _>>()?;
    let mut kept = Vec::with_capacity(count);
    let mut tally = Tally::new();
    let mut attempts = 0;
    let mut turn = 0;
    let first_share = count.div_ceil(OBJECTS.len().min((count / 2).max(1)));
    let mut share = first_share;
    let mut kept_of = [0usize; OBJECTS.len()];
    let mut attempts_of = [0usize; OBJECTS.len()];
    loop {
        if kept.len() >= count {
            // Every object needs two grasps to form test pairs: drop objects seen once and go on.
            let once: Vec<u8> = (1..=OBJECTS.len() as u8)
                .filter(|o| kept.iter().filter(|g: &&Generated| g.object == *o).count() == 1)
                .collect();
            if once.is_empty() {
                break;
            }
            // Not written after all: the tally counts them as rejected, so its kept column is
            // what the file holds.
            for g in kept.iter().filter(|g| once.contains(&g.object)) {
                let entry = tally.entry((g.object, g.grasp)).or_default();
                entry.0 -= 1;
                entry.1 += 1;
            }
            kept.retain(|g| !once.contains(&g.object));
            for o in &once {
                kept_of[usize::from(*o) - 1] = 0;
            }
        }
        if attempts >= 20 * count.max(1) {
            return Err(format!(
                "only {} of {count} grasps held after {attempts} attempts",
                kept.len()
            ));
        }
        // Fewer grasps than two per object: take turns among count / 2 objects only, so each
        // object kept can have the two grasps a test pair needs.
        let objects = OBJECTS.len().min((count / 2).max(1));
        let k = turn % objects;
        turn += 1;
        // Balanced: an object that has its share sits out, and so does one that has used
        // its attempts (it is rarely or never held); when all sit out, every share grows.
        let done = |o: usize, share: usize| {
            kept_of[o] >= share || attempts_of[o] >= ATTEMPTS_PER_SHARE * first_share
        };
        if (0..objects).all(|o| done(o, share)) {
            share += 1;
        }
        if done(k, share) {
            continue;
        }
        attempts_of[k] += 1;
        attempts += 1;
        let object = &OBJECTS[k];
        let types = suitable_grasps(object);
        let grasp = types[rng.gen_range(0..types.len())];
        let closed: Vec<f64> = closed_preshape(hand, grasp)
            .iter()
            .map(|f| (f + rng.gen_range(-0.08..0.08)).clamp(0.0, 1.0))
            .collect();
        let s = object_scale(hand) * 0.005;
        let offset = [
            rng.gen_range(-s..s),
            rng.gen_range(-s..s),
            rng.gen_range(-s..s),
        ];
        // A small random rotation (up to about 10 degrees).
        let axis = [
            rng.gen_range(-1.0..1.0f64),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        ];
        let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
            .sqrt()
            .max(1e-9);
        let half = rng.gen_range(0.0..10f64).to_radians() / 2.0;
        let quat = [
            half.cos(),
            half.sin() * axis[0] / norm,
            half.sin() * axis[1] / norm,
            half.sin() * axis[2] / norm,
        ];
        let (_, half_depth, _) = object_geom(object, hand);
        let entry = tally.entry((object.id, grasp)).or_default();
        match scenes[k].attempt(&closed, offset, quat, half_depth) {
            Some((degrees, pose)) => {
                entry.0 += 1;
                kept_of[k] += 1;
                kept.push(Generated {
                    object: object.id,
                    grasp,
                    degrees,
                    pose,
                });
            }
            None => entry.1 += 1,
        }
        on_progress(kept.len(), attempts);
    }
    Ok((kept, tally))
}

/// Object displacement that counts as dropped (metres).
pub const DROP_M: f64 = 0.05;

/// Simulation steps of settling per control step (0.2 s).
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
}

impl GraspScene {
    /// Replay a regrasp: start from a recorded grasp (posture and object pose), then drive the
    /// hand through `targets` (dataset joints, degrees), settling [`SETTLE_STEPS`] per target,
    /// with the object's weight pulling it down (-z) throughout.
    pub fn replay(&mut self, start: &[f64], pose: &[f64; 7], targets: &[Vec<f64>]) -> Replay {
        self.replay_observed(start, pose, targets, &mut |_| {})
    }

    /// [`GraspScene::replay`], rendering a frame at the start and after every control step.
    pub fn replay_frames(
        &mut self,
        start: &[f64],
        pose: &[f64; 7],
        targets: &[Vec<f64>],
        renderer: &mut crate::render::Renderer,
    ) -> Result<(Replay, Vec<crate::render::Frame>), crate::render::RenderError> {
        self.replay_frames_with_progress(start, pose, targets, renderer, &mut |_, _| {})
    }

    /// [`GraspScene::replay_frames`], calling `on_frame(done, total)` after every frame so
    /// that a long render can show its progress (`total` is `targets.len() + 1`).
    pub fn replay_frames_with_progress(
        &mut self,
        start: &[f64],
        pose: &[f64; 7],
        targets: &[Vec<f64>],
        renderer: &mut crate::render::Renderer,
        on_frame: &mut dyn FnMut(usize, usize),
    ) -> Result<(Replay, Vec<crate::render::Frame>), crate::render::RenderError> {
        let mut frames = Vec::new();
        let mut failure = None;
        let total = targets.len() + 1;
        let replay = self.replay_observed(start, pose, targets, &mut |data| {
            match renderer.render_data(data) {
                Ok(f) => frames.push(f),
                Err(e) => failure = Some(e),
            }
            on_frame(frames.len(), total);
        });
        match failure {
            Some(e) => Err(e),
            None => Ok((replay, frames)),
        }
    }

    /// The posture the hand settles in when it holds the recorded grasp (`degrees`, object at
    /// `pose`) as a replay ends: re-simulated with the squeeze rule, then through the hold test
    /// ([`GraspScene::resimulate`]). Joints the object does not block close past the recorded
    /// angle, so this, not the recorded grasp, is what a replay that reached the grasp ends in.
    pub fn held_posture(&mut self, degrees: &[f64], pose: &[f64; 7]) -> Vec<f64> {
        self.resimulate(degrees, pose);
        self.posture()
    }

    /// How many times MuJoCo has reset this state for diverging accelerations
    /// (`mjWARN_BADQACC`) since the last reset of the data.
    fn instability_resets(&self) -> i32 {
        self.data.ffi().warning[mujoco_rs::mujoco_c::mjtWarning::mjWARN_BADQACC as usize].number
    }

    /// Deepest interpenetration of the object with anything (metres, 0 when none).
    fn object_penetration(&self) -> f64 {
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

    fn replay_observed(
        &mut self,
        start: &[f64],
        pose: &[f64; 7],
        targets: &[Vec<f64>],
        observe: &mut dyn FnMut(&mut MjData<Arc<MjModel>>),
    ) -> Replay {
        self.set_state(start, pose);
        self.set_targets(&squeeze_targets(self.hand, start));
        self.step(50);
        let origin = self.object_pos();
        let weight = self.mass * 9.81;
        self.data.xfrc_applied_mut()[self.object_body] = [0.0, 0.0, -weight, 0.0, 0.0, 0.0];
        observe(&mut self.data);
        let mut steps = Vec::with_capacity(targets.len());
        for t in targets {
            self.set_targets(&squeeze_targets(self.hand, t));
            let mut min_fingers = usize::MAX;
            let mut penetration: f64 = 0.0;
            let resets = self.instability_resets();
            for _ in 0..SETTLE_STEPS / 10 {
                self.step(10);
                min_fingers = min_fingers.min(self.finger_contacts());
                penetration = penetration.max(self.object_penetration());
            }
            let p = self.object_pos();
            let drift = ((p[0] - origin[0]).powi(2)
                + (p[1] - origin[1]).powi(2)
                + (p[2] - origin[2]).powi(2))
            .sqrt();
            steps.push(ReplayStep {
                min_fingers,
                fingers: self.finger_contacts(),
                drift,
                penetration,
                unstable: self.instability_resets() > resets,
            });
            observe(&mut self.data);
        }
        self.data.xfrc_applied_mut()[self.object_body] = [0.0; 6];
        let end_pose = self.object_pose();
        let hold = self.hold_test();
        let end_posture = self.posture();
        Replay {
            steps,
            start_pose: *pose,
            end_posture,
            end_pose,
            hold,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_the_real_shadow_hand_only_the_distal_joints_lack_an_actuator() {
        let scene = GraspScene::new(HandKind::Shadow, &OBJECTS[0]).expect("scene");
        let missing: Vec<&str> = scene
            .actuators
            .iter()
            .zip(HandKind::Shadow.spec().joint_names())
            .filter(|(a, _)| a.is_none())
            .map(|(_, n)| n)
            .collect();
        assert_eq!(missing, ["FFJ1", "MFJ1", "RFJ1", "LFJ1"]);
        assert_eq!(
            scene.held.len(),
            3,
            "wrist ×2 and the little finger's metacarpal"
        );
        assert_eq!(
            scene.finger_bodies.iter().filter(|(_, f)| *f == 4).count(),
            5,
            "thumb bodies"
        );
    }

    #[test]
    fn the_eight_grasp_types_have_distinct_preshapes() {
        for hand in [HandKind::ICub, HandKind::Shadow] {
            let spec = hand.spec();
            let deg = |g: u8| -> Vec<f64> {
                closed_preshape(hand, g)
                    .iter()
                    .zip(spec.joints)
                    .map(|(f, j)| f * j.span_deg())
                    .collect()
            };
            let mut least = f64::INFINITY;
            for a in 1..=8u8 {
                assert_eq!(deg(a).len(), spec.dof());
                for b in (a + 1)..=8 {
                    let d = (deg(a)
                        .iter()
                        .zip(deg(b))
                        .map(|(x, y)| (x - y).powi(2))
                        .sum::<f64>()
                        / spec.dof() as f64)
                        .sqrt();
                    assert!(
                        d > PRESHAPE_MIN_DISTANCE_DEG,
                        "{}: types {a} and {b} are {d:.1}° RMS apart",
                        spec.name
                    );
                    least = least.min(d);
                }
            }
            eprintln!("{}: closest pre-shapes {least:.1}° RMS apart", spec.name);
        }
    }
}
