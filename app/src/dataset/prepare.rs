//! Data preparation (thesis §4.1): the [0, 1] training scale, the data centre, per-object
//! centres, the N × N real-space distance matrix and seeded same-object test pairs.
//!
//! Matrices are `nalgebra::DMatrix<f64>` with one grasp per row. The scale maps each joint's
//! range `[min, max]` (degrees) linearly onto `[0, 1]`; distances and centres are computed in
//! whatever scale the rows are given in.

use std::collections::{BTreeMap, HashSet};

use nalgebra::{DMatrix, DVector};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synergy_hands::HandSpec;

use super::{Dataset, Label};

/// Maps degrees to the [0, 1] training scale of a hand and back.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaler {
    min: Vec<f64>,
    span: Vec<f64>,
}

impl Scaler {
    /// The scale given by each joint's range.
    pub fn for_hand(spec: &HandSpec) -> Self {
        Self {
            min: spec.joints.iter().map(|j| j.min_deg).collect(),
            span: spec.joints.iter().map(|j| j.span_deg()).collect(),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.min.len()
    }

    /// Per-joint lower limits (degrees), the values that map to 0.
    pub fn min_deg(&self) -> &[f64] {
        &self.min
    }

    /// Per-joint ranges (degrees), the divisors of the scale.
    pub fn span_deg(&self) -> &[f64] {
        &self.span
    }

    /// One grasp from degrees to the training scale.
    pub fn scale(&self, degrees: &[f64]) -> Vec<f64> {
        degrees
            .iter()
            .zip(self.min.iter().zip(&self.span))
            .map(|(a, (lo, s))| (a - lo) / s)
            .collect()
    }

    /// One grasp from the training scale back to degrees.
    pub fn unscale(&self, unit: &[f64]) -> Vec<f64> {
        unit.iter()
            .zip(self.min.iter().zip(&self.span))
            .map(|(u, (lo, s))| lo + u * s)
            .collect()
    }

    /// Every grasp of a dataset in the training scale, N × D.
    pub fn scale_dataset(&self, dataset: &Dataset) -> DMatrix<f64> {
        let (n, d) = (dataset.len(), dataset.dof());
        DMatrix::from_fn(n, d, |i, j| {
            (dataset.grasp(i)[j] - self.min[j]) / self.span[j]
        })
    }
}

/// The mean row (the data centre).
pub fn centre(rows: &DMatrix<f64>) -> DVector<f64> {
    let n = rows.nrows().max(1) as f64;
    DVector::from_iterator(rows.ncols(), rows.column_iter().map(|c| c.sum() / n))
}

/// The mean row of each object's grasps, by object id.
pub fn object_centres(rows: &DMatrix<f64>, labels: &[Label]) -> BTreeMap<u8, DVector<f64>> {
    let mut sums = BTreeMap::<u8, (DVector<f64>, usize)>::new();
    for (i, l) in labels.iter().enumerate() {
        let entry = sums
            .entry(l.object)
            .or_insert_with(|| (DVector::zeros(rows.ncols()), 0));
        entry.0 += rows.row(i).transpose();
        entry.1 += 1;
    }
    sums.into_iter()
        .map(|(id, (sum, count))| (id, sum / count as f64))
        .collect()
}

/// The symmetric N × N matrix of Euclidean distances between rows.
pub fn distance_matrix(rows: &DMatrix<f64>) -> DMatrix<f64> {
    let n = rows.nrows();
    let mut out = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in (i + 1)..n {
            let d = (rows.row(i) - rows.row(j)).norm();
            out[(i, j)] = d;
            out[(j, i)] = d;
        }
    }
    out
}

/// Draw up to `count` distinct unordered pairs `(a, b)`, `a < b`, of grasps of the same object,
/// balanced over objects: objects take turns (in a seeded order) and each turn draws one new
/// pair of that object. Objects whose pairs are used up drop out, so fewer than `count` pairs
/// come back only when the dataset has fewer. The same seed gives the same pairs.
pub fn draw_pairs(labels: &[Label], count: usize, seed: u64) -> Vec<(usize, usize)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut by_object = BTreeMap::<u8, Vec<usize>>::new();
    for (i, l) in labels.iter().enumerate() {
        by_object.entry(l.object).or_default().push(i);
    }
    // Each object: its grasps and the pairs already taken.
    type Pool = (Vec<usize>, HashSet<(usize, usize)>);
    let mut pools: Vec<Pool> = by_object
        .into_values()
        .filter(|g| g.len() >= 2)
        .map(|g| (g, HashSet::new()))
        .collect();
    pools.shuffle(&mut rng);

    let mut pairs = Vec::with_capacity(count);
    while pairs.len() < count && !pools.is_empty() {
        let mut k = 0;
        while k < pools.len() && pairs.len() < count {
            let (grasps, taken) = &mut pools[k];
            let possible = grasps.len() * (grasps.len() - 1) / 2;
            if taken.len() == possible {
                pools.remove(k);
                continue;
            }
            let pair = if taken.len() * 2 < possible {
                // Sparse: rejection sampling finds a fresh pair in a few tries.
                loop {
                    let a = grasps[rng.gen_range(0..grasps.len())];
                    let b = grasps[rng.gen_range(0..grasps.len())];
                    let p = (a.min(b), a.max(b));
                    if a != b && !taken.contains(&p) {
                        break p;
                    }
                }
            } else {
                // Dense: pick uniformly among the pairs left.
                let left: Vec<(usize, usize)> = (0..grasps.len())
                    .flat_map(|i| ((i + 1)..grasps.len()).map(move |j| (i, j)))
                    .map(|(i, j)| (grasps[i], grasps[j]))
                    .filter(|p| !taken.contains(p))
                    .collect();
                left[rng.gen_range(0..left.len())]
            };
            taken.insert(pair);
            pairs.push(pair);
            k += 1;
        }
    }
    pairs
}

