//! Sweeps: the thesis' grid of experiments, hands × models × latent sizes × KL weights, each
//! cell trained, evaluated and written to its own folder.
//!
//! Cells run in parallel on worker threads (each training on its own single thread). A cell
//! is finished once its `cell.json` says so; that file is written last and atomically, so a
//! sweep stopped at any point resumes by skipping finished cells, and re-runs failed or
//! half-done ones. A failing cell records its error and the sweep goes on.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::eval::paths::Algorithm;
use crate::eval::{evaluate, EvalSettings};
use crate::model::fit::{fit, ModelKind};
use crate::model::train::{StopHandle, TrainConfig};
use crate::model::{Euclidean, LossWeights, Metric};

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

/// A value over a cell's training seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverSeeds {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one seed).
    pub std: f64,
    /// Seeds with a value.
    pub n: usize,
}

impl OverSeeds {
    /// The statistics of `values`; `None` when empty.
    pub fn of(values: &[f64]) -> Option<Self> {
        crate::eval::Stats::of(values).map(|s| Self {
            mean: s.mean,
            std: s.std,
            n: s.count,
        })
    }

    /// "12.34" for one seed, "12.34 ± 0.56" for several.
    pub fn text(&self) -> String {
        let num = |x: f64| {
            if x.fract() == 0.0 && x.abs() < 100.0 {
                format!("{x}")
            } else {
                format!("{x:.2}")
            }
        };
        if self.n > 1 {
            format!("{} ± {}", num(self.mean), num(self.std))
        } else {
            num(self.mean)
        }
    }
}

/// `value` over the seeds of the cell (hand, model, dz, kl).
pub fn over_seeds(
    results: &[CellResult],
    (hand, model, dz, kl): (&str, &ModelSpec, usize, f64),
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> Option<OverSeeds> {
    let values: Vec<f64> = results
        .iter()
        .filter(|r| r.cell.same_but_seed(hand, model, dz, kl))
        .filter_map(value)
        .collect();
    OverSeeds::of(&values)
}

/// What a finished (or failed) cell recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// The cell.
    pub cell: Cell,
    /// `None` when it succeeded, else the error.
    pub error: Option<String>,
    /// The cell's key ([`cell_key`]).
    #[serde(default)]
    pub key: String,
    /// The dataset file it was trained and evaluated on.
    #[serde(default)]
    pub dataset: String,
    /// Reconstruction MSE, degrees².
    pub reconstruction_mse_deg2: Option<f64>,
    /// Mean accumulated smoothness per algorithm (degrees), over the pairs it reached.
    pub smoothness_mean: BTreeMap<String, f64>,
    /// Share of the evaluated pairs whose decoded interpolation path succeeds in simulation
    /// (percent), when the sweep simulates.
    #[serde(default)]
    pub simulation_success_pct: Option<f64>,
    /// Pairs evaluated.
    #[serde(default)]
    pub pairs: usize,
    /// Per algorithm: pairs it could not reach (left out of its means).
    #[serde(default)]
    pub unreachable: BTreeMap<String, usize>,
    /// Per algorithm: reached pairs whose decoded ends miss the recorded grasps by more than
    /// the goal tolerance.
    #[serde(default)]
    pub off_target: BTreeMap<String, usize>,
    /// Per algorithm: mean accumulated smoothness over on-target pairs only (what rankings
    /// use).
    #[serde(default)]
    pub smoothness_on_target_mean: BTreeMap<String, f64>,
    /// Per algorithm: mean end-to-end smoothness (recorded start → path → recorded goal).
    #[serde(default)]
    pub end_to_end_mean: BTreeMap<String, f64>,
    /// Share of the within-object variance decode(μ, c) keeps (CVAE cells).
    #[serde(default)]
    pub variance_kept: Option<f64>,
    /// Whether the model is flagged as collapsed (CVAE cells).
    #[serde(default)]
    pub collapsed: Option<bool>,
    /// Simulated regrasps of the interpolation paths: successes and failures by reason, when
    /// the sweep simulates.
    #[serde(default)]
    pub simulation: Option<SimulationTally>,
    /// The same for the geodesic paths.
    #[serde(default)]
    pub geodesic_simulation: Option<SimulationTally>,
    /// Silhouette of μ by object.
    #[serde(default)]
    pub silhouette_object: Option<f64>,
    /// Silhouette of μ by grasp type.
    #[serde(default)]
    pub silhouette_grasp_type: Option<f64>,
    /// Epochs the CVAE trained (CVAE cells).
    #[serde(default)]
    pub epochs_run: Option<usize>,
    /// Whether its training converged, i.e. stopped on a loss plateau before the epoch cap
    /// (CVAE cells).
    #[serde(default)]
    pub converged: Option<bool>,
    /// Why and how the metric's G was projected to a positive definite one, if it was (the
    /// model then trained with a G the metric did not give).
    #[serde(default)]
    pub metric_projection: Option<String>,
    /// Seconds the cell took.
    pub seconds: f64,
}

