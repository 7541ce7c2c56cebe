//! Small drawing pieces shared by the screens: the text prompt with path completion, the
//! half-block image preview, text bars, colours and popup placement.

use std::path::Path;

use ratatui::buffer::Buffer;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::widgets::Widget;
use synergy_hands::render::Frame as Image;

/// A model id as short as it can be while staying distinct: `metric1-object-spread` is
/// `m1-object-spread`; other ids (`pca`, `original`, a user's metric) are kept.
pub fn short_model(id: &str) -> String {
    match id.strip_prefix("metric") {
        Some(rest) if rest.starts_with(|c: char| c.is_ascii_digit()) => format!("m{rest}"),
        _ => id.to_string(),
    }
}

/// Split `area` into a chart and, to its right, a legend of `entries` (a mark and a name a
/// line, in the entry's colour), so the legend never covers the data. No legend when the
/// chart would be left narrower than `min_chart` columns or the entries do not fit in height.
pub fn split_for_legend(
    area: Rect,
    entries: &[(String, Color)],
    min_chart: u16,
) -> (Rect, Option<Rect>) {
    let longest = entries
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0) as u16;
    let width = longest + 4; // mark, space, borders
    let fits_height = entries.len() as u16 + 2 <= area.height;
    if entries.is_empty() || !fits_height || area.width < min_chart + width {
        return (area, None);
    }
    let chart = Rect::new(area.x, area.y, area.width - width, area.height);
    let legend = Rect::new(
        area.x + area.width - width,
        area.y,
        width,
        (entries.len() as u16 + 2).min(area.height),
    );
    (chart, Some(legend))
}

/// Draw a legend made by [`split_for_legend`].
pub fn draw_legend(f: &mut ratatui::Frame, area: Rect, entries: &[(String, Color)], mark: &str) {
    let lines: Vec<ratatui::text::Line> = entries
        .iter()
        .map(|(name, c)| {
            ratatui::text::Line::from(vec![
                ratatui::text::Span::styled(format!("{mark} "), Style::new().fg(*c)),
                ratatui::text::Span::styled(name.clone(), Style::new().fg(*c)),
            ])
        })
        .collect();
    f.render_widget(
        ratatui::widgets::Paragraph::new(lines)
            .block(ratatui::widgets::Block::bordered().title(" key ")),
        area,
    );
}

/// The style of a list row or table cell: reversed when it is the chosen one.
pub fn highlight(chosen: bool) -> Style {
    if chosen {
        Style::new().add_modifier(Modifier::REVERSED)
    } else {
        Style::new()
    }
}

/// The colour of series `i`: the PNG plots' palette ([`crate::plot::PALETTE`]), so a series
/// is the same colour on screen and in `loss.png` or a sweep's figures (blue MSE, orange KL, …).
pub fn colour(i: usize) -> Color {
    let [r, g, b] = crate::plot::PALETTE[i % crate::plot::PALETTE.len()].0;
    Color::Rgb(r, g, b)
}

/// A `w`×`h` rectangle centred in `area` (clipped to it).
pub fn centred(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect::new(
        area.x + (area.width - w) / 2,
        area.y + (area.height - h) / 2,
        w,
        h,
    )
}

/// `value` of `max` as a bar of `width` cells (eighth blocks for the last cell).
pub fn bar(value: f64, max: f64, width: usize) -> String {
    const EIGHTHS: [char; 8] = [' ', '▏', '▎', '▍', '▌', '▋', '▊', '▉'];
    if max.is_nan() || max <= 0.0 || width == 0 {
        return String::new();
    }
    let cells = (value / max).clamp(0.0, 1.0) * width as f64;
    let full = cells.floor() as usize;
    let mut s = "█".repeat(full);
    let rest = ((cells - full as f64) * 8.0).floor() as usize;
    if full < width && rest > 0 {
        s.push(EIGHTHS[rest]);
    }
    s
}

