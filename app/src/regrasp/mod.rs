//! Regrasps as the CLI, the TUI and sweeps run them: a sequence of joint targets replayed in
//! MuJoCo from a recorded grasp (posture and object pose), judged against the recorded goal
//! grasp, optionally rendered to PNG frames.
//!
//! Charter: joint targets in, verdicts and frames out. It knows datasets and the simulated
//! hands (`synergy-hands`), never models or paths: the evaluation finds the targets and calls
//! down into this module, not the other way.
//!
//! - [`replay`]: one task replayed and judged ([`Task`], [`verdict`]);
//! - [`batch`]: many tasks replayed in parallel, one scene per object ([`simulate_all`]);
//! - [`baseline`]: joint-space paths that use no model (the line and the controls);
//! - [`render`]: a replay rendered to frames and a contact sheet.

pub mod baseline;
pub mod batch;
pub mod render;
pub mod replay;

pub use baseline::{baseline_targets, ramp, wrong_grasp, Baseline};
pub use batch::{
    simulate_all, simulate_all_reusing, simulate_targets, SimulatedPair, SimulationTask,
};
pub use render::{
    check_render_folder, render_replay, stream_replay, write_frames_streamed, FrameSink, Rendered,
};
pub use replay::{
    held_state, identity_distance, replay, targets_within_limits, verdict, GoalCriterion,
    GoalReference, GoalTest, Task, DEFAULT_POSE_WEIGHT, HELD_OFFSET_BOUND_DEG, TOLERANCE_CURVE_DEG,
};
