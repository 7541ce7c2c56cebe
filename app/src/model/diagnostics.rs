//! Diagnostics of a trained model's latent space: has it collapsed, and do its codes group the
//! grasps by a label?
//!
//! **Collapse** — does decode(μ, c) still tell the grasps of one object apart?
//! A CVAE whose encoder means μ squeeze together while σ stays near the prior's 1 decodes
//! almost one grasp per object: its paths barely move and so look smooth, while they miss the
//! grasps they should join. Two numbers show it:
//!
//! - the share of the data's *within-object* variance (degrees², summed over joints) that the
//!   reconstructions decode(μ_i, c_i) keep: near 0 when collapsed;
//! - per latent dimension, the spread (standard deviation over grasps) of μ against the mean
//!   σ: a dimension with spread ≪ σ carries nothing the decoder can use.
//!
//! **Clustering** — whether a model's latent codes group grasps by a label: the silhouette
//! score of μ.
//!
//! For code i with label L, a(i) is the mean Euclidean distance to the other codes labelled L
//! and b(i) the smallest mean distance to the codes of another label; s(i) = (b − a) / max(a,
//! b), and 0 for a label held by one code alone. The score is the mean of s(i): near 1 for
//! tight, separate groups, near 0 for overlapping ones, negative when codes sit closer to
//! another group than to their own (Rousseeuw 1987).
//!
//! Both are pure statistics of codes and reconstructions: the caller encodes and decodes once.

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::model::Encoding;

/// A model whose reconstructions keep less than this share of the within-object variance is
/// flagged as collapsed.
///
/// Measured on the bundled data: the 48 CVAE cells of the shipped study
/// (`docs/results/study/grid`, trained on 80 % of the grasps) keep 94–99 %, and healthy cells of
/// the G-scale study 60–88 %.
/// Models that collapse (metrics 1 and 2 with `--metric-scale none`, w_KL ≥ 0.1) keep
/// 0.0–12 %. 25 % sits in the gap.
pub const COLLAPSE_THRESHOLD: f64 = 0.25;

/// One latent dimension's spread of μ against σ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatentSpread {
    /// Standard deviation of μ over the grasps.
    pub mu_std: f64,
    /// Mean σ over the grasps (0 for PCA).
    pub sigma_mean: f64,
}

/// The diagnostics of one model on one dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Collapse {
    /// Share (0..1) of the within-object variance of the grasps that decode(μ, c) keeps.
    pub variance_kept: f64,
    /// Per latent dimension.
    pub latent: Vec<LatentSpread>,
    /// `variance_kept` < [`COLLAPSE_THRESHOLD`].
    pub collapsed: bool,
}

impl Collapse {
    /// One line for people, e.g. "collapsed: decode(μ) keeps 1.2 % of the within-object
    /// variance (threshold 25 %)".
    pub fn text(&self) -> String {
        let spread: Vec<String> = self
            .latent
            .iter()
            .map(|l| format!("{:.2}/{:.2}", l.mu_std, l.sigma_mean))
            .collect();
        format!(
            "{}: decode(μ, c) keeps {:.1} % of the within-object variance (collapsed below {:.0} %); μ spread / mean σ per dimension: {}",
            if self.collapsed { "COLLAPSED" } else { "not collapsed" },
            100.0 * self.variance_kept,
            100.0 * COLLAPSE_THRESHOLD,
            spread.join(" ")
        )
    }
}

