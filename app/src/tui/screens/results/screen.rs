//! The Results screen's state, keys and prompts, and the layout it draws into.

use std::path::{Path, PathBuf};

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Stylize;
use ratatui::widgets::{Block, Row, Table, TableState};
use ratatui::Frame;

use crate::sweep::CellResult;
use crate::tui::action::{Action, KeyHelp};
use crate::tui::widgets::{highlight, short_path};
use crate::tui::workbench::Workbench;

use super::browser::{browse, Found};
use super::columns::{text, value, ResultRow, COLUMNS, WIDTHS};

const EXPORT: u8 = 0;
const OPEN_SWEEP: u8 = 1;
const FILTER: u8 = 2;
const OPEN_RUN: u8 = 3;

/// Results screen state.
#[derive(Default)]
pub struct ResultsScreen {
    pub(super) column: usize,
    descending: bool,
    sorted_by: Option<usize>,
    table: TableState,
    /// Rows shown only when their source, hand or model contains this (lower case).
    filter: String,
    /// The filter before its prompt opened: Esc in the prompt goes back to it (the filter
    /// applies as it is typed).
    filter_before: String,
    /// Table rows visible at the last draw, for paging.
    page: usize,
    /// Where the table was drawn, for clicks.
    table_area: Rect,
    /// The run browser, when open (`b`): what it found, and the chosen entry.
    browser: Option<(Vec<Found>, usize)>,
}

