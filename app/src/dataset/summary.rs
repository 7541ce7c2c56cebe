//! What `synergy data info` reports about a dataset: counts per label and per-joint statistics.

use serde::Serialize;
use synergy_hands::{catalogue, GRASP_TYPES, OBJECTS};

use super::Dataset;

/// A count of grasps with one label.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabelCount {
    /// The 1-based id.
    pub id: u8,
    /// The catalogue name.
    pub name: &'static str,
    /// Grasps with this label.
    pub count: usize,
}

/// Statistics of one joint over the dataset, degrees.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointStats {
    /// Column name.
    pub name: &'static str,
    /// Finger(s) it moves.
    pub finger: String,
    /// The joint's lower limit.
    pub range_min: f64,
    /// The joint's upper limit.
    pub range_max: f64,
    /// Smallest angle in the data.
    pub min: f64,
    /// Mean angle.
    pub mean: f64,
    /// Largest angle.
    pub max: f64,
}

/// The summary of a dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Hand id (`icub`, `shadow`).
    pub hand: &'static str,
    /// Number of grasps.
    pub n: usize,
    /// Joints per grasp.
    pub d: usize,
    /// Whether object poses are present.
    pub has_poses: bool,
    /// Grasps per object, for every object present.
    pub objects: Vec<LabelCount>,
    /// Grasps per grasp type, for every type present.
    pub grasp_types: Vec<LabelCount>,
    /// Per-joint statistics, in column order.
    pub joints: Vec<JointStats>,
}

impl Summary {
    /// Summarise a dataset.
    pub fn of(dataset: &Dataset) -> Self {
        let mut per_object = [0usize; OBJECTS.len()];
        let mut per_grasp = [0usize; GRASP_TYPES.len()];
        for l in dataset.labels() {
            per_object[usize::from(l.object) - 1] += 1;
            per_grasp[usize::from(l.grasp) - 1] += 1;
        }
        let counts = |counts: &[usize], name: fn(u8) -> &'static str| -> Vec<LabelCount> {
            counts
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 0)
                .map(|(i, &count)| {
                    let id = (i + 1) as u8;
                    LabelCount {
                        id,
                        name: name(id),
                        count,
                    }
                })
                .collect()
        };
        let n = dataset.len();
        let joints = dataset
            .spec()
            .joints
            .iter()
            .enumerate()
            .map(|(j, joint)| {
                let values = (0..n).map(|i| dataset.grasp(i)[j]);
                let (min, max, sum) = values
                    .fold((f64::INFINITY, f64::NEG_INFINITY, 0.0), |(lo, hi, s), v| {
                        (lo.min(v), hi.max(v), s + v)
                    });
                JointStats {
                    name: joint.name,
                    finger: joint.finger_names(),
                    range_min: joint.min_deg,
                    range_max: joint.max_deg,
                    min,
                    mean: sum / n as f64,
                    max,
                }
            })
            .collect();
        Self {
            hand: dataset.hand().id(),
            n,
            d: dataset.dof(),
            has_poses: dataset.poses().is_some(),
            objects: counts(&per_object, |id| {
                catalogue::object(id).map_or("?", |o| o.name)
            }),
            grasp_types: counts(&per_grasp, |id| {
                catalogue::grasp_type(id).map_or("?", |g| g.name)
            }),
            joints,
        }
    }
}
