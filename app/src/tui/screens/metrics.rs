//! The Metrics screen: the built-in metric and the plugins found (name, version, file), the
//! libraries that failed to load, the chosen metric's parameters (editable), and its G for the
//! current dataset and d_z with eigenvalues and SPD status.

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Stylize;
use ratatui::text::Line;
use ratatui::widgets::{Block, Paragraph, Row, Table, Wrap};
use ratatui::Frame;

use crate::tui::action::{Action, KeyHelp};
use crate::tui::widgets::{highlight, short_model, short_path};
use crate::tui::workbench::{MetricPreview, Workbench};

const EDIT: u8 = 0;

/// What a preview was made for: metric, d_z, parameter values, dataset file and size.
type PreviewKey = (usize, usize, Vec<(String, f64)>, std::path::PathBuf, usize);

/// Metrics screen state.
#[derive(Default)]
pub struct MetricsScreen {
    param: usize,
    preview: Option<MetricPreview>,
    /// G being computed on its own thread; a newer request replaces it (the old answer is
    /// dropped), so a slow or stuck plugin never holds the screen.
    pending: Option<Pending>,
    preview_of: Option<PreviewKey>,
    /// Why the chosen metric shows no G: its computation was stopped (Esc), with when.
    stopped: Option<String>,
    /// The first failed library shown in its panel (PgDn/PgUp).
    fail_scroll: usize,
}

/// G on its way: where it will arrive, since when, and the flag that stops its worker.
struct Pending {
    rx: std::sync::mpsc::Receiver<MetricPreview>,
    started: std::time::Instant,
    cancel: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl Drop for Pending {
    /// A replaced or abandoned request stops its worker instead of leaving it running.
    fn drop(&mut self) {
        self.cancel
            .store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

impl MetricsScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        (
            "j/k, ↓/↑",
            "choose metric",
            "choose the metric used for training",
        ),
        ("h/l, ←/→", "choose parameter", "choose a parameter"),
        ("Enter, e", "edit parameter", "edit the chosen parameter"),
        (
            "+ / -",
            "latent size",
            "latent size d_z of the preview (shared with Train)",
        ),
        ("r", "reload plugins", "reload the plugins from disk"),
        (
            "PgDn/PgUp",
            "scroll failures",
            "scroll the libraries that failed to load",
        ),
        (
            "Esc",
            "stop G",
            "stop a G being computed (its plugin worker is killed)",
        ),
    ];

    /// Handle a key.
    pub fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench) -> Action {
        let n = wb.metric_names().len();
        let params = wb
            .metric
            .checked_sub(1)
            .map_or(0, |i| wb.discovery.plugins[i].params.len());
        match key.code {
            KeyCode::Char('j') | KeyCode::Down => {
                wb.metric = (wb.metric + 1) % n;
                self.param = 0;
            }
            KeyCode::Char('k') | KeyCode::Up => {
                wb.metric = (wb.metric + n - 1) % n;
                self.param = 0;
            }
            KeyCode::Char('l') | KeyCode::Right if params > 0 => {
                self.param = (self.param + 1) % params
            }
            KeyCode::Char('h') | KeyCode::Left if params > 0 => {
                self.param = (self.param + params - 1) % params
            }
            KeyCode::PageDown => {
                let last = wb.discovery.failures.len().saturating_sub(1);
                self.fail_scroll = (self.fail_scroll + 1).min(last);
            }
            KeyCode::PageUp => self.fail_scroll = self.fail_scroll.saturating_sub(1),
            KeyCode::Char('+' | '=') => wb.dz = (wb.dz + 1).min(9),
            KeyCode::Char('-') => wb.dz = (wb.dz.saturating_sub(1)).max(2),
            KeyCode::Enter | KeyCode::Char('e') => {
                let Some(p) = wb.metric.checked_sub(1) else {
                    return Action::Info("the euclidean metric (G = I) has no parameters".into());
                };
                let Some(spec) = wb.discovery.plugins[p].params.get(self.param) else {
                    return Action::Info(format!(
                        "{} has no parameters",
                        wb.metric_names()[wb.metric]
                    ));
                };
                return Action::Prompt {
                    id: EDIT,
                    title: format!("{} ({} ..= {})", spec.name, spec.min, spec.max),
                    value: wb.params[p][self.param].1.to_string(),
                    paths: false,
                };
            }
            KeyCode::Esc if self.pending.is_some() => {
                let took = self
                    .pending
                    .as_ref()
                    .map_or(0.0, |p| p.started.elapsed().as_secs_f64());
                self.pending = None;
                // The last G shown was another metric's (or other parameters'): it must not
                // stand under this one's name.
                self.preview = None;
                let name = wb
                    .metric_names()
                    .get(wb.metric)
                    .cloned()
                    .unwrap_or_default();
                self.stopped = Some(format!(
                    "no G for {name}: its computation was stopped after {took:.0} s (Esc); \
                     change a parameter, d_z or the metric to compute it again"
                ));
                return Action::Info(format!(
                    "stopped computing G after {took:.0} s (the plugin's worker was killed)"
                ));
            }
            KeyCode::Char('r') if wb.discovering() => {
                return Action::Info(
                    "the plugins are still being described (in worker processes): they are listed when they are"
                        .into(),
                );
            }
            KeyCode::Char('r') => {
                let gone = wb.reload_plugins();
                self.preview_of = None;
                let loaded = format!(
                    "{} plugin(s) loaded, {} failed",
                    wb.discovery.plugins.len(),
                    wb.discovery.failures.len()
                );
                return match gone {
                    Some(why) => Action::Error(format!("{loaded}; {why}")),
                    None => Action::Info(loaded),
                };
            }
            _ => {}
        }
        Action::None
    }

