//! Reference rows: what regrasping does with no model at all on a sweep's own test pairs, so
//! that every model's simulated success is read beside what "good" and "bad" look like:
//!
//! - the joint-space **line** between the recorded grasps: the ceiling a decoded path can at
//!   best reach;
//! - the one-step **jump** to the goal: a reference, not a control; passing as often as the
//!   line says the simulator does not reward smoothness;
//! - the **wrong grasp** (a ramp to the goal's nearest other grasp of the object) and **stay**:
//!   controls a sound goal test fails.
//!
//! With a held-out split, each path is also replayed on **calibration pairs** drawn among the
//! grasps the models train on (disjoint from every test pair): the goal tolerance is judged
//! there ([`calibrated_tolerance`]), never on the test pairs it is then used on.
//!
//! Written once per sweep folder (`references.json`), keyed by what they depend on (the
//! dataset, the evaluation settings, the numerics version), so a resumed sweep reuses them.

use std::path::Path;

use serde::{Deserialize, Serialize};

use synergy_hands::grasp::ReplayExtent;

use super::plan::{SweepPlan, NUMERICS_VERSION};
use super::results::SimulationTally;
use crate::regrasp::{baseline_targets, simulate_all, Baseline, Task};

/// The file of a sweep folder that holds its reference rows.
pub const REFERENCES_FILE: &str = "references.json";

/// The joint-space paths replayed as references, in table order.
pub const REFERENCE_PATHS: [Baseline; 4] = [
    Baseline::Interpolation,
    Baseline::Jump,
    Baseline::WrongGrasp,
    Baseline::Stay,
];

/// One reference row: a joint-space path replayed on one dataset's test pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRow {
    /// The dataset's hand.
    pub hand: String,
    /// The path (`interpolation`, `jump`, `wrong-grasp`, `stay`).
    pub path: String,
    /// What the rows depend on: changes when the dataset, the evaluation or the program does.
    pub key: String,
    /// Its replays, one outcome per test pair in the sweep's pair order.
    pub tally: SimulationTally,
    /// Whether these are the calibration pairs rather than the test pairs.
    #[serde(default)]
    pub calibration: bool,
}

impl ReferenceRow {
    /// The name the report gives the path.
    pub fn label(&self) -> &'static str {
        match self.path.as_str() {
            "interpolation" => "joint-space line (no model)",
            "jump" => "one-step jump (reference)",
            "wrong-grasp" => "wrong grasp (control)",
            "stay" => "stay (control)",
            _ => "other",
        }
    }
}

/// The key of a dataset's reference rows under `plan`.
fn key(plan: &SweepPlan<'_>, dataset_hash: &str) -> String {
    use sha2::Digest as _;
    let what = serde_json::json!({
        "dataset": dataset_hash,
        "eval": plan.eval,
        "holdout": plan.train.holdout,
        "numerics": NUMERICS_VERSION,
    });
    sha2::Sha256::digest(what.to_string().as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The reference rows a sweep folder holds (none when it has no file).
pub fn read_references(out: &Path) -> Vec<ReferenceRow> {
    std::fs::read_to_string(out.join(REFERENCES_FILE))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// Every dataset's reference rows under `plan`: those already in `out` under the same key,
/// the others replayed now (in parallel, as a model's are).
pub fn reference_rows(plan: &SweepPlan<'_>, out: &Path) -> Result<Vec<ReferenceRow>, String> {
    let old = read_references(out);
    let mut rows = Vec::new();
    for (_, ds) in &plan.datasets {
        let key = key(plan, &ds.content_hash());
        let mut sets = vec![(false, plan.test_pairs(ds))];
        if let Some(h) = &plan.train.holdout {
            let calibration = crate::dataset::pairs::calibration_pairs(
                ds,
                h,
                plan.eval.pairs,
                plan.eval.seed,
                plan.eval.tolerance_deg,
            );
            sets.push((true, calibration.pairs));
        }
        for (calibration, pairs) in &sets {
            for path in REFERENCE_PATHS {
                rows.push(reference_row(
                    plan,
                    ds,
                    &key,
                    &old,
                    (path, *calibration),
                    pairs,
                )?);
            }
        }
    }
    Ok(rows)
}

/// One reference row: reused from `old` under the same key, else replayed.
fn reference_row(
    plan: &SweepPlan<'_>,
    ds: &crate::dataset::Dataset,
    key: &str,
    old: &[ReferenceRow],
    (path, calibration): (Baseline, bool),
    pairs: &[(usize, usize)],
) -> Result<ReferenceRow, String> {
    if let Some(r) = old
        .iter()
        .find(|r| r.key == key && r.path == path.id() && r.calibration == calibration)
    {
        return Ok(r.clone());
    }
    let tasks = pairs
        .iter()
        .map(|&(a, b)| {
            let targets = baseline_targets(ds, path, (a, b), plan.eval.paths.steps, plan.eval.seed);
            let task = Task::judged_by(a, b, plan.eval.criterion());
            (task, Some(targets))
        })
        .collect();
    // A tally keeps each replay's outcome and passing tolerance, which a replay stopped at
    // its failing step has as the whole one does.
    let tally = SimulationTally::of(&simulate_all(ds, tasks, ReplayExtent::UntilFailure)?);
    Ok(ReferenceRow {
        hand: ds.hand().id().to_string(),
        path: path.id().to_string(),
        key: key.to_string(),
        tally,
        calibration,
    })
}

/// The goal tolerance the calibration rows of `hand` pick among
/// [`crate::regrasp::TOLERANCE_CURVE_DEG`]: the one where the joint-space line passes most
/// often beyond the better of the two controls (wrong grasp, stay), the smallest on a tie;
/// with the line's and the controls' successes there, so a report can show the choice.
pub fn calibrated_tolerance(rows: &[ReferenceRow], hand: &str) -> Option<(f64, usize, usize)> {
    let row = |path: &str| {
        rows.iter()
            .find(|r| r.calibration && r.hand == hand && r.path == path)
    };
    let (line, wrong, stay) = (row("interpolation")?, row("wrong-grasp")?, row("stay")?);
    let mut best: Option<(f64, usize, usize)> = None;
    for t in crate::regrasp::TOLERANCE_CURVE_DEG {
        let (l, c) = (
            line.tally.successes_at(t),
            wrong.tally.successes_at(t).max(stay.tally.successes_at(t)),
        );
        if best.is_none_or(|(_, bl, bc)| l as i64 - c as i64 > bl as i64 - bc as i64) {
            best = Some((t, l, c));
        }
    }
    best
}