/// Everything §4.1 prepares from a dataset, in the training scale.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The scale used.
    pub scaler: Scaler,
    /// N × D grasps in the training scale.
    pub scaled: DMatrix<f64>,
    /// The data centre (training scale).
    pub centre: DVector<f64>,
    /// Per-object centres (training scale).
    pub object_centres: BTreeMap<u8, DVector<f64>>,
}

impl Prepared {
    /// Prepare a dataset.
    pub fn new(dataset: &Dataset) -> Self {
        let scaler = Scaler::for_hand(dataset.spec());
        let scaled = scaler.scale_dataset(dataset);
        Self {
            centre: centre(&scaled),
            object_centres: object_centres(&scaled, dataset.labels()),
            scaled,
            scaler,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use synergy_hands::Hand;

    fn labels(objects: &[u8]) -> Vec<Label> {
        objects
            .iter()
            .map(|&object| Label { object, grasp: 1 })
            .collect()
    }

    #[test]
    fn scale_maps_the_range_onto_the_unit_interval_and_back() {
        let s = Scaler::for_hand(Hand::named("shadow").expect("bundled").spec());
        let lo: Vec<f64> = Hand::named("shadow")
            .expect("bundled")
            .spec()
            .joints
            .iter()
            .map(|j| j.min_deg)
            .collect();
        let hi: Vec<f64> = Hand::named("shadow")
            .expect("bundled")
            .spec()
            .joints
            .iter()
            .map(|j| j.max_deg)
            .collect();
        assert!(s.scale(&lo).iter().all(|v| *v == 0.0));
        assert!(s.scale(&hi).iter().all(|v| *v == 1.0));
        // FFJ4 spans -20..20: 10 degrees is 0.75 of the way.
        let mut x = lo.clone();
        x[0] = 10.0;
        assert_eq!(s.scale(&x)[0], 0.75);
        let back = s.unscale(&s.scale(&x));
        for (a, b) in back.iter().zip(&x) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn centres_and_distances_known_values() {
        // Three points of a 3-4-5 triangle: (0,0), (3,0), (0,4).
        let rows = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 3.0, 0.0, 0.0, 4.0]);
        let c = centre(&rows);
        assert_eq!(c.as_slice(), &[1.0, 4.0 / 3.0]);
        let d = distance_matrix(&rows);
        assert_eq!(d[(0, 1)], 3.0);
        assert_eq!(d[(0, 2)], 4.0);
        assert_eq!(d[(1, 2)], 5.0);
        assert_eq!(d[(2, 1)], 5.0);
        assert_eq!(d[(1, 1)], 0.0);
        let oc = object_centres(&rows, &labels(&[7, 7, 2]));
        assert_eq!(oc[&7].as_slice(), &[1.5, 0.0]);
        assert_eq!(oc[&2].as_slice(), &[0.0, 4.0]);
    }

    #[test]
    fn pairs_are_same_object_distinct_seeded_and_balanced() {
        let l = labels(&[1, 1, 1, 1, 2, 2, 2, 3, 3, 4, 1, 2]);
        let a = draw_pairs(&l, 8, 42);
        assert_eq!(a, draw_pairs(&l, 8, 42), "same seed, same pairs");
        assert_ne!(a, draw_pairs(&l, 8, 43), "another seed, other pairs");
        assert_eq!(a.len(), 8);
        let set: HashSet<_> = a.iter().collect();
        assert_eq!(set.len(), a.len(), "distinct");
        for &(i, j) in &a {
            assert!(i < j);
            assert_eq!(l[i].object, l[j].object);
        }
        // Object 4 has one grasp and forms no pair; objects 1, 2 and 3 take turns, so the
        // first three pairs are of three different objects.
        let firsts: HashSet<u8> = a[..3].iter().map(|&(i, _)| l[i].object).collect();
        assert_eq!(firsts.len(), 3);
        // All pairs possible: 10 (object 1, 5 grasps) + 6 (object 2) + 1 (object 3) = 17.
        assert_eq!(draw_pairs(&l, 100, 1).len(), 17);
    }
}
