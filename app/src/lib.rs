//! Synergy Workbench: learn and use hand synergy spaces.
//!
//! The library behind the `synergy` binary. Modules are UI-free and shared by the CLI and the
//! TUI, which only call into them:
//!
//! - [`dataset`]: grasp datasets (CSV and the NumPy pair), validation, preparation;
//! - [`model`]: synergy models (CVAE on dfdx, PCA), the loss and its metric, training,
//!   checkpoints;
//! - [`eval`]: regrasp paths (naive neighbours, A*, interpolation), smoothness, evaluation;
//! - [`training`]: train → save → evaluate, the one pipeline of `train`, the TUI and sweeps;
//! - [`sweep`]: grids of models × latent sizes × KL weights, resumable and parallel;
//! - [`study`]: the thesis' chapter 5 as two sweeps and a table of findings;
//! - [`codes`]: latent codes as CSV;
//! - [`plugins`]: the metric-plugin host (discovery, loading through the stable ABI);
//! - [`log`]: the log file behind one-line messages;
//! - [`regrasp`]: regrasps replayed in MuJoCo and rendered to PNG;
//! - [`runs`]: the model and sweep folders under some roots, and exports beside them;
//! - [`cli`]: the command line, a thin layer that parses arguments and prints results;
//! - [`tui`]: the terminal workbench, screens over the same library calls.
//!
//! Joint angles are in degrees at every public boundary; models see the [0, 1] training scale
//! of [`dataset::prepare::Scaler`].

/// `eprintln!` that never panics: a line for a closed or full stderr is dropped (the exit
/// code still tells what happened), where `eprintln!` would end the program with exit 101.
#[macro_export]
macro_rules! stderr_line {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// `eprint!` that never panics (see [`stderr_line!`]).
#[macro_export]
macro_rules! stderr_text {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stderr(), $($arg)*);
    }};
}

pub mod cli;
pub mod codes;
pub mod dataset;
pub mod eval;
pub mod folder;
pub mod log;
pub mod model;
pub mod plot;
pub mod plugins;
pub mod regrasp;
pub mod runs;
pub mod sequence;
pub mod study;
pub mod sweep;
pub mod training;
pub mod tui;
