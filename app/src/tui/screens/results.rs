//! The Results screen: reconstruction and smoothness of every run of the session and of an
//! opened sweep, sortable by any column, with a chart of one column against d_z (a line per
//! model and hand), and export to CSV.

use std::path::{Path, PathBuf};

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Style, Stylize};
use ratatui::symbols::Marker;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Row, Table, TableState};
use ratatui::Frame;

use crate::eval::paths::Algorithm;
use crate::sweep::CellResult;
use crate::tui::action::{Action, KeyHelp};
use crate::tui::widgets::{
    colour, draw_legend, highlight, short_model, short_path, split_for_legend,
};
use crate::tui::workbench::Workbench;

const EXPORT: u8 = 0;
const OPEN_SWEEP: u8 = 1;
const FILTER: u8 = 2;
const OPEN_RUN: u8 = 3;

/// Column headers; from index 3 on, the columns are numbers that can be charted.
const COLUMNS: [&str; 14] = [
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
const FIRST_VALUE: usize = 5;
/// Each column's width: its longest header or value (`m3-nearest-neighbour`, `99.9 collapsed`).
const WIDTHS: [usize; 14] = [6, 6, 20, 4, 6, 7, 8, 9, 7, 7, 8, 6, 9, 14];

/// Results screen state.
#[derive(Default)]
pub struct ResultsScreen {
    column: usize,
    descending: bool,
    sorted_by: Option<usize>,
    table: TableState,
    /// Rows shown only when their source, hand or model contains this (lower case).
    filter: String,
    /// Table rows visible at the last draw, for paging.
    page: usize,
    /// Where the table was drawn, for clicks.
    table_area: Rect,
    /// The run browser, when open (`b`): what it found, and the chosen entry.
    browser: Option<(Vec<Found>, usize)>,
}

/// A folder the run browser found.
struct Found {
    dir: PathBuf,
    /// A model folder (`manifest.json`), else a sweep (`results.json`).
    run: bool,
    /// One line from its manifest or results.
    summary: String,
}

/// Model and sweep folders directly under `roots` (and the roots themselves), newest first,
/// each with a summary line read from its manifest or its results; unreadable ones say why.
fn browse(roots: &[PathBuf]) -> Vec<Found> {
    let mut dirs: Vec<(std::time::SystemTime, PathBuf)> = Vec::new();
    for root in roots {
        let children = std::fs::read_dir(root)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path());
        for d in std::iter::once(root.clone()).chain(children) {
            if d.join("manifest.json").is_file() || d.join("results.json").is_file() {
                let when = std::fs::metadata(&d)
                    .and_then(|m| m.modified())
                    .unwrap_or(std::time::UNIX_EPOCH);
                if !dirs.iter().any(|(_, x)| *x == d) {
                    dirs.push((when, d));
                }
            }
        }
    }
    dirs.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    dirs.into_iter()
        .map(|(_, dir)| {
            let run = dir.join("manifest.json").is_file();
            let summary = if run {
                std::fs::read_to_string(dir.join("manifest.json"))
                    .map_err(|e| e.to_string())
                    .and_then(|t| {
                        serde_json::from_str::<crate::model::checkpoint::Manifest>(&t)
                            .map_err(|e| format!("not a model manifest: {e}"))
                    })
                    .map_or_else(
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
                    )
            } else {
                crate::sweep::read_results(&dir).map_or_else(
                    |e| format!("unreadable: {e}"),
                    |r| format!("sweep of {} cells", r.len()),
                )
            };
            Found { dir, run, summary }
        })
        .collect()
}

/// One table row: where it came from and its numbers.
struct ResultRow<'a> {
    source: String,
    /// The session run it shows (index into `Workbench::runs`), for sweep cells `None`.
    run: Option<usize>,
    cell: &'a CellResult,
}

fn value(r: &CellResult, column: usize) -> Option<f64> {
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

fn text(r: &ResultRow<'_>, column: usize) -> String {
    match column {
        0 => r.source.clone(),
        1 => r.cell.cell.hand.clone(),
        2 => short_model(r.cell.cell.model.id()),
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

impl ResultsScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        (
            "h/l, ←/→",
            "choose a column (the chart shows it against d_z)",
        ),
        ("s", "sort by the chosen column (again: reverse)"),
        ("j/k, ↓/↑", "move in the table"),
        ("PgDn/PgUp", "a page down or up"),
        ("g/G, Home/End", "the first or last row"),
        (
            "/",
            "filter rows by source, hand or model (empty: all rows)",
        ),
        ("o", "open a sweep's results folder"),
        (
            "m",
            "open a model folder of an earlier session (run-N-…) as a run",
        ),
        (
            "b",
            "browse the runs and sweeps in --out and the shipped study (Enter opens)",
        ),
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
        if let Some((_, sweep)) = &wb.sweep {
            cells.extend(sweep.iter().cloned());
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
                if let Some(study) = crate::dataset::bundled(synergy_hands::HandKind::ICub)
                    .parent()
                    .and_then(Path::parent)
                    .map(|root| root.join("docs/results/study"))
                {
                    roots.push(study);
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
            KeyCode::Char('/') => {
                return Action::Prompt {
                    id: FILTER,
                    title: "Show rows whose source, hand or model contains (empty: all)".into(),
                    value: self.filter.clone(),
                    paths: false,
                }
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
                let default = crate::dataset::bundled(synergy_hands::HandKind::ICub)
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
                // Never overwrite: an existing file keeps its content and the export takes the
                // next free name (`out-2.csv`, …), which the status line names.
                let target = free_name(&path);
                let note = if target == path {
                    String::new()
                } else {
                    format!(" ({} exists and was kept)", path.display())
                };
                match crate::dataset::write_atomically(&target, csv.as_bytes()) {
                    Ok(()) => Action::Info(format!(
                        "wrote {} rows to {}{note}",
                        rows.len(),
                        target.display()
                    )),
                    Err(e) => Action::Error(format!("cannot write {}: {e}", target.display())),
                }
            }
            OPEN_RUN if value.trim().is_empty() => Action::Info("no folder given".into()),
            OPEN_RUN => {
                if let Some(open) = wb.runs.iter().find(|r| r.dir == path) {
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
                self.filter = value.trim().to_lowercase();
                self.table.select(None);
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
        let mut parts = vec![match &wb.sweep {
            Some((dir, s)) => format!(
                "{} run(s) · sweep {} ({} cells)",
                wb.runs.len(),
                short_path(dir),
                s.len()
            ),
            None => format!("{} run(s) of this session (o opens a sweep)", wb.runs.len()),
        }];
        if let Some(i) = self.table.selected().filter(|_| !rows.is_empty()) {
            parts.push(format!("row {}/{}", i.min(rows.len() - 1) + 1, rows.len()));
        }
        if !self.filter.is_empty() {
            parts.push(format!(
                "{} rows with '{}' (/ changes)",
                rows.len(),
                self.filter
            ));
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

    /// The selected row in full: a run's statistics per algorithm, or a sweep cell's record.
    fn draw_details(&self, f: &mut Frame, area: Rect, wb: &Workbench, row: Option<&ResultRow<'_>>) {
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

/// `path` if it is free, else the first free `stem-N.ext` beside it.
fn free_name(path: &std::path::Path) -> PathBuf {
    if !path.exists() {
        return path.to_path_buf();
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    (2..)
        .map(|k| path.with_file_name(format!("{stem}-{k}{ext}")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| path.to_path_buf())
}
