//! The application: the tab bar, the status line, popups (help, prompt, confirm), global keys,
//! and the one background job. Screens get keys and draw; what they ask for comes back as an
//! [`Action`] that the app carries out.

use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style, Stylize};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Tabs, Wrap};
use ratatui::Frame;

pub use super::action::{Action, KeyHelp, Work};
use super::jobs::{Job, Kind, Message, Output};
use super::keys::is_interrupt;
use super::screen::Screen;
use super::screens::{
    dataset::DatasetScreen, latent::LatentScreen, metrics::MetricsScreen, regrasp::RegraspScreen,
    results::ResultsScreen, train::TrainScreen,
};
use super::widgets::{centred, wrap_words, InputResult, TextInput};
use super::workbench::Workbench;

/// The screens, in tab order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tab {
    /// The dataset.
    Dataset,
    /// Metric plugins and G.
    Metrics,
    /// Training.
    Train,
    /// Result tables.
    Results,
    /// Latent codes and paths.
    Latent,
    /// Regrasp simulation and rendering.
    Regrasp,
}

/// The tab whose title is drawn at `column` of the tab bar (ratatui's `Tabs`: a space either
/// side of each "N Title", a one-column divider between).
fn tab_at(column: u16) -> Option<Tab> {
    let mut x = 0u16;
    for (i, t) in Tab::ALL.iter().enumerate() {
        let width = format!("{} {}", i + 1, t.title()).chars().count() as u16 + 2;
        if column < x + width {
            return Some(*t);
        }
        x += width + 1;
        if column < x {
            return None; // the divider
        }
    }
    None
}

impl Tab {
    /// Every tab, in order.
    pub const ALL: [Tab; 6] = [
        Tab::Dataset,
        Tab::Metrics,
        Tab::Train,
        Tab::Results,
        Tab::Latent,
        Tab::Regrasp,
    ];

    /// The tab's title.
    pub fn title(self) -> &'static str {
        match self {
            Tab::Dataset => "Dataset",
            Tab::Metrics => "Metrics",
            Tab::Train => "Train",
            Tab::Results => "Results",
            Tab::Latent => "Latent",
            Tab::Regrasp => "Regrasp",
        }
    }

    fn index(self) -> usize {
        Tab::ALL.iter().position(|t| *t == self).unwrap_or(0)
    }
}

const GLOBAL_KEYS: KeyHelp = &[
    ("1..6, Tab, S-Tab", "switch screen", "switch screen"),
    ("?", "help", "this help (Esc closes)"),
    ("q", "quit", "quit (asks when a job runs)"),
    ("Ctrl-C", "quit now", "quit now, cancelling any job"),
    ("c", "stop job", "stop the running job, from any screen"),
    (
        "Esc",
        "stop loading",
        "stop loading a dataset (the one in use stays)",
    ),
];

enum Popup {
    Help,
    ConfirmQuit,
    Prompt {
        id: u8,
        title: String,
        input: TextInput,
    },
}

/// How a status message looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Level {
    Info,
    /// A job the user stopped: not an error.
    Cancelled,
    Error,
}

/// The workbench application.
pub struct App {
    /// The shared state.
    pub wb: Workbench,
    tab: Tab,
    dataset: DatasetScreen,
    metrics: MetricsScreen,
    train: TrainScreen,
    results: ResultsScreen,
    latent: LatentScreen,
    regrasp: RegraspScreen,
    popup: Option<Popup>,
    /// The help overlay's first line shown, and the largest useful one at the last draw.
    help_scroll: (usize, usize),
    status: Option<(Level, String)>,
    job: Option<Job>,
    quit: bool,
    /// Quit by Ctrl-C (the process exits 130).
    interrupted: bool,
}

impl App {
    /// Whether the session ended by Ctrl-C.
    pub fn interrupted(&self) -> bool {
        self.interrupted
    }

    /// The app on a workbench, showing the Dataset screen.
    pub fn new(mut wb: Workbench) -> Self {
        let status = match wb.notice.take() {
            Some(n) => (Level::Error, n),
            None => (
                Level::Info,
                "Welcome: ? lists the keys of each screen, 1..6 switch screens".into(),
            ),
        };
        Self {
            wb,
            tab: Tab::Dataset,
            dataset: DatasetScreen::default(),
            metrics: MetricsScreen::default(),
            train: TrainScreen::default(),
            results: ResultsScreen::default(),
            latent: LatentScreen::default(),
            regrasp: RegraspScreen::default(),
            popup: None,
            help_scroll: (0, 0),
            status: Some(status),
            job: None,
            quit: false,
            interrupted: false,
        }
    }

