//! `synergy sweep`: train and evaluate the grid of the thesis, resumably and in parallel.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::table::Table;
use super::{LoadArgs, Status};
use crate::eval::paths::{Algorithm, EdgeCost, PathSettings};
use crate::eval::EvalSettings;
use crate::model::train::TrainConfig;
use crate::model::LossWeights;
use crate::sweep::spec::defaults;
use crate::sweep::{self, CellResult, ModelSpec, SweepError, SweepObserver, SweepSpec};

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
        default_value = defaults::MODELS
    )]
    models: Vec<String>,
    /// Latent sizes: a range `2..=9` (or `2..9`, also inclusive) or a list `2,3,5`.
    #[arg(long, default_value = defaults::DZ)]
    dz: String,
    /// KL weights, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.001")]
    kl: Vec<f64>,
    /// D_z weight of metric models.
    #[arg(long, default_value_t = defaults::W_DZ)]
    w_dz: f64,
    /// C_z weight of metric models.
    #[arg(long, default_value_t = defaults::W_CZ)]
    w_cz: f64,
    /// The epoch cap per cell; training stops earlier on a plateau (--early-stop). With the
    /// default validation grasps and mini-batches every cell of the convergence study stopped
    /// on its plateau, at a median of ~400 epochs; each result row records the epochs run and
    /// whether the cap came first (docs/results/convergence.md).
    #[arg(long, default_value_t = defaults::EPOCHS, value_parser = super::args::epoch_count)]
    epochs: usize,
    /// Stop a cell's training when the validation grasps' reconstruction error (the total
    /// loss with --validation 0) has not improved by --min-gain for this many epochs (0:
    /// always run --epochs).
    #[arg(long, value_name = "EPOCHS", default_value_t = defaults::EARLY_STOP)]
    early_stop: usize,
    /// Share of each cell's trained grasps kept out of the gradient as validation grasps,
    /// whose reconstruction error --early-stop watches (the cell's model is their best epoch);
    /// 0 watches the training loss and keeps the last epoch.
    #[arg(long, value_name = "SHARE", default_value_t = defaults::VALIDATION, value_parser = super::args::validation_or_zero)]
    validation: f64,
    /// Mini-batch size of each cell's training (0: the whole trained side in one batch, the
    /// pair terms over all its pairs).
    #[arg(long, value_name = "GRASPS", default_value_t = defaults::BATCH)]
    batch: usize,
    #[command(flatten)]
    loss: super::model::LossArgs,
    /// The relative improvement on the best total loss that counts for --early-stop.
    #[arg(long, value_name = "REL", default_value_t = crate::model::train::DEFAULT_MIN_GAIN)]
    min_gain: f64,
    /// Adam learning rate.
    #[arg(long, default_value_t = defaults::LR)]
    lr: f64,
    /// Hidden widths.
    #[arg(long, default_value = defaults::HIDDEN, value_delimiter = ',')]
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
    /// Same-object test pairs per cell, stratified by object and start–goal distance (fewer
    /// when the held-out grasps have fewer non-trivial pairs).
    #[arg(long, default_value_t = defaults::PAIRS, value_parser = super::pair_count)]
    pairs: usize,
    #[command(flatten)]
    holdout: super::HoldoutArgs,
    /// Interpolation and geodesic points.
    #[arg(long, default_value_t = defaults::STEPS, value_parser = super::path_steps)]
    steps: usize,
    #[command(flatten)]
    geodesic: super::GeodesicArgs,
    /// A* neighbours.
    #[arg(long, default_value_t = defaults::K)]
    k: usize,
    /// Cells run at once (default: the number of cores).
    #[arg(long, value_parser = super::worker_count)]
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
    /// The simulated identity test's weight of the object's position in the palm (degrees of
    /// joint RMS per millimetre; see `simulate --goal-pose-weight`).
    #[arg(long, value_name = "W", default_value_t = crate::regrasp::DEFAULT_POSE_WEIGHT, value_parser = super::pose_weight)]
    goal_pose_weight: f64,
    /// Where simulated regrasps' goals and their neighbours are held from: `recorded` or
    /// `in-place`, the default (see `simulate --goal-reference`; named in cell keys unless
    /// `recorded`, so the keys of results judged against recorded states stay as they were).
    #[arg(long, value_enum, default_value_t = crate::regrasp::GoalReference::default())]
    goal_reference: crate::regrasp::GoalReference,
    /// Physics overrides, `key=value,…`: `friction=` the object's μ (default 1), `mass=` a
    /// multiple of its mass (1), `squeeze=` degrees past a held posture (15), `gravity=push`
    /// (the default: the object's weight pushed along −z during a replay), `off`, `palm-up` or
    /// `sideways` (real gravity), `settle=` seconds per control step (0.2); MuJoCo's solver:
    /// `solver=newton` (default), `cg` or `pgs`, `iterations=` (100), `tolerance=` (1e-8),
    /// `cone=elliptic` (default) or `pyramidal`. Recorded in the output and, when not default,
    /// in cell keys.
    #[arg(long, value_name = "K=V,...", default_value = "default", value_parser = super::physics)]
    physics: synergy_hands::grasp::Physics,
}

