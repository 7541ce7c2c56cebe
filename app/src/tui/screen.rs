//! What every screen is to the app ([`Screen`]): keys in, [`Action`]s out, a frame drawn. The
//! app holds one of each and dispatches to the current one in one place.

use ratatui::crossterm::event::KeyEvent;
use ratatui::layout::Rect;
use ratatui::Frame;

use super::action::{Action, KeyHelp};
use super::jobs::{Job, Kind};
use super::workbench::Workbench;

/// A screen of the workbench.
pub trait Screen {
    /// Its keys, for the key bar and the help popup.
    fn keys(&self) -> KeyHelp;
    /// A key while the screen is shown; `job` is the kind of job running, if any.
    fn handle_key(&mut self, key: KeyEvent, wb: &mut Workbench, job: Option<Kind>) -> Action;
    /// The answer to a prompt the screen opened (`id` is its own).
    fn on_prompt(&mut self, id: u8, value: &str, wb: &mut Workbench) -> Action;
    /// The text of an open prompt of the screen's after each edit, for prompts that act as
    /// they are typed (the Results filter). Most do nothing until Enter.
    fn on_prompt_edit(&mut self, _id: u8, _value: &str, _wb: &mut Workbench) {}
    /// A prompt of the screen's given up with Esc.
    fn on_prompt_cancel(&mut self, _id: u8, _wb: &mut Workbench) {}
    /// Draw into `area`; `job` is the running job, if any.
    fn draw(&mut self, f: &mut Frame, area: Rect, wb: &mut Workbench, job: Option<&Job>);
}
