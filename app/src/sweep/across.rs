//! Two sweep folders compared column by column on their shared test pairs: is the model of
//! one sweep (another epoch count, seed, metric build, setting) better than the other's? Each
//! side is pooled per pair over its latent sizes and seeds ([`super::compare`]); the folders
//! must hold the same datasets and draw the same test pairs, or nothing is compared.

use std::path::Path;

use super::compare::{
    held_out_reconstruction_across, smoothness_across, success_across, Column, Comparison,
    Replayed, Smoothness,
};
use super::plan::{read_plan, ModelSpec};
use super::results::{read_results, CellResult};

/// One comparison between the folders.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossRow {
    /// The hand.
    pub hand: String,
    /// The first folder's column.
    pub first: String,
    /// The second folder's column.
    pub second: String,
    /// What is compared (`success, interpolation`, `end-to-end smoothness, a-star`, …).
    pub measure: String,
    /// The comparison, first − second.
    pub comparison: Comparison,
}

/// The data lines of a folder's `pairs_*.csv` files, by file name.
fn test_pairs(dir: &Path) -> Result<Vec<(String, Vec<String>)>, String> {
    let mut out = Vec::new();
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("pairs_") && name.ends_with(".csv") {
            let text = std::fs::read_to_string(e.path())
                .map_err(|err| format!("cannot read {}: {err}", e.path().display()))?;
            let lines = text
                .lines()
                .filter(|l| !l.starts_with('#'))
                .map(str::to_string)
                .collect();
            out.push((name, lines));
        }
    }
    out.sort();
    Ok(out)
}

/// The datasets (hand and content hash) and the held-out split a folder's plan records.
fn datasets(dir: &Path) -> Result<(serde_json::Value, serde_json::Value), String> {
    let plan = read_plan(dir)?;
    let get = |v: Option<&serde_json::Value>| v.cloned().unwrap_or(serde_json::Value::Null);
    Ok((
        get(plan.settings.get("datasets")),
        get(plan.settings.get("train").and_then(|t| t.get("holdout"))),
    ))
}

/// Refuse two folders whose cells were not measured on the same pairs of the same data.
fn check_same_pairs(a: &Path, b: &Path) -> Result<(), String> {
    let strip = |v: serde_json::Value| -> serde_json::Value {
        // The file stem names the dataset on each machine; the hash is what counts.
        match v {
            serde_json::Value::Array(list) => list
                .into_iter()
                .map(|d| serde_json::json!([d.get("hand"), d.get("sha256")]))
                .collect(),
            other => other,
        }
    };
    let ((da, ha), (db, hb)) = (datasets(a)?, datasets(b)?);
    if ha != hb {
        return Err(format!(
            "{} and {} hold other grasps out of training (--holdout {ha} against {hb}): their held-out grasps and test pairs differ",
            a.display(),
            b.display()
        ));
    }
    if strip(da) != strip(db) {
        return Err(format!(
            "{} and {} were run on different datasets (their plan.json files record other content hashes): their pairs cannot be compared",
            a.display(),
            b.display()
        ));
    }
    let (pa, pb) = (test_pairs(a)?, test_pairs(b)?);
    if pa.is_empty() {
        return Err(format!(
            "{} has no pairs_*.csv: is it a sweep folder?",
            a.display()
        ));
    }
    if pa != pb {
        return Err(format!(
            "{} and {} drew different test pairs (another --pairs, --pair-seed, --holdout, --split-seed or --goal-tolerance): a paired comparison needs the same pairs",
            a.display(),
            b.display()
        ));
    }
    Ok(())
}

/// Every column of `first` against the same column of `second` (or, with `columns`, the named
/// pair of columns), per hand: success of the interpolation and geodesic replays, and every
/// algorithm's end-to-end and on-target smoothness.
pub fn compare_folders(
    first: &Path,
    second: &Path,
    columns: Option<(&ModelSpec, &ModelSpec)>,
) -> Result<Vec<CrossRow>, String> {
    check_same_pairs(first, second)?;
    let (ra, rb) = (read_results(first)?, read_results(second)?);
    let mut rows = Vec::new();
    for (hand, ma, ka, mb, kb) in pairs_of_columns(&ra, &rb, columns) {
        let (ca, cb) = (
            Column {
                hand: &hand,
                model: &ma,
                kl: ka,
            },
            Column {
                hand: &hand,
                model: &mb,
                kl: kb,
            },
        );
        let mut push = |measure: String, c: Option<Comparison>| {
            if let Some(comparison) = c {
                rows.push(CrossRow {
                    hand: hand.clone(),
                    first: ma.id().to_string(),
                    second: mb.id().to_string(),
                    measure,
                    comparison,
                });
            }
        };
        push(
            "held-out reconstruction (deg² per grasp)".into(),
            held_out_reconstruction_across((&ra, ca), (&rb, cb)),
        );
        for (kind, name) in [
            (Replayed::Interpolation, "interpolation"),
            (Replayed::Geodesic, "geodesic"),
        ] {
            push(
                format!("success, {name}"),
                success_across((&ra, ca), (&rb, cb), kind),
            );
        }
        for alg in crate::eval::paths::Algorithm::ALL {
            for figure in [Smoothness::EndToEnd, Smoothness::OnTarget] {
                push(
                    format!("{}, {}", figure.text(), alg.id()),
                    smoothness_across((&ra, ca, alg.id()), (&rb, cb, alg.id()), figure),
                );
            }
        }
    }
    Ok(rows)
}

/// The (hand, first column, its KL weight, second column, its KL weight) to compare.
fn pairs_of_columns(
    ra: &[CellResult],
    rb: &[CellResult],
    columns: Option<(&ModelSpec, &ModelSpec)>,
) -> Vec<(String, ModelSpec, f64, ModelSpec, f64)> {
    let mut out = Vec::new();
    for r in ra {
        let (want_a, want_b) = match columns {
            Some((a, b)) => (a.clone(), b.clone()),
            None => (r.cell.model.clone(), r.cell.model.clone()),
        };
        if r.cell.model != want_a {
            continue;
        }
        let Some(o) = rb
            .iter()
            .find(|o| o.cell.hand == r.cell.hand && o.cell.model == want_b)
        else {
            continue;
        };
        let entry = (r.cell.hand.clone(), want_a, r.cell.kl, want_b, o.cell.kl);
        if !out.contains(&entry) {
            out.push(entry);
        }
    }
    out
}
