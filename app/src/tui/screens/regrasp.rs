//! The Regrasp screen: the chosen path's joint trajectories, its replay in MuJoCo (success, or
//! the step where it failed), and its frames rendered to PNG with a terminal preview.

use std::path::PathBuf;

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Style, Stylize};
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, Gauge, GraphType, Paragraph, Wrap};
use ratatui::Frame;
use synergy_hands::grasp::ReplayStep;
use synergy_hands::judge::{Verdict, DEFAULT_GOAL_TOLERANCE_DEG};
use synergy_hands::render::Frame as Image;

use crate::eval::paths::Algorithm;
use crate::tui::action::{Action, KeyHelp};
use crate::tui::jobs::{self, Job, Kind, Output, RegraspRequest};
use crate::tui::widgets::{colour, draw_legend, short_path, split_for_legend, HalfBlockImage};
use crate::tui::workbench::Workbench;

/// Frame size of renders: the CLI's default, so a TUI render is as good as `synergy render`
/// (10 frames of the real Shadow hand take about 0.3 s at this quality).
const RENDER_SIZE: (u32, u32) = (640, 480);

/// Which path a result belongs to: (run, a, b, algorithm).
type PathKey = (usize, usize, usize, Algorithm);

/// Regrasp screen state.
#[derive(Default)]
pub struct RegraspScreen {
    /// The path of the job running or last run.
    job_key: Option<PathKey>,
    simulated: Option<(PathKey, Verdict, Vec<ReplayStep>)>,
    rendered: Option<(PathKey, Verdict, Vec<Image>, Vec<PathBuf>)>,
    frame: usize,
}

fn key_of(wb: &Workbench) -> Option<PathKey> {
    wb.chosen_path()
        .map(|(p, _)| (p.run, p.a, p.b, wb.algorithm))
}