impl ResultsScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        (
            "h/l, ←/→",
            "choose column",
            "choose a column (the chart shows it against d_z)",
        ),
        ("s", "sort", "sort by the chosen column (again: reverse)"),
        ("j/k, ↓/↑", "move", "move in the table"),
        ("PgDn/PgUp", "page", "a page down or up"),
        ("g/G, Home/End", "first/last row", "the first or last row"),
        (
            "/",
            "filter",
            "filter rows by source, hand or model (empty: all rows)",
        ),
        ("o", "open sweep", "open a sweep's results folder"),
        (
            "m",
            "open model",
            "open a model folder of an earlier session (run-N-…) as a run",
        ),
        (
            "b",
            "browse runs",
            "browse the runs and sweeps in --out and the shipped study (Enter opens)",
        ),
        ("x", "export CSV", "export the table to CSV"),
    ];

    fn rows<'a>(&self, wb: &'a Workbench, cells: &'a [CellResult]) -> Vec<ResultRow<'a>> {
        let mut rows: Vec<ResultRow> = cells
            .iter()
            .enumerate()
            .map(|(i, c)| ResultRow {
                source: if i < wb.runs.len() {
                    format!("run {}", wb.runs[i].id)
                } else if super::columns::is_reference(c) {
                    "ref".into()
                } else {
                    "sweep".into()
                },
                run: (i < wb.runs.len()).then_some(i),
                cell: c,
            })
            .filter(|r| {
                self.filter.is_empty()
                    || (0..3).any(|c| text(r, c).to_lowercase().contains(&self.filter))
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
        if let Some((dir, sweep)) = &wb.sweep {
            cells.extend(sweep.iter().cloned());
            // What the simulator gives with no model, on the same test pairs, beside the cells.
            cells.extend(
                crate::sweep::read_references(dir)
                    .iter()
                    .filter(|r| !r.calibration)
                    .map(super::columns::reference_cell),
            );
        }
        cells
    }

    /// Handle a key.
    pub fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench) -> Action {
        if let Some((found, chosen)) = &mut self.browser {
            match key.code {
                KeyCode::Char('j') | KeyCode::Down => {
                    *chosen = (*chosen + 1).min(found.len().saturating_sub(1))
                }
                KeyCode::Char('k') | KeyCode::Up => *chosen = chosen.saturating_sub(1),
                KeyCode::Esc | KeyCode::Char('b') => self.browser = None,
                KeyCode::Enter => {
                    let Some(f) = found.get(*chosen) else {
                        return Action::Info("nothing to open".into());
                    };
                    let (dir, run) = (f.dir.clone(), f.run);
                    self.browser = None;
                    let id = if run { OPEN_RUN } else { OPEN_SWEEP };
                    return self.on_prompt(id, &dir.to_string_lossy(), wb);
                }
                _ => {}
            }
            return Action::None;
        }
        match key.code {
            KeyCode::Char('b') => {
                let mut roots = vec![wb.out_dir.clone()];
                // The shipped studies: the full one and its d_z 5 slice judged in place.
                if let Some(results) = crate::dataset::bundled(synergy_hands::Hand::default_hand())
                    .parent()
                    .and_then(Path::parent)
                    .map(|root| root.join("docs/results"))
                {
                    roots.push(results.join("study"));
                    roots.push(results.join("study-in-place"));
                }
                let found = browse(&roots);
                let n = found.len();
                self.browser = Some((found, 0));
                return Action::Info(format!(
                    "{n} run and sweep folder(s) found: j/k choose, Enter opens, Esc closes"
                ));
            }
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
            KeyCode::PageDown => self.table.scroll_down_by(self.page.max(1) as u16),
            KeyCode::PageUp => self.table.scroll_up_by(self.page.max(1) as u16),
            KeyCode::Char('g') | KeyCode::Home => self.table.select_first(),
            KeyCode::Char('G') | KeyCode::End => self.table.select_last(),
            KeyCode::Char('m') => {
                return Action::Prompt {
                    id: OPEN_RUN,
                    title: "Open a model folder (run-N-…, or any synergy train --out)".into(),
                    value: format!("{}/", short_path(&wb.out_dir)),
                    paths: true,
                }
            }
            KeyCode::Esc if !self.filter.is_empty() => {
                self.set_filter("");
                return Action::Info("filter cleared: every row shows".into());
            }
            KeyCode::Char('/') => {
                self.filter_before = self.filter.clone();
                return Action::Prompt {
                    id: FILTER,
                    title: "Show rows whose source, hand or model contains (empty: all)".into(),
                    value: self.filter.clone(),
                    paths: false,
                };
            }
            KeyCode::Char('x') => {
                return Action::Prompt {
                    id: EXPORT,
                    title: "Export the table to CSV".into(),
                    value: short_path(&wb.out_dir.join("results.csv")),
                    paths: true,
                }
            }
            KeyCode::Char('o') => {
                let default = crate::dataset::bundled(synergy_hands::Hand::default_hand())
                    .parent()
                    .and_then(Path::parent)
                    .map(|root| root.join("docs/results/study/grid"))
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

    /// A click on a table row selects it.
    pub fn handle_click(&mut self, column: u16, row: u16) -> bool {
        let a = self.table_area;
        // Inside the border, below the header line.
        if column <= a.x
            || column + 1 >= a.x + a.width
            || row < a.y + 2
            || row + 1 >= a.y + a.height
        {
            return false;
        }
        let index = self.table.offset() + usize::from(row - a.y - 2);
        self.table.select(Some(index));
        true
    }

    /// A prompt's answer.
    /// Show the rows whose source, hand or model contains `value` (any case; empty: all), from
    /// the top.
    fn set_filter(&mut self, value: &str) {
        self.filter = value.trim().to_lowercase();
        self.table.select(None);
    }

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
                // Never overwrite: an existing file keeps its content and the export takes the
                // next free name (`out-2.csv`, …), which the status line names.
                match crate::runs::export_without_overwriting(&path, &csv) {
                    Ok(target) => {
                        let note = if target == path {
                            String::new()
                        } else {
                            format!(" ({} exists and was kept)", path.display())
                        };
                        Action::Info(format!(
                            "wrote {} rows to {}{note}",
                            rows.len(),
                            target.display()
                        ))
                    }
                    Err(e) => Action::Error(e),
                }
            }
            OPEN_RUN if value.trim().is_empty() => Action::Info("no folder given".into()),
            OPEN_RUN => {
                // The same folder by another spelling (relative, as Tab completes it, `./`, a
                // symlink) is the same run.
                let same = |a: &std::path::Path, b: &std::path::Path| {
                    a == b
                        || matches!(
                            (std::fs::canonicalize(a), std::fs::canonicalize(b)),
                            (Ok(x), Ok(y)) if x == y
                        )
                };
                if let Some(open) = wb.runs.iter().find(|r| same(&r.dir, &path)) {
                    return Action::Error(format!(
                        "{} is open already, as run {}",
                        path.display(),
                        open.id
                    ));
                }
                // The folder's own number when it has one (run-N-…), else the next free one.
                let id = path
                    .file_name()
                    .and_then(|n| n.to_str())
                    .and_then(crate::tui::workbench::run_number)
                    .unwrap_or_else(|| wb.runs.iter().map(|r| r.id).max().unwrap_or(0) + 1);
                let current = std::sync::Arc::clone(&wb.data.dataset);
                Action::Start {
                    kind: crate::tui::jobs::Kind::Load,
                    label: format!("opening {}", short_path(&path)),
                    work: Box::new(move |tx, _| crate::tui::jobs::open_run(path, id, current, tx)),
                }
            }
            FILTER => {
                self.set_filter(value);
                let cells = Self::cells(wb);
                let shown = self.rows(wb, &cells).len();
                if self.filter.is_empty() {
                    Action::Info(format!("all {shown} rows shown"))
                } else {
                    Action::Info(format!(
                        "{shown} of {} rows contain '{}'",
                        cells.len(),
                        self.filter
                    ))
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
        if let Some((found, chosen)) = &self.browser {
            let rows: Vec<Row> = found
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    Row::new(vec![
                        if x.run { "run" } else { "sweep" }.to_string(),
                        short_path(&x.dir),
                        x.summary.clone(),
                    ])
                    .style(highlight(i == *chosen))
                })
                .collect();
            let mut state = TableState::default().with_selected(Some(*chosen));
            f.render_stateful_widget(
                Table::new(
                    rows,
                    [Constraint::Length(5), Constraint::Percentage(45), Constraint::Min(0)],
                )
                .header(Row::new(vec!["kind", "folder", "summary"]).bold())
                .block(Block::bordered().title(format!(
                    " Runs and sweeps in {} and the shipped study · {} found · Enter opens, Esc closes ",
                    short_path(&wb.out_dir),
                    found.len()
                ))),
                area,
                &mut state,
            );
            return;
        }
        let cells = Self::cells(wb);
        let rows = self.rows(wb, &cells);
        let [top, bottom] =
            Layout::vertical([Constraint::Percentage(55), Constraint::Percentage(45)]).areas(area);
        // Columns whole or not at all: the first four always, then the chosen column, then the
        // others in order while they fit; the title says how many h/l can still reach.
        let inner = usize::from(top.width.saturating_sub(2));
        let mut shown: Vec<usize> = vec![0, 1, 2, 3];
        let mut used: usize = shown.iter().map(|&c| WIDTHS[c] + 1).sum();
        let order = std::iter::once(self.column)
            .chain(4..COLUMNS.len())
            .filter(|c| *c >= 4);
        for c in order {
            if !shown.contains(&c) && used + WIDTHS[c] < inner {
                shown.push(c);
                used += WIDTHS[c] + 1;
            }
        }
        shown.sort_unstable();
        let hidden = COLUMNS.len() - shown.len();
        let header = Row::new(shown.iter().map(|&i| {
            let c = COLUMNS[i];
            let mark = match self.sorted_by {
                Some(s) if s == i && self.descending => "▼",
                Some(s) if s == i => "▲",
                _ => "",
            };
            ratatui::widgets::Cell::from(format!("{c}{mark}")).style(highlight(i == self.column))
        }))
        .bold();
        let body: Vec<Row> = rows
            .iter()
            .map(|r| Row::new(shown.iter().map(|&c| text(r, c))))
            .collect();

        self.table_area = top;
        // Bordered, one header line: what remains is the page.
        self.page = usize::from(top.height.saturating_sub(3));
        // The title's parts, most important first; what does not fit the border is left off.
        // An active filter comes first, so that it shows even at 80 columns.
        let mut parts: Vec<String> = Vec::new();
        if !self.filter.is_empty() {
            parts.push(format!(
                "filter '{}': {} rows (Esc clears)",
                self.filter,
                rows.len()
            ));
        }
        parts.push(match &wb.sweep {
            Some((dir, s)) => format!(
                "{} run(s) · sweep {} ({} cells)",
                wb.runs.len(),
                short_path(dir),
                s.len()
            ),
            None => format!("{} run(s) of this session (o opens a sweep)", wb.runs.len()),
        });
        if let Some(i) = self.table.selected().filter(|_| !rows.is_empty()) {
            parts.push(format!("row {}/{}", i.min(rows.len() - 1) + 1, rows.len()));
        }
        if hidden > 0 {
            parts.push(format!("{hidden} more columns: h/l"));
        }
        parts.push("smoothness: mean degrees".into());
        let mut title = String::new();
        for p in parts {
            let next = if title.is_empty() {
                p
            } else {
                format!("{title} · {p}")
            };
            if next.chars().count() + 2 > inner {
                break;
            }
            title = next;
        }
        let title = format!(" {title} ");
        let widths: Vec<Constraint> = shown
            .iter()
            .map(|&c| Constraint::Length(WIDTHS[c] as u16))
            .collect();
        f.render_stateful_widget(
            Table::new(body, widths)
                .header(header)
                .row_highlight_style(highlight(true))
                .block(Block::bordered().title(title)),
            top,
            &mut self.table,
        );
        let [details, chart] =
            Layout::horizontal([Constraint::Length(58), Constraint::Min(20)]).areas(bottom);
        let selected = self.table.selected().and_then(|i| rows.get(i));
        self.draw_details(f, details, wb, selected);
        self.draw_chart(f, chart, &rows);
    }
}

impl crate::tui::screen::Screen for ResultsScreen {
    fn keys(&self) -> KeyHelp {
        Self::KEYS
    }

    fn handle_key(
        &mut self,
        key: KeyEvent,
        wb: &mut Workbench,
        _job: Option<crate::tui::jobs::Kind>,
    ) -> Action {
        ResultsScreen::handle_key(self, key, wb)
    }

    fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        ResultsScreen::on_prompt(self, id, value, wb)
    }

    fn on_prompt_edit(&mut self, id: u8, value: &str, _wb: &mut Workbench) {
        if id == FILTER {
            self.set_filter(value);
        }
    }

    fn on_prompt_cancel(&mut self, id: u8, _wb: &mut Workbench) {
        if id == FILTER {
            let before = std::mem::take(&mut self.filter_before);
            self.set_filter(&before);
        }
    }

    fn draw(
        &mut self,
        f: &mut Frame,
        area: Rect,
        wb: &mut Workbench,
        _job: Option<&crate::tui::jobs::Job>,
    ) {
        ResultsScreen::draw(self, f, area, wb)
    }
}
