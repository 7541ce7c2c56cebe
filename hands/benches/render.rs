//! Frames per second of off-screen rendering for a 9-step sequence at 640×480 per quality
//! setting (render alone; render + PNG encoded on every core; one scene and OSMesa context per
//! core), beside the Python `mujoco` package's `Renderer`
//! (MUJOCO_GL=osmesa) on the same scene (the same MJCF text, the same joint angles) when `$SYNERGY_BENCH_PYTHON` (default `python3`) can
//! import mujoco; and `mj_step` per second of each hand's scene.
//!
//! `cargo bench -p synergy-hands --bench render` (`SYNERGY_BENCH_HANDS=icub,shadow` times only
//! those hands).

use std::process::Command;
use std::time::Instant;

use synergy_hands::mjcf::{scene, Quality};
use synergy_hands::render::Renderer;
use synergy_hands::sim::Simulation;
use synergy_hands::Hand;

const STEPS: usize = 9;
const ROUNDS: usize = 3;

/// A 9-step joint-space interpolation from the hand's lower limits to mid-range.
fn sequence(hand: Hand) -> Vec<Vec<f64>> {
    let joints = hand.spec().joints;
    (0..STEPS)
        .map(|k| {
            let t = k as f64 / (STEPS - 1) as f64;
            joints
                .iter()
                .map(|j| j.min_deg + t * 0.5 * j.span_deg())
                .collect()
        })
        .collect()
}

fn ours(hand: Hand, quality: Quality, dir: &std::path::Path) -> (f64, f64) {
    let mut sim = Simulation::hand(hand, quality).expect("scene");
    let mut r = Renderer::new(&sim, 640, 480).expect("renderer");
    let seq = sequence(hand);
    let (mut render_s, mut total_s) = (0.0, 0.0);
    for round in 0..=ROUNDS {
        let start = Instant::now();
        let mut render = 0.0;
        let mut frames = Vec::with_capacity(seq.len());
        for p in &seq {
            sim.set_posture(hand, p).expect("posture");
            let t = Instant::now();
            frames.push(r.render(&mut sim).expect("frame"));
            render += t.elapsed().as_secs_f64();
        }
        // PNG encoding on every core (`synergy render` encodes on one thread beside the
        // renderer, keeping memory to a few frames; this row is the faster bound).
        let files: Vec<_> = (0..frames.len())
            .map(|k| dir.join(format!("f{k}.png")))
            .collect();
        synergy_hands::render::save_pngs(&frames, &files, &mut |_| {}).expect("png");
        if round > 0 {
            render_s += render;
            total_s += start.elapsed().as_secs_f64();
        }
    }
    let frames = (STEPS * ROUNDS) as f64;
    (frames / render_s, frames / total_s)
}

/// A posture as the scene's joint angles by name (radians): what the Python peer sets.
fn model_joints(hand: Hand, degrees: &[f64]) -> Vec<(String, f64)> {
    hand.spec()
        .to_model(degrees)
        .expect("posture")
        .joints
        .into_iter()
        .map(|(n, r)| (n.to_string(), r))
        .collect()
}

/// Frames per second rendering the sequence on every core at once, one simulation and one
/// OSMesa context per thread (frames of a posture sequence are independent), PNG included.
fn ours_parallel(hand: Hand, quality: Quality, dir: &std::path::Path) -> f64 {
    let seq = sequence(hand);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Every thread sets up its scene and context and renders its share once before the clock
    // starts (the barrier), as the single-context figures exclude set-up too.
    let barrier = std::sync::Barrier::new(threads + 1);
    std::thread::scope(|scope| {
        for t in 0..threads {
            let (seq, barrier) = (&seq, &barrier);
            scope.spawn(move || {
                let mut sim = Simulation::hand(hand, quality).expect("scene");
                let mut r = Renderer::new(&sim, 640, 480).expect("renderer");
                for round in 0..=ROUNDS {
                    if round == 1 {
                        barrier.wait();
                    }
                    for (k, p) in seq.iter().enumerate().skip(t).step_by(threads) {
                        sim.set_posture(hand, p).expect("posture");
                        let frame = r.render(&mut sim).expect("frame");
                        frame.save_png(&dir.join(format!("q{k}.png"))).expect("png");
                    }
                }
                barrier.wait();
            });
        }
        barrier.wait();
        let start = Instant::now();
        barrier.wait();
        (STEPS * ROUNDS) as f64 / start.elapsed().as_secs_f64()
    })
}

