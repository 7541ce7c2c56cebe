//! A regrasp rendered off-screen: frames after every step and a contact sheet, as PNG files.

use std::path::{Path, PathBuf};

use synergy_hands::grasp::Replay;
use synergy_hands::judge::Verdict;
use synergy_hands::render::Frame;

use crate::dataset::Dataset;

use super::replay::{scene_of, verdict, Task};

/// A rendered replay.
#[derive(Debug)]
pub struct Rendered {
    /// How the replay ended, with its measurements.
    pub verdict: Verdict,
    /// What the replay observed.
    pub replay: Replay,
    /// The frames: the start grasp, then one after every control step.
    pub frames: Vec<Frame>,
    /// Where they were written, in order.
    pub files: Vec<PathBuf>,
}

/// Replay `targets` for `task`, rendering a `width`×`height` frame at the start and after
/// every step, and write them to `dir` (created) as `frame_NNN.png` plus `sheet.png`.
/// `on_progress(done, total)` hears of every frame rendered.
pub fn render_replay(
    ds: &Dataset,
    task: Task,
    targets: &[Vec<f64>],
    dir: &Path,
    (width, height): (u32, u32),
    on_progress: &mut dyn FnMut(usize, usize),
) -> Result<Rendered, String> {
    let (mut scene, pose) = scene_of(ds, task.start, task.physics)?;
    let mut renderer = scene.renderer(width, height).map_err(|e| e.to_string())?;
    let (replay, frames) = scene
        .replay_frames_with_progress(
            ds.grasp(task.start),
            &pose,
            targets,
            &mut renderer,
            on_progress,
        )
        .map_err(|e| e.to_string())?;
    let files = write_frames(dir, &frames, &mut |_, _, _| {})?;
    let verdict = verdict(ds, &mut scene, task, targets, &replay)?;
    Ok(Rendered {
        verdict,
        replay,
        frames,
        files,
    })
}

/// Write frames to `dir` (created) as `frame_000.png`, … and a contact sheet `sheet.png` (for
/// a single frame too); `on_saved(k, total, file)` hears of each frame file written, in the
/// order they finish (frames are encoded on every core).
pub fn write_frames(
    dir: &Path,
    frames: &[Frame],
    on_saved: &mut dyn FnMut(usize, usize, &Path),
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let files: Vec<PathBuf> = (0..frames.len())
        .map(|k| dir.join(format!("frame_{k:03}.png")))
        .collect();
    synergy_hands::render::save_pngs(frames, &files, &mut |k| {
        on_saved(k, frames.len(), &files[k])
    })
    .map_err(|e| e.to_string())?;
    // A contact sheet for every render, a single frame too (shrunk like the others).
    if !frames.is_empty() {
        let cols = (frames.len() as f64).sqrt().ceil() as usize;
        if let Some(sheet) = synergy_hands::render::contact_sheet(frames, cols, 2) {
            sheet
                .save_png(&dir.join("sheet.png"))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(files)
}
