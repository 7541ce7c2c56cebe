//! What the screens share: the dataset, the metric plugins and their parameters, the finished
//! runs, and the pair and path picked in the latent view. Every operation calls the library;
//! screens only read this state and ask for changes.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::DMatrix;

use crate::dataset::prepare::Prepared;
use crate::dataset::summary::Summary;
use crate::dataset::{self, Dataset, LoadOptions};
use crate::eval::paths::{Algorithm, Outcome, PathSettings};
use crate::eval::Evaluation;
use crate::model::checkpoint::TrainedModel;
use crate::model::fit::ModelKind;
use crate::model::metric::{check_tensor, MetricInput};
use crate::model::train::TrainConfig;
use crate::model::{Euclidean, Metric};
use crate::plugins::{self, Discovery, PluginMetric};
use crate::sweep::CellResult;

/// A loaded dataset with its summary.
pub struct LoadedData {
    /// The file it came from.
    pub path: PathBuf,
    /// The grasps.
    pub dataset: Arc<Dataset>,
    /// Counts and joint statistics.
    pub summary: Summary,
    /// Scaled data and distances, made when a metric first needs them.
    prepared: Option<Arc<Prepared>>,
}

impl LoadedData {
    fn new(path: PathBuf, dataset: Dataset) -> Self {
        let summary = Summary::of(&dataset);
        Self {
            path,
            dataset: Arc::new(dataset),
            summary,
            prepared: None,
        }
    }
}

/// A trained and evaluated model of this session.
pub struct Run {
    /// 1-based, in the order runs finished.
    pub id: usize,
    /// Where it was saved (manifest, weights, eval/).
    pub dir: PathBuf,
    /// `cvae` or `pca`.
    pub kind: ModelKind,
    /// The metric's name (`euclidean` or a plugin's).
    pub metric: String,
    /// The settings it was trained with.
    pub config: TrainConfig,
    /// The dataset it was trained and evaluated on.
    pub data: Arc<Dataset>,
    /// The model.
    pub model: Arc<TrainedModel>,
    /// Its evaluation (reconstruction and smoothness).
    pub evaluation: Evaluation,
    /// The dataset's latent codes μ (N × d_z).
    pub codes: DMatrix<f64>,
    /// Training and evaluation wall time.
    pub seconds: f64,
}

pub use crate::runs::run_number;

impl Run {
    /// The model column of the results tables: `pca`, `original` (no metric terms), or the
    /// metric's name.
    pub fn model_label(&self) -> String {
        match self.kind {
            ModelKind::Pca => "pca".into(),
            ModelKind::Cvae if self.config.weights.dz == 0.0 && self.config.weights.cz == 0.0 => {
                "original".into()
            }
            ModelKind::Cvae => self.metric.clone(),
        }
    }

    /// The run as a row of the results table (the shape a sweep cell has).
    pub fn as_cell(&self) -> CellResult {
        let ev = &self.evaluation;
        let mut cell = CellResult::empty(crate::sweep::Cell {
            hand: self.data.hand().id().to_string(),
            model: crate::sweep::ModelSpec::parse(&self.model_label()),
            dz: self.config.dz,
            kl: self.config.weights.kl,
            seed: self.config.seed,
        });
        cell.dataset = self.model.manifest.dataset.file.clone();
        cell.epochs_run = self.model.manifest.outcome.as_ref().map(|o| o.epochs_run);
        cell.converged = self
            .model
            .manifest
            .outcome
            .as_ref()
            .map(|o| o.stopped_early);
        cell.reconstruction_mse_deg2 = Some(ev.reconstruction.mse_deg2);
        cell.smoothness_mean = ev
            .smoothness
            .iter()
            .filter_map(|(a, s)| s.map(|s| (a.id().to_string(), s.mean)))
            .collect();
        cell.pairs = ev.settings.pairs;
        for (a, s) in &ev.summary {
            cell.unreachable.insert(a.id().into(), s.unreachable);
            cell.off_target.insert(a.id().into(), s.off_target);
            if let Some(st) = s.smoothness_on_target {
                cell.smoothness_on_target_mean
                    .insert(a.id().into(), st.mean);
            }
        }
        cell.variance_kept = ev.collapse.as_ref().map(|c| c.variance_kept);
        cell.collapsed = ev.collapse.as_ref().map(|c| c.collapsed);
        cell.silhouette_object = ev.clustering.by_object;
        cell.silhouette_grasp_type = ev.clustering.by_grasp_type;
        cell.seconds = self.seconds;
        cell
    }
}

