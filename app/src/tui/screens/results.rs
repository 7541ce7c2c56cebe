//! The Results screen: reconstruction and smoothness of every run of the session and of an
//! opened sweep, sortable by any column, with a chart of one column against d_z (a line per
//! model and hand), and export to CSV.

use std::path::{Path, PathBuf};

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Modifier, Style, Stylize};
use ratatui::symbols::Marker;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Row, Table, TableState};
use ratatui::Frame;

use crate::eval::paths::Algorithm;
use crate::sweep::CellResult;
use crate::tui::app::{Action, KeyHelp};
use crate::tui::widgets::{colour, short_path};
use crate::tui::workbench::Workbench;

const EXPORT: u8 = 0;
const OPEN_SWEEP: u8 = 1;

/// Column headers; from index 3 on, the columns are numbers that can be charted.
const COLUMNS: [&str; 11] = [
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
    "sim %",
];
const FIRST_VALUE: usize = 5;

/// Results screen state.
#[derive(Default)]
pub struct ResultsScreen {
    column: usize,
    descending: bool,
    sorted_by: Option<usize>,
    table: TableState,
}

/// One table row: where it came from and its numbers.
struct ResultRow<'a> {
    source: String,
    cell: &'a CellResult,
}

fn value(r: &CellResult, column: usize) -> Option<f64> {
    match column {
        3 => Some(r.cell.dz as f64),
        4 => Some(r.cell.kl),
        5 => r.reconstruction_mse_deg2,
        6..=9 => r
            .smoothness_mean
            .get(Algorithm::ALL[column - 6].id())
            .copied(),
        10 => r.simulation_success_pct,
        _ => None,
    }
}

fn text(r: &ResultRow<'_>, column: usize) -> String {
    match column {
        0 => r.source.clone(),
        1 => r.cell.cell.hand.clone(),
        2 => r.cell.cell.model.id().to_string(),
        3 => r.cell.cell.dz.to_string(),
        4 => r.cell.cell.kl.to_string(),
        _ => value(r.cell, column).map_or("—".into(), |v| format!("{v:.2}")),
    }
}