impl RegraspScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        (
            "s",
            "simulate",
            "simulate the path in MuJoCo (contact check)",
        ),
        ("r", "render PNGs", "render the path's frames to PNG"),
        (
            "[ / ], h/l",
            "previous/next frame",
            "previous / next rendered frame in the preview",
        ),
        ("a", "next algorithm", "use the next algorithm's path"),
    ];

    fn request(wb: &Workbench) -> Result<(RegraspRequest, PathKey), String> {
        let (pair, path) = wb.chosen_path().ok_or(
            "no path: pick a pair on the Latent screen (5) whose chosen algorithm reached the goal",
        )?;
        let run = &wb.runs[pair.run];
        let targets = crate::regrasp::targets_within_limits(&run.data, &path.grasps);
        Ok((
            RegraspRequest {
                data: run.data.clone(),
                task: crate::regrasp::Task::new(pair.a, pair.b, DEFAULT_GOAL_TOLERANCE_DEG),
                targets,
            },
            (pair.run, pair.a, pair.b, wb.algorithm),
        ))
    }

    /// Handle a key.
    pub fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench, job: Option<Kind>) -> Action {
        match key.code {
            // One job at a time; refuse here so that the running job's result keeps its path.
            KeyCode::Char('s' | 'r') if job.is_some() => {
                Action::Error("a job is running: wait for it (the status line shows it)".into())
            }
            KeyCode::Char('s') => match Self::request(wb) {
                Ok((req, key)) => {
                    self.job_key = Some(key);
                    Action::Start {
                        kind: Kind::Simulate,
                        label: format!("simulating {} → {} ({})", key.1, key.2, key.3.id()),
                        work: Box::new(move |_, _| jobs::simulate(req)),
                    }
                }
                Err(e) => Action::Error(e),
            },
            KeyCode::Char('r') => match Self::request(wb) {
                Ok((req, key)) => {
                    self.job_key = Some(key);
                    // Unique per render: a second render of the same pair gets `-2`, never the
                    // first one's folder (whose frames would be mixed with its own).
                    let stem = format!(
                        "run{}-{}-{}-{}",
                        wb.runs[key.0].id,
                        key.1,
                        key.2,
                        key.3.id()
                    );
                    let renders = wb.out_dir.join("renders");
                    let dir = (1..)
                        .map(|k| {
                            renders.join(if k == 1 {
                                stem.clone()
                            } else {
                                format!("{stem}-{k}")
                            })
                        })
                        .find(|d| !d.exists())
                        .unwrap_or_else(|| renders.join(&stem));
                    Action::Start {
                        kind: Kind::Render,
                        label: format!("rendering {} → {} ({})", key.1, key.2, key.3.id()),
                        work: Box::new(move |tx, stop| {
                            jobs::render(req, dir, RENDER_SIZE, tx, stop)
                        }),
                    }
                }
                Err(e) => Action::Error(e),
            },
            KeyCode::Char(']' | 'l') | KeyCode::Right => {
                let n = self.rendered.as_ref().map_or(1, |r| r.2.len()).max(1);
                self.frame = (self.frame + 1) % n;
                Action::None
            }
            KeyCode::Char('[' | 'h') | KeyCode::Left => {
                let n = self.rendered.as_ref().map_or(1, |r| r.2.len()).max(1);
                self.frame = (self.frame + n - 1) % n;
                Action::None
            }
            KeyCode::Char('a') => {
                Action::Info(format!("using the {} path", wb.next_algorithm().id()))
            }
            _ => Action::None,
        }
    }

    /// A prompt's answer (this screen asks none).
    pub fn on_prompt(&mut self, _id: u8, _value: &str, _wb: &mut Workbench) -> Action {
        Action::None
    }

    /// A finished simulate or render job; the status line's text.
    pub fn on_output(&mut self, out: Output) -> String {
        let Some(key) = self.job_key else {
            return String::new();
        };
        match out {
            Output::Simulated { verdict, steps } => {
                let text = format!("simulated: {}", verdict.outcome);
                self.simulated = Some((key, verdict, steps));
                text
            }
            Output::Rendered {
                verdict,
                frames,
                files,
            } => {
                let dir = files
                    .first()
                    .and_then(|f| f.parent())
                    .map(short_path)
                    .unwrap_or_default();
                let text = format!("rendered {} frames to {dir}", files.len());
                self.frame = 0;
                self.rendered = Some((key, verdict, frames, files));
                text
            }
            Output::Run(_)
            | Output::Opened(_)
            | Output::Dataset { .. }
            | Output::Sampled { .. } => String::new(),
        }
    }

    /// Draw.
    pub fn draw(&self, f: &mut Frame, area: Rect, wb: &Workbench, job: Option<&Job>) {
        let Some((pair, path)) = wb.chosen_path() else {
            let why = match &wb.pair {
                None => "No pair yet: on the Latent screen (5) pick a start and a goal grasp.",
                Some(_) => "The chosen algorithm did not reach the goal: press a for another.",
            };
            f.render_widget(
                Paragraph::new(why).block(Block::bordered().title(" Regrasp ")),
                area,
            );
            return;
        };
        let run = &wb.runs[pair.run];
        let key = key_of(wb);
        let [chart, lower] =
            Layout::vertical([Constraint::Percentage(45), Constraint::Percentage(55)]).areas(area);
        // Joint trajectories.
        let g = &path.grasps;
        let spec = run.data.spec();
        let series: Vec<Vec<(f64, f64)>> = (0..g.ncols())
            .map(|j| (0..g.nrows()).map(|r| (r as f64, g[(r, j)])).collect())
            .collect();
        let (lo, hi) = g
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        let (lo, hi) = if lo < hi {
            (lo, hi)
        } else {
            (lo - 1.0, lo + 1.0)
        };
        let datasets: Vec<Dataset> = series
            .iter()
            .enumerate()
            .map(|(j, s)| {
                Dataset::default()
                    .marker(crate::tui::widgets::plot_marker())
                    .graph_type(GraphType::Line)
                    .style(Style::default().fg(colour(j)))
                    .data(s)
            })
            .collect();
        // Where the replay failed, if it did: a red line at that control step (step k drives
        // the hand to path point k).
        let failed_at = match &self.simulated {
            Some((k, v, _)) if Some(*k) == key => v.outcome.step().map(|s| s as f64),
            _ => None,
        };
        let marker: Vec<(f64, f64)> = failed_at.map_or(Vec::new(), |x| vec![(x, lo), (x, hi)]);
        let mut datasets = datasets;
        if !marker.is_empty() {
            datasets.push(
                Dataset::default()
                    .marker(crate::tui::widgets::plot_marker())
                    .graph_type(GraphType::Line)
                    .style(Style::default().fg(ratatui::style::Color::Red))
                    .data(&marker),
            );
        }
        let steps = (g.nrows().max(2) - 1) as f64;
        let c = Chart::new(datasets)
            .block(Block::bordered().title(format!(
                " {} path {} → {}: {} joints over {} points, smoothness {:.1}° ",
                wb.algorithm.id(),
                pair.a,
                pair.b,
                g.ncols(),
                g.nrows(),
                path.smoothness
            )))
            .x_axis(
                Axis::default()
                    .bounds([0.0, steps])
                    .labels(vec!["0".to_string(), format!("{steps:.0}")]),
            )
            .y_axis(
                Axis::default()
                    .bounds([lo, hi])
                    .labels(vec![format!("{lo:.0}°"), format!("{hi:.0}°")]),
            );
        // The joint key is tall (a line per joint): beside the lines, never over them, when
        // the screen has the room.
        let mut entries: Vec<(String, ratatui::style::Color)> = (0..g.ncols())
            .map(|j| (spec.joints[j].name.to_string(), colour(j)))
            .collect();
        if !marker.is_empty() {
            entries.push(("replay failed".into(), ratatui::style::Color::Red));
        }
        let (chart, key_area) = split_for_legend(chart, &entries, 40);
        if let Some(k) = key_area {
            draw_legend(f, k, &entries, "━");
        }
        f.render_widget(c, chart);

        let [info, preview] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
                .areas(lower);
        let [sim, gauge, files] = Layout::vertical([
            Constraint::Min(4),
            Constraint::Length(3),
            Constraint::Length(4),
        ])
        .areas(info);
        let mut lines = Vec::new();
        match &self.simulated {
            Some((k, verdict, steps)) if Some(*k) == key => {
                let text = verdict.outcome.to_string();
                lines.push(if verdict.outcome.success() {
                    Line::from(text.green().bold())
                } else {
                    Line::from(text.light_red().bold())
                });
                let m = &verdict.measures;
                lines.push(Line::from(format!(
                    "goal {:.1}° RMS away at the end (tolerance {DEFAULT_GOAL_TOLERANCE_DEG}°), start jump {:.1}°",
                    m.goal_error_deg_rms, m.start_jump_deg_rms
                )));
                // Every step counted, in runs ("3×7 2×2" = 3 fingers for 7 steps, then 2 for
                // 2), so a long path fits a narrow screen.
                lines.push(Line::from(format!(
                    "fingers per step ({} steps): {}",
                    steps.len(),
                    runs_of(steps.iter().map(|s| s.min_fingers))
                )));
                lines.push(Line::from(format!(
                    "object moved {:.1} mm, turned {:.1}°; final hold {} finger(s)",
                    m.displacement_mm, m.rotation_deg, m.hold_fingers
                )));
            }
            _ => lines.push(Line::from("s simulates this path in MuJoCo".dark_gray())),
        }
        f.render_widget(
            Paragraph::new(lines)
                .wrap(Wrap { trim: true })
                .block(Block::bordered().title(" Simulation ")),
            sim,
        );
        let rendering = job.filter(|j| j.kind == Kind::Render);
        let (ratio, label) = match (rendering, &self.rendered) {
            (Some(j), _) => match j.progress {
                Some((d, t)) => (d as f64 / t.max(1) as f64, format!("frame {d}/{t}")),
                None => (0.0, "starting the renderer".into()),
            },
            (None, Some((k, _, frames, _))) if Some(*k) == key => {
                (1.0, format!("{} frames rendered", frames.len()))
            }
            _ => (0.0, "r renders the frames".into()),
        };
        f.render_widget(
            Gauge::default()
                .ratio(ratio.clamp(0.0, 1.0))
                .label(label)
                .gauge_style(Style::default().fg(ratatui::style::Color::Cyan))
                .block(Block::bordered().title(" Render ")),
            gauge,
        );
        let current = self.rendered.as_ref().filter(|r| Some(r.0) == key);
        let where_to = match current {
            Some((_, verdict, _, files)) => vec![
                Line::from(format!("{} PNGs + sheet.png in", files.len())),
                Line::from(
                    files
                        .first()
                        .and_then(|f| f.parent())
                        .map(short_path)
                        .unwrap_or_default()
                        .bold(),
                ),
                Line::from(verdict.outcome.to_string().dark_gray()),
            ],
            None => vec![Line::from(format!(
                "frames go under {}",
                short_path(&wb.out_dir.join("renders"))
            ))],
        };
        f.render_widget(Paragraph::new(where_to).wrap(Wrap { trim: true }), files);
        match current {
            Some((_, _, frames, _)) if !frames.is_empty() => {
                let k = self.frame.min(frames.len() - 1);
                let block = Block::bordered().title(format!(
                    " Frame {}/{} ([ ] step) ",
                    k + 1,
                    frames.len()
                ));
                let inner = block.inner(preview);
                f.render_widget(block, preview);
                f.render_widget(HalfBlockImage(&frames[k]), inner);
            }
            _ => f.render_widget(
                Paragraph::new("the preview shows rendered frames")
                    .dark_gray()
                    .block(Block::bordered().title(" Preview ")),
                preview,
            ),
        }
    }
}

