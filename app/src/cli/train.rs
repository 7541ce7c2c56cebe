//! `synergy train`: fit a model with live progress, save it with its loss history.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _};
use clap::Args;
use serde_json::json;

use super::model::{metric_by_name, LossArgs};
use super::table::Table;
use super::{LoadArgs, Status};
use crate::dataset::Dataset;
use crate::model::checkpoint::{MANIFEST_FILE, WEIGHTS_FILE};
use crate::model::fit::ModelKind;
use crate::model::train::{StopHandle, TrainConfig, TrainEvent};
use crate::model::{LossTerms, LossWeights};

/// `synergy train` arguments.
#[derive(Debug, Args)]
pub(super) struct TrainArgs {
    /// Training dataset (.csv, or a NumPy pair folder; default: the bundled dataset of --hand,
    /// else the bundled iCub dataset).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    load: LoadArgs,
    /// Where to write the model (manifest.json + weights.safetensors).
    #[arg(long)]
    out: PathBuf,
    /// Replace a model already in --out.
    #[arg(long)]
    force: bool,
    /// Model kind: `cvae` or `pca`.
    #[arg(long, default_value = "cvae", value_parser = ["cvae", "pca"])]
    model: String,
    /// Latent size d_z.
    #[arg(long, default_value_t = 3)]
    dz: usize,
    /// The metric tensor G for D_z and C_z: `euclidean` (G = I) or a plugin's name.
    #[arg(long, default_value = "euclidean")]
    metric: String,
    /// A metric parameter, `name=value` (repeatable).
    #[arg(long = "metric-param", value_name = "NAME=VALUE")]
    metric_params: Vec<String>,
    /// Also look for metric plugins in this folder (repeatable; before $SYNERGY_PLUGIN_PATH
    /// and the executable's folder).
    #[arg(long = "plugins", value_name = "DIR", value_parser = super::plugin_folder)]
    plugin_dirs: Vec<PathBuf>,
    /// Refuse a plugin's G that is not positive definite instead of projecting it.
    #[arg(long)]
    strict: bool,
    /// Weight of the KL divergence.
    #[arg(long, default_value_t = 1e-3)]
    w_kl: f64,
    /// Weight of the pairwise geodesic term D_z.
    #[arg(long, default_value_t = 0.0)]
    w_dz: f64,
    /// Weight of the centre term C_z.
    #[arg(long, default_value_t = 0.0)]
    w_cz: f64,
    /// Training epochs (at most a million).
    #[arg(long, default_value_t = 1000, value_parser = super::args::epoch_count)]
    epochs: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 3e-3)]
    lr: f64,
    /// Mini-batch size (default: the full dataset in one batch).
    #[arg(long)]
    batch: Option<usize>,
    /// Hidden layer widths, comma-separated (the decoder mirrors them).
    #[arg(long, default_value = "64,64", value_delimiter = ',')]
    hidden: Vec<usize>,
    /// Seed for initialisation, noise and batch order.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Stop on a plateau: when the total loss (with --validation: the validation grasps'
    /// reconstruction error) has not improved on its best by --min-gain (relative) for this
    /// many epochs in a row; --epochs stays the cap.
    #[arg(long, value_name = "EPOCHS")]
    early_stop: Option<usize>,
    /// Keep this share (0–0.9) of each object's grasps out of training, stratified by grasp
    /// type; the manifest records the split, and `eval` reports the held-out reconstruction
    /// beside the training one.
    #[arg(long, value_name = "SHARE")]
    holdout: Option<f64>,
    /// Seed of the --holdout split.
    #[arg(long, value_name = "SEED", default_value_t = 0, requires = "holdout")]
    split_seed: u64,
    /// Keep this share (0–0.5) of the trained grasps out of the gradient as validation
    /// grasps (stratified like --holdout, never the held-out ones): --early-stop then watches
    /// their reconstruction error instead of the training loss, and the model is the epoch
    /// where it was lowest (docs/results/convergence.md).
    #[arg(long, value_name = "SHARE", value_parser = super::args::validation_share)]
    validation: Option<f64>,
    #[command(flatten)]
    loss: LossArgs,
    /// With --early-stop: the relative improvement on the best total loss that counts.
    #[arg(long, value_name = "REL", default_value_t = crate::model::train::DEFAULT_MIN_GAIN)]
    min_gain: f64,
    /// Print no progress.
    #[arg(long)]
    quiet: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// The files a model folder holds of its own: what `train` writes.
const MODEL_FILES: [&str; 4] = [MANIFEST_FILE, WEIGHTS_FILE, "loss.csv", "loss.png"];

