//! The metric-plugin host: find plugin libraries, describe each, and turn the one the user
//! picks into a [`crate::model::Metric`].
//!
//! The workbench never loads a plugin into its own process: every description and every G is
//! asked of a short-lived worker process ([`worker`]) that loads the library through the stable
//! ABI ([`library`]). A library that fails to load, crashes, hangs or misbehaves is reported
//! with its file and a one-line cause ([`LoadError`]), the full text goes to the log, and the
//! others work as usual.
//!
//! Charter: files in, [`crate::model::Metric`]s out. It uses `model`'s metric trait and the
//! plugin ABI; nothing here knows of training, evaluation or any interface.
//!
//! - [`plugin`]: a described plugin ([`Plugin`]) and why a library is not one ([`LoadError`]);
//! - [`describe`]: one library described in a worker ([`load`]), [`cache`]: descriptions
//!   kept on disk, so an unchanged library needs no worker at start-up;
//! - [`discovery`]: the search path and every candidate on it ([`discover`]);
//! - [`resolve`]: a metric by name with the parameters it declares;
//! - `metric`: a plugin as a [`crate::model::Metric`] ([`PluginMetric`]).

pub mod cache;
pub mod describe;
pub mod discovery;
mod library;
mod metric;
pub mod plugin;
pub mod resolve;
pub mod worker;

pub use describe::load;
pub use discovery::{candidates, discover, search_path, user_folder, Discovery};
pub use metric::{dataset_message, resolve_params, PluginMetric};
pub use plugin::{interface_version, LoadError, Plugin, PATH_VAR};
pub use resolve::{metric_by_name, metric_from, metric_taking_declared, ResolveError, Resolved};
