//! Collapse diagnostics: does decode(μ, c) still tell the grasps of one object apart?
//!
//! A CVAE whose encoder means μ squeeze together while σ stays near the prior's 1 decodes
//! almost one grasp per object: its paths barely move and so look smooth, while they miss the
//! grasps they should join. Two numbers show it:
//!
//! - the share of the data's *within-object* variance (degrees², summed over joints) that the
//!   reconstructions decode(μ_i, c_i) keep: near 0 when collapsed;
//! - per latent dimension, the spread (standard deviation over grasps) of μ against the mean
//!   σ: a dimension with spread ≪ σ carries nothing the decoder can use.

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::model::checkpoint::TrainedModel;

/// A model whose reconstructions keep less than this share of the within-object variance is
/// flagged as collapsed.
///
/// Measured on the bundled data: the 192 CVAE cells of the shipped study
/// (`docs/results/study/grid`) keep 85–96 %, and healthy cells of the G-scale study 60–88 %.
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

/// Diagnose `model` on `dataset`, whose codes are `enc` (`model.encode_dataset(dataset)`);
/// `None` for a PCA model.
pub fn diagnose(
    model: &TrainedModel,
    dataset: &Dataset,
    enc: &crate::model::Encoding,
) -> Result<Option<Collapse>, String> {
    if model.manifest.kind != "cvae" {
        return Ok(None);
    }
    let objects: Vec<u8> = dataset.labels().iter().map(|l| l.object).collect();
    let recon = model.decode_degrees(&enc.mu, &objects)?;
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
    Ok(Some(Collapse {
        variance_kept: kept,
        latent,
        collapsed: kept < COLLAPSE_THRESHOLD,
    }))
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
}
