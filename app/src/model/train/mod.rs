//! Training a CVAE: seeded, deterministic, observable and cancellable.
//!
//! The trainer reports each epoch's loss terms to a callback ([`TrainEvent`]); the CLI runs it
//! on a worker thread and forwards the events through a channel to its progress line, as the
//! TUI will. A [`StopHandle`] stops it cooperatively after the current step. The same seed on
//! the same machine gives bit-identical weights: initialisation, noise and batch order come
//! from one `ChaCha8Rng` seeded with it.
//!
//! Charter: the loop that turns data and a metric tensor into a trained [`Cvae`]. It uses the
//! network, the loss vocabulary and Adam below it; it knows nothing of files, plugins or
//! evaluation. Invariant: both engines give the same weights bit for bit
//! (`trainer::tests::engines_give_identical_weights`).
//!
//! - [`params`]: the settings ([`TrainConfig`]) and their checks;
//! - [`events`]: what a training reports ([`TrainEvent`]) and how it is stopped;
//! - [`trainer`]: the loop ([`train_cvae`]);
//! - `fused`: the hand-written step the loop calls.

pub mod events;
mod fused;
pub mod params;
pub mod trainer;

#[cfg(doc)]
use super::cvae::Cvae;

pub use super::loss::{JointScale, PairCodes, Reconstruction};
pub use events::{EpochReport, StopHandle, TrainError, TrainEvent, TrainOutcome};
pub use params::{MetricScale, Plateau, TrainConfig, DEFAULT_MIN_GAIN, MAX_EPOCHS};
pub use trainer::{train_cvae, train_cvae_on, Engine, TrainData, Validation, TRAIN_THREADS};
