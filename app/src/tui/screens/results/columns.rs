//! The Results table's columns: headers, widths, and each row's values and text.

use crate::eval::paths::Algorithm;
use crate::sweep::CellResult;
use crate::tui::widgets::short_model;

/// Column headers; from index 3 on, the columns are numbers that can be charted.
pub(super) const COLUMNS: [&str; 14] = [
    "source",
    "hand",
    "model",
    "d_z",
    "w_KL",
    "MSE°²",
    "real-nb",
    "latent-nb",
    "A*",
    "interp",
    "geodesic",
    "sim %",
    "geo sim %",
    "kept %",
];
pub(super) const FIRST_VALUE: usize = 5;
/// Each column's width: its longest header or value (`m3-nearest-neighbour`, `99.9 collapsed`).
pub(super) const WIDTHS: [usize; 14] = [6, 6, 20, 4, 6, 7, 8, 9, 7, 7, 8, 6, 9, 14];

/// One table row: where it came from and its numbers.
pub(super) struct ResultRow<'a> {
    pub(super) source: String,
    /// The session run it shows (index into `Workbench::runs`), for sweep cells `None`.
    pub(super) run: Option<usize>,
    pub(super) cell: &'a CellResult,
}

/// The model id a reference row is shown under.
const REFERENCE_PREFIX: &str = "ref:";

/// A sweep's reference row as a table row: its hand, its path as the model, its simulated
/// success; no latent size, KL weight or reconstruction (it has none).
pub(super) fn reference_cell(r: &crate::sweep::ReferenceRow) -> CellResult {
    let mut c = CellResult::empty(crate::sweep::Cell {
        hand: r.hand.clone(),
        model: crate::sweep::ModelSpec::Metric(format!("{REFERENCE_PREFIX}{}", r.path)),
        dz: 0,
        kl: 0.0,
        seed: 0,
    });
    c.simulation_success_pct = Some(r.tally.percent());
    c.simulation = Some(r.tally.clone());
    c
}

/// A reference row's path (`interpolation` is the joint-space line).
pub(super) fn reference_path(r: &CellResult) -> &str {
    r.cell
        .model
        .id()
        .strip_prefix(REFERENCE_PREFIX)
        .unwrap_or("")
}

/// Whether a row is a reference row ([`reference_cell`]).
pub(super) fn is_reference(r: &CellResult) -> bool {
    r.cell.model.id().starts_with(REFERENCE_PREFIX)
}

pub(super) fn value(r: &CellResult, column: usize) -> Option<f64> {
    if is_reference(r) && column != 11 {
        return None;
    }
    match column {
        3 => Some(r.cell.dz as f64),
        4 => Some(r.cell.kl),
        5 => r.reconstruction_mse_deg2,
        6..=10 => r
            .smoothness_mean
            .get(Algorithm::ALL[column - 6].id())
            .copied(),
        11 => r.simulation_success_pct,
        12 => r
            .geodesic_simulation
            .as_ref()
            .map(crate::sweep::SimulationTally::percent),
        13 => r.variance_kept.map(|v| 100.0 * v),
        _ => None,
    }
}

pub(super) fn text(r: &ResultRow<'_>, column: usize) -> String {
    match column {
        0 => r.source.clone(),
        1 => r.cell.cell.hand.clone(),
        // A reference row's path (`interpolation` is the joint-space line), source `ref`.
        2 if is_reference(r.cell) => reference_path(r.cell).to_string(),
        2 => short_model(r.cell.cell.model.id()),
        3 | 4 if is_reference(r.cell) => "—".into(),
        3 => r.cell.cell.dz.to_string(),
        4 => r.cell.cell.kl.to_string(),
        // The within-object variance decode(μ) keeps, and the collapse flag in words.
        13 => match (value(r.cell, column), r.cell.collapsed) {
            (Some(v), Some(true)) => format!("{v:.1} collapsed"),
            (Some(v), _) => format!("{v:.1}"),
            (None, _) => "—".into(),
        },
        _ => value(r.cell, column).map_or("—".into(), |v| format!("{v:.2}")),
    }
}
