//! A MuJoCo simulation of one MJCF model, owned as one value.
//!
//! This is the seam between the workbench and mujoco-rs: the rest of the code sees
//! [`Simulation`] and [`SimError`], never mujoco-rs types. The model is shared through an `Arc` so
//! the data can own its model (mujoco-rs' `MjData` borrows or owns a model pointer).

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};
use mujoco_rs::wrappers::mj_model::MjtObjBase;

use crate::mjcf::{self, Quality};
use crate::spec::Hand;

pub use crate::error::SimError;

/// A loaded model with its simulation state.
pub struct Simulation {
    data: MjData<Arc<MjModel>>,
    model: Arc<MjModel>,
}

impl Simulation {
    /// Compile an MJCF document held in memory.
    pub fn from_mjcf_str(xml: &str) -> Result<Self, SimError> {
        let model = Arc::new(
            MjModel::from_xml_string(xml).map_err(|e| SimError::Load(format!("MuJoCo: {e}")))?,
        );
        let data = MjData::new(Arc::clone(&model));
        Ok(Self { data, model })
    }

    /// Compile an MJCF file (its includes and meshes are read relative to it).
    pub fn from_mjcf_file(path: &std::path::Path) -> Result<Self, SimError> {
        let model = Arc::new(
            MjModel::from_xml(path)
                .map_err(|e| SimError::Load(format!("{}: MuJoCo: {e}", path.display())))?,
        );
        let data = MjData::new(Arc::clone(&model));
        Ok(Self { data, model })
    }

    /// A hinge or slide joint's range (radians or metres) by name, if the model has it.
    pub fn joint_range(&self, name: &str) -> Option<(f64, f64)> {
        let id = self.model.name_to_id(MjtObjBase::mjOBJ_JOINT, name)?;
        let r = self.model.jnt_range()[id];
        Some((r[0], r[1]))
    }

    /// A joint's position (radians or metres) by name, if the model has it.
    pub fn joint_position(&self, name: &str) -> Option<f64> {
        let id = self.model.name_to_id(MjtObjBase::mjOBJ_JOINT, name)?;
        Some(self.data.qpos()[self.model.jnt_qposadr()[id] as usize])
    }

    /// A body's position in the world frame (metres) by name, as last computed.
    pub fn body_position(&self, name: &str) -> Option<[f64; 3]> {
        let id = self.model.name_to_id(MjtObjBase::mjOBJ_BODY, name)?;
        let p = self.data.xpos()[id];
        Some([p[0], p[1], p[2]])
    }

