//! Milliseconds per training epoch of the CVAE, beside the same model and loss in PyTorch.
//!
//! `cargo bench -p synergy --bench epoch` prints a table: N = 536 grasps, full batch, hidden
//! 64×2 tanh, D ∈ {9, 21}, d_z ∈ {2, 9}, plain CVAE and CVAE + D_z + C_z; then the same
//! epochs in mini-batches of 32 (the sweep's default), without the PyTorch peer. Ours trains on
//! `TRAIN_THREADS` (1) thread, once with each engine: dfdx's autodiff (the reference) and the
//! fused step training uses (the same weights bit for bit); the PyTorch columns run
//! `scripts/bench_torch.py` with 1 and with all cores when `$SYNERGY_BENCH_PYTHON` (default
//! `python3`) can import torch; otherwise the bench says so and leaves them blank.
//!
//! It also prints the matrix-product arithmetic of our epoch in GFLOP/s against this machine's
//! single-core rate for a product of the epoch's commonest shape (536×64 · 64×64, dfdx's CPU
//! matmul on one thread, measured in the same run), so "how close to the limit" is a number:
//! the rest of an epoch is element-wise passes and buffer set-up.

use std::process::Command;
use std::time::Instant;

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synergy::dataset::prepare::centre;
use synergy::model::train::{
    train_cvae_on, Engine, StopHandle, TrainConfig, TrainData, TrainEvent, TRAIN_THREADS,
};
use synergy::model::LossWeights;

const N: usize = 536;
const WARMUP: usize = 5;
const EPOCHS: usize = 200;
/// Each figure is the median of this many trainings.
const ROUNDS: usize = 5;

/// Median ms per epoch over [`ROUNDS`] trainings (`batch`: mini-batch size, `None` full).
fn ours(engine: Engine, d: usize, dz: usize, metric: bool, batch: Option<usize>) -> f64 {
    let mut ms: Vec<f64> = (0..ROUNDS)
        .map(|_| one_training(engine, d, dz, metric, batch))
        .collect();
    ms.sort_by(f64::total_cmp);
    ms[ROUNDS / 2]
}

fn one_training(engine: Engine, d: usize, dz: usize, metric: bool, batch: Option<usize>) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let rows = DMatrix::from_fn(N, d, |_, _| rng.gen_range(0.0..1.0));
    let c = centre(&rows);
    let data = TrainData {
        rows: &rows,
        objects: (0..N).map(|i| (i % 20 + 1) as u8).collect(),
        centre: &c,
        span_deg: &vec![90.0; d],
        validation: None,
    };
    let config = TrainConfig {
        dz,
        hidden: vec![64, 64],
        epochs: WARMUP + EPOCHS,
        lr: 3e-3,
        batch,
        weights: LossWeights {
            kl: 1e-3,
            dz: if metric { 1.0 } else { 0.0 },
            cz: if metric { 1.0 } else { 0.0 },
        },
        seed: 0,
        early_stop: None,
        ..TrainConfig::default()
    };
    let mut start = None;
    let mut on_event = |e: &TrainEvent| {
        if matches!(e, TrainEvent::Epoch(r) if r.epoch == WARMUP) {
            start = Some(Instant::now());
        }
    };
    train_cvae_on(
        engine,
        &data,
        &DMatrix::identity(dz, dz),
        &config,
        &mut on_event,
        &StopHandle::default(),
    )
    .expect("training runs");
    start.expect("warm-up finished").elapsed().as_secs_f64() * 1000.0 / EPOCHS as f64
}

