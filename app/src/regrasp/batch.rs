//! Many regrasps replayed at once: one scene per object, the objects' groups in parallel.

use std::collections::BTreeMap;

use synergy_hands::grasp::{GraspScene, ReplayExtent};
use synergy_hands::judge::Verdict;

use super::replay::{verdict, Task};
use crate::dataset::Dataset;

/// One pair replayed in simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedPair {
    /// Start grasp.
    pub a: usize,
    /// Goal grasp.
    pub b: usize,
    /// How the replay ended and what it measured; `None` when the algorithm found no path.
    pub verdict: Option<Verdict>,
    /// The joint targets replayed (degrees; empty when there was no path).
    pub targets: Vec<Vec<f64>>,
}

impl SimulatedPair {
    /// Whether the regrasp succeeded.
    pub fn success(&self) -> bool {
        self.verdict.as_ref().is_some_and(|v| v.outcome.success())
    }

    /// One line saying how it ended.
    pub fn outcome_text(&self) -> String {
        match &self.verdict {
            Some(v) => v.outcome.to_string(),
            None => "failure: unreachable (the algorithm found no path)".into(),
        }
    }

    /// The machine-readable reason (`unreachable` when there was no path).
    pub fn reason(&self) -> &'static str {
        self.verdict
            .as_ref()
            .map_or("unreachable", |v| v.outcome.reason())
    }
}

/// Replay one pair's joint targets from grasp `a` toward grasp `b` to `extent`, reusing one
/// scene per object.
pub fn simulate_targets(
    dataset: &Dataset,
    scenes: &mut BTreeMap<u8, GraspScene>,
    task: Task,
    targets: Vec<Vec<f64>>,
    extent: ReplayExtent,
) -> Result<SimulatedPair, String> {
    let poses = dataset
        .poses()
        .ok_or("the dataset has no object poses: a regrasp starts from a recorded grasp")?;
    let object = dataset.labels()[task.start].object;
    // One scene per object, under the task's physics (a task under other physics gets a
    // new one).
    if scenes
        .get(&object)
        .is_some_and(|s| s.physics() != task.physics)
    {
        scenes.remove(&object);
    }
    let scene = match scenes.entry(object) {
        std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
        std::collections::btree_map::Entry::Vacant(e) => {
            let o = synergy_hands::object(object).ok_or("unknown object")?;
            e.insert(GraspScene::with_physics(
                dataset.hand(),
                o,
                synergy_hands::mjcf::Quality::Fast,
                task.physics,
            )?)
        }
    };
    let replay = scene.replay_to(
        dataset.grasp(task.start),
        &poses[task.start],
        &targets,
        extent,
    );
    let verdict = verdict(dataset, scene, task, &targets, &replay)?;
    Ok(SimulatedPair {
        a: task.start,
        b: task.goal,
        verdict: Some(verdict),
        targets,
    })
}

/// A regrasp to replay and its joint targets (`None`: the algorithm found no path).
pub type SimulationTask = (Task, Option<Vec<Vec<f64>>>);

/// Replay every task's targets (`None`: the algorithm found no path, a failure with no
/// verdict) to `extent`, in the order given. Tasks run in parallel, one group per object, each
/// group with its own scene; a replay starts from a reset state, so the numbers are those of
/// one scene replaying them one after another.
pub fn simulate_all(
    dataset: &Dataset,
    tasks: Vec<SimulationTask>,
    extent: ReplayExtent,
) -> Result<Vec<SimulatedPair>, String> {
    simulate_all_reusing(dataset, tasks, extent, &[])
}

/// [`simulate_all`], taking a task's result from `done` instead of replaying it when `done`
/// holds a replay of the same task with the same targets bit for bit (a replay is
/// deterministic, so it would give the same result): e.g. a PCA model's geodesic is its
/// interpolation exactly, so its replays are those of the interpolation.
pub fn simulate_all_reusing(
    dataset: &Dataset,
    tasks: Vec<SimulationTask>,
    extent: ReplayExtent,
    done: &[(Task, SimulatedPair)],
) -> Result<Vec<SimulatedPair>, String> {
    use rayon::prelude::*;
    let mut reused: Vec<(usize, SimulatedPair)> = Vec::new();
    let mut groups: BTreeMap<u8, Vec<(usize, SimulationTask)>> = BTreeMap::new();
    for (i, task) in tasks.into_iter().enumerate() {
        let same = task.1.as_ref().and_then(|targets| {
            done.iter().find(|(t, p)| {
                *t == task.0 && p.verdict.is_some() && same_bits(&p.targets, targets)
            })
        });
        if let Some((_, p)) = same {
            reused.push((i, p.clone()));
            continue;
        }
        let object = dataset.labels()[task.0.start].object;
        groups.entry(object).or_default().push((i, task));
    }
    let simulated: Vec<Vec<(usize, SimulatedPair)>> = groups
        .into_values()
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|group| {
            let mut scenes: BTreeMap<u8, GraspScene> = BTreeMap::new();
            group
                .into_iter()
                .map(|(i, (task, targets))| {
                    let pair = match targets {
                        Some(t) => simulate_targets(dataset, &mut scenes, task, t, extent)?,
                        None => SimulatedPair {
                            a: task.start,
                            b: task.goal,
                            verdict: None,
                            targets: Vec::new(),
                        },
                    };
                    Ok((i, pair))
                })
                .collect::<Result<Vec<_>, String>>()
        })
        .collect::<Result<_, String>>()?;
    let mut all: Vec<(usize, SimulatedPair)> = simulated.into_iter().flatten().collect();
    all.extend(reused);
    all.sort_by_key(|(i, _)| *i);
    Ok(all.into_iter().map(|(_, p)| p).collect())
}

/// Whether two target lists are equal bit for bit.
fn same_bits(a: &[Vec<f64>], b: &[Vec<f64>]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.len() == y.len() && x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits())
        })
}