impl CellResult {
    /// A result with no numbers yet (for failures and runs outside sweeps).
    pub fn empty(cell: Cell) -> Self {
        Self {
            cell,
            error: None,
            key: String::new(),
            dataset: String::new(),
            reconstruction_mse_deg2: None,
            smoothness_mean: BTreeMap::new(),
            simulation_success_pct: None,
            pairs: 0,
            unreachable: BTreeMap::new(),
            off_target: BTreeMap::new(),
            smoothness_on_target_mean: BTreeMap::new(),
            end_to_end_mean: BTreeMap::new(),
            variance_kept: None,
            collapsed: None,
            simulation: None,
            geodesic_simulation: None,
            silhouette_object: None,
            silhouette_grasp_type: None,
            epochs_run: None,
            converged: None,
            metric_projection: None,
            seconds: 0.0,
        }
    }
}

/// A cell's simulated regrasps.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimulationTally {
    /// Pairs replayed (unreachable ones included, as failures).
    pub pairs: usize,
    /// Successful regrasps.
    pub successes: usize,
    /// Failures by reason (`goal-missed`, `contact-lost`, …).
    pub failures: BTreeMap<String, usize>,
}

impl SimulationTally {
    /// Successes as a percentage of the pairs (0 with none).
    pub fn percent(&self) -> f64 {
        100.0 * self.successes as f64 / self.pairs.max(1) as f64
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

/// The file that marks a cell finished.
pub const CELL_FILE: &str = "cell.json";

/// A finished cell's result, if its folder has one that succeeded under `key`.
pub fn finished(dir: &Path, key: &str) -> Option<CellResult> {
    let text = std::fs::read_to_string(dir.join(CELL_FILE)).ok()?;
    serde_json::from_str::<CellResult>(&text)
        .ok()
        .filter(|r| r.error.is_none() && r.key == key)
}

fn run_cell(
    plan: &SweepPlan<'_>,
    file: &Path,
    ds: &Dataset,
    cell: &Cell,
    dir: &Path,
) -> Result<CellResult, String> {
    let started = Instant::now();
    let mut config = plan.train.clone();
    config.dz = cell.dz;
    config.seed = cell.seed;
    let (kind, metric, weights): (ModelKind, &dyn Metric, LossWeights) = match &cell.model {
        ModelSpec::Pca => (ModelKind::Pca, &Euclidean, config.weights),
        ModelSpec::Original => (
            ModelKind::Cvae,
            &Euclidean,
            LossWeights {
                kl: cell.kl,
                dz: 0.0,
                cz: 0.0,
            },
        ),
        ModelSpec::Metric(name) => {
            let m = plan
                .metrics
                .get(name)
                .ok_or_else(|| format!("metric '{name}' was not found"))?;
            let (dz, cz) = plan.metric_weights;
            (
                ModelKind::Cvae,
                m.as_ref(),
                LossWeights {
                    kl: cell.kl,
                    dz,
                    cz,
                },
            )
        }
    };
    config.weights = weights;
    let mut model = fit(
        ds,
        file,
        kind,
        &config,
        metric,
        false,
        &mut |_| {},
        &StopHandle::default(),
    )
    .map_err(|e| e.to_string())?;
    crate::folder::replace_folder(&dir.join("model"), |stage| model.save(stage))?;
    crate::folder::fault_point("sweep-cell-model");
    let ev = evaluate(&model, ds, &plan.eval)?;
    let eval_json = serde_json::to_string_pretty(&ev).map_err(|e| e.to_string())?;
    crate::dataset::write_atomically(&dir.join("evaluation.json"), eval_json.as_bytes())
        .map_err(|e| e.to_string())?;
    // Table 5.1 replays the interpolation paths; the geodesic's are replayed beside them.
    let simulate = |algorithm: Algorithm| -> Result<Option<SimulationTally>, String> {
        if !plan.simulate || !plan.eval.algorithms.contains(&algorithm) {
            return Ok(None);
        }
        let pairs =
            crate::dataset::prepare::draw_pairs(ds.labels(), plan.eval.pairs, plan.eval.seed);
        let runs = crate::eval::simulate_paths(
            &model,
            ds,
            algorithm,
            &plan.eval.paths,
            &pairs,
            plan.eval.tolerance_deg,
        )?;
        let mut tally = SimulationTally {
            pairs: runs.len(),
            ..Default::default()
        };
        for r in &runs {
            if r.success() {
                tally.successes += 1;
            } else {
                *tally.failures.entry(r.reason().to_string()).or_default() += 1;
            }
        }
        Ok(Some(tally))
    };
    let simulation = simulate(Algorithm::Interpolation)?;
    let geodesic_simulation = simulate(Algorithm::Geodesic)?;
    let simulation_success_pct = simulation
        .as_ref()
        .map(|t| 100.0 * t.successes as f64 / t.pairs.max(1) as f64);
    let per_alg = |f: &dyn Fn(&crate::eval::AlgorithmSummary) -> Option<f64>| {
        ev.summary
            .iter()
            .filter_map(|(a, s)| f(s).map(|v| (a.id().to_string(), v)))
            .collect::<BTreeMap<String, f64>>()
    };
    let count = |f: &dyn Fn(&crate::eval::AlgorithmSummary) -> usize| {
        ev.summary
            .iter()
            .map(|(a, s)| (a.id().to_string(), f(s)))
            .collect::<BTreeMap<String, usize>>()
    };
    let smoothness_mean = ev
        .smoothness
        .iter()
        .filter_map(|(a, s)| s.map(|s| (a.id().to_string(), s.mean)))
        .collect();
    Ok(CellResult {
        cell: cell.clone(),
        error: None,
        key: String::new(),
        dataset: String::new(),
        reconstruction_mse_deg2: Some(ev.reconstruction.mse_deg2),
        smoothness_mean,
        simulation_success_pct,
        pairs: plan.eval.pairs,
        unreachable: count(&|s| s.unreachable),
        off_target: count(&|s| s.off_target),
        smoothness_on_target_mean: per_alg(&|s| s.smoothness_on_target.map(|s| s.mean)),
        end_to_end_mean: per_alg(&|s| s.end_to_end.map(|s| s.mean)),
        variance_kept: ev.collapse.as_ref().map(|c| c.variance_kept),
        collapsed: ev.collapse.as_ref().map(|c| c.collapsed),
        simulation,
        geodesic_simulation,
        silhouette_object: ev.clustering.by_object,
        silhouette_grasp_type: ev.clustering.by_grasp_type,
        epochs_run: model.manifest.outcome.as_ref().map(|o| o.epochs_run),
        converged: model.manifest.outcome.as_ref().map(|o| o.stopped_early),
        metric_projection: model
            .manifest
            .metric
            .as_ref()
            .and_then(|m| m.projection.clone()),
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Run every unfinished cell of the plan into `out/cells/<id>/`; `on_cell` hears about each
/// cell as it ends (index, total, result, skipped). Returns every cell's result in order.
pub fn run(
    plan: &SweepPlan<'_>,
    out: &Path,
    on_cell: &(dyn Fn(usize, usize, &CellResult, bool) + Sync),
) -> Result<Vec<CellResult>, String> {
    // One sweep per folder at a time, for the whole run.
    let _lock = crate::folder::FolderLock::acquire(out)?;
    let cells = planned_cells(plan);
    let total = cells.len();
    std::fs::create_dir_all(out.join("cells"))
        .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let results: Mutex<Vec<Option<CellResult>>> = Mutex::new(vec![None; total]);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..plan.jobs.max(1) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some((k, cell)) = cells.get(i) else { break };
                let (file, ds) = &plan.datasets[*k];
                let key = cell_key(plan, ds, cell);
                let dir = out.join("cells").join(cell_folder(cell, &key));
                let (result, skipped) = match finished(&dir, &key) {
                    Some(r) => (r, true),
                    None => {
                        let mut r =
                            run_cell(plan, file, ds, cell, &dir).unwrap_or_else(|e| CellResult {
                                cell: cell.clone(),
                                error: Some(e),
                                reconstruction_mse_deg2: None,
                                seconds: 0.0,
                                ..CellResult::empty(cell.clone())
                            });
                        r.key = key;
                        r.dataset = file.display().to_string();
                        let _ = std::fs::create_dir_all(&dir);
                        if let Ok(text) = serde_json::to_string_pretty(&r) {
                            let _ = crate::dataset::write_atomically(
                                &dir.join(CELL_FILE),
                                text.as_bytes(),
                            );
                        }
                        (r, false)
                    }
                };
                let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                on_cell(n, total, &result, skipped);
                if let Ok(mut list) = results.lock() {
                    list[i] = Some(result);
                }
            });
        }
    });
    let list = results
        .into_inner()
        .map_err(|_| "a sweep worker panicked".to_string())?;
    Ok(list.into_iter().flatten().collect())
}

