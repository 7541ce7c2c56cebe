//! A model's regrasp paths replayed in MuJoCo: paths found here, replayed by
//! [`crate::regrasp::simulate_all`].

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::decoder::{Decoder, ModelDecoder};
use super::paths::{self, find_path, Algorithm, Outcome, PathInputs, PathSettings};
use crate::dataset::Dataset;
use crate::model::checkpoint::TrainedModel;
use crate::regrasp::{GoalCriterion, SimulationTask, Task};

/// The regrasps of a model's paths for `pairs`, to replay in MuJoCo
/// ([`crate::regrasp::simulate_all`]): each pair's task judged by `goal`, with the path
/// `algorithm` decodes (degrees, clamped to the joint ranges) driving the hand from the start
/// grasp's recorded posture and object pose; `None` (a failure with no verdict) where
/// `algorithm` found no path.
pub fn path_tasks(
    model: &TrainedModel,
    dataset: &Dataset,
    algorithm: Algorithm,
    settings: &PathSettings,
    pairs: &[(usize, usize)],
    goal: GoalCriterion,
) -> Result<Vec<SimulationTask>, String> {
    dataset
        .poses()
        .ok_or("the dataset has no object poses: a regrasp starts from a recorded grasp")?;
    let z = model.encode_dataset(dataset)?.mu;
    let by_object = dataset.grasps_by_object();
    let graph = paths::uses_graph(&[algorithm], settings).then(|| paths::knn_graph(&z, settings.k));
    let mut decoded_by_object: BTreeMap<u8, DMatrix<f64>> = BTreeMap::new();
    let mut tasks = Vec::new();
    for &(a, b) in pairs {
        let object = dataset.labels()[a].object;
        let decoder = ModelDecoder { model, object };
        let decoded = match decoded_by_object.entry(object) {
            std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::btree_map::Entry::Vacant(e) => e.insert(decoder.decode(&z)?),
        };
        let found = find_path(
            algorithm,
            (a, b),
            &PathInputs {
                z: &z,
                decoded,
                same_object: &by_object[&object],
                graph: graph.as_deref(),
                decoder: &decoder,
                settings,
            },
        )?;
        let task = Task::judged_by(a, b, goal);
        tasks.push(match found {
            Outcome::Reached(p) => (
                task,
                Some(crate::regrasp::targets_within_limits(dataset, &p.grasps)),
            ),
            Outcome::Unreachable { .. } => (task, None),
        });
    }
    Ok(tasks)
}
