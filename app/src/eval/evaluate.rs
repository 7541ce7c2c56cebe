//! A model evaluated on a dataset: reconstruction error and every algorithm's paths over seeded
//! same-object pairs, with their smoothness, endpoint errors and summaries.

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde::Serialize;

use super::decoder::{Decoder, ModelDecoder};
use super::geodesic;
use super::paths::{self, find_path, Algorithm, Outcome, PathInputs, PathSettings};
use super::stats::Stats;

use crate::dataset::Dataset;
use crate::model::checkpoint::TrainedModel;
use crate::model::fit::{diagnose, reconstruction_error, Diagnosis, ReconstructionError};

/// One pair's result for one algorithm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairResult {
    /// Start grasp index.
    pub a: usize,
    /// Goal grasp index.
    pub b: usize,
    /// The object.
    pub object: u8,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Accumulated smoothness (degrees), `None` when b was unreachable.
    pub smoothness: Option<f64>,
    /// Points on the path.
    pub length: Option<usize>,
    /// How far the path's ends are from the recorded grasps, `None` when b was unreachable.
    pub ends: Option<PathEnds>,
    /// What the optimisation did (geodesic paths only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub geodesic: Option<geodesic::GeodesicReport>,
}

/// A decoded path's ends against the recorded start and goal grasps, and its smoothness
/// counted from the recorded start to the recorded goal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathEnds {
    /// ‖decode(z_a) − x_a‖ (degrees).
    pub start_error_deg: f64,
    /// The same, RMS over the joints (degrees).
    pub start_error_deg_rms: f64,
    /// ‖decode(z_b) − x_b‖ (degrees).
    pub goal_error_deg: f64,
    /// The same, RMS over the joints (degrees).
    pub goal_error_deg_rms: f64,
    /// ‖x_a − p_0‖ + accumulated smoothness + ‖p_last − x_b‖ (degrees): what a hand that
    /// starts and ends in the recorded grasps travels.
    pub end_to_end: f64,
    /// ‖x_a − x_b‖ (degrees), the direct distance between the recorded grasps.
    pub direct: f64,
    /// `end_to_end / direct` (1 for the straight line; `None` when the grasps coincide).
    pub ratio: Option<f64>,
    /// Both ends within the tolerance (degrees RMS) of the recorded grasps.
    pub on_target: bool,
}

impl PathEnds {
    /// The ends of a decoded path `grasps` (rows, degrees) between recorded `start` and `goal`.
    pub fn of(
        grasps: &DMatrix<f64>,
        smoothness: f64,
        start: &[f64],
        goal: &[f64],
        tolerance_deg: f64,
    ) -> Self {
        use synergy_hands::judge::{distance_deg, rms_deg};
        let first: Vec<f64> = grasps.row(0).iter().copied().collect();
        let last: Vec<f64> = grasps.row(grasps.nrows() - 1).iter().copied().collect();
        let start_error_deg = distance_deg(&first, start);
        let goal_error_deg = distance_deg(&last, goal);
        let end_to_end = start_error_deg + smoothness + goal_error_deg;
        let direct = distance_deg(start, goal);
        let start_error_deg_rms = rms_deg(&first, start);
        let goal_error_deg_rms = rms_deg(&last, goal);
        Self {
            start_error_deg,
            start_error_deg_rms,
            goal_error_deg,
            goal_error_deg_rms,
            end_to_end,
            direct,
            ratio: (direct > 1e-9).then(|| end_to_end / direct),
            on_target: start_error_deg_rms <= tolerance_deg && goal_error_deg_rms <= tolerance_deg,
        }
    }
}

/// One algorithm's summary over the pairs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlgorithmSummary {
    /// Pairs asked.
    pub pairs: usize,
    /// Pairs whose goal the algorithm could not reach (left out of every statistic below).
    pub unreachable: usize,
    /// Reached pairs with an end over the tolerance from its recorded grasp.
    pub off_target: usize,
    /// Accumulated smoothness (eq. 3.2, decoded points only) over every reached pair.
    pub smoothness: Option<Stats>,
    /// The same over on-target pairs only: the figure rankings use.
    pub smoothness_on_target: Option<Stats>,
    /// End-to-end smoothness (recorded start → path → recorded goal) over reached pairs.
    pub end_to_end: Option<Stats>,
    /// End-to-end smoothness over the direct distance, over reached pairs.
    pub ratio: Option<Stats>,
    /// Decoded start error (degrees RMS) over reached pairs.
    pub start_error_deg_rms: Option<Stats>,
    /// Decoded goal error (degrees RMS) over reached pairs.
    pub goal_error_deg_rms: Option<Stats>,
    /// The geodesic's optimisation over its paths (geodesic only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub geodesic: Option<GeodesicSummary>,
}

