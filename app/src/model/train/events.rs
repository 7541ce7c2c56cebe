//! What a training tells its caller while it runs and when it ends, and how it is stopped.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use super::super::loss::LossTerms;

/// What the trainer reports.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainEvent {
    /// An epoch finished.
    Epoch(EpochReport),
    /// Something the user should know that does not stop training.
    Warning(String),
    /// What training is doing before its first epoch ("computing G with …"), for a progress
    /// line that would otherwise stay silent.
    Note(String),
}

/// One finished epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct EpochReport {
    /// 1-based epoch number.
    pub epoch: usize,
    /// Epochs planned.
    pub epochs: usize,
    /// The epoch's loss terms (mean over its batches).
    pub terms: LossTerms,
    /// Time since training started.
    pub elapsed: Duration,
    /// The validation grasps' reconstruction error after this epoch, degrees² (with a
    /// validation share).
    pub validation_mse_deg2: Option<f64>,
}

impl EpochReport {
    /// Estimated time left, from the mean epoch time so far.
    pub fn eta(&self) -> Duration {
        let per = self.elapsed.as_secs_f64() / self.epoch.max(1) as f64;
        Duration::from_secs_f64(per * self.epochs.saturating_sub(self.epoch) as f64)
    }
}

/// Asks a running training to stop after its current step.
#[derive(Debug, Clone, Default)]
pub struct StopHandle(Arc<AtomicBool>);

impl StopHandle {
    /// Request the stop.
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was requested.
    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// The flag itself, for work that takes a cancel flag (a plugin's G in its worker).
    pub fn flag(&self) -> &AtomicBool {
        &self.0
    }
}

/// Why training ended without a model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A setting is invalid.
    #[error("invalid training setting: {0}")]
    Config(String),
    /// A loss term became NaN or infinite.
    #[error("the {term} loss term became {value} at epoch {epoch}: lower the learning rate or the term's weight")]
    NonFinite {
        /// 1-based epoch.
        epoch: usize,
        /// Which term (`MSE`, `KL`, `D_z`, `C_z`).
        term: &'static str,
        /// Its value.
        value: f64,
    },
    /// Stopped through the [`StopHandle`].
    #[error("training was cancelled during epoch {epoch}")]
    Cancelled {
        /// 1-based epoch.
        epoch: usize,
    },
}

/// How a finished training went.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainOutcome {
    /// Epochs actually run.
    pub epochs_run: usize,
    /// Whether early stopping ended it: the total loss reached a plateau, i.e. training
    /// converged (false when it ran out of epochs first, or had no early stopping).
    pub stopped_early: bool,
    /// Loss terms of the first epoch.
    pub first_terms: LossTerms,
    /// Loss terms of the last epoch.
    pub final_terms: LossTerms,
    /// Wall time in seconds.
    pub seconds: f64,
    /// With a validation share: the epoch whose weights were kept (the validation error's
    /// best) and that error, degrees². Absent in older manifests and without validation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_epoch: Option<usize>,
    /// See [`TrainOutcome::best_epoch`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_mse_deg2: Option<f64>,
}
