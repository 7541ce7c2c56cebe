//! What a sweep runs: its settings ([`SweepPlan`]), its cells in table order, the shard a
//! machine takes, and each cell's key (what its result depends on) and folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::eval::EvalSettings;
use crate::model::train::TrainConfig;
use crate::model::Metric;

/// A model column of the grid. In JSON it is its [`ModelSpec::id`], as in the CSV (`"pca"`,
/// `"original"`, `"metric3-nearest-neighbour"`); the earlier forms (`"Pca"`, `"Original"`,
/// `{"Metric": name}`) are still read.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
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

    /// The form cell keys hash: serde's default for the enum, which results files wrote
    /// before they switched to the id. Kept so that no finished cell goes stale for a change
    /// of file format alone.
    fn key_form(&self) -> serde_json::Value {
        match self {
            ModelSpec::Pca => serde_json::json!("Pca"),
            ModelSpec::Original => serde_json::json!("Original"),
            ModelSpec::Metric(m) => serde_json::json!({ "Metric": m }),
        }
    }
}

impl Serialize for ModelSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.id())
    }
}

impl<'de> Deserialize<'de> for ModelSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // An id (`"pca"`; also the unit variants' old form `"Pca"`, `"Original"`), or the old
        // form of a metric, `{"Metric": name}`.
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Form {
            Id(String),
            Metric {
                #[serde(rename = "Metric")]
                name: String,
            },
        }
        Ok(match Form::deserialize(d)? {
            Form::Id(s) if s == "Pca" => ModelSpec::Pca,
            Form::Id(s) if s == "Original" => ModelSpec::Original,
            Form::Id(s) => ModelSpec::parse(&s),
            Form::Metric { name } => ModelSpec::Metric(name),
        })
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

impl SweepPlan<'_> {
    /// The test pairs every cell on `ds` is measured on: drawn from the plan's held-out grasps
    /// when it holds some out ([`crate::dataset::pairs::test_pairs`]), so every model and
    /// reference row of the sweep replays the same pairs.
    pub fn test_pairs(&self, ds: &Dataset) -> Vec<(usize, usize)> {
        crate::dataset::pairs::test_pairs(
            ds,
            self.train.holdout.as_ref(),
            self.eval.pairs,
            self.eval.seed,
            self.eval.tolerance_deg,
        )
        .1
        .pairs
    }
}

/// Slice `index` (1-based) of `count`: the cells at table positions `index − 1`, `index − 1 +
/// count`, …, so the slices are disjoint, cover the table, and each takes every model and d_z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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

/// What the program computes for a cell, as a version: bump it with every change that can
/// move a number a cell records (training, evaluation, simulation, the judge) or the form of
/// its files, so that no sweep reuses a cell an older build computed. Part of every cell key.
///
/// History: 1 was the package version `0.1.0`, unchanged for the project's first 160
/// commits; 2 adds the metric library's content hash to the key; 3 is the goal test that
/// identifies the grasp (a success must end nearer to the goal than to any other recorded
/// grasp of the object) and the per-pair outcomes of the simulated replays.
pub const NUMERICS_VERSION: u32 = 4;

/// The key of a cell in a plan: the SHA-256 (hex) of everything that determines its result
/// (the cell, the dataset's content, every training and evaluation setting, the metric's
/// name, version, parameters and library file's content hash, whether it simulates, and
/// [`NUMERICS_VERSION`]). A cell's folder carries the key's first 12 digits, so a changed
/// setting, dataset, plugin build or program never reuses a result.
pub fn cell_key(plan: &SweepPlan<'_>, ds: &Dataset, cell: &Cell) -> String {
    use sha2::Digest as _;
    let mut train = plan.train.clone();
    train.dz = cell.dz;
    train.seed = cell.seed;
    let metric = match &cell.model {
        ModelSpec::Metric(name) => plan
            .metrics
            .get(name)
            .map(|m| serde_json::json!([m.name(), m.version(), m.params(), m.source_sha256()])),
        _ => None,
    };
    // PCA depends on no training setting.
    let train = (cell.model != ModelSpec::Pca).then_some(train);
    let mut cell_form = serde_json::to_value(cell).unwrap_or_default();
    cell_form["model"] = cell.model.key_form();
    let what = serde_json::json!({
        "cell": cell_form,
        "dataset": ds.content_hash(),
        "train": train,
        "metric_weights": (cell.model != ModelSpec::Pca).then_some(plan.metric_weights),
        // PCA is fitted on the training side too, and the split chooses the test pairs.
        "holdout": plan.train.holdout,
        "eval": eval_key_form(plan),
        "simulate": plan.simulate,
        "metric": metric,
        "numerics": NUMERICS_VERSION,
    });
    sha2::Sha256::digest(what.to_string().as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A plan's evaluation settings as its keys name them: the goal reference judges simulated
/// regrasps only, so a plan that does not simulate is keyed as under `recorded`, which keys
/// do not name (the keys its cells had before the default moved in place).
fn eval_key_form(plan: &SweepPlan<'_>) -> serde_json::Value {
    let mut eval = plan.eval.clone();
    if !plan.simulate {
        eval.goal_reference = crate::regrasp::GoalReference::Recorded;
    }
    serde_json::to_value(&eval).unwrap_or_default()
}

/// A cell's folder name: its id and the start of its key.
pub fn cell_folder(cell: &Cell, key: &str) -> String {
    format!("{}-{}", cell.id(), &key[..12.min(key.len())])
}

/// The file a sweep folder records its plan in.
pub const PLAN_FILE: &str = "plan.json";

/// A cell of a recorded plan.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannedCell {
    /// Its id (folder name without the key).
    pub id: String,
    /// Its key.
    pub key: String,
}

/// A sweep's plan as its folder records it: the settings every cell depends on, their key,
/// the slice this folder ran, and every cell of the whole plan, so that shards can be checked
/// against each other and a merge can name what is missing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// The record's format.
    pub format: u32,
    /// Datasets (file stem, hand, content hash), columns, grid, training, evaluation,
    /// simulation, metrics (name, version, parameters, library hash), numerics version.
    pub settings: serde_json::Value,
    /// SHA-256 of `settings`: two folders of one sweep have the same.
    pub plan_key: String,
    /// The slice this folder ran (`None`: all of it).
    pub shard: Option<Shard>,
    /// Every cell of the whole plan, in table order.
    pub cells: Vec<PlannedCell>,
    /// Cells of the plan a partial merge did not have.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing: Vec<String>,
}

