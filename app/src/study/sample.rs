//! The study's generative section: the sample test ([`crate::eval::sample`]) on one slice of
//! the grid — every model column at the middle latent size and the first seed, codes from the
//! prior and from the held-out aggregate posterior — beside the reference rows, each run kept
//! in `DIR/sample/` under a key (reused when the cell, the settings and the test are the same).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::dataset::LoadOptions;
use crate::eval::sample::{
    render_sheet, sample_run, Draw, SampleReport, SampleSettings, SourceReport,
};

/// Pixels of one tile of a sample sheet.
const SHEET_TILE: (u32, u32) = (240, 180);
use crate::model::checkpoint::TrainedModel;
use crate::sweep::plan::cell_folder;
use crate::sweep::{CellResult, ModelSpec, SweepError};

/// Bumped when the sample test's numbers change (its hold test, draws or figures): stored
/// runs of another version are run again.
pub const SAMPLE_VERSION: u32 = 1;

/// Postures per object and source in the study, by default.
pub const PER_OBJECT: usize = 10;

/// A stored run: what it was run from, and what it found.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Stored {
    key: String,
    report: SampleReport,
}

/// One model column's runs in the section.
struct Row {
    model: String,
    folder: String,
    reports: Vec<SampleReport>,
}

/// The grid cells the section samples: every column at `dz`, seed `seed` (PCA has one seed).
fn slice(grid: &[CellResult], dz: usize, seed: u64) -> Vec<&CellResult> {
    grid.iter()
        .filter(|r| r.error.is_none() && r.cell.dz == dz)
        .filter(|r| r.cell.seed == seed || r.cell.model == ModelSpec::Pca)
        .collect()
}

/// Every run of the section: (hand, model column, its reports, prior first).
pub type SampleRuns = Vec<(String, String, Vec<SampleReport>)>;

/// Run (or reuse) the sample test on the slice; returns the section's Markdown and the runs.
/// `on_model` hears each run as it starts.
pub fn sample_section(
    out: &Path,
    grid_out: &Path,
    grid: &[CellResult],
    dz: usize,
    seed: u64,
    per_object: usize,
    on_model: &dyn Fn(&str),
) -> Result<(String, SampleRuns), SweepError> {
    let dir = out.join("sample");
    std::fs::create_dir_all(&dir)
        .map_err(|e| SweepError::Run(format!("cannot create {}: {e}", dir.display())))?;
    let mut by_hand: Vec<(String, Vec<Row>)> = Vec::new();
    for r in slice(grid, dz, seed) {
        let folder = cell_folder(&r.cell, &r.key);
        let mut reports = Vec::new();
        for draw in [Draw::Prior, Draw::Posterior] {
            let settings = SampleSettings {
                per_object,
                draw,
                seed: 0,
            };
            let key = format!(
                "{}|{}|{per_object}|{}|v{SAMPLE_VERSION}",
                r.key,
                draw.name(),
                settings.seed
            );
            let file = dir.join(format!("{folder}-{}.json", draw.name()));
            // The prior draw's sheet: per object, the first sample the test kept.
            let sheet = (draw == Draw::Prior).then(|| dir.join(sheet_name(&folder)));
            let old: Option<Stored> = std::fs::read_to_string(&file)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
                .filter(|s: &Stored| s.key == key)
                .filter(|_| sheet.as_ref().is_none_or(|f| f.exists()));
            let report = match old {
                Some(s) => s.report,
                None => {
                    on_model(&format!("{folder} ({} codes)", draw.name()));
                    let report = run_one(grid_out, r, &folder, &settings, sheet.as_deref())?;
                    let text = serde_json::to_string_pretty(&Stored {
                        key,
                        report: report.clone(),
                    })
                    .map_err(|e| SweepError::Run(e.to_string()))?;
                    crate::dataset::write_atomically(&file, text.as_bytes()).map_err(|e| {
                        SweepError::Run(format!("cannot write {}: {e}", file.display()))
                    })?;
                    report
                }
            };
            reports.push(report);
        }
        let row = Row {
            model: r.cell.model.id().to_string(),
            folder: folder.clone(),
            reports,
        };
        match by_hand.iter_mut().find(|(h, _)| *h == r.cell.hand) {
            Some((_, rows)) => rows.push(row),
            None => by_hand.push((r.cell.hand.clone(), vec![row])),
        }
    }
    let runs = by_hand
        .iter()
        .flat_map(|(hand, rows)| {
            rows.iter()
                .map(|r| (hand.clone(), r.model.clone(), r.reports.clone()))
        })
        .collect();
    Ok((markdown(out, &by_hand, dz, seed, per_object), runs))
}

/// The file name of a cell's sample sheet (in `sample/`).
fn sheet_name(folder: &str) -> String {
    format!("{folder}-prior.png")
}