/// A joint's range as a track of `width` cells: `·` the joint's limits, `━` the data's
/// min..max, `┃` the mean.
pub fn range_track(lo: f64, hi: f64, min: f64, mean: f64, max: f64, width: usize) -> String {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let at = |v: f64| (((v - lo) / span).clamp(0.0, 1.0) * (width.max(1) - 1) as f64).round();
    let (a, m, b) = (at(min) as usize, at(mean) as usize, at(max) as usize);
    (0..width)
        .map(|k| {
            if k == m {
                '┃'
            } else if (a..=b).contains(&k) {
                '━'
            } else {
                '·'
            }
        })
        .collect()
}

/// A one-line text field with a cursor; for paths, Tab completes from the file system.
#[derive(Debug, Clone, Default)]
pub struct TextInput {
    /// The text.
    pub value: String,
    /// Cursor position in characters.
    cursor: usize,
    /// Whether Tab completes paths.
    pub paths: bool,
    /// Candidates shown after an ambiguous completion.
    pub candidates: Vec<String>,
}

/// `~` or `~/…` with the home folder (`$HOME`) put in; anything else as it is.
pub fn expand_home(text: &str) -> String {
    match (text.strip_prefix('~'), std::env::var_os("HOME")) {
        (Some(rest), Some(home)) if rest.is_empty() || rest.starts_with('/') => {
            format!("{}{rest}", home.to_string_lossy().trim_end_matches('/'))
        }
        _ => text.to_string(),
    }
}

/// What a key did to a text field.
#[derive(Debug, PartialEq, Eq)]
pub enum InputResult {
    /// Keep editing.
    Editing,
    /// Enter: take the value.
    Submit,
    /// Esc: drop it.
    Cancel,
}

impl TextInput {
    /// A field holding `value`, cursor at the end.
    pub fn new(value: &str, paths: bool) -> Self {
        Self {
            value: value.to_string(),
            cursor: value.chars().count(),
            paths,
            candidates: Vec::new(),
        }
    }

    fn byte_at(&self, chars: usize) -> usize {
        self.value
            .char_indices()
            .nth(chars)
            .map_or(self.value.len(), |(i, _)| i)
    }

    /// Apply a key.
    pub fn handle(&mut self, key: KeyEvent) -> InputResult {
        match key.code {
            KeyCode::Enter => return InputResult::Submit,
            KeyCode::Esc => return InputResult::Cancel,
            // Readline's line editing: Ctrl-U kills to the start, Ctrl-K to the end, Ctrl-W the
            // word before the cursor, Ctrl-A / Ctrl-E jump to the start / end, Ctrl-H deletes
            // back; Alt-B / Alt-F move a word. Other control or alt chords type nothing.
            KeyCode::Char(c) if key.modifiers.contains(KeyModifiers::CONTROL) => {
                let at = self.byte_at(self.cursor);
                match c {
                    'u' => {
                        self.value.drain(..at);
                        self.cursor = 0;
                    }
                    'k' => self.value.truncate(at),
                    'a' => self.cursor = 0,
                    'e' => self.cursor = self.value.chars().count(),
                    'h' if self.cursor > 0 => {
                        self.cursor -= 1;
                        let at = self.byte_at(self.cursor);
                        self.value.remove(at);
                    }
                    'w' => {
                        let start = self.word_start();
                        let from = self.byte_at(start);
                        self.value.drain(from..at);
                        self.cursor = start;
                    }
                    _ => {}
                }
            }
            KeyCode::Char(c) if key.modifiers.contains(KeyModifiers::ALT) => match c {
                'b' => self.cursor = self.word_start(),
                'f' => self.cursor = self.word_end(),
                _ => {}
            },
            KeyCode::Char(c) => {
                let at = self.byte_at(self.cursor);
                self.value.insert(at, c);
                self.cursor += 1;
            }
            KeyCode::Backspace if self.cursor > 0 => {
                self.cursor -= 1;
                let at = self.byte_at(self.cursor);
                self.value.remove(at);
            }
            KeyCode::Delete if self.cursor < self.value.chars().count() => {
                let at = self.byte_at(self.cursor);
                self.value.remove(at);
            }
            KeyCode::Left => self.cursor = self.cursor.saturating_sub(1),
            KeyCode::Right => self.cursor = (self.cursor + 1).min(self.value.chars().count()),
            KeyCode::Home => self.cursor = 0,
            KeyCode::End => self.cursor = self.value.chars().count(),
            KeyCode::Tab if self.paths => self.complete(),
            _ => {}
        }
        InputResult::Editing
    }

