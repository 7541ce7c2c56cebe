//! Regrasp test pairs drawn from a chosen set of grasps (a model's held-out grasps, or the
//! grasps it trained on for calibration): same-object, stratified by object and by start–goal
//! distance, trivial pairs (start already within the tolerance of the goal) set apart.
//!
//! Stratified so that a count of pairs measures every object and every kind of regrasp alike:
//! objects take turns (in a seeded order), and each object's turns cycle through the distance
//! strata (the near, middle and far thirds of all candidate pairs' distances), so neither a
//! crowded object nor a run of near-identical short regrasps fills the set.

use std::collections::BTreeMap;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::Dataset;

/// Distance strata of a draw (near, middle and far thirds).
pub const STRATA: usize = 3;

/// How to draw pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairDraw {
    /// Pairs wanted (fewer come back when the grasps have fewer non-trivial pairs).
    pub count: usize,
    /// Seed of the draw.
    pub seed: u64,
    /// A pair whose start lies within this distance of its goal (degrees RMS) is trivial.
    pub trivial_deg: f64,
}

/// What a draw gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnPairs {
    /// The pairs `(start, goal)`, `start < goal`, in draw order.
    pub pairs: Vec<(usize, usize)>,
    /// Each pair's distance stratum (0 near … [`STRATA`] − 1 far).
    pub strata: Vec<usize>,
    /// Same-object pairs among the grasps that were trivial and so not drawn.
    pub trivial: usize,
    /// Non-trivial same-object pairs there were to draw from.
    pub candidates: usize,
    /// Upper distance bounds (degrees RMS) of the strata but the last.
    pub bounds_deg: Vec<f64>,
}

/// A pair `(start, goal)` of dataset indices.
type Pair = (usize, usize);

/// An object's pairs in each distance stratum, and the stratum its next turn takes.
type Pool = (Vec<Vec<Pair>>, usize);

/// Root mean square joint difference of grasps `a` and `b` (degrees).
pub fn rms_distance_deg(ds: &Dataset, a: usize, b: usize) -> f64 {
    let (x, y) = (ds.grasp(a), ds.grasp(b));
    let n = x.len().max(1) as f64;
    (x.iter().zip(y).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / n).sqrt()
}

/// Draw up to `draw.count` same-object pairs among the grasps `among` of `ds` (see the module
/// text). The same seed and grasps give the same pairs.
pub fn draw_among(ds: &Dataset, among: &[usize], draw: PairDraw) -> DrawnPairs {
    let mut by_object = BTreeMap::<u8, Vec<usize>>::new();
    for &i in among {
        by_object.entry(ds.labels()[i].object).or_default().push(i);
    }
    let mut trivial = 0;
    let mut candidates: BTreeMap<u8, Vec<(Pair, f64)>> = BTreeMap::new();
    for (&object, grasps) in &mut by_object {
        grasps.sort_unstable();
        grasps.dedup();
        for (k, &a) in grasps.iter().enumerate() {
            for &b in &grasps[k + 1..] {
                let d = rms_distance_deg(ds, a, b);
                if d < draw.trivial_deg {
                    trivial += 1;
                } else {
                    candidates.entry(object).or_default().push(((a, b), d));
                }
            }
        }
    }
    let mut distances: Vec<f64> = candidates.values().flatten().map(|(_, d)| *d).collect();
    distances.sort_by(f64::total_cmp);
    let bounds_deg: Vec<f64> = (1..STRATA)
        .filter_map(|s| distances.get(s * distances.len() / STRATA).copied())
        .collect();
    let stratum = |d: f64| bounds_deg.iter().filter(|&&b| d >= b).count();

    let mut rng = ChaCha8Rng::seed_from_u64(draw.seed);
    // Per object: its pairs in each stratum (shuffled), and which stratum its next turn takes.
    let mut pools: Vec<Pool> = candidates
        .values()
        .map(|pairs| {
            let mut strata = vec![Vec::new(); STRATA];
            for &(p, d) in pairs {
                strata[stratum(d)].push(p);
            }
            for s in &mut strata {
                s.shuffle(&mut rng);
            }
            (strata, 0)
        })
        .collect();
    pools.shuffle(&mut rng);
    let total = distances.len();
    let mut pairs = Vec::new();
    let mut strata = Vec::new();
    while pairs.len() < draw.count.min(total) {
        for (pool, next) in &mut pools {
            if pairs.len() == draw.count {
                break;
            }
            // This turn's stratum, or the next one that still has pairs.
            let Some(s) = (0..STRATA)
                .map(|k| (*next + k) % STRATA)
                .find(|&s| !pool[s].is_empty())
            else {
                continue;
            };
            pairs.push(pool[s].pop().expect("a non-empty stratum"));
            strata.push(s);
            *next = (s + 1) % STRATA;
        }
    }
    DrawnPairs {
        pairs,
        strata,
        trivial,
        candidates: total,
        bounds_deg,
    }
}

