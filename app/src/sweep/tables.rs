//! The tables a sweep folder holds beside its cells: `results.csv`, `results.json`, each
//! dataset's test pairs and every figure's CSV. Written by a sweep and by a merge of shards.

use std::path::Path;

use super::plan::{plan_record, ModelSpec, SweepPlan, PLAN_FILE};
use super::results::{over_seeds, results_csv, CellResult, OverSeeds};
use crate::eval::paths::Algorithm;

/// Writes one named file of the folder.
pub(crate) type Put<'a> = dyn Fn(String, String) -> Result<(), String> + 'a;

/// A writer of files into `dir`, each written whole (temporary sibling and rename). A name
/// that is not a plain file name (a separator, `..`, a leading dot) is refused: names are
/// made from hands, models and datasets, which come from files.
pub(crate) fn writer(dir: &Path) -> impl Fn(String, String) -> Result<(), String> + '_ {
    move |name: String, text: String| {
        check_file_name(&name)?;
        crate::dataset::write_atomically(&dir.join(&name), text.as_bytes())
            .map_err(|e| format!("cannot write {name}: {e}"))
    }
}

/// `name` if it is one plain path component.
pub fn check_file_name(name: &str) -> Result<&str, String> {
    let plain = !name.is_empty()
        && !name.starts_with('.')
        && !name.contains(['/', '\\', '\0'])
        && std::path::Path::new(name).components().count() == 1;
    if plain {
        Ok(name)
    } else {
        Err(format!(
            "'{}' is not a plain file name (no folders, no leading dot): refused to write it",
            name.escape_debug()
        ))
    }
}

/// The hands of the results, and the KL weights of their CVAE cells, in first-seen order.
pub fn hands_and_kls(results: &[CellResult]) -> (Vec<String>, Vec<f64>) {
    let mut hands: Vec<String> = Vec::new();
    let mut kls: Vec<f64> = Vec::new();
    for r in results {
        if !hands.contains(&r.cell.hand) {
            hands.push(r.cell.hand.clone());
        }
        if r.cell.model != ModelSpec::Pca && !kls.contains(&r.cell.kl) {
            kls.push(r.cell.kl);
        }
    }
    (hands, kls)
}

/// `results.csv` and `results.json`.
pub(crate) fn write_results(put: &Put<'_>, results: &[CellResult]) -> Result<(), String> {
    put("results.csv".into(), results_csv(results))?;
    // The file records are the cells' own business (their cache check), not the table's.
    let table: Vec<CellResult> = results
        .iter()
        .map(|r| CellResult {
            files: Default::default(),
            ..r.clone()
        })
        .collect();
    put(
        "results.json".into(),
        serde_json::to_string_pretty(&table).map_err(|e| e.to_string())?,
    )
}

/// A hand's figure tables per KL weight: reconstruction and each algorithm's smoothness.
pub(crate) fn write_figure_csvs(
    put: &Put<'_>,
    results: &[CellResult],
    hand: &str,
    kls: &[f64],
) -> Result<(), String> {
    for &kl in kls {
        put(
            format!("reconstruction_{hand}_kl{kl}.csv"),
            figure_csv(results, hand, kl, &|r| r.reconstruction_mse_deg2),
        )?;
        for a in Algorithm::ALL {
            let id = a.id().to_string();
            put(
                format!("smoothness_{hand}_{id}_kl{kl}.csv"),
                figure_csv(results, hand, kl, &|r| r.smoothness_mean.get(&id).copied()),
            )?;
        }
    }
    Ok(())
}

/// Every table of a finished sweep of `plan` into `out`.
pub(crate) fn write_tables(
    out: &Path,
    results: &[CellResult],
    plan: &SweepPlan<'_>,
) -> Result<(), String> {
    let put = writer(out);
    write_results(&put, results)?;
    put(
        PLAN_FILE.into(),
        serde_json::to_string_pretty(&plan_record(plan)).map_err(|e| e.to_string())?,
    )?;
    for (file, ds) in &plan.datasets {
        let hand = ds.hand().id();
        let mut pairs = format!(
            "# test pairs of {} (seed {}, {}), 0-based grasp indices\na,b,object\n",
            file.display(),
            plan.eval.seed,
            match plan.train.holdout {
                Some(h) => format!(
                    "among the {:.0} % held out with split seed {}",
                    100.0 * h.fraction,
                    h.seed
                ),
                None => "among every grasp".into(),
            }
        );
        for (a, b) in plan.test_pairs(ds) {
            pairs.push_str(&format!("{a},{b},{}\n", ds.labels()[a].object));
        }
        // Named by the dataset, not the hand: two datasets of one hand have their own pairs.
        let stem = file
            .file_stem()
            .map_or_else(|| hand.into(), |s| s.to_string_lossy());
        put(format!("pairs_{stem}.csv"), pairs)?;
        write_figure_csvs(&put, results, hand, &plan.kls)?;
    }
    Ok(())
}

/// The model columns and latent sizes of one hand's cells, in first-seen and ascending order.
pub fn grid_of<'r>(results: &'r [CellResult], hand: &str) -> (Vec<&'r ModelSpec>, Vec<usize>) {
    let mut models: Vec<&ModelSpec> = Vec::new();
    let mut dzs: Vec<usize> = Vec::new();
    for r in results.iter().filter(|r| r.cell.hand == hand) {
        if !models.contains(&&r.cell.model) {
            models.push(&r.cell.model);
        }
        if !dzs.contains(&r.cell.dz) {
            dzs.push(r.cell.dz);
        }
    }
    dzs.sort_unstable();
    (models, dzs)
}

/// A figure-style table for one hand and KL weight: rows d_z, columns models, cells the mean
/// of `value` over training seeds; with several seeds each model also has a `<model>_std`
/// column (sample standard deviation).
pub fn figure_csv(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> String {
    let (models, dzs) = grid_of(results, hand);
    let grid: Vec<Vec<Option<OverSeeds>>> = dzs
        .iter()
        .map(|&dz| {
            models
                .iter()
                .map(|m| over_seeds(results, (hand, m, dz, kl), value))
                .collect()
        })
        .collect();
    let seeded = grid.iter().flatten().flatten().any(|v| v.n > 1);
    let mut s = String::from("dz");
    for m in &models {
        s.push(',');
        s.push_str(m.id());
        if seeded {
            s.push_str(&format!(",{}_std", m.id()));
        }
    }
    s.push('\n');
    for (dz, row) in dzs.iter().zip(&grid) {
        s.push_str(&dz.to_string());
        for v in row {
            s.push(',');
            if let Some(v) = v {
                s.push_str(&format!("{}", v.mean));
            }
            if seeded {
                s.push(',');
                if let Some(v) = v {
                    s.push_str(&format!("{}", v.std));
                }
            }
        }
        s.push('\n');
    }
    s
}
