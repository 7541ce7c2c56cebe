//! A loaded plugin with parameter values, as a [`Metric`] for training.

use std::collections::BTreeMap;
use std::sync::Arc;

use std::sync::atomic::AtomicBool;

use nalgebra::DMatrix;
use synergy_hands::OBJECTS;
use synergy_plugin_api::{ParamKind, ParamSpec};

use super::worker::{self, DatasetMessage, Request, Response};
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

/// The dataset as a worker receives it.
pub fn dataset_message(input: &MetricInput<'_>) -> DatasetMessage {
    let ds = input.dataset;
    let (n, d) = (ds.len(), ds.dof());
    let scaled = &input.prepared.scaled;
    DatasetMessage {
        n,
        d,
        values: (0..n)
            .flat_map(|i| (0..d).map(move |j| scaled[(i, j)]))
            .collect(),
        degrees: ds.angles().to_vec(),
        objects: ds.labels().iter().map(|l| l.object).collect(),
        grasp_types: ds.labels().iter().map(|l| l.grasp).collect(),
        object_names: OBJECTS.iter().map(|o| o.name.to_string()).collect(),
        joint_names: ds.spec().joint_names().map(String::from).collect(),
    }
}

impl Plugin {
    /// Ask the plugin for G, in a worker process: d_z × d_z, as returned (not yet checked for
    /// symmetry or definiteness); errors name the plugin file and the cause. `cancel` stops
    /// the request (the worker is killed).
    pub fn metric_tensor_cancellable(
        &self,
        input: &MetricInput<'_>,
        dz: usize,
        values: &[(String, f64)],
        cancel: Option<&AtomicBool>,
    ) -> Result<DMatrix<f64>, String> {
        let request = Request::Compute {
            dz,
            params: values.to_vec(),
            data: dataset_message(input),
        };
        let at = self.path.display();
        match worker::call(&self.path, &request, cancel) {
            Ok(Response::Computed(bits)) if bits.len() == dz * dz => {
                let g: Vec<f64> = bits.into_iter().map(f64::from_bits).collect();
                Ok(DMatrix::from_row_slice(dz, dz, &g))
            }
            Ok(Response::Computed(bits)) => Err(format!(
                "{at}: returned {} numbers for G, expected {} ({dz}×{dz})",
                bits.len(),
                dz * dz
            )),
            Ok(Response::Failed(e)) => Err(format!("{at}: {e}")),
            Ok(Response::LoadFailed { summary, .. }) => Err(format!("{at}: {summary}")),
            Ok(Response::Described(_)) => Err(format!("{at}: the worker answered out of turn")),
            Err(f) => {
                crate::log::write(&format!("plugin {at}: {}\n{}", f.summary, f.details));
                Err(format!("{at}: {}", f.summary))
            }
        }
    }

    /// [`Self::metric_tensor_cancellable`] without a way to stop it but the time limit.
    pub fn metric_tensor(
        &self,
        input: &MetricInput<'_>,
        dz: usize,
        values: &[(String, f64)],
    ) -> Result<DMatrix<f64>, String> {
        self.metric_tensor_cancellable(input, dz, values, None)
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
    fn tensor_cancellable(
        &self,
        input: &MetricInput<'_>,
        dz: usize,
        cancel: &AtomicBool,
    ) -> Result<DMatrix<f64>, String> {
        self.plugin
            .metric_tensor_cancellable(input, dz, &self.values, Some(cancel))
    }
    fn source(&self) -> Option<String> {
        Some(self.plugin.path.display().to_string())
    }
    fn source_sha256(&self) -> Option<String> {
        Some(self.plugin.sha256.clone())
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
