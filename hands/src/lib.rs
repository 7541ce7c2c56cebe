//! Hands as data, and the physics they live in.
//!
//! - [`spec`]: what a hand is (dataset joints in order, ranges in degrees, fingers), with the
//!   [`icub`] and [`shadow`] hands;
//! - [`catalogue`]: the 20 objects and 8 grasp types that label every grasp (thesis Appendix A);
//! - [`mjcf`]: MJCF scenes of both hands (the iCub from primitives; the Shadow hand is
//!   OpenAI's model, spliced in by [`openai_shadow`]);
//! - [`sim`]: a MuJoCo simulation behind a small API of our own;
//! - [`render`]: off-screen frames through OSMesa, written as PNG;
//! - [`grasp`]: grasps generated, held and replayed in MuJoCo, and [`judge`]: whether a
//!   replayed regrasp succeeded.
//!
//! This crate knows nothing of datasets, training or the interface: it must not depend on the
//! app. Angles are in degrees at every public boundary; MuJoCo's radians stay inside this
//! crate.

pub mod catalogue;
pub mod grasp;
pub mod icub;
pub mod judge;
pub mod mjcf;
pub mod openai_shadow;
pub mod render;
pub mod shadow;
pub mod sim;
pub mod spec;

pub use catalogue::{grasp_type, object, Approach, GraspType, Object, Shape, GRASP_TYPES, OBJECTS};
pub use spec::{Finger, HandKind, HandSpec, Joint, UnknownHand};
