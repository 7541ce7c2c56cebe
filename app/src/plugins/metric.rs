//! A loaded plugin with parameter values, as a [`Metric`] for training.

use std::collections::BTreeMap;
use std::sync::Arc;

use abi_stable::std_types::{RResult, RSlice, RStr, RString};
use nalgebra::DMatrix;
use synergy_hands::OBJECTS;
use synergy_plugin_api::{DatasetView, ParamKind, ParamSpec, ParamValue};

use super::Plugin;
use crate::model::{Metric, MetricInput};

/// Check `NAME=VALUE` arguments against a plugin's parameters and fill in defaults; the
/// result has every declared parameter, in declaration order.
pub fn resolve_params(specs: &[ParamSpec], given: &[String]) -> Result<Vec<(String, f64)>, String> {
    let mut values: Vec<(String, f64)> = specs
        .iter()
        .map(|s| (s.name.to_string(), s.default))
        .collect();
    let known = || {
        specs
            .iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    for arg in given {
        let (name, value) = arg
            .split_once('=')
            .ok_or_else(|| format!("--metric-param '{arg}': expected NAME=VALUE"))?;
        let (name, value) = (name.trim(), value.trim());
        let spec = specs
            .iter()
            .find(|s| s.name.as_str() == name)
            .ok_or_else(|| {
                format!(
                    "unknown parameter '{name}': this metric takes {}",
                    if specs.is_empty() {
                        "none".to_string()
                    } else {
                        known()
                    }
                )
            })?;
        let v: f64 = value
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| format!("parameter '{name}': expected a number, found '{value}'"))?;
        if spec.kind == ParamKind::Integer && v.fract() != 0.0 {
            return Err(format!(
                "parameter '{name}': expected a whole number, found {v}"
            ));
        }
        if !(spec.min <= v && v <= spec.max) {
            return Err(format!(
                "parameter '{name}' = {v} is outside {}..={}",
                spec.min, spec.max
            ));
        }
        if let Some(slot) = values.iter_mut().find(|(n, _)| n == name) {
            slot.1 = v;
        }
    }
    Ok(values)
}

/// A plugin metric with its parameter values.
#[derive(Debug, Clone)]
pub struct PluginMetric {
    plugin: Arc<Plugin>,
    values: Vec<(String, f64)>,
}

impl PluginMetric {
    /// A metric from a plugin and `NAME=VALUE` arguments.
    pub fn new(plugin: Arc<Plugin>, given: &[String]) -> Result<Self, String> {
        let values = resolve_params(&plugin.params, given)?;
        Ok(Self { plugin, values })
    }

    /// The plugin.
    pub fn plugin(&self) -> &Plugin {
        &self.plugin
    }
}

impl Plugin {
    /// Call the plugin for G: d_z × d_z, as returned (not yet checked for symmetry or
    /// definiteness); errors name the plugin file.
    pub fn metric_tensor(
        &self,
        input: &MetricInput<'_>,
        dz: usize,
        values: &[(String, f64)],
    ) -> Result<DMatrix<f64>, String> {
        let ds = input.dataset;
        let (n, d) = (ds.len(), ds.dof());
        let scaled = &input.prepared.scaled;
        let values_unit: Vec<f64> = (0..n)
            .flat_map(|i| (0..d).map(move |j| scaled[(i, j)]))
            .collect();
        let objects: Vec<u8> = ds.labels().iter().map(|l| l.object).collect();
        let grasps: Vec<u8> = ds.labels().iter().map(|l| l.grasp).collect();
        let object_names: Vec<RStr<'static>> =
            OBJECTS.iter().map(|o| RStr::from_str(o.name)).collect();
        let joint_names: Vec<RStr<'static>> = ds.spec().joint_names().map(RStr::from_str).collect();
        let view = DatasetView {
            n,
            d,
            values: RSlice::from_slice(&values_unit),
            degrees: RSlice::from_slice(ds.angles()),
            objects: RSlice::from_slice(&objects),
            grasp_types: RSlice::from_slice(&grasps),
            object_names: RSlice::from_slice(&object_names),
            joint_names: RSlice::from_slice(&joint_names),
        };
        let params: Vec<ParamValue> = values
            .iter()
            .map(|(name, value)| ParamValue {
                name: RString::from(name.as_str()),
                value: *value,
            })
            .collect();
        let at = self.path.display();
        match (self.module.metric_tensor())(&view, dz, RSlice::from_slice(&params)) {
            RResult::ROk(g) if g.len() == dz * dz => Ok(DMatrix::from_row_slice(dz, dz, &g)),
            RResult::ROk(g) => Err(format!(
                "{at}: returned {} numbers for G, expected {} ({dz}×{dz})",
                g.len(),
                dz * dz
            )),
            RResult::RErr(e) => Err(format!("{at}: {e}")),
        }
    }
}

impl Metric for PluginMetric {
    fn name(&self) -> String {
        self.plugin.name.clone()
    }
    fn version(&self) -> String {
        self.plugin.version.clone()
    }
    fn params(&self) -> BTreeMap<String, f64> {
        self.values.iter().cloned().collect()
    }
    fn tensor(&self, input: &MetricInput<'_>, dz: usize) -> Result<DMatrix<f64>, String> {
        self.plugin.metric_tensor(input, dz, &self.values)
    }
    fn source(&self) -> Option<String> {
        Some(self.plugin.path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_checked_and_defaulted() {
        let specs = vec![
            ParamSpec::float("alpha", 1.0, 0.0, 10.0, "a"),
            ParamSpec::integer("k", 3, 1, 9, "k"),
        ];
        assert_eq!(
            resolve_params(&specs, &["k=5".into()]),
            Ok(vec![("alpha".into(), 1.0), ("k".into(), 5.0)])
        );
        let err = |args: &[&str]| {
            resolve_params(
                &specs,
                &args.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            )
            .unwrap_err()
        };
        assert!(err(&["beta=1"]).contains("unknown parameter 'beta': this metric takes alpha, k"));
        assert!(err(&["alpha=11"]).contains("'alpha' = 11 is outside 0..=10"));
        assert!(err(&["k=2.5"]).contains("expected a whole number"));
        assert!(err(&["alpha"]).contains("expected NAME=VALUE"));
        assert!(err(&["alpha=x"]).contains("expected a number, found 'x'"));
    }
}