impl SweepArgs {
    /// The library request these flags make.
    pub(super) fn spec(&self) -> anyhow::Result<SweepSpec> {
        let dzs = sweep::spec::parse_latent_sizes(&self.dz).map_err(anyhow::Error::msg)?;
        let train = TrainConfig {
            dz: dzs[0],
            hidden: self.hidden.clone(),
            epochs: self.epochs,
            lr: self.lr,
            batch: (self.batch > 0).then_some(self.batch),
            weights: LossWeights {
                kl: self.kl[0],
                dz: 0.0,
                cz: 0.0,
            },
            seed: self.seed,
            early_stop: (self.early_stop > 0).then_some(self.early_stop),
            min_gain: self.min_gain,
            metric_scale: self.loss.metric_scale,
            reconstruction: self.loss.reconstruction,
            pair_codes: self.loss.pair_codes,
            joint_scale: self.loss.joint_scale,
            holdout: self.holdout.holdout(),
            validation: (self.validation > 0.0).then_some(self.validation),
        };
        Ok(SweepSpec {
            data: self.data.clone(),
            load: self.load.options()?,
            models: self.models.iter().map(|m| ModelSpec::parse(m)).collect(),
            dzs,
            kls: self.kl.clone(),
            seeds: if self.seeds.is_empty() {
                vec![self.seed]
            } else {
                self.seeds.clone()
            },
            train,
            metric_weights: (self.w_dz, self.w_cz),
            eval: EvalSettings {
                pairs: self.pairs,
                seed: self.pair_seed,
                algorithms: Algorithm::ALL.to_vec(),
                paths: PathSettings {
                    k: self.k,
                    cost: EdgeCost::Distance,
                    steps: self.steps,
                    geodesic: self.geodesic.settings(),
                },
                tolerance_deg: self.goal_tolerance,
                pose_weight: self.goal_pose_weight,
                physics: self.physics,
                goal_reference: self.goal_reference,
            },
            jobs: self
                .jobs
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
            simulate: self.simulate,
            shard: self.shard,
            plugin_dirs: self.plugin_dirs.clone(),
            metric_params: self.metric_params.clone(),
            out: self.out.clone(),
        })
    }
}

/// A sweep's progress on stderr: its size and folder, then one line per cell.
pub(super) struct Progress;

impl SweepObserver for Progress {
    fn note(&self, text: &str) {
        crate::stderr_line!("{text}");
    }

    fn redo(&self, cell: &sweep::Cell, what: &str) {
        crate::stderr_line!(
            "note: {} was finished, but {what}: running it again",
            cell.id()
        );
    }

