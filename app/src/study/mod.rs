//! The thesis' chapter 5 as one study: the main grid (PCA, Original, metrics 1–3 × d_z × seeds,
//! simulated), the KL study (metric 3 × w_KL 1, 5, 10, 15), and a table that holds each of the
//! thesis' findings against our numbers.
//!
//! Charter: a typed plan ([`plan`]) made two sweep requests and a report, and the findings
//! ([`findings`]) computed from their results. It uses `sweep` alone; the CLI only parses
//! flags into a [`StudyPlan`] and prints what [`run`] returns.

pub mod findings;
pub mod kl;
pub mod plan;
pub mod sample;
pub mod sensitivity;

pub use findings::{findings, findings_markdown, Finding};
pub use plan::{run, StudyOutcome, StudyPlan};
