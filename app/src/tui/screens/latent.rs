//! The Latent screen: the current run's latent codes as a scatter coloured by object (the first
//! two dimensions, or a PCA projection when d_z > 2), a keyboard pick of two grasps of one
//! object, every algorithm's path between them drawn, and their smoothness.

use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style, Stylize};
use ratatui::text::Line;
use ratatui::widgets::canvas::{Canvas, Line as CLine, Points};
use ratatui::widgets::{Block, Paragraph, Row, Table};
use ratatui::Frame;

use nalgebra::DMatrix;

use crate::eval::paths::{Algorithm, Outcome};
use crate::eval::sample::ObjectSample;
use crate::model::Pca;
use crate::tui::action::{Action, KeyHelp};
use crate::tui::jobs::{self, Kind, Output, SampleRequest};
use crate::tui::widgets::{colour, draw_legend, highlight, split_for_legend, wrap_words};
use crate::tui::workbench::Workbench;

/// Latent screen state.
#[derive(Default)]
pub struct LatentScreen {
    object: usize,
    cursor: usize,
    start: Option<usize>,
    /// (run index, the 2-D projection of its codes, the projection for new points).
    projection: Option<(usize, DMatrix<f64>, Option<Pca>)>,
    random_pairs: u64,
    /// The last grasps sampled from a run's prior, shown while its run and object are.
    samples: Option<Sampled>,
    /// Draws so far: each one's seed, so a session's draws repeat in the next.
    sample_draws: u64,
}

/// Grasps sampled for one object of one run.
struct Sampled {
    run: usize,
    object: u8,
    seed: u64,
    samples: Vec<ObjectSample>,
}

/// Codes drawn per `s`: enough for a share with a useful interval, few enough to hold-test in
/// a couple of seconds.
pub const SAMPLES_PER_DRAW: usize = 20;

/// Colours of the algorithms' paths, in [`Algorithm::ALL`] order.
const PATH_COLOURS: [Color; 5] = [
    Color::LightRed,
    Color::LightGreen,
    Color::White,
    Color::Yellow,
    Color::LightCyan,
];

/// A letter per algorithm, in [`Algorithm::ALL`] order, drawn on its path and in the key, so
/// the paths are told apart without colour (`NO_COLOR`, a monochrome terminal).
const PATH_LETTERS: [char; 5] = ['R', 'L', 'A', 'I', 'G'];

impl LatentScreen {
    /// Its keys.
    pub const KEYS: KeyHelp = &[
        ("h/l, ←/→", "choose object", "choose the object"),
        ("j/k, ↓/↑", "choose grasp", "choose a grasp of it"),
        (
            "Enter",
            "mark start/goal",
            "mark the grasp as start, then as goal (finds the paths)",
        ),
        (
            "r",
            "random pair",
            "a random same-object pair (seeded, repeatable)",
        ),
        (
            "a",
            "choose algorithm",
            "choose the algorithm whose path Regrasp uses",
        ),
        (
            "s",
            "sample grasps",
            "draw 20 codes from the model's prior for the object, decode them and hold each in MuJoCo (seeded; c stops)",
        ),
        ("n", "next run", "show the next run"),
    ];

    /// Forget the selection (a new run arrived).
    pub fn reset(&mut self) {
        self.start = None;
        self.projection = None;
        self.samples = None;
    }

    /// A finished sampling job; the status line's text.
    pub fn on_sampled(&mut self, wb: &Workbench, out: Output) -> String {
        let Output::Sampled {
            run,
            object,
            seed,
            samples,
        } = out
        else {
            return String::new();
        };
        let held = samples.iter().filter(|s| s.held).count();
        let n = samples.len();
        let name = synergy_hands::object(object).map_or("?", |o| o.name);
        let id = wb.runs.get(run).map_or(0, |r| r.id);
        self.samples = Some(Sampled {
            run,
            object,
            seed,
            samples,
        });
        format!(
            "sampled {n} grasps of the {name} from run {id}'s prior (seed {seed}): {held} hold (+ on the plot; x: not held)"
        )
    }

    /// The samples to show: of the shown run and the chosen object.
    fn shown_samples(&self, wb: &Workbench, object: Option<u8>) -> Option<&Sampled> {
        self.samples
            .as_ref()
            .filter(|s| Some(s.run) == wb.current_run && Some(s.object) == object)
    }