    fn start(&self, spec: &SweepSpec, planned: usize, all: usize) {
        let workers = match spec.jobs {
            1 => "1 worker".to_string(),
            n => format!("{n} workers"),
        };
        match spec.shard {
            Some(s) => crate::stderr_line!(
                "sweep: shard {}/{}: {planned} of {all} cells on {workers} into {}",
                s.index,
                s.count,
                spec.out.display()
            ),
            None => crate::stderr_line!(
                "sweep: {planned} cells on {workers} into {}",
                spec.out.display()
            ),
        }
    }

    fn cell(&self, n: usize, total: usize, r: &CellResult, skipped: bool) {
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
        crate::stderr_line!(
            "[{n}/{total}] {} {} d_z={} kl={} seed {}: {what}",
            c.hand,
            c.model.id(),
            c.dz,
            c.kl,
            c.seed
        );
    }
}

/// Run a sweep request, print its tables; a dataset with problems prints them and fails.
pub(super) fn run_spec(spec: &SweepSpec, out: &mut dyn Write) -> anyhow::Result<Status> {
    let started = Instant::now();
    let results = match sweep::execute(spec, &Progress) {
        Ok(r) => r,
        Err(SweepError::Dataset(problems)) => {
            crate::stderr_line!("{problems}");
            return Ok(Status::Failed);
        }
        Err(e) => return Err(anyhow::Error::msg(e.to_string())),
    };
    let failed = results.iter().filter(|r| r.error.is_some()).count();
    print_tables(&results, out)?;
    writeln!(
        out,
        "\n{} cells ({failed} failed) in {:.1} s; tables, plots and report.md in {}",
        results.len(),
        started.elapsed().as_secs_f64(),
        spec.out.display()
    )?;
    Ok(if failed > 0 {
        Status::Failed
    } else {
        Status::Done
    })
}

pub(super) fn run(args: SweepArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    run_spec(&args.spec()?, out)
}

/// `synergy report DIR`: print a sweep's tables and (re)write its report.md and plots; with
/// `--merge`, first join shard folders into DIR (their results, tables and test pairs).
pub(super) fn report(
    dir: &std::path::Path,
    merge: &[std::path::PathBuf],
    options: sweep::MergeOptions,
    out: &mut dyn Write,
) -> anyhow::Result<Status> {
    if !merge.is_empty() {
        let m = sweep::merge_shards(dir, merge, options).map_err(anyhow::Error::msg)?;
        crate::stderr_line!(
            "report: {} of the plan's {} cells from {} shard folder(s) merged into {}",
            m.cells,
            m.planned,
            m.shards,
            dir.display()
        );
        if !m.missing.is_empty() {
            crate::stderr_line!(
                "warning: partial merge: {} cells missing (the report lists them): {}",
                m.missing.len(),
                m.missing.join(", ")
            );
        }
    }
    let results = sweep::read_results(dir).map_err(anyhow::Error::msg)?;
    print_tables(&results, out)?;
    sweep::write_report(dir, &results).map_err(anyhow::Error::msg)?;
    writeln!(out, "\nwrote {}", dir.join("report.md").display())?;
    Ok(Status::Done)
}

