//! Metric 2 of the thesis (§4.4.2): clusters per object that meet at their closest grasps.
//!
//! Diagonal of G: α × the mean over objects of the mean distance of the object's grasps to the
//! object's centre (as metric 1). Off-diagonal: β × the mean, over pairs of objects, of the
//! distance between their closest grasps. Distances in the training scale.

use synergy_plugin_api::geometry::{distance, mean_object_spread, object_groups, uniform_metric};
use synergy_plugin_api::{export_metric, DatasetView, MetricPlugin, ParamSpec, Params};

/// The plugin.
pub struct ClosestGrasps;

impl MetricPlugin for ClosestGrasps {
    const NAME: &'static str = "metric2-closest-grasps";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const DESCRIPTION: &'static str =
        "thesis metric 2: diagonal α·mean object spread, off-diagonal β·mean distance between the closest grasps of two objects";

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
                "scale of the off-diagonal (closest grasps)",
            ),
        ]
    }

    fn metric_tensor(data: &DatasetView<'_>, dz: usize, p: &Params) -> Result<Vec<f64>, String> {
        let groups = object_groups(data);
        if groups.len() < 2 {
            return Err("needs grasps of at least 2 objects".into());
        }
        let mut sum = 0.0;
        let mut pairs = 0usize;
        for (a, (_, ga)) in groups.iter().enumerate() {
            for (_, gb) in &groups[a + 1..] {
                let closest = ga
                    .iter()
                    .flat_map(|&i| gb.iter().map(move |&j| (i, j)))
                    .map(|(i, j)| distance(data.row(i), data.row(j)))
                    .fold(f64::INFINITY, f64::min);
                sum += closest;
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

export_metric!(ClosestGrasps);

#[cfg(test)]
mod tests {
    use super::*;
    use synergy_plugin_api::testing::{params, TestData};

    #[test]
    fn known_values_on_a_tiny_dataset() {
        // As metric 1's test (mean spread 1); the closest grasps of the two objects are (0,0) and
        // (0,3), 3 apart.
        let data = TestData::new(
            &[&[0.0, 0.0], &[2.0, 0.0], &[0.0, 3.0], &[0.0, 5.0]],
            &[1, 1, 2, 2],
        );
        let g = ClosestGrasps::metric_tensor(
            &data.view(),
            3,
            &params(&[("alpha", 1.0), ("beta", 0.5)]),
        )
        .expect("G");
        assert_eq!(g.len(), 9);
        for (k, v) in g.iter().enumerate() {
            let expected = if k % 4 == 0 { 1.0 } else { 1.5 };
            assert!((v - expected).abs() < 1e-12, "{g:?}");
        }
    }
}
