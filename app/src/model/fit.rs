//! The training job as the CLI and the TUI run it: prepare the data, get G from the metric,
//! fit PCA or train the CVAE, measure the reconstruction error, and build the manifest.

use std::path::Path;

use nalgebra::DMatrix;

use super::checkpoint::{DatasetRecord, Manifest, MetricRecord, TrainedModel, FORMAT};
use super::diagnostics::{self, Clustering, Collapse};
use super::metric::{check_or_project, Metric, MetricInput};
use super::network::Sizes;
use super::train::{
    train_cvae, StopHandle, TrainConfig, TrainData, TrainError, TrainEvent, Validation,
};
use super::{Model, Pca};
use crate::dataset::prepare::Prepared;
use crate::dataset::Dataset;

/// Which kind of model to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// Principal components (uses only `dz` of the settings).
    Pca,
    /// A conditional VAE.
    Cvae,
}

/// Why fitting failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The metric could not give a usable G.
    #[error("metric '{name}': {message}")]
    Metric {
        /// Metric name.
        name: String,
        /// What went wrong.
        message: String,
    },
    /// PCA refused the settings.
    #[error("PCA: {0}")]
    Pca(String),
    /// Training failed or was cancelled.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// The model could not be evaluated.
    #[error("{0}")]
    Model(String),
}

/// Reconstruction error of a model on a dataset, degrees².
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReconstructionError {
    /// Mean over grasps and joints of (x̂ − x)².
    pub mse_deg2: f64,
    /// Per joint, mean over grasps.
    pub per_joint_deg2: Vec<f64>,
}

/// The reconstruction error decode(μ(x, c), c) vs x, in degrees², over a whole dataset.
pub fn reconstruction_error(
    model: &TrainedModel,
    dataset: &Dataset,
) -> Result<ReconstructionError, String> {
    Ok(reconstruction_error_of(
        &model.reconstruct_dataset(dataset)?,
        dataset,
    ))
}

/// The reconstruction error of reconstructions `x_hat` (degrees, one row per grasp of
/// `dataset`), in degrees².
pub fn reconstruction_error_of(x_hat: &DMatrix<f64>, dataset: &Dataset) -> ReconstructionError {
    let (n, d) = (dataset.len(), dataset.dof());
    let mut per_joint = vec![0.0; d];
    for i in 0..n {
        for (j, a) in dataset.grasp(i).iter().enumerate() {
            per_joint[j] += (x_hat[(i, j)] - a).powi(2) / n as f64;
        }
    }
    ReconstructionError {
        mse_deg2: per_joint.iter().sum::<f64>() / d as f64,
        per_joint_deg2: per_joint,
    }
}

/// What one encoding and one decoding of a dataset tell of a model.
#[derive(Debug, Clone)]
pub struct Diagnosis {
    /// The dataset's codes.
    pub encoding: crate::model::Encoding,
    /// decode(μ, c) against the grasps.
    pub reconstruction: ReconstructionError,
    /// Collapse diagnostics (`None` for PCA).
    pub collapse: Option<Collapse>,
    /// How μ clusters by object and grasp type.
    pub clustering: Clustering,
}

/// Encode `dataset` once, decode its μ once, and derive the reconstruction error, the
/// collapse diagnostics and the clustering from them.
pub fn diagnose(model: &TrainedModel, dataset: &Dataset) -> Result<Diagnosis, String> {
    let encoding = model.encode_dataset(dataset)?;
    let objects: Vec<u8> = dataset.labels().iter().map(|l| l.object).collect();
    let x_hat = model.decode_degrees(&encoding.mu, &objects)?;
    let reconstruction = reconstruction_error_of(&x_hat, dataset);
    let collapse =
        (model.manifest.kind == "cvae").then(|| diagnostics::diagnose(dataset, &encoding, &x_hat));
    let clustering = Clustering::of(&encoding.mu, dataset.labels());
    Ok(Diagnosis {
        encoding,
        reconstruction,
        collapse,
        clustering,
    })
}

/// The most grasps one step of the pairwise term D_z covers. Its n × n buffers (distances,
/// squared geodesics, errors and their gradients, f32) cost 20 bytes per pair in the fused
/// step, ~84 MB at n = 2048 (20 000 iCub rows: 157 MB peak against 130 MB without D_z; dfdx's
/// tensors took ~94 bytes per pair, 625 MB against 231 MB). A larger dataset trains on
/// mini-batches of this size (kept when the step got cheaper: it is part of what a model was
/// trained with).
pub const PAIR_BATCH_MAX: usize = 2048;

