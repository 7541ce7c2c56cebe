//! `synergy sample`: the generative test — codes drawn from a model, decoded per object and
//! held to the dataset generator's hold test in MuJoCo, beside the reference rows.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::Args;

use super::{LoadArgs, Status};
use crate::eval::sample::{render_sheet, sample_run, Draw, SampleReport, SampleSettings};

/// Pixels of one tile of a sample sheet.
pub(crate) const SHEET_TILE: (u32, u32) = (320, 240);
use crate::model::checkpoint::TrainedModel;

/// `synergy sample` arguments.
#[derive(Debug, Args)]
pub(super) struct SampleArgs {
    /// The model folder (trained with --holdout: its held-out grasps are the ceiling and the
    /// novelty reference).
    #[arg(long)]
    model: PathBuf,
    /// Postures drawn per object, for the model and each reference row.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1000))]
    per_object: u64,
    /// Where the model's codes come from: its `prior`, or the aggregate `posterior` of the
    /// held-out grasps' codes.
    #[arg(long, value_enum, default_value = "prior")]
    draw: Draw,
    /// Seed of the codes, the reference postures and the bootstrap.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    load: LoadArgs,
    /// Use the model's training file even if it changed since training.
    #[arg(long)]
    allow_changed_data: bool,
    /// Also write sample.json (everything below, per object) into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also render a sheet to this PNG: per object, the model's first sample the test kept,
    /// as the hand holds it.
    #[arg(long, value_name = "PNG")]
    sheet: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

pub(super) fn run(args: SampleArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let model = TrainedModel::load(&args.model).map_err(anyhow::Error::msg)?;
    let Some(holdout) = model.manifest.holdout.filter(|h| h.fraction > 0.0) else {
        anyhow::bail!(
            "{} was trained on every grasp: the sample test needs held-out grasps (its ceiling \
             and novelty reference); train with --holdout SHARE",
            args.model.display()
        );
    };
    let data = PathBuf::from(&model.manifest.dataset.file);
    let Some(ds) = args.load.load(&data)? else {
        return Ok(Status::Failed);
    };
    let recorded = &model.manifest.dataset.sha256;
    if ds.content_hash() != *recorded && !args.allow_changed_data {
        anyhow::bail!(
            "{} has changed since the model was trained (SHA-256 {}… in the manifest, {}… now): \
             its held-out split would not be the model's; pass --allow-changed-data to use it anyway",
            data.display(),
            &recorded[..12.min(recorded.len())],
            &ds.content_hash()[..12]
        );
    }
    model
        .check_dataset(&ds)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let split = holdout.split(ds.labels());
    let settings = SampleSettings {
        per_object: args.per_object as usize,
        draw: args.draw,
        seed: args.seed,
    };
    let objects = ds.grasps_by_object().len();
    let total = objects * settings.per_object * 4;
    let done = AtomicUsize::new(0);
    let (report, sources, held) = sample_run(&model, &ds, &split, &settings, &|k| {
        let now = done.fetch_add(k, Ordering::Relaxed) + k;
        crate::stderr_line!("sample: {now} of about {total} postures held to the test");
    })
    .map_err(anyhow::Error::msg)?;
    if let Some(file) = &args.sheet {
        let drawn = render_sheet(ds.hand(), &sources[0], &held[0], file, SHEET_TILE)
            .map_err(anyhow::Error::msg)?;
        crate::stderr_line!("sample: {} held samples drawn to {}", drawn, file.display());
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)?;
        let file = dir.join("sample.json");
        crate::dataset::write_atomically(&file, serde_json::to_string_pretty(&report)?.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", file.display()))?;
    }
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        write!(out, "{}", table(&report))?;
    }
    Ok(Status::Done)
}

/// The human tables: one row per source, then the paired comparisons.
pub(crate) fn table(r: &SampleReport) -> String {
    let pct = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.0} %", 100.0 * v));
    let ratio = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.2}"));
    let mut s = format!(
        "{} {}: {} codes, {} postures per object and source (seed {})\n\n",
        r.hand,
        r.model,
        r.draw.name(),
        r.per_object,
        r.seed
    );
    s.push_str("| source | valid (held / tested, Wilson 95 % CI) | type coverage | diversity ÷ data | novelty ÷ held-out |\n|---|---|---|---|---|\n");
    for src in &r.sources {
        s.push_str(&format!(
            "| {} | {}/{} = {:.1} % ({:.1}–{:.1} %) | {} | {} | {} |\n",
            src.name,
            src.valid,
            src.tested,
            100.0 * src.valid as f64 / src.tested.max(1) as f64,
            100.0 * src.valid_ci.0,
            100.0 * src.valid_ci.1,
            pct(src.coverage),
            ratio(src.diversity_ratio),
            ratio(src.novelty_ratio),
        ));
    }
    s.push_str("\nValid share, paired object by object (mean over objects, bootstrap 95 % CI over objects; verdict margin 10 pp):\n\n| first | second | difference | verdict |\n|---|---|---|---|\n");
    for c in &r.comparisons {
        s.push_str(&format!(
            "| {} | {} | {:+.1} pp ({:+.1} to {:+.1}) | {} |\n",
            c.first,
            c.second,
            100.0 * c.difference.mean,
            100.0 * c.difference.lo,
            100.0 * c.difference.hi,
            c.verdict.text()
        ));
    }
    s
}
