//! Draw time of every TUI screen, and startup to the first frame.
//!
//! `cargo bench -p synergy --bench tui` drives the app on the bundled iCub dataset the way a
//! user would (train 1000 epochs, pick a pair, simulate and render it), then times frames of
//! each screen on a headless terminal at 80×24, 120×40 and 200×50. The peer in the same run is
//! an empty frame of the same size (what ratatui itself costs per frame: buffer diff and
//! flush to the test backend); the ratio says what the screen adds. Startup is timed in
//! process (load the dataset, discover plugins, first frame) and as a whole `synergy tui
//! --replay` process.

use std::hint::black_box;
use std::time::{Duration, Instant};

use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use synergy::tui::{App, Workbench};

fn key(c: char) -> KeyEvent {
    KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE)
}

fn press(app: &mut App, keys: &str) {
    for k in keys.split(' ') {
        let ev = match k {
            "Enter" => KeyEvent::new(KeyCode::Enter, KeyModifiers::NONE),
            "C-u" => KeyEvent::new(KeyCode::Char('u'), KeyModifiers::CONTROL),
            s if s.chars().count() == 1 => key(s.chars().next().unwrap_or(' ')),
            s => {
                for c in s.chars() {
                    app.handle_key(key(c));
                }
                continue;
            }
        };
        app.handle_key(ev);
    }
}

