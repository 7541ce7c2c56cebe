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

/// Key help: (keys, the key bar's label in a word or two, what they do in full for `?`).
pub type KeyHelp = &'static [(&'static str, &'static str, &'static str)];

#[cfg(test)]
mod tests {
    use crate::tui::screens::{
        dataset::DatasetScreen, latent::LatentScreen, metrics::MetricsScreen,
        regrasp::RegraspScreen, results::ResultsScreen, train::TrainScreen,
    };

    /// A key bar label is a whole phrase of its own, not the first words of the description
    /// cut mid-thought.
    #[test]
    fn every_key_bar_label_is_short_and_whole() {
        for keys in [
            DatasetScreen::KEYS,
            MetricsScreen::KEYS,
            TrainScreen::KEYS,
            ResultsScreen::KEYS,
            LatentScreen::KEYS,
            RegraspScreen::KEYS,
        ] {
            for (key, label, what) in keys {
                assert!(
                    !label.is_empty() && label.chars().count() <= 20,
                    "{key}: {label}"
                );
                let last = label.split_whitespace().last().unwrap_or_default();
                assert!(
                    !last.ends_with("'s")
                        && !matches!(last, "or" | "and" | "by" | "the" | "a" | "/" | "of"),
                    "{key}: '{label}' ends mid-phrase"
                );
                assert!(
                    what.chars().count() >= label.chars().count(),
                    "{key}: {what}"
                );
            }
        }
    }
}
