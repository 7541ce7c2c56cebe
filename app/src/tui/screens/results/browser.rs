//! The run browser's entries: the folders found, each with a summary line.

use std::path::PathBuf;

use crate::tui::widgets::short_model;

/// A folder the run browser found.
pub(super) struct Found {
    pub(super) dir: PathBuf,
    /// A model folder (`manifest.json`), else a sweep (`results.json`).
    pub(super) run: bool,
    /// One line from its manifest or results.
    pub(super) summary: String,
}

/// The folders [`crate::runs::find`] found under `roots`, each with its summary line.
pub(super) fn browse(roots: &[PathBuf]) -> Vec<Found> {
    crate::runs::find(roots)
        .into_iter()
        .map(|f| {
            let (run, summary) = match f.holds {
                crate::runs::Holds::Model(m) => (
                    true,
                    m.map_or_else(
                        |e| format!("unreadable: {e}"),
                        |m| {
                            let metric = m.metric.as_ref().map_or("", |r| r.name.as_str());
                            format!(
                                "{} {} d_z {} {} · MSE {:.2}°² · N {}",
                                m.kind,
                                m.hand,
                                m.sizes.dz,
                                short_model(metric),
                                m.reconstruction_mse_deg2,
                                m.dataset.n
                            )
                        },
                    ),
                ),
                crate::runs::Holds::Sweep(r) => (
                    false,
                    r.map_or_else(
                        |e| format!("unreadable: {e}"),
                        |r| format!("sweep of {} cells", r.len()),
                    ),
                ),
            };
            Found {
                dir: f.dir,
                run,
                summary,
            }
        })
        .collect()
}
