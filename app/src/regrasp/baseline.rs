//! Joint-space paths that use no model: the positive control and the negative controls.

use crate::dataset::Dataset;

/// Joint-space paths that use no model: the straight interpolation between the recorded
/// grasps (the positive control) and four negative controls, each a ramp from the start grasp
/// that a sound success test must reject.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Baseline {
    /// Straight joint-space line from the start grasp to the goal grasp.
    Interpolation,
    /// Stay at the start grasp (never moves toward the goal).
    Stay,
    /// Open the hand: every joint ramps to 0° (clamped into its range).
    Open,
    /// Ramp to a posture drawn uniformly inside the joint ranges (seeded per pair).
    Random,
    /// Ramp to the grasp of another object farthest from the start grasp.
    OtherObject,
    /// Ramp to the goal's nearest other recorded grasp of the same object (neither start nor
    /// goal): a goal test that does not identify the grasp passes it as often as the goal.
    WrongGrasp,
    /// One step from the start grasp straight to the goal: a reference, not a control. If it
    /// passes as often as the smooth line, the simulator does not reward smoothness.
    Jump,
}

impl Baseline {
    /// The command-line name.
    pub fn id(self) -> &'static str {
        match self {
            Baseline::Interpolation => "interpolation",
            Baseline::Stay => "stay",
            Baseline::Open => "open",
            Baseline::Random => "random",
            Baseline::OtherObject => "other-object",
            Baseline::WrongGrasp => "wrong-grasp",
            Baseline::Jump => "jump",
        }
    }
}

/// `n` (at least 2) evenly spaced postures from `from` to `to`, both ends included.
pub fn ramp(from: &[f64], to: &[f64], n: usize) -> Vec<Vec<f64>> {
    let n = n.max(2);
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            from.iter()
                .zip(to)
                .map(|(x, y)| (1.0 - t) * x + t * y)
                .collect()
        })
        .collect()
}

/// The joint targets of `baseline` for the pair (a, b), `steps` points; `seed` drives the
/// random posture.
pub fn baseline_targets(
    ds: &Dataset,
    baseline: Baseline,
    (a, b): (usize, usize),
    steps: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    use rand::{Rng, SeedableRng};
    let start = ds.grasp(a);
    let end: Vec<f64> = match baseline {
        Baseline::Interpolation => ds.grasp(b).to_vec(),
        Baseline::Stay => start.to_vec(),
        Baseline::Open => ds
            .spec()
            .joints
            .iter()
            .map(|j| 0f64.clamp(j.min_deg, j.max_deg))
            .collect(),
        Baseline::Random => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
                seed ^ ((a as u64) << 32) ^ (b as u64).rotate_left(16),
            );
            ds.spec()
                .joints
                .iter()
                .map(|j| rng.gen_range(j.min_deg..=j.max_deg))
                .collect()
        }
        Baseline::OtherObject => {
            let object = ds.labels()[a].object;
            let dist = |i: usize| synergy_hands::judge::distance_deg(ds.grasp(i), start);
            (0..ds.len())
                .filter(|&i| ds.labels()[i].object != object)
                .max_by(|&i, &j| dist(i).total_cmp(&dist(j)))
                .map_or_else(|| start.to_vec(), |i| ds.grasp(i).to_vec())
        }
        Baseline::WrongGrasp => {
            wrong_grasp(ds, (a, b)).map_or_else(|| start.to_vec(), |i| ds.grasp(i).to_vec())
        }
        Baseline::Jump => return vec![start.to_vec(), ds.grasp(b).to_vec()],
    };
    ramp(start, &end, steps)
}

/// The recorded grasp of the pair's object nearest to the goal `b` (degrees RMS), other than
/// `a` and `b`; `None` when the object has no third grasp.
pub fn wrong_grasp(ds: &Dataset, (a, b): (usize, usize)) -> Option<usize> {
    let object = ds.labels()[b].object;
    let dist = |i: usize| synergy_hands::judge::rms_deg(ds.grasp(i), ds.grasp(b));
    (0..ds.len())
        .filter(|&i| i != a && i != b && ds.labels()[i].object == object)
        .min_by(|&i, &j| dist(i).total_cmp(&dist(j)))
}
