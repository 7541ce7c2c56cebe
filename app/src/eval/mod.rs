//! Evaluation of a synergy model: reconstruction error and the accumulated smoothness of
//! regrasp paths between same-object grasp pairs (thesis chapter 5).

pub mod paths;

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde::Serialize;

use crate::dataset::prepare::draw_pairs;
use crate::dataset::Dataset;
use crate::model::checkpoint::TrainedModel;
use crate::model::fit::{reconstruction_error, ReconstructionError};
use paths::{find_path, Algorithm, Decoder, Outcome, PathInputs, PathSettings};

/// A trained model's decoder under one object's condition, in degrees.
pub struct ModelDecoder<'a> {
    /// The model.
    pub model: &'a TrainedModel,
    /// The condition (object id).
    pub object: u8,
}

impl Decoder for ModelDecoder<'_> {
    fn decode(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
        self.model.decode_degrees(z, &vec![self.object; z.nrows()])
    }
}

/// Summary statistics of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Sample size.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Standard deviation (n − 1 in the denominator; 0 for one value).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// Statistics of `values`; `None` when empty.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let n = values.len();
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mean = values.iter().sum::<f64>() / n as f64;
        let median = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
        };
        let var = if n > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Some(Self {
            count: n,
            mean,
            median,
            std: var.sqrt(),
            min: sorted[0],
            max: sorted[n - 1],
        })
    }
}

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
}

impl Default for EvalSettings {
    /// 30 pairs, seed 0, every algorithm, default path settings.
    fn default() -> Self {
        Self {
            pairs: 30,
            seed: 0,
            algorithms: Algorithm::ALL.to_vec(),
            paths: PathSettings::default(),
        }
    }
}

/// The evaluation of a model on a dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The settings used.
    pub settings: EvalSettings,
    /// Reconstruction error, degrees².
    pub reconstruction: ReconstructionError,
    /// Smoothness statistics per algorithm over the pairs it reached.
    pub smoothness: BTreeMap<Algorithm, Option<Stats>>,
    /// Pairs whose goal an algorithm could not reach.
    pub unreachable: BTreeMap<Algorithm, usize>,
    /// Every pair's result.
    pub pairs: Vec<PairResult>,
}

/// Evaluate a model: reconstruction error and every algorithm's paths over seeded pairs.
pub fn evaluate(
    model: &TrainedModel,
    dataset: &Dataset,
    settings: &EvalSettings,
) -> Result<Evaluation, String> {
    let reconstruction = reconstruction_error(model, dataset)?;
    let z = model.encode_dataset(dataset)?.mu;
    let pairs = draw_pairs(dataset.labels(), settings.pairs, settings.seed);
    let by_object = dataset.grasps_by_object();
    // A*'s graph depends only on the codes: one for every pair.
    let graph = settings
        .algorithms
        .contains(&Algorithm::AStar)
        .then(|| paths::knn_graph(&z, settings.paths.k));
    // All codes decoded under each object's condition, once per object.
    let mut decoded: BTreeMap<u8, DMatrix<f64>> = BTreeMap::new();
    let mut results = Vec::new();
    for &(a, b) in &pairs {
        let object = dataset.labels()[a].object;
        let decoder = ModelDecoder { model, object };
        let dec = match decoded.entry(object) {
            std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::btree_map::Entry::Vacant(e) => e.insert(decoder.decode(&z)?),
        };
        let dec = &*dec;
        for &alg in &settings.algorithms {
            let outcome = find_path(
                alg,
                (a, b),
                &PathInputs {
                    z: &z,
                    decoded: dec,
                    same_object: &by_object[&object],
                    graph: graph.as_deref(),
                    decoder: &decoder,
                    settings: &settings.paths,
                },
            )?;
            let (smoothness, length) = match &outcome {
                Outcome::Reached(p) => (Some(p.smoothness), Some(p.latent.nrows())),
                Outcome::Unreachable { .. } => (None, None),
            };
            results.push(PairResult {
                a,
                b,
                object,
                algorithm: alg,
                smoothness,
                length,
            });
        }
    }
    let mut smoothness = BTreeMap::new();
    let mut unreachable = BTreeMap::new();
    for &alg in &settings.algorithms {
        let values: Vec<f64> = results
            .iter()
            .filter(|r| r.algorithm == alg)
            .filter_map(|r| r.smoothness)
            .collect();
        let missing = results
            .iter()
            .filter(|r| r.algorithm == alg && r.smoothness.is_none())
            .count();
        smoothness.insert(alg, Stats::of(&values));
        unreachable.insert(alg, missing);
    }
    Ok(Evaluation {
        settings: settings.clone(),
        reconstruction,
        smoothness,
        unreachable,
        pairs: results,
    })
}

/// Every algorithm's path for one pair (a, b) of the same object, as the latent view shows
/// them: `z` holds the dataset's codes (`model.encode_dataset(dataset)?.mu`).
pub fn pair_paths(
    model: &TrainedModel,
    dataset: &Dataset,
    z: &DMatrix<f64>,
    (a, b): (usize, usize),
    settings: &PathSettings,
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
    let graph = paths::knn_graph(z, settings.k);
    let inputs = PathInputs {
        z,
        decoded: &decoded,
        same_object: &by_object[&object],
        graph: Some(&graph),
        decoder: &decoder,
        settings,
    };
    Algorithm::ALL
        .iter()
        .map(|&alg| find_path(alg, (a, b), &inputs))
        .collect()
}