/// `config` with its batch bounded for the pairwise term: a full batch over more than
/// [`PAIR_BATCH_MAX`] grasps becomes mini-batches of that size, said in a warning (and recorded
/// in the manifest, which keeps the configuration trained with).
fn bounded_batch(
    config: &TrainConfig,
    n: usize,
    on_event: &mut (dyn FnMut(&TrainEvent) + Send),
) -> TrainConfig {
    let mut config = config.clone();
    let batch = config.batch.unwrap_or(n);
    if config.weights.dz != 0.0 && batch > PAIR_BATCH_MAX && n > PAIR_BATCH_MAX {
        config.batch = Some(PAIR_BATCH_MAX);
        on_event(&TrainEvent::Warning(format!(
            "D_z compares every pair of a step's grasps: {n} grasps train in mini-batches of \
             {PAIR_BATCH_MAX} (about 85 MB for the pair terms) instead of {} per step",
            batch.min(n)
        )));
    }
    config
}

/// Fit a model of `kind` to `full` (read from `file`, recorded in the manifest), or to its
/// training side when `config.holdout` keeps some grasps out (their reconstruction error is
/// recorded too). A G that is not positive definite is refused when `strict`, else projected
/// (see [`check_or_project`]); `on_event` hears about the projection and a bounded batch
/// ([`PAIR_BATCH_MAX`]).
#[allow(clippy::too_many_arguments)]
pub fn fit(
    full: &Dataset,
    file: &Path,
    kind: ModelKind,
    config: &TrainConfig,
    metric: &dyn Metric,
    strict: bool,
    on_event: &mut (dyn FnMut(&TrainEvent) + Send),
    stop: &StopHandle,
) -> Result<TrainedModel, FitError> {
    // The manifest's dataset hash formats every number of the dataset (a few ms): on a second
    // thread, from a copy, while G is computed and the model trains.
    let hashing = {
        let copy = full.clone();
        std::thread::spawn(move || copy.content_hash())
    };
    let hash = move || hashing.join().unwrap_or_else(|_| full.content_hash());
    let split = config.holdout.map(|h| h.split(full.labels()));
    let training_side = split.as_ref().map(|s| full.subset(&s.train));
    let fit_side: &Dataset = training_side.as_ref().unwrap_or(full);
    // A CVAE's validation grasps come out of the trained side, stratified like the held-out
    // split and seeded apart from it; the held-out grasps stay unseen by training and stopping.
    let validation_split = config
        .validation
        .filter(|_| kind == ModelKind::Cvae)
        .map(|fraction| {
            crate::dataset::Holdout {
                fraction,
                seed: validation_seed(config.holdout.map_or(0, |h| h.seed)),
            }
            .split(fit_side.labels())
        })
        .filter(|s| !s.held_out.is_empty());
    if let (Some(v), None, ModelKind::Cvae) = (config.validation, &validation_split, kind) {
        on_event(&TrainEvent::Warning(format!(
            "a validation share of {v} leaves no validation grasps (it rounds to none of each \
             object's grasps, and every object keeps at least {} in training): the early stop \
             watches the training loss",
            crate::dataset::split::MIN_TRAIN_PER_OBJECT
        )));
    }
    let gradient_side = validation_split.as_ref().map(|s| fit_side.subset(&s.train));
    let validation_side = validation_split
        .as_ref()
        .map(|s| fit_side.subset(&s.held_out));
    let dataset: &Dataset = gradient_side.as_ref().unwrap_or(fit_side);
    let config = &bounded_batch(config, dataset.len(), on_event);
    let prepared = Prepared::new(dataset);
    let spec = dataset.spec();
    let objects: Vec<u8> = dataset.labels().iter().map(|l| l.object).collect();
    let (model, metric_record, outcome, sizes, conditions) = match kind {
        ModelKind::Pca => {
            let pca = Pca::fit(&prepared.scaled, config.dz).map_err(FitError::Pca)?;
            let sizes = Sizes {
                d: spec.dof(),
                c: 0,
                dz: config.dz,
                hidden: Vec::new(),
            };
            (Model::Pca(pca), None, None, sizes, Vec::new())
        }
        ModelKind::Cvae => {
            let input = MetricInput {
                dataset,
                prepared: &prepared,
            };
            let metric_error = |message: String| FitError::Metric {
                name: metric.name(),
                message,
            };
            // A plugin's G comes from a worker process and may take a while: say so, and let
            // a stop (the TUI's `c`) end the wait at once instead of at the time limit.
            if metric.source().is_some() {
                on_event(&TrainEvent::Note(format!(
                    "computing G with the metric plugin '{}' (in a worker process)",
                    metric.name()
                )));
            }
            let g = metric
                .tensor_cancellable(&input, config.dz, stop.flag())
                .map_err(metric_error)?;
            let (g, projection) = check_or_project(g, config.dz, strict).map_err(metric_error)?;
            let (g, scale_divisor) = config.metric_scale.apply(&g);
            if let Some(w) = &projection {
                on_event(&TrainEvent::Warning(format!(
                    "metric '{}': {w}",
                    metric.name()
                )));
            }
            let validation_rows = validation_side
                .as_ref()
                .map(|v| (prepared.scaler.scale_dataset(v), v));
            let data = TrainData {
                rows: &prepared.scaled,
                objects: objects.clone(),
                centre: &prepared.centre,
                span_deg: prepared.scaler.span_deg(),
                validation: validation_rows.as_ref().map(|(rows, v)| Validation {
                    rows,
                    objects: v.labels().iter().map(|l| l.object).collect(),
                }),
            };
            let (cvae, outcome) = train_cvae(&data, &g, config, on_event, stop)?;
            let record = MetricRecord {
                name: metric.name(),
                version: metric.version(),
                params: metric.params(),
                g: rows_of(&g),
                codes: match config.pair_codes {
                    crate::model::train::PairCodes::Mu => "mu",
                    crate::model::train::PairCodes::Sample => "sample",
                }
                .into(),
                source: metric.source(),
                source_sha256: metric.source_sha256(),
                projection,
                scale: config.metric_scale,
                scale_divisor,
            };
            let sizes = cvae.sizes().clone();
            let conditions = cvae.conditions().to_vec();
            (
                Model::Cvae(Box::new(cvae)),
                Some(record),
                Some(outcome),
                sizes,
                conditions,
            )
        }
    };
    let is_cvae = kind == ModelKind::Cvae;
    let manifest = Manifest {
        format: FORMAT,
        kind: model.kind().into(),
        hand: dataset.hand().id().into(),
        joints: spec.joint_names().map(String::from).collect(),
        scale_min_deg: prepared.scaler.min_deg().to_vec(),
        scale_span_deg: prepared.scaler.span_deg().to_vec(),
        sizes,
        conditions,
        activations: is_cvae.then(|| ("tanh".to_string(), "sigmoid".to_string())),
        loss_weights: is_cvae.then_some(config.weights),
        metric: metric_record,
        training: is_cvae.then(|| config.clone()),
        outcome,
        dataset: DatasetRecord {
            // Absolute, so that a later run from another folder finds the same file.
            file: std::fs::canonicalize(file)
                .unwrap_or_else(|_| file.to_path_buf())
                .display()
                .to_string(),
            sha256: hash(),
            n: full.len(),
        },
        reconstruction_mse_deg2: f64::NAN,
        collapse: None,
        clustering: None,
        holdout: config.holdout,
        held_out_reconstruction_mse_deg2: None,
        weights_sha256: String::new(),
        code_version: env!("CARGO_PKG_VERSION").into(),
    };
    let mut trained = TrainedModel { manifest, model };
    // Measured on the whole trained side of the held-out split (validation grasps too), as
    // `eval` measures it.
    let d = diagnose(&trained, fit_side).map_err(FitError::Model)?;
    trained.manifest.reconstruction_mse_deg2 = d.reconstruction.mse_deg2;
    trained.manifest.collapse = d.collapse;
    trained.manifest.clustering = Some(d.clustering);
    if let Some(s) = split.filter(|s| !s.held_out.is_empty()) {
        let held = full.subset(&s.held_out);
        trained.manifest.held_out_reconstruction_mse_deg2 = Some(
            reconstruction_error(&trained, &held)
                .map_err(FitError::Model)?
                .mse_deg2,
        );
    }
    Ok(trained)
}

/// The seed of the validation split drawn from the trained side of split seed `split_seed`:
/// another stream than the held-out split's, so the two choices are independent.
pub fn validation_seed(split_seed: u64) -> u64 {
    split_seed ^ 0x7661_6c69_6461_7465 // "validate"
}

fn rows_of(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}
