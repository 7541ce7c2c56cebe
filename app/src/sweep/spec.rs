//! A sweep as one typed request ([`SweepSpec`]): what `synergy sweep` takes, with its defaults,
//! turned into a folder by [`execute`] (datasets read, metrics resolved, cells run, tables and
//! report written). The CLI, the study and tests call the same function, so the same request
//! gives the same folder whoever makes it.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::plan::{cells, planned_cells, ModelSpec, Shard, SweepPlan};
use super::results::CellResult;
use super::tables::write_tables;
use crate::dataset::{Dataset, LoadOptions};
use crate::eval::geodesic::GeodesicSettings;
use crate::eval::paths::{Algorithm, EdgeCost, PathSettings};
use crate::eval::EvalSettings;
use crate::model::train::TrainConfig;
use crate::model::{LossWeights, Metric};

/// The defaults of `synergy sweep` (and so of the study), in one place for the CLI's flags
/// and the library's requests.
pub mod defaults {
    /// Model columns.
    pub const MODELS: &str =
        "pca,original,metric1-object-spread,metric2-closest-grasps,metric3-nearest-neighbour";
    /// Latent sizes.
    pub const DZ: &str = "2..=9";
    /// KL weight.
    pub const KL: f64 = 0.001;
    /// D_z and C_z weights of metric models.
    pub const W_DZ: f64 = 1.0;
    /// See [`W_DZ`].
    pub const W_CZ: f64 = 1.0;
    /// The epoch cap per cell.
    pub const EPOCHS: usize = 4000;
    /// Early-stop patience (epochs).
    pub const EARLY_STOP: usize = 200;
    /// Adam learning rate.
    pub const LR: f64 = 3e-3;
    /// Hidden widths.
    pub const HIDDEN: &str = "64,64";
    /// Same-object test pairs per cell, drawn among the held-out grasps.
    pub const PAIRS: usize = 100;
    /// Share of each object's grasps held out of training (and the test pairs' pool).
    pub const HOLDOUT: f64 = 0.2;
    /// Share of a cell's trained grasps kept for validation (0: none): the early stop watches
    /// their reconstruction error and a cell's model is their best epoch
    /// (docs/results/convergence.md, `scripts/convergence-study`).
    pub const VALIDATION: f64 = 0.1;
    /// Mini-batch size of a cell's training (0: full batch).
    pub const BATCH: usize = 32;
    /// Interpolation and geodesic points.
    pub const STEPS: usize = 9;
    /// A* neighbours.
    pub const K: usize = 8;
}

/// Everything a sweep is run from.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// One dataset file per hand.
    pub data: Vec<PathBuf>,
    /// How the datasets are read.
    pub load: LoadOptions,
    /// Model columns.
    pub models: Vec<ModelSpec>,
    /// Latent sizes.
    pub dzs: Vec<usize>,
    /// KL weights.
    pub kls: Vec<f64>,
    /// Training seeds of every CVAE cell.
    pub seeds: Vec<u64>,
    /// Training settings (d_z, seed and weights are set per cell).
    pub train: TrainConfig,
    /// D_z and C_z weights of metric models.
    pub metric_weights: (f64, f64),
    /// Evaluation settings.
    pub eval: EvalSettings,
    /// Cells run at once.
    pub jobs: usize,
    /// Replay interpolation and geodesic paths in MuJoCo.
    pub simulate: bool,
    /// Run only this slice of the cells.
    pub shard: Option<Shard>,
    /// Extra plugin folders.
    pub plugin_dirs: Vec<PathBuf>,
    /// `NAME=VALUE` parameters, given to every metric column that declares them.
    pub metric_params: Vec<String>,
    /// The sweep folder.
    pub out: PathBuf,
}