/// Sum over objects of the squared distances of rows to their object's mean row.
fn within_object_scatter(rows: &dyn Fn(usize) -> Vec<f64>, groups: &[Vec<usize>]) -> f64 {
    let mut total = 0.0;
    for g in groups {
        let vals: Vec<Vec<f64>> = g.iter().map(|&i| rows(i)).collect();
        let d = vals.first().map_or(0, Vec::len);
        let mean: Vec<f64> = (0..d)
            .map(|j| vals.iter().map(|v| v[j]).sum::<f64>() / vals.len() as f64)
            .collect();
        total += vals
            .iter()
            .map(|v| {
                v.iter()
                    .zip(&mean)
                    .map(|(a, m)| (a - m).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>();
    }
    total
}

/// The share of within-object scatter of `data` that `recon` keeps (rows by grasp index).
pub fn variance_kept(
    data: &dyn Fn(usize) -> Vec<f64>,
    recon: &dyn Fn(usize) -> Vec<f64>,
    groups: &[Vec<usize>],
) -> f64 {
    let base = within_object_scatter(data, groups);
    if base <= 0.0 {
        return 1.0;
    }
    within_object_scatter(recon, groups) / base
}

/// Diagnose a CVAE on `dataset`, whose codes are `enc` (the model's `encode_dataset`) and
/// whose reconstructions decode(μ, c) in degrees are `recon`, one row per grasp.
pub fn diagnose(dataset: &Dataset, enc: &Encoding, recon: &DMatrix<f64>) -> Collapse {
    let groups: Vec<Vec<usize>> = dataset.grasps_by_object().into_values().collect();
    let kept = variance_kept(
        &|i| dataset.grasp(i).to_vec(),
        &|i| recon.row(i).iter().copied().collect(),
        &groups,
    );
    let n = enc.mu.nrows().max(1) as f64;
    let latent = (0..enc.mu.ncols())
        .map(|k| {
            let col = enc.mu.column(k);
            let mean = col.sum() / n;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            LatentSpread {
                mu_std: var.sqrt(),
                sigma_mean: enc.sigma.column(k).sum() / n,
            }
        })
        .collect();
    Collapse {
        variance_kept: kept,
        latent,
        collapsed: kept < COLLAPSE_THRESHOLD,
    }
}

/// The silhouette score of the rows of `points` grouped by `labels`; `None` with fewer than
/// two labels.
pub fn silhouette(points: &DMatrix<f64>, labels: &[u8]) -> Option<f64> {
    silhouettes(points, &[labels])[0]
}

/// [`silhouette`] under each labelling of the same rows, each point's distances computed once
/// for all of them (the same sums in the same order, so the same scores bit for bit).
pub fn silhouettes(points: &DMatrix<f64>, labellings: &[&[u8]]) -> Vec<Option<f64>> {
    let n = points.nrows();
    let groups: Vec<BTreeMap<u8, Vec<usize>>> = labellings
        .iter()
        .map(|labels| {
            let mut groups: BTreeMap<u8, Vec<usize>> = BTreeMap::new();
            for (i, &l) in labels.iter().enumerate().take(n) {
                groups.entry(l).or_default().push(i);
            }
            groups
        })
        .collect();
    let scored: Vec<bool> = groups.iter().map(|g| g.len() >= 2 && n > 0).collect();
    if !scored.contains(&true) {
        return vec![None; labellings.len()];
    }
    // Row-major copy: distances without a temporary vector each (N² of them at N = 20k).
    let dz = points.ncols();
    let rows: Vec<f64> = (0..n)
        .flat_map(|i| (0..dz).map(move |k| points[(i, k)]))
        .collect();
    let mut to = vec![0.0; n];
    let mut totals = vec![0.0; labellings.len()];
    for i in 0..n {
        let a_row = &rows[i * dz..(i + 1) * dz];
        for (j, d) in to.iter_mut().enumerate() {
            *d = a_row
                .iter()
                .zip(&rows[j * dz..(j + 1) * dz])
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt();
        }
        for (k, labels) in labellings.iter().enumerate() {
            if !scored[k] {
                continue;
            }
            let own = &groups[k][&labels[i]];
            if own.len() < 2 {
                continue;
            }
            let mean_to = |g: &[usize]| {
                let (sum, count) = g
                    .iter()
                    .filter(|&&j| j != i)
                    .fold((0.0, 0usize), |(s, c), &j| (s + to[j], c + 1));
                sum / count.max(1) as f64
            };
            let a = mean_to(own);
            let b = groups[k]
                .iter()
                .filter(|(l, _)| **l != labels[i])
                .map(|(_, g)| mean_to(g))
                .fold(f64::INFINITY, f64::min);
            let m = a.max(b);
            if m > 0.0 {
                totals[k] += (b - a) / m;
            }
        }
    }
    totals
        .into_iter()
        .zip(scored)
        .map(|(t, ok)| ok.then(|| t / n as f64))
        .collect()
}

/// How the codes μ of a dataset cluster.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Clustering {
    /// Silhouette of μ grouped by object.
    pub by_object: Option<f64>,
    /// Silhouette of μ grouped by grasp type.
    pub by_grasp_type: Option<f64>,
    /// The grasps the scores were computed on when there were more than
    /// [`SILHOUETTE_SAMPLE`] (a seeded sample of that many; `None`: all of them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampled_of: Option<usize>,
}

/// Grasps the silhouette is computed on at most: it is O(N²), so above this a seeded sample
/// of this many stands in (50 000 rows took 25 s of a 28 s `train` before).
pub const SILHOUETTE_SAMPLE: usize = 4000;

impl Clustering {
    /// The clustering of codes `mu` of a dataset with these labels.
    pub fn of(mu: &DMatrix<f64>, labels: &[crate::dataset::Label]) -> Self {
        let n = mu.nrows().min(labels.len());
        let rows: Vec<usize> = if n > SILHOUETTE_SAMPLE {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
            let mut all: Vec<usize> = (0..n).collect();
            for k in 0..SILHOUETTE_SAMPLE {
                let j = rng.gen_range(k..n);
                all.swap(k, j);
            }
            let mut picked = all[..SILHOUETTE_SAMPLE].to_vec();
            picked.sort_unstable();
            picked
        } else {
            (0..n).collect()
        };
        let points = mu.select_rows(&rows);
        let objects: Vec<u8> = rows.iter().map(|&i| labels[i].object).collect();
        let grasps: Vec<u8> = rows.iter().map(|&i| labels[i].grasp).collect();
        let scores = silhouettes(&points, &[&objects, &grasps]);
        Self {
            by_object: scores[0],
            by_grasp_type: scores[1],
            sampled_of: (n > SILHOUETTE_SAMPLE).then_some(n),
        }
    }

    /// "silhouette of μ: by object 0.12, by grasp type −0.03".
    pub fn text(&self) -> String {
        let f = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.3}"));
        format!(
            "silhouette of μ (1 = tight separate groups, 0 = none): by object {}, by grasp type {}{}",
            f(self.by_object),
            f(self.by_grasp_type),
            self.sampled_of.map_or(String::new(), |n| format!(
                " (on a seeded sample of {SILHOUETTE_SAMPLE} of the {n} grasps)"
            ))
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variance_kept_known_values() {
        // Two objects, two grasps each, one joint: data deviations ±1 and ±2 (scatter 2 + 8);
        // the reconstruction halves every deviation (scatter 0.5 + 2): a quarter is kept.
        let data = [1.0, 3.0, 10.0, 14.0];
        let recon = [1.5, 2.5, 11.0, 13.0];
        let groups = vec![vec![0, 1], vec![2, 3]];
        let kept = variance_kept(&|i| vec![data[i]], &|i| vec![recon[i]], &groups);
        assert!((kept - 0.25).abs() < 1e-12, "{kept}");
        // One grasp per object (the object mean) keeps nothing; the data itself keeps all.
        let means = [2.0, 2.0, 12.0, 12.0];
        assert_eq!(
            variance_kept(&|i| vec![data[i]], &|i| vec![means[i]], &groups),
            0.0
        );
        assert_eq!(
            variance_kept(&|i| vec![data[i]], &|i| vec![data[i]], &groups),
            1.0
        );
    }

    /// Above the sample size the scores come from a seeded sample, said in the record and the
    /// text, and they stay near the full computation's; below it nothing changes.
    #[test]
    fn a_large_set_of_codes_is_scored_on_a_seeded_sample() {
        use rand::{Rng, SeedableRng};
        let n = SILHOUETTE_SAMPLE + 1000;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let labels: Vec<crate::dataset::Label> = (0..n)
            .map(|i| crate::dataset::Label {
                object: (i % 4) as u8 + 1,
                grasp: (i % 3) as u8 + 1,
            })
            .collect();
        // Objects offset along the first axis, noise on both.
        let mu = DMatrix::from_fn(n, 2, |i, k| {
            let centre = if k == 0 { (i % 4) as f64 } else { 0.0 };
            centre + rng.gen_range(-0.6..0.6)
        });
        let c = Clustering::of(&mu, &labels);
        assert_eq!(c.sampled_of, Some(n));
        assert!(c
            .text()
            .contains("on a seeded sample of 4000 of the 5000 grasps"));
        let objects: Vec<u8> = labels.iter().map(|l| l.object).collect();
        let full = silhouette(&mu, &objects).expect("labels");
        let sampled = c.by_object.expect("labels");
        assert!(
            (full - sampled).abs() < 0.02,
            "full {full}, sampled {sampled}"
        );
        assert_eq!(Clustering::of(&mu, &labels), c, "seeded");
        let small = Clustering::of(&mu.rows(0, 100).into_owned(), &labels[..100]);
        assert_eq!(small.sampled_of, None);
        assert!(!small.text().contains("sample"));
    }

    /// Both labellings in one pass give each labelling's own score bit for bit, on codes
    /// where the two differ (and a labelling with one label alone stays `None`); the scores
    /// themselves are checked against hand-computed ones in `silhouette_known_values`.
    #[test]
    fn silhouettes_in_one_pass_are_each_labellings_own() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let n = 300;
        let objects: Vec<u8> = (0..n).map(|i| (i % 7) as u8).collect();
        let grasps: Vec<u8> = (0..n).map(|i| (i % 3) as u8).collect();
        let mu = DMatrix::from_fn(n, 4, |i, k| {
            let centre = if k == 0 { f64::from(objects[i]) } else { 0.0 };
            centre + rng.gen_range(-0.8..0.8)
        });
        let one = vec![1u8; n];
        let both = silhouettes(&mu, &[&objects, &grasps, &one]);
        let own = [silhouette(&mu, &objects), silhouette(&mu, &grasps)];
        assert_eq!(both[0].map(f64::to_bits), own[0].map(f64::to_bits));
        assert_eq!(both[1].map(f64::to_bits), own[1].map(f64::to_bits));
        assert_eq!(both[2], None);
        // Control: the two labellings score differently.
        assert!(own[0].expect("score") > own[1].expect("score") + 0.1);
    }

    #[test]
    fn silhouette_known_values() {
        // Points 0, 1 (label 1) and 4, 6 (label 2) on a line, computed by hand:
        // s(0) = (5 − 1)/5 = 0.8, s(1) = (4 − 1)/4 = 0.75, s(4) = (3.5 − 2)/3.5 = 3/7,
        // s(6) = (5.5 − 2)/5.5 = 7/11; mean 0.6538...
        let p = DMatrix::from_column_slice(4, 1, &[0.0, 1.0, 4.0, 6.0]);
        let s = silhouette(&p, &[1, 1, 2, 2]).expect("two labels");
        let expected = (0.8 + 0.75 + 3.0 / 7.0 + 7.0 / 11.0) / 4.0;
        assert!((s - expected).abs() < 1e-12, "{s} vs {expected}");
        // Swapping the labels across the groups makes every point closer to the other group.
        assert!(silhouette(&p, &[1, 2, 1, 2]).expect("two labels") < 0.0);
        // One label: no score.
        assert_eq!(silhouette(&p, &[1, 1, 1, 1]), None);
        // A label held by one point alone contributes 0 (label 3 on the point at 6).
        let s = silhouette(
            &DMatrix::from_column_slice(3, 1, &[0.0, 1.0, 6.0]),
            &[1, 1, 3],
        )
        .expect("two labels");
        // s(0) = (6 − 1)/6, s(1) = (5 − 1)/5, s(6) = 0.
        assert!((s - (5.0 / 6.0 + 0.8) / 3.0).abs() < 1e-12, "{s}");
    }
}
