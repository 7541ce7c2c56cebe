//! Train → save → (evaluate): the one pipeline behind `synergy train`, the TUI's training job
//! and every sweep cell, so a model folder holds the same files whoever made it: the model
//! (`manifest.json`, `weights.safetensors`), its loss history (`loss.csv`, `loss.png`) and,
//! when asked, its evaluation (`eval/`).
//!
//! Charter: it joins `model` (fit, save), `eval` (evaluate, write) and `folder` (lock, atomic
//! replace); callers choose their outputs in the [`FitRequest`], never by writing files of
//! their own into a model folder.

use std::path::Path;

use crate::dataset::Dataset;
use crate::eval::{evaluate, write_files, EvalSettings, Evaluation};
use crate::model::checkpoint::TrainedModel;
use crate::model::fit::{fit, FitError, ModelKind};
use crate::model::history::LossHistory;
use crate::model::train::{StopHandle, TrainConfig, TrainEvent};
use crate::model::Metric;

/// Who holds the model folder's lock while it is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FolderLock {
    /// The pipeline takes it, for the whole job.
    Take,
    /// The caller already holds it (or a lock on a folder around it, as a sweep does).
    HeldByCaller,
}

/// One model to train and save.
pub struct FitRequest<'a> {
    /// The data.
    pub dataset: &'a Dataset,
    /// Its file, recorded in the manifest.
    pub file: &'a Path,
    /// PCA or CVAE.
    pub kind: ModelKind,
    /// The training settings.
    pub config: &'a TrainConfig,
    /// The metric for D_z and C_z.
    pub metric: &'a dyn Metric,
    /// Refuse a G that is not SPD instead of projecting it.
    pub strict: bool,
    /// The model folder, replaced as a whole.
    pub out: &'a Path,
    /// Who holds its lock.
    pub lock: FolderLock,
    /// Evaluate the saved model with these settings into `out/eval/`, or not at all.
    pub evaluate: Option<&'a EvalSettings>,
}

/// What a finished job made.
pub struct Saved {
    /// The model as saved.
    pub model: TrainedModel,
    /// Its loss per epoch (empty for PCA).
    pub history: LossHistory,
    /// What the user should know that did not stop the job (a plot that could not be drawn).
    pub warnings: Vec<String>,
    /// The evaluation, when one was asked for.
    pub evaluation: Option<Evaluation>,
}

/// Why the job made no model folder.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum JobError {
    /// Training (or the metric) failed.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// The folder could not be locked, saved or evaluated into.
    #[error("{0}")]
    Save(String),
    /// The saved model could not be evaluated.
    #[error("{0}")]
    Evaluate(String),
}

/// Fit the model `req` asks for, save it with its loss history, and evaluate it if asked.
/// `on_event` hears every training event, `on_phase` each later step ("saving",
/// "evaluating …"); `stop` cancels training.
pub fn train_and_save(
    req: &FitRequest<'_>,
    on_event: &mut (dyn FnMut(&TrainEvent) + Send),
    on_phase: &dyn Fn(&str),
    stop: &StopHandle,
) -> Result<Saved, JobError> {
    let _lock = match req.lock {
        FolderLock::Take => {
            Some(crate::folder::FolderLock::acquire(req.out).map_err(JobError::Save)?)
        }
        FolderLock::HeldByCaller => None,
    };
    let mut history = LossHistory::default();
    let mut model = {
        let mut send = |e: &TrainEvent| {
            history.record(e);
            on_event(e);
        };
        fit(
            req.dataset,
            req.file,
            req.kind,
            req.config,
            req.metric,
            req.strict,
            &mut send,
            stop,
        )?
    };
    on_phase("saving");
    // The model folder is replaced as a whole: a kill leaves the old model or the new one.
    let mut warnings = Vec::new();
    crate::folder::replace_folder(req.out, |stage| {
        model.save(stage)?;
        crate::folder::fault_point("train-saved");
        warnings.extend(history.write(stage)?);
        Ok(())
    })
    .map_err(JobError::Save)?;
    let evaluation = match req.evaluate {
        Some(settings) => {
            on_phase(&format!("evaluating {} same-object pairs", settings.pairs));
            let ev = evaluate(&model, req.dataset, settings).map_err(JobError::Evaluate)?;
            write_files(&req.out.join("eval"), &ev, req.dataset).map_err(JobError::Save)?;
            Some(ev)
        }
        None => None,
    };
    Ok(Saved {
        model,
        history,
        warnings,
        evaluation,
    })
}
