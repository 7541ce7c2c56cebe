//! The original tool's NumPy pair: a folder with
//!
//! - `grasps.npy`: N × D joint angles in degrees (any float or integer dtype);
//! - `labels.npy`: N × 2, 1-based object id and grasp-type id (integers, or integral floats);
//! - `poses.npy` (optional, ours): N × 7 object pose in the palm frame, as the CSV pose columns.
//!
//! D picks the hand when none is given: 9 is the iCub, 21 the Shadow hand.

use std::path::{Path, PathBuf};

use synergy_hands::Hand;

use super::npy::{self, shape_text, Array};
use super::problem::{self, Place, Problem, Problems};
use super::validate::{self, ArrayLocator, RawRows};
use super::{Dataset, DatasetError, LoadOptions, POSE_COLUMNS};

/// File names inside the folder.
pub const GRASPS_FILE: &str = "grasps.npy";
/// See [`GRASPS_FILE`].
pub const LABELS_FILE: &str = "labels.npy";
/// See [`GRASPS_FILE`].
pub const POSES_FILE: &str = "poses.npy";

fn read_bytes(path: &Path) -> Result<Vec<u8>, DatasetError> {
    super::read_file(path)
}

fn parse_array(path: &Path, bytes: &[u8]) -> Result<Array, DatasetError> {
    npy::parse(bytes).map_err(|msg| problem::single(path, Place::File, msg))
}

/// Read and validate a NumPy pair from its folder.
pub fn read(dir: &Path, options: &LoadOptions) -> Result<Dataset, DatasetError> {
    if !dir.is_dir() {
        // What the path is when it is something (a device such as /dev/zero, a pipe, a file
        // without an extension), not "no such folder".
        let what = match std::fs::metadata(dir) {
            Err(_) => "no such folder".to_string(),
            Ok(m) => {
                use std::os::unix::fs::FileTypeExt as _;
                let t = m.file_type();
                let kind = if t.is_char_device() || t.is_block_device() {
                    "a device"
                } else if t.is_fifo() {
                    "a named pipe"
                } else if t.is_socket() {
                    "a socket"
                } else {
                    "a file without the .csv or .npy extension"
                };
                format!("{kind}, not a dataset")
            }
        };
        return Err(problem::single(
            dir,
            Place::File,
            format!(
                "{what}: expected a folder holding {GRASPS_FILE} and {LABELS_FILE} \
                 (or a .csv file)"
            ),
        ));
    }
    let grasps = read_bytes(&dir.join(GRASPS_FILE))?;
    let labels = read_bytes(&dir.join(LABELS_FILE))?;
    let poses_path = dir.join(POSES_FILE);
    let poses = if poses_path.exists() {
        Some(read_bytes(&poses_path)?)
    } else {
        None
    };
    parse(dir, &grasps, &labels, poses.as_deref(), options)
}