/// The pair picked in the latent view and every algorithm's path for it.
pub struct PairChoice {
    /// Which run's codes.
    pub run: usize,
    /// Start grasp.
    pub a: usize,
    /// Goal grasp.
    pub b: usize,
    /// Each algorithm's outcome, in [`Algorithm::ALL`] order.
    pub paths: Vec<Outcome>,
}

/// A metric's G for a latent size, and what the checks say about it.
pub struct MetricPreview {
    /// Latent size.
    pub dz: usize,
    /// G, or why the metric failed.
    pub g: Result<DMatrix<f64>, String>,
    /// Eigenvalues of the symmetric part, ascending.
    pub eigenvalues: Vec<f64>,
    /// `Ok` when G is symmetric positive definite, else the reason.
    pub spd: Result<(), String>,
}

/// Every plugin's parameters at their defaults.
fn default_params(discovery: &Discovery) -> Vec<Vec<(String, f64)>> {
    discovery
        .plugins
        .iter()
        .map(|p| {
            p.params
                .iter()
                .map(|s| (s.name.to_string(), s.default))
                .collect()
        })
        .collect()
}

/// One line per problem, and a count of those the reader left out.
fn problem_lines(e: &dataset::DatasetError) -> Vec<String> {
    let mut lines: Vec<String> = e.problems.iter().map(|p| p.to_string()).collect();
    if e.omitted > 0 {
        lines.push(format!("... and {} more problems", e.omitted));
    }
    lines
}

/// A metric, a dataset and a latent size: everything G needs.
pub struct PreviewRequest {
    dataset: Arc<Dataset>,
    prepared: Arc<Prepared>,
    metric: Result<Box<dyn Metric>, String>,
    dz: usize,
}

impl PreviewRequest {
    /// Call the metric for G and check it; `cancel` stops a plugin's worker.
    pub fn compute(self, cancel: &std::sync::atomic::AtomicBool) -> MetricPreview {
        let dz = self.dz;
        let g = self.metric.and_then(|m| {
            m.tensor_cancellable(
                &MetricInput {
                    dataset: &self.dataset,
                    prepared: &self.prepared,
                },
                dz,
                cancel,
            )
        });
        let (eigenvalues, spd) = match &g {
            Ok(g) if g.shape() == (dz, dz) && g.iter().all(|v| v.is_finite()) => {
                let sym = (g + g.transpose()) * 0.5;
                let mut e: Vec<f64> = sym.symmetric_eigenvalues().iter().copied().collect();
                e.sort_by(f64::total_cmp);
                (e, check_tensor(g, dz))
            }
            Ok(g) => (Vec::new(), check_tensor(g, dz)),
            Err(e) => (Vec::new(), Err(e.clone())),
        };
        MetricPreview {
            dz,
            g,
            eigenvalues,
            spd,
        }
    }
}