/// A sequence as runs of equal values: `3 3 3 2 2 0` is `3×3 2×2 0`.
fn runs_of(values: impl Iterator<Item = usize>) -> String {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for v in values {
        match runs.last_mut() {
            Some((last, n)) if *last == v => *n += 1,
            _ => runs.push((v, 1)),
        }
    }
    runs.iter()
        .map(|(v, n)| {
            if *n == 1 {
                v.to_string()
            } else {
                format!("{v}×{n}")
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

impl crate::tui::screen::Screen for RegraspScreen {
    fn keys(&self) -> KeyHelp {
        Self::KEYS
    }

    fn handle_key(
        &mut self,
        key: KeyEvent,
        wb: &mut Workbench,
        job: Option<crate::tui::jobs::Kind>,
    ) -> Action {
        RegraspScreen::handle_key(self, key, wb, job)
    }

    fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        RegraspScreen::on_prompt(self, id, value, wb)
    }

    fn draw(
        &mut self,
        f: &mut Frame,
        area: Rect,
        wb: &mut Workbench,
        job: Option<&crate::tui::jobs::Job>,
    ) {
        RegraspScreen::draw(self, f, area, wb, job)
    }
}

#[cfg(test)]
mod tests {
    use super::runs_of;

    #[test]
    fn runs_are_counted_in_order() {
        assert_eq!(runs_of([3, 3, 3, 2, 2, 0].into_iter()), "3×3 2×2 0");
        assert_eq!(runs_of([1, 2, 1].into_iter()), "1 2 1");
        assert_eq!(runs_of(std::iter::empty()), "");
    }
}