/// Parse and validate the pair's file contents already in memory; `dir` names the files in
/// messages.
pub fn parse(
    dir: &Path,
    grasps: &[u8],
    labels: &[u8],
    poses: Option<&[u8]>,
    options: &LoadOptions,
) -> Result<Dataset, DatasetError> {
    let locator = ArrayLocator {
        hand: Hand::default_hand(), // replaced below once D is known
        grasps: dir.join(GRASPS_FILE),
        labels: dir.join(LABELS_FILE),
        poses: dir.join(POSES_FILE),
    };
    let grasps = parse_array(&locator.grasps, grasps)?;
    let labels = parse_array(&locator.labels, labels)?;
    let poses = match poses {
        Some(bytes) => Some(parse_array(&locator.poses, bytes)?),
        None => None,
    };

    let shape_error = |file: &PathBuf, msg: String| problem::single(file, Place::File, msg);
    let [n, d] = grasps.shape[..] else {
        return Err(shape_error(
            &locator.grasps,
            format!(
                "expected a 2-D array of shape (N, D), found shape {}",
                shape_text(&grasps.shape)
            ),
        ));
    };
    let hand = match (options.hand, d) {
        (Some(h), d) if d == h.spec().dof() => h,
        (Some(h), _) => {
            return Err(shape_error(
                &locator.grasps,
                format!(
                    "expected shape (N, {}) for the {} hand, found {}",
                    h.spec().dof(),
                    h.spec().name,
                    shape_text(&grasps.shape)
                ),
            ))
        }
        (None, d) => match Hand::all().into_iter().find(|h| h.spec().dof() == d) {
            Some(h) => h,
            None => {
                return Err(shape_error(
                    &locator.grasps,
                    format!(
                        "expected 9 columns (iCub) or 21 (Shadow), found shape {}",
                        shape_text(&grasps.shape)
                    ),
                ))
            }
        },
    };
    if labels.shape != [n, 2] {
        return Err(shape_error(
            &locator.labels,
            format!(
                "expected shape ({n}, 2) (object id, grasp id per grasp of {GRASPS_FILE}), found {}",
                shape_text(&labels.shape)
            ),
        ));
    }
    if let Some(p) = &poses {
        if p.shape != [n, POSE_COLUMNS.len()] {
            return Err(shape_error(
                &locator.poses,
                format!(
                    "expected shape ({n}, 7) ({}), found {}",
                    POSE_COLUMNS.join(", "),
                    shape_text(&p.shape)
                ),
            ));
        }
    }
    if n == 0 {
        return Err(shape_error(
            &locator.grasps,
            "no grasps: the array has 0 rows".into(),
        ));
    }
    let locator = ArrayLocator { hand, ..locator };

    let mut problems = Problems::new(options.max_problems);
    let element = |file: &Path, row: usize, column: usize, name: &str, msg: String| {
        Problem::new(
            file,
            Place::Element {
                row,
                column,
                name: name.to_string(),
            },
            msg,
        )
    };
    let mut raw = RawRows {
        hand,
        origins: Vec::with_capacity(n),
        angles: Vec::with_capacity(n * d),
        labels: Vec::with_capacity(n),
        poses: poses.as_ref().map(|_| Vec::with_capacity(n)),
        unparsed: Default::default(),
    };
    for row in 0..n {
        let before = problems.seen();
        let angles = &grasps.data[row * d..(row + 1) * d];
        for (j, a) in angles.iter().enumerate() {
            if !a.is_finite() {
                let name = hand.spec().joints[j].name;
                let msg = format!("expected a finite angle, found {a}");
                problems.push(element(&locator.grasps, row, j, name, msg));
            }
        }
        let mut label = [0i64; 2];
        for (k, name) in ["object", "grasp"].into_iter().enumerate() {
            let v = labels.data[row * 2 + k];
            if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 {
                label[k] = v as i64;
            } else {
                let msg = format!("expected an integer {name} id, found {v}");
                problems.push(element(&locator.labels, row, k, name, msg));
            }
        }
        let pose = poses.as_ref().map(|p| {
            let values: [f64; 7] = std::array::from_fn(|k| p.data[row * 7 + k]);
            for (k, v) in values.iter().enumerate() {
                if !v.is_finite() {
                    let msg = format!("expected a finite number, found {v}");
                    problems.push(element(&locator.poses, row, k, POSE_COLUMNS[k], msg));
                }
            }
            values
        });
        if problems.seen() != before {
            continue;
        }
        raw.origins.push(row);
        raw.angles.extend_from_slice(angles);
        raw.labels.push((label[0], label[1]));
        if let (Some(list), Some(pose)) = (raw.poses.as_mut(), pose) {
            list.push(pose);
        }
    }
    match validate::validate(raw, &locator, options, &mut problems) {
        Some(ds) if problems.is_empty() => Ok(ds),
        _ => Err(problems.into_error()),
    }
}

/// Write a dataset as a NumPy pair into `dir` (created if needed). Every file is written under a
/// temporary name first and renamed only when all are written; a stale `poses.npy` is removed
/// when the dataset has no poses.
pub fn write(dataset: &Dataset, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let n = dataset.len();
    let mut files = vec![
        (
            dir.join(GRASPS_FILE),
            npy::write_f64(&[n, dataset.dof()], dataset.angles()),
        ),
        (
            dir.join(LABELS_FILE),
            npy::write_i64(
                &[n, 2],
                &dataset
                    .labels()
                    .iter()
                    .flat_map(|l| [i64::from(l.object), i64::from(l.grasp)])
                    .collect::<Vec<_>>(),
            ),
        ),
    ];
    if let Some(poses) = dataset.poses() {
        let flat: Vec<f64> = poses.iter().flatten().copied().collect();
        files.push((dir.join(POSES_FILE), npy::write_f64(&[n, 7], &flat)));
    }

    let mut written = Vec::new();
    for (path, bytes) in &files {
        let written_one = super::create_temp(path).and_then(|(tmp, mut file)| {
            use std::io::Write as _;
            match file.write_all(bytes).and_then(|()| file.flush()) {
                Ok(()) => Ok(tmp),
                Err(e) => {
                    let _ = std::fs::remove_file(&tmp);
                    Err(e)
                }
            }
        });
        let tmp = match written_one {
            Ok(tmp) => tmp,
            Err(e) => {
                for t in written {
                    let _ = std::fs::remove_file(t);
                }
                return Err(e);
            }
        };
        written.push(tmp);
    }
    for ((path, _), tmp) in files.iter().zip(&written) {
        std::fs::rename(tmp, path)?;
    }
    let stale = dir.join(POSES_FILE);
    if dataset.poses().is_none() && stale.exists() {
        std::fs::remove_file(stale)?;
    }
    Ok(())
}