/// The results table: one row per cell.
pub fn results_csv(results: &[CellResult]) -> String {
    let mut s = String::from(
        "hand,dataset,model,dz,kl,seed,status,epochs_run,converged,reconstruction_mse_deg2,variance_kept,collapsed,silhouette_object,silhouette_grasp_type,pairs",
    );
    for prefix in [
        "smoothness",
        "smoothness_on_target",
        "end_to_end",
        "unreachable",
        "off_target",
    ] {
        for a in Algorithm::ALL {
            s.push_str(&format!(",{prefix}_{}", a.id()));
        }
    }
    s.push_str(",simulation_success_pct,simulation_successes,simulation_failures,geodesic_simulation_successes,geodesic_simulation_failures,seconds,error\n");
    let opt = |v: Option<String>| v.unwrap_or_default();
    for r in results {
        let c = &r.cell;
        let status = if r.error.is_some() { "failed" } else { "done" };
        s.push_str(&format!(
            "{},{},{},{},{},{},{status},{},{},{},{},{},{},{},{}",
            c.hand,
            r.dataset.replace([',', '\n'], ";"),
            c.model.id(),
            c.dz,
            c.kl,
            c.seed,
            opt(r.epochs_run.map(|v| v.to_string())),
            opt(r.converged.map(|v| v.to_string())),
            opt(r.reconstruction_mse_deg2.map(|v| v.to_string())),
            opt(r.variance_kept.map(|v| v.to_string())),
            opt(r.collapsed.map(|v| v.to_string())),
            opt(r.silhouette_object.map(|v| v.to_string())),
            opt(r.silhouette_grasp_type.map(|v| v.to_string())),
            r.pairs
        ));
        for map in [
            &r.smoothness_mean,
            &r.smoothness_on_target_mean,
            &r.end_to_end_mean,
        ] {
            for a in Algorithm::ALL {
                s.push(',');
                if let Some(v) = map.get(a.id()) {
                    s.push_str(&v.to_string());
                }
            }
        }
        for map in [&r.unreachable, &r.off_target] {
            for a in Algorithm::ALL {
                s.push(',');
                if let Some(v) = map.get(a.id()) {
                    s.push_str(&v.to_string());
                }
            }
        }
        let err = r.error.as_deref().unwrap_or("").replace([',', '\n'], ";");
        let sim = opt(r.simulation_success_pct.map(|v| v.to_string()));
        let tally = |t: &Option<SimulationTally>| match t {
            Some(t) => format!(
                "{},{}",
                t.successes,
                t.failures
                    .iter()
                    .map(|(k, v)| format!("{v} {k}"))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
            None => ",".to_string(),
        };
        s.push_str(&format!(
            ",{sim},{},{},{:.3},{err}\n",
            tally(&r.simulation),
            tally(&r.geodesic_simulation),
            r.seconds
        ));
    }
    s
}

/// Reads one number of a cell's result (a figure's y value).
type CellValue = Box<dyn Fn(&CellResult) -> Option<f64>>;

/// The model columns and latent sizes of one hand's cells, in first-seen and ascending order.
pub fn grid_of<'r>(results: &'r [CellResult], hand: &str) -> (Vec<&'r ModelSpec>, Vec<usize>) {
    let mut models: Vec<&ModelSpec> = Vec::new();
    let mut dzs: Vec<usize> = Vec::new();
    for r in results.iter().filter(|r| r.cell.hand == hand) {
        if !models.contains(&&r.cell.model) {
            models.push(&r.cell.model);
        }
        if !dzs.contains(&r.cell.dz) {
            dzs.push(r.cell.dz);
        }
    }
    dzs.sort_unstable();
    (models, dzs)
}