/// What the geodesic's optimisation did over the pairs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeodesicSummary {
    /// Curve energy (degrees²) of the initial curves.
    pub energy_before: Stats,
    /// Curve energy of the optimised curves.
    pub energy_after: Stats,
    /// Accumulated smoothness (degrees) of the initial curves.
    pub smoothness_before: Stats,
    /// Iterations per path.
    pub iterations: Stats,
    /// Paths that stopped on the tolerance rather than the iteration cap.
    pub converged: usize,
}

impl GeodesicSummary {
    /// The summary of the reports; `None` when there are none.
    pub fn of(reports: &[geodesic::GeodesicReport]) -> Option<Self> {
        let stats = |f: &dyn Fn(&geodesic::GeodesicReport) -> f64| {
            Stats::of(&reports.iter().map(f).collect::<Vec<_>>())
        };
        Some(Self {
            energy_before: stats(&|r| r.energy_before)?,
            energy_after: stats(&|r| r.energy_after)?,
            smoothness_before: stats(&|r| r.smoothness_before)?,
            iterations: stats(&|r| r.iterations as f64)?,
            converged: reports.iter().filter(|r| r.converged).count(),
        })
    }
}

impl AlgorithmSummary {
    /// The summary of `alg`'s pair results.
    pub fn of(results: &[PairResult], alg: Algorithm) -> Self {
        let mine: Vec<&PairResult> = results.iter().filter(|r| r.algorithm == alg).collect();
        let ends: Vec<(f64, PathEnds)> = mine
            .iter()
            .filter_map(|r| Some((r.smoothness?, r.ends?)))
            .collect();
        let stats = |f: &dyn Fn(&(f64, PathEnds)) -> Option<f64>| {
            Stats::of(&ends.iter().filter_map(f).collect::<Vec<_>>())
        };
        Self {
            pairs: mine.len(),
            unreachable: mine.iter().filter(|r| r.smoothness.is_none()).count(),
            off_target: ends.iter().filter(|(_, e)| !e.on_target).count(),
            smoothness: stats(&|(s, _)| Some(*s)),
            smoothness_on_target: stats(&|(s, e)| e.on_target.then_some(*s)),
            end_to_end: stats(&|(_, e)| Some(e.end_to_end)),
            ratio: stats(&|(_, e)| e.ratio),
            start_error_deg_rms: stats(&|(_, e)| Some(e.start_error_deg_rms)),
            goal_error_deg_rms: stats(&|(_, e)| Some(e.goal_error_deg_rms)),
            geodesic: GeodesicSummary::of(
                &mine.iter().filter_map(|r| r.geodesic).collect::<Vec<_>>(),
            ),
        }
    }
}

/// How to evaluate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalSettings {
    /// Pairs to draw (object-balanced).
    pub pairs: usize,
    /// Seed of the pair draw.
    pub seed: u64,
    /// Algorithms to run.
    pub algorithms: Vec<Algorithm>,
    /// Path settings.
    pub paths: PathSettings,
    /// How far (degrees RMS) a decoded path's ends may be from the recorded grasps for the
    /// path to count as on target.
    pub tolerance_deg: f64,
    /// The simulated goal test's weight of the object's position
    /// ([`crate::regrasp::identity_distance`]).
    pub pose_weight: f64,
    /// The physics simulated regrasps run under (not written when default, so keys of
    /// results under the default physics stay as they were).
    #[serde(skip_serializing_if = "synergy_hands::grasp::Physics::is_default")]
    pub physics: synergy_hands::grasp::Physics,
    /// Where simulated regrasps' goals and their neighbours are held from (not written when
    /// `recorded`, the default before in place, so keys of results judged against recorded
    /// states stay as they were).
    #[serde(skip_serializing_if = "crate::regrasp::GoalReference::is_recorded")]
    pub goal_reference: crate::regrasp::GoalReference,
}

