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
    on_progress: &mut dyn FnMut(usize, usize) -> bool,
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

/// Whether a file name is one a render writes.
fn is_render_file(name: &str) -> bool {
    name == "sheet.png"
        || name
            .strip_prefix("frame_")
            .and_then(|n| n.strip_suffix(".png"))
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// Refuse a folder a render must not replace: one holding anything but an earlier render's
/// frames and sheet (a render replaces its folder whole, so a shorter one leaves no stale
/// frames, and nothing of the user's may go with it). A folder that does not exist is fine.
pub fn check_render_folder(dir: &Path) -> Result<(), String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return if dir.exists() {
            Err(format!("{} cannot be read", dir.display()))
        } else {
            Ok(())
        };
    };
    for e in entries {
        let e = e.map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
        let name = e.file_name().to_string_lossy().to_string();
        if !is_render_file(&name) {
            return Err(format!(
                "{} holds {name}, which is not a frame of an earlier render: choose a new or empty folder",
                dir.display()
            ));
        }
    }
    Ok(())
}

/// Frames a contact sheet shows at most.
pub const SHEET_FRAMES: usize = 64;

/// Which of `n` frames a contact sheet shows: all up to [`SHEET_FRAMES`], else that many
/// evenly spaced, the first and the last among them.
pub fn sheet_frames(n: usize) -> Vec<usize> {
    if n <= SHEET_FRAMES {
        return (0..n).collect();
    }
    (0..SHEET_FRAMES)
        .map(|k| (k as f64 * (n - 1) as f64 / (SHEET_FRAMES - 1) as f64).round() as usize)
        .collect()
}

/// Write frames to `dir` as `frame_000.png`, … and a contact sheet `sheet.png` (for a single
/// frame too), as a whole: into a hidden staging sibling that then takes `dir`'s place
/// ([`crate::folder::replace_folder`]), so a kill or a full disk leaves the earlier render
/// whole and a new one appears complete or not at all. The caller should hold `dir`'s
/// [`crate::folder::FolderLock`]. `on_saved(k, total, file)` hears of each frame written (by
/// its final name), in the order they finish (frames are encoded on every core).
pub fn write_frames(
    dir: &Path,
    frames: &[Frame],
    on_saved: &mut dyn FnMut(usize, usize, &Path),
) -> Result<Vec<PathBuf>, String> {
    check_render_folder(dir)?;
    let files: Vec<PathBuf> = (0..frames.len())
        .map(|k| dir.join(format!("frame_{k:03}.png")))
        .collect();
    crate::folder::replace_folder(dir, |stage| write_into(stage, frames, &files, on_saved))?;
    Ok(files)
}

/// The frames and the sheet written into `stage`; `files` are their final names.
fn write_into(
    stage: &Path,
    frames: &[Frame],
    files: &[PathBuf],
    on_saved: &mut dyn FnMut(usize, usize, &Path),
) -> Result<(), String> {
    let staged: Vec<PathBuf> = (0..frames.len())
        .map(|k| stage.join(format!("frame_{k:03}.png")))
        .collect();
    synergy_hands::render::save_pngs(frames, &staged, &mut |k| {
        on_saved(k, frames.len(), &files[k])
    })
    .map_err(|e| e.to_string())?;
    let dir = stage;
    // A contact sheet for every render, a single frame too (shrunk like the others), of at
    // most SHEET_FRAMES frames evenly spaced (first and last kept): a long sequence's sheet
    // stays a picture, not gigabytes.
    if !frames.is_empty() {
        let picked: Vec<Frame> = sheet_frames(frames.len())
            .into_iter()
            .map(|k| frames[k].clone())
            .collect();
        let cols = (picked.len() as f64).sqrt().ceil() as usize;
        if let Some(sheet) = synergy_hands::render::contact_sheet(&picked, cols, 2) {
            sheet
                .save_png(&dir.join("sheet.png"))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_render_sheet_shows_evenly_spaced_frames_with_both_ends() {
        assert_eq!(sheet_frames(3), vec![0, 1, 2]);
        assert_eq!(sheet_frames(SHEET_FRAMES).len(), SHEET_FRAMES);
        let picked = sheet_frames(100_000);
        assert_eq!(picked.len(), SHEET_FRAMES);
        assert_eq!((picked[0], picked[SHEET_FRAMES - 1]), (0, 99_999));
        assert!(picked.windows(2).all(|w| w[1] > w[0]));
    }
}