/// `value` of `model` against d_z as a plotted line: the mean over seeds, with the standard
/// deviation as error bars.
fn series_over_seeds(
    results: &[CellResult],
    (hand, model, kl): (&str, &ModelSpec, f64),
    dzs: &[usize],
    name: String,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> crate::plot::Series {
    let stats: Vec<(f64, Option<OverSeeds>)> = dzs
        .iter()
        .map(|&dz| (dz as f64, over_seeds(results, (hand, model, dz, kl), value)))
        .collect();
    crate::plot::Series {
        name,
        points: stats.iter().map(|(x, s)| (*x, s.map(|s| s.mean))).collect(),
        spread: stats
            .iter()
            .map(|(_, s)| s.filter(|s| s.n > 1).map(|s| s.std))
            .collect(),
    }
}

/// One line per model (value against d_z) for one hand and KL weight.
pub fn figure_series(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> Vec<crate::plot::Series> {
    let (models, dzs) = grid_of(results, hand);
    models
        .into_iter()
        .map(|m| series_over_seeds(results, (hand, m, kl), &dzs, m.id().to_string(), value))
        .collect()
}

/// A figure as text cells: the header (`dz`, then the models) and one row per d_z, each
/// cell "mean ± std" over seeds (just the value for one seed, "—" for none).
pub fn figure_cells(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> (Vec<String>, Vec<Vec<String>>) {
    let (models, dzs) = grid_of(results, hand);
    let header = std::iter::once("dz".to_string())
        .chain(models.iter().map(|m| m.id().to_string()))
        .collect();
    let rows = dzs
        .iter()
        .map(|&dz| {
            std::iter::once(dz.to_string())
                .chain(models.iter().map(|m| {
                    over_seeds(results, (hand, m, dz, kl), value).map_or("—".into(), |v| v.text())
                }))
                .collect()
        })
        .collect();
    (header, rows)
}

/// A figure as a Markdown table.
fn figure_markdown(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> String {
    let (header, rows) = figure_cells(results, hand, kl, value);
    let mut md = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        md.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    md
}

/// Unreachable and off-target pairs of `alg` summed over one model's cells of a hand and KL
/// weight, for legends: "12 unreachable, 30 off target of 240 pairs".
fn left_out_note(
    results: &[CellResult],
    hand: &str,
    model: &ModelSpec,
    kl: f64,
    alg: &str,
) -> String {
    let mine: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.cell.hand == hand && &r.cell.model == model)
        .filter(|r| r.cell.kl == kl || *model == ModelSpec::Pca)
        .collect();
    let sum = |f: &dyn Fn(&CellResult) -> usize| mine.iter().map(|r| f(r)).sum::<usize>();
    let u = sum(&|r| r.unreachable.get(alg).copied().unwrap_or(0));
    let o = sum(&|r| r.off_target.get(alg).copied().unwrap_or(0));
    let n = sum(&|r| r.pairs);
    format!("{u} unreachable, {o} off target of {n} pairs")
}

/// Width and height of the report's plots, in pixels.
const PLOT_SIZE: (u32, u32) = (960, 540);

/// A figure's image and its legend in words, or why there is no image.
fn figure_image(
    png: &str,
    what: &str,
    series: &[crate::plot::Series],
    plotted: Result<(), String>,
) -> String {
    match plotted {
        Ok(()) => format!(
            "![{what}]({png})\n\nLegend: {}.\n\n",
            crate::plot::legend(series)
        ),
        Err(e) => format!("(No plot: {e}.)\n\n"),
    }
}

/// Write `report.md` (tables and plots of every figure) and the plots into `out`; returns
/// the Markdown text.
pub fn write_report(out: &Path, results: &[CellResult]) -> Result<String, String> {
    let mut hands: Vec<&str> = Vec::new();
    let mut kls: Vec<f64> = Vec::new();
    for r in results {
        if !hands.contains(&r.cell.hand.as_str()) {
            hands.push(&r.cell.hand);
        }
        if r.cell.model != ModelSpec::Pca && !kls.contains(&r.cell.kl) {
            kls.push(r.cell.kl);
        }
    }
    if kls.is_empty() {
        kls.extend(results.first().map(|r| r.cell.kl));
    }
    let failed: Vec<&CellResult> = results.iter().filter(|r| r.error.is_some()).collect();
    let mut md = String::from("# Sweep report\n\n");
    md.push_str(&format!(
        "{} cells, {} failed. Reconstruction error is the MSE in degrees² over the dataset; smoothness is the mean accumulated smoothness (degrees) over the evaluated pairs.\n\n",
        results.len(),
        failed.len()
    ));
    let mut figure = 0;
    for hand in &hands {
        for &kl in &kls {
            // (file stem, what it shows, y axis name with unit, the value per cell)
            let mut charts: Vec<(String, String, String, CellValue)> = vec![(
                "reconstruction".into(),
                "reconstruction MSE (deg²)".into(),
                "reconstruction MSE (deg²)".into(),
                Box::new(|r: &CellResult| r.reconstruction_mse_deg2),
            )];
            if results.iter().any(|r| r.simulation_success_pct.is_some()) {
                charts.push((
                    "simulation".into(),
                    "regrasp success in simulation, interpolation (%)".into(),
                    "simulated regrasp success (%)".into(),
                    Box::new(|r: &CellResult| r.simulation_success_pct),
                ));
            }
            if results.iter().any(|r| r.geodesic_simulation.is_some()) {
                charts.push((
                    "simulation_geodesic".into(),
                    "regrasp success in simulation, geodesic (%)".into(),
                    "simulated regrasp success (%)".into(),
                    Box::new(|r: &CellResult| {
                        r.geodesic_simulation.as_ref().map(SimulationTally::percent)
                    }),
                ));
            }
            if results.iter().any(|r| r.variance_kept.is_some()) {
                charts.push((
                    "variance_kept".into(),
                    format!(
                        "within-object variance kept by decode(μ, c) (%; below {:.0} % is collapsed)",
                        100.0 * crate::model::collapse::COLLAPSE_THRESHOLD
                    ),
                    "within-object variance kept (%)".into(),
                    Box::new(|r: &CellResult| r.variance_kept.map(|v| 100.0 * v)),
                ));
            }
            charts.push((
                "silhouette_object".into(),
                "silhouette of μ by object (1 = tight separate groups, 0 = none)".into(),
                "silhouette by object (-1..1)".into(),
                Box::new(|r: &CellResult| r.silhouette_object),
            ));
            charts.push((
                "silhouette_grasp_type".into(),
                "silhouette of μ by grasp type".into(),
                "silhouette by grasp type (-1..1)".into(),
                Box::new(|r: &CellResult| r.silhouette_grasp_type),
            ));
            for a in Algorithm::ALL {
                let id = a.id().to_string();
                let on = id.clone();
                let left = id.clone();
                charts.push((
                    format!("smoothness_{id}"),
                    format!("accumulated smoothness, {id}, every reached pair (deg)"),
                    "accumulated smoothness (deg)".into(),
                    Box::new(move |r: &CellResult| r.smoothness_mean.get(&id).copied()),
                ));
                charts.push((
                    format!("smoothness_on_target_{on}"),
                    format!("accumulated smoothness, {on}, on-target pairs only (deg)"),
                    "accumulated smoothness (deg)".into(),
                    Box::new(move |r: &CellResult| r.smoothness_on_target_mean.get(&on).copied()),
                ));
                charts.push((
                    format!("left_out_{left}"),
                    format!(
                        "pairs left out of the on-target mean, {left} (unreachable + off target)"
                    ),
                    "pairs left out (count)".into(),
                    Box::new(move |r: &CellResult| {
                        let u = r.unreachable.get(&left)?;
                        let o = r.off_target.get(&left)?;
                        Some((u + o) as f64)
                    }),
                ));
            }
            for (stem, what, y_label, value) in &charts {
                figure += 1;
                let mut series = figure_series(results, hand, kl, value.as_ref());
                // Smoothness means leave pairs out: say how many beside each model.
                if let Some(alg) = stem.strip_prefix("smoothness_") {
                    let alg = alg.strip_prefix("on_target_").unwrap_or(alg);
                    let (models, _) = grid_of(results, hand);
                    for (s, m) in series.iter_mut().zip(models) {
                        s.name =
                            format!("{} ({})", s.name, left_out_note(results, hand, m, kl, alg));
                    }
                }
                let png = format!("{stem}_{hand}_kl{kl}.png");
                let title = format!("{hand}, w_KL {kl}: {what}");
                let chart = crate::plot::Chart {
                    title: &title,
                    x_label: "latent size d_z",
                    y_label,
                    series: &series,
                    log_y: false,
                };
                let plotted =
                    crate::plot::line_plot(&out.join(&png), &chart, PLOT_SIZE.0, PLOT_SIZE.1);
                md.push_str(&format!(
                    "## Figure {figure}: {hand}, {what} against d_z (KL weight {kl})\n\n"
                ));
                md.push_str(&figure_image(&png, what, &series, plotted));
                md.push_str(&figure_markdown(results, hand, kl, value.as_ref()));
                md.push('\n');
            }
        }
    }
    // Accumulated smoothness in each model: one line per algorithm (thesis §5.2.1).
    for hand in &hands {
        for &kl in &kls {
            let (models, _) = grid_of(results, hand);
            for m in models {
                figure += 1;
                let (_, dzs) = grid_of(results, hand);
                let series: Vec<crate::plot::Series> = Algorithm::ALL
                    .iter()
                    .map(|a| {
                        let id = a.id();
                        series_over_seeds(
                            results,
                            (hand, m, kl),
                            &dzs,
                            format!("{id} ({})", left_out_note(results, hand, m, kl, id)),
                            &|r| r.smoothness_mean.get(id).copied(),
                        )
                    })
                    .collect();
                let png = format!("model_{}_{hand}_kl{kl}.png", m.id());
                md.push_str(&format!("## Figure {figure}: {hand}, accumulated smoothness in the {} model against d_z (KL weight {kl})\n\n", m.id()));
                let what = format!("accumulated smoothness in the {} model", m.id());
                let title = format!("{hand}, w_KL {kl}: {what}, per path algorithm");
                let chart = crate::plot::Chart {
                    title: &title,
                    x_label: "latent size d_z",
                    y_label: "accumulated smoothness (deg)",
                    series: &series,
                    log_y: false,
                };
                let plotted =
                    crate::plot::line_plot(&out.join(&png), &chart, PLOT_SIZE.0, PLOT_SIZE.1);
                md.push_str(&figure_image(&png, &what, &series, plotted));
            }
        }
    }
    md.push_str(&collapse_section(results));
    md.push_str(&simulation_section(results));
    md.push_str(&geodesic_section(results));
    if !failed.is_empty() {
        md.push_str("## Failed cells\n\n");
        for r in failed {
            md.push_str(&format!(
                "- `{}`: {}\n",
                cell_folder(&r.cell, &r.key),
                r.error.as_deref().unwrap_or("")
            ));
        }
    }
    crate::dataset::write_atomically(&out.join("report.md"), md.as_bytes())
        .map_err(|e| format!("cannot write report.md: {e}"))?;
    Ok(md)
}

/// The cells flagged as collapsed, in words.
fn collapse_section(results: &[CellResult]) -> String {
    let flagged: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.collapsed == Some(true))
        .collect();
    let diagnosed = results.iter().filter(|r| r.collapsed.is_some()).count();
    let mut md = format!(
        "## Collapse diagnostics\n\n{} of {diagnosed} CVAE cells are collapsed: decode(μ, c) keeps less than {:.0} % of the data's within-object variance, so their paths barely move and their smoothness is not comparable.\n\n",
        flagged.len(),
        100.0 * crate::model::collapse::COLLAPSE_THRESHOLD
    );
    for r in flagged {
        md.push_str(&format!(
            "- `{}`: keeps {:.1} %\n",
            cell_folder(&r.cell, &r.key),
            100.0 * r.variance_kept.unwrap_or(0.0)
        ));
    }
    md.push('\n');
    let projected: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.metric_projection.is_some())
        .collect();
    if !projected.is_empty() {
        md.push_str(&format!(
            "{} cells trained with a projected G: their metric's G was not positive definite, so the model used the nearest positive definite matrix instead of what the metric gave.\n\n",
            projected.len()
        ));
        for r in projected {
            md.push_str(&format!(
                "- `{}`: {}\n",
                cell_folder(&r.cell, &r.key),
                r.metric_projection.as_deref().unwrap_or("")
            ));
        }
        md.push('\n');
    }
    md
}

/// Table 5.1: simulated regrasp successes per cell with Wilson 95 % intervals and Fisher's
/// exact test against the Original model of the same hand, d_z and KL weight.
fn simulation_section(results: &[CellResult]) -> String {
    use crate::eval::stats::{fisher_exact_two_sided, wilson_interval};
    let simulated: Vec<&CellResult> = results.iter().filter(|r| r.simulation.is_some()).collect();
    if simulated.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Table 5.1: regrasp success in simulation (decoded interpolation paths)\n\nSuccess = at least two fingers on the object at every step, held at the end, and the executed final posture within the goal tolerance of the goal grasp. p: Fisher's exact test (two-sided) against the Original model of the same hand, d_z and KL weight.\n\n| hand | model | d_z | KL | success | 95 % CI | p vs original | failures |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in &simulated {
        let Some(t) = &r.simulation else { continue };
        let (lo, hi) = wilson_interval(t.successes, t.pairs);
        let original = simulated.iter().find(|o| {
            o.cell.model == ModelSpec::Original
                && o.cell.hand == r.cell.hand
                && o.cell.dz == r.cell.dz
                && o.cell.kl == r.cell.kl
        });
        let p = match (original.and_then(|o| o.simulation.as_ref()), &r.cell.model) {
            (_, ModelSpec::Original) | (None, _) => "—".to_string(),
            (Some(o), _) => format!(
                "{:.3}",
                fisher_exact_two_sided(
                    t.successes,
                    t.pairs - t.successes,
                    o.successes,
                    o.pairs - o.successes
                )
            ),
        };
        let failures: Vec<String> = t.failures.iter().map(|(k, v)| format!("{v} {k}")).collect();
        md.push_str(&format!(
            "| {} | {} | {} | {} | {}/{} | {:.0}–{:.0} % | {p} | {} |\n",
            r.cell.hand,
            r.cell.model.id(),
            r.cell.dz,
            r.cell.kl,
            t.successes,
            t.pairs,
            100.0 * lo,
            100.0 * hi,
            failures.join(", ")
        ));
    }
    md.push('\n');
    md
}

