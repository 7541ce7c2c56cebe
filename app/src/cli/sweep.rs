//! `synergy sweep`: train and evaluate the grid of the thesis, resumably and in parallel.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context as _};
use clap::Args;

use super::table::Table;
use super::{model::metric_taking_declared, LoadArgs, Status};
use crate::dataset;
use crate::eval::paths::{Algorithm, EdgeCost, PathSettings};
use crate::eval::EvalSettings;
use crate::model::train::TrainConfig;
use crate::model::{LossWeights, Metric};
use crate::sweep::{self, CellResult, ModelSpec, SweepPlan};

/// `synergy sweep` arguments.
#[derive(Debug, Args)]
pub(super) struct SweepArgs {
    /// A dataset (repeat for each hand).
    #[arg(long = "data", required = true)]
    data: Vec<PathBuf>,
    #[command(flatten)]
    load: LoadArgs,
    /// Model columns: `pca`, `original` (plain CVAE) and metric names (CVAE + D_z + C_z).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "pca,original,metric1-object-spread,metric2-closest-grasps,metric3-nearest-neighbour"
    )]
    models: Vec<String>,
    /// Latent sizes: a range `2..=9` (or `2..9`, also inclusive) or a list `2,3,5`.
    #[arg(long, default_value = "2..=9")]
    dz: String,
    /// KL weights, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.001")]
    kl: Vec<f64>,
    /// D_z weight of metric models.
    #[arg(long, default_value_t = 1.0)]
    w_dz: f64,
    /// C_z weight of metric models.
    #[arg(long, default_value_t = 1.0)]
    w_cz: f64,
    /// The epoch cap per cell; training stops earlier on a plateau (--early-stop). The plain
    /// CVAE at d_z = 5 reaches its plateau at epoch ~3500 (iCub) and ~3800 (Shadow) under the
    /// mean reconstruction, but only at ~4500 and ~6300 under the default sum, so many cells hit
    /// this cap; each result row records it (docs/results/convergence.md).
    #[arg(long, default_value_t = 4000)]
    epochs: usize,
    /// Stop a cell's training when its total loss has not improved by --min-gain for this
    /// many epochs (0: always run --epochs).
    #[arg(long, value_name = "EPOCHS", default_value_t = 200)]
    early_stop: usize,
    #[command(flatten)]
    loss: super::model::LossArgs,
    /// The relative improvement on the best total loss that counts for --early-stop.
    #[arg(long, value_name = "REL", default_value_t = crate::model::train::DEFAULT_MIN_GAIN)]
    min_gain: f64,
    /// Adam learning rate.
    #[arg(long, default_value_t = 3e-3)]
    lr: f64,
    /// Hidden widths.
    #[arg(long, default_value = "64,64", value_delimiter = ',')]
    hidden: Vec<usize>,
    /// Seed of training (one seed; see --seeds).
    #[arg(long, default_value_t = 0, conflicts_with = "seeds")]
    seed: u64,
    /// Training seeds, comma-separated: every CVAE cell is trained once per seed and the
    /// tables show mean ± std over them, the plots error bars (PCA is trained once).
    #[arg(long, value_delimiter = ',')]
    seeds: Vec<u64>,
    /// Seed of the test-pair draw: the same pairs for every model of the sweep, written once
    /// as pairs_<dataset file stem>.csv.
    #[arg(long, default_value_t = 0)]
    pair_seed: u64,
    /// Same-object pairs per evaluation.
    #[arg(long, default_value_t = 30, value_parser = super::pair_count)]
    pairs: usize,
    /// Interpolation and geodesic points.
    #[arg(long, default_value_t = 9, value_parser = super::path_steps)]
    steps: usize,
    #[command(flatten)]
    geodesic: super::GeodesicArgs,
    /// A* neighbours.
    #[arg(long, default_value_t = 8)]
    k: usize,
    /// Cells run at once (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only slice K of N of the cells (1-based, deterministic), for several machines;
    /// `synergy report DIR --merge SHARD_DIR ...` joins the slices.
    #[arg(long, value_name = "K/N")]
    shard: Option<sweep::Shard>,
    /// Also look for metric plugins here (repeatable).
    #[arg(long = "plugins", value_name = "DIR", value_parser = super::plugin_folder)]
    plugin_dirs: Vec<PathBuf>,
    /// A metric parameter, `name=value` (repeatable), given to every metric column that
    /// declares it (metrics 1 and 2 both take `alpha` and `beta`); it is part of the cells' key.
    #[arg(long = "metric-param", value_name = "NAME=VALUE")]
    metric_params: Vec<String>,
    /// The results folder (resumed if it holds an earlier run of the same grid).
    #[arg(long)]
    out: PathBuf,
    /// Also replay every cell's interpolation paths in MuJoCo and record the success rate.
    #[arg(long)]
    simulate: bool,
    /// Goal tolerance (degrees RMS): decoded path ends beyond it are off target, and a
    /// simulated regrasp must end within it of the goal grasp.
    #[arg(long, value_name = "DEGREES", default_value_t = synergy_hands::judge::DEFAULT_GOAL_TOLERANCE_DEG, value_parser = super::goal_tolerance)]
    goal_tolerance: f64,
}