impl SweepSpec {
    /// `synergy sweep --data … --out OUT` with every other flag at its default.
    pub fn new(data: Vec<PathBuf>, out: PathBuf) -> Self {
        let train = TrainConfig {
            dz: 2,
            hidden: parse_list(defaults::HIDDEN),
            epochs: defaults::EPOCHS,
            lr: defaults::LR,
            batch: (defaults::BATCH > 0).then_some(defaults::BATCH),
            weights: LossWeights {
                kl: defaults::KL,
                dz: 0.0,
                cz: 0.0,
            },
            seed: 0,
            early_stop: Some(defaults::EARLY_STOP),
            holdout: Some(crate::dataset::Holdout {
                fraction: defaults::HOLDOUT,
                seed: 0,
            }),
            validation: (defaults::VALIDATION > 0.0).then_some(defaults::VALIDATION),
            ..TrainConfig::default()
        };
        Self {
            data,
            load: LoadOptions::default(),
            models: defaults::MODELS.split(',').map(ModelSpec::parse).collect(),
            dzs: parse_latent_sizes(defaults::DZ).unwrap_or_default(),
            kls: vec![defaults::KL],
            seeds: vec![0],
            train,
            metric_weights: (defaults::W_DZ, defaults::W_CZ),
            eval: EvalSettings {
                pairs: defaults::PAIRS,
                seed: 0,
                algorithms: Algorithm::ALL.to_vec(),
                paths: PathSettings {
                    k: defaults::K,
                    cost: EdgeCost::Distance,
                    steps: defaults::STEPS,
                    geodesic: GeodesicSettings::default(),
                },
                tolerance_deg: synergy_hands::judge::DEFAULT_GOAL_TOLERANCE_DEG,
                pose_weight: crate::regrasp::DEFAULT_POSE_WEIGHT,
                physics: synergy_hands::grasp::Physics::default(),
                goal_reference: crate::regrasp::GoalReference::default(),
            },
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            simulate: false,
            shard: None,
            plugin_dirs: Vec::new(),
            metric_params: Vec::new(),
            out,
        }
    }
}

impl SweepSpec {
    /// The plan of this request on its read datasets (in `data`'s order) and resolved
    /// metrics; refuses training settings that cannot train.
    pub fn plan<'a>(
        &self,
        datasets: &'a [(PathBuf, Dataset)],
        metrics: BTreeMap<String, Box<dyn Metric>>,
    ) -> Result<SweepPlan<'a>, String> {
        let mut train = self.train.clone();
        if let Some(&dz) = self.dzs.first() {
            train.dz = dz;
        }
        if let Some(&kl) = self.kls.first() {
            train.weights.kl = kl;
        }
        train.check()?;
        Ok(SweepPlan {
            datasets: datasets.iter().map(|(f, d)| (f.clone(), d)).collect(),
            models: self.models.clone(),
            dzs: self.dzs.clone(),
            kls: self.kls.clone(),
            seeds: self.seeds.clone(),
            train,
            metric_weights: self.metric_weights,
            eval: self.eval.clone(),
            metrics,
            jobs: self.jobs,
            simulate: self.simulate,
            shard: self.shard,
        })
    }
}

fn parse_list(s: &str) -> Vec<usize> {
    s.split(',').filter_map(|v| v.trim().parse().ok()).collect()
}

/// Latent sizes from `2..=9` (or `2..9`, also inclusive) or a list `2,3,5`.
pub fn parse_latent_sizes(s: &str) -> Result<Vec<usize>, String> {
    let parse = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("--dz '{s}': '{v}' is not a latent size"))
    };
    let list: Vec<usize> = if let Some((a, b)) = s.split_once("..") {
        let (a, b) = (parse(a)?, parse(b.trim_start_matches('='))?);
        if a > b {
            return Err(format!(
                "--dz '{s}': an empty range (it starts above its end; write {b}..={a})"
            ));
        }
        (a..=b).collect()
    } else {
        s.split(',').map(parse).collect::<Result<_, _>>()?
    };
    if list.is_empty() || list.contains(&0) {
        return Err(format!("--dz '{s}': expected latent sizes of at least 1"));
    }
    Ok(list)
}

/// Latent sizes as `a..=b` when they run without a gap, else a comma list.
pub fn latent_sizes_text(dzs: &[usize]) -> String {
    match (dzs.first(), dzs.last()) {
        (Some(&a), Some(&b)) if dzs.len() > 1 && dzs.windows(2).all(|w| w[1] == w[0] + 1) => {
            format!("{a}..={b}")
        }
        _ => dzs
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(","),
    }
}

/// Why a sweep did not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A dataset has problems (all of them, with file and line).
    #[error("{0}")]
    Dataset(String),
    /// The request cannot be run as given (a metric, a parameter, a setting).
    #[error("{0}")]
    Request(String),
    /// Running or writing the sweep failed.
    #[error("{0}")]
    Run(String),
}

/// What a sweep tells its caller as it goes.
pub trait SweepObserver: Sync {
    /// Something to say that does not stop the sweep (a shadowed plugin, a failed library).
    fn note(&self, _text: &str) {}
    /// The cells of `spec` are known: `planned` of `all` (a shard runs fewer).
    fn start(&self, _spec: &SweepSpec, _planned: usize, _all: usize) {}
    /// Cell `n` of `total` ended (`skipped`: it was already done).
    fn cell(&self, _n: usize, _total: usize, _result: &CellResult, _skipped: bool) {}
    /// A finished cell runs again because a file it wrote is missing or changed (`what`).
    fn redo(&self, _cell: &super::plan::Cell, _what: &str) {}
}

