//! `synergy encode`, `decode`, `reconstruct` and `model info`, and what `train` and `sweep`
//! share (the loss flags, metrics by name).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;

use super::table::Table;
use super::{LoadArgs, Status};
use crate::codes;
use crate::dataset::{self, Dataset};
use crate::model::checkpoint::TrainedModel;
use crate::model::fit::{self};
use crate::model::Metric;
use crate::plugins::{self};

#[derive(Debug, Args)]
pub(super) struct LossArgs {
    /// The reconstruction term: the thesis' `sum` over joints (mean over grasps; a Gaussian
    /// decoder, so w_KL = 1 is the ordinary ELBO), or the `mean` over grasps and joints. Sum is
    /// the default: it reconstructs about 4× better at w_KL = 1e-3 (docs/results/kl-weight.md).
    #[arg(long, value_enum, default_value = "sum")]
    pub(super) reconstruction: crate::model::train::Reconstruction,
    /// Rescale the metric's G before training: `unit` divides it by its mean eigenvalue (the
    /// metric sets the shape, --w-dz/--w-cz the strength), `none` uses it as given. Unit is the
    /// default: with `none`, metrics 1 and 2 (as the thesis sums them over the 20 objects, G ≈ 9·I on iCub and 15·I on Shadow) collapse at most
    /// latent sizes (docs/results/metric-scale.md).
    #[arg(long, value_enum, default_value = "unit")]
    pub(super) metric_scale: crate::model::train::MetricScale,
    /// The codes D_z and C_z measure: the encoder means `mu` (the codes evaluation and paths
    /// use), or the step's sampled `sample` codes z = μ + σε.
    #[arg(long, value_enum, default_value = "mu")]
    pub(super) pair_codes: crate::model::train::PairCodes,
    /// The unit the loss measures joints in: `unit` (each joint's range is 1, thesis §4.1),
    /// `degrees` or `radians`. The reconstruction term and the distances D_z and C_z compare
    /// with are taken in it; the network still reads and writes [0, 1]. On `unit` the thesis'
    /// w_KL 1–15 collapse the latent, on `degrees` they do not
    /// (docs/results/joint-scale.md). PCA ignores it.
    #[arg(long, value_enum, default_value = "unit")]
    pub(super) joint_scale: crate::model::train::JointScale,
}

/// The built-in metric or a plugin by name; notes and warnings of the search go to stderr.
pub(super) fn metric_by_name(
    name: &str,
    params: &[String],
    dirs: &[PathBuf],
) -> anyhow::Result<Box<dyn Metric>> {
    Ok(shown(plugins::metric_by_name(name, params, dirs))?.metric)
}

/// A resolved metric with its notes printed, or the error with its warnings printed first.
pub(super) fn shown(
    r: Result<plugins::Resolved, plugins::ResolveError>,
) -> anyhow::Result<plugins::Resolved> {
    match r {
        Ok(r) => {
            for n in &r.notes {
                crate::stderr_line!("{n}");
            }
            Ok(r)
        }
        Err(e) => {
            for w in &e.warnings {
                crate::stderr_line!("{w}");
            }
            Err(anyhow::Error::msg(e.message))
        }
    }
}

/// `synergy encode` arguments.
#[derive(Debug, Args)]
pub(super) struct EncodeArgs {
    /// The model folder.
    #[arg(long)]
    model: PathBuf,
    /// Grasps to encode.
    #[arg(long)]
    data: PathBuf,
    #[command(flatten)]
    load: LoadArgs,
    /// Write the codes here (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(super) fn encode(args: EncodeArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let model = TrainedModel::load(&args.model).map_err(anyhow::Error::msg)?;
    let Some(ds) = args.load.load(&args.data)? else {
        return Ok(Status::Failed);
    };
    let e = model.encode_dataset(&ds).map_err(anyhow::Error::msg)?;
    let objects: Vec<u8> = ds.labels().iter().map(|l| l.object).collect();
    let grasps: Vec<u8> = ds.labels().iter().map(|l| l.grasp).collect();
    let text = codes::to_csv(&objects, Some(&grasps), &e.mu, Some(&e.sigma));
    emit(out, args.out.as_deref(), &text)
}

