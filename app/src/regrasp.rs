//! Regrasps as the CLI and the TUI run them: a sequence of joint targets replayed in MuJoCo
//! from a recorded grasp (posture and object pose), judged by contact, optionally rendered to
//! PNG frames.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use synergy_hands::grasp::{GraspScene, ReplayOutcome, ReplayStep};
use synergy_hands::render::Frame;

use crate::dataset::Dataset;

/// One line saying how a replay ended.
pub fn outcome_text(o: &ReplayOutcome) -> String {
    match o {
        ReplayOutcome::Success => {
            "success: the object stayed in contact at every step and is held at the end".into()
        }
        ReplayOutcome::ContactLost { step } => format!("failure: contact lost at step {step}"),
        ReplayOutcome::Dropped { step } => format!("failure: object dropped at step {step}"),
        ReplayOutcome::NotHeld { fingers } => {
            format!("failure: only {fingers} finger(s) hold the object at the end")
        }
    }
}

/// Decoded path rows (degrees) as joint targets, clamped to the hand's joint ranges: a decoder
/// may overshoot a limit slightly, and the simulated hand cannot go there either.
pub fn targets_within_limits(ds: &Dataset, grasps: &DMatrix<f64>) -> Vec<Vec<f64>> {
    grasps
        .row_iter()
        .map(|r| {
            r.iter()
                .zip(ds.spec().joints)
                .map(|(v, j)| v.clamp(j.min_deg, j.max_deg))
                .collect()
        })
        .collect()
}

/// The scene of grasp `start`'s object, with its recorded object pose.
fn scene_of(ds: &Dataset, start: usize) -> Result<(GraspScene, [f64; 7]), String> {
    let poses = ds.poses().ok_or(
        "the dataset has no object poses (obj_* columns): a regrasp starts from a recorded grasp",
    )?;
    let object = synergy_hands::object(ds.labels()[start].object).ok_or("unknown object")?;
    Ok((GraspScene::new(ds.hand(), object)?, poses[start]))
}

/// Replay `targets` (degrees) from grasp `start`.
pub fn replay(
    ds: &Dataset,
    start: usize,
    targets: &[Vec<f64>],
) -> Result<(ReplayOutcome, Vec<ReplayStep>), String> {
    let (mut scene, pose) = scene_of(ds, start)?;
    Ok(scene.replay(ds.grasp(start), &pose, targets))
}

/// A rendered replay.
#[derive(Debug)]
pub struct Rendered {
    /// How the replay ended.
    pub outcome: ReplayOutcome,
    /// The frames: the start grasp, then one after every control step.
    pub frames: Vec<Frame>,
    /// Where they were written, in order.
    pub files: Vec<PathBuf>,
}

/// Replay `targets` from grasp `start`, rendering a `width`×`height` frame at the start and
/// after every step, and write them to `dir` (created) as `frame_NNN.png` plus `sheet.png`.
/// `on_progress(done, total)` hears of every frame rendered.
pub fn render_replay(
    ds: &Dataset,
    start: usize,
    targets: &[Vec<f64>],
    dir: &Path,
    (width, height): (u32, u32),
    on_progress: &mut dyn FnMut(usize, usize),
) -> Result<Rendered, String> {
    let (mut scene, pose) = scene_of(ds, start)?;
    let mut renderer = scene.renderer(width, height).map_err(|e| e.to_string())?;
    let (outcome, _, frames) = scene
        .replay_frames_with_progress(ds.grasp(start), &pose, targets, &mut renderer, on_progress)
        .map_err(|e| e.to_string())?;
    let files = write_frames(dir, &frames, &mut |_, _, _| {})?;
    Ok(Rendered {
        outcome,
        frames,
        files,
    })
}

/// Write frames to `dir` (created) as `frame_000.png`, … and, for more than one, a contact
/// sheet `sheet.png`; `on_saved(k, total, file)` hears of each file written.
pub fn write_frames(
    dir: &Path,
    frames: &[Frame],
    on_saved: &mut dyn FnMut(usize, usize, &Path),
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut files = Vec::with_capacity(frames.len());
    for (k, f) in frames.iter().enumerate() {
        let file = dir.join(format!("frame_{k:03}.png"));
        f.save_png(&file).map_err(|e| e.to_string())?;
        on_saved(k, frames.len(), &file);
        files.push(file);
    }
    if frames.len() > 1 {
        let cols = (frames.len() as f64).sqrt().ceil() as usize;
        if let Some(sheet) = synergy_hands::render::contact_sheet(frames, cols, 2) {
            sheet
                .save_png(&dir.join("sheet.png"))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(files)
}
