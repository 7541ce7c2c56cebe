//! The study's KL section: reconstruction against w_KL on every joint scale the KL study ran
//! on, one figure per hand and a table of each (scale, w_KL) with its collapse count, so a
//! reader sees on which scale the thesis' weights train usable models.

use std::path::Path;

use super::findings::KlPart;
use crate::eval::Stats;
use crate::plot::{Chart, Series};
use crate::sweep::report::{figure_image, PLOT_SIZE};
use crate::sweep::{CellResult, SweepError};

/// The KL weights of a hand's cells, ascending.
fn weights(cells: &[&CellResult]) -> Vec<f64> {
    let mut ws: Vec<f64> = cells.iter().map(|r| r.cell.kl).collect();
    ws.sort_by(f64::total_cmp);
    ws.dedup();
    ws
}

/// The section's Markdown; writes `kl_reconstruction_<hand>.png` into `out`. Empty when no
/// KL study has cells.
pub fn kl_section(out: &Path, parts: &[KlPart<'_>]) -> Result<String, SweepError> {
    let mut hands: Vec<&str> = Vec::new();
    for (_, cells) in parts {
        for r in cells.iter() {
            if !hands.contains(&r.cell.hand.as_str()) {
                hands.push(&r.cell.hand);
            }
        }
    }
    if hands.is_empty() {
        return Ok(String::new());
    }
    let mut md = String::from(
        "\n## KL weight and joint scale\n\nMetric 3's reconstruction (deg², on the grasps trained on) against w_KL, for each unit the loss measured joints in: `unit` maps each joint's range onto [0, 1] (so a 1° error on a 90° joint costs 1/8100), `degrees` weighs each joint's error by its range, as a degree-scale reconstruction would. Mean over latent sizes and seeds, error bars one standard deviation over those cells; a cell is collapsed when decode(μ, c) keeps under 25 % of the within-object variance.\n\n",
    );
    let mut table = String::from(
        "| hand | joint scale | w_KL | cells | reconstruction MSE (deg², mean ± sd) | held-out MSE (deg²) | least variance kept | collapsed |\n|---|---|---|---|---|---|---|---|\n",
    );
    for hand in &hands {
        let mut series = Vec::new();
        for (scale, cells) in parts {
            let of_hand: Vec<&CellResult> = cells
                .iter()
                .filter(|r| r.cell.hand == *hand && r.error.is_none())
                .collect();
            if of_hand.is_empty() {
                continue;
            }
            let mut s = Series {
                name: format!("{} joint scale", scale.name()),
                ..Series::default()
            };
            for w in weights(&of_hand) {
                let at: Vec<&CellResult> =
                    of_hand.iter().copied().filter(|r| r.cell.kl == w).collect();
                let rec: Vec<f64> = at
                    .iter()
                    .filter_map(|r| r.reconstruction_mse_deg2)
                    .collect();
                let held: Vec<f64> = at
                    .iter()
                    .filter_map(|r| r.split_reconstruction_mse_deg2.map(|s| s.held_out))
                    .collect();
                let kept: Vec<f64> = at.iter().filter_map(|r| r.variance_kept).collect();
                let rec = Stats::of(&rec);
                let (m, sd) = rec.map_or((f64::NAN, f64::NAN), |r| (r.mean, r.std));
                s.points.push((w, rec.map(|r| r.mean)));
                s.spread.push(rec.filter(|r| r.count > 1).map(|r| r.std));
                table.push_str(&format!(
                    "| {hand} | {} | {w} | {} | {m:.2} ± {sd:.2} | {} | {} | {} of {} |\n",
                    scale.name(),
                    at.len(),
                    Stats::of(&held).map_or("–".to_string(), |h| format!("{:.2}", h.mean)),
                    Stats::of(&kept)
                        .map_or("–".to_string(), |k| format!("{:.1} %", 100.0 * k.min)),
                    at.iter().filter(|r| r.collapsed == Some(true)).count(),
                    at.len()
                ));
            }
            series.push(s);
        }
        let png = format!("kl_reconstruction_{hand}.png");
        crate::sweep::tables::check_file_name(&png).map_err(SweepError::Run)?;
        let title = format!("{hand}, metric 3: reconstruction against the KL weight");
        let chart = Chart {
            title: &title,
            x_label: "KL weight w_KL",
            y_label: "reconstruction MSE (deg², log scale)",
            series: &series,
            log_y: true,
        };
        let plotted = crate::plot::line_plot(&out.join(&png), &chart, PLOT_SIZE.0, PLOT_SIZE.1);
        md.push_str(&format!("### {hand}\n\n"));
        md.push_str(&figure_image(
            &png,
            &format!("{hand} reconstruction against w_KL"),
            &series,
            plotted,
        ));
    }
    md.push_str(&table);
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::train::JointScale;
    use crate::sweep::{Cell, ModelSpec};

    fn cell(hand: &str, kl: f64, seed: u64, rec: f64, kept: f64) -> CellResult {
        let mut r = CellResult::empty(Cell {
            hand: hand.into(),
            model: ModelSpec::parse("metric3-nearest-neighbour"),
            dz: 3,
            kl,
            seed,
        });
        r.reconstruction_mse_deg2 = Some(rec);
        r.variance_kept = Some(kept);
        r.collapsed = Some(kept < 0.25);
        r
    }

    #[test]
    fn the_section_has_a_row_per_scale_and_weight_and_a_figure_per_hand() {
        let dir = tempfile::tempdir().unwrap();
        let unit = vec![
            cell("icub", 1.0, 0, 500.0, 0.01),
            cell("icub", 1.0, 1, 520.0, 0.02),
            cell("icub", 15.0, 0, 600.0, 0.0),
        ];
        let degrees = vec![
            cell("icub", 1.0, 0, 3.0, 0.97),
            cell("icub", 1.0, 1, 5.0, 0.98),
        ];
        let md = kl_section(
            dir.path(),
            &[(JointScale::Unit, &unit), (JointScale::Degrees, &degrees)],
        )
        .unwrap();
        assert!(
            md.contains("| icub | unit | 1 | 2 | 510.00 ± 14.14 | – | 1.0 % | 2 of 2 |"),
            "{md}"
        );
        assert!(md.contains("| icub | unit | 15 | 1 | 600.00 ± 0.00 | – | 0.0 % | 1 of 1 |"));
        assert!(md.contains("| icub | degrees | 1 | 2 | 4.00 ± 1.41 | – | 97.0 % | 0 of 2 |"));
        assert!(md.contains("kl_reconstruction_icub.png"), "{md}");
        // Nothing to show: no section at all.
        assert_eq!(
            kl_section(dir.path(), &[(JointScale::Unit, &[])]).unwrap(),
            ""
        );
    }
}
