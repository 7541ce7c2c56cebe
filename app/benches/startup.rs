//! Start-up as whole processes, against `synergy --version` in the same run (issue 30's
//! target: within 1.5× of it with the four shipped plugins installed).
//!
//! `cargo build --workspace --release && cargo bench -p synergy --bench startup`: each command
//! 9 times after a warm-up, the median wall time and its ratio to `--version`. Plugin
//! descriptions come from a fresh cache folder filled by the warm-up ("cached"), or with the
//! cache turned off ("no cache": a worker per plugin, as before the cache).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const RUNS: usize = 9;

fn median_wall(bin: &Path, args: &[&str], cache: &str) -> Duration {
    let run = || {
        let start = Instant::now();
        let status = Command::new(bin)
            .args(args)
            .env("SYNERGY_CACHE_DIR", cache)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .expect("synergy runs");
        assert!(status.success(), "{args:?} failed");
        start.elapsed()
    };
    run(); // warm-up (fills the cache)
    let mut times: Vec<Duration> = (0..RUNS).map(|_| run()).collect();
    times.sort();
    times[RUNS / 2]
}

fn main() {
    let exe = std::env::current_exe().expect("exe");
    let dir: PathBuf = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target folder")
        .to_path_buf();
    let bin = dir.join("synergy");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let data = root.join("data/icub.csv");
    let tmp = std::env::temp_dir().join(format!("synergy-startup-bench-{}", std::process::id()));
    let cache = tmp.join("cache");
    let cache = cache.to_str().expect("utf-8");
    let model = tmp.join("model");
    let model = model.to_str().expect("utf-8");
    let data = data.to_str().expect("utf-8");
    let train = [
        "train",
        "--data",
        data,
        "--out",
        model,
        "--epochs",
        "1",
        "--metric",
        "metric1-object-spread",
        "--w-dz",
        "1",
        "--force",
    ];
    let peer = median_wall(&bin, &["--version"], cache);
    println!(
        "{:<44} {:>10} {:>14}",
        "command (median of 9)", "wall ms", "÷ --version"
    );
    let row = |name: &str, t: Duration| {
        println!(
            "{name:<44} {:>10.1} {:>14.2}",
            t.as_secs_f64() * 1e3,
            t.as_secs_f64() / peer.as_secs_f64()
        );
    };
    row("synergy --version", peer);
    for (name, args, cache) in [
        ("hands list", &["hands", "list"][..], cache),
        ("plugins list (cached)", &["plugins", "list"][..], cache),
        ("plugins list (no cache)", &["plugins", "list"][..], "off"),
        ("train 1 epoch, metric1 (cached)", &train[..], cache),
        ("train 1 epoch, metric1 (no cache)", &train[..], "off"),
    ] {
        row(name, median_wall(&bin, args, cache));
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