/// The geodesic beside interpolation and A*: per hand, model, d_z and KL weight, the mean
/// smoothness over seeds and the simulated successes summed over seeds.
fn geodesic_section(results: &[CellResult]) -> String {
    let geo = Algorithm::Geodesic.id();
    let done: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.smoothness_mean.contains_key(geo))
        .collect();
    if done.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Geodesic paths against interpolation and A*\n\nMean accumulated smoothness (degrees, over the evaluated pairs, then the mean over seeds) and simulated regrasp successes (summed over seeds). The geodesic starts on interpolation's line and only lowers its decoded curve energy.\n\n| hand | model | d_z | KL | seeds | interpolation | geodesic | A* | geodesic ≤ interpolation | success interpolation | success geodesic |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut seen: Vec<(&str, &ModelSpec, usize, f64)> = Vec::new();
    for r in &done {
        let c = &r.cell;
        let group = (c.hand.as_str(), &c.model, c.dz, c.kl);
        if seen.contains(&group) {
            continue;
        }
        seen.push(group);
        let mine: Vec<&&CellResult> = done
            .iter()
            .filter(|o| o.cell.same_but_seed(group.0, group.1, group.2, group.3))
            .collect();
        let mean = |id: &str| {
            OverSeeds::of(
                &mine
                    .iter()
                    .filter_map(|o| o.smoothness_mean.get(id).copied())
                    .collect::<Vec<_>>(),
            )
            .map(|v| v.mean)
        };
        let cell = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.1}"));
        let (interp, geodesic) = (mean(Algorithm::Interpolation.id()), mean(geo));
        let sum = |f: &dyn Fn(&CellResult) -> Option<&SimulationTally>| {
            let t: Vec<&SimulationTally> = mine.iter().filter_map(|o| f(o)).collect();
            if t.is_empty() {
                "—".to_string()
            } else {
                format!(
                    "{}/{}",
                    t.iter().map(|t| t.successes).sum::<usize>(),
                    t.iter().map(|t| t.pairs).sum::<usize>()
                )
            }
        };
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.hand,
            c.model.id(),
            c.dz,
            c.kl,
            mine.len(),
            cell(interp),
            cell(geodesic),
            cell(mean(Algorithm::AStar.id())),
            match (interp, geodesic) {
                (Some(i), Some(g)) if g <= i + 1e-9 => "yes",
                (Some(_), Some(_)) => "**no**",
                _ => "—",
            },
            sum(&|o| o.simulation.as_ref()),
            sum(&|o| o.geodesic_simulation.as_ref()),
        ));
    }
    md.push('\n');
    md
}