fn python_fps(hand: Hand, quality: Quality, dir: &std::path::Path) -> Result<f64, String> {
    let python = std::env::var("SYNERGY_BENCH_PYTHON").unwrap_or_else(|_| "python3".into());
    let xml = dir.join("scene.xml");
    let text = scene(hand, quality).map_err(|e| e.to_string())?;
    std::fs::write(&xml, text).map_err(|e| e.to_string())?;
    let script = r#"
import sys, time, json
import mujoco
m = mujoco.MjModel.from_xml_path(sys.argv[1]); d = mujoco.MjData(m)
r = mujoco.Renderer(m, 480, 640)
seq = json.loads(sys.argv[2]); out = sys.argv[3]
from PIL import Image
def frame(k, p):
    for n, a in p:
        d.qpos[m.jnt_qposadr[m.joint(n).id]] = a
    mujoco.mj_forward(m, d); r.update_scene(d, camera=0)
    Image.fromarray(r.render()).save(f"{out}/p{k}.png")
for k, p in enumerate(seq): frame(k, p)
t = time.perf_counter()
for _ in range(3):
    for k, p in enumerate(seq): frame(k, p)
print(len(seq) * 3 / (time.perf_counter() - t))
"#;
    let steps: Vec<String> = sequence(hand)
        .iter()
        .map(|p| {
            let joints: Vec<String> = model_joints(hand, p)
                .iter()
                .map(|(n, r)| format!("[\"{n}\",{r}]"))
                .collect();
            format!("[{}]", joints.join(","))
        })
        .collect();
    let seq = format!("[{}]", steps.join(","));
    let out = Command::new(&python)
        .env("MUJOCO_GL", "osmesa")
        .args([
            "-c",
            script,
            xml.to_str().unwrap_or(""),
            &seq,
            dir.to_str().unwrap_or(""),
        ])
        .output()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        // Python's "Exception ignored" blocks at exit (mujoco's OSMesa context freed after
        // its module) come after the real error; name the error.
        let err = err.split("Exception ignored").next().unwrap_or("");
        return Err(err.trim().lines().last().unwrap_or("failed").to_string());
    }
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .map_err(|e| format!("{e}"))
}

fn main() {
    let dir = std::env::temp_dir().join(format!("synergy-render-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    println!("9-step sequence at 640×480, {ROUNDS} timed rounds; fps = frames per second\n");
    println!(
        "{:<7} {:<8} {:>11} {:>15} {:>15} {:>15} {:>8} {:>8}",
        "hand",
        "quality",
        "render fps",
        "render+PNG fps",
        "parallel fps",
        "Python fps",
        "ratio",
        "parallel"
    );
    let only = std::env::var("SYNERGY_BENCH_HANDS").ok();
    let hands: Vec<Hand> = Hand::all()
        .into_iter()
        .filter(|h| {
            only.as_ref()
                .is_none_or(|o| o.split(',').any(|id| id == h.id()))
        })
        .collect();
    for &hand in &hands {
        for (q, name) in [
            (Quality::Fast, "fast"),
            (Quality::Default, "default"),
            (Quality::High, "high"),
        ] {
            let (render, export) = ours(hand, q, &dir);
            let parallel = ours_parallel(hand, q, &dir);
            let (py, ratio, pratio) = match python_fps(hand, q, &dir) {
                Ok(p) => (
                    format!("{p:.1}"),
                    format!("{:.2}", export / p),
                    format!("{:.2}", parallel / p),
                ),
                Err(e) => {
                    eprintln!("Python peer skipped: {e}");
                    ("—".into(), "—".into(), "—".into())
                }
            };
            println!(
                "{:<7} {:<8} {render:>11.1} {export:>15.1} {parallel:>15.1} {py:>15} {ratio:>8} {pratio:>8}",
                hand.id(),
                name
            );
        }
    }
    println!();
    for &hand in &hands {
        let mut sim = Simulation::hand(hand, Quality::Fast).expect("scene");
        let t = Instant::now();
        sim.step(20_000);
        println!(
            "mj_step, {} scene: {:.0} steps/s",
            hand.id(),
            20_000.0 / t.elapsed().as_secs_f64()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