/// Matrix-product FLOPs of one epoch as dfdx computes it: every layer's product forward
/// (2·n·in·out) and its two backward products (input and weight gradients); with the pair
/// terms also the n × n product of D_z and μG for D_z and C_z. The fused step skips the
/// gradients nothing uses (of the data x, of the one-hot conditions, of G's constant forms)
/// and gathers rows of the condition weights instead of multiplying by the one-hot matrix.
///
/// With mini-batches of `b` grasps the layers do the same arithmetic per epoch (the batches
/// cover the N rows once) but the pair terms compare only each batch's b² pairs.
fn epoch_matmul_flops(d: usize, dz: usize, metric: bool, engine: Engine, b: usize) -> f64 {
    let (n, h, c) = (N as f64, 64.0, 20.0);
    let (d, dz) = (d as f64, dz as f64);
    let layer = |i: f64, o: f64| 6.0 * n * i * o;
    let encoder = layer(d, h) + layer(c, h) + layer(h, h) + 2.0 * layer(h, dz);
    let decoder = layer(dz, h) + layer(c, h) + layer(h, h) + layer(h, d);
    let pairs = if metric {
        6.0 * n * (b.min(N) as f64) * (dz + 2.0) + 3.0 * layer(dz, dz)
    } else {
        0.0
    };
    let skipped = match engine {
        Engine::Dfdx => 0.0,
        Engine::Fused => {
            let products = |i: f64, o: f64| 2.0 * n * i * o;
            products(d, h)
                + 4.0 * products(c, h)
                + if metric { 3.0 * products(dz, dz) } else { 0.0 }
        }
    };
    encoder + decoder + pairs - skipped
}

/// GFLOP/s of dfdx's matmul on one thread for 536×64 · 64×64.
fn single_core_matmul_gflops() -> f64 {
    use dfdx::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    pool.install(|| {
        let dev = Cpu::default();
        let a: Tensor<(usize, usize), f32, Cpu> = dev.tensor_from_vec(vec![0.5; N * 64], (N, 64));
        let b: Tensor<(usize, usize), f32, Cpu> =
            dev.tensor_from_vec(vec![0.25; 64 * 64], (64, 64));
        let reps = 2000;
        for _ in 0..50 {
            std::hint::black_box(a.clone().matmul(b.clone()));
        }
        let started = Instant::now();
        for _ in 0..reps {
            std::hint::black_box(a.clone().matmul(b.clone()));
        }
        2.0 * (N * 64 * 64 * reps) as f64 / started.elapsed().as_secs_f64() / 1e9
    })
}

/// PyTorch's version and ms per epoch by (d, dz, variant), or why there are none.
type Peer = Result<(String, Vec<(usize, usize, String, f64)>), String>;

