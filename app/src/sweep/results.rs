//! What a sweep's cells recorded ([`CellResult`]), how a finished cell is recognised, and the
//! results table.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::plan::{Cell, ModelSpec};
use crate::eval::paths::Algorithm;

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
    /// With a held-out split: the reconstruction MSE (degrees²) on the grasps trained on and on
    /// the held-out ones; their difference is the cell's generalisation gap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split_reconstruction_mse_deg2: Option<SplitReconstruction>,
    /// With a held-out split: each held-out grasp's reconstruction error (degrees²), in the
    /// split's order, for paired comparisons on the same grasps.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub held_out_errors_deg2: Vec<f64>,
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
    /// Per algorithm: each test pair's smoothness figures, in the sweep's pair order, for the
    /// paired comparisons between cells on the same pairs.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub per_pair: BTreeMap<String, PairSeries>,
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
    /// Every file the finished cell wrote (path relative to its folder): checked before the
    /// cell is reused, so a truncated or edited file makes the cell run again. Kept in
    /// `cell.json` only, not in the sweep's `results.json`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub files: BTreeMap<String, FileRecord>,
}

/// Reconstruction on the two sides of a held-out split (degrees²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SplitReconstruction {
    /// MSE on the grasps trained on.
    pub training: f64,
    /// MSE on the held-out grasps.
    pub held_out: f64,
}

impl SplitReconstruction {
    /// held-out − training: the generalisation gap.
    pub fn gap(&self) -> f64 {
        self.held_out - self.training
    }
}

/// One algorithm's figures on each test pair (`None`: not reached, or for on-target
/// smoothness, reached off target).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PairSeries {
    /// Accumulated smoothness (degrees) of paths whose decoded ends are on target.
    pub on_target: Vec<Option<f64>>,
    /// End-to-end smoothness (degrees): recorded start → path → recorded goal.
    pub end_to_end: Vec<Option<f64>>,
    /// End-to-end smoothness over the direct joint distance of the pair (1 for the line).
    pub per_distance: Vec<Option<f64>>,
}

/// A file's size and content hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileRecord {
    /// Size in bytes.
    pub bytes: u64,
    /// SHA-256, hex.
    pub sha256: String,
}

impl FileRecord {
    /// The record of the file at `path`.
    pub fn of(path: &Path) -> std::io::Result<Self> {
        use sha2::Digest as _;
        let data = std::fs::read(path)?;
        Ok(Self {
            bytes: data.len() as u64,
            sha256: sha2::Sha256::digest(&data)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
        })
    }
}

/// Every file under a finished cell's folder but [`CELL_FILE`] and hidden ones (temporaries,
/// locks), by path relative to it.
pub fn record_files(dir: &Path) -> Result<BTreeMap<String, FileRecord>, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, FileRecord>) -> Result<(), String> {
        let entries =
            std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
        for e in entries {
            let e = e.map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let path = e.path();
            if name.starts_with('.') || (dir == root && name == CELL_FILE) {
                continue;
            }
            if path.is_dir() {
                walk(root, &path, out)?;
            } else {
                let rel = path
                    .strip_prefix(root)
                    .map_err(|e| e.to_string())?
                    .to_string_lossy()
                    .into_owned();
                let record = FileRecord::of(&path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                out.insert(rel, record);
            }
        }
        Ok(())
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out)?;
    Ok(out)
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
            split_reconstruction_mse_deg2: None,
            held_out_errors_deg2: Vec::new(),
            smoothness_mean: BTreeMap::new(),
            simulation_success_pct: None,
            pairs: 0,
            unreachable: BTreeMap::new(),
            off_target: BTreeMap::new(),
            smoothness_on_target_mean: BTreeMap::new(),
            end_to_end_mean: BTreeMap::new(),
            per_pair: BTreeMap::new(),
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
            files: BTreeMap::new(),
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
    /// Each pair's outcome, in the order of the sweep's test pairs (for paired tests between
    /// cells on the same pairs).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outcomes: Vec<bool>,
    /// Each pair's passing tolerance (degrees RMS; `None`: fails at every tolerance, see
    /// [`synergy_hands::judge::Verdict::passing_tolerance_deg`]), for success-versus-tolerance
    /// curves without replaying.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub passing_deg: Vec<Option<f64>>,
}

