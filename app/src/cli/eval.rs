//! `synergy eval`: reconstruction error and regrasp-path smoothness of a trained model.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

use anyhow::Context as _;
use clap::Args;

use super::table::Table;
use super::{LoadArgs, Status};
use crate::eval::paths::{Algorithm, EdgeCost, PathSettings};
use crate::eval::{evaluate, EvalSettings, Evaluation};
use crate::model::checkpoint::TrainedModel;

/// `synergy eval` arguments.
#[derive(Debug, Args)]
pub(super) struct EvalArgs {
    /// The model folder.
    #[arg(long)]
    model: PathBuf,
    /// Dataset to evaluate on (default: the model's training data, as its manifest names it).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    load: LoadArgs,
    /// Same-object pairs to draw (object-balanced).
    #[arg(long, default_value_t = 30, value_parser = super::pair_count)]
    pairs: usize,
    /// Algorithms, comma-separated: real-neighbours, latent-neighbours, a-star, interpolation,
    /// geodesic.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "real-neighbours,latent-neighbours,a-star,interpolation,geodesic"
    )]
    algorithms: Vec<Algorithm>,
    #[command(flatten)]
    geodesic: super::GeodesicArgs,
    /// Points of an interpolation or geodesic path (both ends included).
    #[arg(long, default_value_t = 9, value_parser = super::path_steps)]
    steps: usize,
    /// Neighbours per code in A*'s latent k-NN graph.
    #[arg(long, default_value_t = 8)]
    k: usize,
    /// A*'s edge cost: `distance` (admissible heuristic) or `squared` (Alg. 3.2, no heuristic).
    #[arg(long, default_value = "distance", value_parser = ["distance", "squared"])]
    cost: String,
    /// Seed of the pair draw.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A path is on target when both its decoded ends are within this many degrees RMS of
    /// the recorded start and goal grasps; the on-target mean leaves the others out.
    #[arg(long, value_name = "DEGREES", default_value_t = synergy_hands::judge::DEFAULT_GOAL_TOLERANCE_DEG, value_parser = super::goal_tolerance)]
    goal_tolerance: f64,
    /// Where to write evaluation.json, smoothness.csv, pairs.csv and reconstruction.csv
    /// (default: MODEL/eval).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the evaluation as JSON.
    #[arg(long)]
    json: bool,
    /// Evaluate on the model's training file even if it changed since training (its SHA-256
    /// no longer matches the manifest's).
    #[arg(long)]
    allow_changed_data: bool,
}

pub(super) fn run(args: EvalArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let model = TrainedModel::load(&args.model).map_err(anyhow::Error::msg)?;
    let data = args
        .data
        .clone()
        .unwrap_or_else(|| PathBuf::from(&model.manifest.dataset.file));
    let Some(ds) = args.load.load(&data)? else {
        return Ok(Status::Failed);
    };
    let recorded = &model.manifest.dataset.sha256;
    if args.data.is_none() && ds.content_hash() != *recorded && !args.allow_changed_data {
        anyhow::bail!(
            "{} has changed since the model was trained (SHA-256 {}… in the manifest, {}… now): \
             pass --data FILE to evaluate on another dataset, or --allow-changed-data to use \
             this file as it is",
            data.display(),
            &recorded[..12.min(recorded.len())],
            &ds.content_hash()[..12]
        );
    }
    if let Some(twice) = args
        .algorithms
        .iter()
        .enumerate()
        .find(|(i, a)| args.algorithms[..*i].contains(a))
    {
        anyhow::bail!(
            "--algorithms names {} twice: list each algorithm once",
            twice.1.id()
        );
    }
    if args.k == 0 || args.steps < 2 || args.pairs == 0 {
        anyhow::bail!("--k and --pairs must be at least 1 and --steps at least 2");
    }
    let settings = EvalSettings {
        pairs: args.pairs,
        seed: args.seed,
        algorithms: args.algorithms.clone(),
        paths: PathSettings {
            k: args.k,
            cost: if args.cost == "squared" {
                EdgeCost::Squared
            } else {
                EdgeCost::Distance
            },
            steps: args.steps,
            geodesic: args.geodesic.settings(),
        },
        tolerance_deg: args.goal_tolerance,
        ..EvalSettings::default()
    };
    let ev = evaluate(&model, &ds, &settings).map_err(anyhow::Error::msg)?;
    let dir = args.out.clone().unwrap_or_else(|| args.model.join("eval"));
    crate::eval::write_files(&dir, &ev, &ds)
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("cannot write the evaluation to {}", dir.display()))?;
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&ev)?)?;
    } else {
        write!(out, "{}", table(&ev, ds.len()))?;
        writeln!(out, "wrote {}", dir.display())?;
    }
    Ok(Status::Done)
}