/// The record of `plan`.
pub fn plan_record(plan: &SweepPlan<'_>) -> PlanRecord {
    use sha2::Digest as _;
    let datasets: Vec<serde_json::Value> = plan
        .datasets
        .iter()
        .map(|(file, ds)| {
            serde_json::json!({
                "stem": file.file_stem().map(|s| s.to_string_lossy().into_owned()),
                "hand": ds.hand().id(),
                "sha256": ds.content_hash(),
            })
        })
        .collect();
    let metrics: BTreeMap<&String, serde_json::Value> = plan
        .metrics
        .iter()
        .map(|(k, m)| {
            (
                k,
                serde_json::json!([m.name(), m.version(), m.params(), m.source_sha256()]),
            )
        })
        .collect();
    let settings = serde_json::json!({
        "datasets": datasets,
        "models": plan.models.iter().map(ModelSpec::id).collect::<Vec<_>>(),
        "dzs": plan.dzs,
        "kls": plan.kls,
        "seeds": plan.seeds,
        "train": plan.train,
        "metric_weights": plan.metric_weights,
        "eval": eval_key_form(plan),
        "simulate": plan.simulate,
        "metrics": metrics,
        "numerics": NUMERICS_VERSION,
    });
    let plan_key = sha2::Sha256::digest(settings.to_string().as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let cells = cells(plan)
        .into_iter()
        .map(|(k, cell)| PlannedCell {
            id: cell.id(),
            key: cell_key(plan, plan.datasets[k].1, &cell),
        })
        .collect();
    PlanRecord {
        format: 1,
        settings,
        plan_key,
        shard: plan.shard,
        cells,
        missing: Vec::new(),
    }
}

/// The settings where two plan records differ, as `path: a → b` lines (at most `limit`).
pub fn settings_differences(
    a: &serde_json::Value,
    b: &serde_json::Value,
    limit: usize,
) -> Vec<String> {
    fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
        match (a, b) {
            (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    let null = serde_json::Value::Null;
                    walk(
                        &p,
                        x.get(k).unwrap_or(&null),
                        y.get(k).unwrap_or(&null),
                        out,
                    );
                }
            }
            _ if a != b => out.push(format!("{path}: {a} → {b}")),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", a, b, &mut out);
    out.truncate(limit);
    out
}

/// A sweep folder's recorded plan.
pub fn read_plan(dir: &Path) -> Result<PlanRecord, String> {
    let path = dir.join(PLAN_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: cannot read the sweep's plan ({e}): not a sweep folder, or one written before \
             sweeps recorded their plan; run that sweep (or shard) again with this version",
            path.display()
        )
    })?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not a sweep plan: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::ModelSpec;

    /// JSON names a model column as the CSV does, and still reads the earlier enum forms.
    #[test]
    fn a_model_column_is_written_as_its_id_and_read_in_either_form() {
        let metric = ModelSpec::Metric("metric3-nearest-neighbour".into());
        for (spec, id) in [
            (ModelSpec::Pca, "pca"),
            (ModelSpec::Original, "original"),
            (metric.clone(), "metric3-nearest-neighbour"),
        ] {
            let text = serde_json::to_string(&spec).unwrap();
            assert_eq!(text, format!("\"{id}\""));
            assert_eq!(serde_json::from_str::<ModelSpec>(&text).unwrap(), spec);
        }
        for (legacy, spec) in [
            ("\"Pca\"", ModelSpec::Pca),
            ("\"Original\"", ModelSpec::Original),
            ("{\"Metric\":\"metric3-nearest-neighbour\"}", metric),
        ] {
            assert_eq!(
                serde_json::from_str::<ModelSpec>(legacy).unwrap(),
                spec,
                "{legacy}"
            );
        }
        assert!(serde_json::from_str::<ModelSpec>("{\"Other\":1}").is_err());
    }
}
