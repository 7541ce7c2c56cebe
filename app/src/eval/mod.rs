//! Evaluation of a synergy model: reconstruction error and the accumulated smoothness of
//! regrasp paths between same-object grasp pairs (thesis chapter 5).
//!
//! Charter: models and datasets in, numbers out. It may use `model`, `dataset` and `regrasp`
//! (replays of the paths it finds); nothing here depends on sweeps, the CLI or the TUI. The
//! files stand in dependency order: `decoder` (the shared vocabulary) below `geodesic` below
//! `paths` below `evaluate`, `report` and `simulate`.

pub mod decoder;
pub mod evaluate;
pub mod geodesic;
/// Paired statistics (its own crate, built optimised in debug builds: every report draws
/// bootstrap resamples).
pub use synergy_stats as paired;
pub mod paths;
pub mod report;
pub mod sample;
pub mod simulate;
pub mod stats;

pub use decoder::ModelDecoder;
pub use evaluate::{
    evaluate, model_path, pair_paths, AlgorithmSummary, EvalSettings, Evaluation, GeodesicSummary,
    HeldOut, PairResult, PathEnds,
};
pub use report::write_files;
pub use simulate::path_tasks;
pub use stats::Stats;
// Replays live in `regrasp`; these names stay reachable where callers found them.
pub use crate::regrasp::{simulate_all, simulate_targets, SimulatedPair, SimulationTask};