/// `synergy decode` arguments.
#[derive(Debug, Args)]
pub(super) struct DecodeArgs {
    /// The model folder.
    #[arg(long)]
    model: PathBuf,
    /// Codes: CSV with `object`, optional `grasp`, and `z1..zK` columns.
    #[arg(long)]
    codes: PathBuf,
    /// Write the grasps here (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(super) fn decode(args: DecodeArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let model = TrainedModel::load(&args.model).map_err(anyhow::Error::msg)?;
    let c = match codes::read(&args.codes, model.model.dz()) {
        Ok(c) => c,
        Err(e) => {
            crate::stderr_line!("{e}");
            return Ok(Status::Failed);
        }
    };
    let x = model
        .decode_degrees(&c.z, &c.objects)
        .map_err(anyhow::Error::msg)?;
    let mut text = String::from("object");
    if c.grasps.is_some() {
        text.push_str(",grasp");
    }
    for j in &model.manifest.joints {
        text.push(',');
        text.push_str(j);
    }
    text.push('\n');
    for i in 0..x.nrows() {
        text.push_str(&c.objects[i].to_string());
        if let Some(g) = &c.grasps {
            text.push_str(&format!(",{}", g[i]));
        }
        for v in x.row(i).iter() {
            text.push_str(&format!(",{v}"));
        }
        text.push('\n');
    }
    emit(out, args.out.as_deref(), &text)
}

fn emit(out: &mut dyn Write, path: Option<&Path>, text: &str) -> anyhow::Result<Status> {
    match path {
        Some(p) => {
            dataset::write_atomically(p, text.as_bytes())
                .with_context(|| format!("cannot write {}", p.display()))?;
            crate::stderr_line!("wrote {}", p.display());
        }
        None => out.write_all(text.as_bytes())?,
    }
    Ok(Status::Done)
}

/// `synergy reconstruct` arguments.
#[derive(Debug, Args)]
pub(super) struct ReconstructArgs {
    /// The model folder.
    #[arg(long)]
    model: PathBuf,
    /// Grasps to reconstruct.
    #[arg(long)]
    data: PathBuf,
    #[command(flatten)]
    load: LoadArgs,
    /// Also write the reconstructed grasps (CSV, degrees) here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub(super) fn reconstruct(args: ReconstructArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let model = TrainedModel::load(&args.model).map_err(anyhow::Error::msg)?;
    let Some(ds) = args.load.load(&args.data)? else {
        return Ok(Status::Failed);
    };
    if ds.content_hash() != model.manifest.dataset.sha256 {
        crate::stderr_line!(
            "note: {} is not the model's training data ({})",
            args.data.display(),
            model.manifest.dataset.file
        );
    }
    let err = fit::reconstruction_error(&model, &ds).map_err(anyhow::Error::msg)?;
    if let Some(p) = &args.out {
        let x = model.reconstruct_dataset(&ds).map_err(anyhow::Error::msg)?;
        let clamped: Vec<f64> = (0..x.nrows())
            .flat_map(|i| (0..x.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| {
                let joint = &ds.spec().joints[j];
                x[(i, j)].clamp(joint.min_deg, joint.max_deg)
            })
            .collect();
        let rec = Dataset::new(
            ds.hand(),
            clamped,
            ds.labels().to_vec(),
            ds.poses().map(<[_]>::to_vec),
            &Default::default(),
        )
        .map_err(|e| anyhow::anyhow!("{e}"))?;
        dataset::save(&rec, p).with_context(|| format!("cannot write {}", p.display()))?;
        crate::stderr_line!("wrote {}", p.display());
    }
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&err)?)?;
    } else {
        writeln!(
            out,
            "reconstruction MSE {:.4} deg² (RMSE {:.3} deg) over {} grasps",
            err.mse_deg2,
            err.mse_deg2.sqrt(),
            ds.len()
        )?;
        let mut t = Table::new(&["joint", ">MSE deg²", ">RMSE deg"]);
        for (j, e) in ds.spec().joints.iter().zip(&err.per_joint_deg2) {
            t.row(vec![
                j.name.into(),
                format!("{e:.4}"),
                format!("{:.3}", e.sqrt()),
            ]);
        }
        write!(out, "{t}")?;
    }
    Ok(Status::Done)
}