/// Where a model's test pairs come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PairSource {
    /// The grasps the model was not trained on ([`draw_among`] over its held-out side).
    HeldOut,
    /// Every grasp (a model trained on all of them): object-balanced
    /// [`super::prepare::draw_pairs`], trivial pairs included.
    AllGrasps,
}

/// The test pairs of a model trained with `holdout` (`None`: on every grasp): drawn from its
/// held-out grasps when it has some, with `trivial_deg` setting trivial pairs apart; else the
/// object-balanced draw over every grasp. Every report of a model (eval, simulate, a sweep's
/// cells and reference rows) draws through here, so they all measure the same pairs.
pub fn test_pairs(
    ds: &Dataset,
    holdout: Option<&super::Holdout>,
    count: usize,
    seed: u64,
    trivial_deg: f64,
) -> (PairSource, DrawnPairs) {
    match holdout {
        Some(h) => {
            let split = h.split(ds.labels());
            let draw = PairDraw {
                count,
                seed,
                trivial_deg,
            };
            (PairSource::HeldOut, draw_among(ds, &split.held_out, draw))
        }
        None => {
            let pairs = super::prepare::draw_pairs(ds.labels(), count, seed);
            (
                PairSource::AllGrasps,
                DrawnPairs {
                    strata: Vec::new(),
                    trivial: 0,
                    candidates: pairs.len(),
                    bounds_deg: Vec::new(),
                    pairs,
                },
            )
        }
    }
}