    /// Whether the user asked to quit.
    pub fn should_quit(&self) -> bool {
        self.quit
    }

    /// Whether anything is still being worked on: the job, or G for the Metrics screen.
    pub fn busy(&mut self) -> bool {
        self.job.is_some() || self.metrics.computing() || self.wb.discovering()
    }

    /// Whether the plugins are still being described (the session opened without them).
    pub fn plugins_pending(&self) -> bool {
        self.wb.discovering()
    }

    /// Ask the job, if any, to stop (the process may exit before it notices).
    pub fn shutdown(&mut self) {
        if let Some(job) = &self.job {
            job.cancel();
        }
    }

    /// Handle a mouse event: a click on a tab's title opens it; the wheel moves in the
    /// screen's list as ↓/↑ do. Ignored while a popup is open (its keys stay the keyboard's).
    pub fn handle_mouse(&mut self, event: MouseEvent) {
        if self.popup.is_some() {
            return;
        }
        let (column, row) = (event.column, event.row);
        match event.kind {
            // The wheel scrolls the list under the pointer where a screen has several.
            MouseEventKind::ScrollDown | MouseEventKind::ScrollUp => {
                let down = event.kind == MouseEventKind::ScrollDown;
                let handled =
                    self.tab == Tab::Dataset && self.dataset.handle_wheel(column, row, down);
                if !handled {
                    self.handle_key(KeyEvent::from(if down {
                        KeyCode::Down
                    } else {
                        KeyCode::Up
                    }));
                }
            }
            MouseEventKind::Down(MouseButton::Left) if row == 0 => {
                if let Some(tab) = tab_at(column) {
                    self.switch_to(tab);
                }
            }
            MouseEventKind::Down(MouseButton::Left) if self.tab == Tab::Results => {
                self.results.handle_click(column, row);
            }
            _ => {}
        }
    }

    /// Handle a key press.
    pub fn handle_key(&mut self, key: KeyEvent) {
        if is_interrupt(&key) {
            self.shutdown();
            self.quit = true;
            self.interrupted = true;
            return;
        }
        if let Some(popup) = self.popup.take() {
            self.popup_key(popup, key);
            return;
        }
        match key.code {
            // A dataset still loading is abandoned at once (its thread finishes reading, at
            // most the 1 GiB a dataset may be, and its result is dropped).
            KeyCode::Esc if self.job.as_ref().is_some_and(|j| j.kind == Kind::Load) => {
                let label = self.job.take().map(|j| j.label).unwrap_or_default();
                self.info(format!("stopped {label}; the dataset in use is unchanged"));
                return;
            }
            // Stop the running job from any screen: a training stops at the end of its epoch
            // (its partial run is not saved), a render at its next frame (its frames are
            // written whole or not at all, so nothing is written), a sampling at its next hold
            // test (nothing is kept); a load or a simulation is
            // abandoned at once (its thread finishes on its own and the result is dropped).
            KeyCode::Char('c') if key.modifiers.is_empty() && self.job.is_some() => {
                match self.job.as_ref().map(|j| j.kind) {
                    Some(Kind::Train | Kind::Render | Kind::Sample) => self.apply(Action::Cancel),
                    _ => {
                        let label = self.job.take().map(|j| j.label).unwrap_or_default();
                        self.status = Some((Level::Cancelled, format!("{label} stopped")));
                    }
                }
                return;
            }
            KeyCode::Char('q') => {
                if self.job.is_some() {
                    self.popup = Some(Popup::ConfirmQuit);
                } else {
                    self.quit = true;
                }
                return;
            }
            KeyCode::Char('?') => {
                self.popup = Some(Popup::Help);
                self.help_scroll.0 = 0;
                return;
            }
            KeyCode::Tab => {
                self.switch_to(Tab::ALL[(self.tab.index() + 1) % Tab::ALL.len()]);
                return;
            }
            KeyCode::BackTab => {
                self.switch_to(Tab::ALL[(self.tab.index() + Tab::ALL.len() - 1) % Tab::ALL.len()]);
                return;
            }
            KeyCode::Char(c @ '1'..='6') if key.modifiers == KeyModifiers::NONE => {
                self.switch_to(Tab::ALL[(c as u8 - b'1') as usize]);
                return;
            }
            _ => {}
        }
        let job = self.job.as_ref().map(|j| j.kind);
        let (screen, wb, _) = self.current();
        let action = screen.handle_key(key, wb, job);
        self.apply(action);
    }

