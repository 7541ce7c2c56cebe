//! Grasp datasets: load, validate, write and prepare.
//!
//! A [`Dataset`] is N grasp postures of one hand: joint angles in **degrees**, in the hand's
//! column order (`synergy_hands::HandSpec::joints`), each labelled with an object id (1..=20)
//! and a grasp-type id (1..=8), optionally with the object's pose in the palm frame. Once built,
//! a dataset is valid: every angle is finite and within range (up to the tolerance it was read
//! with), every label exists, and every object present has at least two grasps.
//!
//! Files: CSV ([`csv`]) and the original tool's NumPy pair ([`numpy`]); [`load`] and [`save`]
//! pick the format from the path ([`Format`]). Preparation for training and evaluation (scaling,
//! centres, distances, test pairs) lives in [`prepare`].
//!
//! Charter: files in, valid datasets out; it knows the hands (`synergy-hands`) and nothing of
//! models. Invariant: a [`Dataset`] that exists is valid.

pub mod csv;
mod grasps;
mod npy;
pub mod numpy;
pub mod pairs;
pub mod prepare;
pub mod problem;
pub mod split;
pub mod summary;
mod validate;

pub use grasps::*;
pub use problem::{DatasetError, Place, Problem};
pub use split::{Holdout, Split};
pub use summary::Summary;
