//! Trained models on disk: a folder with `weights.safetensors` and `manifest.json`.
//!
//! The manifest says everything needed to use and to reproduce the model: hand, joint order and
//! scale, sizes, conditions, loss weights, the metric (name, version, parameters and the G
//! used), the training settings and outcome, the dataset's hash, and the SHA-256 of the
//! weights file. Both files are written through a temporary file and a rename. Loading
//! refuses a manifest of another format, weights that are not the manifest's (hash), and
//! tensors whose names or shapes do not fit the sizes, each with a message saying which.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use safetensors::tensor::{Dtype, TensorView};
use serde::{Deserialize, Serialize};
use sha2::Digest as _;
use synergy_hands::Hand;

use super::cvae::Cvae;
use super::loss::LossWeights;
use super::network::Sizes;
use super::pca::Pca;
use super::train::{TrainConfig, TrainOutcome};
use super::{Encoding, Model};
use crate::dataset::prepare::Scaler;
use crate::dataset::Dataset;

/// The manifest format this build writes and reads.
pub const FORMAT: u32 = 1;
/// File names inside a model folder.
pub const MANIFEST_FILE: &str = "manifest.json";
/// See [`MANIFEST_FILE`].
pub const WEIGHTS_FILE: &str = "weights.safetensors";

/// The metric a model was trained with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricRecord {
    /// Metric name.
    pub name: String,
    /// Metric version.
    pub version: String,
    /// Parameter values.
    pub params: BTreeMap<String, f64>,
    /// The d_z × d_z tensor G used, by rows.
    pub g: Vec<Vec<f64>>,
    /// Which codes the metric terms compare (`mu`: the encoder means; `sample`: the sampled z).
    pub codes: String,
    /// The plugin file, for a plugin metric.
    pub source: Option<String>,
    /// The SHA-256 (hex) of that file when G was computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_sha256: Option<String>,
    /// Set when the metric's G was not positive definite and was projected: what was done.
    pub projection: Option<String>,
    /// How the host rescaled the metric's G (`none`, or `unit`: divided by its mean
    /// eigenvalue); absent in older manifests.
    #[serde(default)]
    pub scale: crate::model::train::MetricScale,
    /// What G was divided by (1 when not rescaled).
    #[serde(default = "one")]
    pub scale_divisor: f64,
}

fn one() -> f64 {
    1.0
}

/// The dataset a model was trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetRecord {
    /// The path it was read from.
    pub file: String,
    /// [`Dataset::content_hash`].
    pub sha256: String,
    /// Number of grasps.
    pub n: usize,
}

/// Everything recorded about a trained model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: u32,
    /// `cvae` or `pca`.
    pub kind: String,
    /// Hand id.
    pub hand: String,
    /// Joint names in column order.
    pub joints: Vec<String>,
    /// Per-joint lower limit of the training scale (degrees).
    pub scale_min_deg: Vec<f64>,
    /// Per-joint span of the training scale (degrees).
    pub scale_span_deg: Vec<f64>,
    /// Sizes (for PCA: c = 0, no hidden layers).
    pub sizes: Sizes,
    /// Object id of each condition.
    pub conditions: Vec<u8>,
    /// Hidden activation and output activation (`tanh`, `sigmoid`), for the CVAE.
    pub activations: Option<(String, String)>,
    /// Loss weights (CVAE).
    pub loss_weights: Option<LossWeights>,
    /// The metric (CVAE).
    pub metric: Option<MetricRecord>,
    /// Training settings (CVAE).
    pub training: Option<TrainConfig>,
    /// Training outcome (CVAE).
    pub outcome: Option<TrainOutcome>,
    /// The training data.
    pub dataset: DatasetRecord,
    /// Reconstruction MSE on the training data, degrees².
    pub reconstruction_mse_deg2: f64,
    /// Collapse diagnostics on the training data (CVAE only; absent in older manifests).
    #[serde(default)]
    pub collapse: Option<crate::model::diagnostics::Collapse>,
    /// Silhouette scores of μ on the training data (absent in older manifests).
    #[serde(default)]
    pub clustering: Option<crate::model::diagnostics::Clustering>,
    /// The grasps kept out of training, when some were (`dataset` is then the whole file and
    /// `reconstruction_mse_deg2` the training side's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout: Option<crate::dataset::Holdout>,
    /// decode(μ, c) against the held-out grasps, degrees².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out_reconstruction_mse_deg2: Option<f64>,
    /// SHA-256 (hex) of `weights.safetensors`.
    pub weights_sha256: String,
    /// The workbench version that wrote it.
    pub code_version: String,
}

