//! `synergy render`: off-screen PNG frames of dataset grasps and joint-space interpolations.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context as _};
use clap::Args;
use synergy_hands::mjcf::Quality;
use synergy_hands::render::Renderer;
use synergy_hands::sim::Simulation;

use super::{plugins::default_dataset, LoadArgs, Status};

/// `synergy render` arguments.
#[derive(Debug, Args)]
pub(super) struct RenderArgs {
    /// Dataset the grasps come from (default: the bundled iCub dataset).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    load: LoadArgs,
    /// Render grasp I (0-based row of the dataset).
    #[arg(long, conflicts_with = "from_pair")]
    grasp: Option<usize>,
    /// Render the joint-space interpolation from grasp I to grasp J.
    #[arg(long, value_name = "I,J", value_delimiter = ',')]
    from_pair: Option<Vec<usize>>,
    /// Frames of an interpolation (both ends included).
    #[arg(long, default_value_t = 9)]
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
}

pub(super) fn run(args: RenderArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let path = args.data.clone().unwrap_or_else(default_dataset);
    let Some(ds) = args.load.load(&path)? else {
        return Ok(Status::Failed);
    };
    let check = |i: usize| -> anyhow::Result<usize> {
        if i >= ds.len() {
            bail!(
                "grasp index {i} is out of range: {} has grasps 0..={}",
                path.display(),
                ds.len() - 1
            );
        }
        Ok(i)
    };
    let postures: Vec<Vec<f64>> = match (&args.grasp, &args.from_pair) {
        (Some(i), None) => vec![ds.grasp(check(*i)?).to_vec()],
        (None, Some(pair)) if pair.len() != 2 => bail!("--from-pair takes two grasp indices, I,J"),
        (None, Some(pair)) => {
            let (a, b) = (ds.grasp(check(pair[0])?), ds.grasp(check(pair[1])?));
            let n = args.steps.max(2);
            (0..n)
                .map(|k| {
                    let t = k as f64 / (n - 1) as f64;
                    a.iter()
                        .zip(b)
                        .map(|(x, y)| (1.0 - t) * x + t * y)
                        .collect()
                })
                .collect()
        }
        _ => bail!("give --grasp I or --from-pair I,J"),
    };
    let quality = match args.quality.as_str() {
        "default" => Quality::Default,
        "high" => Quality::High,
        _ => Quality::Fast,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let hand = ds.hand();
    // With recorded object poses, a single grasp is shown holding its object.
    let held = match (args.grasp, ds.poses()) {
        (Some(i), Some(poses)) => {
            let object = synergy_hands::object(ds.labels()[i].object)
                .ok_or_else(|| anyhow::anyhow!("unknown object"))?;
            let mut scene =
                synergy_hands::grasp::GraspScene::new(hand, object).map_err(anyhow::Error::msg)?;
            scene.set_state(ds.grasp(i), &poses[i]);
            Some(scene)
        }
        _ => None,
    };
    if let Some(mut scene) = held {
        let mut renderer = scene.renderer(args.width, args.height)?;
        let frame = scene.frame(&mut renderer)?;
        let file = args.out.join("frame_000.png");
        frame.save_png(&file)?;
        writeln!(
            out,
            "wrote 1 frame(s) of the {} hand holding its object to {}",
            hand.spec().name,
            args.out.display()
        )?;
        return Ok(Status::Done);
    }
    let mut sim = Simulation::hand(hand, quality)?;
    let mut renderer = Renderer::new(&sim, args.width, args.height)?;
    for (k, p) in postures.iter().enumerate() {
        sim.set_posture(hand, p)?;
        let frame = renderer.render(&mut sim)?;
        let file = args.out.join(format!("frame_{k:03}.png"));
        frame.save_png(&file)?;
        eprintln!("[{}/{}] {}", k + 1, postures.len(), file.display());
    }
    writeln!(
        out,
        "wrote {} frame(s) of the {} hand to {}",
        postures.len(),
        hand.spec().name,
        args.out.display()
    )?;
    Ok(Status::Done)
}