impl EvalSettings {
    /// The goal criterion simulated regrasps are judged by: identity, at these settings'
    /// tolerance and pose weight.
    pub fn criterion(&self) -> crate::regrasp::GoalCriterion {
        crate::regrasp::GoalCriterion {
            pose_weight: self.pose_weight,
            physics: self.physics,
            reference: self.goal_reference,
            ..crate::regrasp::GoalCriterion::identity(self.tolerance_deg)
        }
    }
}

impl Default for EvalSettings {
    /// 30 pairs, seed 0, every algorithm, default path settings, the default goal tolerance.
    fn default() -> Self {
        Self {
            pairs: 30,
            seed: 0,
            algorithms: Algorithm::ALL.to_vec(),
            paths: PathSettings::default(),
            tolerance_deg: synergy_hands::judge::DEFAULT_GOAL_TOLERANCE_DEG,
            pose_weight: crate::regrasp::DEFAULT_POSE_WEIGHT,
            physics: synergy_hands::grasp::Physics::default(),
            goal_reference: crate::regrasp::GoalReference::default(),
        }
    }
}

/// Reconstruction on the two sides of the model's held-out split of the evaluated dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldOut {
    /// The split it was trained with.
    pub holdout: crate::dataset::Holdout,
    /// Grasps held out.
    pub grasps: usize,
    /// decode(μ, c) against the grasps trained on, degrees².
    pub training: ReconstructionError,
    /// decode(μ, c) against the held-out grasps, degrees².
    pub held_out: ReconstructionError,
    /// held-out − training MSE (degrees²): the generalisation gap.
    pub gap_deg2: f64,
    /// Each held-out grasp's reconstruction error (mean over joints of (x̂ − x)², degrees²),
    /// in the split's order, for paired comparisons of models on the same held-out grasps.
    pub per_grasp_deg2: Vec<f64>,
}

/// The evaluation of a model on a dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The settings used.
    pub settings: EvalSettings,
    /// Reconstruction error, degrees².
    pub reconstruction: ReconstructionError,
    /// Where the test pairs come from: the held-out grasps of a model trained with a split,
    /// else every grasp.
    pub pair_source: crate::dataset::pairs::PairSource,
    /// Test pairs drawn (fewer than asked when the grasps have fewer non-trivial pairs).
    pub test_pairs: usize,
    /// Same-object pairs among the held-out grasps whose start already lies within the
    /// tolerance of the goal: trivial, so set apart rather than drawn.
    pub trivial_pairs: usize,
    /// For a model trained with a held-out split: reconstruction on each side of it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_out: Option<HeldOut>,
    /// Smoothness statistics per algorithm over the pairs it reached.
    pub smoothness: BTreeMap<Algorithm, Option<Stats>>,
    /// Pairs whose goal an algorithm could not reach.
    pub unreachable: BTreeMap<Algorithm, usize>,
    /// Per algorithm: unreachable and off-target counts, end-to-end smoothness, endpoint
    /// errors.
    pub summary: BTreeMap<Algorithm, AlgorithmSummary>,
    /// Whether decode(μ, c) collapsed (see [`crate::model::collapse`]).
    pub collapse: Option<crate::model::diagnostics::Collapse>,
    /// How μ clusters by object and by grasp type (silhouette scores).
    pub clustering: crate::model::diagnostics::Clustering,
    /// Every pair's result.
    pub pairs: Vec<PairResult>,
}