/// The shared state.
pub struct Workbench {
    /// The dataset in use.
    pub data: LoadedData,
    /// How datasets are read (`--hand`, `--tolerance`, `--max-errors`), the first and later ones.
    pub load_options: LoadOptions,
    /// Problems of the last dataset that failed to load (it was not taken).
    pub load_problems: Option<(PathBuf, Vec<String>)>,
    /// Something to tell the user when the session opens (a `--data` file that failed).
    pub notice: Option<String>,
    /// Plugin folders searched first.
    pub plugin_dirs: Vec<PathBuf>,
    /// The plugins found and the libraries that failed (empty until the first discovery, which
    /// runs in the background, arrives: [`Workbench::poll_discovery`]).
    pub discovery: Discovery,
    /// The discovery still running: the session opens without waiting for plugins to be
    /// described (a library whose constructor hangs would hold the first frame for its whole
    /// time limit).
    discovering: Option<std::sync::mpsc::Receiver<Discovery>>,
    /// 0: the built-in `euclidean`; i: `discovery.plugins[i - 1]`.
    pub metric: usize,
    /// Parameter values of every plugin (NAME, value), defaults until edited.
    pub params: Vec<Vec<(String, f64)>>,
    /// Latent size shared by the metric preview and the training form.
    pub dz: usize,
    /// Finished runs.
    pub runs: Vec<Run>,
    /// The run the latent view shows (index into `runs`).
    pub current_run: Option<usize>,
    /// A sweep folder's results, when one was opened.
    pub sweep: Option<(PathBuf, Vec<CellResult>)>,
    /// The latent view's pair.
    pub pair: Option<PairChoice>,
    /// The algorithm whose path the regrasp screen uses.
    pub algorithm: Algorithm,
    /// Where runs and renders are written.
    pub out_dir: PathBuf,
    /// Path settings of the latent view.
    pub path_settings: PathSettings,
}

impl Workbench {
    /// Load `data` (or the bundled iCub dataset) and discover the plugins. When `data` fails
    /// to load, the session opens on the bundled dataset with its problems listed (see
    /// `notice`); only a bundled dataset that cannot be read is an error.
    pub fn new(
        data: Option<&Path>,
        plugin_dirs: Vec<PathBuf>,
        out_dir: PathBuf,
    ) -> Result<Self, String> {
        Self::with_options(data, plugin_dirs, out_dir, LoadOptions::default())
    }

