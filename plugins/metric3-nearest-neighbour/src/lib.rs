//! Metric 3 of the thesis (§4.4.3): keep neighbourhoods, ignore objects.
//!
//! Diagonal of G: α × the mean distance of each grasp to its nearest other grasp. Off-diagonal:
//! β × the largest distance between any two grasps. Distances in the training scale.

use synergy_plugin_api::geometry::{distance, uniform_metric};
use synergy_plugin_api::{export_metric, DatasetView, MetricPlugin, ParamSpec, Params};

/// The plugin.
pub struct NearestNeighbour;

impl MetricPlugin for NearestNeighbour {
    const NAME: &'static str = "metric3-nearest-neighbour";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const DESCRIPTION: &'static str =
        "thesis metric 3: diagonal α·mean nearest-neighbour distance, off-diagonal β·largest pairwise distance";

    fn params() -> Vec<ParamSpec> {
        vec![
            ParamSpec::float(
                "alpha",
                1.0,
                0.0,
                1e6,
                "scale of the diagonal (nearest-neighbour distance)",
            ),
            ParamSpec::float(
                "beta",
                0.02,
                0.0,
                1e6,
                "scale of the off-diagonal (largest distance)",
            ),
        ]
    }

    fn metric_tensor(data: &DatasetView<'_>, dz: usize, p: &Params) -> Result<Vec<f64>, String> {
        let n = data.n;
        if n < 2 {
            return Err("needs at least 2 grasps".into());
        }
        let mut nearest = vec![f64::INFINITY; n];
        let mut largest = 0.0f64;
        for i in 0..n {
            for j in (i + 1)..n {
                let d = distance(data.row(i), data.row(j));
                nearest[i] = nearest[i].min(d);
                nearest[j] = nearest[j].min(d);
                largest = largest.max(d);
            }
        }
        let mean_nearest = nearest.iter().sum::<f64>() / n as f64;
        Ok(uniform_metric(
            dz,
            p.get("alpha")? * mean_nearest,
            p.get("beta")? * largest,
        ))
    }
}

export_metric!(NearestNeighbour);

#[cfg(test)]
mod tests {
    use super::*;
    use synergy_plugin_api::testing::{params, TestData};

    #[test]
    fn known_values_on_a_tiny_dataset() {
        // Nearest neighbours: every grasp has one at distance 2; the farthest pair is (2,0)
        // and (0,5), sqrt(29) apart.
        let data = TestData::new(
            &[&[0.0, 0.0], &[2.0, 0.0], &[0.0, 3.0], &[0.0, 5.0]],
            &[1, 1, 2, 2],
        );
        let g = NearestNeighbour::metric_tensor(
            &data.view(),
            2,
            &params(&[("alpha", 1.5), ("beta", 0.1)]),
        )
        .expect("G");
        let off = 0.1 * 29f64.sqrt();
        for (a, b) in g.iter().zip([3.0, off, off, 3.0]) {
            assert!((a - b).abs() < 1e-12, "{g:?}");
        }
    }
}