/// Evaluate a model: reconstruction error and every algorithm's paths over seeded pairs.
pub fn evaluate(
    model: &TrainedModel,
    dataset: &Dataset,
    settings: &EvalSettings,
) -> Result<Evaluation, String> {
    let Diagnosis {
        encoding,
        reconstruction,
        collapse,
        clustering,
    } = diagnose(model, dataset)?;
    let held_out = match model.manifest.holdout {
        Some(holdout) => {
            let split = holdout.split(dataset.labels());
            let training = reconstruction_error(model, &dataset.subset(&split.train))?;
            let held_set = dataset.subset(&split.held_out);
            let x_hat = model.reconstruct_dataset(&held_set)?;
            let held = crate::model::fit::reconstruction_error_of(&x_hat, &held_set);
            let per_grasp_deg2 = (0..held_set.len())
                .map(|i| {
                    let g = held_set.grasp(i);
                    g.iter()
                        .enumerate()
                        .map(|(j, a)| (x_hat[(i, j)] - a).powi(2))
                        .sum::<f64>()
                        / g.len().max(1) as f64
                })
                .collect();
            Some(HeldOut {
                holdout,
                grasps: split.held_out.len(),
                gap_deg2: held.mse_deg2 - training.mse_deg2,
                training,
                held_out: held,
                per_grasp_deg2,
            })
        }
        None => None,
    };
    let z = &encoding.mu;
    let (pair_source, drawn) = crate::dataset::pairs::test_pairs(
        dataset,
        model.manifest.holdout.as_ref(),
        settings.pairs,
        settings.seed,
        settings.tolerance_deg,
    );
    let pairs = drawn.pairs;
    let by_object = dataset.grasps_by_object();
    // A*'s graph depends only on the codes: one for every pair.
    let graph = paths::uses_graph(&settings.algorithms, &settings.paths)
        .then(|| paths::knn_graph(z, settings.paths.k));
    // All codes decoded under each object's condition, once per object.
    let mut decoded: BTreeMap<u8, DMatrix<f64>> = BTreeMap::new();
    let mut results = Vec::new();
    for &(a, b) in &pairs {
        let object = dataset.labels()[a].object;
        let decoder = ModelDecoder { model, object };
        let dec = match decoded.entry(object) {
            std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::btree_map::Entry::Vacant(e) => e.insert(decoder.decode(z)?),
        };
        let dec = &*dec;
        for &alg in &settings.algorithms {
            let outcome = find_path(
                alg,
                (a, b),
                &PathInputs {
                    z,
                    decoded: dec,
                    same_object: &by_object[&object],
                    graph: graph.as_deref(),
                    decoder: &decoder,
                    settings: &settings.paths,
                },
            )?;
            let (smoothness, length, ends, report) = match &outcome {
                Outcome::Reached(p) => (
                    Some(p.smoothness),
                    Some(p.latent.nrows()),
                    Some(PathEnds::of(
                        &p.grasps,
                        p.smoothness,
                        dataset.grasp(a),
                        dataset.grasp(b),
                        settings.tolerance_deg,
                    )),
                    p.geodesic,
                ),
                Outcome::Unreachable { .. } => (None, None, None, None),
            };
            results.push(PairResult {
                a,
                b,
                object,
                algorithm: alg,
                smoothness,
                length,
                ends,
                geodesic: report,
            });
        }
    }
    let mut smoothness = BTreeMap::new();
    let mut unreachable = BTreeMap::new();
    let mut summary = BTreeMap::new();
    for &alg in &settings.algorithms {
        let s = AlgorithmSummary::of(&results, alg);
        smoothness.insert(alg, s.smoothness);
        unreachable.insert(alg, s.unreachable);
        summary.insert(alg, s);
    }
    Ok(Evaluation {
        clustering,
        settings: settings.clone(),
        reconstruction,
        held_out,
        pair_source,
        test_pairs: pairs.len(),
        trivial_pairs: drawn.trivial,
        smoothness,
        unreachable,
        summary,
        collapse,
        pairs: results,
    })
}

/// Every algorithm's path for one pair (a, b) of the same object, as the latent view shows
/// them: `z` holds the dataset's codes (`model.encode_dataset(dataset)?.mu`).
pub fn pair_paths(
    model: &TrainedModel,
    dataset: &Dataset,
    z: &DMatrix<f64>,
    pair: (usize, usize),
    settings: &PathSettings,
) -> Result<Vec<Outcome>, String> {
    paths_of_pair(model, dataset, z, pair, settings, &Algorithm::ALL)
}

/// One algorithm's path for the pair (a, b) of one object under `model`, the codes being the
/// dataset's μ.
pub fn model_path(
    model: &TrainedModel,
    dataset: &Dataset,
    algorithm: Algorithm,
    pair: (usize, usize),
    settings: &PathSettings,
) -> Result<Outcome, String> {
    let z = model.encode_dataset(dataset)?.mu;
    let mut found = paths_of_pair(model, dataset, &z, pair, settings, &[algorithm])?;
    Ok(found.remove(0))
}

