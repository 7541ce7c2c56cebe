//! Shards joined: the folders of `sweep --shard K/N` runs merged into one sweep folder.

use std::path::{Path, PathBuf};

use super::results::{read_results, CellResult};
use super::tables::{hands_and_kls, write_figure_csvs, write_results, writer};

/// What a merge did.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// Cells in the merged folder.
    pub cells: usize,
    /// Shard folders read.
    pub shards: usize,
}

/// Join shard folders into `dir`: every cell once (by key; a key in two shards is the same
/// cell, kept once), in table order as the shards ran them, with the results, the figure CSVs
/// and the test pairs (which every shard draws alike).
pub fn merge_shards(dir: &Path, shards: &[PathBuf]) -> Result<Merged, String> {
    let mut results: Vec<CellResult> = Vec::new();
    for s in shards {
        for r in read_results(s)? {
            if !results.iter().any(|x| x.key == r.key) {
                results.push(r);
            }
        }
    }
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
            if name.starts_with("pairs_") && name.ends_with(".csv") && !dir.join(&name).exists() {
                let text = std::fs::read_to_string(e.path())
                    .map_err(|err| format!("cannot read {}: {err}", e.path().display()))?;
                put(name, text)?;
            }
        }
    }
    Ok(Merged {
        cells: results.len(),
        shards: shards.len(),
    })
}