fn wait(app: &mut App) {
    while app.busy() {
        std::thread::sleep(Duration::from_millis(5));
        app.tick();
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median and 95th percentile of a frame's time, ms.
fn time_frames(
    t: &mut Terminal<TestBackend>,
    draw: &mut dyn FnMut(&mut ratatui::Frame),
) -> (f64, f64) {
    for _ in 0..10 {
        t.draw(|f| draw(f)).expect("draw");
    }
    let mut v = Vec::new();
    let started = Instant::now();
    while v.len() < 50 || (started.elapsed() < Duration::from_millis(400) && v.len() < 2000) {
        let t0 = Instant::now();
        t.draw(|f| draw(f)).expect("draw");
        v.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let p95 = {
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        s[(s.len() * 95 / 100).min(s.len() - 1)]
    };
    (median(v), p95)
}

fn main() {
    let out = tempfile_dir();
    // Startup in process: the dataset, then the first frame at 200×50 (the plugins are
    // described in the background meanwhile).
    let mut startup = Vec::new();
    for _ in 0..5 {
        let t0 = Instant::now();
        let wb = Workbench::new(None, Vec::new(), out.clone()).expect("bundled dataset");
        let mut app = App::new(wb);
        let mut t = Terminal::new(TestBackend::new(200, 50)).expect("terminal");
        t.draw(|f| app.draw(f)).expect("draw");
        startup.push(t0.elapsed().as_secs_f64() * 1e3);
        black_box(&app);
    }

    let mut wb = Workbench::new(None, Vec::new(), out.clone()).expect("bundled dataset");
    wb.wait_for_plugins();
    let mut app = App::new(wb);
    // Train 1000 epochs (a full loss history for the chart), pick a pair, simulate, render.
    press(&mut app, "3 j j Enter C-u 1000 Enter s");
    wait(&mut app);
    press(&mut app, "5 r 6 s");
    wait(&mut app);
    press(&mut app, "r");
    wait(&mut app);
    // The shipped study grid in the results table too (208 cells), as a heavy Results screen.
    press(&mut app, "4 o Enter");
    assert!(
        app.wb.runs.len() == 1 && app.wb.pair.is_some(),
        "the bench set-up did not finish a run and a pair"
    );
    let cells = app.wb.sweep.as_ref().map_or(0, |s| s.1.len());

    println!(
        "TUI draw time per frame, bundled iCub dataset (N = 536), one run of 1000 epochs, \
         {cells} sweep cells in Results"
    );
    println!(
        "{:<10} {:>8} {:>11} {:>9} {:>13} {:>7}",
        "screen", "size", "median ms", "p95 ms", "empty frame", "ratio"
    );
    let mut heaviest = (String::new(), 0.0f64);
    for (w, h) in [(80u16, 24u16), (120, 40), (200, 50)] {
        let mut t = Terminal::new(TestBackend::new(w, h)).expect("terminal");
        let (empty, _) = time_frames(&mut t, &mut |f| {
            f.render_widget(ratatui::widgets::Clear, f.area())
        });
        for (k, name) in [
            "Dataset", "Metrics", "Train", "Results", "Latent", "Regrasp",
        ]
        .iter()
        .enumerate()
        {
            app.handle_key(key((b'1' + k as u8) as char));
            let (med, p95) = time_frames(&mut t, &mut |f| app.draw(f));
            if (w, h) == (200, 50) && med > heaviest.1 {
                heaviest = (name.to_string(), med);
            }
            println!(
                "{:<10} {:>8} {:>11.3} {:>9.3} {:>13.3} {:>7.1}",
                name,
                format!("{w}×{h}"),
                med,
                p95,
                empty,
                med / empty.max(1e-9)
            );
        }
    }
    println!(
        "heaviest at 200×50: {} {:.3} ms per frame (target < 5 ms)",
        heaviest.0, heaviest.1
    );

    // Responsiveness while a training runs on its job thread: key press to finished frame.
    press(&mut app, "3 j j Enter C-u 100000 Enter s");
    let mut t = Terminal::new(TestBackend::new(200, 50)).expect("terminal");
    let mut latency = Vec::new();
    for k in 0..300 {
        let t0 = Instant::now();
        app.handle_key(key(if k % 2 == 0 { '4' } else { '3' }));
        app.tick();
        t.draw(|f| app.draw(f)).expect("draw");
        latency.push(t0.elapsed().as_secs_f64() * 1e3);
        std::thread::sleep(Duration::from_millis(5));
    }
    press(&mut app, "3 c");
    wait(&mut app);
    let mut sorted = latency.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "key to frame while training runs (200×50, Train and Results screens): median {:.3} ms, max {:.3} ms (budget 50 ms)",
        median(latency),
        sorted[sorted.len() - 1]
    );
    // A job's result to the frame that shows it: `b` loads the other hand's bundled dataset
    // on the job thread; the loop below is the event loop's (tick, draw on news, else poll
    // every 25 ms). Timed: the key to the first frame showing the loaded data, and the same
    // load done directly (its own cost), so the difference is what the loop adds.
    let mut shown = Vec::new();
    let mut direct = Vec::new();
    for k in 0..6 {
        press(&mut app, "1");
        let (hand, path) = if k % 2 == 0 {
            (
                "Shadow · N=438",
                synergy::dataset::bundled(synergy_hands::Hand::named("shadow").expect("bundled")),
            )
        } else {
            (
                "iCub · N=536",
                synergy::dataset::bundled(synergy_hands::Hand::named("icub").expect("bundled")),
            )
        };
        let t0 = Instant::now();
        let _ = black_box(synergy::dataset::load(&path, &Default::default()));
        direct.push(t0.elapsed().as_secs_f64() * 1e3);
        let t0 = Instant::now();
        app.handle_key(key('b'));
        loop {
            if app.tick() {
                t.draw(|f| app.draw(f)).expect("draw");
                let text: String = t
                    .backend()
                    .buffer()
                    .content()
                    .iter()
                    .map(|c| c.symbol())
                    .collect();
                if text.contains(hand) {
                    break;
                }
            }
            std::thread::sleep(Duration::from_millis(25));
        }
        shown.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "job result to frame (`b` loads the other bundled dataset, 200×50): key to the frame showing it median {:.1} ms; the load alone {:.1} ms; the loop adds {:.1} ms (poll 25 ms)",
        median(shown.clone()),
        median(direct.clone()),
        median(shown) - median(direct)
    );
    println!(
        "startup to first frame, in process (dataset + plugins + first 200×50 frame): median {:.1} ms of {} (target < 200 ms)",
        median(startup.clone()),
        startup.len()
    );

    // The whole process: exec, dynamic loading, dataset, plugins, one frame, exit.
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_synergy"));
    {
        let script = out.join("first-frame.keys");
        std::fs::write(&script, "assert 1 Dataset\n").expect("script");
        let mut runs = Vec::new();
        for _ in 0..5 {
            let t0 = Instant::now();
            let o = std::process::Command::new(bin)
                .args(["tui", "--replay"])
                .arg(&script)
                .args(["--size", "200x50", "--out"])
                .arg(&out)
                .output()
                .expect("synergy runs");
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            runs.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        println!(
            "startup to first frame, whole process (`synergy tui --replay`, exit included): median {:.1} ms of {}",
            median(runs.clone()),
            runs.len()
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

fn tempfile_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("synergy-tui-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}
