//! Scripted key replay: run the workbench on a headless terminal (ratatui's `TestBackend`)
//! from a plain-text script of keys and directives, for tests and automation.
//!
//! A script line is a comment (`#`), a directive, or keys separated by spaces (see
//! [`super::keys::parse`]). Directives:
//!
//! - `type TEXT`: type the text literally (spaces included);
//! - `wait [SECONDS]`: wait until no job runs and no G is being computed (timeout SECONDS, else
//!   the current `timeout`);
//! - `wait-for TEXT`: wait until the screen shows TEXT (within the current `timeout`);
//! - `timeout SECONDS`: the timeout of later `wait` and `wait-for` lines (default 600 s);
//! - `assert TEXT` / `assert-not TEXT`: the screen must (not) contain TEXT;
//! - `dump NAME`: write the screen to DIR/NAME.txt (DIR from `--dump`, else `.`);
//! - `sleep MILLISECONDS`; `resize WxH` (20x5 to [`MAX_SIZE`]);
//! - `click COLUMN ROW` (a left click, 0-based cells), `scroll up|down [COLUMN ROW]` (the wheel).
//!
//! A line after the workbench has quit fails the script: it could not have run.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ratatui::backend::TestBackend;
use ratatui::crossterm::event::KeyEvent;
use ratatui::Terminal;

use super::app::App;
use super::keys;

/// One step of a script.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Press these keys in turn.
    Keys(Vec<KeyEvent>),
    /// Type a text.
    Type(String),
    /// Wait for the job to end, at most this long.
    Wait(Duration),
    /// Wait for a text on the screen, at most this long.
    WaitFor(String, Duration),
    /// The screen must contain the text (`present`), or must not.
    Assert {
        /// The text.
        text: String,
        /// Whether it must be there.
        present: bool,
    },
    /// Write the screen to NAME.txt.
    Dump(String),
    /// Pause.
    Sleep(Duration),
    /// Change the terminal size.
    Resize(u16, u16),
    /// A mouse event.
    Mouse(ratatui::crossterm::event::MouseEvent),
}

/// A parsed script line.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptLine {
    /// 1-based line number.
    pub number: usize,
    /// The line as written.
    pub text: String,
    /// What it does.
    pub step: Step,
}

const DEFAULT_TIMEOUT: Duration = Duration::from_secs(600);

/// The largest headless terminal, columns × rows (a screen buffer is a few bytes a cell).
pub const MAX_SIZE: (u16, u16) = (1000, 500);

/// Parse `WxH`, 20x5 to [`MAX_SIZE`].
pub fn parse_size(s: &str) -> Result<(u16, u16), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not a size: expected WIDTHxHEIGHT, like 120x40"))?;
    match (w.trim().parse::<u16>(), h.trim().parse::<u16>()) {
        (Ok(w), Ok(h)) if (20..=MAX_SIZE.0).contains(&w) && (5..=MAX_SIZE.1).contains(&h) => {
            Ok((w, h))
        }
        _ => Err(format!(
            "'{s}' is not a size: expected WIDTHxHEIGHT from 20x5 to {}x{}, like 120x40",
            MAX_SIZE.0, MAX_SIZE.1
        )),
    }
}

