//! The Results screen: reconstruction and smoothness of every run of the session and of an
//! opened sweep, sortable by any column, with a chart of one column against d_z (a line per
//! model and hand), and export to CSV.
//!
//! Charter: view state and drawing only; folders are found and files written by
//! [`crate::runs`].

mod browser;
mod columns;
mod draw;
mod screen;

pub use screen::ResultsScreen;