pub(super) fn info(dir: &Path, json: bool, out: &mut dyn Write) -> anyhow::Result<Status> {
    let model = TrainedModel::load(dir).map_err(anyhow::Error::msg)?;
    let m = &model.manifest;
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(m)?)?;
        return Ok(Status::Done);
    }
    writeln!(out, "{}", dir.display())?;
    writeln!(out, "  kind            {}", m.kind)?;
    writeln!(
        out,
        "  hand            {} ({} joints)",
        m.hand,
        m.joints.len()
    )?;
    writeln!(out, "  latent size     {}", m.sizes.dz)?;
    if m.kind == "cvae" {
        let list = |v: &[usize]| {
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let activations = m
            .activations
            .as_ref()
            .map_or(String::new(), |(h, o)| format!(" ({h} hidden, {o} output)"));
        writeln!(
            out,
            "  hidden          {}{activations}",
            list(&m.sizes.hidden)
        )?;
        let conditions: Vec<usize> = m.conditions.iter().map(|&c| usize::from(c)).collect();
        writeln!(
            out,
            "  conditions      {} objects: {}",
            m.sizes.c,
            list(&conditions)
        )?;
    }
    if let Some(w) = &m.loss_weights {
        writeln!(
            out,
            "  loss weights    KL {}  D_z {}  C_z {}",
            w.kl, w.dz, w.cz
        )?;
    }
    if let Some(me) = &m.metric {
        writeln!(
            out,
            "  metric          {} {}{} (codes: {}; G scale: {})",
            me.name,
            me.version,
            me.params
                .iter()
                .map(|(k, v)| format!(" {k}={v}"))
                .collect::<String>(),
            me.codes,
            match me.scale {
                crate::model::train::MetricScale::None => "as given".to_string(),
                crate::model::train::MetricScale::Unit =>
                    format!("unit, the metric's G divided by {:.4}", me.scale_divisor),
            }
        )?;
        if let Some(file) = &me.source {
            writeln!(
                out,
                "  plugin file     {file}{}",
                me.source_sha256
                    .as_ref()
                    .map_or(String::new(), |h| format!(" (sha256 {h})"))
            )?;
        }
        for row in &me.g {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:9.4}")).collect();
            writeln!(out, "    G  [{}]", cells.join(" "))?;
        }
    }
    if let (Some(t), Some(o)) = (&m.training, &m.outcome) {
        writeln!(
            out,
            "  training        {} of {} epochs ({}), lr {}, batch {}, seed {}, {} reconstruction, {:.1} s",
            o.epochs_run,
            t.epochs,
            if o.stopped_early {
                "converged: stopped on a plateau"
            } else {
                "ran to the cap"
            },
            t.lr,
            t.batch.map_or("full".into(), |b| b.to_string()),
            t.seed,
            match t.reconstruction {
                crate::model::train::Reconstruction::Sum => "summed",
                crate::model::train::Reconstruction::Mean => "mean",
            },
            o.seconds
        )?;
        writeln!(
            out,
            "  final loss      MSE {:.6}  KL {:.6}  total {:.6}",
            o.final_terms.mse, o.final_terms.kl, o.final_terms.total
        )?;
    }
    writeln!(
        out,
        "  dataset         {} (N = {}, sha256 {}…)",
        m.dataset.file,
        m.dataset.n,
        &m.dataset.sha256[..12.min(m.dataset.sha256.len())]
    )?;
    writeln!(
        out,
        "  reconstruction  {:.4} deg² MSE on the training data",
        m.reconstruction_mse_deg2
    )?;
    if let Some(c) = &m.collapse {
        writeln!(out, "  collapse        {}", c.text())?;
    }
    if let Some(c) = &m.clustering {
        writeln!(out, "  clustering      {}", c.text())?;
    }
    writeln!(out, "  written by      synergy {}", m.code_version)?;
    Ok(Status::Done)
}
