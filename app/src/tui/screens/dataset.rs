//! The Dataset screen: the file in use, its hand and size, grasps per object and grasp type,
//! per-joint ranges; opening another file; the problems of a file that failed to load.

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Stylize;
use ratatui::text::Line;
use ratatui::widgets::{Block, Paragraph};
use ratatui::Frame;
use synergy_hands::Hand;

use crate::tui::action::{Action, KeyHelp};
use crate::tui::jobs::{self, Kind};
use crate::tui::widgets::{bar, range_track, short_path, wrap_words};
use crate::tui::workbench::Workbench;

const OPEN: u8 = 0;

/// The screen's scrollable lists, in `h`/`l` order.
const LISTS: [&str; 4] = ["objects", "grasp types", "joints", "problems"];

/// Dataset screen state.
#[derive(Debug, Default)]
pub struct DatasetScreen {
    /// The list `j`/`k` scroll (an index into [`LISTS`]).
    focus: usize,
    /// First line shown, per list.
    scroll: [usize; 4],
    /// The largest useful scroll per list at the last draw (lines beyond what fits).
    max_scroll: std::cell::Cell<[usize; 4]>,
    /// Where each list was drawn, for the mouse wheel.
    areas: std::cell::Cell<[Rect; 4]>,
}

impl DatasetScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        (
            "o",
            "open dataset",
            "open a dataset file (.csv, or a NumPy pair folder)",
        ),
        (
            "b",
            "open bundled",
            "open the bundled dataset of the next hand",
        ),
        (
            "h/l, ←/→",
            "choose list",
            "choose the list to scroll: objects, grasp types, joints, problems",
        ),
        ("j/k, ↓/↑", "scroll list", "scroll the chosen list"),
        ("x", "clear problems", "clear the list of load problems"),
    ];

    /// Handle a key.
    pub fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench) -> Action {
        match key.code {
            KeyCode::Char('o') => {
                let start = wb
                    .data
                    .path
                    .parent()
                    .map(|p| format!("{}/", short_path(p)))
                    .unwrap_or_default();
                Action::Prompt {
                    id: OPEN,
                    title: "Open dataset (.csv or NumPy folder)".into(),
                    value: start,
                    paths: true,
                }
            }
            KeyCode::Char('b') => {
                // The next hand (in id order) that has a bundled dataset.
                let with_data: Vec<Hand> = Hand::all()
                    .into_iter()
                    .filter(|h| crate::dataset::bundled(*h).is_file())
                    .collect();
                let here = wb.data.dataset.hand();
                let other = with_data
                    .iter()
                    .position(|h| *h == here)
                    .map_or(with_data.first(), |i| {
                        with_data.get((i + 1) % with_data.len())
                    })
                    .copied()
                    .unwrap_or(here);
                // The other hand's file: read with the default options (a `--hand` given at
                // start-up names the first hand, not this one).
                self.open(
                    &crate::dataset::bundled(other),
                    crate::dataset::LoadOptions::default(),
                )
            }
            KeyCode::Char('l') | KeyCode::Right => {
                self.focus = (self.focus + 1) % LISTS.len();
                Action::Info(format!("j/k scroll the {}", LISTS[self.focus]))
            }
            KeyCode::Char('h') | KeyCode::Left => {
                self.focus = (self.focus + LISTS.len() - 1) % LISTS.len();
                Action::Info(format!("j/k scroll the {}", LISTS[self.focus]))
            }
            KeyCode::Char('j') | KeyCode::Down => {
                let max = self.max_scroll.get()[self.focus];
                self.scroll[self.focus] = (self.scroll[self.focus] + 1).min(max);
                Action::None
            }
            KeyCode::Char('k') | KeyCode::Up => {
                self.scroll[self.focus] = self.scroll[self.focus].saturating_sub(1);
                Action::None
            }
            KeyCode::Char('x') => {
                wb.load_problems = None;
                Action::None
            }
            _ => Action::None,
        }
    }

    /// The mouse wheel over a list scrolls that list (and chooses it).
    pub fn handle_wheel(&mut self, column: u16, row: u16, down: bool) -> bool {
        let at = ratatui::layout::Position { x: column, y: row };
        let Some(list) = self.areas.get().iter().position(|a| a.contains(at)) else {
            return false;
        };
        self.focus = list;
        let max = self.max_scroll.get()[list];
        self.scroll[list] = if down {
            (self.scroll[list] + 1).min(max)
        } else {
            self.scroll[list].saturating_sub(1)
        };
        true
    }

    fn open(&mut self, path: &std::path::Path, options: crate::dataset::LoadOptions) -> Action {
        let path = path.to_path_buf();
        Action::Start {
            kind: Kind::Load,
            label: format!("loading {}", short_path(&path)),
            work: Box::new(move |_, _| jobs::load_dataset(path, options)),
        }
    }

    /// The loaded dataset arrived: take it (or list its problems); the status line's text.
    pub fn on_loaded(
        &mut self,
        wb: &mut Workbench,
        path: &std::path::Path,
        loaded: Result<crate::dataset::Dataset, crate::dataset::DatasetError>,
    ) -> Result<String, String> {
        wb.adopt_dataset(path, loaded)?;
        self.scroll = [0; 4];
        Ok(format!(
            "loaded {}: {} grasps of the {} hand",
            short_path(path),
            wb.data.summary.n,
            wb.data.dataset.spec().name
        ))
    }

    /// A prompt's answer.
    pub fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        match id {
            OPEN if value.trim().is_empty() => Action::Info("no file given".into()),
            OPEN => self.open(std::path::Path::new(value.trim()), wb.load_options.clone()),
            _ => Action::None,
        }
    }

    /// Draw.
    pub fn draw(&self, f: &mut Frame, area: Rect, wb: &Workbench) {
        let s = &wb.data.summary;
        let problems = wb.load_problems.as_ref();
        // Problems wrapped between words at the panel's width (the screen's), once: the panel
        // is as tall as they are (a header's did-you-mean takes several rows), at most a third
        // of the screen, and the rows counted for scrolling are the rows drawn.
        let width = usize::from(area.width.saturating_sub(2)).max(1);
        let wrapped: Vec<Vec<String>> = problems
            .map(|(_, p)| p.iter().map(|l| wrap_words(l, width)).collect())
            .unwrap_or_default();
        let problem_rows = if problems.is_some() {
            let rows: usize = wrapped.iter().map(Vec::len).sum();
            (u16::try_from(rows).unwrap_or(u16::MAX).saturating_add(2)).min(area.height / 3)
        } else {
            0
        };
        let [head, lists, errs] = Layout::vertical([
            Constraint::Length(2),
            Constraint::Min(0),
            Constraint::Length(problem_rows),
        ])
        .areas(area);
        f.render_widget(
            Paragraph::new(vec![
                Line::from(vec![" file ".dark_gray(), short_path(&wb.data.path).bold()]),
                Line::from(vec![
                    " hand ".dark_gray(),
                    wb.data.dataset.spec().name.bold(),
                    "   grasps N ".dark_gray(),
                    s.n.to_string().bold(),
                    "   joints D ".dark_gray(),
                    s.d.to_string().bold(),
                    "   object poses ".dark_gray(),
                    if s.has_poses { "yes" } else { "no" }.bold(),
                ]),
            ]),
            head,
        );
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(45), Constraint::Percentage(55)])
                .areas(lists);
        let types_rows = s.grasp_types.iter().filter(|c| c.count > 0).count() as u16 + 2;
        let [objects, types] =
            Layout::vertical([Constraint::Min(0), Constraint::Length(types_rows)]).areas(left);
        // Each list's lines beyond what its box shows (bordered: two rows less).
        let mut max_scroll = [0usize; 4];
        let fits = |area: Rect| usize::from(area.height.saturating_sub(2));
        let shown = |list: usize, len: usize, area: Rect, max: &mut [usize; 4]| {
            max[list] = len.saturating_sub(fits(area));
            self.scroll[list].min(max[list])
        };
        let title = |list: usize, text: String| {
            if list == self.focus {
                format!(" ▸ {}", text.trim_start())
            } else {
                text
            }
        };
        // Where a list that overflows its box is: "9–16 of 20".
        let window = |skip: usize, len: usize, area: Rect| {
            let fit = fits(area);
            if len > fit {
                format!("· {}–{} of {len} ", skip + 1, (skip + fit).min(len))
            } else {
                String::new()
            }
        };
        let counts = |items: &[crate::dataset::summary::LabelCount], area: Rect, skip: usize| {
            let max = items.iter().map(|c| c.count).max().unwrap_or(1) as f64;
            // Names whole (the longest is 21 characters); the bar takes what is left.
            let name_w = items
                .iter()
                .map(|c| c.name.chars().count() + 1)
                .max()
                .unwrap_or(1)
                .min((area.width as usize).saturating_sub(8));
            let bar_w = (area.width as usize).saturating_sub(name_w + 7).max(1);
            items
                .iter()
                .filter(|c| c.count > 0)
                .skip(skip)
                .map(|c| {
                    Line::from(vec![
                        format!("{:<name_w$.name_w$}", c.name).into(),
                        format!("{:>4} ", c.count).bold(),
                        bar(c.count as f64, max, bar_w).cyan(),
                    ])
                })
                .collect::<Vec<_>>()
        };
        let present = s.objects.iter().filter(|c| c.count > 0).count();
        let skip = shown(0, present, objects, &mut max_scroll);
        f.render_widget(
            Paragraph::new(counts(&s.objects, objects, skip)).block(Block::bordered().title(
                title(
                    0,
                    // Short when it must also say where the list is.
                    match window(skip, present, objects) {
                        w if w.is_empty() => format!(" Grasps per object ({present} of 20) "),
                        w => format!(" Objects {}", w.trim_start_matches("· ")),
                    },
                ),
            )),
            objects,
        );
        let type_count = s.grasp_types.iter().filter(|c| c.count > 0).count();
        let skip = shown(1, type_count, types, &mut max_scroll);
        f.render_widget(
            Paragraph::new(counts(&s.grasp_types, types, skip)).block(Block::bordered().title(
                title(
                    1,
                    format!(" Grasps per grasp type {}", window(skip, type_count, types)),
                ),
            )),
            types,
        );
        let track_w = (right.width as usize).saturating_sub(16 + 18).max(4);
        let skip = shown(2, s.joints.len(), right, &mut max_scroll);
        let joints: Vec<Line> = s
            .joints
            .iter()
            .skip(skip)
            .map(|j| {
                Line::from(vec![
                    format!("{:<16.16}", j.name).into(),
                    range_track(j.range_min, j.range_max, j.min, j.mean, j.max, track_w).green(),
                    format!(" {:>5.0}..{:<5.0}", j.min, j.max).dark_gray(),
                ])
            })
            .collect();
        f.render_widget(
            Paragraph::new(joints).block(Block::bordered().title(title(
                2,
                format!(
                    " Joint ranges, degrees (━ data min..max, ┃ mean, · joint limits) {}",
                    window(skip, s.joints.len(), right)
                ),
            ))),
            right,
        );
        if let Some((path, lines)) = problems {
            // Whole problems scroll; a long one wraps over several rows, so the last scroll
            // position is the first from which the rest fits.
            let rows: Vec<usize> = wrapped.iter().map(Vec::len).collect();
            let room = fits(errs);
            let fitting_from = |from: usize| {
                let mut used = 0;
                rows[from..]
                    .iter()
                    .take_while(|r| {
                        used += **r;
                        used <= room
                    })
                    .count()
            };
            // When even the last problem alone does not fit, scrolling stops on it (its first
            // rows show), so every problem can be reached.
            max_scroll[3] = (0..rows.len())
                .find(|&k| k + fitting_from(k) == rows.len())
                .unwrap_or(rows.len().saturating_sub(1));
            let skip = self.scroll[3].min(max_scroll[3]);
            let text: Vec<Line> = wrapped
                .iter()
                .skip(skip)
                .flatten()
                .map(|l| Line::from(l.clone()))
                .collect();
            let more = if max_scroll[3] > 0 {
                format!(
                    "{}..{} of {}, h/l then j/k scroll, ",
                    skip + 1,
                    skip + fitting_from(skip).max(1),
                    lines.len()
                )
            } else {
                String::new()
            };
            f.render_widget(
                Paragraph::new(text).block(
                    Block::bordered()
                        .title(title(
                            3,
                            format!(
                                " {} could not be loaded ({more}x clears) ",
                                short_path(path)
                            ),
                        ))
                        .light_red(),
                ),
                errs,
            );
        }
        self.max_scroll.set(max_scroll);
        self.areas.set([objects, types, right, errs]);
    }
}

impl crate::tui::screen::Screen for DatasetScreen {
    fn keys(&self) -> KeyHelp {
        Self::KEYS
    }

    fn handle_key(
        &mut self,
        key: KeyEvent,
        wb: &mut Workbench,
        _job: Option<crate::tui::jobs::Kind>,
    ) -> Action {
        DatasetScreen::handle_key(self, key, wb)
    }

    fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        DatasetScreen::on_prompt(self, id, value, wb)
    }

    fn draw(
        &mut self,
        f: &mut Frame,
        area: Rect,
        wb: &mut Workbench,
        _job: Option<&crate::tui::jobs::Job>,
    ) {
        DatasetScreen::draw(self, f, area, wb)
    }
}