impl ResultsScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        (
            "h/l, ←/→",
            "choose a column (the chart shows it against d_z)",
        ),
        ("s", "sort by the chosen column (again: reverse)"),
        ("j/k, ↓/↑", "move in the table"),
        ("o", "open a sweep's results folder"),
        ("x", "export the table to CSV"),
    ];

    fn rows<'a>(&self, wb: &'a Workbench, cells: &'a [CellResult]) -> Vec<ResultRow<'a>> {
        let mut rows: Vec<ResultRow> = cells
            .iter()
            .enumerate()
            .map(|(i, c)| ResultRow {
                source: if i < wb.runs.len() {
                    format!("run {}", wb.runs[i].id)
                } else {
                    "sweep".into()
                },
                cell: c,
            })
            .collect();
        if let Some(col) = self.sorted_by {
            rows.sort_by(|a, b| {
                let o = if col < 3 {
                    text(a, col).cmp(&text(b, col))
                } else {
                    let (x, y) = (value(a.cell, col), value(b.cell, col));
                    // Missing values last either way.
                    match (x, y) {
                        (Some(x), Some(y)) => x.total_cmp(&y),
                        (Some(_), None) => std::cmp::Ordering::Less,
                        (None, Some(_)) => std::cmp::Ordering::Greater,
                        (None, None) => std::cmp::Ordering::Equal,
                    }
                };
                if self.descending {
                    o.reverse()
                } else {
                    o
                }
            });
        }
        rows
    }

    fn cells(wb: &Workbench) -> Vec<CellResult> {
        let mut cells: Vec<CellResult> = wb.runs.iter().map(|r| r.as_cell()).collect();
        if let Some((_, sweep)) = &wb.sweep {
            cells.extend(sweep.iter().cloned());
        }
        cells
    }

    /// Handle a key.
    pub fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench) -> Action {
        match key.code {
            KeyCode::Char('l') | KeyCode::Right => self.column = (self.column + 1) % COLUMNS.len(),
            KeyCode::Char('h') | KeyCode::Left => {
                self.column = (self.column + COLUMNS.len() - 1) % COLUMNS.len()
            }
            KeyCode::Char('s') => {
                if self.sorted_by == Some(self.column) {
                    self.descending = !self.descending;
                } else {
                    self.sorted_by = Some(self.column);
                    self.descending = false;
                }
                return Action::Info(format!(
                    "sorted by {} ({})",
                    COLUMNS[self.column],
                    if self.descending {
                        "descending"
                    } else {
                        "ascending"
                    }
                ));
            }
            KeyCode::Char('j') | KeyCode::Down => self.table.select_next(),
            KeyCode::Char('k') | KeyCode::Up => self.table.select_previous(),
            KeyCode::Char('x') => {
                return Action::Prompt {
                    id: EXPORT,
                    title: "Export the table to CSV".into(),
                    value: short_path(&wb.out_dir.join("results.csv")),
                    paths: true,
                }
            }
            KeyCode::Char('o') => {
                let default = crate::dataset::bundled(synergy_hands::HandKind::ICub)
                    .parent()
                    .and_then(Path::parent)
                    .map(|root| root.join("docs/results/sweep"))
                    .filter(|p| p.exists())
                    .map(|p| short_path(&p))
                    .unwrap_or_default();
                return Action::Prompt {
                    id: OPEN_SWEEP,
                    title: "Open a sweep folder (holding results.json)".into(),
                    value: default,
                    paths: true,
                };
            }
            _ => {}
        }
        Action::None
    }

    /// A prompt's answer.
    pub fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        let path = PathBuf::from(value.trim());
        match id {
            EXPORT => {
                let cells = Self::cells(wb);
                if cells.is_empty() {
                    return Action::Error("nothing to export: train a run or open a sweep".into());
                }
                let rows = self.rows(wb, &cells);
                let mut csv = String::from("source,");
                let ordered: Vec<CellResult> = rows.iter().map(|r| r.cell.clone()).collect();
                let body = crate::sweep::results_csv(&ordered);
                let mut lines = body.lines();
                csv.push_str(lines.next().unwrap_or_default());
                csv.push('\n');
                for (r, line) in rows.iter().zip(lines) {
                    csv.push_str(&format!("{},{line}\n", r.source));
                }
                if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                    if let Err(e) = std::fs::create_dir_all(parent) {
                        return Action::Error(format!("cannot create {}: {e}", parent.display()));
                    }
                }
                match crate::dataset::write_atomically(&path, csv.as_bytes()) {
                    Ok(()) => {
                        Action::Info(format!("wrote {} rows to {}", rows.len(), path.display()))
                    }
                    Err(e) => Action::Error(format!("cannot write {}: {e}", path.display())),
                }
            }
            OPEN_SWEEP => match wb.open_sweep(&path) {
                Ok(n) => Action::Info(format!("opened {} cells of {}", n, path.display())),
                Err(e) => Action::Error(e),
            },
            _ => Action::None,
        }
    }

    /// Draw.
    pub fn draw(&mut self, f: &mut Frame, area: Rect, wb: &Workbench) {
        let cells = Self::cells(wb);
        let rows = self.rows(wb, &cells);
        let [top, bottom] =
            Layout::vertical([Constraint::Percentage(55), Constraint::Percentage(45)]).areas(area);
        let header = Row::new(COLUMNS.iter().enumerate().map(|(i, c)| {
            let mark = match self.sorted_by {
                Some(s) if s == i && self.descending => "▼",
                Some(s) if s == i => "▲",
                _ => "",
            };
            let cell = ratatui::widgets::Cell::from(format!("{c}{mark}"));
            if i == self.column {
                cell.style(Style::default().add_modifier(Modifier::REVERSED))
            } else {
                cell
            }
        }))
        .bold();
        let body: Vec<Row> = rows
            .iter()
            .map(|r| Row::new((0..COLUMNS.len()).map(|c| text(r, c))))
            .collect();
        let title = match &wb.sweep {
            Some((dir, s)) => format!(
                " {} run(s) of this session · sweep {} ({} cells) · smoothness: mean degrees ",
                wb.runs.len(),
                short_path(dir),
                s.len()
            ),
            None => format!(
                " {} run(s) of this session (o opens a sweep) · smoothness: mean degrees ",
                wb.runs.len()
            ),
        };
        let widths = [
            Constraint::Length(6),
            Constraint::Length(6),
            Constraint::Min(8),
            Constraint::Length(4),
            Constraint::Length(6),
            Constraint::Length(7),
            Constraint::Length(8),
            Constraint::Length(9),
            Constraint::Length(7),
            Constraint::Length(7),
            Constraint::Length(6),
        ];
        f.render_stateful_widget(
            Table::new(body, widths)
                .header(header)
                .row_highlight_style(Style::default().add_modifier(Modifier::REVERSED))
                .block(Block::bordered().title(title)),
            top,
            &mut self.table,
        );
        self.draw_chart(f, bottom, &rows);
    }

    fn draw_chart(&self, f: &mut Frame, area: Rect, rows: &[ResultRow<'_>]) {
        let col = if self.column >= FIRST_VALUE {
            self.column
        } else {
            FIRST_VALUE
        };
        // One series per (hand, model), points sorted by d_z.
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for r in rows {
            let Some(v) = value(r.cell, col) else {
                continue;
            };
            let name = format!("{} {}", r.cell.cell.hand, r.cell.cell.model.id());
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
        let pad = ((hi - lo) * 0.05).max(1e-9);
        let (lo, hi) = (lo - pad, hi + pad);
        let datasets: Vec<Dataset> = series
            .iter()
            .enumerate()
            .map(|(k, (name, pts))| {
                Dataset::default()
                    .name(name.clone())
                    .marker(Marker::Braille)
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
                        .bounds([1.5, 9.5])
                        .labels((2..=9).map(|d| d.to_string()).collect::<Vec<_>>()),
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
