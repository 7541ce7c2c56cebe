//! Time per regrasp path of each algorithm, the geodesic beside the others.
//!
//! `cargo bench -p synergy --bench paths` trains the Original CVAE (Euclidean G, 1000 epochs,
//! seed 0) on both bundled datasets at d_z 3 and 9, then finds the paths of 30 seeded
//! same-object pairs with every algorithm, five rounds, and prints the median milliseconds per
//! path, the mean accumulated smoothness, and for the geodesic its iterations. One decoding of
//! all codes per object and A*'s graph are built once per round, as `synergy eval` does.

use std::collections::BTreeMap;
use std::time::Instant;

use synergy::dataset::{csv, prepare::draw_pairs, LoadOptions};
use synergy::eval::paths::{find_path, Algorithm, Decoder, Outcome, PathInputs, PathSettings};
use synergy::eval::ModelDecoder;
use synergy::model::fit::{fit, ModelKind};
use synergy::model::train::{StopHandle, TrainConfig};
use synergy::model::Euclidean;

const ROUNDS: usize = 5;

fn main() {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    println!(
        "{:<7} {:>4} {:<18} {:>12} {:>12} {:>11}",
        "hand", "d_z", "algorithm", "ms per path", "smoothness", "iterations"
    );
    for hand in ["icub", "shadow"] {
        let file = repo.join(format!("data/{hand}.csv"));
        let ds = csv::read(&file, &LoadOptions::default()).expect("bundled data");
        for dz in [3, 9] {
            let config = TrainConfig {
                dz,
                epochs: 1000,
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
            let pairs = draw_pairs(ds.labels(), 30, 0);
            let by_object = ds.grasps_by_object();
            let settings = PathSettings::default();
            for alg in Algorithm::ALL {
                let mut times = Vec::new();
                let mut smooth = 0.0;
                let mut iterations = Vec::new();
                for _ in 0..ROUNDS {
                    let started = Instant::now();
                    let graph = (alg == Algorithm::AStar)
                        .then(|| synergy::eval::paths::knn_graph(&z, settings.k));
                    let mut decoded = BTreeMap::new();
                    smooth = 0.0;
                    iterations.clear();
                    for &(a, b) in &pairs {
                        let object = ds.labels()[a].object;
                        let decoder = ModelDecoder {
                            model: &model,
                            object,
                        };
                        let dec = decoded
                            .entry(object)
                            .or_insert_with(|| decoder.decode(&z).expect("decodes"));
                        let out = find_path(
                            alg,
                            (a, b),
                            &PathInputs {
                                z: &z,
                                decoded: dec,
                                same_object: &by_object[&object],
                                graph: graph.as_deref(),
                                decoder: &decoder,
                                settings: &settings,
                            },
                        )
                        .expect("runs");
                        if let Outcome::Reached(p) = out {
                            smooth += p.smoothness / pairs.len() as f64;
                            if let Some(g) = p.geodesic {
                                iterations.push(g.iterations as f64);
                            }
                        }
                    }
                    times.push(started.elapsed().as_secs_f64() * 1e3 / pairs.len() as f64);
                }
                times.sort_by(f64::total_cmp);
                let iters = if iterations.is_empty() {
                    "—".to_string()
                } else {
                    format!(
                        "{:.0}",
                        iterations.iter().sum::<f64>() / iterations.len() as f64
                    )
                };
                println!(
                    "{hand:<7} {dz:>4} {:<18} {:>12.3} {:>12.2} {:>11}",
                    alg.id(),
                    times[ROUNDS / 2],
                    smooth,
                    iters
                );
            }
        }
    }
}