    /// A prompt's answer.
    pub fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        if id != EDIT {
            return Action::None;
        }
        match wb.set_param(self.param, value) {
            Ok(()) => Action::Info("parameter set; G recomputed".into()),
            Err(e) => Action::Error(e),
        }
    }

    fn refresh(&mut self, wb: &mut Workbench) {
        let params = wb
            .metric
            .checked_sub(1)
            .map(|i| wb.params[i].clone())
            .unwrap_or_default();
        let key = (
            wb.metric,
            wb.dz,
            params,
            wb.data.path.clone(),
            wb.data.summary.n,
        );
        if self.preview_of.as_ref() != Some(&key) {
            let request = wb.preview_request();
            let (tx, rx) = std::sync::mpsc::channel();
            let cancel = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
            let flag = cancel.clone();
            let spawned = std::thread::Builder::new()
                .name("metric-preview".into())
                .spawn(move || {
                    let _ = tx.send(request.compute(&flag));
                });
            self.pending = spawned.is_ok().then_some(Pending {
                rx,
                started: std::time::Instant::now(),
                cancel,
            });
            self.preview_of = Some(key);
            self.stopped = None;
        }
        self.take_preview();
    }

    /// Take the computed G if it has arrived.
    fn take_preview(&mut self) {
        if let Some(p) = &self.pending {
            match p.rx.try_recv() {
                Ok(p) => {
                    self.preview = Some(p);
                    self.pending = None;
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
                Err(std::sync::mpsc::TryRecvError::Disconnected) => self.pending = None,
            }
        }
    }

    /// Take a computed G if it has arrived; whether one did (the screen must be redrawn).
    pub fn take_arrived(&mut self) -> bool {
        let waiting = self.pending.is_some();
        self.take_preview();
        waiting && self.pending.is_none()
    }

    /// Whether G is still being computed.
    pub fn computing(&mut self) -> bool {
        self.take_preview();
        self.pending.is_some()
    }

    /// Draw (recomputing G when the metric, its parameters, d_z or the dataset changed).
    pub fn draw(&mut self, f: &mut Frame, area: Rect, wb: &mut Workbench) {
        self.refresh(wb);
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
                .areas(area);
        let failures = wb.discovery.failures.len() as u16;
        let [list, fail] = Layout::vertical([
            Constraint::Min(0),
            Constraint::Length(if failures > 0 {
                (failures * 3 + 2).min(area.height / 2)
            } else {
                0
            }),
        ])
        .areas(left);
        // The chosen metric in full under the list: what it computes and its whole file path.
        let selected_about = match wb.metric.checked_sub(1) {
            None => " built in: G = I, the plain Euclidean latent distance ".to_string(),
            Some(i) => {
                let p = &wb.discovery.plugins[i];
                // A plugin of the same name later in the search path is hidden by this one.
                let hidden: Vec<String> = wb
                    .discovery
                    .shadowed
                    .iter()
                    .filter(|(_, n)| *n == p.name)
                    .map(|(f, _)| short_path(f))
                    .collect();
                let hides = if hidden.is_empty() {
                    String::new()
                } else {
                    format!(" · hides {}", hidden.join(", "))
                };
                format!(
                    " {}: {} · {}{hides} ",
                    p.name,
                    p.description,
                    short_path(&p.path)
                )
            }
        };
        // Names whole (abbreviated: m1-object-spread); the file column goes first when the
        // list is narrow (the selected one's path is in the bottom line anyway).
        let mut entries = vec![(
            "euclidean".to_string(),
            "builtin".to_string(),
            "G = I".to_string(),
        )];
        for p in &wb.discovery.plugins {
            entries.push((
                short_model(&p.name),
                p.version.clone(),
                p.path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            ));
        }
        let inner = usize::from(list.width.saturating_sub(2));
        let longest = entries
            .iter()
            .map(|e| e.0.chars().count())
            .max()
            .unwrap_or(6);
        let name_w = (longest + 1).min(inner.saturating_sub(9)).max(6);
        let file_w = entries
            .iter()
            .map(|e| e.2.chars().count())
            .max()
            .unwrap_or(0);
        let with_file = inner >= name_w + 9 + file_w;
        let discovering = wb.discovering();
        let mut rows: Vec<Row> = entries
            .into_iter()
            .enumerate()
            .map(|(i, (name, version, file))| {
                let cells = if with_file {
                    vec![name, version, file]
                } else {
                    vec![name, version]
                };
                Row::new(cells).style(highlight(i == wb.metric))
            })
            .collect();
        if discovering {
            // Drawn before the plugins are described: say that more are coming.
            rows.push(Row::new(vec!["…".to_string(), "describing the plugins".to_string()]).dim());
        }
        let header = if with_file {
            vec!["metric", "version", "file"]
        } else {
            vec!["metric", "version"]
        };
        f.render_widget(
            Table::new(
                rows,
                [
                    Constraint::Length(name_w as u16),
                    Constraint::Length(8),
                    Constraint::Min(0),
                ],
            )
            .header(Row::new(header).bold())
            .block(
                Block::bordered()
                    .title(if discovering {
                        " Metrics (the highlighted one trains) · describing plugins… "
                    } else {
                        " Metrics (the highlighted one trains) "
                    })
                    .title_bottom(selected_about),
            ),
            list,
        );
        if failures > 0 {
            let all = &wb.discovery.failures;
            let first = self.fail_scroll.min(all.len() - 1);
            let lines: Vec<Line> = all
                .iter()
                .skip(first)
                .map(|e| Line::from(format!("✗ {}: {}", short_path(&e.path), e.summary)))
                .collect();
            // More than one and the panel is cut: say which comes first and how to move.
            let title = if all.len() > 1 && usize::from(failures) * 3 + 2 > usize::from(fail.height)
            {
                format!(
                    " Failed to load: {} of {}, PgDn/PgUp ",
                    first + 1,
                    all.len()
                )
            } else {
                " Libraries that failed to load ".to_string()
            };
            f.render_widget(
                Paragraph::new(lines)
                    .wrap(Wrap { trim: true })
                    .block(Block::bordered().title(title).light_red()),
                fail,
            );
        }

        // Parameters, then G.
        let params: Vec<Row> = match wb.metric.checked_sub(1) {
            None => vec![Row::new(vec![
                "—".to_string(),
                "".into(),
                "G is the identity".into(),
            ])],
            Some(i) => wb.discovery.plugins[i]
                .params
                .iter()
                .zip(&wb.params[i])
                .enumerate()
                .map(|(k, (spec, (_, v)))| {
                    let r = Row::new(vec![
                        spec.name.to_string(),
                        format!("{v}"),
                        format!("{}..={} · {}", spec.min, spec.max, spec.help),
                    ]);
                    r.style(highlight(k == self.param))
                })
                .collect(),
        };
        let prows = params.len() as u16 + 3;
        let [ptable, gview] =
            Layout::vertical([Constraint::Length(prows), Constraint::Min(0)]).areas(right);
        f.render_widget(
            Table::new(
                params,
                [
                    Constraint::Length(12),
                    Constraint::Length(10),
                    Constraint::Min(0),
                ],
            )
            .header(Row::new(vec!["parameter", "value", "range · meaning"]).bold())
            .block(Block::bordered().title(" Parameters (Enter edits) ")),
            ptable,
        );
        let mut lines = Vec::new();
        if let Some(p) = &self.pending {
            lines.push(Line::from(
                format!(
                    "computing G… {:.0} s, Esc to stop",
                    p.started.elapsed().as_secs_f64()
                )
                .yellow(),
            ));
        }
        if let Some(why) = &self.stopped {
            lines.push(Line::from(why.clone().yellow()));
        }
        if let Some(p) = self.preview.as_ref().filter(|_| self.pending.is_none()) {
            match &p.g {
                Ok(g) => {
                    // As many decimals as the width allows, never a wrapped row: at 80×24 a
                    // 9×9 G shows one decimal; narrower still, its eigenvalues stand for it.
                    let inner = usize::from(gview.width.saturating_sub(2));
                    let cell = inner / g.ncols().max(1);
                    let decimals = match cell {
                        9.. => Some(3),
                        7..=8 => Some(2),
                        5..=6 => Some(1),
                        _ => None,
                    };
                    match decimals {
                        Some(d) => {
                            let w = 2 * d + 3; // 9, 7 or 5 columns: a space at least
                            for r in 0..g.nrows() {
                                let cells: String = (0..g.ncols())
                                    .map(|c| format!("{:>w$.d$}", g[(r, c)]))
                                    .collect();
                                lines.push(Line::from(cells));
                            }
                        }
                        None => lines.push(Line::from(
                            format!(
                                "G is {0}×{0}: too wide to print here (widen the terminal); \
                                 its eigenvalues:",
                                g.nrows()
                            )
                            .dark_gray(),
                        )),
                    }
                    let eig: Vec<String> =
                        p.eigenvalues.iter().map(|e| format!("{e:.4}")).collect();
                    lines.push(Line::from(""));
                    lines.push(Line::from(vec![
                        "eigenvalues ".dark_gray(),
                        eig.join("  ").into(),
                    ]));
                    lines.push(match &p.spd {
                        Ok(()) => Line::from("SPD: yes, symmetric positive definite".green()),
                        Err(e) => {
                            // What training does with it, decided as training decides.
                            let then = match crate::model::metric::check_or_project(
                                g.clone(),
                                g.nrows(),
                                false,
                            ) {
                                Ok(_) => {
                                    "training projects it to the nearest SPD matrix".to_string()
                                }
                                Err(why) if why != *e => format!("training refuses it: {why}"),
                                Err(_) => "training refuses it".to_string(),
                            };
                            Line::from(format!("SPD: no, {e}; {then}").light_red())
                        }
                    });
                }
                Err(e) => lines.push(Line::from(format!("the metric failed: {e}").light_red())),
            }
        }
        f.render_widget(
            Paragraph::new(lines)
                .wrap(Wrap { trim: false })
                .block(Block::bordered().title(format!(
                    " G for {} grasps, d_z = {} (+/- change) ",
                    wb.data.summary.n, wb.dz
                ))),
            gview,
        );
    }
}

impl crate::tui::screen::Screen for MetricsScreen {
    fn keys(&self) -> KeyHelp {
        Self::KEYS
    }

    fn handle_key(
        &mut self,
        key: KeyEvent,
        wb: &mut Workbench,
        _job: Option<crate::tui::jobs::Kind>,
    ) -> Action {
        MetricsScreen::handle_key(self, key, wb)
    }

    fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        MetricsScreen::on_prompt(self, id, value, wb)
    }

    fn draw(
        &mut self,
        f: &mut Frame,
        area: Rect,
        wb: &mut Workbench,
        _job: Option<&crate::tui::jobs::Job>,
    ) {
        MetricsScreen::draw(self, f, area, wb)
    }
}
