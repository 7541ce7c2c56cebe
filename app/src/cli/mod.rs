//! The `synergy` command line: argument definitions and dispatch to the library.
//!
//! Every subcommand prints a human-readable result on stdout (or JSON with `--json`) and
//! diagnostics on stderr. Exit codes: 0 success, 1 the job failed or the input was invalid
//! (every problem is printed), 2 bad command-line usage.
//!
//! Charter: parse, call the library, print. No job is done here that the library cannot do
//! for the TUI too; errors become text only at this edge.
//!
//! - `args`: the clap definitions and value parsers; `inputs`: shared input checks;
//! - `dispatch`: a command's run and the exit code;
//! - one module per command family (`data`, `model`, `sweep`, …); `shell`: completions and
//!   the manual page, generated from the clap definitions.

mod args;
mod data;
mod dispatch;
mod eval;
mod hands;
mod inputs;
mod model;
mod plugins;
mod render;
mod sample;
mod sensitivity;
mod shell;
mod simulate;
mod study;
mod sweep;
pub mod table;
mod train;
mod tui;

use args::*;
use inputs::*;

pub use args::Cli;
pub(crate) use dispatch::Status;
pub use dispatch::{command, main};
