//! Whether a model's latent codes group grasps by a label: the silhouette score of μ.
//!
//! For code i with label L, a(i) is the mean Euclidean distance to the other codes labelled L
//! and b(i) the smallest mean distance to the codes of another label; s(i) = (b − a) / max(a,
//! b), and 0 for a label held by one code alone. The score is the mean of s(i): near 1 for
//! tight, separate groups, near 0 for overlapping ones, negative when codes sit closer to
//! another group than to their own (Rousseeuw 1987).

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The silhouette score of the rows of `points` grouped by `labels`; `None` with fewer than
/// two labels.
pub fn silhouette(points: &DMatrix<f64>, labels: &[u8]) -> Option<f64> {
    let n = points.nrows();
    let mut groups: BTreeMap<u8, Vec<usize>> = BTreeMap::new();
    for (i, &l) in labels.iter().enumerate().take(n) {
        groups.entry(l).or_default().push(i);
    }
    if groups.len() < 2 || n == 0 {
        return None;
    }
    // Row-major copy: distances without a temporary vector each (N² of them at N = 20k).
    let dz = points.ncols();
    let rows: Vec<f64> = (0..n)
        .flat_map(|i| (0..dz).map(move |k| points[(i, k)]))
        .collect();
    let dist = |i: usize, j: usize| {
        let (a, b) = (&rows[i * dz..(i + 1) * dz], &rows[j * dz..(j + 1) * dz]);
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    };
    let mut total = 0.0;
    for i in 0..n {
        let own = &groups[&labels[i]];
        if own.len() < 2 {
            continue;
        }
        let mean_to = |g: &[usize]| {
            let (sum, count) = g
                .iter()
                .filter(|&&j| j != i)
                .fold((0.0, 0usize), |(s, c), &j| (s + dist(i, j), c + 1));
            sum / count.max(1) as f64
        };
        let a = mean_to(own);
        let b = groups
            .iter()
            .filter(|(l, _)| **l != labels[i])
            .map(|(_, g)| mean_to(g))
            .fold(f64::INFINITY, f64::min);
        let m = a.max(b);
        if m > 0.0 {
            total += (b - a) / m;
        }
    }
    Some(total / n as f64)
}

/// How the codes μ of a dataset cluster.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Clustering {
    /// Silhouette of μ grouped by object.
    pub by_object: Option<f64>,
    /// Silhouette of μ grouped by grasp type.
    pub by_grasp_type: Option<f64>,
}

impl Clustering {
    /// The clustering of codes `mu` of a dataset with these labels.
    pub fn of(mu: &DMatrix<f64>, labels: &[crate::dataset::Label]) -> Self {
        let objects: Vec<u8> = labels.iter().map(|l| l.object).collect();
        let grasps: Vec<u8> = labels.iter().map(|l| l.grasp).collect();
        Self {
            by_object: silhouette(mu, &objects),
            by_grasp_type: silhouette(mu, &grasps),
        }
    }

    /// "silhouette of μ: by object 0.12, by grasp type −0.03".
    pub fn text(&self) -> String {
        let f = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.3}"));
        format!(
            "silhouette of μ (1 = tight separate groups, 0 = none): by object {}, by grasp type {}",
            f(self.by_object),
            f(self.by_grasp_type)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
