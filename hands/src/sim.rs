//! A MuJoCo simulation of one MJCF model, owned as one value.
//!
//! This is the seam between the workbench and mujoco-rs: the rest of the code sees
//! [`Simulation`] and [`SimError`], never mujoco-rs types. The model is shared through an `Arc` so
//! the data can own its model (mujoco-rs' `MjData` borrows or owns a model pointer).

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};

/// What can go wrong loading or running a model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// MuJoCo refused the MJCF text (its compiler message is kept).
    #[error("MuJoCo could not load the model: {0}")]
    Load(String),
}

/// A loaded model with its simulation state.
pub struct Simulation {
    data: MjData<Arc<MjModel>>,
    model: Arc<MjModel>,
}

impl Simulation {
    /// Compile an MJCF document held in memory.
    pub fn from_mjcf_str(xml: &str) -> Result<Self, SimError> {
        let model =
            Arc::new(MjModel::from_xml_string(xml).map_err(|e| SimError::Load(format!("{e:?}")))?);
        let data = MjData::new(Arc::clone(&model));
        Ok(Self { data, model })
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
