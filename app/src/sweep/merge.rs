//! Shards joined: the folders of `sweep --shard K/N` runs merged into one sweep folder, after
//! checking that they are slices of one plan.
//!
//! Every sweep folder records its plan (`plan.json`: the settings every cell depends on, their
//! key, its slice and every cell of the whole plan). A merge refuses a folder without one, a
//! folder of another plan (naming the settings that differ), a cell that is not in the plan, one cell with two different results, and a name that would make a
//! path outside the merge folder; it names the slices and cells that are missing and refuses
//! them too, unless asked for a partial merge, whose report then states the gap.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::plan::{read_plan, settings_differences, PlanRecord, PLAN_FILE};
use super::results::{read_results, CellResult};
use super::tables::{check_file_name, hands_and_kls, write_figure_csvs, write_results, writer};

/// How to merge.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MergeOptions {
    /// Merge even when slices or cells are missing (the report states which).
    pub allow_partial: bool,
}

/// What a merge did.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// Cells in the merged folder.
    pub cells: usize,
    /// Cells the plan has.
    pub planned: usize,
    /// Shard folders read.
    pub shards: usize,
    /// Ids of the planned cells no shard had (empty for a whole merge).
    pub missing: Vec<String>,
}

/// A result's numbers, for telling two records of one cell apart: wall time, the dataset's
/// path (machines differ) and file records (they hash wall times) left out.
fn numbers(r: &CellResult) -> serde_json::Value {
    let mut v = serde_json::to_value(CellResult {
        seconds: 0.0,
        dataset: String::new(),
        files: BTreeMap::new(),
        ..r.clone()
    })
    .unwrap_or(serde_json::Value::Null);
    if let Some(m) = v.as_object_mut() {
        m.remove("seconds");
    }
    v
}

/// Join shard folders into `dir`: every planned cell once, in table order, with the results,
/// the figure CSVs, the test pairs (which every shard draws alike) and the merged plan.
pub fn merge_shards(
    dir: &Path,
    shards: &[PathBuf],
    options: MergeOptions,
) -> Result<Merged, String> {
    let first = shards.first().ok_or("no shard folder to merge")?;
    let mut plans: Vec<(PathBuf, PlanRecord)> = Vec::new();
    for s in shards {
        plans.push((s.clone(), read_plan(s)?));
    }
    let (_, base) = &plans[0];
    for (s, p) in &plans[1..] {
        if p.plan_key != base.plan_key {
            let diffs = settings_differences(&base.settings, &p.settings, 6);
            return Err(format!(
                "{} is a slice of another sweep than {}: {}; merge only shards of one command line",
                s.display(),
                first.display(),
                if diffs.is_empty() {
                    "their plans differ".to_string()
                } else {
                    diffs.join("; ")
                }
            ));
        }
    }
    // A slice given twice is read twice: its cells agree with themselves, and any other
    // disagreement is refused cell by cell below.
    let seen: std::collections::BTreeSet<usize> = plans
        .iter()
        .filter_map(|(_, p)| p.shard.map(|s| s.index))
        .collect();
    let planned: BTreeMap<&str, &str> = base
        .cells
        .iter()
        .map(|c| (c.key.as_str(), c.id.as_str()))
        .collect();
    let mut by_key: BTreeMap<String, (CellResult, PathBuf)> = BTreeMap::new();
    for s in shards {
        for r in read_results(s)? {
            for name in [r.cell.hand.as_str(), r.cell.model.id()] {
                check_file_name(name).map_err(|e| {
                    format!("{}: cell {}: {e}", s.display(), r.cell.id().escape_debug())
                })?;
            }
            if !planned.contains_key(r.key.as_str()) {
                return Err(format!(
                    "{}: cell {} (key {}) is not a cell of the sweep's plan",
                    s.display(),
                    r.cell.id(),
                    &r.key[..12.min(r.key.len())]
                ));
            }
            match by_key.get(&r.key) {
                None => {
                    by_key.insert(r.key.clone(), (r, s.clone()));
                }
                Some((old, _)) if numbers(old) == numbers(&r) => {}
                // A success stands over a failure of the same cell.
                Some((old, _)) if old.error.is_some() && r.error.is_none() => {
                    by_key.insert(r.key.clone(), (r, s.clone()));
                }
                Some((old, _)) if old.error.is_none() && r.error.is_some() => {}
                Some((_, other)) => {
                    return Err(format!(
                        "cell {} has different results in {} and {}: they cannot both be right",
                        r.cell.id(),
                        other.display(),
                        s.display()
                    ));
                }
            }
        }
    }
    let missing: Vec<String> = base
        .cells
        .iter()
        .filter(|c| !by_key.contains_key(&c.key))
        .map(|c| c.id.clone())
        .collect();
    if !missing.is_empty() && !options.allow_partial {
        let count = plans.iter().find_map(|(_, p)| p.shard.map(|s| s.count));
        let absent: Vec<String> = count
            .map(|n| {
                (1..=n)
                    .filter(|k| !seen.contains(k))
                    .map(|k| format!("{k}/{n}"))
                    .collect()
            })
            .unwrap_or_default();
        return Err(format!(
            "{} of the plan's {} cells are missing{} (first: {}); pass --allow-partial to merge \
             what is there, with the gap stated in the report",
            missing.len(),
            base.cells.len(),
            if absent.is_empty() {
                String::new()
            } else {
                format!(": shard(s) {} not given", absent.join(", "))
            },
            missing
                .iter()
                .take(3)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    // Table order, as the whole sweep would have run them.
    let results: Vec<CellResult> = base
        .cells
        .iter()
        .filter_map(|c| by_key.remove(&c.key).map(|(r, _)| r))
        .collect();
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let put = writer(dir);
    write_results(&put, &results)?;
    let (hands, kls) = hands_and_kls(&results);
    for hand in &hands {
        write_figure_csvs(&put, &results, hand, &kls)?;
    }
    for s in shards {
        let entries =
            std::fs::read_dir(s).map_err(|e| format!("cannot read {}: {e}", s.display()))?;
        for e in entries {
            let e = e.map_err(|e| format!("cannot read {}: {e}", s.display()))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let shared = (name.starts_with("pairs_") && name.ends_with(".csv"))
                || name == super::references::REFERENCES_FILE;
            if shared && !dir.join(&name).exists() {
                let text = std::fs::read_to_string(e.path())
                    .map_err(|err| format!("cannot read {}: {err}", e.path().display()))?;
                put(name, text)?;
            }
        }
    }
    let merged_plan = PlanRecord {
        shard: None,
        missing: missing.clone(),
        ..base.clone()
    };
    put(
        PLAN_FILE.into(),
        serde_json::to_string_pretty(&merged_plan).map_err(|e| e.to_string())?,
    )?;
    Ok(Merged {
        cells: results.len(),
        planned: base.cells.len(),
        shards: shards.len(),
        missing,
    })
}
