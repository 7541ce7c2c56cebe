//! The stable ABI between Synergy Workbench and its metric plugins.
//!
//! A metric plugin is a dynamic library (`cdylib`) that computes the metric tensor G
//! (d_z × d_z, symmetric positive definite) of the latent space from a dataset. The workbench
//! loads it at run time through [abi_stable], which checks at load time that the plugin was
//! built against a compatible version of this crate (the version in [`MetricMod_Ref::VERSION_STRINGS`])
//! and with identical type layouts.
//!
//! Plugin authors implement [`MetricPlugin`] and call [`export_metric!`]; the macro writes the
//! `extern "C"` entry points and runs the author's code inside `catch_unwind`, so a panic
//! becomes an error value instead of ending the host.
//!
//! ```
//! use synergy_plugin_api::{export_metric, DatasetView, MetricPlugin, ParamSpec, Params};
//!
//! struct Scaled;
//! impl MetricPlugin for Scaled {
//!     const NAME: &'static str = "scaled-identity";
//!     const VERSION: &'static str = env!("CARGO_PKG_VERSION");
//!     const DESCRIPTION: &'static str = "G = s·I";
//!     fn params() -> Vec<ParamSpec> {
//!         vec![ParamSpec::float("s", 1.0, 1e-6, 1e6, "scale of the identity")]
//!     }
//!     fn metric_tensor(_: &DatasetView<'_>, dz: usize, p: &Params) -> Result<Vec<f64>, String> {
//!         let s = p.get("s")?;
//!         Ok((0..dz * dz).map(|k| if k % (dz + 1) == 0 { s } else { 0.0 }).collect())
//!     }
//! }
//! export_metric!(Scaled);
//! ```
//!
//! # What may change between versions
//!
//! - This crate's version is the ABI version. A plugin loads only into a host whose
//!   `synergy-plugin-api` is semver-compatible with the one it was built against (for 0.x,
//!   the same minor version); otherwise loading fails with both versions named.
//! - New entry points may be appended to [`MetricMod`] after the last field (a minor-version
//!   change in 1.x); existing fields, their order and the types they use never change
//!   within a compatible range. Any such change is a new incompatible version.

// abi_stable names the root-module reference `MetricMod_Ref`; keep its convention.
#![allow(non_camel_case_types)]

pub use abi_stable;

pub mod geometry;
pub mod testing;

use abi_stable::library::RootModule;
use abi_stable::sabi_types::VersionStrings;
use abi_stable::std_types::{RResult, RSlice, RStr, RString, RVec};
use abi_stable::{declare_root_module_statics, package_version_strings, StableAbi};

/// This interface's version: the one abi_stable checks at load time.
pub const INTERFACE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The kind of a parameter's value.
#[repr(u8)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A real number.
    Float,
    /// A whole number (passed as an `f64` with no fractional part).
    Integer,
}

/// A parameter a metric takes.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Name used in `--metric-param NAME=VALUE`.
    pub name: RString,
    /// Value kind.
    pub kind: ParamKind,
    /// Value when none is given.
    pub default: f64,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// One line of help.
    pub help: RString,
}

impl ParamSpec {
    /// A real-valued parameter.
    pub fn float(name: &str, default: f64, min: f64, max: f64, help: &str) -> Self {
        Self {
            name: name.into(),
            kind: ParamKind::Float,
            default,
            min,
            max,
            help: help.into(),
        }
    }

    /// A whole-number parameter.
    pub fn integer(name: &str, default: i64, min: i64, max: i64, help: &str) -> Self {
        Self {
            name: name.into(),
            kind: ParamKind::Integer,
            default: default as f64,
            min: min as f64,
            max: max as f64,
            help: help.into(),
        }
    }
}

/// A parameter value passed to the plugin.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, PartialEq)]
pub struct ParamValue {
    /// Parameter name.
    pub name: RString,
    /// Its value.
    pub value: f64,
}

/// The dataset as a plugin sees it. Matrices are row-major, one grasp per row.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct DatasetView<'a> {
    /// Number of grasps, N.
    pub n: usize,
    /// Joints per grasp, D.
    pub d: usize,
    /// N × D joint values in the training scale (each joint's range mapped onto [0, 1]).
    pub values: RSlice<'a, f64>,
    /// N × D joint angles in degrees.
    pub degrees: RSlice<'a, f64>,
    /// Object id (1-based) of each grasp.
    pub objects: RSlice<'a, u8>,
    /// Grasp-type id (1-based) of each grasp.
    pub grasp_types: RSlice<'a, u8>,
    /// Name of object id `k` at index `k − 1`.
    pub object_names: RSlice<'a, RStr<'a>>,
    /// Joint names in column order.
    pub joint_names: RSlice<'a, RStr<'a>>,
}

impl<'a> DatasetView<'a> {
    /// Training-scale values of grasp `i`.
    pub fn row(&self, i: usize) -> &'a [f64] {
        &self.values.as_slice()[i * self.d..(i + 1) * self.d]
    }
}

