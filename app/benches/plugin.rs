//! The cost of computing G out of process (a fresh worker per call, as the workbench does)
//! against in process (the same request answered by this process, which is what a worker
//! does inside), for each shipped plugin on both bundled datasets.
//!
//! `cargo build --workspace --release && cargo bench -p synergy --bench plugin`: prints a
//! table of medians over 15 calls, the ratio and the overhead per call in ms.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use synergy::dataset::prepare::Prepared;
use synergy::dataset::{self, LoadOptions};
use synergy::model::MetricInput;
use synergy::plugins::{self, worker};
use synergy_hands::Hand;

const CALLS: usize = 15;

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() {
    // The bench binary lives in target/release/deps: the worker is the synergy binary there.
    let exe = std::env::current_exe().expect("exe");
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target folder")
        .to_path_buf();
    worker::set_worker_binary(dir.join("synergy"));
    let so = |stem: &str| -> PathBuf {
        dir.join(format!(
            "libsynergy_metric_{stem}.{}",
            std::env::consts::DLL_EXTENSION
        ))
    };
    println!(
        "{:<8} {:<28} {:>14} {:>16} {:>7} {:>12}",
        "hand", "plugin", "in process ms", "out of process ms", "ratio", "overhead ms"
    );
    for hand in [
        Hand::named("icub").expect("bundled"),
        Hand::named("shadow").expect("bundled"),
    ] {
        let ds = dataset::load(&dataset::bundled(hand), &LoadOptions::default()).expect("data");
        let prepared = Prepared::new(&ds);
        let input = MetricInput {
            dataset: &ds,
            prepared: &prepared,
        };
        for stem in [
            "metric1_object_spread",
            "metric2_closest_grasps",
            "metric3_nearest_neighbour",
        ] {
            let path = so(stem);
            let plugin = plugins::load(&path).unwrap_or_else(|e| panic!("{e}"));
            let values: Vec<(String, f64)> = plugin
                .params
                .iter()
                .map(|p| (p.name.to_string(), p.default))
                .collect();
            let request = || worker::Request::Compute {
                dz: 5,
                params: values.clone(),
                data: plugins::dataset_message(&input),
            };
            let inside: Vec<Duration> = (0..CALLS)
                .map(|_| {
                    let t = Instant::now();
                    let r = worker::respond(&path, request());
                    assert!(matches!(r, worker::Response::Computed(_)), "{r:?}");
                    t.elapsed()
                })
                .collect();
            let outside: Vec<Duration> = (0..CALLS)
                .map(|_| {
                    let t = Instant::now();
                    plugin.metric_tensor(&input, 5, &values).expect("G");
                    t.elapsed()
                })
                .collect();
            let (a, b) = (median(inside), median(outside));
            println!(
                "{:<8} {:<28} {:>14.2} {:>16.2} {:>7.1} {:>12.2}",
                hand.id(),
                plugin.name,
                a.as_secs_f64() * 1e3,
                b.as_secs_f64() * 1e3,
                b.as_secs_f64() / a.as_secs_f64().max(1e-9),
                (b.as_secs_f64() - a.as_secs_f64()) * 1e3
            );
        }
    }
}
