//! A sweep's report: the figure tables (CSV and Markdown), their plots, and the sections on
//! collapse, simulated regrasps and the geodesic.

use std::path::Path;

use super::compare::SUCCESS_MARGIN;
use super::plan::ModelSpec;
use super::plan::{cell_folder, read_plan};
use super::results::{over_seeds, CellResult, OverSeeds, SimulationTally};
use super::tables::grid_of;
use crate::eval::paths::Algorithm;

/// Reads one number of a cell's result (a figure's y value).
type CellValue = Box<dyn Fn(&CellResult) -> Option<f64>>;

/// `value` of `model` against d_z as a plotted line: the mean over seeds, with the standard
/// deviation as error bars.
fn series_over_seeds(
    results: &[CellResult],
    (hand, model, kl): (&str, &ModelSpec, f64),
    dzs: &[usize],
    name: String,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> crate::plot::Series {
    let stats: Vec<(f64, Option<OverSeeds>)> = dzs
        .iter()
        .map(|&dz| (dz as f64, over_seeds(results, (hand, model, dz, kl), value)))
        .collect();
    crate::plot::Series {
        name,
        points: stats.iter().map(|(x, s)| (*x, s.map(|s| s.mean))).collect(),
        spread: stats
            .iter()
            .map(|(_, s)| s.filter(|s| s.n > 1).map(|s| s.std))
            .collect(),
    }
}

/// One line per model (value against d_z) for one hand and KL weight.
pub fn figure_series(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> Vec<crate::plot::Series> {
    let (models, dzs) = grid_of(results, hand);
    models
        .into_iter()
        .map(|m| series_over_seeds(results, (hand, m, kl), &dzs, m.id().to_string(), value))
        .collect()
}

/// A figure as text cells: the header (`dz`, then the models) and one row per d_z, each
/// cell "mean ± std" over seeds (just the value for one seed, "—" for none).
pub fn figure_cells(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> (Vec<String>, Vec<Vec<String>>) {
    let (models, dzs) = grid_of(results, hand);
    let header = std::iter::once("dz".to_string())
        .chain(models.iter().map(|m| m.id().to_string()))
        .collect();
    let rows = dzs
        .iter()
        .map(|&dz| {
            std::iter::once(dz.to_string())
                .chain(models.iter().map(|m| {
                    over_seeds(results, (hand, m, dz, kl), value).map_or("—".into(), |v| v.text())
                }))
                .collect()
        })
        .collect();
    (header, rows)
}

/// A figure as a Markdown table.
fn figure_markdown(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> String {
    let (header, rows) = figure_cells(results, hand, kl, value);
    let mut md = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        md.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    md
}

/// Unreachable and off-target pairs of `alg` summed over one model's cells of a hand and KL
/// weight, for legends: "12 unreachable, 30 off target of 240 pairs".
fn left_out_note(
    results: &[CellResult],
    hand: &str,
    model: &ModelSpec,
    kl: f64,
    alg: &str,
) -> String {
    let mine: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.cell.hand == hand && &r.cell.model == model)
        .filter(|r| r.cell.kl == kl || *model == ModelSpec::Pca)
        .collect();
    let sum = |f: &dyn Fn(&CellResult) -> usize| mine.iter().map(|r| f(r)).sum::<usize>();
    let u = sum(&|r| r.unreachable.get(alg).copied().unwrap_or(0));
    let o = sum(&|r| r.off_target.get(alg).copied().unwrap_or(0));
    let n = sum(&|r| r.pairs);
    format!("{u} unreachable, {o} off target of {n} pairs")
}

/// Width and height of the report's plots, in pixels.
pub(crate) const PLOT_SIZE: (u32, u32) = (960, 540);

/// A figure's image and its legend in words, or why there is no image.
pub(crate) fn figure_image(
    png: &str,
    what: &str,
    series: &[crate::plot::Series],
    plotted: Result<(), String>,
) -> String {
    match plotted {
        Ok(()) => format!(
            "![{what}]({png})\n\nLegend: {}.\n\n",
            crate::plot::legend(series)
        ),
        Err(e) => format!("(No plot: {e}.)\n\n"),
    }
}

/// Write `report.md` (tables and plots of every figure) and the plots into `out`; returns
/// the Markdown text.
pub fn write_report(out: &Path, results: &[CellResult]) -> Result<String, String> {
    let mut hands: Vec<&str> = Vec::new();
    let mut kls: Vec<f64> = Vec::new();
    for r in results {
        if !hands.contains(&r.cell.hand.as_str()) {
            hands.push(&r.cell.hand);
        }
        if r.cell.model != ModelSpec::Pca && !kls.contains(&r.cell.kl) {
            kls.push(r.cell.kl);
        }
    }
    if kls.is_empty() {
        kls.extend(results.first().map(|r| r.cell.kl));
    }
    let failed: Vec<&CellResult> = results.iter().filter(|r| r.error.is_some()).collect();
    let mut md = String::from("# Sweep report\n\n");
    // A partial merge says what it lacks before anything is read from it.
    if let Ok(plan) = read_plan(out) {
        if !plan.missing.is_empty() {
            md.push_str(&format!(
                "**Partial merge: {} of the plan's {} cells are missing** (merged with `--allow-partial`): {}. Every table and figure below is over the cells present only.\n\n",
                plan.missing.len(),
                plan.cells.len(),
                plan.missing.join(", ")
            ));
        }
    }
    md.push_str(&format!(
        "{} cells, {} failed. Reconstruction error is the MSE in degrees² over the dataset; smoothness is the mean accumulated smoothness (degrees) over the evaluated pairs.\n\n",
        results.len(),
        failed.len()
    ));
    md.push_str(&convergence_line(results));
    let mut figure = 0;
    for hand in &hands {
        for &kl in &kls {
            // (file stem, what it shows, y axis name with unit, the value per cell)
            let mut charts: Vec<(String, String, String, CellValue)> = vec![(
                "reconstruction".into(),
                "reconstruction MSE (deg²)".into(),
                "reconstruction MSE (deg²)".into(),
                Box::new(|r: &CellResult| r.reconstruction_mse_deg2),
            )];
            if results
                .iter()
                .any(|r| r.split_reconstruction_mse_deg2.is_some())
            {
                charts.push((
                    "reconstruction_held_out".into(),
                    "reconstruction MSE on the held-out grasps (deg²)".into(),
                    "held-out reconstruction MSE (deg²)".into(),
                    Box::new(|r: &CellResult| r.split_reconstruction_mse_deg2.map(|s| s.held_out)),
                ));
            }
            if results.iter().any(|r| r.simulation_success_pct.is_some()) {
                charts.push((
                    "simulation".into(),
                    "regrasp success in simulation, interpolation (%)".into(),
                    "simulated regrasp success (%)".into(),
                    Box::new(|r: &CellResult| r.simulation_success_pct),
                ));
            }
            if results.iter().any(|r| r.geodesic_simulation.is_some()) {
                charts.push((
                    "simulation_geodesic".into(),
                    "regrasp success in simulation, geodesic (%)".into(),
                    "simulated regrasp success (%)".into(),
                    Box::new(|r: &CellResult| {
                        r.geodesic_simulation.as_ref().map(SimulationTally::percent)
                    }),
                ));
            }
            if results.iter().any(|r| r.variance_kept.is_some()) {
                charts.push((
                    "variance_kept".into(),
                    format!(
                        "within-object variance kept by decode(μ, c) (%; below {:.0} % is collapsed)",
                        100.0 * crate::model::diagnostics::COLLAPSE_THRESHOLD
                    ),
                    "within-object variance kept (%)".into(),
                    Box::new(|r: &CellResult| r.variance_kept.map(|v| 100.0 * v)),
                ));
            }
            charts.push((
                "silhouette_object".into(),
                "silhouette of μ by object (1 = tight separate groups, 0 = none)".into(),
                "silhouette by object (-1..1)".into(),
                Box::new(|r: &CellResult| r.silhouette_object),
            ));
            charts.push((
                "silhouette_grasp_type".into(),
                "silhouette of μ by grasp type".into(),
                "silhouette by grasp type (-1..1)".into(),
                Box::new(|r: &CellResult| r.silhouette_grasp_type),
            ));
            for a in Algorithm::ALL {
                let id = a.id().to_string();
                let on = id.clone();
                let left = id.clone();
                charts.push((
                    format!("smoothness_{id}"),
                    format!("accumulated smoothness, {id}, every reached pair (deg)"),
                    "accumulated smoothness (deg)".into(),
                    Box::new(move |r: &CellResult| r.smoothness_mean.get(&id).copied()),
                ));
                charts.push((
                    format!("smoothness_on_target_{on}"),
                    format!("accumulated smoothness, {on}, on-target pairs only (deg)"),
                    "accumulated smoothness (deg)".into(),
                    Box::new(move |r: &CellResult| r.smoothness_on_target_mean.get(&on).copied()),
                ));
                charts.push((
                    format!("left_out_{left}"),
                    format!(
                        "pairs left out of the on-target mean, {left} (unreachable + off target)"
                    ),
                    "pairs left out (count)".into(),
                    Box::new(move |r: &CellResult| {
                        let u = r.unreachable.get(&left)?;
                        let o = r.off_target.get(&left)?;
                        Some((u + o) as f64)
                    }),
                ));
            }
            for (stem, what, y_label, value) in &charts {
                figure += 1;
                let mut series = figure_series(results, hand, kl, value.as_ref());
                // Smoothness means leave pairs out: say how many beside each model.
                if let Some(alg) = stem.strip_prefix("smoothness_") {
                    let alg = alg.strip_prefix("on_target_").unwrap_or(alg);
                    let (models, _) = grid_of(results, hand);
                    for (s, m) in series.iter_mut().zip(models) {
                        s.name =
                            format!("{} ({})", s.name, left_out_note(results, hand, m, kl, alg));
                    }
                }
                let png = format!("{stem}_{hand}_kl{kl}.png");
                let title = format!("{hand}, w_KL {kl}: {what}");
                let chart = crate::plot::Chart {
                    title: &title,
                    x_label: "latent size d_z",
                    y_label,
                    series: &series,
                    log_y: false,
                };
                super::tables::check_file_name(&png)?;
                let plotted =
                    crate::plot::line_plot(&out.join(&png), &chart, PLOT_SIZE.0, PLOT_SIZE.1);
                md.push_str(&format!(
                    "## Figure {figure}: {hand}, {what} against d_z (KL weight {kl})\n\n"
                ));
                md.push_str(&figure_image(&png, what, &series, plotted));
                md.push_str(&figure_markdown(results, hand, kl, value.as_ref()));
                md.push('\n');
            }
        }
    }
    // Accumulated smoothness in each model: one line per algorithm (thesis §5.2.1).
    for hand in &hands {
        for &kl in &kls {
            let (models, _) = grid_of(results, hand);
            for m in models {
                figure += 1;
                let (_, dzs) = grid_of(results, hand);
                let series: Vec<crate::plot::Series> = Algorithm::ALL
                    .iter()
                    .map(|a| {
                        let id = a.id();
                        series_over_seeds(
                            results,
                            (hand, m, kl),
                            &dzs,
                            format!("{id} ({})", left_out_note(results, hand, m, kl, id)),
                            &|r| r.smoothness_mean.get(id).copied(),
                        )
                    })
                    .collect();
                let png = format!("model_{}_{hand}_kl{kl}.png", m.id());
                md.push_str(&format!("## Figure {figure}: {hand}, accumulated smoothness in the {} model against d_z (KL weight {kl})\n\n", m.id()));
                let what = format!("accumulated smoothness in the {} model", m.id());
                let title = format!("{hand}, w_KL {kl}: {what}, per path algorithm");
                let chart = crate::plot::Chart {
                    title: &title,
                    x_label: "latent size d_z",
                    y_label: "accumulated smoothness (deg)",
                    series: &series,
                    log_y: false,
                };
                super::tables::check_file_name(&png)?;
                let plotted =
                    crate::plot::line_plot(&out.join(&png), &chart, PLOT_SIZE.0, PLOT_SIZE.1);
                md.push_str(&figure_image(&png, &what, &series, plotted));
            }
        }
    }
    md.push_str(&collapse_section(results));
    md.push_str(&super::verdicts::success_section(out, results));
    md.push_str(&super::verdicts::smoothness_section(results));
    md.push_str(&simulation_section(results));
    md.push_str(&reference_section(out, results));
    md.push_str(&geodesic_section(results));
    if !failed.is_empty() {
        md.push_str("## Failed cells\n\n");
        for r in failed {
            md.push_str(&format!(
                "- `{}`: {}\n",
                cell_folder(&r.cell, &r.key),
                r.error.as_deref().unwrap_or("")
            ));
        }
    }
    crate::dataset::write_atomically(&out.join("report.md"), md.as_bytes())
        .map_err(|e| format!("cannot write report.md: {e}"))?;
    Ok(md)
}

/// The cells flagged as collapsed, in words.
/// How the CVAE cells' trainings ended: how many stopped on their plateau, how many ran to
/// the epoch cap (named), and the epochs they ran.
fn convergence_line(results: &[CellResult]) -> String {
    let trained: Vec<(&CellResult, usize)> = results
        .iter()
        .filter_map(|r| r.epochs_run.map(|e| (r, e)))
        .collect();
    let epochs: Vec<f64> = trained.iter().map(|(_, e)| *e as f64).collect();
    let Some(stats) = crate::eval::stats::Stats::of(&epochs) else {
        return String::new();
    };
    let capped: Vec<&CellResult> = trained
        .iter()
        .filter(|(r, _)| r.converged == Some(false))
        .map(|(r, _)| *r)
        .collect();
    let mut md = format!(
        "Training: {} of {} CVAE cells stopped on their plateau, {} ran to the epoch cap; epochs run: median {}, {} to {}.",
        trained.len() - capped.len(),
        trained.len(),
        capped.len(),
        stats.median,
        stats.min,
        stats.max
    );
    const NAMED: usize = 10;
    if !capped.is_empty() {
        let names: Vec<String> = capped
            .iter()
            .take(NAMED)
            .map(|r| format!("`{}`", cell_folder(&r.cell, &r.key)))
            .collect();
        md.push_str(&format!(
            " At the cap: {}{}.",
            names.join(", "),
            if capped.len() > NAMED { ", …" } else { "" }
        ));
    }
    md.push_str("\n\n");
    md
}

fn collapse_section(results: &[CellResult]) -> String {
    let flagged: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.collapsed == Some(true))
        .collect();
    let diagnosed = results.iter().filter(|r| r.collapsed.is_some()).count();
    let mut md = format!(
        "## Collapse diagnostics\n\n{} of {diagnosed} CVAE cells are collapsed: decode(μ, c) keeps less than {:.0} % of the data's within-object variance, so their paths barely move and their smoothness is not comparable.\n\n",
        flagged.len(),
        100.0 * crate::model::diagnostics::COLLAPSE_THRESHOLD
    );
    for r in flagged {
        md.push_str(&format!(
            "- `{}`: keeps {:.1} %\n",
            cell_folder(&r.cell, &r.key),
            100.0 * r.variance_kept.unwrap_or(0.0)
        ));
    }
    md.push('\n');
    let projected: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.metric_projection.is_some())
        .collect();
    if !projected.is_empty() {
        md.push_str(&format!(
            "{} cells trained with a projected G: their metric's G was not positive definite, so the model used the nearest positive definite matrix instead of what the metric gave.\n\n",
            projected.len()
        ));
        for r in projected {
            md.push_str(&format!(
                "- `{}`: {}\n",
                cell_folder(&r.cell, &r.key),
                r.metric_projection.as_deref().unwrap_or("")
            ));
        }
        md.push('\n');
    }
    md
}

/// `first` against `second` replayed on the same pairs, as three table cells: the paired
/// difference in success rate with its bootstrap interval, the exact McNemar p and the
/// verdict; `None` without pairs in common.
fn paired_success(first: &SimulationTally, second: &SimulationTally, seed: u64) -> Option<String> {
    use crate::eval::paired::{as_numbers, discordant, mcnemar_exact, paired_difference, Verdict};
    let (a, b) = (first.outcomes(), second.outcomes());
    let d = paired_difference(&as_numbers(&a), &as_numbers(&b), seed)?;
    let (only_first, only_second) = discordant(&a, &b);
    Some(format!(
        "{:+.0} pp ({:+.0} to {:+.0}) | {:.3} | {}",
        100.0 * d.mean,
        100.0 * d.lo,
        100.0 * d.hi,
        mcnemar_exact(only_first, only_second),
        Verdict::of(&d, true, SUCCESS_MARGIN).text()
    ))
}

/// A simulated cell's first table cells: hand, model, d_z, KL weight, seed and successes.
fn cell_and_successes(r: &CellResult, t: &SimulationTally) -> String {
    format!(
        "| {} | {} | {} | {} | {} | {}/{}",
        r.cell.hand,
        r.cell.model.id(),
        r.cell.dz,
        r.cell.kl,
        r.cell.seed,
        t.successes,
        t.pairs
    )
}

/// Table 5.1: simulated regrasp successes per cell with Wilson 95 % intervals, and each model
/// against the Original model of the same hand, d_z, KL weight **and seed** on the same pairs:
/// the paired difference in success rate with its bootstrap interval, the exact McNemar test,
/// and the verdict the interval gives.
fn simulation_section(results: &[CellResult]) -> String {
    use crate::eval::stats::wilson_interval;
    let simulated: Vec<&CellResult> = results.iter().filter(|r| r.simulation.is_some()).collect();
    if simulated.is_empty() {
        return String::new();
    }
    let mut md = format!(
        "## Table 5.1: regrasp success in simulation (decoded interpolation paths)\n\nSuccess = at least two fingers on the object at every step, held at the end, and the executed final posture within the goal tolerance of the goal grasp and nearer to it than to any other recorded grasp of the object. Against Original: the same hand, d_z, KL weight and seed on the same pairs; Δ is the paired difference in success rate with a bootstrap 95 % interval over pairs, p the exact McNemar test, and the verdict reads the interval against a margin of {:.0} percentage points (no detectable difference: the interval lies within ±{:.0}; inconclusive: it holds 0 but reaches past it).\n\n| hand | model | d_z | KL | seed | success | 95 % CI | Δ vs original (95 % CI) | McNemar p | verdict | failures |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
        100.0 * SUCCESS_MARGIN,
        100.0 * SUCCESS_MARGIN
    );
    for r in &simulated {
        let Some(t) = &r.simulation else { continue };
        let (lo, hi) = wilson_interval(t.successes, t.pairs);
        let original = simulated.iter().find(|o| {
            o.cell.model == ModelSpec::Original
                && o.cell.hand == r.cell.hand
                && o.cell.dz == r.cell.dz
                && o.cell.kl == r.cell.kl
                && o.cell.seed == r.cell.seed
        });
        let paired = match (original.and_then(|o| o.simulation.as_ref()), &r.cell.model) {
            (Some(o), m)
                if *m != ModelSpec::Original
                    && !t.outcomes.is_empty()
                    && o.outcomes.len() == t.outcomes.len() =>
            {
                paired_success(t, o, r.cell.seed)
            }
            _ => None,
        }
        .unwrap_or_else(|| "— | — | —".to_string());
        let failures: Vec<String> = t.failures.iter().map(|(k, v)| format!("{v} {k}")).collect();
        md.push_str(&format!(
            "{} | {:.0}–{:.0} % | {paired} | {} |\n",
            cell_and_successes(r, t),
            100.0 * lo,
            100.0 * hi,
            failures.join(", ")
        ));
    }
    md.push('\n');
    md
}

/// The reference rows (no model, the same test pairs) and every simulated cell against the
/// joint-space line: the paired difference, its interval, McNemar and the verdict.
fn reference_section(out: &Path, results: &[CellResult]) -> String {
    use crate::eval::stats::wilson_interval;
    let refs = super::references::read_references(out);
    if refs.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Reference rows: the same test pairs with no model\n\nThe joint-space line between the recorded grasps is the ceiling a decoded path can reach; the one-step jump tells whether the simulator rewards smoothness at all (if it passes as often as the line, it does not); the wrong grasp (a ramp to the goal's nearest other grasp of the object) and stay are controls the goal test must fail.\n\n| hand | path | success | 95 % CI | failures |\n|---|---|---|---|---|\n",
    );
    for r in &refs {
        let t = &r.tally;
        let (lo, hi) = wilson_interval(t.successes, t.pairs);
        let failures: Vec<String> = t.failures.iter().map(|(k, v)| format!("{v} {k}")).collect();
        md.push_str(&format!(
            "| {} | {} | {}/{} | {:.0}–{:.0} % | {} |\n",
            r.hand,
            r.label(),
            t.successes,
            t.pairs,
            100.0 * lo,
            100.0 * hi,
            failures.join(", ")
        ));
    }
    let mut rows = String::new();
    for r in results {
        let Some(t) = &r.simulation else { continue };
        let Some(line) = refs
            .iter()
            .find(|x| x.hand == r.cell.hand && x.path == "interpolation")
        else {
            continue;
        };
        if t.outcomes.is_empty() || t.outcomes.len() != line.tally.outcomes.len() {
            continue;
        }
        if let Some(cells) = paired_success(t, &line.tally, r.cell.seed) {
            rows.push_str(&format!("{} | {cells} |\n", cell_and_successes(r, t)));
        }
    }
    if !rows.is_empty() {
        md.push_str(&format!(
            "\nEach simulated cell against the line on the same pairs (Δ: paired difference in success rate, bootstrap 95 % interval over pairs; verdict against a margin of {:.0} percentage points):\n\n| hand | model | d_z | KL | seed | success | Δ vs line (95 % CI) | McNemar p | verdict |\n|---|---|---|---|---|---|---|---|---|\n",
            100.0 * SUCCESS_MARGIN
        ));
        md.push_str(&rows);
    }
    md.push('\n');
    md
}

/// The geodesic beside interpolation and A*: per hand, model, d_z and KL weight, the mean
/// smoothness over seeds and the simulated successes summed over seeds.
fn geodesic_section(results: &[CellResult]) -> String {
    let geo = Algorithm::Geodesic.id();
    let done: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.smoothness_mean.contains_key(geo))
        .collect();
    if done.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Geodesic paths against interpolation and A*\n\nMean accumulated smoothness (degrees, over the evaluated pairs, then the mean over seeds) and simulated regrasp successes (summed over seeds). The geodesic starts on interpolation's line and only lowers its decoded curve energy.\n\n| hand | model | d_z | KL | seeds | interpolation | geodesic | A* | geodesic ≤ interpolation | success interpolation | success geodesic |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut seen: Vec<(&str, &ModelSpec, usize, f64)> = Vec::new();
    for r in &done {
        let c = &r.cell;
        let group = (c.hand.as_str(), &c.model, c.dz, c.kl);
        if seen.contains(&group) {
            continue;
        }
        seen.push(group);
        let mine: Vec<&&CellResult> = done
            .iter()
            .filter(|o| o.cell.same_but_seed(group.0, group.1, group.2, group.3))
            .collect();
        let mean = |id: &str| {
            OverSeeds::of(
                &mine
                    .iter()
                    .filter_map(|o| o.smoothness_mean.get(id).copied())
                    .collect::<Vec<_>>(),
            )
            .map(|v| v.mean)
        };
        let cell = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.1}"));
        let (interp, geodesic) = (mean(Algorithm::Interpolation.id()), mean(geo));
        let sum = |f: &dyn Fn(&CellResult) -> Option<&SimulationTally>| {
            let t: Vec<&SimulationTally> = mine.iter().filter_map(|o| f(o)).collect();
            if t.is_empty() {
                "—".to_string()
            } else {
                format!(
                    "{}/{}",
                    t.iter().map(|t| t.successes).sum::<usize>(),
                    t.iter().map(|t| t.pairs).sum::<usize>()
                )
            }
        };
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.hand,
            c.model.id(),
            c.dz,
            c.kl,
            mine.len(),
            cell(interp),
            cell(geodesic),
            cell(mean(Algorithm::AStar.id())),
            match (interp, geodesic) {
                (Some(i), Some(g)) if g <= i + 1e-9 => "yes",
                (Some(_), Some(_)) => "**no**",
                _ => "—",
            },
            sum(&|o| o.simulation.as_ref()),
            sum(&|o| o.geodesic_simulation.as_ref()),
        ));
    }
    md.push('\n');
    md
}
