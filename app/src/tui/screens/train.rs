//! The Train screen: a form of the training settings, start and cancel, a live chart of every
//! loss term, a progress gauge with the time left, and the finished runs.

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Style, Stylize};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, Gauge, GraphType, Paragraph, Row, Table};
use ratatui::Frame;

use crate::model::fit::ModelKind;
use crate::model::train::{TrainConfig, TrainEvent};
use crate::model::LossWeights;
use crate::tui::action::{Action, KeyHelp};
use crate::tui::jobs::{self, Job, Kind, TrainRequest};
use crate::tui::widgets::{colour, highlight, short_path};
use crate::tui::workbench::Workbench;

const FIELDS: [&str; 9] = [
    "model", "d_z", "epochs", "w_KL", "w_Dz", "w_Cz", "hidden", "lr", "seed",
];
/// What each setting takes: shown in its prompt while editing, and in the refusal.
const EXPECTED: [&str; 9] = [
    "cvae or pca",
    "a latent size in 1..=64",
    "a number of epochs from 1 to 1000000",
    "a finite weight >= 0",
    "a finite weight >= 0",
    "a finite weight >= 0",
    "comma-separated positive widths, like 64,64",
    "a positive learning rate",
    "a whole number >= 0",
];
const TERMS: [&str; 5] = ["MSE", "KL", "D_z", "C_z", "total"];

/// Train screen state.
pub struct TrainScreen {
    kind: ModelKind,
    config: TrainConfig,
    field: usize,
    /// Per term, (epoch, log10 value).
    series: [Vec<(f64, f64)>; 5],
    last: Option<crate::model::train::EpochReport>,
    result: Option<String>,
}

impl Default for TrainScreen {
    fn default() -> Self {
        Self {
            kind: ModelKind::Cvae,
            config: TrainConfig {
                epochs: 500,
                weights: LossWeights {
                    kl: 1e-3,
                    dz: 1.0,
                    cz: 1.0,
                },
                ..TrainConfig::default()
            },
            field: 0,
            series: Default::default(),
            last: None,
            result: None,
        }
    }
}

