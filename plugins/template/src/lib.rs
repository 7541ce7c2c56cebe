//! A template metric plugin: copy this crate to start your own (see plugins/README.md).
//!
//! It computes G = s · I: the Euclidean metric scaled by `s`. Replace `metric_tensor` with
//! your own; the host checks that G is d_z × d_z, finite, symmetric and positive definite.

use synergy_plugin_api::geometry::uniform_metric;
use synergy_plugin_api::{export_metric, DatasetView, MetricPlugin, ParamSpec, Params};

/// The plugin: a type that implements [`MetricPlugin`].
pub struct ScaledIdentity;

impl MetricPlugin for ScaledIdentity {
    // The name users pass to `synergy train --metric`.
    const NAME: &'static str = "template-scaled-identity";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const DESCRIPTION: &'static str = "template: G = s·I";

    fn params() -> Vec<ParamSpec> {
        vec![ParamSpec::float(
            "s",
            1.0,
            1e-9,
            1e9,
            "scale of the identity",
        )]
    }

    fn metric_tensor(
        _data: &DatasetView<'_>,
        dz: usize,
        params: &Params,
    ) -> Result<Vec<f64>, String> {
        // `_data.values` holds the N × D grasps in the training scale, row-major;
        // `synergy_plugin_api::geometry` has distances, object groups and centres.
        Ok(uniform_metric(dz, params.get("s")?, 0.0))
    }
}

// Writes the library's exported root module; panics in your code become error values.
export_metric!(ScaledIdentity);

#[cfg(test)]
mod tests {
    use super::*;
    use synergy_plugin_api::testing::{params, TestData};

    #[test]
    fn g_is_the_scaled_identity() {
        let data = TestData::new(&[&[0.0], &[1.0]], &[1, 1]);
        let g = ScaledIdentity::metric_tensor(&data.view(), 2, &params(&[("s", 3.0)])).expect("G");
        assert_eq!(g, vec![3.0, 0.0, 0.0, 3.0]);
    }
}
