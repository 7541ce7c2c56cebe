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
    /// The frames (the start grasp, then one after every control step) when asked to keep
    /// them (a preview), else none: they are on disk.
    pub frames: Vec<Frame>,
    /// Where they were written, in order.
    pub files: Vec<PathBuf>,
}

/// Replay `targets` for `task`, rendering a `width`×`height` frame at the start and after
/// every step, and write them to `dir` (created) as `frame_NNN.png` plus `sheet.png`, each
/// frame as it is rendered ([`write_frames_streamed`]); with `keep_frames` they are also
/// returned. `on_progress(done, total)` hears of every frame rendered and returns whether to
/// go on (`false`: nothing is written).
pub fn render_replay(
    ds: &Dataset,
    task: Task,
    targets: &[Vec<f64>],
    dir: &Path,
    (width, height): (u32, u32),
    keep_frames: bool,
    on_progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<Rendered, String> {
    let (mut scene, pose) = scene_of(ds, task.start, task.physics)?;
    let mut renderer = scene.renderer(width, height).map_err(|e| e.to_string())?;
    let total = targets.len() + 1;
    let (mut kept, mut done) = (Vec::new(), 0);
    let (replay, files) = write_frames_streamed(dir, total, &mut |_, _, _| {}, |sink| {
        stream_replay(
            &mut scene,
            (ds.grasp(task.start), &pose),
            targets,
            &mut renderer,
            &mut |frame| {
                if keep_frames {
                    kept.push(frame.clone());
                }
                sink(frame)?;
                done += 1;
                Ok(on_progress(done, total))
            },
        )
    })?;
    let verdict = verdict(ds, &mut scene, task, targets, &replay)?;
    Ok(Rendered {
        verdict,
        replay,
        frames: kept,
        files,
    })
}

/// [`synergy_hands::grasp::GraspScene::replay_streamed`] with a frame sink that may fail:
/// `on_frame` returns whether to go on, or the error that stops the replay (reported as it
/// is, not as a stop).
pub fn stream_replay(
    scene: &mut synergy_hands::grasp::GraspScene,
    (start, pose): (&[f64], &[f64; 7]),
    targets: &[Vec<f64>],
    renderer: &mut synergy_hands::render::Renderer,
    on_frame: &mut dyn FnMut(Frame) -> Result<bool, String>,
) -> Result<Replay, String> {
    let mut failed = None;
    let replayed = scene.replay_streamed(
        start,
        pose,
        targets,
        renderer,
        &mut |frame| match on_frame(frame) {
            Ok(go_on) => go_on,
            Err(e) => {
                failed = Some(e);
                false
            }
        },
    );
    match (replayed, failed) {
        (_, Some(e)) => Err(e),
        (r, None) => r.map_err(|e| e.to_string()),
    }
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

/// Frames waiting for the PNG writer at most: the renderer runs ahead of the encoder by this
/// many frames, no more, so a render's memory is a few frames whatever its length.
const QUEUED_FRAMES: usize = 2;

/// A frame sink: takes the next frame, or the error that stops the render.
pub type FrameSink<'a> = dyn FnMut(Frame) -> Result<(), String> + 'a;

/// Write `total` frames that `produce` renders and hands to its sink one at a time, as
/// `frame_000.png`, … into `dir` with a contact sheet `sheet.png` of at most
/// [`SHEET_FRAMES`] frames evenly spaced (first and last kept), as a whole: into a hidden
/// staging sibling that then takes `dir`'s place ([`crate::folder::replace_folder`]), so a
/// kill, a full disk or a stop leaves the earlier render whole and a new one appears complete
/// or not at all. Each frame is encoded on a second thread while the next one renders (PNG
/// compression costs about as much as rendering), and only the sheet's frames are kept, shrunk:
/// 1000 frames of 1920×1440 need a few frames' memory, not 8 GB. `on_saved(k, total, file)`
/// hears of each frame written (by its final name). The caller should hold `dir`'s
/// [`crate::folder::FolderLock`].
pub fn write_frames_streamed<T>(
    dir: &Path,
    total: usize,
    on_saved: &mut (dyn FnMut(usize, usize, &Path) + Send),
    produce: impl FnOnce(&mut FrameSink<'_>) -> Result<T, String>,
) -> Result<(T, Vec<PathBuf>), String> {
    check_render_folder(dir)?;
    let files: Vec<PathBuf> = (0..total)
        .map(|k| dir.join(format!("frame_{k:03}.png")))
        .collect();
    let picked = sheet_frames(total);
    let mut result = None;
    crate::folder::replace_folder(dir, |stage| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<(usize, Frame)>(QUEUED_FRAMES);
        let (tiles, produced, sent) = std::thread::scope(|scope| {
            let (files, picked) = (&files, &picked);
            let writer = scope.spawn(move || -> Result<Vec<Frame>, String> {
                let mut tiles = Vec::new();
                for (k, frame) in rx {
                    frame
                        .save_png(&stage.join(format!("frame_{k:03}.png")))
                        .map_err(|e| e.to_string())?;
                    if picked.binary_search(&k).is_ok() {
                        tiles.push(frame.shrunk(2));
                    }
                    on_saved(k, total, &files[k]);
                }
                Ok(tiles)
            });
            let mut sent = 0;
            let produced = produce(&mut |frame| {
                if sent >= total {
                    return Err(format!("a render of {total} frames was handed more"));
                }
                // A send fails only when the writer stopped on an error, reported below.
                tx.send((sent, frame))
                    .map_err(|_| "the PNG writer stopped".to_string())?;
                sent += 1;
                Ok(())
            });
            drop(tx);
            let tiles = writer
                .join()
                .unwrap_or_else(|_| Err("the PNG writer panicked".into()));
            (tiles, produced, sent)
        });
        // The writer's own error (a full disk) says more than the sink's "stopped".
        let tiles = tiles?;
        let value = produced?;
        if sent != total {
            return Err(format!("a render of {total} frames made {sent}"));
        }
        // A contact sheet for every render, a single frame too (shrunk like the others).
        if !tiles.is_empty() {
            let cols = (tiles.len() as f64).sqrt().ceil() as usize;
            if let Some(sheet) = synergy_hands::render::contact_sheet(&tiles, cols, 1) {
                sheet
                    .save_png(&stage.join("sheet.png"))
                    .map_err(|e| e.to_string())?;
            }
        }
        result = Some(value);
        Ok(())
    })?;
    let value = result.ok_or("the render wrote nothing")?;
    Ok((value, files))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(shade: u8) -> Frame {
        Frame {
            width: 20,
            height: 10,
            rgb: vec![shade; 20 * 10 * 3],
        }
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .expect("list")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Frames handed one at a time are written with a sheet of their shrunk copies; a writer
    /// that fails (its staging folder gone), a stop and a render that makes fewer frames than
    /// it announced each leave the earlier render as it was and no staging folder beside it,
    /// and the writer's own error is the one reported.
    #[test]
    fn streamed_frames_are_written_whole_or_not_at_all() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let dir = tmp.path().join("render");
        let frames = [frame(10), frame(120), frame(250)];
        let mut saved = Vec::new();
        let ((), files) = write_frames_streamed(
            &dir,
            3,
            &mut |k, n, f| saved.push((k, n, f.to_path_buf())),
            |sink| frames.iter().try_for_each(|f| sink(f.clone())),
        )
        .expect("written");
        assert_eq!(
            files,
            (0..3)
                .map(|k| dir.join(format!("frame_00{k}.png")))
                .collect::<Vec<_>>()
        );
        assert_eq!(
            saved.iter().map(|s| (s.0, s.1)).collect::<Vec<_>>(),
            [(0, 3), (1, 3), (2, 3)]
        );
        let first = listing(&dir);
        assert_eq!(
            first,
            [
                "frame_000.png",
                "frame_001.png",
                "frame_002.png",
                "sheet.png"
            ]
        );
        let sheet = image::open(dir.join("sheet.png")).expect("a PNG").to_rgb8();
        let expected = synergy_hands::render::contact_sheet(&frames, 2, 2).expect("a sheet");
        assert_eq!(
            (sheet.width(), sheet.height()),
            (expected.width, expected.height)
        );
        assert_eq!(sheet.into_raw(), expected.rgb);
        let bytes = std::fs::read(dir.join("frame_001.png")).expect("frame");

        // The staging folder taken away under the writer: its next file cannot be written.
        let parent = tmp.path().to_path_buf();
        type Produce = Box<dyn Fn(&mut FrameSink<'_>) -> Result<(), String>>;
        let failures: [(&str, Produce); 4] = [
            (
                "writing",
                Box::new(move |sink| {
                    sink(frame(1))?;
                    for e in std::fs::read_dir(&parent).expect("list").flatten() {
                        if e.file_name().to_string_lossy().starts_with(".render.new-") {
                            // A rename is atomic, whatever the writer is doing.
                            std::fs::rename(e.path(), parent.join("gone")).expect("move");
                        }
                    }
                    sink(frame(2))?;
                    sink(frame(3))
                }),
            ),
            (
                "stopped by the test",
                Box::new(|sink| {
                    sink(frame(1))?;
                    Err("stopped by the test".into())
                }),
            ),
            ("made 1", Box::new(|sink| sink(frame(1)))),
            (
                "a render of 3 frames was handed more",
                Box::new(|sink| (0..4).try_for_each(|k| sink(frame(k)))),
            ),
        ];
        for (said, produce) in failures {
            let e = write_frames_streamed(&dir, 3, &mut |_, _, _| {}, |sink| produce(sink))
                .expect_err("fails");
            assert!(e.contains(said), "{said}: {e}");
            assert!(!e.contains("the PNG writer stopped"), "{e}");
            assert_eq!(listing(&dir), first, "{said}");
            assert_eq!(
                std::fs::read(dir.join("frame_001.png")).expect("frame"),
                bytes
            );
            let _ = std::fs::remove_dir_all(tmp.path().join("gone"));
            assert_eq!(listing(tmp.path()), ["render"], "no staging leftovers");
        }
    }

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