fn parse_dz(s: &str) -> anyhow::Result<Vec<usize>> {
    let parse = |v: &str| {
        v.trim()
            .parse::<usize>()
            .with_context(|| format!("--dz '{s}': '{v}' is not a latent size"))
    };
    let list: Vec<usize> = if let Some((a, b)) = s.split_once("..") {
        let (a, b) = (parse(a)?, parse(b.trim_start_matches('='))?);
        (a..=b).collect()
    } else {
        s.split(',').map(parse).collect::<Result<_, _>>()?
    };
    if list.is_empty() || list.contains(&0) {
        bail!("--dz '{s}': expected latent sizes of at least 1");
    }
    Ok(list)
}

pub(super) fn run(args: SweepArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let dzs = parse_dz(&args.dz)?;
    let mut loaded = Vec::new();
    for file in &args.data {
        let Some(d) = args.load.load(file)? else {
            return Ok(Status::Failed);
        };
        loaded.push((file.clone(), d));
    }
    let models: Vec<ModelSpec> = args.models.iter().map(|m| ModelSpec::parse(m)).collect();
    if let Some(bad) = args.metric_params.iter().find(|p| !p.contains('=')) {
        bail!("--metric-param '{bad}': expected NAME=VALUE");
    }
    let mut metrics: BTreeMap<String, Box<dyn Metric>> = BTreeMap::new();
    let mut taken = Vec::new();
    // One discovery for every metric column (each plugin is described by a worker once).
    let found = if models.iter().any(|m| matches!(m, ModelSpec::Metric(_))) {
        crate::plugins::discover(&args.plugin_dirs)
    } else {
        crate::plugins::Discovery::default()
    };
    for m in &models {
        if let ModelSpec::Metric(name) = m {
            let (metric, used) = metric_taking_declared(&found, name, &args.metric_params)?;
            metrics.insert(name.clone(), metric);
            taken.extend(used);
        }
    }
    if let Some(unused) = args.metric_params.iter().find(|p| !taken.contains(p)) {
        let columns: Vec<&str> = metrics.keys().map(String::as_str).collect();
        bail!(
            "--metric-param '{unused}': no metric column takes it (metric columns: {})",
            if columns.is_empty() {
                "none".to_string()
            } else {
                columns.join(", ")
            }
        );
    }
    let train = TrainConfig {
        dz: dzs[0],
        hidden: args.hidden.clone(),
        epochs: args.epochs,
        lr: args.lr,
        batch: None,
        weights: LossWeights {
            kl: args.kl[0],
            dz: 0.0,
            cz: 0.0,
        },
        seed: args.seed,
        early_stop: (args.early_stop > 0).then_some(args.early_stop),
        min_gain: args.min_gain,
        metric_scale: args.loss.metric_scale,
        reconstruction: args.loss.reconstruction,
        pair_codes: args.loss.pair_codes,
    };
    train.check().map_err(anyhow::Error::msg)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let plan = SweepPlan {
        datasets: loaded.iter().map(|(f, d)| (f.clone(), d)).collect(),
        models,
        dzs,
        kls: args.kl.clone(),
        seeds: if args.seeds.is_empty() {
            vec![args.seed]
        } else {
            args.seeds.clone()
        },
        train,
        metric_weights: (args.w_dz, args.w_cz),
        eval: EvalSettings {
            pairs: args.pairs,
            seed: args.pair_seed,
            algorithms: Algorithm::ALL.to_vec(),
            paths: PathSettings {
                k: args.k,
                cost: EdgeCost::Distance,
                steps: args.steps,
                geodesic: args.geodesic.settings(),
            },
            tolerance_deg: args.goal_tolerance,
        },
        metrics,
        jobs,
        simulate: args.simulate,
        shard: args.shard,
    };
    let started = Instant::now();
    let total = sweep::planned_cells(&plan).len();
    match plan.shard {
        Some(s) => eprintln!(
            "sweep: shard {}/{}: {total} of {} cells on {jobs} workers into {}",
            s.index,
            s.count,
            sweep::cells(&plan).len(),
            args.out.display()
        ),
        None => eprintln!(
            "sweep: {total} cells on {jobs} workers into {}",
            args.out.display()
        ),
    }
    let results = sweep::run(&plan, &args.out, &|n, total, r, skipped| {
        let c = &r.cell;
        let what = match (&r.error, skipped) {
            (_, true) => "already done".to_string(),
            (Some(e), _) => format!("FAILED: {e}"),
            (None, _) => {
                let smooth = |alg: &str| r.smoothness_mean.get(alg).copied().unwrap_or(f64::NAN);
                format!(
                    "MSE {:.2} deg², interpolation AS {:.2} deg, geodesic {:.2}{}{} ({:.1} s)",
                    r.reconstruction_mse_deg2.unwrap_or(f64::NAN),
                    smooth("interpolation"),
                    smooth("geodesic"),
                    if r.collapsed == Some(true) {
                        ", COLLAPSED"
                    } else {
                        ""
                    },
                    r.simulation.as_ref().map_or(String::new(), |t| format!(
                        ", {}/{} regrasps succeeded in simulation{}",
                        t.successes,
                        t.pairs,
                        r.geodesic_simulation
                            .as_ref()
                            .map_or(String::new(), |g| format!(
                                " ({}/{} geodesic)",
                                g.successes, g.pairs
                            ))
                    )),
                    r.seconds
                )
            }
        };
        eprintln!(
            "[{n}/{total}] {} {} d_z={} kl={} seed {}: {what}",
            c.hand,
            c.model.id(),
            c.dz,
            c.kl,
            c.seed
        );
    })
    .map_err(anyhow::Error::msg)?;
    write_tables(&args.out, &results, &plan)?;
    sweep::write_report(&args.out, &results).map_err(anyhow::Error::msg)?;
    let failed = results.iter().filter(|r| r.error.is_some()).count();
    print_tables(&results, out)?;
    writeln!(
        out,
        "\n{total} cells ({failed} failed) in {:.1} s; tables, plots and report.md in {}",
        started.elapsed().as_secs_f64(),
        args.out.display()
    )?;
    Ok(if failed > 0 {
        Status::Failed
    } else {
        Status::Done
    })
}