/// Run the PyTorch peer with `threads` threads.
fn torch(threads: usize) -> Peer {
    let python = std::env::var("SYNERGY_BENCH_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../scripts/bench_torch.py");
    let out = Command::new(&python)
        .args([script, &threads.to_string()])
        .output()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").to_string();
        return Err(format!("{python} could not run the PyTorch peer ({last}); install torch or set SYNERGY_BENCH_PYTHON"));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).map_err(|e| e.to_string())?;
    let rows = v["rows"]
        .as_array()
        .ok_or("no rows")?
        .iter()
        .map(|r| {
            (
                r["d"].as_u64().unwrap_or(0) as usize,
                r["dz"].as_u64().unwrap_or(0) as usize,
                r["variant"].as_str().unwrap_or("").to_string(),
                r["ms_per_epoch"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect();
    Ok((v["torch"].as_str().unwrap_or("?").to_string(), rows))
}

fn main() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let peers: Vec<Peer> = [1, cores].iter().map(|&t| torch(t)).collect();
    match &peers[0] {
        Ok((version, _)) => {
            println!("PyTorch {version} at 1 and {cores} threads; ours: {TRAIN_THREADS} thread")
        }
        Err(why) => println!("PyTorch columns skipped: {why}"),
    }
    let peak = single_core_matmul_gflops();
    println!(
        "N = {N}, full batch, hidden 64×2 tanh, {EPOCHS} timed epochs after {WARMUP} warm-up, \
         median of {ROUNDS} trainings; \
         one core multiplies 536×64 · 64×64 at {peak:.1} GFLOP/s (dfdx, measured now)\n"
    );
    println!(
        "{:>3} {:>4}  {:<12} {:>9} {:>9} {:>8} {:>9} {:>9} {:>9} {:>9} {:>7} {:>8} {:>9} {:>8}",
        "D",
        "d_z",
        "loss",
        "dfdx ms",
        "fused ms",
        "f/dfdx",
        "torch 1t",
        format!("torch {cores}t"),
        "f/torch1",
        format!("f/torch{cores}"),
        "MFLOP",
        "GFLOP/s",
        "floor ms",
        "f/floor"
    );
    for d in [9, 21] {
        for dz in [2, 9] {
            for metric in [false, true] {
                let variant = if metric { "metric" } else { "plain" };
                let reference = ours(Engine::Dfdx, d, dz, metric, None);
                let ms = ours(Engine::Fused, d, dz, metric, None);
                let mut cells = Vec::new();
                let mut ratios = Vec::new();
                for peer in &peers {
                    let theirs = peer.as_ref().ok().and_then(|(_, rows)| {
                        rows.iter()
                            .find(|r| r.0 == d && r.1 == dz && r.2 == variant)
                            .map(|r| r.3)
                    });
                    cells.push(theirs.map_or("—".to_string(), |t| format!("{t:.3}")));
                    ratios.push(theirs.map_or("—".to_string(), |t| format!("{:.2}", ms / t)));
                }
                let label = if metric { "+ D_z + C_z" } else { "plain" };
                let flops = epoch_matmul_flops(d, dz, metric, Engine::Fused, N);
                println!(
                    "{d:>3} {dz:>4}  {label:<12} {reference:>9.3} {ms:>9.3} {:>8.2} {:>9} {:>9} {:>9} {:>9} {:>7.1} {:>8.2} {:>9.3} {:>8.2}",
                    ms / reference,
                    cells[0],
                    cells[1],
                    ratios[0],
                    ratios[1],
                    flops / 1e6,
                    flops / (ms * 1e6),
                    flops / (peak * 1e6),
                    ms / (flops / (peak * 1e6))
                );
            }
        }
    }
    println!(
        "\nMFLOP, GFLOP/s and floor are the fused step's matrix products (it skips dfdx's \
         gradients of the data, the one-hot conditions and G's constant forms, and gathers \
         the condition weights' rows); f/floor is the fused epoch over that floor (the time \
         the same products would take at the square product's rate)."
    );
    // The sweep's cells train in mini-batches of 32 since the convergence study
    // (docs/results/convergence.md): the same table in that regime, against the same floor
    // (the products are 32 rows tall, so they run below the 536-row rate the floor assumes).
    const BATCH: usize = 32;
    println!(
        "\nMini-batches of {BATCH} (the sweep's default), same epochs and rounds:\n\n{:>3} {:>4}  {:<12} {:>9} {:>9} {:>8} {:>7} {:>8} {:>9} {:>8}",
        "D", "d_z", "loss", "dfdx ms", "fused ms", "f/dfdx", "MFLOP", "GFLOP/s", "floor ms", "f/floor"
    );
    for d in [9, 21] {
        for dz in [2, 9] {
            for metric in [false, true] {
                let reference = ours(Engine::Dfdx, d, dz, metric, Some(BATCH));
                let ms = ours(Engine::Fused, d, dz, metric, Some(BATCH));
                let label = if metric { "+ D_z + C_z" } else { "plain" };
                let flops = epoch_matmul_flops(d, dz, metric, Engine::Fused, BATCH);
                let floor = flops / (peak * 1e6);
                println!(
                    "{d:>3} {dz:>4}  {label:<12} {reference:>9.3} {ms:>9.3} {:>8.2} {:>7.1} {:>8.2} {floor:>9.3} {:>8.2}",
                    ms / reference,
                    flops / 1e6,
                    flops / (ms * 1e6),
                    ms / floor
                );
            }
        }
    }
}
