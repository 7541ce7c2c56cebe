//! Metric 1 of the thesis (§4.4.1): clusters per object, far apart.
//!
//! Diagonal of G: α × the mean over objects of the mean distance of the object's grasps to the
//! object's centre. Off-diagonal: β × the mean distance between object centres (over pairs
//! of objects). Distances in the training scale.

use synergy_plugin_api::geometry::{
    centre, distance, mean_object_spread, object_groups, uniform_metric,
};
use synergy_plugin_api::{export_metric, DatasetView, MetricPlugin, ParamSpec, Params};

/// The plugin.
pub struct ObjectSpread;

impl MetricPlugin for ObjectSpread {
    const NAME: &'static str = "metric1-object-spread";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const DESCRIPTION: &'static str =
        "thesis metric 1: diagonal α·mean object spread, off-diagonal β·mean distance between object centres";

    fn params() -> Vec<ParamSpec> {
        vec![
            ParamSpec::float(
                "alpha",
                1.0,
                0.0,
                1e6,
                "scale of the diagonal (object spread)",
            ),
            // β = 0.5 keeps G positive definite with a margin on both bundled hands and
            // trains as well as β = 0 (docs/results/alpha-beta.md).
            ParamSpec::float(
                "beta",
                0.5,
                0.0,
                1e6,
                "scale of the off-diagonal (centre distance)",
            ),
        ]
    }

    fn metric_tensor(data: &DatasetView<'_>, dz: usize, p: &Params) -> Result<Vec<f64>, String> {
        let groups = object_groups(data);
        if groups.len() < 2 {
            return Err("needs grasps of at least 2 objects".into());
        }
        let centres: Vec<Vec<f64>> = groups.iter().map(|(_, rows)| centre(data, rows)).collect();
        let mut sum = 0.0;
        let mut pairs = 0usize;
        for i in 0..centres.len() {
            for j in (i + 1)..centres.len() {
                sum += distance(&centres[i], &centres[j]);
                pairs += 1;
            }
        }
        let diagonal = p.get("alpha")? * mean_object_spread(data);
        Ok(uniform_metric(
            dz,
            diagonal,
            p.get("beta")? * sum / pairs as f64,
        ))
    }
}

export_metric!(ObjectSpread);

#[cfg(test)]
mod tests {
    use super::*;
    use synergy_plugin_api::testing::{params, TestData};

    #[test]
    fn known_values_on_a_tiny_dataset() {
        // Object 1: (0,0), (2,0): centre (1,0), mean distance 1. Object 2: (0,3), (0,5):
        // centre (0,4), mean distance 1. Mean spread 1 (the thesis' sum would be 2); centres are
        // sqrt(17) apart.
        let data = TestData::new(
            &[&[0.0, 0.0], &[2.0, 0.0], &[0.0, 3.0], &[0.0, 5.0]],
            &[1, 1, 2, 2],
        );
        let g =
            ObjectSpread::metric_tensor(&data.view(), 2, &params(&[("alpha", 0.5), ("beta", 2.0)]))
                .expect("G");
        let off = 2.0 * 17f64.sqrt();
        let expected = [0.5, off, off, 0.5];
        for (a, b) in g.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{g:?}");
        }
        let one = TestData::new(&[&[0.0], &[1.0]], &[3, 3]);
        assert!(ObjectSpread::metric_tensor(
            &one.view(),
            2,
            &params(&[("alpha", 1.0), ("beta", 1.0)])
        )
        .is_err());
    }
}