/// Parse a whole script; errors name the file and line.
pub fn parse(file: &Path, text: &str) -> Result<Vec<ScriptLine>, String> {
    let mut out = Vec::new();
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut timeout = DEFAULT_TIMEOUT;
    for (i, raw) in text.lines().enumerate() {
        let number = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = |e: String| format!("{}:{number}: {e}", file.display());
        let (word, rest) = line.split_once(' ').unwrap_or((line, ""));
        let rest_raw = raw.trim_start().split_once(' ').map_or("", |(_, r)| r);
        let need = |what: &str| {
            if rest.trim().is_empty() {
                Err(at(format!("`{word}` needs {what}")))
            } else {
                Ok(rest.trim().to_string())
            }
        };
        let step = match word {
            "type" => Step::Type(rest_raw.to_string()),
            "timeout" => match rest.trim().parse::<f64>() {
                Ok(s) if s > 0.0 && s <= 86_400.0 => {
                    timeout = Duration::from_secs_f64(s);
                    continue;
                }
                _ => {
                    return Err(at(format!(
                        "`timeout` takes seconds more than 0 and at most 86400 (a day), got '{}'",
                        rest.trim()
                    )))
                }
            },
            "wait" if rest.trim().is_empty() => Step::Wait(timeout),
            "wait" => match rest.trim().parse::<f64>() {
                Ok(s) if s > 0.0 && s <= 86_400.0 => Step::Wait(Duration::from_secs_f64(s)),
                _ => {
                    return Err(at(format!(
                        "`wait` takes seconds more than 0 and at most 86400 (a day), got '{}'",
                        rest.trim()
                    )))
                }
            },
            "wait-for" => Step::WaitFor(need("a text")?, timeout),
            "assert" => Step::Assert {
                text: need("a text")?,
                present: true,
            },
            "assert-not" => Step::Assert {
                text: need("a text")?,
                present: false,
            },
            "dump" => {
                let name = need("a file name")?;
                if name.contains('/') || name.contains("..") {
                    return Err(at(format!("`dump` takes a plain name, got '{name}'")));
                }
                Step::Dump(name)
            }
            "sleep" => match rest.trim().parse::<u64>() {
                Ok(ms) if ms <= 600_000 => Step::Sleep(Duration::from_millis(ms)),
                _ => {
                    return Err(at(format!(
                        "`sleep` takes milliseconds from 0 to 600000, got '{}'",
                        rest.trim()
                    )))
                }
            },
            "resize" => {
                let (w, h) = parse_size(rest.trim()).map_err(at)?;
                Step::Resize(w, h)
            }
            "click" | "scroll" => Step::Mouse(parse_mouse(word, rest.trim()).map_err(at)?),
            _ => Step::Keys(
                line.split_whitespace()
                    .map(keys::parse)
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(at)?,
            ),
        };
        out.push(ScriptLine {
            number,
            text: line.to_string(),
            step,
        });
    }
    Ok(out)
}

/// A `click COLUMN ROW` or `scroll up|down [COLUMN ROW]` line as a mouse event.
fn parse_mouse(word: &str, rest: &str) -> Result<ratatui::crossterm::event::MouseEvent, String> {
    use ratatui::crossterm::event::{KeyModifiers, MouseButton, MouseEvent, MouseEventKind};
    let mut parts = rest.split_whitespace();
    let kind = if word == "click" {
        MouseEventKind::Down(MouseButton::Left)
    } else {
        match parts.next() {
            Some("up") => MouseEventKind::ScrollUp,
            Some("down") => MouseEventKind::ScrollDown,
            other => {
                return Err(format!(
                    "`scroll` takes up or down, then optionally COLUMN ROW; got '{}'",
                    other.unwrap_or("")
                ))
            }
        }
    };
    let cells: Vec<&str> = parts.collect();
    let (column, row) = match (word, cells.as_slice()) {
        ("scroll", []) => (0, 0),
        (_, [c, r]) => match (c.parse::<u16>(), r.parse::<u16>()) {
            (Ok(c), Ok(r)) => (c, r),
            _ => return Err(format!("`{word}` takes whole cell numbers, got '{rest}'")),
        },
        _ => {
            return Err(format!(
                "`{word}` takes COLUMN ROW (0-based cells), got '{rest}'"
            ))
        }
    };
    Ok(MouseEvent {
        kind,
        column,
        row,
        modifiers: KeyModifiers::NONE,
    })
}

/// The screen as text, one line per row (trailing spaces kept off).
pub fn screen_text(terminal: &Terminal<TestBackend>) -> String {
    let buf = terminal.backend().buffer();
    let mut s = String::new();
    for y in 0..buf.area.height {
        let mut line = String::new();
        for x in 0..buf.area.width {
            line.push_str(buf[(x, y)].symbol());
        }
        s.push_str(line.trim_end());
        s.push('\n');
    }
    s
}