/// `synergy compare` arguments.
#[derive(Debug, Args)]
pub(super) struct CompareArgs {
    /// The first sweep folder (the side Δ is measured from: Δ = first − second).
    first: PathBuf,
    /// The second sweep folder (the same datasets and test pairs).
    second: PathBuf,
    /// Compare this column of the first folder (default: every column both have, each with
    /// itself).
    #[arg(long, value_name = "MODEL", requires = "second_model")]
    first_model: Option<String>,
    /// ... against this column of the second folder.
    #[arg(long, value_name = "MODEL", requires = "first_model")]
    second_model: Option<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub(super) fn compare(args: CompareArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let models = args
        .first_model
        .as_deref()
        .zip(args.second_model.as_deref())
        .map(|(a, b)| (ModelSpec::parse(a), ModelSpec::parse(b)));
    let rows = crate::sweep::across::compare_folders(
        &args.first,
        &args.second,
        models.as_ref().map(|(a, b)| (a, b)),
    )
    .map_err(anyhow::Error::msg)?;
    if rows.is_empty() {
        anyhow::bail!(
            "{} and {} have no column in common (name one of each with --first-model and --second-model)",
            args.first.display(),
            args.second.display()
        );
    }
    if args.json {
        let list: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                let d = &r.comparison.difference;
                serde_json::json!({
                    "hand": r.hand, "first": r.first, "second": r.second, "measure": r.measure,
                    "pairs": d.n, "difference": d.mean, "ci95": [d.lo, d.hi],
                    "margin": r.comparison.margin, "verdict": r.comparison.verdict,
                    "cells": [r.comparison.cells.0, r.comparison.cells.1],
                })
            })
            .collect();
        writeln!(out, "{}", serde_json::to_string_pretty(&list)?)?;
        return Ok(Status::Done);
    }
    let mut t = Table::new(&[
        "hand", "first", "second", "measure", ">pairs", ">Δ", ">95 % CI", ">margin", "verdict",
        ">cells",
    ]);
    for r in &rows {
        let (c, d) = (&r.comparison, &r.comparison.difference);
        // Success in percentage points, smoothness in degrees.
        let scale = if r.measure.starts_with("success") {
            100.0
        } else {
            1.0
        };
        t.row(vec![
            r.hand.clone(),
            r.first.clone(),
            r.second.clone(),
            r.measure.clone(),
            d.n.to_string(),
            format!("{:+.2}", scale * d.mean),
            format!("{:+.2} to {:+.2}", scale * d.lo, scale * d.hi),
            format!("{:.2}", scale * c.margin),
            c.verdict.text().to_string(),
            format!("{}/{}", c.cells.0, c.cells.1),
        ]);
    }
    write!(out, "{t}")?;
    writeln!(
        out,
        "Δ = first − second per test pair (success in percentage points, smoothness in degrees; lower smoothness is better), each side pooled over its latent sizes and seeds; 95 % bootstrap interval over pairs (and over each side's cells when it pools several)"
    )?;
    Ok(Status::Done)
}

/// Every figure's table, per hand and KL weight.
fn print_tables(results: &[CellResult], out: &mut dyn Write) -> anyhow::Result<()> {
    let (hands, kls) = sweep::hands_and_kls(results);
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Line {
        #[command(flatten)]
        args: SweepArgs,
    }

    /// The flags' defaults are the library's: a sweep asked for with only --data and --out
    /// is `SweepSpec::new`, whichever side makes it.
    #[test]
    fn the_flags_default_to_the_library_request() {
        let args = Line::try_parse_from(["sweep", "--data", "a.csv", "--out", "o", "--jobs", "3"])
            .expect("parses")
            .args;
        let mut expected = SweepSpec::new(vec![PathBuf::from("a.csv")], PathBuf::from("o"));
        expected.jobs = 3;
        assert_eq!(args.spec().expect("a request"), expected);
        assert_eq!(expected.train.validation, Some(0.1));
        assert_eq!(expected.train.batch, Some(32));
        // `--validation 0 --batch 0` is the training before the convergence study.
        let earlier = Line::try_parse_from([
            "sweep",
            "--data",
            "a.csv",
            "--out",
            "o",
            "--validation",
            "0",
            "--batch",
            "0",
        ])
        .expect("parses")
        .args
        .spec()
        .expect("a request");
        assert_eq!(
            (earlier.train.validation, earlier.train.batch),
            (None, None)
        );
        for bad in ["0.7", "1e9", "x"] {
            let e =
                Line::try_parse_from(["sweep", "--data", "a", "--out", "o", "--validation", bad])
                    .expect_err("refused");
            assert!(
                e.to_string()
                    .contains("expected a share of the trained grasps"),
                "{e}"
            );
        }
    }
}
