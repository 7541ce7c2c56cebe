//! `synergy sensitivity`: the study's slice rerun under several physics settings, with a table
//! saying whether each verdict holds across them and a frictionless negative control.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::sweep::Progress;
use super::Status;
use crate::study::sensitivity::SensitivityPlan;
use crate::sweep::SweepError;

/// `synergy sensitivity` arguments.
#[derive(Debug, Args)]
pub(super) struct SensitivityArgs {
    /// A dataset (repeat for each hand; default: both bundled datasets).
    #[arg(long = "data")]
    data: Vec<PathBuf>,
    /// The folder: one sweep per setting and `report.md`.
    #[arg(long)]
    out: PathBuf,
    /// A physics setting to vary (repeatable, `key=value,…` as for simulate --physics;
    /// default: friction 0.5 and 0.7, mass ×0.5 and ×2, squeeze 5 and 10, gravity palm-up and
    /// sideways). The default physics runs first and `friction=0`, the negative control, last.
    #[arg(long = "physics", value_name = "K=V,...", value_parser = super::physics)]
    physics: Vec<synergy_hands::grasp::Physics>,
    /// Latent sizes.
    #[arg(long, default_value = "3,7")]
    dz: String,
    /// Training seeds.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2")]
    seeds: Vec<u64>,
    /// Test pairs per hand (held-out, as in the study).
    #[arg(long, default_value_t = crate::sweep::spec::defaults::PAIRS, value_parser = super::pair_count)]
    pairs: usize,
    /// Cells run at once (default: the number of cores).
    #[arg(long, value_parser = super::worker_count)]
    jobs: Option<usize>,
    /// Where goals and their neighbours are held from: `in-place` (the default) or
    /// `recorded` (see `simulate --goal-reference`).
    #[arg(long, value_enum, default_value_t = crate::regrasp::GoalReference::default())]
    goal_reference: crate::regrasp::GoalReference,
}

pub(super) fn run(args: SensitivityArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let data = if args.data.is_empty() {
        crate::study::StudyPlan::new(args.out.clone()).datasets()
    } else {
        args.data.clone()
    };
    let mut plan = SensitivityPlan::new(data, args.out.clone());
    if !args.physics.is_empty() {
        let control = plan.settings.pop();
        plan.settings.truncate(1);
        for p in &args.physics {
            if !plan.settings.contains(p) && Some(*p) != control {
                plan.settings.push(*p);
            }
        }
        plan.settings.extend(control);
    }
    plan.dzs = crate::sweep::spec::parse_latent_sizes(&args.dz).map_err(anyhow::Error::msg)?;
    plan.seeds = args.seeds.clone();
    plan.pairs = args.pairs;
    plan.jobs = args.jobs;
    plan.goal_reference = args.goal_reference;
    let (md, control) = match crate::study::sensitivity::run(
        &plan,
        &|p| crate::stderr_line!("sensitivity: physics {p}"),
        &Progress,
    ) {
        Ok(r) => r,
        Err(SweepError::Dataset(problems)) => {
            crate::stderr_line!("{problems}");
            return Ok(Status::Failed);
        }
        Err(e) => return Err(anyhow::Error::msg(e.to_string())),
    };
    write!(out, "{md}")?;
    writeln!(out, "report in {}", plan.out.join("report.md").display())?;
    Ok(if control {
        Status::Done
    } else {
        Status::Failed
    })
}