/// Whether `out` may receive a model: new, empty, or (with `--force`) a model folder. Any
/// other folder is refused, since saving replaces the folder as a whole.
fn check_model_out(out: &Path, force: bool) -> anyhow::Result<()> {
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        bail!("--out {} exists and is not a folder", out.display());
    }
    if out.join(MANIFEST_FILE).exists() {
        if !force {
            bail!(
                "{} already holds a model: pass --force to replace it",
                out.display()
            );
        }
        // Saving replaces the folder whole: anything in it that is not the model's own
        // would go with the old model, so it is named and kept instead.
        let mut foreign: Vec<String> = std::fs::read_dir(out)
            .with_context(|| format!("cannot read --out {}", out.display()))?
            .flatten()
            .map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                if e.path().is_dir() {
                    format!("{name}/")
                } else {
                    name
                }
            })
            .filter(|n| !MODEL_FILES.contains(&n.as_str()))
            .collect();
        if !foreign.is_empty() {
            foreign.sort();
            bail!(
                "--force would replace {} whole, and it also holds {}, which the model did not \
                 write (an eval/ folder describes the old model): move them out first, or train \
                 into another folder",
                out.display(),
                foreign.join(", ")
            );
        }
        return Ok(());
    }
    let empty = std::fs::read_dir(out)
        .with_context(|| format!("cannot read --out {}", out.display()))?
        .next()
        .is_none();
    if !empty {
        bail!(
            "--out {} holds files but no model: saving replaces the whole folder, so choose a new \
             or empty folder",
            out.display()
        );
    }
    Ok(())
}

