//! The Results screen's details panel and chart.

use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Style, Stylize};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Row, Table};
use ratatui::Frame;

use crate::tui::widgets::{colour, draw_legend, short_model, short_path, split_for_legend};
use crate::tui::workbench::Workbench;

use super::columns::{value, ResultRow, COLUMNS, FIRST_VALUE};
use super::screen::ResultsScreen;

impl ResultsScreen {
    /// The selected row in full: a run's statistics per algorithm, or a sweep cell's record.
    pub(super) fn draw_details(
        &self,
        f: &mut Frame,
        area: Rect,
        wb: &Workbench,
        row: Option<&ResultRow<'_>>,
    ) {
        let block = Block::bordered();
        let Some(row) = row else {
            f.render_widget(
                ratatui::widgets::Paragraph::new("j/k selects a row to see it in full")
                    .dark_gray()
                    .block(block.title(" Selected ")),
                area,
            );
            return;
        };
        match row.run.map(|i| &wb.runs[i]) {
            Some(run) => {
                let ev = &run.evaluation;
                let rows: Vec<Row> = ev
                    .smoothness
                    .iter()
                    .map(|(alg, st)| {
                        let u = ev.unreachable.get(alg).copied().unwrap_or(0);
                        let mut cells = vec![alg.id().to_string()];
                        match st {
                            Some(st) => cells.extend(
                                [st.mean, st.median, st.std, st.min, st.max]
                                    .iter()
                                    .map(|v| format!("{v:.2}")),
                            ),
                            None => cells.extend(std::iter::repeat_n("—".to_string(), 5)),
                        }
                        cells.push(u.to_string());
                        Row::new(cells)
                    })
                    .collect();
                f.render_widget(
                    Table::new(
                        rows,
                        [
                            Constraint::Length(17),
                            Constraint::Length(6),
                            Constraint::Length(6),
                            Constraint::Length(6),
                            Constraint::Length(6),
                            Constraint::Length(6),
                            Constraint::Length(4),
                        ],
                    )
                    .header(
                        Row::new(vec![
                            "algorithm",
                            "mean",
                            "median",
                            "std",
                            "min",
                            "max",
                            "unr.",
                        ])
                        .bold(),
                    )
                    .block(block.title(format!(
                        " {} · MSE {:.2}°² · {} ",
                        row.source,
                        ev.reconstruction.mse_deg2,
                        short_path(&run.dir)
                    ))),
                    area,
                );
            }
            None if super::columns::is_reference(row.cell) => {
                let c = row.cell;
                let mut lines = vec![ratatui::text::Line::from(format!(
                    "{} {}: the same test pairs with no model (the line is the ceiling a decoded path can reach; wrong grasp and stay are controls)",
                    c.cell.hand,
                    super::columns::reference_path(c)
                ))];
                if let Some(t) = &c.simulation {
                    lines.push(ratatui::text::Line::from(format!(
                        "simulated regrasps succeeded: {} of {} ({:.0}%)",
                        t.successes,
                        t.pairs,
                        t.percent()
                    )));
                }
                f.render_widget(
                    ratatui::widgets::Paragraph::new(lines)
                        .wrap(ratatui::widgets::Wrap { trim: true })
                        .block(block.title(" Reference row ")),
                    area,
                );
            }
            None => {
                let c = row.cell;
                let mut lines = vec![ratatui::text::Line::from(format!(
                    "cell {} · {:.1} s",
                    c.cell.id(),
                    c.seconds
                ))];
                if let Some(e) = &c.error {
                    lines.push(ratatui::text::Line::from(
                        format!("failed: {e}").light_red(),
                    ));
                }
                for (alg, v) in &c.smoothness_mean {
                    lines.push(ratatui::text::Line::from(format!("{alg:<18} mean {v:.2}°")));
                }
                if let Some(p) = c.simulation_success_pct {
                    lines.push(ratatui::text::Line::from(format!(
                        "simulated regrasps held: {p:.0}%"
                    )));
                }
                f.render_widget(
                    ratatui::widgets::Paragraph::new(lines).block(block.title(" Sweep cell ")),
                    area,
                );
            }
        }
    }

    pub(super) fn draw_chart(&self, f: &mut Frame, area: Rect, rows: &[ResultRow<'_>]) {
        let col = if self.column >= FIRST_VALUE {
            self.column
        } else {
            FIRST_VALUE
        };
        // One series per (hand, model), points sorted by d_z; reference rows have no d_z.
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for r in rows
            .iter()
            .filter(|r| !super::columns::is_reference(r.cell))
        {
            let Some(v) = value(r.cell, col) else {
                continue;
            };
            let name = format!(
                "{} {}",
                r.cell.cell.hand,
                short_model(r.cell.cell.model.id())
            );
            let point = (r.cell.cell.dz as f64, v);
            match series.iter_mut().find(|(n, _)| *n == name) {
                Some((_, pts)) => pts.push(point),
                None => series.push((name, vec![point])),
            }
        }
        for (_, pts) in &mut series {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, y) in series.iter().flat_map(|(_, p)| p) {
            lo = lo.min(*y);
            hi = hi.max(*y);
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let dzs = rows.iter().map(|r| r.cell.cell.dz);
        let (dz_lo, dz_hi) = (
            dzs.clone().min().unwrap_or(2).min(2),
            dzs.max().unwrap_or(9).max(9),
        );
        let pad = ((hi - lo) * 0.05).max(1e-9);
        // Errors, smoothness and rates are never negative: keep the axis from dipping below 0.
        let (lo, hi) = (
            if lo >= 0.0 {
                (lo - pad).max(0.0)
            } else {
                lo - pad
            },
            hi + pad,
        );
        let entries: Vec<(String, ratatui::style::Color)> = series
            .iter()
            .enumerate()
            .map(|(k, (name, _))| (name.clone(), colour(k)))
            .collect();
        let (area, legend) = split_for_legend(area, &entries, 30);
        if let Some(l) = legend {
            draw_legend(f, l, &entries, "━");
        }
        let datasets: Vec<Dataset> = series
            .iter()
            .enumerate()
            .map(|(k, (_, pts))| {
                Dataset::default()
                    .marker(crate::tui::widgets::plot_marker())
                    .graph_type(if pts.len() > 1 {
                        GraphType::Line
                    } else {
                        GraphType::Scatter
                    })
                    .style(Style::default().fg(colour(k)))
                    .data(pts)
            })
            .collect();
        f.render_widget(
            Chart::new(datasets)
                .block(Block::bordered().title(format!(
                    " {} against d_z (choose the column with h/l) ",
                    COLUMNS[col]
                )))
                .x_axis(
                    Axis::default()
                        .bounds([dz_lo as f64 - 0.5, dz_hi as f64 + 0.5])
                        .labels(if dz_hi - dz_lo <= 10 {
                            (dz_lo..=dz_hi).map(|d| d.to_string()).collect::<Vec<_>>()
                        } else {
                            vec![dz_lo.to_string(), dz_hi.to_string()]
                        }),
                )
                .y_axis(
                    Axis::default()
                        .bounds([lo, hi])
                        .labels(vec![format!("{lo:.1}"), format!("{hi:.1}")]),
                ),
            area,
        );
    }
}