/// A model with its manifest: what every command that uses a model loads.
#[derive(Clone)]
pub struct TrainedModel {
    /// The record.
    pub manifest: Manifest,
    /// The model.
    pub model: Model,
}

/// SHA-256 of `bytes`, hex (what a manifest records of its weights file).
pub fn sha256_hex(bytes: &[u8]) -> String {
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Why a trained model could not be used on some input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UseError {
    /// The manifest names a hand this build does not know.
    #[error("{0}")]
    UnknownHand(String),
    /// The dataset is of another hand or joint order.
    #[error("the model is for the {model_hand} hand ({model_joints} joints) but the dataset is {data_hand} ({data_joints} joints)")]
    OtherHand {
        /// The model's hand.
        model_hand: String,
        /// Its joint count.
        model_joints: usize,
        /// The dataset's hand.
        data_hand: String,
        /// Its joint count.
        data_joints: usize,
    },
    /// A gradient with the wrong number of columns.
    #[error("gradient has {found} columns, the hand {joints} joints")]
    GradientColumns {
        /// Columns given.
        found: usize,
        /// Joints of the hand.
        joints: usize,
    },
    /// The model refused its input.
    #[error(transparent)]
    Model(#[from] super::ModelError),
}

/// Callers whose own errors are still text take this one as its message.
impl From<UseError> for String {
    fn from(e: UseError) -> Self {
        e.to_string()
    }
}

impl TrainedModel {
    /// The hand.
    pub fn hand(&self) -> Result<Hand, UseError> {
        self.manifest
            .hand
            .parse()
            .map_err(|e: synergy_hands::UnknownHand| UseError::UnknownHand(e.to_string()))
    }

    /// The training scale.
    pub fn scaler(&self) -> Result<Scaler, UseError> {
        Ok(Scaler::for_hand(self.hand()?.spec()))
    }

    /// Refuse a dataset of another hand or joint order.
    pub fn check_dataset(&self, dataset: &Dataset) -> Result<(), UseError> {
        let joints: Vec<&str> = dataset.spec().joint_names().collect();
        if dataset.hand().id() != self.manifest.hand || joints != self.manifest.joints {
            return Err(UseError::OtherHand {
                model_hand: self.manifest.hand.clone(),
                model_joints: self.manifest.joints.len(),
                data_hand: dataset.hand().id().to_string(),
                data_joints: joints.len(),
            });
        }
        Ok(())
    }

    /// Codes of every grasp of a dataset.
    pub fn encode_dataset(&self, dataset: &Dataset) -> Result<Encoding, UseError> {
        self.check_dataset(dataset)?;
        let x = self.scaler()?.scale_dataset(dataset);
        let objects: Vec<u8> = dataset.labels().iter().map(|l| l.object).collect();
        Ok(self.model.encode(&x, &objects)?)
    }

    /// Grasps in degrees (n × D) for codes (n × d_z) of `objects`.
    pub fn decode_degrees(
        &self,
        z: &DMatrix<f64>,
        objects: &[u8],
    ) -> Result<DMatrix<f64>, UseError> {
        let unit = self.model.decode(z, objects)?;
        let scaler = self.scaler()?;
        Ok(DMatrix::from_fn(unit.nrows(), unit.ncols(), |i, j| {
            scaler.min_deg()[j] + unit[(i, j)] * scaler.span_deg()[j]
        }))
    }

    /// ∂/∂z of Σ decode_degrees(z, c) ⊙ `upstream` (n × D, per degree): the vector–Jacobian
    /// product of [`Self::decode_degrees`] at `z`, n × d_z. Degrees are `min + unit · span`,
    /// so the upstream gradient reaches the training scale multiplied by each joint's span.
    pub fn decode_degrees_pullback(
        &self,
        z: &DMatrix<f64>,
        objects: &[u8],
        upstream: &DMatrix<f64>,
    ) -> Result<DMatrix<f64>, UseError> {
        let scaler = self.scaler()?;
        let span = scaler.span_deg();
        if upstream.ncols() != span.len() {
            return Err(UseError::GradientColumns {
                found: upstream.ncols(),
                joints: span.len(),
            });
        }
        let unit = DMatrix::from_fn(upstream.nrows(), upstream.ncols(), |i, j| {
            upstream[(i, j)] * span[j]
        });
        Ok(self.model.decode_pullback(z, objects, &unit)?)
    }

    /// decode(μ(x, c), c) of every grasp, in degrees.
    pub fn reconstruct_dataset(&self, dataset: &Dataset) -> Result<DMatrix<f64>, UseError> {
        let e = self.encode_dataset(dataset)?;
        let objects: Vec<u8> = dataset.labels().iter().map(|l| l.object).collect();
        self.decode_degrees(&e.mu, &objects)
    }

    /// Write the model folder (created if needed).
    pub fn save(&mut self, dir: &Path) -> Result<(), String> {
        let weights = self.weights_bytes()?;
        self.manifest.weights_sha256 = sha256_hex(&weights);
        let manifest = serde_json::to_string_pretty(&self.manifest).map_err(|e| e.to_string())?;
        let io = |p: &Path, e: std::io::Error| format!("cannot write {}: {e}", p.display());
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let (w, m) = (dir.join(WEIGHTS_FILE), dir.join(MANIFEST_FILE));
        crate::dataset::write_atomically(&w, &weights).map_err(|e| io(&w, e))?;
        crate::dataset::write_atomically(&m, manifest.as_bytes()).map_err(|e| io(&m, e))?;
        Ok(())
    }

    fn weights_bytes(&mut self) -> Result<Vec<u8>, String> {
        // (name, dtype, shape, little-endian bytes), serialised in name order.
        let mut tensors: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = Vec::new();
        match &mut self.model {
            Model::Cvae(c) => {
                for (name, shape, values) in c.named_tensors() {
                    let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
                    tensors.push((name, Dtype::F32, shape, bytes));
                }
            }
            Model::Pca(p) => {
                let f64s = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
                let (d, dz) = p.components.shape();
                let rows: Vec<f64> = (0..d)
                    .flat_map(|i| (0..dz).map(move |j| (i, j)))
                    .map(|(i, j)| p.components[(i, j)])
                    .collect();
                tensors.push((
                    "pca.mean".into(),
                    Dtype::F64,
                    vec![d],
                    f64s(p.mean.as_slice()),
                ));
                tensors.push((
                    "pca.components".into(),
                    Dtype::F64,
                    vec![d, dz],
                    f64s(&rows),
                ));
                tensors.push((
                    "pca.variances".into(),
                    Dtype::F64,
                    vec![dz],
                    f64s(p.variances.as_slice()),
                ));
            }
        }
        let views: Vec<(String, TensorView<'_>)> = tensors
            .iter()
            .map(|(n, dt, s, b)| TensorView::new(*dt, s.clone(), b).map(|v| (n.clone(), v)))
            .collect::<Result<_, _>>()
            .map_err(|e| format!("cannot serialise the weights: {e}"))?;
        safetensors::serialize(views, None)
            .map_err(|e| format!("cannot serialise the weights: {e}"))
    }

    /// Read and check a model folder.
    pub fn load(dir: &Path) -> Result<Self, String> {
        let (mpath, wpath) = (dir.join(MANIFEST_FILE), dir.join(WEIGHTS_FILE));
        let text = std::fs::read_to_string(&mpath)
            .map_err(|e| format!("{}: cannot read the model manifest: {e}", mpath.display()))?;
        let manifest: Manifest = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a synergy model manifest: {e}", mpath.display()))?;
        if manifest.format != FORMAT {
            return Err(format!(
                "{}: manifest format {} is not the format {FORMAT} this build reads",
                mpath.display(),
                manifest.format
            ));
        }
        let bytes = std::fs::read(&wpath)
            .map_err(|e| format!("{}: cannot read the weights: {e}", wpath.display()))?;
        let sha = sha256_hex(&bytes);
        if sha != manifest.weights_sha256 {
            return Err(format!(
                "{}: the weights do not belong to this manifest (SHA-256 {} expected, found {}): \
                 the file is truncated, damaged or from another model",
                wpath.display(),
                short(&manifest.weights_sha256),
                short(&sha)
            ));
        }
        let bad = |msg: String| format!("{}: {msg}", wpath.display());
        let st = safetensors::SafeTensors::deserialize(&bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let mut named: HashMap<String, (Dtype, Vec<usize>, Vec<u8>)> = st
            .tensors()
            .into_iter()
            .map(|(n, v)| (n, (v.dtype(), v.shape().to_vec(), v.data().to_vec())))
            .collect();
        check_manifest(&manifest).map_err(|m| format!("{}: {m}", mpath.display()))?;
        let model = match manifest.kind.as_str() {
            "cvae" => {
                let mut f32s = HashMap::new();
                for (name, (dtype, shape, data)) in named.drain() {
                    if dtype != Dtype::F32 {
                        return Err(bad(format!("tensor '{name}' is {dtype:?}, expected F32")));
                    }
                    let values: Vec<f32> = data
                        .chunks_exact(4)
                        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                        .collect();
                    // A NaN or infinite weight decodes every grasp to NaN: refuse the model
                    // rather than report "MSE NaN" as a result.
                    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                        return Err(bad(format!(
                            "tensor '{name}' holds a non-finite weight ({} at element {k}): the model is unusable",
                            values[k]
                        )));
                    }
                    f32s.insert(name, (shape, values));
                }
                let c = Cvae::from_named(manifest.sizes.clone(), manifest.conditions.clone(), f32s)
                    .map_err(bad)?;
                Model::Cvae(Box::new(c))
            }
            "pca" => {
                let (d, dz) = (manifest.sizes.d, manifest.sizes.dz);
                let mut take = |name: &str, shape: Vec<usize>| -> Result<Vec<f64>, String> {
                    let (dtype, s, data) = named
                        .remove(name)
                        .ok_or_else(|| bad(format!("tensor '{name}' is missing")))?;
                    if dtype != Dtype::F64 || s != shape {
                        return Err(bad(format!(
                            "tensor '{name}' is {dtype:?} {s:?}, expected F64 {shape:?}"
                        )));
                    }
                    let values: Vec<f64> = data
                        .chunks_exact(8)
                        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                        .collect();
                    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                        return Err(bad(format!(
                            "tensor '{name}' holds a non-finite value ({} at element {k}): the model is unusable",
                            values[k]
                        )));
                    }
                    Ok(values)
                };
                let mean = take("pca.mean", vec![d])?;
                let comps = take("pca.components", vec![d, dz])?;
                let vars = take("pca.variances", vec![dz])?;
                Model::Pca(Pca {
                    mean: DVector::from_vec(mean),
                    components: DMatrix::from_row_slice(d, dz, &comps),
                    variances: DVector::from_vec(vars),
                })
            }
            other => return Err(format!("{}: unknown model kind '{other}'", mpath.display())),
        };
        Ok(Self { manifest, model })
    }
}

fn short(hex: &str) -> &str {
    &hex[..hex.len().min(12)]
}

/// Internal consistency of a manifest: the hand, joints, scale and sizes agree.
fn check_manifest(m: &Manifest) -> Result<(), String> {
    let hand: Hand = m
        .hand
        .parse()
        .map_err(|e: synergy_hands::UnknownHand| e.to_string())?;
    let joints: Vec<&str> = hand.spec().joint_names().collect();
    if m.joints != joints {
        return Err(format!(
            "joints {:?} are not the {} hand's {:?}",
            m.joints, m.hand, joints
        ));
    }
    if m.sizes.d != joints.len()
        || m.scale_min_deg.len() != joints.len()
        || m.scale_span_deg.len() != joints.len()
    {
        return Err(format!(
            "sizes and scale do not fit the hand's {} joints",
            joints.len()
        ));
    }
    if m.kind == "cvae" && m.sizes.c != m.conditions.len() {
        return Err(format!(
            "{} conditions listed but the sizes say c = {}",
            m.conditions.len(),
            m.sizes.c
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{csv, LoadOptions};
    use crate::model::fit::{fit, ModelKind};
    use crate::model::train::StopHandle;
    use crate::model::Euclidean;

    /// Each refusal of a model's use, with its message; the negative control is the same
    /// call on fitting input.
    #[test]
    fn a_model_refuses_another_hand_and_a_gradient_of_the_wrong_width() {
        let fixture = |name: &str| {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../tests/fixtures")
                .join(name);
            (
                csv::read(&path, &LoadOptions::default()).expect("fixture"),
                path,
            )
        };
        let ((icub, file), (shadow, _)) = (fixture("icub.csv"), fixture("shadow.csv"));
        let config = TrainConfig {
            dz: 2,
            ..TrainConfig::default()
        };
        let stop = StopHandle::default();
        let model = fit(
            &icub,
            &file,
            ModelKind::Pca,
            &config,
            &Euclidean,
            false,
            &mut |_| {},
            &stop,
        )
        .expect("fits");
        assert_eq!(model.check_dataset(&icub), Ok(()));
        assert_eq!(
            model.check_dataset(&shadow).map_err(|e| e.to_string()),
            Err(format!(
                "the model is for the icub hand (9 joints) but the dataset is shadow ({} joints)",
                shadow.dof()
            ))
        );
        let z = DMatrix::zeros(1, 2);
        assert!(model
            .decode_degrees_pullback(&z, &[1], &DMatrix::zeros(1, 9))
            .is_ok());
        assert_eq!(
            model.decode_degrees_pullback(&z, &[1], &DMatrix::zeros(1, 4)),
            Err(UseError::GradientColumns {
                found: 4,
                joints: 9
            })
        );
        let mut renamed = model.clone();
        renamed.manifest.hand = "robot".into();
        assert!(matches!(renamed.hand(), Err(UseError::UnknownHand(_))));
    }

    #[test]
    fn save_then_load_reconstructs_identically() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/shadow.csv");
        let ds = csv::read(&path, &LoadOptions::default()).expect("fixture");
        let config = TrainConfig {
            dz: 3,
            epochs: 30,
            ..TrainConfig::default()
        };
        for kind in [ModelKind::Cvae, ModelKind::Pca] {
            let mut trained = fit(
                &ds,
                &path,
                kind,
                &config,
                &Euclidean,
                true,
                &mut |_| {},
                &StopHandle::default(),
            )
            .expect("fits");
            let before = trained.reconstruct_dataset(&ds).expect("reconstructs");
            let dir = tempfile::tempdir().expect("tempdir");
            trained.save(dir.path()).expect("saves");
            let loaded = TrainedModel::load(dir.path()).expect("loads");
            assert_eq!(loaded.manifest, trained.manifest);
            let after = loaded.reconstruct_dataset(&ds).expect("reconstructs");
            assert_eq!(
                before, after,
                "{kind:?}: reconstruction changed across save/load"
            );
        }
    }
}