    fn popup_key(&mut self, popup: Popup, key: KeyEvent) {
        match popup {
            Popup::Help => {
                // The overlay scrolls when it is taller than the screen (80×24); any other key
                // but these closes it.
                let (at, max) = self.help_scroll;
                let to = match key.code {
                    KeyCode::Char('j') | KeyCode::Down => Some(at + 1),
                    KeyCode::Char('k') | KeyCode::Up => Some(at.saturating_sub(1)),
                    KeyCode::PageDown | KeyCode::Char(' ') => Some(at + 10),
                    KeyCode::PageUp => Some(at.saturating_sub(10)),
                    KeyCode::Char('g') | KeyCode::Home => Some(0),
                    KeyCode::Char('G') | KeyCode::End => Some(max),
                    _ => None,
                };
                if let Some(to) = to {
                    self.help_scroll.0 = to.min(max);
                    self.popup = Some(Popup::Help);
                } else if !matches!(
                    key.code,
                    KeyCode::Esc | KeyCode::Char('?' | 'q') | KeyCode::Enter
                ) {
                    self.popup = Some(Popup::Help);
                }
            }
            Popup::ConfirmQuit => match key.code {
                KeyCode::Char('y' | 'Y') => {
                    self.shutdown();
                    self.quit = true;
                }
                KeyCode::Char('n' | 'N') | KeyCode::Esc => {}
                _ => self.popup = Some(Popup::ConfirmQuit),
            },
            Popup::Prompt {
                id,
                title,
                mut input,
            } => match input.handle(key) {
                InputResult::Editing => {
                    let value = input.submitted();
                    let (screen, wb, _) = self.current();
                    screen.on_prompt_edit(id, &value, wb);
                    self.popup = Some(Popup::Prompt { id, title, input });
                }
                InputResult::Cancel => {
                    let (screen, wb, _) = self.current();
                    screen.on_prompt_cancel(id, wb);
                    self.info("cancelled");
                }
                InputResult::Submit => {
                    let value = input.submitted();
                    let (screen, wb, _) = self.current();
                    let action = screen.on_prompt(id, &value, wb);
                    // A refused value keeps the prompt open with the text, to be mended; the
                    // reason shows in the status line below it (Esc gives up).
                    if let Action::Error(e) = action {
                        self.error(e);
                        self.popup = Some(Popup::Prompt { id, title, input });
                        return;
                    }
                    self.apply(action);
                }
            },
        }
    }

    /// Show another screen. A note about the last screen ("start: grasp 22; now choose the
    /// goal") does not follow to the next; errors, stops and warnings stay until replaced.
    fn switch_to(&mut self, tab: Tab) {
        if tab != self.tab && matches!(self.status, Some((Level::Info, _))) {
            self.status = None;
        }
        self.tab = tab;
    }

    fn info(&mut self, text: impl Into<String>) {
        self.status = Some((Level::Info, text.into()));
    }

    fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        crate::log::write(&format!("tui: {text}"));
        self.status = Some((Level::Error, text));
    }

    fn apply(&mut self, action: Action) {
        match action {
            Action::None => {}
            Action::Info(t) => self.info(t),
            Action::Error(t) => self.error(t),
            Action::Prompt {
                id,
                title,
                value,
                paths,
            } => {
                self.popup = Some(Popup::Prompt {
                    id,
                    title,
                    input: TextInput::new(&value, paths),
                })
            }
            Action::Start { kind, label, work } => {
                if let Some(j) = &self.job {
                    self.error(format!(
                        "a job is running ({}): wait for it or cancel it first",
                        j.label
                    ));
                    return;
                }
                self.info(format!("started: {label}"));
                self.job = Some(Job::spawn(kind, label, work));
            }
            Action::Cancel => match &self.job {
                Some(j) => {
                    j.cancel();
                    self.info(format!("cancelling {}…", j.label));
                }
                None => self.info("no job is running"),
            },
        }
    }

    /// Take in what the running job sent; called before every frame.
    /// Returns whether anything arrived (a job message, a computed G): the screen is stale.
    pub fn tick(&mut self) -> bool {
        let g_arrived = self.metrics.take_arrived() | self.wb.poll_discovery();
        let Some(job) = &mut self.job else {
            return g_arrived;
        };
        let kind = job.kind;
        let label = job.label.clone();
        let elapsed = job.elapsed();
        let cancelled = job.cancelling();
        let messages = job.poll();
        let arrived = g_arrived || !messages.is_empty();
        for m in messages {
            match m {
                Message::Train(e) => {
                    match &e {
                        crate::model::train::TrainEvent::Warning(w) => {
                            self.status = Some((Level::Error, format!("warning: {w}")));
                        }
                        crate::model::train::TrainEvent::Note(n) => {
                            self.info(format!("{n}… (c stops)"));
                        }
                        crate::model::train::TrainEvent::Epoch(_) => {}
                    }
                    self.train.on_event(e);
                }
                Message::Phase(_) | Message::Progress(..) => {}
                Message::Done(result) => {
                    self.job = None;
                    self.finish(kind, &label, elapsed, result, cancelled);
                    return true;
                }
            }
        }
        arrived
    }

    fn finish(
        &mut self,
        kind: Kind,
        label: &str,
        elapsed: std::time::Duration,
        result: Result<Output, String>,
        cancelled: bool,
    ) {
        match result {
            Err(e) => {
                if kind == Kind::Train {
                    self.train.on_failed(&e);
                }
                if cancelled {
                    // Stopped on request: said as such, in its own colour, not as a failure.
                    self.status = Some((Level::Cancelled, format!("{label} stopped: {e}")));
                } else {
                    self.error(format!("{label} failed: {e}"));
                }
            }
            Ok(Output::Run(run)) => {
                let collapse = match &run.evaluation.collapse {
                    Some(c) if c.collapsed => format!(
                        " — COLLAPSED: decode(μ) keeps {:.1} % of the within-object variance",
                        100.0 * c.variance_kept
                    ),
                    _ => String::new(),
                };
                let text = format!(
                    "run {} finished in {:.1} s: reconstruction MSE {:.2} deg², saved to {}{collapse}",
                    run.id,
                    elapsed.as_secs_f64(),
                    run.evaluation.reconstruction.mse_deg2,
                    super::widgets::short_path(&run.dir)
                );
                self.wb.runs.push(*run);
                self.wb.current_run = Some(self.wb.runs.len() - 1);
                self.wb.pair = None;
                self.latent.reset();
                self.train.on_finished();
                self.info(text);
            }
            Ok(Output::Opened(run)) => {
                let text = format!(
                    "opened run {} from {}: reconstruction MSE {:.2} deg², evaluated anew in {:.1} s",
                    run.id,
                    super::widgets::short_path(&run.dir),
                    run.evaluation.reconstruction.mse_deg2,
                    elapsed.as_secs_f64()
                );
                self.wb.runs.push(*run);
                self.wb.current_run = Some(self.wb.runs.len() - 1);
                self.wb.pair = None;
                self.latent.reset();
                self.info(text);
            }
            Ok(Output::Dataset { path, loaded }) => {
                match self.dataset.on_loaded(&mut self.wb, &path, *loaded) {
                    Ok(text) => self.info(text),
                    Err(e) => self.error(e),
                }
            }
            Ok(out @ Output::Sampled { .. }) => {
                let text = self.latent.on_sampled(&self.wb, out);
                self.info(text);
            }
            Ok(out @ (Output::Simulated { .. } | Output::Rendered { .. })) => {
                let text = self.regrasp.on_output(out);
                self.info(text);
            }
        }
        // A model file that is not the published one, first used by this job: said beside
        // its result, as an error so that it is seen.
        let notes = synergy_hands::mjcf::take_model_notes();
        if !notes.is_empty() {
            let before = self
                .status
                .take()
                .map(|(_, t)| format!("{t} — "))
                .unwrap_or_default();
            self.error(format!("{before}note: {}", notes.join("; note: ")));
        }
    }

    /// Draw the whole screen.
    pub fn draw(&mut self, f: &mut Frame) {
        let area = f.area();
        // Below 80×24 the screens would cut names and numbers: say so instead of lying.
        if area.width < 80 || area.height < 24 {
            f.render_widget(
                Paragraph::new(format!(
                    "The terminal is {}×{}: Synergy Workbench needs at least 80×24. Enlarge \
                     it, or press q to quit.",
                    area.width, area.height
                ))
                .wrap(Wrap { trim: true }),
                area,
            );
            return;
        }
        // The status line wraps onto up to three rows rather than cut a folder name off.
        let status_chars: usize = self.status_spans().iter().map(|s| s.width()).sum();
        let status_rows = status_chars.div_ceil(usize::from(area.width)).clamp(1, 3) as u16;
        let [tabs, body, status, key_bar] = Layout::vertical([
            Constraint::Length(1),
            Constraint::Min(0),
            Constraint::Length(status_rows),
            Constraint::Length(1),
        ])
        .areas(area);
        self.draw_key_bar(f, key_bar);
        self.draw_tabs(f, tabs);
        let (screen, wb, job) = self.current();
        screen.draw(f, body, wb, job);
        self.draw_status(f, status);
        match &self.popup {
            None => {}
            Some(Popup::Help) => self.draw_help(f, area),
            Some(Popup::ConfirmQuit) => {
                let r = centred(area, 52, 5);
                f.render_widget(Clear, r);
                let label = self.job.as_ref().map_or("", |j| j.label.as_str());
                f.render_widget(
                    Paragraph::new(vec![
                        Line::from(format!("A job is running: {label}.")),
                        Line::from("Quit and cancel it? y / n"),
                    ])
                    .wrap(Wrap { trim: true })
                    .block(Block::bordered().title(" Quit? ").yellow()),
                    r,
                );
            }
            Some(Popup::Prompt { title, input, .. }) => {
                let extra = input.candidates.len().min(8) as u16;
                let r = centred(area, area.width.saturating_sub(8).min(90), 3 + extra);
                f.render_widget(Clear, r);
                let (text, cursor) = input.display();
                let width = r.width.saturating_sub(2) as usize;
                // Keep the cursor in view on long paths.
                let skip = (cursor + 1).saturating_sub(width);
                let shown: String = text.chars().skip(skip).collect();
                let mut lines = vec![Line::from(shown)];
                lines.extend(
                    input
                        .candidates
                        .iter()
                        .take(8)
                        .map(|c| Line::from(c.clone().dark_gray())),
                );
                f.render_widget(
                    Paragraph::new(lines).block(
                        Block::bordered()
                            .title(format!(" {title} "))
                            .title_bottom(" Enter: ok · Esc: cancel · Tab: complete · C-u: clear ")
                            .cyan(),
                    ),
                    r,
                );
                f.set_cursor_position((r.x + 1 + (cursor - skip) as u16, r.y + 1));
            }
        }
    }

    fn draw_tabs(&self, f: &mut Frame, area: Rect) {
        let titles: Vec<Line> = Tab::ALL
            .iter()
            .enumerate()
            .map(|(i, t)| Line::from(format!("{} {}", i + 1, t.title())))
            .collect();
        let [left, right] = Layout::horizontal([
            Constraint::Min(0),
            Constraint::Length(if area.width >= 100 { 26 } else { 0 }),
        ])
        .areas(area);
        f.render_widget(
            Tabs::new(titles)
                .select(self.tab.index())
                .highlight_style(Style::default().add_modifier(Modifier::REVERSED | Modifier::BOLD))
                .divider("│"),
            left,
        );
        let hand = self.wb.data.dataset.spec().name;
        f.render_widget(
            Line::from(format!("{hand} · N={} · ? help", self.wb.data.summary.n))
                .right_aligned()
                .dark_gray(),
            right,
        );
    }

    /// The current screen's keys.
    fn screen_keys(&mut self) -> KeyHelp {
        self.current().0.keys()
    }

    /// The current tab's screen with the workbench and the running job: the one place the
    /// app chooses a screen.
    fn current(&mut self) -> (&mut dyn Screen, &mut Workbench, Option<&Job>) {
        let screen: &mut dyn Screen = match self.tab {
            Tab::Dataset => &mut self.dataset,
            Tab::Metrics => &mut self.metrics,
            Tab::Train => &mut self.train,
            Tab::Results => &mut self.results,
            Tab::Latent => &mut self.latent,
            Tab::Regrasp => &mut self.regrasp,
        };
        (screen, &mut self.wb, self.job.as_ref())
    }

    /// The key bar: the screen's keys in a word or two each, as many as fit, then `? keys`.
    fn draw_key_bar(&mut self, f: &mut Frame, area: Rect) {
        let width = usize::from(area.width);
        let end = "? all keys";
        let mut spans: Vec<Span> = Vec::new();
        let mut used = end.chars().count();
        for (keys, label, _) in self.screen_keys() {
            // The first spelling of the keys ("h/l" of "h/l, ←/→").
            let keys = keys.split(", ").next().unwrap_or(keys);
            let piece = format!("{keys} {label}");
            let cost = piece.chars().count() + 3;
            if used + cost > width {
                break;
            }
            used += cost;
            spans.push(Span::from(keys.to_string()).cyan());
            spans.push(Span::from(format!(" {label} · ")).dark_gray());
        }
        spans.push(Span::from("?").cyan());
        spans.push(Span::from(" all keys").dark_gray());
        f.render_widget(Line::from(spans), area);
    }

    fn draw_status(&self, f: &mut Frame, area: Rect) {
        let mut spans = self.status_spans();
        // The session opened before its plugins were described: say they are coming, after
        // the message and only where the rows the message takes have room, so that neither
        // the message's wrapping nor the layout depends on how soon they arrive.
        let note = " · describing the plugins…";
        let used: usize = spans.iter().map(|s| s.width()).sum();
        let room = usize::from(area.width) * usize::from(area.height);
        if self.wb.discovering() && used + note.chars().count() <= room {
            spans.push(Span::from(note).dim());
        }
        f.render_widget(
            Paragraph::new(Line::from(spans)).wrap(Wrap { trim: false }),
            area,
        );
    }

    /// The status line: the running job's phase and progress, then the last message.
    fn status_spans(&self) -> Vec<Span<'static>> {
        let mut spans = Vec::new();
        if let Some(job) = &self.job {
            let progress = match job.progress {
                Some((d, t)) if t > 0 => format!(" {d}/{t}"),
                _ => String::new(),
            };
            let what = if job.cancelling() {
                "cancelling"
            } else {
                job.phase.as_str()
            };
            spans.push(
                Span::from(format!(
                    " ⏵ {what}{progress} ({:.0} s) ",
                    job.elapsed().as_secs_f64()
                ))
                .black()
                .on_yellow(),
            );
            spans.push(Span::from(" "));
        }
        if let Some((level, text)) = &self.status {
            let style = match level {
                // The terminal's own foreground: readable on dark and light backgrounds
                // alike (a fixed grey nearly vanishes on white).
                Level::Info => Style::default(),
                Level::Cancelled => Style::default().fg(Color::Yellow),
                Level::Error => Style::default().fg(Color::LightRed).bold(),
            };
            spans.push(Span::styled(text.clone(), style));
        }
        spans
    }

    fn draw_help(&mut self, f: &mut Frame, area: Rect) {
        let keys = self.screen_keys();
        let r_width = 76.min(area.width);
        // A description wraps under itself, after the key column, never cut at the border.
        let text_width = usize::from(r_width.saturating_sub(2 + 20)).max(10);
        let mut lines = vec![Line::from(format!("{} screen", self.tab.title()).bold())];
        let rows = |k: &str, v: &str| -> Vec<Line<'static>> {
            wrap_words(v, text_width)
                .into_iter()
                .enumerate()
                .map(|(i, part)| {
                    let key = if i == 0 { k } else { "" };
                    Line::from(vec![format!("{key:>18}  ").cyan(), part.into()])
                })
                .collect()
        };
        lines.extend(keys.iter().flat_map(|(k, _, v)| rows(k, v)));
        lines.push(Line::from(""));
        lines.push(Line::from("Everywhere".bold()));
        lines.extend(GLOBAL_KEYS.iter().flat_map(|(k, _, v)| rows(k, v)));
        lines.push(Line::from(""));
        lines.push(Line::from(
            "Arrows and vim keys (h j k l) both move.".dark_gray(),
        ));
        let h = (lines.len() as u16 + 2).min(area.height);
        let r = centred(area, r_width, h);
        let room = usize::from(h.saturating_sub(2));
        let max = lines.len().saturating_sub(room);
        self.help_scroll.1 = max;
        let at = self.help_scroll.0.min(max);
        let title = if max > 0 {
            format!(
                " Help · lines {}–{} of {}, j/k scroll · Esc closes ",
                at + 1,
                at + room,
                lines.len()
            )
        } else {
            " Help · Esc closes ".to_string()
        };
        f.render_widget(Clear, r);
        f.render_widget(
            Paragraph::new(lines.split_off(at)).block(Block::bordered().title(title)),
            r,
        );
    }
}