    /// Where the word before the cursor starts (words end at spaces, `/`, `,` and `=`).
    fn word_start(&self) -> usize {
        let chars: Vec<char> = self.value.chars().collect();
        let sep = |c: char| c == ' ' || c == '/' || c == ',' || c == '=';
        let mut i = self.cursor;
        while i > 0 && sep(chars[i - 1]) {
            i -= 1;
        }
        while i > 0 && !sep(chars[i - 1]) {
            i -= 1;
        }
        i
    }

    /// Where the word after the cursor ends.
    fn word_end(&self) -> usize {
        let chars: Vec<char> = self.value.chars().collect();
        let sep = |c: char| c == ' ' || c == '/' || c == ',' || c == '=';
        let mut i = self.cursor;
        while i < chars.len() && sep(chars[i]) {
            i += 1;
        }
        while i < chars.len() && !sep(chars[i]) {
            i += 1;
        }
        i
    }

    /// Complete the path to the longest common prefix of the entries it starts; list them
    /// when several remain.
    /// The text as the program takes it: for paths, a leading `~` is the home folder
    /// (`$HOME`), as in a shell.
    pub fn submitted(&self) -> String {
        if self.paths {
            expand_home(&self.value)
        } else {
            self.value.clone()
        }
    }

    fn complete(&mut self) {
        // `~/…` completes in the home folder, and stays written as `~/…`.
        if self.value == "~" {
            self.value.push('/');
        }
        let home = expand_home("~");
        if self.value.starts_with("~/") && home != "~" {
            self.value = format!("{home}{}", &self.value[1..]);
            self.complete_expanded();
            if let Some(rest) = self.value.strip_prefix(home.as_str()) {
                self.value = format!("~{rest}");
            }
            self.cursor = self.value.chars().count();
            return;
        }
        self.complete_expanded();
    }

    fn complete_expanded(&mut self) {
        let (dir, stem) = match self.value.rfind('/') {
            Some(i) => (&self.value[..=i], &self.value[i + 1..]),
            None => ("", self.value.as_str()),
        };
        let read = if dir.is_empty() { "." } else { dir };
        let Ok(entries) = std::fs::read_dir(read) else {
            self.candidates = vec![format!("cannot read folder {read}")];
            return;
        };
        let mut names: Vec<String> = entries
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let mut name = e.file_name().to_string_lossy().into_owned();
                if !name.starts_with(stem) || (name.starts_with('.') && !stem.starts_with('.')) {
                    return None;
                }
                if e.path().is_dir() {
                    name.push('/');
                }
                Some(name)
            })
            .collect();
        names.sort();
        let Some(first) = names.first() else {
            self.candidates = vec![format!("nothing in {read} starts with '{stem}'")];
            return;
        };
        let common = names.iter().fold(first.clone(), |acc, n| {
            acc.chars()
                .zip(n.chars())
                .take_while(|(a, b)| a == b)
                .map(|(a, _)| a)
                .collect()
        });
        self.value = format!("{dir}{common}");
        self.cursor = self.value.chars().count();
        self.candidates = if names.len() > 1 { names } else { Vec::new() };
    }

    /// The text with a visible cursor, for drawing.
    pub fn display(&self) -> (String, usize) {
        (self.value.clone(), self.cursor)
    }
}