/// `algorithms`' paths for the pair (a, b), which must hold one object: one decoding of the
/// codes and at most one A* graph serve them all.
fn paths_of_pair(
    model: &TrainedModel,
    dataset: &Dataset,
    z: &DMatrix<f64>,
    (a, b): (usize, usize),
    settings: &PathSettings,
    algorithms: &[Algorithm],
) -> Result<Vec<Outcome>, String> {
    let object = dataset.labels()[a].object;
    if dataset.labels()[b].object != object {
        return Err(format!(
            "grasps {a} and {b} hold different objects: a regrasp keeps its object"
        ));
    }
    let decoder = ModelDecoder { model, object };
    let decoded = decoder.decode(z)?;
    let by_object = dataset.grasps_by_object();
    let graph = paths::uses_graph(algorithms, settings).then(|| paths::knn_graph(z, settings.k));
    let inputs = PathInputs {
        z,
        decoded: &decoded,
        same_object: &by_object[&object],
        graph: graph.as_deref(),
        decoder: &decoder,
        settings,
    };
    algorithms
        .iter()
        .map(|&alg| find_path(alg, (a, b), &inputs))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::prepare::draw_pairs;
    use crate::dataset::{csv, LoadOptions};
    use crate::model::fit::{fit, ModelKind};
    use crate::model::train::{StopHandle, TrainConfig};
    use crate::model::Euclidean;
    use paths::{a_star, direct_distance, knn_graph, path_cost, EdgeCost};

    /// Invariants on a real trained model: every path runs from z_a to z_b; A*'s cost is at
    /// most that of any other algorithm's path that lies on the same graph; interpolation's
    /// smoothness is at least the direct decoded distance.
    #[test]
    fn path_invariants_hold_on_a_trained_model() {
        let file =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/icub.csv");
        let ds = csv::read(&file, &LoadOptions::default()).expect("fixture");
        let config = TrainConfig {
            dz: 2,
            epochs: 150,
            ..TrainConfig::default()
        };
        let model = fit(
            &ds,
            &file,
            ModelKind::Cvae,
            &config,
            &Euclidean,
            true,
            &mut |_| {},
            &StopHandle::default(),
        )
        .expect("trains");
        let z = model.encode_dataset(&ds).expect("codes").mu;
        let by_object = ds.grasps_by_object();
        let settings = PathSettings {
            k: 6,
            ..PathSettings::default()
        };
        let graph = knn_graph(&z, settings.k);
        // The latent view's pair_paths: one outcome per algorithm for a same-object pair, and
        // a refusal naming both grasps for a pair of two objects.
        let (a0, b0) = draw_pairs(ds.labels(), 1, 3)[0];
        let all = pair_paths(&model, &ds, &z, (a0, b0), &settings).expect("paths");
        assert_eq!(all.len(), Algorithm::ALL.len());
        let other = (0..ds.len())
            .find(|&i| ds.labels()[i].object != ds.labels()[a0].object)
            .expect("another object");
        let e = pair_paths(&model, &ds, &z, (a0, other), &settings).unwrap_err();
        assert_eq!(
            e,
            format!("grasps {a0} and {other} hold different objects: a regrasp keeps its object")
        );
        for &(a, b) in &draw_pairs(ds.labels(), 20, 3) {
            let object = ds.labels()[a].object;
            let decoder = ModelDecoder {
                model: &model,
                object,
            };
            let dec = decoder.decode(&z).expect("decodes");
            let dist = |i: usize, j: usize| (dec.row(i) - dec.row(j)).norm();
            let mut found = Vec::new();
            for alg in Algorithm::ALL {
                let Outcome::Reached(p) = find_path(
                    alg,
                    (a, b),
                    &PathInputs {
                        z: &z,
                        decoded: &dec,
                        same_object: &by_object[&object],
                        graph: Some(&graph),
                        decoder: &decoder,
                        settings: &settings,
                    },
                )
                .expect("runs") else {
                    continue;
                };
                let last = p.latent.nrows() - 1;
                assert_eq!(p.latent.row(0), z.row(a), "{alg:?} does not start at z_a");
                assert!(
                    (p.latent.row(last) - z.row(b)).norm() < 1e-12,
                    "{alg:?} does not end at z_b"
                );
                assert!(p.smoothness >= direct_distance(&p) - 1e-9, "{alg:?}");
                found.push(p);
            }
            if let Ok(best) = a_star(&graph, a, b, &dist, EdgeCost::Distance) {
                let best_cost = path_cost(&best, &dist, EdgeCost::Distance);
                for p in found.iter().filter_map(|p| p.indices.as_ref()) {
                    let on_graph = p.windows(2).all(|w| graph[w[0]].contains(&w[1]));
                    if on_graph {
                        assert!(best_cost <= path_cost(p, &dist, EdgeCost::Distance) + 1e-9);
                    }
                }
            }
        }
    }
}