/// An observer that hears nothing.
pub struct Quiet;

impl SweepObserver for Quiet {}

/// The metric of each metric column: one plugin discovery for all, each metric given only the
/// parameters it declares; a parameter no column takes is refused.
fn resolve_metrics(
    spec: &SweepSpec,
    observer: &dyn SweepObserver,
) -> Result<BTreeMap<String, Box<dyn Metric>>, SweepError> {
    if let Some(bad) = spec.metric_params.iter().find(|p| !p.contains('=')) {
        return Err(SweepError::Request(format!(
            "--metric-param '{bad}': expected NAME=VALUE"
        )));
    }
    let mut metrics: BTreeMap<String, Box<dyn Metric>> = BTreeMap::new();
    let mut taken = Vec::new();
    let found = if spec
        .models
        .iter()
        .any(|m| matches!(m, ModelSpec::Metric(_)))
    {
        crate::plugins::discover(&spec.plugin_dirs)
    } else {
        crate::plugins::Discovery::default()
    };
    for m in &spec.models {
        if let ModelSpec::Metric(name) = m {
            let resolved =
                crate::plugins::metric_taking_declared(&found, name, &spec.metric_params).map_err(
                    |e| {
                        for w in &e.warnings {
                            observer.note(w);
                        }
                        SweepError::Request(e.message)
                    },
                )?;
            for note in &resolved.notes {
                observer.note(note);
            }
            metrics.insert(name.clone(), resolved.metric);
            taken.extend(resolved.taken);
        }
    }
    if let Some(unused) = spec.metric_params.iter().find(|p| !taken.contains(p)) {
        let columns: Vec<&str> = metrics.keys().map(String::as_str).collect();
        return Err(SweepError::Request(format!(
            "--metric-param '{unused}': no metric column takes it (metric columns: {})",
            if columns.is_empty() {
                "none".to_string()
            } else {
                columns.join(", ")
            }
        )));
    }
    Ok(metrics)
}

/// Run the sweep `spec` asks for into `spec.out`: every unfinished cell, then `results.csv`,
/// `results.json`, the test pairs, the figure tables and `report.md` with its plots. Returns
/// every planned cell's result in table order (failed cells carry their error).
pub fn execute(
    spec: &SweepSpec,
    observer: &dyn SweepObserver,
) -> Result<Vec<CellResult>, SweepError> {
    let mut loaded: Vec<(PathBuf, Dataset)> = Vec::new();
    for file in &spec.data {
        let ds = crate::dataset::load(file, &spec.load)
            .map_err(|e| SweepError::Dataset(e.to_string()))?;
        // The same grasps twice would be the same cells, written by two workers at once.
        if let Some((other, _)) = loaded
            .iter()
            .find(|(_, d)| d.content_hash() == ds.content_hash())
        {
            return Err(SweepError::Request(format!(
                "{} and {} hold the same grasps: give each dataset once",
                other.display(),
                file.display()
            )));
        }
        loaded.push((file.clone(), ds));
    }
    let metrics = resolve_metrics(spec, observer)?;
    let plan = spec.plan(&loaded, metrics).map_err(SweepError::Request)?;
    for (file, ds) in &plan.datasets {
        let drawn = plan.test_pairs(ds).len();
        if drawn < plan.eval.pairs {
            observer.note(&format!(
                "note: {}: {drawn} of the {} test pairs asked for{} (fewer non-trivial same-object pairs there)",
                file.display(),
                plan.eval.pairs,
                if plan.train.holdout.is_some() {
                    " among the held-out grasps; a larger --holdout gives more, --holdout 0 tests on trained grasps"
                } else {
                    ""
                }
            ));
        }
    }
    refuse_to_shrink(&spec.out, &plan)?;
    observer.start(spec, planned_cells(&plan).len(), cells(&plan).len());
    let results = super::run::run(
        &plan,
        &spec.out,
        &|n, total, r, skipped| observer.cell(n, total, r, skipped),
        &|cell, what| observer.redo(cell, what),
    )
    .map_err(SweepError::Run)?;
    write_tables(&spec.out, &results, &plan).map_err(SweepError::Run)?;
    if plan.simulate {
        let rows = super::references::reference_rows(&plan, &spec.out).map_err(SweepError::Run)?;
        let put = super::tables::writer(&spec.out);
        put(
            super::references::REFERENCES_FILE.into(),
            serde_json::to_string_pretty(&rows).map_err(|e| SweepError::Run(e.to_string()))?,
        )
        .map_err(SweepError::Run)?;
    }
    super::report::write_report(&spec.out, &results).map_err(SweepError::Run)?;
    Ok(results)
}

