//! `synergy render`: off-screen PNG frames of dataset grasps and joint-space interpolations.

use std::io::Write;
use std::path::PathBuf;

use anyhow::bail;
use clap::Args;
use synergy_hands::mjcf::Quality;
use synergy_hands::render::Renderer;
use synergy_hands::sim::Simulation;

use super::{LoadArgs, Status};

/// `synergy render` arguments.
#[derive(Debug, Args)]
pub(super) struct RenderArgs {
    /// Dataset the grasps come from (default: the bundled iCub dataset).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    load: LoadArgs,
    /// Render grasp I (0-based row of the dataset).
    #[arg(long, conflicts_with_all = ["from_pair", "sequence"])]
    grasp: Option<usize>,
    /// Render a sequence of joint targets, degrees: CSV (a header of joint names) or JSON (an
    /// array of targets, each an array in column order or an object by joint name).
    #[arg(long, conflicts_with = "from_pair")]
    sequence: Option<PathBuf>,
    /// Render the joint-space interpolation from grasp I to grasp J.
    #[arg(long, value_name = "I,J", value_delimiter = ',')]
    from_pair: Option<Vec<usize>>,
    /// With --from-pair: render the path this model decodes between the two grasps (see
    /// --algorithm) instead of the joint-space interpolation.
    #[arg(long, value_name = "DIR", requires = "from_pair")]
    model: Option<PathBuf>,
    /// With --model: the path algorithm (real-neighbours, latent-neighbours, a-star,
    /// interpolation, geodesic).
    #[arg(long, default_value = "interpolation", requires = "model")]
    algorithm: crate::eval::paths::Algorithm,
    #[command(flatten)]
    geodesic: super::GeodesicArgs,
    /// Frames of an interpolation or a decoded interpolation or geodesic path (both ends
    /// included).
    #[arg(long, default_value_t = 9, value_parser = super::path_steps)]
    steps: usize,
    /// Output folder for frame_000.png, frame_001.png, ...
    #[arg(long)]
    out: PathBuf,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 640)]
    width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 480)]
    height: u32,
    /// `fast` (previews), `default` (MuJoCo's) or `high`.
    #[arg(long, default_value = "fast", value_parser = ["fast", "default", "high"])]
    quality: String,
    /// The camera: `front` (facing the palm) or `side`.
    #[arg(long, default_value = "front")]
    camera: String,
}

/// The joint targets of the path `args.algorithm` finds under the model in `dir` (degrees,
/// clamped to the joint ranges).
fn decoded_path(
    args: &RenderArgs,
    dir: &std::path::Path,
    ds: &crate::dataset::Dataset,
    (a, b): (usize, usize),
) -> anyhow::Result<Vec<Vec<f64>>> {
    use crate::eval::paths::{Outcome, PathSettings};
    let model = crate::model::checkpoint::TrainedModel::load(dir).map_err(anyhow::Error::msg)?;
    let settings = PathSettings {
        steps: args.steps,
        geodesic: args.geodesic.settings(),
        ..PathSettings::default()
    };
    match crate::eval::model_path(&model, ds, args.algorithm, (a, b), &settings)
        .map_err(anyhow::Error::msg)?
    {
        Outcome::Reached(p) => Ok(crate::regrasp::targets_within_limits(ds, &p.grasps)),
        Outcome::Unreachable { explored, .. } => bail!(
            "{} found no path from grasp {a} to grasp {b} under {} (it reached {explored} codes): \
             try another --algorithm",
            args.algorithm.id(),
            dir.display()
        ),
    }
}