/// Calibration pairs for a model trained with `holdout`: drawn like [`test_pairs`] but among
/// the grasps it trained on, so no pair (nor grasp) is shared with the held-out test pairs. A
/// criterion's tolerance is chosen on these and judged on those.
pub fn calibration_pairs(
    ds: &Dataset,
    holdout: &super::Holdout,
    count: usize,
    seed: u64,
    trivial_deg: f64,
) -> DrawnPairs {
    let split = holdout.split(ds.labels());
    draw_among(
        ds,
        &split.train,
        PairDraw {
            count,
            seed,
            trivial_deg,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::Label;
    use synergy_hands::Hand;

    /// Object 1: grasps 0..6 spaced 10° apart on every joint (plus one 1° from grasp 0);
    /// object 2: grasps 7..10 spaced 15° apart.
    fn dataset() -> Dataset {
        let spec = Hand::named("icub").expect("bundled").spec();
        let d = spec.joints.len();
        let mut angles = Vec::new();
        let mut labels = Vec::new();
        let mut push = |offset: f64, object: u8| {
            angles.extend(spec.joints.iter().map(|j| j.min_deg + offset));
            labels.push(Label { object, grasp: 1 });
        };
        for k in 0..6 {
            push(10.0 * k as f64, 1);
        }
        push(1.0, 1);
        for k in 0..4 {
            push(5.0 + 15.0 * k as f64, 2);
        }
        assert_eq!(angles.len(), labels.len() * d);
        Dataset::new(
            Hand::named("icub").expect("bundled"),
            angles,
            labels,
            None,
            &crate::dataset::LoadOptions::default(),
        )
        .expect("valid")
    }

    #[test]
    fn pairs_are_same_object_non_trivial_and_counted() {
        let ds = dataset();
        let all: Vec<usize> = (0..ds.len()).collect();
        let drawn = draw_among(
            &ds,
            &all,
            PairDraw {
                count: 1000,
                seed: 4,
                trivial_deg: 5.0,
            },
        );
        // Object 1: C(7,2) = 21 pairs, one trivial (grasps 0 and 6, 1° apart); object 2: 6.
        assert_eq!(drawn.trivial, 1);
        assert_eq!(drawn.candidates, 26);
        assert_eq!(drawn.pairs.len(), 26);
        for &(a, b) in &drawn.pairs {
            assert!(a < b);
            assert_eq!(ds.labels()[a].object, ds.labels()[b].object);
            assert!(rms_distance_deg(&ds, a, b) >= 5.0);
        }
        let mut unique = drawn.pairs.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), 26, "no pair twice");
    }

    #[test]
    fn objects_take_turns_and_strata_alternate() {
        let ds = dataset();
        let all: Vec<usize> = (0..ds.len()).collect();
        let draw = PairDraw {
            count: 8,
            seed: 1,
            trivial_deg: 5.0,
        };
        let drawn = draw_among(&ds, &all, draw);
        assert_eq!(drawn.pairs.len(), 8);
        // Two objects, alternating: four pairs each, though object 1 has 20 and object 2 six.
        let of_object = |o: u8| {
            drawn
                .pairs
                .iter()
                .filter(|(a, _)| ds.labels()[*a].object == o)
                .count()
        };
        assert_eq!((of_object(1), of_object(2)), (4, 4));
        // Object 1's first three turns take three different strata.
        let first: Vec<usize> = drawn
            .pairs
            .iter()
            .zip(&drawn.strata)
            .filter(|((a, _), _)| ds.labels()[*a].object == 1)
            .map(|(_, s)| *s)
            .take(3)
            .collect();
        let mut sorted = first.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), 3, "strata {first:?}");
        // Seeded: the same seed gives the same pairs, another seed others.
        assert_eq!(draw_among(&ds, &all, draw), drawn);
        assert_ne!(
            draw_among(&ds, &all, PairDraw { seed: 2, ..draw }).pairs,
            drawn.pairs
        );
    }

    #[test]
    fn only_the_given_grasps_are_drawn() {
        let ds = dataset();
        let among = [0, 2, 4, 7, 8];
        let drawn = draw_among(
            &ds,
            &among,
            PairDraw {
                count: 100,
                seed: 0,
                trivial_deg: 0.0,
            },
        );
        // Object 1: C(3,2) = 3; object 2: 1.
        assert_eq!(drawn.pairs.len(), 4);
        assert!(drawn
            .pairs
            .iter()
            .all(|(a, b)| among.contains(a) && among.contains(b)));
    }

    #[test]
    fn held_out_test_pairs_and_calibration_pairs_share_no_grasp() {
        let ds = crate::dataset::load(
            &crate::dataset::bundled(Hand::named("icub").expect("bundled")),
            &crate::dataset::LoadOptions::default(),
        )
        .expect("bundled data");
        let h = crate::dataset::Holdout {
            fraction: 0.2,
            seed: 0,
        };
        let (source, test) = test_pairs(&ds, Some(&h), 100, 0, 10.0);
        assert_eq!(source, PairSource::HeldOut);
        assert_eq!(test.pairs.len(), 100, "the bundled iCub data has enough");
        let held = h.split(ds.labels()).held_out;
        assert!(test
            .pairs
            .iter()
            .all(|(a, b)| held.binary_search(a).is_ok() && held.binary_search(b).is_ok()));
        assert!(test
            .pairs
            .iter()
            .all(|&(a, b)| rms_distance_deg(&ds, a, b) >= 10.0));
        let calibration = calibration_pairs(&ds, &h, 100, 0, 10.0);
        assert_eq!(calibration.pairs.len(), 100);
        assert!(calibration
            .pairs
            .iter()
            .all(|(a, b)| held.binary_search(a).is_err() && held.binary_search(b).is_err()));
        // Without a split: the object-balanced draw over every grasp, as before.
        let (source, all) = test_pairs(&ds, None, 30, 0, 10.0);
        assert_eq!(source, PairSource::AllGrasps);
        assert_eq!(
            all.pairs,
            crate::dataset::prepare::draw_pairs(ds.labels(), 30, 0)
        );
    }
}
