//! A plugin whose `fault` parameter picks how it misbehaves, for the host's fault tests:
//! 0 a valid G (the identity), 1 panic, 2 NaN, 3 one number short, 4 asymmetric,
//! 5 symmetric but not positive definite, 6 an error value, 7 a valid G after 3 s (a slow
//! plugin), 8 `abort()`, 9 a segfault (a write through a null pointer), 10 a valid G after
//! 30 s (a hung plugin), 11 prints to stdout, then a valid G, 12 a negative definite G (−I),
//! 13 forks a `sleep 117` that holds the worker's pipes, then hangs, 14 writes to stderr without
//! end, 15 prints a panic's message and aborts (what a panic under `panic = "abort"` does).

use synergy_plugin_api::{export_metric, DatasetView, MetricPlugin, ParamSpec, Params};

/// A library slow to load, as one whose constructor hangs is until the host's time limit:
/// with `SYNERGY_TEST_FAULTY_LOAD_MS` set, loading it (in a worker) sleeps that long.
#[used]
#[link_section = ".init_array"]
static SLOW_LOAD: extern "C" fn() = slow_load;

extern "C" fn slow_load() {
    let ms = std::env::var("SYNERGY_TEST_FAULTY_LOAD_MS").ok().and_then(|v| v.parse::<u64>().ok());
    if let Some(ms) = ms {
        std::thread::sleep(std::time::Duration::from_millis(ms));
    }
}

pub struct Faulty;

impl MetricPlugin for Faulty {
    const NAME: &'static str = "test-faulty";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const DESCRIPTION: &'static str = "misbehaves on request (tests only)";

    fn params() -> Vec<ParamSpec> {
        vec![ParamSpec::integer("fault", 0, 0, 15, "which fault to show")]
    }

    fn metric_tensor(_: &DatasetView<'_>, dz: usize, p: &Params) -> Result<Vec<f64>, String> {
        let identity: Vec<f64> = (0..dz * dz).map(|k| if k % (dz + 1) == 0 { 1.0 } else { 0.0 }).collect();
        let mut g = identity.clone();
        match p.get("fault")? as i64 {
            0 => {}
            1 => panic!("deliberate panic"),
            2 => g[1] = f64::NAN,
            3 => {
                g.pop();
            }
            4 => g[1] = 0.5,
            5 => g = (0..dz * dz).map(|k| if k % (dz + 1) == 0 { 1.0 } else { 2.0 }).collect(),
            7 => std::thread::sleep(std::time::Duration::from_secs(3)),
            8 => std::process::abort(),
            // SAFETY: none; the crash is the point.
            9 => unsafe { std::ptr::write_volatile(std::ptr::null_mut::<u64>(), 1) },
            10 => std::thread::sleep(std::time::Duration::from_secs(30)),
            11 => println!("noise on stdout from a plugin"),
            12 => g.iter_mut().for_each(|v| *v = -*v),
            13 => {
                // The child inherits stdout and stderr: the host sees no end of its pipes
                // while it lives.
                let _ = std::process::Command::new("sleep").arg("117").spawn();
                std::thread::sleep(std::time::Duration::from_secs(30));
            }
            14 => loop {
                eprintln!("a plugin that will not stop talking, line after line after line");
            },
            15 => {
                eprintln!("thread '<unnamed>' panicked at src/lib.rs:9:5:\nthe table of grasps is empty");
                std::process::abort();
            }
            _ => return Err("deliberate error".into()),
        }
        Ok(g)
    }
}

export_metric!(Faulty);