pub(super) fn run(args: RenderArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let Some((path, ds)) = super::load_or_bundled(&args.data, &args.load)? else {
        return Ok(Status::Failed);
    };
    let check = |i: usize| super::grasp_index(&ds, &path, i);
    let postures: Vec<Vec<f64>> = match (&args.grasp, &args.from_pair) {
        (Some(i), None) => vec![ds.grasp(check(*i)?).to_vec()],
        (None, None) if args.sequence.is_some() => crate::sequence::read(
            args.sequence.as_deref().unwrap_or(std::path::Path::new("")),
            ds.spec(),
        )?,
        (None, Some(pair)) if pair.len() != 2 => bail!("--from-pair takes two grasp indices, I,J"),
        (None, Some(pair)) => {
            let (a, b) = (check(pair[0])?, check(pair[1])?);
            super::same_object(&ds, a, b)?;
            match &args.model {
                None => crate::regrasp::ramp(ds.grasp(a), ds.grasp(b), args.steps),
                Some(dir) => decoded_path(&args, dir, &ds, (a, b))?,
            }
        }
        _ => bail!("give --grasp I, --from-pair I,J or --sequence FILE"),
    };
    let quality = match args.quality.as_str() {
        "default" => Quality::Default,
        "high" => Quality::High,
        _ => Quality::Fast,
    };
    // One writer per folder for the whole render, and an earlier render replaced whole.
    let _lock = crate::folder::FolderLock::acquire(&args.out).map_err(anyhow::Error::msg)?;
    check_render_out(&args.out)?;
    let hand = ds.hand();
    // With recorded object poses, a single grasp is shown holding its object.
    let held = match (args.grasp, ds.poses()) {
        (Some(i), Some(poses)) => {
            let object = synergy_hands::object(ds.labels()[i].object)
                .ok_or_else(|| anyhow::anyhow!("unknown object"))?;
            let mut scene = synergy_hands::grasp::GraspScene::with_quality(hand, object, quality)
                .map_err(anyhow::Error::msg)?;
            scene.set_state(ds.grasp(i), &poses[i]);
            Some(scene)
        }
        _ => None,
    };
    // With recorded object poses, a pair is replayed physically: the object moves with the hand.
    if let (Some(pair), Some(poses)) = (&args.from_pair, ds.poses()) {
        let a = pair[0];
        let object = synergy_hands::object(ds.labels()[a].object)
            .ok_or_else(|| anyhow::anyhow!("unknown object"))?;
        let mut scene = synergy_hands::grasp::GraspScene::with_quality(hand, object, quality)
            .map_err(anyhow::Error::msg)?;
        let mut renderer = scene.renderer(args.width, args.height)?;
        renderer.set_camera(&args.camera)?;
        // The first frame is the start grasp before any control step; each is written as it
        // is rendered.
        let (replay, files) = write_streamed(&args.out, postures.len() + 1, |sink| {
            crate::regrasp::stream_replay(
                &mut scene,
                (ds.grasp(a), &poses[a]),
                &postures,
                &mut renderer,
                &mut |frame| sink(frame).map(|()| true),
            )
        })?;
        let task =
            crate::regrasp::Task::new(a, pair[1], synergy_hands::judge::DEFAULT_GOAL_TOLERANCE_DEG);
        let outcome = crate::regrasp::verdict(&ds, &mut scene, task, &postures, &replay)
            .map_err(anyhow::Error::msg)?
            .outcome;
        writeln!(
            out,
            "wrote {} frames and sheet.png of the {} hand regrasping its object to {}; {outcome}",
            files.len(),
            hand.spec().name,
            args.out.display()
        )?;
        return Ok(Status::Done);
    }
    if let Some(mut scene) = held {
        let mut renderer = scene.renderer(args.width, args.height)?;
        renderer.set_camera(&args.camera)?;
        let frame = scene.frame(&mut renderer)?;
        write_streamed(&args.out, 1, |sink| sink(frame))?;
        writeln!(
            out,
            "wrote 1 frame(s) and sheet.png of the {} hand holding its object to {}",
            hand.spec().name,
            args.out.display()
        )?;
        return Ok(Status::Done);
    }
    let mut sim = Simulation::hand(hand, quality)?;
    let mut renderer = Renderer::new(&sim, args.width, args.height)?;
    renderer.set_camera(&args.camera)?;
    write_streamed(&args.out, postures.len(), |sink| {
        for p in &postures {
            sim.set_posture(hand, p).map_err(|e| e.to_string())?;
            sink(renderer.render(&mut sim).map_err(|e| e.to_string())?)?;
        }
        Ok(())
    })?;
    writeln!(
        out,
        "wrote {} frame(s) and sheet.png of the {} hand to {}",
        postures.len(),
        hand.spec().name,
        args.out.display()
    )?;
    Ok(Status::Done)
}

/// Refuse an `--out` a render must not replace ([`crate::regrasp::check_render_folder`]).
fn check_render_out(dir: &std::path::Path) -> anyhow::Result<()> {
    crate::regrasp::check_render_folder(dir).map_err(|e| anyhow::anyhow!("--out {e}"))
}

/// Write the `total` frames `produce` renders as frame_000.png … and sheet.png, each as it
/// is rendered ([`crate::regrasp::write_frames_streamed`]), one progress line each.
fn write_streamed<T>(
    dir: &std::path::Path,
    total: usize,
    produce: impl FnOnce(&mut crate::regrasp::FrameSink<'_>) -> Result<T, String>,
) -> anyhow::Result<(T, Vec<std::path::PathBuf>)> {
    let mut done = 0;
    crate::regrasp::write_frames_streamed(
        dir,
        total,
        &mut |_, n, file| {
            done += 1;
            crate::stderr_line!("[{done}/{n}] {}", file.display())
        },
        produce,
    )
    .map_err(anyhow::Error::msg)
}