/// The human table: reconstruction and collapse, then one row per algorithm.
pub(super) fn table(ev: &Evaluation, n: usize) -> String {
    let mut s = String::new();
    let r = &ev.reconstruction;
    let _ = writeln!(
        s,
        "reconstruction MSE {:.3} deg² (RMSE {:.3} deg) over {n} grasps",
        r.mse_deg2,
        r.mse_deg2.sqrt()
    );
    if let Some(h) = &ev.held_out {
        let _ = writeln!(
            s,
            "held out ({:.0} %, split seed {}): {} grasps, MSE {:.3} deg² against {:.3} on the {} trained on: generalisation gap {:+.3} deg²",
            100.0 * h.holdout.fraction,
            h.holdout.seed,
            h.grasps,
            h.held_out.mse_deg2,
            h.training.mse_deg2,
            n - h.grasps,
            h.gap_deg2
        );
    }
    if let Some(c) = &ev.collapse {
        let _ = writeln!(s, "{}", c.text());
    }
    let _ = writeln!(s, "{}", ev.clustering.text());
    let source = match ev.pair_source {
        crate::dataset::pairs::PairSource::HeldOut => format!(
            "held-out same-object pairs, stratified by object and distance; {} trivial pairs (start within {}° RMS of the goal) set apart",
            ev.trivial_pairs, ev.settings.tolerance_deg
        ),
        crate::dataset::pairs::PairSource::AllGrasps => {
            "same-object pairs of grasps the model trained on (train with --holdout to test on unseen ones)".into()
        }
    };
    let _ = writeln!(
        s,
        "paths over {} {source} (degrees; on target = both decoded ends within {}° RMS of the recorded grasps)",
        ev.test_pairs, ev.settings.tolerance_deg
    );
    let mut t = Table::new(&[
        "algorithm",
        ">smooth. mean",
        ">median",
        ">std",
        ">on-target mean",
        ">end-to-end",
        ">÷ direct",
        ">start err °RMS",
        ">goal err °RMS",
        ">reached",
        ">unreachable",
        ">off target",
    ]);
    let f = |st: &Option<crate::eval::Stats>, g: &dyn Fn(&crate::eval::Stats) -> f64| {
        st.as_ref()
            .map_or("—".to_string(), |s| format!("{:.2}", g(s)))
    };
    for (alg, sum) in &ev.summary {
        let reached = sum.pairs - sum.unreachable;
        t.row(vec![
            alg.id().to_string(),
            f(&sum.smoothness, &|s| s.mean),
            f(&sum.smoothness, &|s| s.median),
            f(&sum.smoothness, &|s| s.std),
            f(&sum.smoothness_on_target, &|s| s.mean),
            f(&sum.end_to_end, &|s| s.mean),
            f(&sum.ratio, &|s| s.mean),
            f(&sum.start_error_deg_rms, &|s| s.mean),
            f(&sum.goal_error_deg_rms, &|s| s.mean),
            format!("{reached}/{}", sum.pairs),
            sum.unreachable.to_string(),
            sum.off_target.to_string(),
        ]);
    }
    s.push_str(&t.to_string());
    if let Some(g) = ev
        .summary
        .get(&Algorithm::Geodesic)
        .and_then(|sum| sum.geodesic.as_ref())
    {
        let gs = &ev.settings.paths.geodesic;
        let _ = writeln!(
            s,
            "geodesic: curve energy {:.1} → {:.1} deg², smoothness {:.2} → {:.2} (means, from the {} start), \
             {:.0} iterations (median), {} of {} converged (tolerance {:e}, cap {}, data weight {})",
            g.energy_before.mean,
            g.energy_after.mean,
            g.smoothness_before.mean,
            ev.summary[&Algorithm::Geodesic]
                .smoothness
                .map_or(f64::NAN, |s| s.mean),
            gs.init.id(),
            g.iterations.median,
            g.converged,
            g.iterations.count,
            gs.tolerance,
            gs.max_iterations,
            gs.data_weight
        );
    }
    s
}
