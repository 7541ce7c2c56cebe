//! One module per screen. Each keeps its own view state (cursors, caches), handles its keys,
//! answers its prompts and draws; the shared state and every computation live elsewhere.

pub mod dataset;
pub mod latent;
pub mod metrics;
pub mod regrasp;
pub mod results;
pub mod train;
