//! `synergy study`: the thesis' chapter 5 in one command: two sweeps (the main grid with the
//! Table 5.1 simulation, and the KL study) and a report that holds the thesis' findings
//! against our numbers.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::sweep::Progress;
use super::Status;
use crate::study::StudyPlan;
use crate::sweep::SweepError;

/// `synergy study` arguments.
#[derive(Debug, Args)]
pub(super) struct StudyArgs {
    /// A dataset (repeat for each hand; default: both bundled datasets).
    #[arg(long = "data")]
    data: Vec<PathBuf>,
    /// The study folder: `grid/` and `kl/` (two resumable sweeps) and `report.md`.
    #[arg(long)]
    out: PathBuf,
    /// Training seeds of every CVAE cell.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2")]
    seeds: Vec<u64>,
    /// Latent sizes (as for sweep).
    #[arg(long, default_value = "2..=9")]
    dz: String,
    /// The KL weights of the KL study (metric 3), as in thesis §5.3.
    #[arg(long, value_delimiter = ',', default_value = "1,5,10,15")]
    kl: Vec<f64>,
    /// The unit the grid's loss measures joints in (as for train; recorded in every cell).
    #[arg(long, value_enum, default_value = "unit")]
    joint_scale: crate::model::train::JointScale,
    /// Physics overrides for the grid's simulated regrasps (as for simulate --physics;
    /// recorded in every cell key when not default).
    #[arg(long, value_name = "K=V,...", default_value = "default", value_parser = super::physics)]
    physics: synergy_hands::grasp::Physics,
    /// Where the grid's simulated regrasps' goals and their neighbours are held from:
    /// `in-place` (the default) or `recorded` (see `simulate --goal-reference`).
    #[arg(long, value_enum, default_value_t = crate::regrasp::GoalReference::default())]
    goal_reference: crate::regrasp::GoalReference,
    /// Run the KL study once on each of these joint scales (`kl/` for unit, `kl-degrees/`
    /// …): on `unit` the thesis' weights collapse the latent, on `degrees` they do not.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "unit,degrees"
    )]
    kl_scales: Vec<crate::model::train::JointScale>,
    /// Epoch cap per cell (default: the sweep's).
    #[arg(long)]
    epochs: Option<usize>,
    /// Same-object test pairs per cell (the same pairs for every cell of a hand), drawn among
    /// the held-out grasps.
    #[arg(long, default_value_t = crate::sweep::spec::defaults::PAIRS, value_parser = super::pair_count)]
    pairs: usize,
    #[command(flatten)]
    holdout: super::HoldoutArgs,
    /// Cells run at once (default: the number of cores).
    #[arg(long, value_parser = super::worker_count)]
    jobs: Option<usize>,
    /// Also look for metric plugins here (repeatable).
    #[arg(long = "plugins", value_name = "DIR", value_parser = super::plugin_folder)]
    plugin_dirs: Vec<PathBuf>,
    /// Postures per object and source of the sample test on the grid's middle latent size and
    /// first seed (0: no sample section).
    #[arg(long, default_value_t = crate::study::sample::PER_OBJECT)]
    sample_per_object: usize,
    /// Run only slice K of N of each part's cells (as `sweep --shard`); the sweep bench times
    /// one slice to project the whole study.
    #[arg(long, value_name = "K/N")]
    shard: Option<crate::sweep::Shard>,
}

impl StudyArgs {
    /// The library plan these flags make.
    fn plan(&self) -> anyhow::Result<StudyPlan> {
        Ok(StudyPlan {
            data: self.data.clone(),
            out: self.out.clone(),
            seeds: self.seeds.clone(),
            dzs: crate::sweep::spec::parse_latent_sizes(&self.dz).map_err(anyhow::Error::msg)?,
            kls: self.kl.clone(),
            joint_scale: self.joint_scale,
            physics: self.physics,
            goal_reference: self.goal_reference,
            kl_scales: {
                let mut s = self.kl_scales.clone();
                s.dedup();
                s
            },
            epochs: self.epochs,
            pairs: self.pairs,
            holdout: self.holdout.holdout(),
            jobs: self.jobs,
            plugin_dirs: self.plugin_dirs.clone(),
            shard: self.shard,
            sample_per_object: self.sample_per_object,
        })
    }
}

pub(super) fn run(args: StudyArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let started = Instant::now();
    let plan = args.plan()?;
    let outcome = match crate::study::run(
        &plan,
        &|name| crate::stderr_line!("study: {name}"),
        &Progress,
    ) {
        Ok(o) => o,
        Err(SweepError::Dataset(problems)) => {
            crate::stderr_line!("{problems}");
            return Ok(Status::Failed);
        }
        Err(e) => return Err(anyhow::Error::msg(e.to_string())),
    };
    write!(out, "{}", outcome.table)?;
    writeln!(
        out,
        "\nstudy finished in {:.1} min; report in {}",
        started.elapsed().as_secs_f64() / 60.0,
        plan.out.join("report.md").display()
    )?;
    Ok(if outcome.failed {
        Status::Failed
    } else {
        Status::Done
    })
}
