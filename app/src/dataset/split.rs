//! A held-out split: a share of the grasps kept out of training, stratified by object and by
//! grasp type within each object, so that every object is still trained on and measured.

use std::collections::BTreeMap;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::grasps::{Dataset, Label};

/// The grasps of each object that always stay in training: a dataset needs two per object,
/// and a regrasp between held-out grasps needs the object's latent region trained.
pub const MIN_TRAIN_PER_OBJECT: usize = 2;

/// How a dataset is split: `fraction` of each object's grasps held out (rounded, at most all
/// but [`MIN_TRAIN_PER_OBJECT`]), chosen with `seed`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Holdout {
    /// Share of each object's grasps held out, in [0, 0.9].
    pub fraction: f64,
    /// Seed of the choice.
    pub seed: u64,
}

/// The two sides of a split, dataset indices in ascending order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Split {
    /// Grasps trained on.
    pub train: Vec<usize>,
    /// Grasps held out.
    pub held_out: Vec<usize>,
}

impl Holdout {
    /// Refuse a fraction outside [0, 0.9] (at 0.9 training keeps a tenth of the data).
    pub fn check(&self) -> Result<(), String> {
        if (0.0..=0.9).contains(&self.fraction) {
            Ok(())
        } else {
            Err(format!(
                "--holdout {}: expected a share of the grasps between 0 and 0.9",
                self.fraction
            ))
        }
    }

    /// The split of grasps labelled `labels`: per object, its grasps are ordered by taking
    /// each grasp type's grasps (seeded shuffles) in turn, and the first
    /// round(fraction × n) of that order are held out, so the held-out grasps spread over the
    /// object's grasp types. The same seed gives the same split.
    pub fn split(&self, labels: &[Label]) -> Split {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let mut by_object: BTreeMap<u8, BTreeMap<u8, Vec<usize>>> = BTreeMap::new();
        for (i, l) in labels.iter().enumerate() {
            by_object
                .entry(l.object)
                .or_default()
                .entry(l.grasp)
                .or_default()
                .push(i);
        }
        let mut held_out = Vec::new();
        for strata in by_object.into_values() {
            let mut strata: Vec<Vec<usize>> = strata.into_values().collect();
            for s in &mut strata {
                s.shuffle(&mut rng);
            }
            strata.shuffle(&mut rng);
            let n: usize = strata.iter().map(Vec::len).sum();
            let k = ((self.fraction * n as f64).round() as usize)
                .min(n.saturating_sub(MIN_TRAIN_PER_OBJECT));
            let mut order: Vec<usize> = Vec::with_capacity(n);
            let longest = strata.iter().map(Vec::len).max().unwrap_or(0);
            for round in 0..longest {
                order.extend(strata.iter().filter_map(|s| s.get(round).copied()));
            }
            held_out.extend(order.into_iter().take(k));
        }
        held_out.sort_unstable();
        let train = (0..labels.len())
            .filter(|i| held_out.binary_search(i).is_err())
            .collect();
        Split { train, held_out }
    }
}

impl Dataset {
    /// The grasps at `indices` (in that order) as a dataset of their own: the same hand, labels
    /// and poses; valid since its grasps are.
    pub fn subset(&self, indices: &[usize]) -> Dataset {
        let d = self.dof();
        Dataset {
            hand: self.hand,
            angles: indices
                .iter()
                .flat_map(|&i| self.angles[i * d..(i + 1) * d].iter().copied())
                .collect(),
            labels: indices.iter().map(|&i| self.labels[i]).collect(),
            poses: self
                .poses
                .as_ref()
                .map(|p| indices.iter().map(|&i| p[i]).collect()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(objects: &[(u8, u8, usize)]) -> Vec<Label> {
        objects
            .iter()
            .flat_map(|&(object, grasp, n)| std::iter::repeat_n(Label { object, grasp }, n))
            .collect()
    }

    #[test]
    fn splits_are_stratified_seeded_and_keep_every_object_trained() {
        // Object 1: 6 grasps of type 1 and 4 of type 2; object 2: 3 grasps; object 3: 2.
        let l = labels(&[(1, 1, 6), (1, 2, 4), (2, 3, 3), (3, 1, 2)]);
        let h = Holdout {
            fraction: 0.2,
            seed: 5,
        };
        let s = h.split(&l);
        assert_eq!(s.train.len() + s.held_out.len(), l.len());
        let held = |object: u8, grasp: Option<u8>| {
            s.held_out
                .iter()
                .filter(|&&i| l[i].object == object && grasp.is_none_or(|g| l[i].grasp == g))
                .count()
        };
        // round(0.2 · 10) = 2 of object 1, one of each grasp type; round(0.6) = 1 of object 2;
        // none of object 3, which has only its two training grasps.
        assert_eq!(
            (held(1, None), held(1, Some(1)), held(1, Some(2))),
            (2, 1, 1)
        );
        assert_eq!((held(2, None), held(3, None)), (1, 0));
        assert_eq!(h.split(&l), s, "seeded");
        assert_ne!(Holdout { seed: 6, ..h }.split(&l).held_out, s.held_out);
        assert!(Holdout {
            fraction: 0.0,
            seed: 1
        }
        .split(&l)
        .held_out
        .is_empty());
        assert!(Holdout {
            fraction: 0.95,
            seed: 1
        }
        .check()
        .is_err());
        assert!(Holdout {
            fraction: -0.1,
            seed: 1
        }
        .check()
        .is_err());
        assert!(h.check().is_ok());
    }
}
