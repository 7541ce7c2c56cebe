//! A metric by name: the built-in `euclidean` or a discovered plugin, with the `NAME=VALUE`
//! parameters it takes. What is worth saying on the way (a plugin shadowed by another of the
//! same name, libraries that failed to load) comes back as notes for the caller to show.

use std::path::PathBuf;

use super::discovery::{discover, Discovery};
use super::metric::PluginMetric;
use crate::model::{Euclidean, Metric};

/// A metric found by name.
pub struct Resolved {
    /// The metric.
    pub metric: Box<dyn Metric>,
    /// The parameters it took of those given.
    pub taken: Vec<String>,
    /// Notes for the user (one line each).
    pub notes: Vec<String>,
}

/// Why no metric of that name could be had: the message, and the warnings that explain it
/// (libraries that failed to load), one line each.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ResolveError {
    /// What went wrong.
    pub message: String,
    /// Lines to show before it.
    pub warnings: Vec<String>,
}

impl From<String> for ResolveError {
    fn from(message: String) -> Self {
        Self {
            message,
            warnings: Vec::new(),
        }
    }
}

/// The built-in metric or a plugin by name, given `params` (all of them must be its own).
pub fn metric_by_name(
    name: &str,
    params: &[String],
    dirs: &[PathBuf],
) -> Result<Resolved, ResolveError> {
    if name == "euclidean" {
        if let Some(p) = params.first() {
            return Err(
                format!("metric 'euclidean' takes no parameters, got --metric-param {p}").into(),
            );
        }
        return Ok(Resolved {
            metric: Box::new(Euclidean),
            taken: Vec::new(),
            notes: Vec::new(),
        });
    }
    metric_from(&discover(dirs), name, params)
}

/// A plugin metric by name from a discovery already made. When it is not found, the notes of
/// the error name every library that failed to load.
pub fn metric_from(
    found: &Discovery,
    name: &str,
    params: &[String],
) -> Result<Resolved, ResolveError> {
    match found.find(name) {
        Some(plugin) => {
            let notes = found
                .shadowed
                .iter()
                .filter(|(_, n)| n == name)
                .map(|(file, _)| {
                    format!(
                        "note: {} also provides '{name}'; the one in {} is used (it comes first in the plugin search path)",
                        file.display(),
                        plugin.path.display()
                    )
                })
                .collect();
            let metric =
                PluginMetric::new(plugin, params).map_err(|e| format!("metric '{name}': {e}"))?;
            Ok(Resolved {
                metric: Box::new(metric),
                taken: params.to_vec(),
                notes,
            })
        }
        None => {
            let names: Vec<&str> = found.plugins.iter().map(|p| p.name.as_str()).collect();
            Err(ResolveError {
                message: format!(
                    "unknown metric '{name}': the built-in metric is 'euclidean'; plugins found: {}",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ),
                warnings: found.failures.iter().map(|f| format!("warning: {f}")).collect(),
            })
        }
    }
}

/// A metric by name, given only the `NAME=VALUE` parameters it declares (a sweep applies one
/// list to every metric column); `taken` says which of `given` it took.
pub fn metric_taking_declared(
    found: &Discovery,
    name: &str,
    given: &[String],
) -> Result<Resolved, ResolveError> {
    let param_name = |arg: &String| arg.split_once('=').map(|(n, _)| n.trim().to_string());
    if name == "euclidean" {
        return Ok(Resolved {
            metric: Box::new(Euclidean),
            taken: Vec::new(),
            notes: Vec::new(),
        });
    }
    let declared: Vec<String> = found
        .find(name)
        .map(|p| p.params.iter().map(|s| s.name.to_string()).collect())
        .unwrap_or_default();
    let taken: Vec<String> = given
        .iter()
        .filter(|a| param_name(a).is_some_and(|n| declared.contains(&n)))
        .cloned()
        .collect();
    metric_from(found, name, &taken)
}