    fn objects(wb: &Workbench) -> Vec<(u8, Vec<usize>)> {
        wb.run()
            .map(|r| r.data.grasps_by_object().into_iter().collect())
            .unwrap_or_default()
    }

    /// Handle a key.
    pub fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench, job: Option<Kind>) -> Action {
        if wb.run().is_none() {
            return Action::Info("no run yet: train one on the Train screen (3)".into());
        }
        let objects = Self::objects(wb);
        let n_obj = objects.len().max(1);
        let grasps = objects.get(self.object).map_or(0, |o| o.1.len()).max(1);
        match key.code {
            KeyCode::Char('l' | 'h') | KeyCode::Right | KeyCode::Left => {
                let next = matches!(key.code, KeyCode::Char('l') | KeyCode::Right);
                self.object = if next {
                    (self.object + 1) % n_obj
                } else {
                    (self.object + n_obj - 1) % n_obj
                };
                self.cursor = 0;
                // A regrasp keeps its object: a start chosen on another one is dropped, and
                // said so.
                if let Some(a) = self.start.take() {
                    return Action::Info(format!(
                        "start grasp {a} cleared: a regrasp keeps its object; Enter marks a new start"
                    ));
                }
            }
            KeyCode::Char('j') | KeyCode::Down => self.cursor = (self.cursor + 1) % grasps,
            KeyCode::Char('k') | KeyCode::Up => self.cursor = (self.cursor + grasps - 1) % grasps,
            KeyCode::Enter => {
                let Some(&g) = objects.get(self.object).and_then(|o| o.1.get(self.cursor)) else {
                    return Action::None;
                };
                match self.start {
                    None => {
                        self.start = Some(g);
                        // A new start begins a new pair: the last pair's paths and marks go.
                        let cleared = wb.pair.take().is_some();
                        return Action::Info(format!(
                            "start: grasp {g}; now choose the goal{}",
                            if cleared {
                                " (the last pair's paths are cleared)"
                            } else {
                                ""
                            }
                        ));
                    }
                    Some(a) if a == g => {
                        return Action::Error("the goal must differ from the start".into())
                    }
                    Some(a) => {
                        self.start = None;
                        return pick(wb, a, g);
                    }
                }
            }
            KeyCode::Esc if self.start.is_some() => {
                self.start = None;
                return Action::Info("start cleared".into());
            }
            KeyCode::Char('r') => {
                let Some(run) = wb.run() else {
                    return Action::None;
                };
                self.random_pairs += 1;
                let pairs =
                    crate::dataset::prepare::draw_pairs(run.data.labels(), 1, self.random_pairs);
                let Some(&(a, b)) = pairs.first() else {
                    return Action::Error("no object has two grasps".into());
                };
                let object = run.data.labels()[a].object;
                if let Some(k) = objects.iter().position(|o| o.0 == object) {
                    self.object = k;
                    self.cursor = objects[k].1.iter().position(|&i| i == b).unwrap_or(0);
                }
                self.start = None;
                return pick(wb, a, b);
            }
            KeyCode::Char('a') => {
                let alg = wb.next_algorithm();
                return Action::Info(format!("Regrasp uses the {} path", alg.id()));
            }
            KeyCode::Char('s') if job.is_some() => {
                return Action::Error(
                    "a job is running: wait for it (the status line shows it)".into(),
                );
            }
            KeyCode::Char('s') => {
                let (Some(i), Some(&(object, _))) = (wb.current_run, objects.get(self.object))
                else {
                    return Action::None;
                };
                self.sample_draws += 1;
                let req = SampleRequest {
                    run: i,
                    data: wb.runs[i].data.clone(),
                    model: wb.runs[i].model.clone(),
                    object,
                    n: SAMPLES_PER_DRAW,
                    seed: self.sample_draws,
                };
                let name = synergy_hands::object(object).map_or("?", |o| o.name);
                return Action::Start {
                    kind: Kind::Sample,
                    label: format!("sampling {SAMPLES_PER_DRAW} grasps of the {name}"),
                    work: Box::new(move |tx, stop| jobs::sample(req, tx, stop)),
                };
            }
            KeyCode::Char('n') => {
                let n = wb.runs.len();
                wb.current_run = wb.current_run.map(|i| (i + 1) % n);
                wb.pair = None;
                self.reset();
                self.object = 0;
                self.cursor = 0;
                if let Some(r) = wb.run() {
                    return Action::Info(format!("showing run {}", r.id));
                }
            }
            _ => {}
        }
        Action::None
    }

    /// A prompt's answer (this screen asks none).
    pub fn on_prompt(&mut self, _id: u8, _value: &str, _wb: &mut Workbench) -> Action {
        Action::None
    }

    fn project(&mut self, wb: &Workbench) {
        let Some(i) = wb.current_run else {
            return;
        };
        if self.projection.as_ref().is_some_and(|p| p.0 == i) {
            return;
        }
        let codes = &wb.runs[i].codes;
        let (xy, pca) = if codes.ncols() <= 2 {
            (codes.clone(), None)
        } else {
            match Pca::fit(codes, 2) {
                Ok(p) => (p.encode(codes), Some(p)),
                Err(_) => (codes.columns(0, 2).into_owned(), None),
            }
        };
        self.projection = Some((i, xy, pca));
    }

    /// Draw.
    pub fn draw(&mut self, f: &mut Frame, area: Rect, wb: &Workbench) {
        let Some(run) = wb.run() else {
            f.render_widget(
                Paragraph::new(vec![
                    Line::from("No run yet."),
                    Line::from("Train a model on the Train screen (3, then s): its latent codes appear here."),
                ])
                .block(Block::bordered().title(" Latent space ")),
                area,
            );
            return;
        };
        self.project(wb);
        let Some((_, xy, pca)) = &self.projection else {
            return;
        };
        let objects = Self::objects(wb);
        let [plot, side] =
            Layout::horizontal([Constraint::Min(30), Constraint::Length(42)]).areas(area);
        let to_2d = |z: &DMatrix<f64>| -> DMatrix<f64> {
            match pca {
                Some(p) => p.encode(z),
                None if z.ncols() >= 2 => z.columns(0, 2).into_owned(),
                None => DMatrix::from_fn(z.nrows(), 2, |r, c| if c == 0 { z[(r, 0)] } else { 0.0 }),
            }
        };
        // Sampled grasps of the chosen object, where their codes project, held or not.
        let sampled = self.shown_samples(wb, objects.get(self.object).map(|o| o.0));
        let sample_marks: Vec<((f64, f64), bool)> = sampled
            .filter(|s| !s.samples.is_empty())
            .map(|s| {
                let z = DMatrix::from_fn(s.samples.len(), s.samples[0].code.len(), |r, c| {
                    s.samples[r].code[c]
                });
                let p = to_2d(&z);
                s.samples
                    .iter()
                    .enumerate()
                    .map(|(r, x)| ((p[(r, 0)], p[(r, 1)]), x.held))
                    .collect()
            })
            .unwrap_or_default();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let points = (0..xy.nrows())
            .map(|r| (xy[(r, 0)], xy[(r, 1)]))
            .chain(sample_marks.iter().map(|m| m.0));
        for (x, y) in points {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        let pad = |a: f64, b: f64| ((b - a) * 0.05).max(1e-6);
        let (px, py) = (pad(x0, x1), pad(y0, y1));
        let by_colour: Vec<(usize, Vec<(f64, f64)>)> = objects
            .iter()
            .enumerate()
            .map(|(k, (_, idx))| (k, idx.iter().map(|&i| (xy[(i, 0)], xy[(i, 1)])).collect()))
            .collect();
        let pair = wb
            .pair
            .as_ref()
            .filter(|p| p.run == wb.current_run.unwrap_or(usize::MAX));
        let paths: Vec<(usize, Vec<(f64, f64)>)> = pair
            .map(|p| {
                p.paths
                    .iter()
                    .enumerate()
                    .filter_map(|(k, o)| match o {
                        Outcome::Reached(path) => {
                            let pts = to_2d(&path.latent);
                            Some((
                                k,
                                (0..pts.nrows())
                                    .map(|r| (pts[(r, 0)], pts[(r, 1)]))
                                    .collect(),
                            ))
                        }
                        Outcome::Unreachable { .. } => None,
                    })
                    .collect()
            })
            .unwrap_or_default();
        let cursor = objects
            .get(self.object)
            .and_then(|o| o.1.get(self.cursor))
            .map(|&i| (xy[(i, 0)], xy[(i, 1)]));
        // The start being chosen, else the shown pair's start; the pair's goal beside it.
        let start = self
            .start
            .or(pair.map(|p| p.a))
            .map(|i| (xy[(i, 0)], xy[(i, 1)]));
        let goal = pair
            .filter(|_| self.start.is_none())
            .map(|p| (xy[(p.b, 0)], xy[(p.b, 1)]));
        let dims = if run.codes.ncols() > 2 {
            format!("PCA projection of d_z = {}", run.codes.ncols())
        } else {
            "z1 × z2".to_string()
        };
        let selected = self.object;
        // The key: each drawn path's algorithm in its colour, then the marks.
        let mut entries: Vec<(String, Color)> = paths
            .iter()
            .map(|(k, _)| {
                (
                    format!("{} {}", PATH_LETTERS[*k], Algorithm::ALL[*k].id()),
                    PATH_COLOURS[*k],
                )
            })
            .collect();
        entries.push(("S start grasp".into(), Color::LightGreen));
        if goal.is_some() {
            entries.push(("T goal grasp".into(), Color::LightMagenta));
        }
        entries.push(("◆ cursor".into(), Color::Yellow));
        if !sample_marks.is_empty() {
            entries.push(("+ sample held".into(), Color::LightGreen));
            entries.push(("x sample not held".into(), Color::LightRed));
        }
        // The scatter's colours are per object; the chosen one is white, by name.
        let chosen = objects
            .get(self.object)
            .and_then(|(o, _)| synergy_hands::object(*o))
            .map_or("chosen object".to_string(), |o| {
                format!("{} (chosen)", o.name)
            });
        // Every object in its colour when the key has the room (tall screens), else the
        // chosen one alone.
        let mut every = entries.clone();
        for (k, (o, _)) in objects.iter().enumerate() {
            let name = synergy_hands::object(*o).map_or("?", |x| x.name);
            every.push((
                name.to_string(),
                if k == self.object {
                    Color::White
                } else {
                    colour(k)
                },
            ));
        }
        entries.push((chosen, Color::White));
        let (plot, legend, entries) = match split_for_legend(plot, &every, 30) {
            (p, Some(l)) => (p, Some(l), every),
            _ => {
                let (p, l) = split_for_legend(plot, &entries, 30);
                (p, l, entries)
            }
        };
        if let Some(l) = legend {
            draw_legend(f, l, &entries, "•");
        }
        // Where each path's letter goes: on one of its points, in a character cell no other
        // mark (S, T, the cursor, another letter) takes or touches, trying the point at
        // a share of the way that differs per algorithm first.
        let (bx, by) = ([x0 - px, x1 + px], [y0 - py, y1 + py]);
        let inner = (
            plot.width.saturating_sub(2).max(1),
            plot.height.saturating_sub(2).max(1),
        );
        let cell = |(x, y): (f64, f64)| -> (i32, i32) {
            let c = (x - bx[0]) / (bx[1] - bx[0]) * f64::from(inner.0 - 1);
            let r = (by[1] - y) / (by[1] - by[0]) * f64::from(inner.1 - 1);
            // As ratatui's canvas places a label: truncated toward the top left.
            (c.floor() as i32, r.floor() as i32)
        };
        let mut taken: Vec<(i32, i32)> = [start, goal, cursor]
            .into_iter()
            .flatten()
            .chain(sample_marks.iter().map(|m| m.0))
            .map(cell)
            .collect();
        let mut letters: Vec<((f64, f64), usize)> = Vec::new();
        for (k, pts) in &paths {
            if pts.len() < 2 {
                continue;
            }
            let along = |share: f64| {
                let t = share * (pts.len() - 1) as f64;
                let i = (t.floor() as usize).min(pts.len() - 2);
                let f = t - i as f64;
                let (a, b) = (pts[i], pts[i + 1]);
                (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
            };
            let first = (*k + 1) as f64 / (PATH_LETTERS.len() + 1) as f64;
            let tries = std::iter::once(first).chain((1..40).map(|j| f64::from(j) / 40.0));
            let free = |p: (f64, f64)| {
                let (c, r) = cell(p);
                !taken.iter().any(|&(tc, tr)| tr == r && (tc - c).abs() <= 1)
            };
            let at = tries
                .map(along)
                .find(|p| free(*p))
                .unwrap_or_else(|| along(first));
            taken.push(cell(at));
            letters.push((at, *k));
        }
        f.render_widget(
            Canvas::default()
                .block(Block::bordered().title(format!(
                    " Run {} codes ({dims}), coloured by object ",
                    run.id
                )))
                .marker(crate::tui::widgets::plot_marker())
                .x_bounds(bx)
                .y_bounds(by)
                .paint(move |ctx| {
                    for (k, pts) in &by_colour {
                        // The chosen object's codes stand out; the rest stay in their colour.
                        let c = if *k == selected {
                            Color::White
                        } else {
                            colour(*k)
                        };
                        ctx.draw(&Points {
                            coords: pts,
                            color: c,
                        });
                    }
                    ctx.layer();
                    for (k, pts) in &paths {
                        for w in pts.windows(2) {
                            ctx.draw(&CLine {
                                x1: w[0].0,
                                y1: w[0].1,
                                x2: w[1].0,
                                y2: w[1].1,
                                color: PATH_COLOURS[*k],
                            });
                        }
                    }
                    // Each path's letter where it was placed above.
                    for ((x, y), k) in &letters {
                        let letter = PATH_LETTERS[*k].to_string();
                        ctx.print(*x, *y, Line::from(letter.bold().fg(PATH_COLOURS[*k])));
                    }
                    for ((x, y), held) in &sample_marks {
                        let mark = if *held {
                            "+".bold().light_green()
                        } else {
                            "x".bold().light_red()
                        };
                        ctx.print(*x, *y, Line::from(mark));
                    }
                    if let Some((x, y)) = goal {
                        ctx.print(x, y, Line::from("T".bold().light_magenta()));
                    }
                    if let Some((x, y)) = start {
                        ctx.print(x, y, Line::from("S".bold().light_green()));
                    }
                    if let Some((x, y)) = cursor {
                        ctx.print(x, y, Line::from("◆".bold().yellow()));
                    }
                }),
            plot,
        );

        let width = usize::from(side.width.saturating_sub(2));
        let (list, table) = match sampled.map(|s| (s, sample_lines(s, width))) {
            Some((sampled, lines)) => {
                let [l, s, t] = Layout::vertical([
                    Constraint::Min(3),
                    Constraint::Length(lines.len() as u16 + 2),
                    Constraint::Length(8),
                ])
                .areas(side);
                f.render_widget(
                    Paragraph::new(lines).block(
                        Block::bordered().title(format!(" Prior samples · seed {} ", sampled.seed)),
                    ),
                    s,
                );
                (l, t)
            }
            None => {
                let [l, t] =
                    Layout::vertical([Constraint::Min(5), Constraint::Length(8)]).areas(side);
                (l, t)
            }
        };
        let (object, grasps) = objects
            .get(self.object)
            .map_or((0, &[][..]), |(o, g)| (*o, g.as_slice()));
        let name = synergy_hands::object(object).map_or("?", |o| o.name);
        let visible = list.height.saturating_sub(2) as usize;
        let first = self.cursor.saturating_sub(visible.saturating_sub(1));
        let rows: Vec<Row> = grasps
            .iter()
            .enumerate()
            .skip(first)
            .take(visible.max(1))
            .map(|(k, &i)| {
                let gt =
                    synergy_hands::grasp_type(run.data.labels()[i].grasp).map_or("?", |g| g.name);
                let mark = if Some(i) == self.start {
                    "S"
                } else if pair.is_some_and(|p| p.a == i) {
                    "a"
                } else if pair.is_some_and(|p| p.b == i) {
                    "b"
                } else {
                    ""
                };
                Row::new(vec![mark.to_string(), i.to_string(), gt.to_string()])
                    .style(highlight(k == self.cursor))
            })
            .collect();
        f.render_widget(
            Table::new(
                rows,
                [
                    Constraint::Length(1),
                    Constraint::Length(4),
                    Constraint::Min(0),
                ],
            )
            .block(Block::bordered().title(format!(
                " {name} ({}/{}) · {} grasps ",
                self.object + 1,
                objects.len(),
                grasps.len()
            ))),
            list,
        );
        let rows: Vec<Row> = Algorithm::ALL
            .iter()
            .enumerate()
            .map(|(k, alg)| {
                let (s, n) = match pair.map(|p| &p.paths[k]) {
                    Some(Outcome::Reached(p)) => {
                        (format!("{:.1}", p.smoothness), p.latent.nrows().to_string())
                    }
                    Some(Outcome::Unreachable { .. }) => ("unreachable".into(), "—".into()),
                    None => ("—".into(), "—".into()),
                };
                let chosen = if *alg == wb.algorithm { "▶" } else { " " };
                Row::new(vec![
                    format!("{chosen}{} {}", PATH_LETTERS[k], alg.id()),
                    s,
                    n,
                ])
                .style(Style::default().fg(PATH_COLOURS[k]))
            })
            .collect();
        let title = match pair {
            Some(p) => format!(" Paths {} → {} ", p.a, p.b),
            None => " Paths (Enter start, Enter goal) ".to_string(),
        };
        f.render_widget(
            Table::new(
                rows,
                [
                    Constraint::Min(18),
                    Constraint::Length(11),
                    Constraint::Length(6),
                ],
            )
            .header(Row::new(vec!["algorithm", "smooth. °", "points"]).bold())
            .block(Block::bordered().title(title)),
            table,
        );
    }
}

/// The sampled grasps' panel, `width` wide: how many held (with the share's interval), how
/// near they lie to recorded grasps, and which grasp types the held ones are nearest to.
fn sample_lines(sampled: &Sampled, width: usize) -> Vec<Line<'static>> {
    let n = sampled.samples.len();
    let held: Vec<&ObjectSample> = sampled.samples.iter().filter(|s| s.held).collect();
    let (lo, hi) = crate::eval::stats::wilson_interval(held.len(), n);
    let distances: Vec<f64> = sampled.samples.iter().map(|s| s.nearest_deg).collect();
    let median = crate::eval::stats::Stats::of(&distances).map_or(0.0, |s| s.median);
    let mut types: std::collections::BTreeMap<&str, usize> = Default::default();
    for s in &held {
        let t = synergy_hands::grasp_type(s.grasp_type).map_or("?", |g| g.name);
        *types.entry(t).or_default() += 1;
    }
    let mut by_count: Vec<(&str, usize)> = types.into_iter().collect();
    by_count.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    let kinds = if by_count.is_empty() {
        "none held".to_string()
    } else {
        by_count
            .iter()
            .map(|(t, k)| format!("{t} {k}"))
            .collect::<Vec<_>>()
            .join(" · ")
    };
    let mut lines = vec![
        Line::from(format!(
            "held {} of {n} ({:.0}–{:.0} %, 95 %)",
            held.len(),
            100.0 * lo,
            100.0 * hi
        )),
        Line::from(format!("nearest recorded grasp: {median:.1}° (median)")),
    ];
    let kinds = format!("types held (nearest grasp's): {kinds}");
    lines.extend(
        wrap_words(&kinds, width.max(10))
            .into_iter()
            .map(Line::from),
    );
    lines
}

fn pick(wb: &mut Workbench, a: usize, b: usize) -> Action {
    match wb.choose_pair(a, b) {
        Ok(()) => Action::Info(format!(
            "paths from grasp {a} to {b} found; a chooses the one Regrasp uses ({})",
            wb.algorithm.id()
        )),
        Err(e) => Action::Error(e),
    }
}

impl crate::tui::screen::Screen for LatentScreen {
    fn keys(&self) -> KeyHelp {
        Self::KEYS
    }

    fn handle_key(
        &mut self,
        key: KeyEvent,
        wb: &mut Workbench,
        job: Option<crate::tui::jobs::Kind>,
    ) -> Action {
        LatentScreen::handle_key(self, key, wb, job)
    }

    fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action {
        LatentScreen::on_prompt(self, id, value, wb)
    }

    fn draw(
        &mut self,
        f: &mut Frame,
        area: Rect,
        wb: &mut Workbench,
        _job: Option<&crate::tui::jobs::Job>,
    ) {
        LatentScreen::draw(self, f, area, wb)
    }
}
