//! What a sweep runs: its settings ([`SweepPlan`]), its cells in table order, the shard a
//! machine takes, and each cell's key (what its result depends on) and folder.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::eval::EvalSettings;
use crate::model::train::TrainConfig;
use crate::model::Metric;

/// A model column of the grid.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ModelSpec {
    /// Principal components.
    Pca,
    /// The plain CVAE, no metric terms ("Original").
    Original,
    /// A CVAE with D_z and C_z under the named metric (a plugin, or `euclidean`).
    Metric(String),
}

impl ModelSpec {
    /// Parse `pca`, `original`, or a metric name.
    pub fn parse(s: &str) -> Self {
        match s {
            "pca" => ModelSpec::Pca,
            "original" => ModelSpec::Original,
            other => ModelSpec::Metric(other.to_string()),
        }
    }

    /// The name used in tables and folder names.
    pub fn id(&self) -> &str {
        match self {
            ModelSpec::Pca => "pca",
            ModelSpec::Original => "original",
            ModelSpec::Metric(m) => m,
        }
    }
}

/// One cell of the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Hand id of the dataset.
    pub hand: String,
    /// Model column.
    pub model: ModelSpec,
    /// Latent size.
    pub dz: usize,
    /// KL weight.
    pub kl: f64,
    /// Training seed.
    #[serde(default)]
    pub seed: u64,
}

impl Cell {
    /// The cell's folder name.
    pub fn id(&self) -> String {
        format!(
            "{}-{}-dz{}-kl{}-s{}",
            self.hand,
            self.model.id(),
            self.dz,
            self.kl,
            self.seed
        )
    }

    /// Whether `other` is the same cell but for the training seed (PCA ignores the KL weight).
    pub fn same_but_seed(&self, hand: &str, model: &ModelSpec, dz: usize, kl: f64) -> bool {
        self.hand == hand
            && &self.model == model
            && self.dz == dz
            && (self.kl == kl || self.model == ModelSpec::Pca)
    }
}

/// The whole sweep's settings.
pub struct SweepPlan<'a> {
    /// One dataset per hand.
    pub datasets: Vec<(PathBuf, &'a Dataset)>,
    /// Model columns.
    pub models: Vec<ModelSpec>,
    /// Latent sizes.
    pub dzs: Vec<usize>,
    /// KL weights.
    pub kls: Vec<f64>,
    /// Training seeds: every CVAE cell is trained once per seed (PCA, which has no
    /// randomness, once).
    pub seeds: Vec<u64>,
    /// Training settings (d_z and the KL weight are set per cell).
    pub train: TrainConfig,
    /// D_z and C_z weights of metric models.
    pub metric_weights: (f64, f64),
    /// Evaluation settings.
    pub eval: EvalSettings,
    /// Metrics by name (plugins and `euclidean`).
    pub metrics: BTreeMap<String, Box<dyn Metric>>,
    /// Worker threads.
    pub jobs: usize,
    /// Replay each cell's interpolation paths in MuJoCo (thesis Table 5.1).
    pub simulate: bool,
    /// Run only this slice of the cells (for several machines), else all.
    pub shard: Option<Shard>,
}

/// Slice `index` (1-based) of `count`: the cells at table positions `index − 1`, `index − 1 +
/// count`, …, so the slices are disjoint, cover the table, and each takes every model and d_z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, 1..=count.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' is not a shard K/N with 1 <= K <= N (like 2/4)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// The cells this plan runs: all of them, or its shard's.
pub fn planned_cells(plan: &SweepPlan<'_>) -> Vec<(usize, Cell)> {
    let all = cells(plan);
    match plan.shard {
        None => all,
        Some(s) => all
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % s.count == s.index - 1)
            .map(|(_, c)| c)
            .collect(),
    }
}

/// The cells of a plan, in table order.
pub fn cells(plan: &SweepPlan<'_>) -> Vec<(usize, Cell)> {
    let mut out = Vec::new();
    for (k, (_, ds)) in plan.datasets.iter().enumerate() {
        for m in &plan.models {
            for &dz in &plan.dzs {
                // PCA has no KL term: one cell per d_z.
                let kls: &[f64] = if *m == ModelSpec::Pca {
                    &plan.kls[..1]
                } else {
                    &plan.kls
                };
                let seeds: &[u64] = if *m == ModelSpec::Pca {
                    &plan.seeds[..1]
                } else {
                    &plan.seeds
                };
                for &kl in kls {
                    for &seed in seeds {
                        out.push((
                            k,
                            Cell {
                                hand: ds.hand().id().into(),
                                model: m.clone(),
                                dz,
                                kl,
                                seed,
                            },
                        ));
                    }
                }
            }
        }
    }
    out
}

/// The key of a cell in a plan: the SHA-256 (hex) of everything that determines its result
/// (the cell, the dataset's content, every training and evaluation setting, the metric's
/// name, version and parameters, whether it simulates, the code version). A cell's folder
/// carries the key's first 12 digits, so a changed setting or dataset never reuses a result.
pub fn cell_key(plan: &SweepPlan<'_>, ds: &Dataset, cell: &Cell) -> String {
    use sha2::Digest as _;
    let mut train = plan.train.clone();
    train.dz = cell.dz;
    train.seed = cell.seed;
    let metric = match &cell.model {
        ModelSpec::Metric(name) => plan
            .metrics
            .get(name)
            .map(|m| serde_json::json!([m.name(), m.version(), m.params()])),
        _ => None,
    };
    // PCA depends on no training setting.
    let train = (cell.model != ModelSpec::Pca).then_some(train);
    let what = serde_json::json!({
        "cell": cell,
        "dataset": ds.content_hash(),
        "train": train,
        "metric_weights": (cell.model != ModelSpec::Pca).then_some(plan.metric_weights),
        "eval": plan.eval,
        "simulate": plan.simulate,
        "metric": metric,
        "code": env!("CARGO_PKG_VERSION"),
    });
    sha2::Sha256::digest(what.to_string().as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A cell's folder name: its id and the start of its key.
pub fn cell_folder(cell: &Cell, key: &str) -> String {
    format!("{}-{}", cell.id(), &key[..12.min(key.len())])
}