    /// Set joints by name (radians or metres) and recompute the kinematics.
    pub fn set_joints(&mut self, joints: &[(&str, f64)]) -> Result<(), SimError> {
        for &(name, value) in joints {
            let id = self
                .model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, name)
                .ok_or_else(|| SimError::Posture(format!("the model has no joint '{name}'")))?;
            let adr = self.model.jnt_qposadr()[id] as usize;
            self.data.qpos_mut()[adr] = value;
        }
        self.data.forward();
        Ok(())
    }

    /// The scene of a hand ([`mjcf::scene`]).
    pub fn hand(hand: Hand, quality: Quality) -> Result<Self, SimError> {
        Self::from_mjcf_str(&mjcf::scene(hand, quality)?)
    }

    /// Set the hand's joints to a dataset posture (degrees, the hand's column order) and
    /// recompute the kinematics: the columns go onto the model's joints through the hand
    /// file's couplings ([`crate::spec::HandSpec::to_model`]).
    pub fn set_posture(&mut self, hand: Hand, degrees: &[f64]) -> Result<(), SimError> {
        let joints = hand
            .spec()
            .to_model(degrees)
            .map_err(SimError::Posture)?
            .joints;
        self.set_joints(&joints)
    }

    /// The model, for rendering.
    pub(crate) fn model(&self) -> &MjModel {
        &self.model
    }

    /// The state, for rendering.
    pub(crate) fn data_mut(&mut self) -> &mut MjData<Arc<MjModel>> {
        &mut self.data
    }

    /// Advance the simulation by `steps` physics steps.
    pub fn step(&mut self, steps: usize) {
        for _ in 0..steps {
            self.data.step();
        }
    }

    /// Simulated time in seconds.
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// The physics time step in seconds.
    pub fn timestep(&self) -> f64 {
        self.model.opt().timestep
    }

    /// Generalised positions (MuJoCo `qpos`).
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    /// Set one generalised position (radians or metres, as MuJoCo's `qpos[index]`).
    ///
    /// # Panics
    /// If `index` is not below the model's `nq`.
    pub fn set_qpos(&mut self, index: usize, value: f64) {
        self.data.qpos_mut()[index] = value;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FALLING_BALL: &str = r#"
<mujoco>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="ball" pos="0 0 1">
      <freejoint/>
      <geom type="sphere" size="0.05" mass="0.1"/>
    </body>
  </worldbody>
</mujoco>"#;

    #[test]
    fn a_free_ball_falls_as_physics_says() {
        let mut sim = Simulation::from_mjcf_str(FALLING_BALL).expect("model loads");
        assert_eq!(sim.qpos().len(), 7, "free joint: position + quaternion");
        assert_eq!(sim.qpos()[2], 1.0);
        // 0.2 s of free fall: z = 1 - g t² / 2 = 0.8038 (semi-implicit Euler is within a few mm).
        sim.step(100);
        assert!((sim.time() - 0.2).abs() < 1e-9);
        let z = sim.qpos()[2];
        assert!((z - 0.8038).abs() < 5e-3, "z = {z}");
        // Long enough to land: the ball rests on the floor at its radius.
        sim.step(1500);
        assert!((sim.qpos()[2] - 0.05).abs() < 5e-3, "z = {}", sim.qpos()[2]);
    }

    #[test]
    fn both_hand_scenes_compile_with_their_joints() {
        let shadow = Simulation::hand(Hand::named("shadow").expect("bundled"), Quality::Fast)
            .expect("shadow scene loads");
        assert_eq!(shadow.model.njnt(), 24, "the real hand: 24 joints");
        assert_eq!(shadow.model.nu(), 20, "and 20 actuators");
        let icub = Simulation::hand(Hand::named("icub").expect("bundled"), Quality::Fast)
            .expect("iCub scene loads");
        assert_eq!(icub.model.njnt(), 20, "the real iCub hand's 20 joints");
        assert_eq!(
            icub.model.nu(),
            10,
            "the 9 axes' leading joints and middle_0"
        );
    }

    #[test]
    fn postures_set_joints_through_the_couplings() {
        let mut sim =
            Simulation::hand(Hand::named("icub").expect("bundled"), Quality::Fast).expect("loads");
        sim.set_posture(
            Hand::named("icub").expect("bundled"),
            &[30.0, 10.0, 20.0, 100.0, 40.0, 150.0, 50.0, 60.0, 270.0],
        )
        .expect("fits");
        let q = |name: &str| {
            let id = sim
                .model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, name)
                .expect("joint");
            sim.qpos()[sim.model.jnt_qposadr()[id] as usize].to_degrees()
        };
        assert!(
            (q("r_hand_thumb_2_joint") - 50.0).abs() < 1e-9
                && (q("r_hand_thumb_3_joint") - 50.0).abs() < 1e-9
        );
        assert!((q("r_hand_little_3_joint") - 90.0).abs() < 1e-9);
        assert!(
            (q("r_hand_index_0_joint") + 10.0).abs() < 1e-9,
            "index_0 = -(20 - 30/3)"
        );
        assert!(sim
            .set_posture(Hand::named("icub").expect("bundled"), &[0.0; 3])
            .unwrap_err()
            .to_string()
            .contains("3 angles given, the iCub hand has 9"));
    }

    #[test]
    fn bad_mjcf_is_an_error_with_mujocos_message() {
        let err = Simulation::from_mjcf_str("<mujoco><worldbody><body><geom type='nope'/>")
            .err()
            .expect("must fail");
        assert!(
            err.to_string()
                .starts_with("MuJoCo could not load the model"),
            "{err}"
        );
    }
}