/// The root module every metric plugin exports.
///
/// Fields after `metric_tensor` may be added in later compatible versions; nothing before it
/// ever changes.
#[repr(C)]
#[derive(StableAbi)]
#[sabi(kind(Prefix(prefix_ref = MetricMod_Ref)))]
#[sabi(missing_field(panic))]
pub struct MetricMod {
    /// The plugin's name (`--metric NAME`).
    pub name: extern "C" fn() -> RString,
    /// The plugin's own version.
    pub version: extern "C" fn() -> RString,
    /// One line saying what the metric does.
    pub description: extern "C" fn() -> RString,
    /// The parameters it takes.
    pub params: extern "C" fn() -> RResult<RVec<ParamSpec>, RString>,
    /// G for the dataset, latent size and parameter values: d_z × d_z numbers, row-major.
    #[sabi(last_prefix_field)]
    pub metric_tensor: extern "C" fn(
        data: &DatasetView<'_>,
        dz: usize,
        params: RSlice<'_, ParamValue>,
    ) -> RResult<RVec<f64>, RString>,
}

impl RootModule for MetricMod_Ref {
    declare_root_module_statics! {MetricMod_Ref}
    const BASE_NAME: &'static str = "synergy_metric";
    const NAME: &'static str = "synergy metric plugin";
    const VERSION_STRINGS: VersionStrings = package_version_strings!();
}

/// Parameter values by name, as a plugin receives them (every declared parameter is present:
/// the host fills in defaults).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params(pub Vec<(String, f64)>);

impl Params {
    /// The value of a parameter, or an error naming it.
    pub fn get(&self, name: &str) -> Result<f64, String> {
        self.0
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
            .ok_or_else(|| format!("parameter '{name}' was not passed"))
    }
}

/// What a metric plugin author implements.
pub trait MetricPlugin {
    /// Name used with `--metric`.
    const NAME: &'static str;
    /// The plugin's version (usually `env!("CARGO_PKG_VERSION")`).
    const VERSION: &'static str;
    /// One line saying what it computes.
    const DESCRIPTION: &'static str;
    /// The parameters it takes, with defaults and ranges.
    fn params() -> Vec<ParamSpec>;
    /// G, d_z × d_z row-major. The host checks size, finiteness, symmetry and positive
    /// definiteness, so a plugin need not.
    fn metric_tensor(
        data: &DatasetView<'_>,
        dz: usize,
        params: &Params,
    ) -> Result<Vec<f64>, String>;
}

/// Run `f`, turning a panic into an error value (used by [`export_metric!`]). While `f` runs,
/// the plugin's panic hook is replaced by one that records where the panic happened instead of
/// printing it, so the host shows one clear message.
pub fn guarded<T>(what: &str, f: impl FnOnce() -> Result<T, String>) -> RResult<T, RString> {
    use std::sync::{Arc, Mutex};
    let location: Arc<Mutex<Option<String>>> = Arc::default();
    let seen = Arc::clone(&location);
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if let (Ok(mut slot), Some(l)) = (seen.lock(), info.location()) {
            *slot = Some(format!("{}:{}:{}", l.file(), l.line(), l.column()));
        }
    }));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(previous);
    match result {
        Ok(Ok(v)) => RResult::ROk(v),
        Ok(Err(e)) => RResult::RErr(e.into()),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic payload".into());
            let at = location
                .lock()
                .ok()
                .and_then(|l| l.clone())
                .map(|l| format!(" at {l}"))
                .unwrap_or_default();
            RResult::RErr(format!("the plugin panicked in {what}{at}: {msg}").into())
        }
    }
}

/// Run `f` for a text answer; a panic gives the placeholder `fallback` (used for names).
pub fn guarded_text(f: impl FnOnce() -> String, fallback: &str) -> RString {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .map(RString::from)
        .unwrap_or_else(|_| RString::from(fallback))
}

/// Export a [`MetricPlugin`] implementation as this library's root module.
#[macro_export]
macro_rules! export_metric {
    ($plugin:ty) => {
        #[$crate::abi_stable::export_root_module]
        fn synergy_metric_root_module() -> $crate::MetricMod_Ref {
            use $crate::abi_stable::prefix_type::PrefixTypeTrait as _;
            use $crate::abi_stable::std_types::{RResult, RSlice, RString, RVec};

            extern "C" fn name() -> RString {
                $crate::guarded_text(|| <$plugin as $crate::MetricPlugin>::NAME.to_string(), "?")
            }
            extern "C" fn version() -> RString {
                $crate::guarded_text(
                    || <$plugin as $crate::MetricPlugin>::VERSION.to_string(),
                    "?",
                )
            }
            extern "C" fn description() -> RString {
                $crate::guarded_text(
                    || <$plugin as $crate::MetricPlugin>::DESCRIPTION.to_string(),
                    "?",
                )
            }
            extern "C" fn params() -> RResult<RVec<$crate::ParamSpec>, RString> {
                $crate::guarded("params", || {
                    Ok(<$plugin as $crate::MetricPlugin>::params().into())
                })
            }
            extern "C" fn metric_tensor(
                data: &$crate::DatasetView<'_>,
                dz: usize,
                params: RSlice<'_, $crate::ParamValue>,
            ) -> RResult<RVec<f64>, RString> {
                $crate::guarded("metric_tensor", || {
                    let params = $crate::Params(
                        params
                            .iter()
                            .map(|p| (p.name.to_string(), p.value))
                            .collect(),
                    );
                    <$plugin as $crate::MetricPlugin>::metric_tensor(data, dz, &params)
                        .map(RVec::from)
                })
            }
            $crate::MetricMod {
                name,
                version,
                description,
                params,
                metric_tensor,
            }
            .leak_into_prefix()
        }
    };
}