impl TrainScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        ("j/k, ↓/↑", "choose setting", "choose a setting"),
        (
            "Enter, e",
            "edit setting",
            "edit it (model: toggles CVAE / PCA)",
        ),
        (
            "s",
            "start training",
            "start training with the metric chosen on Metrics",
        ),
        ("c", "cancel training", "cancel the running training"),
    ];

    fn value(&self, k: usize, wb: &Workbench) -> String {
        let c = &self.config;
        match k {
            0 => match self.kind {
                ModelKind::Cvae => "CVAE".into(),
                ModelKind::Pca => "PCA".into(),
            },
            1 => wb.dz.to_string(),
            2 => c.epochs.to_string(),
            3 => c.weights.kl.to_string(),
            4 => c.weights.dz.to_string(),
            5 => c.weights.cz.to_string(),
            6 => c
                .hidden
                .iter()
                .map(|h| h.to_string())
                .collect::<Vec<_>>()
                .join(","),
            7 => c.lr.to_string(),
            _ => c.seed.to_string(),
        }
    }

    /// Handle a key.
    pub fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench, job: Option<Kind>) -> Action {
        match key.code {
            KeyCode::Char('j') | KeyCode::Down => self.field = (self.field + 1) % FIELDS.len(),
            KeyCode::Char('k') | KeyCode::Up => {
                self.field = (self.field + FIELDS.len() - 1) % FIELDS.len()
            }
            KeyCode::Enter | KeyCode::Char('e') if self.field == 0 => {
                self.kind = match self.kind {
                    ModelKind::Cvae => ModelKind::Pca,
                    ModelKind::Pca => ModelKind::Cvae,
                }
            }
            KeyCode::Enter | KeyCode::Char('e') => {
                return Action::Prompt {
                    id: self.field as u8,
                    title: format!("{}: {}", FIELDS[self.field], EXPECTED[self.field]),
                    value: self.value(self.field, wb),
                    paths: false,
                }
            }
            KeyCode::Char('s') if job.is_some() => {
                return Action::Error(
                    "a job is running: wait for it or cancel it (c) before training".into(),
                )
            }
            KeyCode::Char('s') => return self.start(wb),
            KeyCode::Char('c') => {
                return if job == Some(Kind::Train) {
                    Action::Cancel
                } else {
                    Action::Info("no training is running".into())
                }
            }
            _ => {}
        }
        Action::None
    }

    /// A prompt's answer: the field `id`'s new value.
    pub fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        let v = value.trim();
        let name = FIELDS.get(id as usize).copied().unwrap_or("?");
        let bad = |what: &str| Action::Error(format!("{name}: '{v}' is not {what}"));
        let c = &mut self.config;
        let float = |v: &str| v.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0);
        match id {
            1 => match v.parse::<usize>() {
                Ok(n) if (1..=64).contains(&n) => wb.dz = n,
                _ => return bad(EXPECTED[1]),
            },
            2 => match v.parse::<usize>() {
                Ok(n) if (1..=crate::model::train::MAX_EPOCHS).contains(&n) => c.epochs = n,
                _ => return bad(EXPECTED[2]),
            },
            3..=5 => match float(v) {
                Some(x) => match id {
                    3 => c.weights.kl = x,
                    4 => c.weights.dz = x,
                    _ => c.weights.cz = x,
                },
                None => return bad(EXPECTED[3]),
            },
            6 => match v
                .split(',')
                .map(|s| s.trim().parse::<usize>())
                .collect::<Result<Vec<_>, _>>()
            {
                Ok(h) if !h.is_empty() && !h.contains(&0) => c.hidden = h,
                _ => return bad(EXPECTED[6]),
            },
            7 => match v.parse::<f64>() {
                Ok(x) if x > 0.0 && x.is_finite() => c.lr = x,
                _ => return bad(EXPECTED[7]),
            },
            8 => match v.parse::<u64>() {
                Ok(s) => c.seed = s,
                Err(_) => return bad(EXPECTED[8]),
            },
            _ => {}
        }
        Action::Info(format!("{name} = {v}"))
    }

    fn start(&mut self, wb: &mut Workbench) -> Action {
        let mut config = self.config.clone();
        config.dz = wb.dz;
        if let Err(e) = config.check() {
            return Action::Error(e);
        }
        let metric = match wb.metric_object() {
            Ok(m) => m,
            Err(e) => return Action::Error(e),
        };
        let name = match self.kind {
            ModelKind::Pca => "pca".to_string(),
            ModelKind::Cvae => metric.name(),
        };
        // One run number per output folder, never reused across sessions: after the highest
        // `run-N-…` already there (and this session's), so the number on screen is the folder's.
        let id = crate::runs::next_run_number(&wb.out_dir, wb.runs.iter().map(|r| r.id));
        let dir = wb.out_dir.join(format!("run-{id}-{name}-dz{}", config.dz));
        let label = format!("training run {id} ({name}, d_z = {})", config.dz);
        self.series = Default::default();
        self.last = None;
        self.result = None;
        let req = TrainRequest {
            id,
            data: wb.data.dataset.clone(),
            file: wb.data.path.clone(),
            kind: self.kind,
            config,
            metric,
            dir,
        };
        Action::Start {
            kind: Kind::Train,
            label,
            work: Box::new(move |tx, stop| jobs::train(req, tx, stop)),
        }
    }

    /// A training event from the running job.
    pub fn on_event(&mut self, e: TrainEvent) {
        if let TrainEvent::Epoch(r) = e {
            let t = &r.terms;
            let x = r.epoch as f64;
            for (k, v) in [Some(t.mse), Some(t.kl), t.dz, t.cz, Some(t.total)]
                .into_iter()
                .enumerate()
            {
                if let Some(v) = v.filter(|v| *v > 0.0 && v.is_finite()) {
                    self.series[k].push((x, v.log10()));
                }
            }
            self.last = Some(r);
        }
    }

    /// The job failed or was cancelled.
    pub fn on_failed(&mut self, e: &str) {
        self.result = Some(format!("stopped: {e}"));
    }

    /// The job finished and its run was added.
    pub fn on_finished(&mut self) {
        self.result = Some("finished: see the run below and the Results screen".into());
    }

    /// Draw.
    pub fn draw(&self, f: &mut Frame, area: Rect, wb: &Workbench, job: Option<&Job>) {
        let [left, right] =
            Layout::horizontal([Constraint::Length(34), Constraint::Min(0)]).areas(area);
        let [form, runs] = Layout::vertical([
            Constraint::Length(FIELDS.len() as u16 + 3),
            Constraint::Min(0),
        ])
        .areas(left);
        // PCA reads only the model and d_z: the other settings are dimmed and say so in words
        // (dimming alone is lost without colour).
        let pca = self.kind == ModelKind::Pca;
        let mut rows: Vec<Row> = FIELDS
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let unused = pca && k >= 2;
                let value = if unused {
                    format!("{} (unused)", self.value(k, wb))
                } else {
                    self.value(k, wb)
                };
                let row = Row::new(vec![name.to_string(), value]);
                if unused && k != self.field {
                    row.dark_gray()
                } else {
                    row.style(highlight(k == self.field))
                }
            })
            .collect();
        let metric = wb.metric_names()[wb.metric].clone();
        rows.push(
            Row::new(vec![
                "metric".to_string(),
                if pca {
                    format!("{metric} (unused)")
                } else {
                    metric
                },
            ])
            .dark_gray(),
        );
        f.render_widget(
            Table::new(rows, [Constraint::Length(8), Constraint::Min(0)])
                .block(Block::bordered().title(" Settings (s starts) ")),
            form,
        );
        let run_rows: Vec<Row> = wb
            .runs
            .iter()
            .rev()
            .map(|r| {
                Row::new(vec![
                    r.id.to_string(),
                    r.model_label(),
                    r.config.dz.to_string(),
                    format!("{:.1}", r.evaluation.reconstruction.mse_deg2),
                ])
            })
            .collect();
        f.render_widget(
            Table::new(
                run_rows,
                [
                    Constraint::Length(3),
                    Constraint::Min(8),
                    Constraint::Length(3),
                    Constraint::Length(7),
                ],
            )
            .header(Row::new(vec!["#", "model", "d_z", "MSE°²"]).bold())
            .block(Block::bordered().title(" Finished runs ")),
            runs,
        );

        let [chart, gauge, info] = Layout::vertical([
            Constraint::Min(6),
            Constraint::Length(3),
            Constraint::Length(3),
        ])
        .areas(right);
        self.draw_chart(f, chart);
        let training = job.filter(|j| j.kind == Kind::Train);
        let (ratio, label) = match (&self.last, training) {
            (Some(r), Some(j)) if j.phase.starts_with("training") || j.phase.is_empty() => (
                r.epoch as f64 / r.epochs.max(1) as f64,
                format!(
                    "epoch {}/{} · {:.1} s elapsed · ETA {:.1} s",
                    r.epoch,
                    r.epochs,
                    r.elapsed.as_secs_f64(),
                    r.eta().as_secs_f64()
                ),
            ),
            (_, Some(j)) => (
                self.last
                    .as_ref()
                    .map_or(0.0, |r| r.epoch as f64 / r.epochs.max(1) as f64),
                format!("{} · {:.1} s", j.phase, j.elapsed().as_secs_f64()),
            ),
            (Some(r), None) => (
                r.epoch as f64 / r.epochs.max(1) as f64,
                format!(
                    "epoch {}/{} · {:.1} s",
                    r.epoch,
                    r.epochs,
                    r.elapsed.as_secs_f64()
                ),
            ),
            (None, None) => (0.0, "idle: s starts training".into()),
        };
        f.render_widget(
            Gauge::default()
                .ratio(ratio.clamp(0.0, 1.0))
                .label(label)
                .gauge_style(Style::default().fg(ratatui::style::Color::Green))
                .block(Block::bordered().title(" Progress ")),
            gauge,
        );
        let mut lines = Vec::new();
        if let Some(r) = &self.last {
            // The term names in their series' colours: the chart's legend on small screens.
            let t = &r.terms;
            let values = [Some(t.mse), Some(t.kl), t.dz, t.cz, Some(t.total)];
            let mut spans = Vec::new();
            for (k, v) in values.iter().enumerate() {
                spans.push(Span::styled(
                    TERMS[k],
                    Style::default().fg(colour(k)).bold(),
                ));
                spans.push(Span::from(format!(
                    " {}  ",
                    v.map_or("—".into(), |v| format!("{v:.5}"))
                )));
            }
            lines.push(Line::from(spans));
        }
        if let Some(m) = &self.result {
            lines.push(Line::from(m.clone().bold()));
        } else if training.is_none() {
            lines.push(Line::from(format!(
                "runs are saved under {}",
                short_path(&wb.out_dir)
            )));
        }
        f.render_widget(Paragraph::new(lines), info);
    }

    fn draw_chart(&self, f: &mut Frame, area: Rect) {
        // At most two points per braille column: the chart's cost stays flat however long
        // the training runs.
        let cap = (area.width as usize * 2).max(16);
        let thinned: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|s| {
                let stride = s.len().div_ceil(cap).max(1);
                let mut v: Vec<(f64, f64)> = s.iter().step_by(stride).copied().collect();
                if let Some(last) = s.last() {
                    if v.last() != Some(last) {
                        v.push(*last);
                    }
                }
                v
            })
            .collect();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, y) in thinned.iter().flatten() {
            lo = lo.min(*y);
            hi = hi.max(*y);
        }
        if !lo.is_finite() {
            (lo, hi) = (-3.0, 0.0);
        }
        let (lo, hi) = (lo.floor(), hi.ceil().max(lo.floor() + 1.0));
        let epochs = self.last.as_ref().map_or(1, |r| r.epochs) as f64;
        let datasets: Vec<Dataset> = thinned
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.is_empty())
            .map(|(k, s)| {
                Dataset::default()
                    .name(TERMS[k])
                    .marker(crate::tui::widgets::plot_marker())
                    .graph_type(GraphType::Line)
                    .style(Style::default().fg(colour(k)))
                    .data(s)
            })
            .collect();
        let ylabels: Vec<String> = [lo, (lo + hi) / 2.0, hi]
            .iter()
            .map(|e| format!("1e{}", *e as i64))
            .collect();
        f.render_widget(
            Chart::new(datasets)
                .block(Block::bordered().title(" Loss terms per epoch (log scale) "))
                .x_axis(
                    Axis::default()
                        .bounds([1.0, epochs.max(2.0)])
                        .labels(vec!["1".to_string(), format!("{epochs:.0}")]),
                )
                .y_axis(Axis::default().bounds([lo, hi]).labels(ylabels)),
            area,
        );
    }
}

impl crate::tui::screen::Screen for TrainScreen {
    fn keys(&self) -> KeyHelp {
        Self::KEYS
    }

    fn handle_key(
        &mut self,
        key: KeyEvent,
        wb: &mut Workbench,
        job: Option<crate::tui::jobs::Kind>,
    ) -> Action {
        TrainScreen::handle_key(self, key, wb, job)
    }

    fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        TrainScreen::on_prompt(self, id, value, wb)
    }

    fn draw(
        &mut self,
        f: &mut Frame,
        area: Rect,
        wb: &mut Workbench,
        job: Option<&crate::tui::jobs::Job>,
    ) {
        TrainScreen::draw(self, f, area, wb, job)
    }
}