/// Write an evaluation to `dir` (created): evaluation.json (everything), smoothness.csv (per
/// algorithm), pairs.csv (per pair and algorithm) and reconstruction.csv (per joint).
pub fn write_files(dir: &std::path::Path, ev: &Evaluation, ds: &Dataset) -> Result<(), String> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let put = |name: &str, text: &str| {
        let file = dir.join(name);
        crate::dataset::write_atomically(&file, text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", file.display()))
    };
    let json = serde_json::to_string_pretty(ev).map_err(|e| e.to_string())?;
    put("evaluation.json", &json)?;
    let mut csv = String::from("algorithm,count,mean,median,std,min,max,unreachable\n");
    for (alg, st) in &ev.smoothness {
        let u = ev.unreachable.get(alg).copied().unwrap_or(0);
        match st {
            Some(s) => {
                let _ = writeln!(
                    csv,
                    "{},{},{},{},{},{},{},{u}",
                    alg.id(),
                    s.count,
                    s.mean,
                    s.median,
                    s.std,
                    s.min,
                    s.max
                );
            }
            None => {
                let _ = writeln!(csv, "{},0,,,,,,{u}", alg.id());
            }
        }
    }
    put("smoothness.csv", &csv)?;
    let mut pairs = String::from("a,b,object,algorithm,smoothness,points\n");
    for p in &ev.pairs {
        let sm = p.smoothness.map_or(String::new(), |v| v.to_string());
        let len = p.length.map_or(String::new(), |v| v.to_string());
        let _ = writeln!(
            pairs,
            "{},{},{},{},{sm},{len}",
            p.a,
            p.b,
            p.object,
            p.algorithm.id()
        );
    }
    put("pairs.csv", &pairs)?;
    let mut rec = String::from("joint,mse_deg2\n");
    for (j, e) in ds
        .spec()
        .joints
        .iter()
        .zip(&ev.reconstruction.per_joint_deg2)
    {
        let _ = writeln!(rec, "{},{e}", j.name);
    }
    let _ = writeln!(rec, "all,{}", ev.reconstruction.mse_deg2);
    put("reconstruction.csv", &rec)?;
    Ok(())
}

/// One pair replayed in simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedPair {
    /// Start grasp.
    pub a: usize,
    /// Goal grasp.
    pub b: usize,
    /// How the replay ended.
    pub outcome: synergy_hands::grasp::ReplayOutcome,
    /// The joint targets replayed (degrees; empty when the path was unreachable).
    pub targets: Vec<Vec<f64>>,
}

/// Replay in MuJoCo the paths `algorithm` finds for `pairs` seeded same-object pairs: each
/// decoded path (degrees, clamped to the joint ranges) drives the hand from the start grasp's
/// recorded posture and object pose. Unreachable pairs count as failures (contact lost at
/// step 0 is not claimed; they are reported as not held with 0 fingers).
pub fn simulate_paths(
    model: &TrainedModel,
    dataset: &Dataset,
    algorithm: Algorithm,
    settings: &PathSettings,
    pairs: usize,
    seed: u64,
) -> Result<Vec<SimulatedPair>, String> {
    use synergy_hands::grasp::{GraspScene, ReplayOutcome};
    let poses = dataset
        .poses()
        .ok_or("the dataset has no object poses: a regrasp starts from a recorded grasp")?;
    let z = model.encode_dataset(dataset)?.mu;
    let by_object = dataset.grasps_by_object();
    let graph = (algorithm == Algorithm::AStar).then(|| paths::knn_graph(&z, settings.k));
    let mut scenes: BTreeMap<u8, GraspScene> = BTreeMap::new();
    let mut decoded_by_object: BTreeMap<u8, DMatrix<f64>> = BTreeMap::new();
    let mut out = Vec::new();
    for (a, b) in draw_pairs(dataset.labels(), pairs, seed) {
        let object = dataset.labels()[a].object;
        let decoder = ModelDecoder { model, object };
        let decoded = match decoded_by_object.entry(object) {
            std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::btree_map::Entry::Vacant(e) => e.insert(decoder.decode(&z)?),
        };
        let mut targets_used = Vec::new();
        let outcome = match find_path(
            algorithm,
            (a, b),
            &PathInputs {
                z: &z,
                decoded,
                same_object: &by_object[&object],
                graph: graph.as_deref(),
                decoder: &decoder,
                settings,
            },
        )? {
            Outcome::Reached(p) => {
                let targets = crate::regrasp::targets_within_limits(dataset, &p.grasps);
                let scene = match scenes.entry(object) {
                    std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
                    std::collections::btree_map::Entry::Vacant(e) => {
                        let o = synergy_hands::object(object).ok_or("unknown object")?;
                        e.insert(GraspScene::new(dataset.hand(), o)?)
                    }
                };
                let outcome = scene.replay(dataset.grasp(a), &poses[a], &targets).0;
                targets_used = targets;
                outcome
            }
            Outcome::Unreachable { .. } => ReplayOutcome::NotHeld { fingers: 0 },
        };
        out.push(SimulatedPair {
            a,
            b,
            outcome,
            targets: targets_used,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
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

    #[test]
    fn stats_known_values() {
        let s = Stats::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).expect("stats");
        assert_eq!(
            (s.count, s.mean, s.median, s.min, s.max),
            (8, 5.0, 4.5, 2.0, 9.0)
        );
        // Sample variance: Σ(x − 5)² = 32, / 7.
        assert!((s.std - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(
            Stats::of(&[3.0]).map(|s| (s.median, s.std)),
            Some((3.0, 0.0))
        );
        assert_eq!(Stats::of(&[]), None);
    }
}
