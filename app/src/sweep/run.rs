//! Running a plan: every unfinished cell trained, evaluated, simulated and recorded, on
//! worker threads.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::plan::{cell_folder, cell_key, planned_cells, Cell, ModelSpec, SweepPlan};
use super::results::{finished, record_files, CellResult, NotFinished, SimulationTally, CELL_FILE};
use crate::dataset::Dataset;
use crate::eval::evaluate;
use crate::eval::paths::Algorithm;
use crate::model::fit::ModelKind;
use crate::model::train::StopHandle;
use crate::model::{Euclidean, LossWeights, Metric};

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
    // The cell's model folder holds what `synergy train` writes; the sweep's folder lock
    // covers it.
    let model_dir = dir.join("model");
    let saved = crate::training::train_and_save(
        &crate::training::FitRequest {
            dataset: ds,
            file,
            kind,
            config: &config,
            metric,
            strict: false,
            out: &model_dir,
            lock: crate::training::FolderLock::HeldByCaller,
            evaluate: None,
        },
        &mut |_| {},
        &|_| {},
        &StopHandle::default(),
    )
    .map_err(|e| e.to_string())?;
    let model = saved.model;
    crate::folder::fault_point("sweep-cell-model");
    let ev = evaluate(&model, ds, &plan.eval)?;
    let eval_json = serde_json::to_string_pretty(&ev).map_err(|e| e.to_string())?;
    crate::dataset::write_atomically(&dir.join("evaluation.json"), eval_json.as_bytes())
        .map_err(|e| e.to_string())?;
    // Table 5.1 replays the interpolation paths; the geodesic's are replayed beside them,
    // taking the interpolation's replay of a pair whose geodesic is its interpolation bit for
    // bit (the optimiser left the line as it was). A tally keeps each replay's outcome and
    // passing tolerance, which a replay stopped at its failing step has as the whole one does.
    let mut replayed: Vec<(crate::regrasp::Task, crate::regrasp::SimulatedPair)> = Vec::new();
    let mut simulate = |algorithm: Algorithm| -> Result<Option<SimulationTally>, String> {
        if !plan.simulate || !plan.eval.algorithms.contains(&algorithm) {
            return Ok(None);
        }
        let pairs = plan.test_pairs(ds);
        let tasks = crate::eval::path_tasks(
            &model,
            ds,
            algorithm,
            &plan.eval.paths,
            &pairs,
            plan.eval.criterion(),
        )?;
        let keys: Vec<crate::regrasp::Task> = tasks.iter().map(|t| t.0).collect();
        let runs = crate::regrasp::simulate_all_reusing(
            ds,
            tasks,
            synergy_hands::grasp::ReplayExtent::UntilFailure,
            &replayed,
        )?;
        replayed.extend(keys.into_iter().zip(runs.iter().cloned()));
        Ok(Some(SimulationTally::of(&runs)))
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
        split_reconstruction_mse_deg2: ev.held_out.as_ref().map(|h| {
            super::results::SplitReconstruction {
                training: h.training.mse_deg2,
                held_out: h.held_out.mse_deg2,
            }
        }),
        held_out_errors_deg2: ev
            .held_out
            .as_ref()
            .map(|h| h.per_grasp_deg2.clone())
            .unwrap_or_default(),
        smoothness_mean,
        simulation_success_pct,
        pairs: ev.test_pairs,
        unreachable: count(&|s| s.unreachable),
        off_target: count(&|s| s.off_target),
        smoothness_on_target_mean: per_alg(&|s| s.smoothness_on_target.map(|s| s.mean)),
        end_to_end_mean: per_alg(&|s| s.end_to_end.map(|s| s.mean)),
        per_pair: pair_series(&ev),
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
        files: BTreeMap::new(),
    })
}

/// Each algorithm's per-pair figures of an evaluation, in its pair order.
fn pair_series(ev: &crate::eval::Evaluation) -> BTreeMap<String, super::results::PairSeries> {
    let mut out: BTreeMap<String, super::results::PairSeries> = BTreeMap::new();
    for p in &ev.pairs {
        let s = out.entry(p.algorithm.id().to_string()).or_default();
        let ends = p.ends.as_ref();
        s.on_target
            .push(p.smoothness.filter(|_| ends.is_some_and(|e| e.on_target)));
        s.end_to_end.push(ends.map(|e| e.end_to_end));
        s.per_distance.push(ends.and_then(|e| e.ratio));
    }
    out
}

/// Run every unfinished cell of the plan into `out/cells/<id>/`; `on_cell` hears about each
/// cell as it ends (index, total, result, skipped), `on_redo` of a finished cell run again
/// because a file it wrote is missing or changed. Returns every cell's result in order.
pub fn run(
    plan: &SweepPlan<'_>,
    out: &Path,
    on_cell: &(dyn Fn(usize, usize, &CellResult, bool) + Sync),
    on_redo: &(dyn Fn(&Cell, &str) + Sync),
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
                    Ok(r) => (r, true),
                    Err(why) => {
                        if let NotFinished::Damaged(what) = &why {
                            on_redo(cell, what);
                        }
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
                        if r.error.is_none() {
                            match record_files(&dir) {
                                Ok(files) => r.files = files,
                                Err(e) => r.error = Some(e),
                            }
                        }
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