fn run_one(
    grid_out: &Path,
    r: &CellResult,
    folder: &str,
    settings: &SampleSettings,
    sheet: Option<&Path>,
) -> Result<SampleReport, SweepError> {
    let fail = |e: String| SweepError::Run(format!("sample test of {folder}: {e}"));
    let model =
        TrainedModel::load(&grid_out.join("cells").join(folder).join("model")).map_err(fail)?;
    let holdout = model
        .manifest
        .holdout
        .filter(|h| h.fraction > 0.0)
        .ok_or_else(|| fail("trained without a held-out split".into()))?;
    let ds = crate::dataset::load(Path::new(&r.dataset), &LoadOptions::default())
        .map_err(|e| fail(e.to_string()))?;
    let split = holdout.split(ds.labels());
    let (report, sources, held) =
        sample_run(&model, &ds, &split, settings, &|_| {}).map_err(fail)?;
    if let Some(file) = sheet {
        render_sheet(ds.hand(), &sources[0], &held[0], file, SHEET_TILE).map_err(fail)?;
    }
    Ok(report)
}

fn cells(s: &SourceReport) -> String {
    let opt = |v: Option<f64>, pct: bool| match v {
        Some(v) if pct => format!("{:.0} %", 100.0 * v),
        Some(v) => format!("{v:.2}"),
        None => "–".into(),
    };
    format!(
        "{}/{} = {:.1} % ({:.1}–{:.1}) | {} | {} | {}",
        s.valid,
        s.tested,
        100.0 * s.valid as f64 / s.tested.max(1) as f64,
        100.0 * s.valid_ci.0,
        100.0 * s.valid_ci.1,
        opt(s.coverage, true),
        opt(s.diversity_ratio, false),
        opt(s.novelty_ratio, false)
    )
}

fn comparison(r: &SampleReport, second_prefix: &str) -> String {
    r.comparisons
        .iter()
        .find(|c| c.first == r.sources[0].name && c.second.starts_with(second_prefix))
        .map_or("–".into(), |c| {
            format!(
                "{:+.1} pp ({:+.1} to {:+.1}), {}",
                100.0 * c.difference.mean,
                100.0 * c.difference.lo,
                100.0 * c.difference.hi,
                c.verdict.text()
            )
        })
}

fn markdown(
    out: &Path,
    by_hand: &[(String, Vec<Row>)],
    dz: usize,
    seed: u64,
    per_object: usize,
) -> String {
    if by_hand.is_empty() {
        return String::new();
    }
    let mut md = format!(
        "\n## Sampling grasps (the generative test)\n\nWhat a synergy space is for: producing grasps. Each model column at d_z {dz}, seed {seed}: {per_object} codes per object drawn from the prior (z ~ N(0, I); PCA: N(0, its component variances)) and from the aggregate posterior of the held-out grasps' codes (μ + σε of a random held-out grasp of the object), decoded with the object's condition and held to the dataset generator's hold test in MuJoCo (the object at the placement point, the fingers closing toward the posture squeezed 15° further, at least two fingers on the object, the six-direction push test). Valid: held / tested, Wilson 95 % interval; coverage: the share of the object's grasp types that the valid samples' nearest training grasps cover; diversity: mean pairwise RMS distance of the valid samples ÷ that of the object's training grasps; novelty: mean RMS distance to the nearest training grasp ÷ that of the held-out grasps (0: copies of the training set). Δ: valid share paired object by object, bootstrap 95 % interval over objects, margin 10 points. Made by `synergy sample --model grid/cells/<cell>/model --per-object {per_object} [--draw posterior]`; each run is kept in `sample/`.\n\n"
    );
    for (hand, rows) in by_hand {
        md.push_str(&format!("### {hand}\n\n| source | codes | valid | coverage | diversity ÷ data | novelty ÷ held-out | Δ valid vs held-out grasps | Δ valid vs uniform random |\n|---|---|---|---|---|---|---|---|\n"));
        if let Some(first) = rows.first().and_then(|r| r.reports.first()) {
            for s in &first.sources[1..] {
                md.push_str(&format!("| {} | — | {} | — | — |\n", s.name, cells(s)));
            }
        }
        for row in rows {
            for r in &row.reports {
                md.push_str(&format!(
                    "| {} | {} | {} | {} | {} |\n",
                    row.model,
                    r.draw.name(),
                    cells(&r.sources[0]),
                    comparison(r, "ref: held-out"),
                    comparison(r, "ref: uniform")
                ));
            }
        }
        let sheets: Vec<&Row> = rows
            .iter()
            .filter(|r| out.join("sample").join(sheet_name(&r.folder)).exists())
            .collect();
        if !sheets.is_empty() {
            md.push_str(&format!("\nSample sheets of {hand} (prior codes; per object the first sample the test kept, as the hand holds it; objects with none held are left out):\n\n"));
        }
        for row in sheets {
            md.push_str(&format!(
                "**{}**\n\n![{} prior samples of {hand}](sample/{})\n\n",
                row.model,
                row.model,
                sheet_name(&row.folder)
            ));
        }
    }
    md
}
