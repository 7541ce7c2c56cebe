//! A model's regrasp paths replayed in MuJoCo: paths found here, replayed by
//! [`crate::regrasp::simulate_all`].

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::decoder::{Decoder, ModelDecoder};
use super::paths::{self, find_path, Algorithm, Outcome, PathInputs, PathSettings};
use crate::dataset::Dataset;
use crate::model::checkpoint::TrainedModel;
use synergy_hands::grasp::ReplayExtent;

use crate::regrasp::{simulate_all, GoalCriterion, SimulatedPair, SimulationTask, Task};

/// Replay in MuJoCo the paths `algorithm` finds for `pairs`: each decoded path (degrees,
/// clamped to the joint ranges) drives the hand from the start grasp's recorded posture and
/// object pose, and is judged against the recorded goal grasp by `goal`.
/// Unreachable pairs are failures with no verdict. Paths are found first ([`path_tasks`]),
/// then replayed in parallel ([`simulate_all`]) to `extent`.
pub fn simulate_paths(
    model: &TrainedModel,
    dataset: &Dataset,
    algorithm: Algorithm,
    settings: &PathSettings,
    pairs: &[(usize, usize)],
    goal: GoalCriterion,
    extent: ReplayExtent,
) -> Result<Vec<SimulatedPair>, String> {
    let tasks = path_tasks(model, dataset, algorithm, settings, pairs, goal)?;
    simulate_all(dataset, tasks, extent)
}

/// The regrasps [`simulate_paths`] replays: each pair's task with its decoded path's joint
/// targets (degrees, within the joint ranges), `None` where `algorithm` found no path.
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