pub(super) fn run(args: TrainArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let Some((data, ds)) = super::load_or_bundled(&args.data, &args.load)? else {
        return Ok(Status::Failed);
    };
    // --out is checked, and held against other writers, before any work starts.
    let _lock = crate::folder::FolderLock::acquire(&args.out).map_err(anyhow::Error::msg)?;
    check_model_out(&args.out, args.force)?;
    let metric = metric_by_name(&args.metric, &args.metric_params, &args.plugin_dirs)?;
    let kind = if args.model == "pca" {
        ModelKind::Pca
    } else {
        ModelKind::Cvae
    };
    let config = TrainConfig {
        dz: args.dz,
        hidden: args.hidden.clone(),
        epochs: args.epochs,
        lr: args.lr,
        batch: args.batch,
        weights: LossWeights {
            kl: args.w_kl,
            dz: args.w_dz,
            cz: args.w_cz,
        },
        seed: args.seed,
        early_stop: args.early_stop,
        min_gain: args.min_gain,
        metric_scale: args.loss.metric_scale,
        reconstruction: args.loss.reconstruction,
        pair_codes: args.loss.pair_codes,
        joint_scale: args.loss.joint_scale,
        holdout: args.holdout.map(|fraction| crate::dataset::Holdout {
            fraction,
            seed: args.split_seed,
        }),
        validation: args.validation,
    };
    config.check().map_err(anyhow::Error::msg)?;

    // Train on a worker thread; its events come back through a channel to the progress line.
    let (tx, rx) = mpsc::channel::<TrainEvent>();
    let stop = StopHandle::default();
    let started = Instant::now();
    let (ds_ref, file, config_ref, metric_ref, stop_ref, strict) =
        (&ds, &data, &config, metric.as_ref(), &stop, args.strict);
    let request = crate::training::FitRequest {
        dataset: ds_ref,
        file,
        kind,
        config: config_ref,
        metric: metric_ref,
        strict,
        out: &args.out,
        lock: crate::training::FolderLock::HeldByCaller,
        evaluate: None,
    };
    let result = std::thread::scope(|scope| {
        // The worker owns the sender: when it returns, the channel closes and the loop ends.
        let worker = scope.spawn(move || {
            let mut send = |e: &TrainEvent| {
                let _ = tx.send(e.clone());
            };
            crate::training::train_and_save(&request, &mut send, &|_| {}, stop_ref)
        });
        let mut progress = Progress::new(!args.quiet && kind == ModelKind::Cvae);
        while let Ok(event) = rx.recv() {
            progress.show(&event);
        }
        progress.finish();
        worker.join()
    });
    let saved = match result {
        Ok(Ok(saved)) => saved,
        Ok(Err(crate::training::JobError::Save(e))) => {
            return Err(anyhow::Error::msg(e))
                .with_context(|| format!("saving the model to {}", args.out.display()));
        }
        Ok(Err(e)) => return Err(e.into()),
        Err(_) => bail!("the training thread panicked"),
    };
    for warning in &saved.warnings {
        crate::stderr_line!("warning: {warning}");
    }
    let trained = saved.model;
    let variance = data_variance_deg2(&ds);
    let m = &trained.manifest;
    if args.json {
        let value = json!({
            "out": args.out.display().to_string(), "kind": m.kind, "dz": m.sizes.dz,
            "reconstruction_mse_deg2": m.reconstruction_mse_deg2,
            "holdout": m.holdout,
            "held_out_reconstruction_mse_deg2": m.held_out_reconstruction_mse_deg2,
            "data_variance_deg2": variance,
            "collapse": m.collapse,
            "clustering": m.clustering,
            "outcome": m.outcome, "seconds": started.elapsed().as_secs_f64(),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
    } else {
        if let Some(o) = &m.outcome {
            writeln!(
                out,
                "trained {} epochs in {:.1} s{}",
                o.epochs_run,
                o.seconds,
                match (o.stopped_early, args.validation.is_some()) {
                    (true, false) => " (converged: the total loss reached a plateau)",
                    (true, true) => " (converged: the validation error reached a plateau)",
                    (false, _) if args.early_stop.is_some() => {
                        " (not converged: the epoch cap came first)"
                    }
                    _ => "",
                }
            )?;
            if let (Some(best), Some(mse)) = (o.best_epoch, o.validation_mse_deg2) {
                writeln!(
                    out,
                    "the model is epoch {best}'s, where the validation grasps' reconstruction was lowest: MSE {mse:.3} deg²"
                )?;
            }
            let mut t = Table::new(&["term", ">first epoch", ">last epoch"]);
            for (name, a, b) in term_rows(&o.first_terms, &o.final_terms) {
                t.row(vec![name.into(), a, b]);
            }
            write!(out, "{t}")?;
        }
        writeln!(
            out,
            "reconstruction MSE {:.3} deg² ({:.2}% of the data variance {:.1} deg²)",
            m.reconstruction_mse_deg2,
            100.0 * m.reconstruction_mse_deg2 / variance,
            variance
        )?;
        if let (Some(h), Some(mse)) = (&m.holdout, m.held_out_reconstruction_mse_deg2) {
            writeln!(
                out,
                "held out {:.0} % of each object's grasps (split seed {}): reconstruction MSE {mse:.3} deg² on them, {:+.3} deg² against the grasps trained on",
                100.0 * h.fraction,
                h.seed,
                mse - m.reconstruction_mse_deg2
            )?;
        }
        if let Some(c) = &m.collapse {
            writeln!(out, "{}", c.text())?;
        }
        if let Some(c) = &m.clustering {
            writeln!(out, "{}", c.text())?;
        }
        writeln!(
            out,
            "wrote {} ({} model, d_z = {})",
            args.out.display(),
            m.kind,
            m.sizes.dz
        )?;
    }
    Ok(Status::Done)
}

/// Mean per-joint variance of the data, degrees²: the MSE of always answering the mean.
fn data_variance_deg2(ds: &Dataset) -> f64 {
    let (n, d) = (ds.len(), ds.dof());
    (0..d)
        .map(|j| {
            let mean = (0..n).map(|i| ds.grasp(i)[j]).sum::<f64>() / n as f64;
            (0..n).map(|i| (ds.grasp(i)[j] - mean).powi(2)).sum::<f64>() / n as f64
        })
        .sum::<f64>()
        / d as f64
}

fn term_rows(a: &LossTerms, b: &LossTerms) -> Vec<(&'static str, String, String)> {
    let f = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.6}"));
    vec![
        ("MSE", f(Some(a.mse)), f(Some(b.mse))),
        ("KL", f(Some(a.kl)), f(Some(b.kl))),
        ("D_z", f(a.dz), f(b.dz)),
        ("C_z", f(a.cz), f(b.cz)),
        ("total", f(Some(a.total)), f(Some(b.total))),
    ]
}

/// The training progress line on stderr: redrawn in place on a terminal (at most 10 times a
/// second), one line per tenth of the run otherwise.
struct Progress {
    enabled: bool,
    tty: bool,
    last: Option<Instant>,
    drew: bool,
}

impl Progress {
    fn new(enabled: bool) -> Self {
        Self {
            enabled,
            tty: std::io::stderr().is_terminal(),
            last: None,
            drew: false,
        }
    }

    fn show(&mut self, event: &TrainEvent) {
        let r = match event {
            TrainEvent::Epoch(r) => r,
            TrainEvent::Warning(w) => {
                if self.drew {
                    crate::stderr_line!();
                    self.drew = false;
                }
                crate::stderr_line!("warning: {w}");
                return;
            }
            TrainEvent::Note(n) => {
                if self.enabled {
                    crate::stderr_line!("{n}…");
                }
                return;
            }
        };
        if !self.enabled {
            return;
        }
        let done = r.epoch == r.epochs;
        let t = &r.terms;
        let opt = |v: Option<f64>| v.map_or("—".into(), |v| format!("{v:.4}"));
        let line = format!(
            "epoch {:>5}/{}  MSE {:.5}  KL {:.4}  D_z {}  C_z {}  total {:.5}  ETA {}s",
            r.epoch,
            r.epochs,
            t.mse,
            t.kl,
            opt(t.dz),
            opt(t.cz),
            t.total,
            r.eta().as_secs()
        );
        if self.tty {
            let due = self
                .last
                .is_none_or(|l| l.elapsed() >= Duration::from_millis(100));
            if due || done {
                crate::stderr_text!("\r\x1b[2K{line}");
                self.last = Some(Instant::now());
                self.drew = true;
            }
        } else if r.epoch == 1 || done || r.epoch % (r.epochs / 10).max(1) == 0 {
            crate::stderr_line!("{line}");
        }
    }

    fn finish(&mut self) {
        if self.drew {
            crate::stderr_line!();
        }
    }
}
