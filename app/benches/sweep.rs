//! Cells per minute of the shipped study, and the whole study's projected wall time.
//!
//! `cargo bench -p synergy --bench sweep` (after `cargo build --workspace --release`, for the
//! plugins) runs one slice of `synergy study` on the bundled data as a whole process —
//! `--shard 1/N` of both parts, so the slice samples every model, latent size and seed of the
//! table — into a temporary folder, then projects the full study (every cell, the grid with its
//! Table 5.1 simulation and the KL study on both joint scales) from the slice's cells per
//! minute, on this machine's cores (the slice's sample test and reference rows included, so
//! the projection is an upper bound). `SYNERGY_BENCH_SHARDS` sets N (default 25: about 24 of the
//! 592 cells).

use std::time::Instant;

fn cells(dir: &std::path::Path) -> (usize, f64) {
    let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let list = v.as_array().expect("cells");
    let seconds = list.iter().filter_map(|c| c["seconds"].as_f64()).sum();
    (list.len(), seconds)
}

fn main() {
    let shards: usize = std::env::var("SYNERGY_BENCH_SHARDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(25);
    let out = std::env::temp_dir().join(format!("synergy-sweep-bench-{}", std::process::id()));
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_synergy"));
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let started = Instant::now();
    let o = std::process::Command::new(bin)
        .current_dir(&repo)
        .args(["study", "--shard", &format!("1/{shards}"), "--out"])
        .arg(&out)
        .output()
        .expect("synergy runs");
    let wall = started.elapsed().as_secs_f64();
    assert!(
        o.status.success(),
        "the study slice failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (grid, grid_s) = cells(&out.join("grid"));
    let (kl_unit, kl_unit_s) = cells(&out.join("kl"));
    let (kl_degrees, kl_degrees_s) = cells(&out.join("kl-degrees"));
    let (kl, kl_s) = (kl_unit + kl_degrees, kl_unit_s + kl_degrees_s);
    let done = grid + kl;
    // The whole default study's cells (d_z 2–9, 3 seeds, both hands): the grid's 4 CVAE
    // columns × 8 × 3 and PCA × 8, and the KL study's 4 weights × 8 × 3 on each of its two
    // joint scales. The slice is every N-th cell of each part.
    let whole = 2 * (4 * 8 * 3 + 8) + 2 * 2 * (4 * 8 * 3);
    let per_minute = done as f64 / (wall / 60.0);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "synergy study --shard 1/{shards} on the bundled data ({cores} cores): {done} cells \
         ({grid} grid with simulation, {kl} KL) in {wall:.1} s wall"
    );
    println!(
        "{:<34} {:>10}\n{:<34} {:>10.1}\n{:<34} {:>10.1}\n{:<34} {:>10.1}\n{:<34} {:>10.1}",
        "figure",
        "value",
        "cells per minute (wall)",
        per_minute,
        "core-seconds per grid cell",
        grid_s / grid.max(1) as f64,
        "core-seconds per KL cell",
        kl_s / kl.max(1) as f64,
        "projected full study, minutes",
        whole as f64 / per_minute,
    );
    println!(
        "target: the full study in 15 minutes or less (issue 30): {:.1}× away",
        (whole as f64 / per_minute) / 15.0
    );
    let _ = std::fs::remove_dir_all(&out);
}
