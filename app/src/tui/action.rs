//! What a screen asks of the app ([`Action`]), and how a screen lists its keys ([`KeyHelp`]):
//! the vocabulary between the screens and `app.rs`, in a module of its own so that screens
//! never import the app that owns them.

use std::sync::mpsc::Sender;

use super::jobs::{Kind, Message, Output};
use crate::model::train::StopHandle;

/// Work for a background job: runs on its thread with the message sender and stop handle.
pub type Work = Box<dyn FnOnce(&Sender<Message>, &StopHandle) -> Result<Output, String> + Send>;

/// What a screen asks the app to do.
pub enum Action {
    /// Nothing.
    None,
    /// Show a message in the status line.
    Info(String),
    /// Show an error in the status line.
    Error(String),
    /// Ask for a text; the answer goes to the screen's `on_prompt` with `id`.
    Prompt {
        /// Which question, for the screen.
        id: u8,
        /// The question.
        title: String,
        /// The starting text.
        value: String,
        /// Whether Tab completes paths.
        paths: bool,
    },
    /// Start a background job.
    Start {
        /// Its kind.
        kind: Kind,
        /// What it does.
        label: String,
        /// The work.
        work: Work,
    },
    /// Cancel the running job.
    Cancel,
}

/// Key help: (keys, what they do).
pub type KeyHelp = &'static [(&'static str, &'static str)];
