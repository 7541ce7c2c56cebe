//! A compiled hand + object scene ([`GraspScene`]), its state, its hold test and its frames.

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};
use mujoco_rs::wrappers::mj_model::MjtObjBase;

use crate::catalogue::Object;
use crate::mjcf::{scene_with_object, Quality};
use crate::spec::{AngleUnit, Hand};

use super::preshape::*;

/// A compiled hand + object scene with the ids the tests need.
pub struct GraspScene {
    pub(super) hand: Hand,
    pub(super) object_id: u8,
    pub(super) model: Arc<MjModel>,
    pub(super) data: MjData<Arc<MjModel>>,
    pub(super) object_body: usize,
    pub(super) object_qpos: usize,
    pub(super) object_qvel: usize,
    pub(super) mass: f64,
    pub(super) centre: [f64; 3],
    pub(super) palm: [f64; 3],
    /// Joint qpos address of each physical hand joint, by name order of the hand's joints.
    pub(super) joint_adr: Vec<(&'static str, usize)>,
    /// Every actuator of a driven joint: (actuator, the joint's index in
    /// [`crate::spec::Mapped::joints`], the dataset column). A joint without one follows
    /// another (the Shadow hand's distal joints, coupled by tendon).
    pub(super) actuators: Vec<(usize, usize, usize)>,
    /// Actuators held at 0 (the Shadow hand's wrist and little-finger metacarpal).
    pub(super) held: Vec<usize>,
    pub(super) finger_bodies: Vec<(usize, usize)>,
    /// A hash of the scene's MJCF text: scenes compiled from the same text simulate alike, so
    /// their held postures are shared ([`super::replay`]'s memo). It covers the physics too.
    pub(super) scene_hash: u64,
    /// The physical settings it simulates under.
    pub(super) physics: super::physics::Physics,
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
    pub fn new(hand: Hand, object: &Object) -> Result<Self, String> {
        Self::with_quality(hand, object, Quality::Fast)
    }

    /// [`GraspScene::new`] with the scene's rendering quality chosen, for frames.
    pub fn with_quality(hand: Hand, object: &Object, quality: Quality) -> Result<Self, String> {
        Self::with_physics(hand, object, quality, super::physics::Physics::default())
    }

    /// [`GraspScene::with_quality`] under other physical settings.
    pub fn with_physics(
        hand: Hand,
        object: &Object,
        quality: Quality,
        physics: super::physics::Physics,
    ) -> Result<Self, String> {
        let (geom, _, mass) = object_geom(object, hand);
        let mass = mass * physics.mass;
        let mu = physics.friction;
        // MuJoCo mixes two geoms' friction by taking the larger, so the hand's μ = 1 would
        // hide a slipperier object: under another friction the object's geom takes priority
        // and its own contact parameters are used (not under the default, whose numbers stay).
        let priority = if mu == super::physics::Physics::default().friction {
            ""
        } else {
            r#" priority="1""#
        };
        let [r, g, b] = object.colour();
        // The contact softness the object brings (the hand file's object_contact: for a
        // model left as published, MuJoCo Menagerie's hand softness; solmix makes it win).
        let softness = match hand.spec().sim.object_contact {
            "" => String::new(),
            attrs => format!(" {attrs}"),
        };
        let body = format!(
            r#"    <body name="object" pos="0 0 0.3"><freejoint name="object"/><geom name="object" {geom} mass="{mass}" rgba="{r} {g} {b} 1" contype="2" conaffinity="1" condim="4" friction="{mu} 0.02 0.002"{softness}{priority}/></body>"#
        );
        let mut xml = scene_with_object(hand, quality, &body).map_err(|e| e.to_string())?;
        // Object scenes are written without gravity (a replay pushes the object instead);
        // the physics may turn it on.
        let g = physics.gravity.vector(hand);
        if g != [0.0; 3] {
            let off = r#"gravity="0 0 0""#;
            if !xml.contains(off) {
                return Err("the scene has no gravity option to set".into());
            }
            xml = xml.replacen(off, &format!(r#"gravity="{} {} {}""#, g[0], g[1], g[2]), 1);
        }
        // The solver settings, written into the scene's option only when they differ from the
        // defaults (the scene text of every earlier result stays as it was).
        if !physics.has_default_solver() {
            let cone = r#"cone="elliptic""#;
            if !xml.contains(cone) {
                return Err("the scene has no cone option to set the solver beside".into());
            }
            xml = xml.replacen(cone, &physics.solver_attributes(), 1);
        }
        let scene_hash = {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            xml.hash(&mut h);
            physics.to_string().hash(&mut h);
            h.finish()
        };
        let model = Arc::new(MjModel::from_xml_string(&xml).map_err(|e| format!("MuJoCo: {e}"))?);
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
        // Every driven and held joint, in the order of the hand's mapping (HandSpec::to_model).
        let spec = hand.spec();
        let names: Vec<&'static str> = spec
            .joints
            .iter()
            .flat_map(|j| j.drives.iter().map(|d| d.joint))
            .chain(spec.sim.held.iter().map(|h| h.joint))
            .collect();
        let mut joint_adr = Vec::new();
        for n in names {
            joint_adr.push((
                n,
                model.jnt_qposadr()[id(MjtObjBase::mjOBJ_JOINT, n)?] as usize,
            ));
        }
        let mut actuators = Vec::new();
        let mut k = 0;
        for (c, j) in spec.joints.iter().enumerate() {
            for d in &j.drives {
                if let Some(a) = d.actuator {
                    actuators.push((id(MjtObjBase::mjOBJ_ACTUATOR, a)?, k, c));
                }
                k += 1;
            }
        }
        let mut held = Vec::new();
        for h in &spec.sim.held {
            if let Some(a) = h.actuator {
                held.push(id(MjtObjBase::mjOBJ_ACTUATOR, a)?);
            }
        }
        // Each finger's bodies (for counting finger contacts): body id → finger index.
        let mut finger_bodies = Vec::new();
        for b in 0..model.ffi().nbody as usize {
            let Some(name) = body_name(&model, b) else {
                continue;
            };
            let lower = name.to_ascii_lowercase();
            if let Some(f) = spec.contacts.iter().position(|(_, prefixes)| {
                prefixes
                    .iter()
                    .any(|p| lower.starts_with(&p.to_ascii_lowercase()))
            }) {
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
            scene_hash,
            physics,
        })
    }

    /// The physical settings the scene simulates under.
    pub fn physics(&self) -> super::physics::Physics {
        self.physics
    }

    /// The targets that hold `degrees` under this scene's squeeze.
    pub(super) fn squeeze(&self, degrees: &[f64]) -> Vec<f64> {
        squeeze_targets_by(self.hand, degrees, self.physics.squeeze_deg)
    }

    /// The catalogue id of the scene's object.
    pub fn object_id(&self) -> u8 {
        self.object_id
    }

    pub(super) fn object_pos(&self) -> [f64; 3] {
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
    pub(super) fn physical_radians(&self, degrees: &[f64]) -> Vec<f64> {
        self.hand
            .spec()
            .to_model(degrees)
            .expect("a posture has the hand's angles (checked where it is read)")
            .joints
            .into_iter()
            .map(|(_, r)| r)
            .collect()
    }

    /// Actuator targets for dataset joints (degrees): each actuator aims its joint at the
    /// angle the hand's mapping gives it (the coupling's gain and offset), held joints at 0.
    pub(super) fn set_targets(&mut self, degrees: &[f64]) {
        let targets = self.physical_radians(degrees);
        for &(a, k, _) in &self.actuators {
            self.data.ctrl_mut()[a] = targets[k];
        }
        for a in self.held.clone() {
            self.data.ctrl_mut()[a] = 0.0;
        }
    }

    /// The hand's current posture as dataset joints (degrees, clamped to the ranges).
    pub fn posture(&self) -> Vec<f64> {
        // A radian model's angles pass through radians once more (qpos → degrees → radians →
        // degrees), as the workbench has always read them, so that the shipped datasets
        // regenerate bit for bit.
        let radian = self.hand.spec().sim.angle == AngleUnit::Radian;
        let q = |name: &str| -> Option<f64> {
            self.joint_adr
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, a)| {
                    let d = self.data.qpos()[*a].to_degrees();
                    if radian {
                        d.to_radians().to_degrees()
                    } else {
                        d
                    }
                })
        };
        self.hand
            .spec()
            .from_model(q)
            .expect("every read joint is in the scene (checked against the model)")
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

    pub(super) fn step(&mut self, n: usize) {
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
    pub(super) fn attempt(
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
        self.set_targets(&self.squeeze(&posture));
        self.step(50);
        self.hold_test().held().then_some((posture, pose))
    }

    /// Every driven model joint's angle (degrees) after holding a recorded grasp with the
    /// actuators aimed exactly at it (no squeeze) for `steps` physics steps, beside the angle
    /// the hand file's mapping gives it: (joint, settled, mapped). Where the file's couplings
    /// agree with the model, the two agree.
    pub fn settled_joints(
        &mut self,
        posture: &[f64],
        pose: &[f64; 7],
        steps: usize,
    ) -> Vec<(&'static str, f64, f64)> {
        self.set_state(posture, pose);
        self.step(steps);
        let mapped = self.physical_radians(posture);
        self.joint_adr
            .iter()
            .zip(mapped)
            .map(|((name, adr), want)| {
                (
                    *name,
                    self.data.qpos()[*adr].to_degrees(),
                    want.to_degrees(),
                )
            })
            .collect()
    }

    /// Re-simulate a recorded grasp (posture, pose) with the squeeze rule and run the hold test.
    pub fn resimulate(&mut self, posture: &[f64], pose: &[f64; 7]) -> Hold {
        self.set_state(posture, pose);
        self.squeeze_and_hold(posture)
    }

    /// From the current state: drive the hand to `posture`'s squeeze targets, settle 50 steps,
    /// then the hold test. What holding a grasp means, from a recorded state or a replay's.
    pub(super) fn squeeze_and_hold(&mut self, posture: &[f64]) -> Hold {
        self.set_targets(&self.squeeze(posture));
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

pub(super) fn body_name(model: &MjModel, id: usize) -> Option<String> {
    let adr = *model.name_bodyadr().get(id)? as usize;
    let names = model.names();
    let bytes: Vec<u8> = names[adr..]
        .iter()
        .take_while(|c| **c != 0)
        .map(|c| *c as u8)
        .collect();
    String::from_utf8(bytes).ok()
}