    /// [`Self::new`] reading datasets with `options` (the bundled fallback with the defaults).
    pub fn with_options(
        data: Option<&Path>,
        plugin_dirs: Vec<PathBuf>,
        out_dir: PathBuf,
        options: LoadOptions,
    ) -> Result<Self, String> {
        let bundled = dataset::bundled(options.hand.unwrap_or(synergy_hands::Hand::default_hand()));
        let load_options = options.clone();
        let bundled_options = LoadOptions::default();
        let mut load_problems = None;
        let mut notice = None;
        let (path, ds) = match data.map(|p| (p, dataset::load(p, &options))) {
            Some((p, Ok(ds))) => (p.to_path_buf(), ds),
            Some((p, Err(e))) => {
                notice = Some(format!(
                    "{}: {} problem(s), listed on the Dataset screen; opened the bundled iCub \
                     dataset instead",
                    p.display(),
                    e.total()
                ));
                load_problems = Some((p.to_path_buf(), problem_lines(&e)));
                let ds = dataset::load(&bundled, &bundled_options).map_err(|e| e.to_string())?;
                (bundled, ds)
            }
            None => {
                let ds = dataset::load(&bundled, &bundled_options).map_err(|e| e.to_string())?;
                (bundled, ds)
            }
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let dirs = plugin_dirs.clone();
        let discovering = std::thread::Builder::new()
            .name("plugin-discovery".into())
            .spawn(move || {
                let _ = tx.send(plugins::discover(&dirs));
            })
            .is_ok()
            .then_some(rx);
        let mut wb = Self {
            data: LoadedData::new(path, ds),
            load_options,
            load_problems,
            notice,
            plugin_dirs,
            discovery: Discovery::default(),
            discovering,
            metric: 0,
            params: Vec::new(),
            dz: 3,
            runs: Vec::new(),
            current_run: None,
            sweep: None,
            pair: None,
            algorithm: Algorithm::AStar,
            out_dir,
            path_settings: PathSettings::default(),
        };
        if wb.discovering.is_none() {
            // No thread to spare: describe them here.
            wb.adopt_discovery(plugins::discover(&wb.plugin_dirs));
        }
        Ok(wb)
    }

    /// Take a discovery's plugins, with their default parameters.
    fn adopt_discovery(&mut self, found: Discovery) {
        self.discovery = found;
        self.params = default_params(&self.discovery);
        self.discovering = None;
    }

    /// Take the background discovery's plugins when they have arrived; whether they did now.
    pub fn poll_discovery(&mut self) -> bool {
        let Some(rx) = &self.discovering else {
            return false;
        };
        match rx.try_recv() {
            Ok(found) => {
                self.adopt_discovery(found);
                true
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => false,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                // The thread died (it cannot panic short of a bug): look again here.
                self.adopt_discovery(plugins::discover(&self.plugin_dirs));
                true
            }
        }
    }

    /// Whether the plugins are still being described.
    pub fn discovering(&self) -> bool {
        self.discovering.is_some()
    }

    /// Wait for the background discovery (benchmarks and tests that need the plugins at once).
    pub fn wait_for_plugins(&mut self) {
        while self.discovering() {
            if !self.poll_discovery() {
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        }
    }

    /// Take a dataset read from `path` (on a job thread: see `jobs::load_dataset`); on
    /// problems keep the current one and record them.
    pub fn adopt_dataset(
        &mut self,
        path: &Path,
        loaded: Result<Dataset, dataset::DatasetError>,
    ) -> Result<(), String> {
        match loaded {
            Ok(ds) => {
                self.data = LoadedData::new(path.to_path_buf(), ds);
                self.load_problems = None;
                Ok(())
            }
            Err(e) => {
                self.load_problems = Some((path.to_path_buf(), problem_lines(&e)));
                Err(format!(
                    "{}: {} problem(s); the dataset in use is unchanged",
                    path.display(),
                    e.total()
                ))
            }
        }
    }

    /// Look for plugins again (parameters back to their defaults); the chosen metric stays
    /// chosen when it is still there.
    pub fn reload_plugins(&mut self) -> Option<String> {
        // A reload asked for while the first discovery runs waits for it (its parameters are
        // the ones to keep).
        self.wait_for_plugins();
        let chosen = self.metric_names().get(self.metric).cloned();
        // Edited values survive a reload where the plugin still takes them (same name, in its
        // range); the others take the plugin's defaults as it now declares them, so a new
        // default shows without a restart.
        let before: Vec<(String, Vec<(String, f64)>)> = self
            .discovery
            .plugins
            .iter()
            .zip(self.params.clone())
            .map(|(p, values)| {
                let edited = values
                    .into_iter()
                    .filter(|(name, v)| {
                        p.params
                            .iter()
                            .find(|s| s.name == *name)
                            .is_none_or(|s| s.default != *v)
                    })
                    .collect();
                (p.name.clone(), edited)
            })
            .collect();
        self.discovery = plugins::discover(&self.plugin_dirs);
        self.params = default_params(&self.discovery);
        for (plugin, values) in self.discovery.plugins.iter().zip(self.params.iter_mut()) {
            let Some((_, old)) = before.iter().find(|(n, _)| *n == plugin.name) else {
                continue;
            };
            for ((name, value), spec) in values.iter_mut().zip(&plugin.params) {
                if let Some((_, v)) = old.iter().find(|(n, _)| n == name) {
                    if (spec.min..=spec.max).contains(v) {
                        *value = *v;
                    }
                }
            }
        }
        let found = chosen
            .as_ref()
            .and_then(|c| self.metric_names().iter().position(|n| n == c));
        self.metric = found.unwrap_or(0);
        // A chosen plugin that is gone is said, not silently replaced by `euclidean`.
        match (chosen, found) {
            (Some(name), None) => Some(format!(
                "the chosen metric {name} is no longer on the plugin search path: training now uses euclidean"
            )),
            _ => None,
        }
    }

    /// Make the next algorithm the one whose path Regrasp uses; it is returned.
    pub fn next_algorithm(&mut self) -> Algorithm {
        let k = Algorithm::ALL
            .iter()
            .position(|a| *a == self.algorithm)
            .unwrap_or(0);
        self.algorithm = Algorithm::ALL[(k + 1) % Algorithm::ALL.len()];
        self.algorithm
    }

    /// The metric names in menu order: `euclidean`, then the plugins.
    pub fn metric_names(&self) -> Vec<String> {
        std::iter::once("euclidean".to_string())
            .chain(self.discovery.plugins.iter().map(|p| p.name.clone()))
            .collect()
    }

    /// The chosen metric with its parameter values, ready for training.
    pub fn metric_object(&self) -> Result<Box<dyn Metric>, String> {
        if self.metric == 0 {
            return Ok(Box::new(Euclidean));
        }
        let plugin = self.discovery.plugins[self.metric - 1].clone();
        let given: Vec<String> = self.params[self.metric - 1]
            .iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        PluginMetric::new(plugin, &given).map(|m| Box::new(m) as Box<dyn Metric>)
    }

    /// Set parameter `k` of the chosen plugin from text, checked against its range.
    pub fn set_param(&mut self, k: usize, text: &str) -> Result<(), String> {
        let Some(plugin) = self.metric.checked_sub(1) else {
            return Err("the euclidean metric has no parameters".into());
        };
        let spec = &self.discovery.plugins[plugin].params[k];
        let given = [format!("{}={}", spec.name, text.trim())];
        let resolved = plugins::resolve_params(std::slice::from_ref(spec), &given)?;
        self.params[plugin][k].1 = resolved[0].1;
        Ok(())
    }

    /// What computing the chosen metric's G for the current dataset and d_z needs, owned so
    /// that it can run off the UI thread (a user's plugin may be slow).
    pub fn preview_request(&mut self) -> PreviewRequest {
        let prepared = self
            .data
            .prepared
            .get_or_insert_with(|| Arc::new(Prepared::new(&self.data.dataset)))
            .clone();
        PreviewRequest {
            dataset: self.data.dataset.clone(),
            prepared,
            metric: self.metric_object(),
            dz: self.dz,
        }
    }

    /// The run the latent view shows.
    pub fn run(&self) -> Option<&Run> {
        self.current_run.and_then(|i| self.runs.get(i))
    }

    /// Pick pair (a, b) in the current run and find every algorithm's path.
    pub fn choose_pair(&mut self, a: usize, b: usize) -> Result<(), String> {
        let i = self
            .current_run
            .ok_or("no run yet: train one on the Train screen")?;
        let run = &self.runs[i];
        let paths = crate::eval::pair_paths(
            &run.model,
            &run.data,
            &run.codes,
            (a, b),
            &self.path_settings,
        )?;
        self.pair = Some(PairChoice {
            run: i,
            a,
            b,
            paths,
        });
        Ok(())
    }

    /// The chosen algorithm's path of the chosen pair, when it reached the goal.
    pub fn chosen_path(&self) -> Option<(&PairChoice, &crate::eval::paths::Path)> {
        let pair = self.pair.as_ref()?;
        let k = Algorithm::ALL.iter().position(|a| *a == self.algorithm)?;
        match &pair.paths[k] {
            Outcome::Reached(p) => Some((pair, p)),
            Outcome::Unreachable { .. } => None,
        }
    }

    /// Open a sweep folder's results.
    pub fn open_sweep(&mut self, dir: &Path) -> Result<usize, String> {
        let results = crate::sweep::read_results(dir)?;
        let n = results.len();
        self.sweep = Some((dir.to_path_buf(), results));
        Ok(n)
    }
}