/// A frame drawn with upper-half blocks: each cell shows two pixels, the upper as the
/// foreground colour and the lower as the background, so it works over plain SSH in any
/// true-colour terminal. The image is scaled to fit, keeping its aspect ratio.
pub struct HalfBlockImage<'a>(pub &'a Image);

impl Widget for HalfBlockImage<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let img = self.0;
        if area.width == 0 || area.height == 0 || img.width == 0 || img.height == 0 {
            return;
        }
        // Terminal cells are about twice as tall as wide: one cell = 1 × 2 pixels of output.
        let (cols, rows) = (area.width as f64, area.height as f64 * 2.0);
        let scale = (cols / img.width as f64).min(rows / img.height as f64);
        let (w, h) = (
            ((img.width as f64 * scale) as u16).max(1),
            ((img.height as f64 * scale) as u16).max(2),
        );
        let x0 = area.x + (area.width - w.min(area.width)) / 2;
        let pixel = |px: u16, py: u16| -> Color {
            // Box-average the source pixels under the output pixel.
            let (sx0, sx1) = (
                (px as f64 / scale) as u32,
                (((px + 1) as f64 / scale) as u32).max(px as u32 + 1),
            );
            let (sy0, sy1) = (
                (py as f64 / scale) as u32,
                (((py + 1) as f64 / scale) as u32).max(py as u32 + 1),
            );
            let (mut r, mut g, mut b, mut n) = (0u32, 0u32, 0u32, 0u32);
            for y in sy0..sy1.min(img.height) {
                for x in sx0..sx1.min(img.width) {
                    let i = ((y * img.width + x) * 3) as usize;
                    r += img.rgb[i] as u32;
                    g += img.rgb[i + 1] as u32;
                    b += img.rgb[i + 2] as u32;
                    n += 1;
                }
            }
            let n = n.max(1);
            Color::Rgb((r / n) as u8, (g / n) as u8, (b / n) as u8)
        };
        for cy in 0..(h / 2).min(area.height) {
            for cx in 0..w.min(area.width) {
                let cell = &mut buf[(x0 + cx, area.y + cy)];
                cell.set_symbol("▀");
                cell.set_style(
                    Style::default()
                        .fg(pixel(cx, cy * 2))
                        .bg(pixel(cx, cy * 2 + 1)),
                );
            }
        }
    }
}

/// `path` shown relative to the current folder when it lies inside it.
pub fn short_path(path: &Path) -> String {
    std::env::current_dir()
        .ok()
        .and_then(|cwd| {
            path.strip_prefix(&cwd)
                .ok()
                .map(|p| p.display().to_string())
        })
        .unwrap_or_else(|| path.display().to_string())
}

/// The canvas marker for plots: braille dots (fine, 2×4 per cell) where the terminal can
/// draw them, else whole blocks, which the Linux console's font and non-UTF-8 locales have.
/// An unset locale counts as UTF-8 (as most terminals are); `LANG=C` or `TERM=linux` do not.
pub fn plot_marker() -> ratatui::symbols::Marker {
    // Read once: the environment does not change under a running workbench, and plots are
    // drawn every frame.
    static MARKER: std::sync::OnceLock<ratatui::symbols::Marker> = std::sync::OnceLock::new();
    *MARKER.get_or_init(|| {
        let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
        let locale = var("LC_ALL")
            .or_else(|| var("LC_CTYPE"))
            .or_else(|| var("LANG"));
        marker_for(locale.as_deref(), var("TERM").as_deref())
    })
}

/// [`plot_marker`] for a locale and a terminal name (separate so that it can be tested).
fn marker_for(locale: Option<&str>, term: Option<&str>) -> ratatui::symbols::Marker {
    let utf8 = locale.is_none_or(|l| {
        let l = l.to_ascii_lowercase();
        l.contains("utf-8") || l.contains("utf8")
    });
    if utf8 && term != Some("linux") {
        ratatui::symbols::Marker::Braille
    } else {
        ratatui::symbols::Marker::Block
    }
}