impl SimulationTally {
    /// The tally of replays `runs`, in their order.
    pub fn of(runs: &[crate::regrasp::SimulatedPair]) -> Self {
        let mut tally = SimulationTally {
            pairs: runs.len(),
            ..Default::default()
        };
        for r in runs {
            tally.outcomes.push(r.success());
            tally
                .passing_deg
                .push(r.verdict.as_ref().and_then(|v| v.passing_tolerance_deg()));
            if r.success() {
                tally.successes += 1;
            } else {
                *tally.failures.entry(r.reason().to_string()).or_default() += 1;
            }
        }
        tally
    }

    /// Each pair's outcome as `Some(success)`, for the paired statistics.
    pub fn outcomes(&self) -> Vec<Option<bool>> {
        self.outcomes.iter().copied().map(Some).collect()
    }

    /// Pairs that succeed at tolerance `deg` (degrees RMS), from the passing tolerances.
    pub fn successes_at(&self, deg: f64) -> usize {
        self.passing_deg
            .iter()
            .filter(|p| p.is_some_and(|p| p <= deg))
            .count()
    }

    /// Successes as a percentage of the pairs (0 with none).
    pub fn percent(&self) -> f64 {
        100.0 * self.successes as f64 / self.pairs.max(1) as f64
    }
}

/// The file that marks a cell finished.
pub const CELL_FILE: &str = "cell.json";

/// Why a cell's folder cannot be reused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NotFinished {
    /// Nothing is recorded there (a new cell, or one killed before its end).
    Absent,
    /// It failed, was computed under another key, or its record is unreadable.
    Stale,
    /// It finished, but a file it wrote is missing or changed: what is wrong.
    Damaged(String),
}

/// A finished cell's result, if its folder has one that succeeded under `key` and every file
/// it recorded is there with its recorded size and hash.
pub fn finished(dir: &Path, key: &str) -> Result<CellResult, NotFinished> {
    let text = std::fs::read_to_string(dir.join(CELL_FILE)).map_err(|_| NotFinished::Absent)?;
    let r = serde_json::from_str::<CellResult>(&text).map_err(|_| NotFinished::Stale)?;
    if r.error.is_some() || r.key != key || r.files.is_empty() {
        return Err(NotFinished::Stale);
    }
    for (name, want) in &r.files {
        let path = dir.join(name);
        match FileRecord::of(&path) {
            Ok(got) if got == *want => {}
            Ok(got) if got.bytes != want.bytes => {
                return Err(NotFinished::Damaged(format!(
                    "{name} has {} bytes, {} were recorded",
                    got.bytes, want.bytes
                )))
            }
            Ok(_) => {
                return Err(NotFinished::Damaged(format!(
                    "{name} changed since the cell recorded it"
                )))
            }
            Err(e) => return Err(NotFinished::Damaged(format!("{name}: {e}"))),
        }
    }
    Ok(r)
}

/// The results a sweep folder holds (its `results.json`).
pub fn read_results(out: &Path) -> Result<Vec<CellResult>, String> {
    let path = out.join("results.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("{}: cannot read the sweep results: {e}", path.display()))?;
    serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a sweep results file: {e}", path.display()))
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
    s.push_str(",simulation_success_pct,simulation_successes,simulation_failures,geodesic_simulation_successes,geodesic_simulation_failures,training_mse_deg2,held_out_mse_deg2,generalisation_gap_deg2,seconds,error\n");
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
        let split = r
            .split_reconstruction_mse_deg2
            .map_or(",,".to_string(), |s| {
                format!("{},{},{}", s.training, s.held_out, s.gap())
            });
        s.push_str(&format!(
            ",{sim},{},{},{split},{:.3},{err}\n",
            tally(&r.simulation),
            tally(&r.geodesic_simulation),
            r.seconds
        ));
    }
    s
}
