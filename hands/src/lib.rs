//! Hands as data, and the physics they live in.
//!
//! Floors, from the ground up (no module imports one above it):
//! - [`spec`] and [`catalogue`]: what a hand is (its dataset columns, their couplings to the
//!   model's joints, its model files, contact bodies and pre-shapes) and the 20 objects and
//!   8 grasp types that label every grasp (thesis Appendix A); [`error`]: the simulation's
//!   errors;
//! - [`handfile`]: hand files (TOML) read into specs, the one place that knows their format,
//!   and [`registry`]: every hand file on the search path, read once per process;
//! - [`mjcf`]: the MJCF scene of a hand, and a hand file checked against its compiled model;
//! - [`sim`]: a MuJoCo simulation behind a small API of our own; [`render`]: off-screen
//!   frames through OSMesa, written as PNG;
//! - [`grasp`]: grasps generated, held and replayed in MuJoCo, and [`judge`]: whether a
//!   replayed regrasp succeeded.
//!
//! No code names a hand: everything hand-specific comes from its file. This crate knows
//! nothing of datasets, training or the interface: it must not depend on the app. Angles are
//! in degrees at every public boundary; MuJoCo's radians stay inside this crate.

pub mod catalogue;
pub mod error;
pub mod grasp;
pub mod handfile;
pub mod home;
pub mod judge;
pub mod mjcf;
pub mod registry;
pub mod render;
pub mod sim;
pub mod spec;

pub use catalogue::{grasp_type, object, Approach, GraspType, Object, Shape, GRASP_TYPES, OBJECTS};
pub use handfile::HandFileError;
pub use registry::UnknownHand;
pub use spec::{Finger, Hand, HandSpec, Joint};
