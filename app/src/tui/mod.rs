//! The terminal workbench (ratatui on crossterm): screens for the dataset, metric plugins,
//! training, results, the latent space and regrasps, all calling the same library functions as
//! the CLI. Long work runs on a job thread ([`jobs`]); the draw loop only polls it.
//!
//! - [`workbench`]: the state the screens share and the operations on it;
//! - [`action`]: what a screen asks of the app, and its key help;
//! - [`app`]: tabs, status line, popups, global keys, the job;
//! - [`screens`]: one module per screen;
//! - [`replay`]: scripted keys on a headless terminal;
//! - [`keys`], [`widgets`]: key names and small drawing pieces.

pub mod action;
pub mod app;
pub mod jobs;
pub mod keys;
pub mod replay;
pub mod screen;
pub mod screens;
pub mod terminal;
pub mod widgets;
pub mod workbench;

pub use app::App;
pub use terminal::run;
pub use workbench::Workbench;