/// `synergy report DIR`: print a sweep's tables and (re)write its report.md and plots; with
/// `--merge`, first join shard folders into DIR (their results, tables and test pairs).
pub(super) fn report(
    dir: &std::path::Path,
    merge: &[std::path::PathBuf],
    out: &mut dyn Write,
) -> anyhow::Result<Status> {
    if !merge.is_empty() {
        merge_shards(dir, merge)?;
    }
    let results = sweep::read_results(dir).map_err(anyhow::Error::msg)?;
    print_tables(&results, out)?;
    sweep::write_report(dir, &results).map_err(anyhow::Error::msg)?;
    writeln!(out, "\nwrote {}", dir.join("report.md").display())?;
    Ok(Status::Done)
}

/// Join shard folders into `dir`: every cell once (by key; a key in two shards is the same
/// cell, kept once), in table order as the shards ran them, with the results, the figure CSVs
/// and the test pairs (which every shard draws alike).
fn merge_shards(dir: &std::path::Path, shards: &[std::path::PathBuf]) -> anyhow::Result<()> {
    let mut results: Vec<CellResult> = Vec::new();
    for s in shards {
        for r in sweep::read_results(s).map_err(anyhow::Error::msg)? {
            if !results.iter().any(|x| x.key == r.key) {
                results.push(r);
            }
        }
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let put = |name: String, text: String| {
        dataset::write_atomically(&dir.join(&name), text.as_bytes())
            .with_context(|| format!("cannot write {name}"))
    };
    put("results.csv".into(), sweep::results_csv(&results))?;
    put(
        "results.json".into(),
        serde_json::to_string_pretty(&results)?,
    )?;
    let (hands, kls) = hands_and_kls(&results);
    for hand in &hands {
        write_figure_csvs(&put, &results, hand, &kls)?;
    }
    for s in shards {
        for e in std::fs::read_dir(s).with_context(|| format!("cannot read {}", s.display()))? {
            let e = e?;
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with("pairs_") && name.ends_with(".csv") && !dir.join(&name).exists() {
                put(name, std::fs::read_to_string(e.path())?)?;
            }
        }
    }
    eprintln!(
        "report: {} cells from {} shard folder(s) merged into {}",
        results.len(),
        shards.len(),
        dir.display()
    );
    Ok(())
}

/// The hands of the results, and the KL weights of their CVAE cells, in first-seen order.
fn hands_and_kls(results: &[CellResult]) -> (Vec<String>, Vec<f64>) {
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

/// A hand's figure tables per KL weight: reconstruction and each algorithm's smoothness.
fn write_figure_csvs(
    put: &dyn Fn(String, String) -> anyhow::Result<()>,
    results: &[CellResult],
    hand: &str,
    kls: &[f64],
) -> anyhow::Result<()> {
    for &kl in kls {
        put(
            format!("reconstruction_{hand}_kl{kl}.csv"),
            sweep::figure_csv(results, hand, kl, &|r| r.reconstruction_mse_deg2),
        )?;
        for a in Algorithm::ALL {
            let id = a.id().to_string();
            put(
                format!("smoothness_{hand}_{id}_kl{kl}.csv"),
                sweep::figure_csv(results, hand, kl, &|r| r.smoothness_mean.get(&id).copied()),
            )?;
        }
    }
    Ok(())
}

/// Every figure's table, per hand and KL weight.
fn print_tables(results: &[CellResult], out: &mut dyn Write) -> anyhow::Result<()> {
    let (hands, kls) = hands_and_kls(results);
    for hand in &hands {
        for &kl in &kls {
            writeln!(out, "\n{hand}, KL weight {kl}: reconstruction MSE (deg²)")?;
            write!(
                out,
                "{}",
                figure_table(results, hand, kl, &|r| r.reconstruction_mse_deg2)
            )?;
            if results.iter().any(|r| r.simulation_success_pct.is_some()) {
                writeln!(
                    out,
                    "{hand}, KL weight {kl}: regrasp success in simulation, interpolation (%)"
                )?;
                write!(
                    out,
                    "{}",
                    figure_table(results, hand, kl, &|r| r.simulation_success_pct)
                )?;
            }
            for a in Algorithm::ALL {
                let id = a.id().to_string();
                writeln!(
                    out,
                    "{hand}, KL weight {kl}: mean accumulated smoothness, {id} (deg)"
                )?;
                write!(
                    out,
                    "{}",
                    figure_table(results, hand, kl, &|r| r.smoothness_mean.get(&id).copied())
                )?;
            }
        }
    }
    Ok(())
}

fn figure_table(
    results: &[CellResult],
    hand: &str,
    kl: f64,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> String {
    let (header, rows) = sweep::figure_cells(results, hand, kl, value);
    let header: Vec<String> = header.iter().map(|h| format!(">{h}")).collect();
    let refs: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(&refs);
    for r in rows {
        t.row(r);
    }
    t.to_string()
}

fn write_tables(
    out: &std::path::Path,
    results: &[CellResult],
    plan: &SweepPlan<'_>,
) -> anyhow::Result<()> {
    let put = |name: String, text: String| {
        dataset::write_atomically(&out.join(&name), text.as_bytes())
            .with_context(|| format!("cannot write {name}"))
    };
    put("results.csv".into(), sweep::results_csv(results))?;
    put(
        "results.json".into(),
        serde_json::to_string_pretty(results)?,
    )?;
    for (file, ds) in &plan.datasets {
        let hand = ds.hand().id();
        let mut pairs = format!(
            "# test pairs of {} (seed {}), 0-based grasp indices\na,b,object\n",
            file.display(),
            plan.eval.seed
        );
        for (a, b) in dataset::prepare::draw_pairs(ds.labels(), plan.eval.pairs, plan.eval.seed) {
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
