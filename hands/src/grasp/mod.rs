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
//!
//! - `preshape`: placement, object geometry, pre-shapes and the squeeze;
//! - `scene`: [`GraspScene`] and the hold test;
//! - `generate`: [`generate`], the dataset generator;
//! - `replay`: [`GraspScene::replay`] and what it observed ([`Replay`]).

mod generate;
mod memo;
mod physics;
mod preshape;
mod replay;
mod scene;
#[cfg(test)]
mod tests;

pub use generate::{generate, hold_posture, Generated, Tally, ATTEMPTS_PER_SHARE};
pub use physics::{Cone, Gravity, Physics, Solver, TIMESTEP_S};
pub use preshape::{
    object_scale, squeeze_targets, squeeze_targets_by, suitable_grasps, MAX_DRIFT_M,
    PRESHAPE_MIN_DISTANCE_DEG, SQUEEZE_DEG,
};
pub use replay::{HeldState, PathEnd, Replay, ReplayExtent, ReplayStep, DROP_M, SETTLE_STEPS};
pub use scene::{GraspScene, Hold};
