//! The real terminal: raw mode and the alternate screen around the draw-and-poll loop.

use std::time::{Duration, Instant};

use super::App;

use ratatui::crossterm::event::{
    self, DisableMouseCapture, EnableMouseCapture, Event, KeyEventKind,
};
use ratatui::crossterm::execute;

/// How often the loop wakes to take in job messages and redraw when nothing is typed: well
/// under the 50 ms a key may wait.
const POLL: Duration = Duration::from_millis(25);

/// Run the workbench in the terminal until the user quits. The terminal is restored on every
/// exit: normal, error, Ctrl-C (a key in raw mode) and a panic on the UI thread. A panic on a
/// job thread ends only that job (it is caught there), so the hook leaves the screen alone.
/// Whether the user quit by Ctrl-C.
pub fn run(mut app: App) -> std::io::Result<bool> {
    let mut terminal = ratatui::try_init()?;
    // Clicks and the wheel; released on every exit, as the raw mode is.
    execute!(std::io::stdout(), EnableMouseCapture)?;
    let restore_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() == Some("main") {
            let _ = execute!(std::io::stdout(), DisableMouseCapture);
            // ratatui's hook restores the terminal, then prints the panic as usual.
            restore_hook(info);
        } else {
            crate::log::write(&format!("panic in a background job: {info}"));
        }
    }));
    let result = event_loop(&mut app, &mut terminal);
    app.shutdown();
    let released = execute!(std::io::stdout(), DisableMouseCapture);
    let restored = ratatui::try_restore().and(released);
    result.and(restored).map(|()| app.interrupted())
}

fn event_loop(app: &mut App, terminal: &mut ratatui::DefaultTerminal) -> std::io::Result<()> {
    let mut last_draw = Instant::now() - Duration::from_secs(1);
    let mut dirty = true;
    loop {
        // A job message or a computed G makes the screen stale at once: draw it this turn,
        // not at the next half-second refresh.
        dirty |= app.tick();
        // Redraw on input, on news, while work runs (live progress), and now and then otherwise.
        if dirty || app.busy() || last_draw.elapsed() > Duration::from_millis(500) {
            terminal.draw(|f| app.draw(f))?;
            last_draw = Instant::now();
            dirty = false;
        }
        if app.should_quit() {
            return Ok(());
        }
        if event::poll(POLL)? {
            // Take every pending event before drawing again, so key repeat never lags.
            loop {
                match event::read()? {
                    Event::Key(k) if k.kind != KeyEventKind::Release => app.handle_key(k),
                    Event::Mouse(m) => app.handle_mouse(m),
                    Event::Resize(..) => {}
                    _ => {}
                }
                dirty = true;
                if app.should_quit() || !event::poll(Duration::ZERO)? {
                    break;
                }
            }
        }
    }
}
