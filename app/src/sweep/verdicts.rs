//! The report sections that rank a sweep's model columns: each column pooled over its latent
//! sizes and seeds and compared pair by pair ([`super::compare`]) with the joint-space line,
//! with Original and with the reference rows beside it, and success at every goal tolerance
//! ([`crate::regrasp::TOLERANCE_CURVE_DEG`]) so the choice of tolerance can be seen.

use std::path::Path;

use super::compare::{
    smoothness_between, success_against_reference, success_between, Column, Replayed, Smoothness,
    SMOOTHNESS_MARGIN, SUCCESS_MARGIN,
};
use super::plan::ModelSpec;
use super::references::{calibrated_tolerance, read_references, ReferenceRow};
use super::results::{CellResult, SimulationTally};
use super::tables::grid_of;
use crate::regrasp::TOLERANCE_CURVE_DEG;

/// The KL weight of a hand's CVAE cells (the first seen; a sweep over several KL weights is
/// ranked at its first).
fn first_kl(results: &[CellResult], hand: &str) -> f64 {
    results
        .iter()
        .find(|r| r.cell.hand == hand && r.cell.model != ModelSpec::Pca)
        .map_or(0.0, |r| r.cell.kl)
}

/// Success (%) at each curve tolerance: of one tally, or the mean over several.
fn curve(tallies: &[&SimulationTally]) -> String {
    TOLERANCE_CURVE_DEG
        .iter()
        .map(|&t| {
            let pct: Vec<f64> = tallies
                .iter()
                .filter(|x| !x.passing_deg.is_empty())
                .map(|x| 100.0 * x.successes_at(t) as f64 / x.pairs.max(1) as f64)
                .collect();
            if pct.is_empty() {
                "—".to_string()
            } else {
                format!("{:.0}", pct.iter().sum::<f64>() / pct.len() as f64)
            }
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

/// The header cells of a success-by-tolerance table.
fn curve_header() -> (String, String) {
    (
        TOLERANCE_CURVE_DEG
            .iter()
            .map(|t| format!("{t}°"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(TOLERANCE_CURVE_DEG.len()),
    )
}

/// A reference row's table line: its label, `before` (empty cells), its successes, `after`
/// (empty cells), its success by tolerance.
fn reference_line(r: &ReferenceRow, before: &str, after: &str) -> String {
    format!(
        "| {} {before}| {}/{} {after}| {} |\n",
        r.label(),
        r.tally.successes,
        r.tally.pairs,
        curve(&[&r.tally])
    )
}

/// Regrasp success, ranked: per hand, the reference rows (test pairs), then each model column
/// pooled over its cells against the line and against Original, with success by tolerance;
/// then the calibration rows and the tolerance they pick.
pub fn success_section(out: &Path, results: &[CellResult]) -> String {
    let refs = read_references(out);
    if !results.iter().any(|r| r.simulation.is_some()) || refs.is_empty() {
        return String::new();
    }
    let (curve_cols, curve_rule) = curve_header();
    let mut md = format!(
        "## Regrasp success, ranked (paired over the test pairs)\n\nEach model column is pooled over its latent sizes and seeds: per test pair, the share of its cells whose decoded interpolation path succeeded. Δ is the mean paired difference in success rate (percentage points) with a bootstrap 95 % interval over pairs and over the column's cells; the verdict reads it against a margin of {:.0} points (no detectable difference: the whole interval lies within the margin; better / worse: otherwise, when it excludes 0; inconclusive: neither). The columns on the right give success (%) at each goal tolerance, from each replay's passing tolerance, without replaying.\n\n",
        100.0 * SUCCESS_MARGIN
    );
    let (hands, _) = super::tables::hands_and_kls(results);
    for hand in hands.iter().map(String::as_str) {
        let test: Vec<&ReferenceRow> = refs
            .iter()
            .filter(|r| r.hand == hand && !r.calibration)
            .collect();
        let Some(line) = test.iter().find(|r| r.path == "interpolation") else {
            continue;
        };
        md.push_str(&format!(
            "### {hand}\n\n| row | cells | success | Δ vs line (95 % CI), verdict | Δ vs original (95 % CI), verdict | {curve_cols} |\n|---|---|---|---|---|{curve_rule}\n"
        ));
        for r in &test {
            md.push_str(&reference_line(r, "| — ", "| — | — "));
        }
        let kl = first_kl(results, hand);
        let (models, _) = grid_of(results, hand);
        for m in models {
            let col = Column { hand, model: m, kl };
            let cells: Vec<&SimulationTally> = results
                .iter()
                .filter(|r| r.cell.hand == hand && &r.cell.model == m)
                .filter(|r| *m == ModelSpec::Pca || r.cell.kl == kl)
                .filter_map(|r| r.simulation.as_ref())
                .collect();
            if cells.is_empty() {
                continue;
            }
            let (k, n) = cells
                .iter()
                .fold((0, 0), |(k, n), t| (k + t.successes, n + t.pairs));
            let vs_line = success_against_reference(results, col, line, Replayed::Interpolation)
                .map_or("—".into(), |c| c.text(100.0, " pp"));
            let original = ModelSpec::Original;
            let vs_original = if *m == original {
                "—".to_string()
            } else {
                success_between(
                    results,
                    col,
                    Column {
                        hand,
                        model: &original,
                        kl,
                    },
                    Replayed::Interpolation,
                )
                .map_or("—".into(), |c| c.text(100.0, " pp"))
            };
            md.push_str(&format!(
                "| {} | {} | {:.1} % | {vs_line} | {vs_original} | {} |\n",
                m.id(),
                cells.len(),
                100.0 * k as f64 / n.max(1) as f64,
                curve(&cells)
            ));
        }
        md.push('\n');
        let calibration: Vec<&ReferenceRow> = refs
            .iter()
            .filter(|r| r.hand == hand && r.calibration)
            .collect();
        if !calibration.is_empty() {
            md.push_str(&format!(
                "Calibration pairs of {hand} (drawn among the grasps the models train on, disjoint from the test pairs):\n\n| row | success | {curve_cols} |\n|---|---|{curve_rule}\n"
            ));
            for r in &calibration {
                md.push_str(&reference_line(r, "", ""));
            }
            if let Some((t, l, c)) = calibrated_tolerance(&refs, hand) {
                md.push_str(&format!(
                    "\nOn these pairs the line passes most often beyond the better control at {t}° ({l} against {c}): the tolerance calibration picks.\n"
                ));
            }
            md.push('\n');
        }
    }
    md
}

/// Smoothness, ranked: per hand and path algorithm, each model column against Original on
/// the pairs both reach, under the three smoothness figures.
pub fn smoothness_section(results: &[CellResult]) -> String {
    if !results.iter().any(|r| !r.per_pair.is_empty()) {
        return String::new();
    }
    let mut md = format!(
        "## Smoothness, ranked (paired over the test pairs)\n\nEach model column against Original (the same latent sizes; seeds pooled per pair), on the pairs both reach: Δ is the mean paired difference in degrees (lower is smoother) with a bootstrap 95 % interval over pairs and over the column's cells, read against a margin of {:.0} % of Original's mean. On-target smoothness counts the decoded path only, and only where both its ends are within the goal tolerance; end-to-end adds the jumps from the recorded start and to the recorded goal; ÷ distance divides that by the pair's direct joint distance (1 is the straight line).\n\n| hand | algorithm | model | {} | {} | {} |\n|---|---|---|---|---|---|\n",
        100.0 * SMOOTHNESS_MARGIN,
        Smoothness::OnTarget.text(),
        Smoothness::EndToEnd.text(),
        Smoothness::PerDistance.text()
    );
    let (hands, _) = super::tables::hands_and_kls(results);
    let original = ModelSpec::Original;
    for hand in hands.iter().map(String::as_str) {
        let kl = first_kl(results, hand);
        let (models, _) = grid_of(results, hand);
        for alg in crate::eval::paths::Algorithm::ALL {
            let alg = alg.id();
            for m in models.iter().filter(|m| ***m != original) {
                let col = |model| Column { hand, model, kl };
                let cells: Vec<String> =
                    Smoothness::ALL
                        .iter()
                        .map(|&f| {
                            let unit = if f == Smoothness::PerDistance {
                                ""
                            } else {
                                "°"
                            };
                            let scale = 1.0;
                            smoothness_between(results, (col(m), alg), (col(&original), alg), f)
                                .map_or("—".into(), |c| {
                                    if f == Smoothness::PerDistance {
                                        let d = &c.difference;
                                        format!(
                                            "{:+.3} ({:+.3} to {:+.3}), {}",
                                            d.mean,
                                            d.lo,
                                            d.hi,
                                            c.verdict.text()
                                        )
                                    } else {
                                        c.text(scale, unit)
                                    }
                                })
                        })
                        .collect();
                md.push_str(&format!(
                    "| {hand} | {alg} | {} | {} |\n",
                    m.id(),
                    cells.join(" | ")
                ));
            }
        }
    }
    md.push('\n');
    md
}