/// `text` in lines of at most `width` characters, broken between words; a word longer than
/// the width is broken across lines, never cut.
pub fn wrap_words(text: &str, width: usize) -> Vec<String> {
    let width = width.max(1);
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let mut word: Vec<char> = word.chars().collect();
        let len = lines.last().map_or(0, |l| l.chars().count());
        if len > 0 && len + 1 + word.len() <= width {
            lines.last_mut().expect("one line at least").push(' ');
        } else if len > 0 {
            lines.push(String::new());
        }
        while word.len() > width {
            let rest = word.split_off(width);
            lines.last_mut().expect("one line at least").extend(word);
            lines.push(String::new());
            word = rest;
        }
        lines.last_mut().expect("one line at least").extend(word);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::symbols::Marker;

    #[test]
    fn prompts_edit_like_readline() {
        let ctrl = |c| KeyEvent::new(KeyCode::Char(c), KeyModifiers::CONTROL);
        let alt = |c| KeyEvent::new(KeyCode::Char(c), KeyModifiers::ALT);
        let mut t = TextInput::new("data/icub.csv", false);
        t.handle(ctrl('w'));
        assert_eq!(t.value, "data/");
        t.handle(ctrl('a'));
        t.handle(KeyEvent::new(KeyCode::Char('x'), KeyModifiers::NONE));
        assert_eq!(t.value, "xdata/");
        t.handle(ctrl('k'));
        assert_eq!(t.value, "x");
        t.handle(ctrl('e'));
        t.handle(ctrl('h'));
        assert_eq!(t.value, "");
        let mut t = TextInput::new("alpha=1,beta=2", false);
        t.handle(alt('b'));
        t.handle(alt('b'));
        t.handle(ctrl('u'));
        assert_eq!(t.value, "beta=2");
        t.handle(alt('f'));
        assert_eq!(t.cursor, 4);
        // Control and alt chords never type their letter.
        t.handle(ctrl('z'));
        t.handle(alt('z'));
        assert_eq!(t.value, "beta=2");
    }

    #[test]
    fn a_leading_tilde_is_the_home_folder_in_paths_only() {
        let home = std::env::var("HOME").expect("HOME is set where tests run");
        let home = home.trim_end_matches('/');
        assert_eq!(expand_home("~/runs/a"), format!("{home}/runs/a"));
        assert_eq!(expand_home("~"), home);
        // Not a home folder: another user's, a tilde inside, a plain path.
        assert_eq!(expand_home("~bob/x"), "~bob/x");
        assert_eq!(expand_home("a/~/b"), "a/~/b");
        assert_eq!(
            TextInput::new("~/d.csv", true).submitted(),
            format!("{home}/d.csv")
        );
        assert_eq!(TextInput::new("~/d.csv", false).submitted(), "~/d.csv");
    }

    #[test]
    fn bars_and_tracks_have_their_width() {
        assert_eq!(bar(5.0, 10.0, 4), "██");
        assert_eq!(bar(10.0, 10.0, 4), "████");
        assert_eq!(bar(1.0, 8.0, 1), "▏");
        assert_eq!(bar(1.0, 0.0, 4), "");
        let t = range_track(0.0, 100.0, 0.0, 50.0, 100.0, 11);
        assert_eq!(t, "━━━━━┃━━━━━");
        let t = range_track(0.0, 100.0, 50.0, 60.0, 70.0, 11);
        assert_eq!(t, "·····━┃━···");
    }

    #[test]
    fn text_input_edits_and_completes_paths() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("grasps_a.csv"), "").unwrap();
        std::fs::write(dir.path().join("grasps_b.csv"), "").unwrap();
        std::fs::create_dir(dir.path().join("other")).unwrap();
        let base = format!("{}/", dir.path().display());
        let mut t = TextInput::new(&format!("{base}g"), true);
        let key = |c| KeyEvent::new(c, KeyModifiers::NONE);
        assert_eq!(t.handle(key(KeyCode::Tab)), InputResult::Editing);
        assert_eq!(t.value, format!("{base}grasps_"));
        assert_eq!(t.candidates, vec!["grasps_a.csv", "grasps_b.csv"]);
        t.handle(key(KeyCode::Char('b')));
        t.handle(key(KeyCode::Tab));
        assert_eq!(t.value, format!("{base}grasps_b.csv"));
        t.handle(key(KeyCode::Backspace));
        t.handle(key(KeyCode::Home));
        t.handle(key(KeyCode::Delete));
        assert_eq!(t.value, format!("{base}grasps_b.cs")[1..]);
        assert_eq!(t.handle(key(KeyCode::Enter)), InputResult::Submit);
        // Ctrl-U kills back to the start: nothing at the start, everything from the end.
        t.handle(KeyEvent::new(KeyCode::Char('u'), KeyModifiers::CONTROL));
        assert_eq!(t.value, format!("{base}grasps_b.cs")[1..]);
        t.handle(key(KeyCode::End));
        t.handle(KeyEvent::new(KeyCode::Char('u'), KeyModifiers::CONTROL));
        assert_eq!(t.value, "");
        let mut o = TextInput::new(&format!("{base}o"), true);
        o.handle(key(KeyCode::Tab));
        assert_eq!(o.value, format!("{base}other/"));
    }

    #[test]
    fn half_blocks_show_the_upper_and_lower_pixel() {
        // 2×2 image: top row red, bottom row blue, drawn into 2×1 cells.
        let img = Image {
            width: 2,
            height: 2,
            rgb: vec![255, 0, 0, 255, 0, 0, 0, 0, 255, 0, 0, 255],
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 2, 1));
        HalfBlockImage(&img).render(buf.area, &mut buf);
        let c = &buf[(0, 0)];
        assert_eq!(c.symbol(), "▀");
        assert_eq!(c.fg, Color::Rgb(255, 0, 0));
        assert_eq!(c.bg, Color::Rgb(0, 0, 255));
    }

    #[test]
    fn braille_only_where_the_terminal_can_draw_it() {
        assert_eq!(
            marker_for(Some("en_GB.UTF-8"), Some("xterm-256color")),
            Marker::Braille
        );
        assert_eq!(marker_for(Some("C.utf8"), Some("tmux")), Marker::Braille);
        assert_eq!(marker_for(None, None), Marker::Braille);
        assert_eq!(marker_for(Some("C"), Some("xterm")), Marker::Block);
        assert_eq!(marker_for(Some("POSIX"), None), Marker::Block);
        assert_eq!(
            marker_for(Some("en_US.UTF-8"), Some("linux")),
            Marker::Block
        );
    }

    #[test]
    fn words_wrap_at_the_width_and_no_line_is_longer() {
        assert_eq!(
            wrap_words("choose the list to scroll: objects, grasp types", 20),
            vec!["choose the list to", "scroll: objects,", "grasp types"]
        );
        assert_eq!(wrap_words("short", 20), vec!["short"]);
        assert_eq!(wrap_words("", 20), vec![""]);
        // A word longer than the width is broken, every character kept.
        let long = wrap_words("a verylongwordthatdoesnotfit here", 8);
        assert_eq!(
            long,
            vec!["a", "verylong", "wordthat", "doesnotf", "it here"]
        );
    }

    /// Twenty series (the objects of the catalogue, an iCub's joints) never share a colour.
    #[test]
    fn twenty_series_have_twenty_colours() {
        let all: Vec<_> = (0..20).map(colour).collect();
        for (i, a) in all.iter().enumerate() {
            assert!(!all[..i].contains(a), "series {i} repeats a colour: {a:?}");
        }
    }
}