/// A run rewrites the folder's results, tables and report from its own cells only, so a run
/// into a folder that holds results at table positions it does not plan (another plan's
/// models, latent sizes or seeds, or the whole plan's when this is one shard) would drop those
/// rows: refused, with what to do instead. A position it plans again under other settings (a
/// new key) is rerun, so its row is replaced, not lost.
fn refuse_to_shrink(out: &std::path::Path, plan: &SweepPlan<'_>) -> Result<(), SweepError> {
    if !out.join("results.json").exists() {
        return Ok(());
    }
    let existing = super::results::read_results(out).map_err(SweepError::Request)?;
    // A row's position: its dataset's file name and its cell (hand, model, d_z, w_KL, seed).
    let file_name = |f: &std::path::Path| {
        f.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let planned: std::collections::HashSet<(String, String)> = planned_cells(plan)
        .iter()
        .map(|(k, cell)| (file_name(&plan.datasets[*k].0), cell.id()))
        .collect();
    let dropped: Vec<&CellResult> = existing
        .iter()
        .filter(|r| !planned.contains(&(file_name(std::path::Path::new(&r.dataset)), r.cell.id())))
        .collect();
    let Some(first) = dropped.first() else {
        return Ok(());
    };
    Err(SweepError::Request(format!(
        "{} holds the results of {} cell(s) this run does not plan (of {} there; the first: {} \
         on {}): writing this run's results would drop them. Rerun with the settings that made \
         them (recorded in its {}), join slices with `synergy report DIR --merge`, or give \
         another --out",
        out.display(),
        dropped.len(),
        existing.len(),
        first.cell.id(),
        file_name(std::path::Path::new(&first.dataset)),
        super::plan::PLAN_FILE,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A metric whose library "file" hash the test chooses.
    struct FakePlugin(&'static str);

    impl Metric for FakePlugin {
        fn name(&self) -> String {
            "fake".into()
        }
        fn version(&self) -> String {
            "1".into()
        }
        fn params(&self) -> BTreeMap<String, f64> {
            BTreeMap::new()
        }
        fn tensor(
            &self,
            _: &crate::model::MetricInput<'_>,
            dz: usize,
        ) -> Result<nalgebra::DMatrix<f64>, String> {
            Ok(nalgebra::DMatrix::identity(dz, dz))
        }
        fn source_sha256(&self) -> Option<String> {
            Some(self.0.into())
        }
    }

    /// Cell keys pinned. Under numerics version 1 these were the keys of the shipped study's
    /// cells (`docs/results/study/grid/results.json`: PCA d_z 2 `b7aab6ff3370ffa3`, Original
    /// d_z 2 seed 1 `2dfce51fbb0e276f`), recomputed here from the library's study plan when the
    /// sweep and study moved into the library; version 2 added the plugin file's hash, 3 the
    /// identity goal test. A change here makes every earlier sweep cell stale and must come
    /// with a bump of `NUMERICS_VERSION` or a reason.
    #[test]
    fn cell_keys_of_the_study_plan_are_pinned() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut spec = crate::study::StudyPlan::new(PathBuf::from("study")).grid();
        spec.data = vec![root.join("data/icub.csv")];
        let loaded: Vec<(PathBuf, Dataset)> = spec
            .data
            .iter()
            .map(|f| {
                (
                    f.clone(),
                    crate::dataset::load(f, &spec.load).expect("bundled data"),
                )
            })
            .collect();
        let key_in =
            |spec: &SweepSpec, model: ModelSpec, dz: usize, seed: u64, sha: &'static str| {
                let mut metrics: BTreeMap<String, Box<dyn Metric>> = BTreeMap::new();
                metrics.insert("fake".into(), Box::new(FakePlugin(sha)));
                let plan = spec.plan(&loaded, metrics).expect("a plan");
                let cell = super::super::plan::Cell {
                    hand: "icub".into(),
                    model,
                    dz,
                    kl: 0.001,
                    seed,
                };
                super::super::plan::cell_key(&plan, &loaded[0].1, &cell)
            };
        // Judged against recorded states, as before the default moved in place: the keys of
        // the cells judged so keep their keys.
        let mut recorded = spec.clone();
        recorded.eval.goal_reference = crate::regrasp::GoalReference::Recorded;
        let key = |model, dz, seed| key_in(&recorded, model, dz, seed, "aa");
        // Last changed when the sweep's training took validation stopping and mini-batches
        // of 32 (docs/results/convergence.md): a CVAE cell trained otherwise is stale, PCA's
        // key is untouched. Before that, with data/icub.csv regenerated on the real iCub hand.
        let pinned = [
            key(ModelSpec::Pca, 2, 0),
            key(ModelSpec::Original, 2, 1),
            key(ModelSpec::Metric("fake".into()), 3, 0),
        ];
        assert_eq!(
            pinned.clone().map(|k| k[..16].to_string()),
            ["9053a411a8339e5f", "720cc3fa90ef0e57", "ce58070b9d2004d6"].map(String::from)
        );
        // The training settings as they were before give the keys they gave: the new fields
        // are not written when absent.
        let mut before = recorded.clone();
        before.train.validation = None;
        before.train.batch = None;
        assert_eq!(
            [
                key_in(&before, ModelSpec::Original, 2, 1, "aa"),
                key_in(&before, ModelSpec::Metric("fake".into()), 3, 0, "aa"),
            ]
            .map(|k| k[..16].to_string()),
            ["dbdd90bfb3271659", "6636a0d3e6f5634d"].map(String::from)
        );
        // The study's default, in place, is another key for every simulated cell (pinned too);
        // a cell that does not simulate has the same key under either reference.
        assert_eq!(
            [
                key_in(&spec, ModelSpec::Pca, 2, 0, "aa"),
                key_in(&spec, ModelSpec::Original, 2, 1, "aa"),
            ]
            .map(|k| k[..16].to_string()),
            ["917dacc4a56f48c0", "9dba93e97e01c0cb"].map(String::from)
        );
        let (mut quiet, mut quiet_recorded) = (spec.clone(), recorded.clone());
        quiet.simulate = false;
        quiet_recorded.simulate = false;
        assert_eq!(
            key_in(&quiet, ModelSpec::Original, 2, 1, "aa"),
            key_in(&quiet_recorded, ModelSpec::Original, 2, 1, "aa")
        );
        // Negative controls: another pair seed, or a rebuilt plugin (another file hash), is
        // another key; a rebuilt plugin leaves the other columns' keys alone.
        let mut other = recorded.clone();
        other.eval.seed = 1;
        assert_ne!(key_in(&other, ModelSpec::Pca, 2, 0, "aa"), pinned[0]);
        let metric = ModelSpec::Metric("fake".into());
        assert_ne!(key_in(&recorded, metric, 3, 0, "bb"), pinned[2]);
        assert_eq!(key_in(&recorded, ModelSpec::Pca, 2, 0, "bb"), pinned[0]);
        // The loss on degrees is another CVAE cell; PCA ignores the joint scale.
        let mut degrees = recorded.clone();
        degrees.train.joint_scale = crate::model::train::JointScale::Degrees;
        assert_ne!(key_in(&degrees, ModelSpec::Original, 2, 1, "aa"), pinned[1]);
        assert_eq!(key_in(&degrees, ModelSpec::Pca, 2, 0, "aa"), pinned[0]);
    }

    #[test]
    fn latent_sizes_parse_and_print() {
        assert_eq!(parse_latent_sizes("2..=4"), Ok(vec![2, 3, 4]));
        assert_eq!(parse_latent_sizes("2..4"), Ok(vec![2, 3, 4]));
        assert_eq!(parse_latent_sizes("3,5"), Ok(vec![3, 5]));
        assert_eq!(
            parse_latent_sizes("5..2"),
            Err("--dz '5..2': an empty range (it starts above its end; write 2..=5)".into())
        );
        assert_eq!(
            parse_latent_sizes("0..2"),
            Err("--dz '0..2': expected latent sizes of at least 1".into())
        );
        assert_eq!(
            parse_latent_sizes("0,3"),
            Err("--dz '0,3': expected latent sizes of at least 1".into())
        );
        assert_eq!(
            parse_latent_sizes("a"),
            Err("--dz 'a': 'a' is not a latent size".into())
        );
        assert_eq!(latent_sizes_text(&[2, 3, 4, 5, 6, 7, 8, 9]), "2..=9");
        assert_eq!(latent_sizes_text(&[3, 5]), "3,5");
        assert_eq!(latent_sizes_text(&[3]), "3");
    }
}