/// The results a sweep folder holds (its `results.json`).
pub fn read_results(out: &Path) -> Result<Vec<CellResult>, String> {
    let path = out.join("results.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("{}: cannot read the sweep results: {e}", path.display()))?;
    serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a sweep results file: {e}", path.display()))
}

/// A figure-style table for one hand and KL weight: rows d_z, columns models, cells the mean
/// of `value` over training seeds; with several seeds each model also has a `<model>_std`
/// column (sample standard deviation).
pub fn figure_csv(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> String {
    let (models, dzs) = grid_of(results, hand);
    let grid: Vec<Vec<Option<OverSeeds>>> = dzs
        .iter()
        .map(|&dz| {
            models
                .iter()
                .map(|m| over_seeds(results, (hand, m, dz, kl), value))
                .collect()
        })
        .collect();
    let seeded = grid.iter().flatten().flatten().any(|v| v.n > 1);
    let mut s = String::from("dz");
    for m in &models {
        s.push(',');
        s.push_str(m.id());
        if seeded {
            s.push_str(&format!(",{}_std", m.id()));
        }
    }
    s.push('\n');
    for (dz, row) in dzs.iter().zip(&grid) {
        s.push_str(&dz.to_string());
        for v in row {
            s.push(',');
            if let Some(v) = v {
                s.push_str(&format!("{}", v.mean));
            }
            if seeded {
                s.push(',');
                if let Some(v) = v {
                    s.push_str(&format!("{}", v.std));
                }
            }
        }
        s.push('\n');
    }
    s
}