/// Why a replay stopped.
#[derive(Debug)]
pub struct Failure {
    /// What failed, with the script's file and line.
    pub message: String,
    /// The screen at that moment.
    pub screen: String,
}

/// Replay options.
pub struct Options {
    /// The script.
    pub script: PathBuf,
    /// Terminal size.
    pub size: (u16, u16),
    /// Folder of `dump` files and the final screen.
    pub dump: Option<PathBuf>,
}

/// Take in what arrives while `pending(app)` holds, at most `limit`; whether it stopped holding.
fn wait_while(app: &mut App, limit: Duration, pending: fn(&mut App) -> bool) -> bool {
    let start = Instant::now();
    while pending(app) {
        if start.elapsed() > limit {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
        app.tick();
    }
    true
}

fn draw(app: &mut App, t: &mut Terminal<TestBackend>) -> Result<(), String> {
    app.tick();
    t.draw(|f| app.draw(f))
        .map(|_| ())
        .map_err(|e| format!("drawing failed: {e}"))
}

/// Run the script's steps on `app`.
pub fn run(app: &mut App, steps: &[ScriptLine], opts: &Options) -> Result<(), Failure> {
    let (w, h) = opts.size;
    let mut t = Terminal::new(TestBackend::new(w, h)).map_err(|e| Failure {
        message: format!("cannot make the headless terminal: {e}"),
        screen: String::new(),
    })?;
    let dump_dir = opts.dump.clone().unwrap_or_else(|| PathBuf::from("."));
    let fail = |t: &Terminal<TestBackend>, line: &ScriptLine, what: String| Failure {
        message: format!(
            "{}:{}: `{}`: {what}",
            opts.script.display(),
            line.number,
            line.text
        ),
        screen: screen_text(t),
    };
    draw(app, &mut t).map_err(|e| Failure {
        message: e,
        screen: String::new(),
    })?;
    for line in steps {
        if app.should_quit() {
            return Err(fail(
                &t,
                line,
                "the workbench has already quit (an earlier key was `q`), so this line cannot run"
                    .into(),
            ));
        }
        // Keys wait for the plugins to be described (they arrive in the background), so that
        // a script's keys mean the same on every run; looking (assert, dump) does not wait,
        // which shows the first screens drawn before them.
        if matches!(line.step, Step::Keys(_) | Step::Type(_) | Step::Mouse(_))
            && app.plugins_pending()
        {
            if !wait_while(app, DEFAULT_TIMEOUT, |a| a.plugins_pending()) {
                return Err(fail(
                    &t,
                    line,
                    format!(
                        "the plugins are still being described after {:.1} s",
                        DEFAULT_TIMEOUT.as_secs_f64()
                    ),
                ));
            }
            draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
        }
        match &line.step {
            Step::Keys(keys) => {
                for k in keys {
                    app.handle_key(*k);
                    draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
                }
            }
            Step::Type(text) => {
                for c in text.chars() {
                    app.handle_key(keys::plain(ratatui::crossterm::event::KeyCode::Char(c)));
                }
                draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
            }
            Step::Wait(limit) => {
                if !wait_while(app, *limit, |a| a.busy()) {
                    return Err(fail(
                        &t,
                        line,
                        format!("the job still runs after {:.1} s", limit.as_secs_f64()),
                    ));
                }
                draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
            }
            Step::WaitFor(text, limit) => {
                let start = Instant::now();
                loop {
                    draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
                    if screen_text(&t).contains(text.as_str()) {
                        break;
                    }
                    if start.elapsed() > *limit {
                        return Err(fail(
                            &t,
                            line,
                            format!(
                                "the screen did not show \"{text}\" within {:.0} s",
                                limit.as_secs_f64()
                            ),
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
            Step::Assert { text, present } => {
                draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
                if screen_text(&t).contains(text.as_str()) != *present {
                    let what = if *present {
                        "does not contain"
                    } else {
                        "contains"
                    };
                    return Err(fail(
                        &t,
                        line,
                        format!("assertion failed: the screen {what} \"{text}\""),
                    ));
                }
            }
            Step::Dump(name) => {
                draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
                write_screen(&dump_dir, name, &screen_text(&t)).map_err(|e| fail(&t, line, e))?;
            }
            Step::Sleep(d) => {
                std::thread::sleep(*d);
                draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
            }
            Step::Resize(w, h) => {
                t.backend_mut().resize(*w, *h);
                draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
            }
            Step::Mouse(m) => {
                app.handle_mouse(*m);
                draw(app, &mut t).map_err(|e| fail(&t, line, e))?;
            }
        }
    }
    if opts.dump.is_some() {
        write_screen(&dump_dir, "final", &screen_text(&t)).map_err(|e| Failure {
            message: e,
            screen: String::new(),
        })?;
    }
    app.shutdown();
    Ok(())
}

fn write_screen(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let file = dir.join(format!("{name}.txt"));
    crate::dataset::write_atomically(&file, text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", file.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bom_is_ignored_timeouts_apply_to_later_waits_and_sizes_are_bounded() {
        let f = Path::new("s.keys");
        let steps = parse(f, "\u{feff}wait\ntimeout 3\nwait\nwait-for x\n").unwrap();
        let kinds: Vec<&Step> = steps.iter().map(|s| &s.step).collect();
        assert_eq!(kinds[0], &Step::Wait(DEFAULT_TIMEOUT));
        assert_eq!(kinds[1], &Step::Wait(Duration::from_secs(3)));
        assert_eq!(kinds[2], &Step::WaitFor("x".into(), Duration::from_secs(3)));
        assert_eq!(parse_size("1000x500"), Ok((1000, 500)));
        let e = parse(f, "resize 65535x65535\n").unwrap_err();
        assert!(e.contains("from 20x5 to 1000x500"), "{e}");
        assert!(parse(f, "timeout 0\n").is_err());
        assert!(parse(f, "sleep 100000000\n").is_err());
    }

    #[test]
    fn scripts_parse_keys_and_directives_and_name_bad_lines() {
        let f = Path::new("s.keys");
        let steps = parse(
            f,
            "# comment\n1 Tab Enter\ntype a b\nwait\nwait 2.5\nassert iCub hand\nassert-not x\n\
             dump one\nsleep 5\nresize 80x24\nwait-for done\n",
        )
        .unwrap();
        let kinds: Vec<&Step> = steps.iter().map(|s| &s.step).collect();
        assert!(matches!(kinds[0], Step::Keys(k) if k.len() == 3));
        assert_eq!(kinds[1], &Step::Type("a b".into()));
        assert_eq!(kinds[2], &Step::Wait(DEFAULT_TIMEOUT));
        assert_eq!(kinds[3], &Step::Wait(Duration::from_millis(2500)));
        assert_eq!(
            kinds[4],
            &Step::Assert {
                text: "iCub hand".into(),
                present: true
            }
        );
        assert_eq!(
            kinds[5],
            &Step::Assert {
                text: "x".into(),
                present: false
            }
        );
        assert_eq!(kinds[6], &Step::Dump("one".into()));
        assert_eq!(kinds[7], &Step::Sleep(Duration::from_millis(5)));
        assert_eq!(kinds[8], &Step::Resize(80, 24));
        assert_eq!(kinds[9], &Step::WaitFor("done".into(), DEFAULT_TIMEOUT));
        assert_eq!(steps[0].number, 2);
        let e = parse(f, "1\nTab Entr\n").unwrap_err();
        assert!(e.starts_with("s.keys:2: unknown key 'Entr'"), "{e}");
        let e = parse(f, "assert\n").unwrap_err();
        assert_eq!(e, "s.keys:1: `assert` needs a text");
        let e = parse(f, "resize 10\n").unwrap_err();
        assert!(e.contains("not a size"), "{e}");
        let e = parse(f, "dump ../x\n").unwrap_err();
        assert!(e.contains("plain name"), "{e}");
    }
}
