//! `synergy simulate`: replay regrasps in MuJoCo from a recorded grasp and judge them.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use clap::Args;
use serde_json::json;
use synergy_hands::grasp::{ReplayOutcome, ReplayStep};

use super::table::Table;
use super::{LoadArgs, Status};
use crate::dataset::{prepare::draw_pairs, Dataset};

/// `synergy simulate` arguments.
#[derive(Debug, Args)]
pub(super) struct SimulateArgs {
    /// Dataset with object poses (default: the bundled iCub dataset).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    load: LoadArgs,
    /// Replay the joint-space interpolation from grasp I to grasp J (0-based rows).
    #[arg(long, value_name = "I,J", value_delimiter = ',', conflicts_with_all = ["sequence", "pairs"])]
    from_pair: Option<Vec<usize>>,
    /// Replay joint targets from a CSV file (header: the hand's joint names; degrees).
    #[arg(long, requires = "start", conflicts_with = "pairs")]
    sequence: Option<PathBuf>,
    /// The grasp a --sequence starts from (its posture and object pose).
    #[arg(long)]
    start: Option<usize>,
    /// Replay the interpolations of this many seeded same-object pairs and report the rate.
    #[arg(long)]
    pairs: Option<usize>,
    /// With --pairs: replay the pairs' paths decoded by this model instead of joint-space
    /// interpolation.
    #[arg(long, requires = "pairs")]
    model: Option<PathBuf>,
    /// With --model: the path algorithm (real-neighbours, latent-neighbours, a-star,
    /// interpolation).
    #[arg(long, default_value = "interpolation")]
    algorithm: crate::eval::paths::Algorithm,
    /// Points of an interpolation (both ends included).
    #[arg(long, default_value_t = 9)]
    steps: usize,
    /// Seed of the pair draw.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// With --pairs: also write each pair's replay as frames and a contact sheet into
    /// DIR/pair_A_B/.
    #[arg(long, value_name = "DIR", requires = "pairs")]
    render: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn interpolation(ds: &Dataset, a: usize, b: usize, n: usize) -> Vec<Vec<f64>> {
    let n = n.max(2);
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            ds.grasp(a)
                .iter()
                .zip(ds.grasp(b))
                .map(|(x, y)| (1.0 - t) * x + t * y)
                .collect()
        })
        .collect()
}

/// Refuse targets beyond a joint's range (0.5° tolerance), naming the step and the joint.
fn check_limits(ds: &Dataset, targets: &[Vec<f64>]) -> anyhow::Result<()> {
    for (k, t) in targets.iter().enumerate() {
        for (v, j) in t.iter().zip(ds.spec().joints) {
            if *v < j.min_deg - 0.5 || *v > j.max_deg + 0.5 {
                bail!(
                    "joint limit: step {k} sets {} = {v}, outside {}..{} degrees",
                    j.name,
                    j.min_deg,
                    j.max_deg
                );
            }
        }
    }
    Ok(())
}

fn outcome_json(o: &ReplayOutcome) -> serde_json::Value {
    match o {
        ReplayOutcome::Success => json!({"success": true}),
        ReplayOutcome::ContactLost { step } => {
            json!({"success": false, "reason": "contact-lost", "step": step})
        }
        ReplayOutcome::Dropped { step } => {
            json!({"success": false, "reason": "dropped", "step": step})
        }
        ReplayOutcome::NotHeld { fingers } => {
            json!({"success": false, "reason": "not-held", "fingers": fingers})
        }
    }
}

fn replay(
    ds: &Dataset,
    start: usize,
    targets: &[Vec<f64>],
) -> anyhow::Result<(ReplayOutcome, Vec<ReplayStep>)> {
    crate::regrasp::replay(ds, start, targets).map_err(anyhow::Error::msg)
}

/// Each replayed pair's frames and contact sheet, in DIR/pair_A_B/.
fn render_pairs(
    ds: &Dataset,
    pairs: &[crate::eval::SimulatedPair],
    dir: &Path,
) -> anyhow::Result<()> {
    ds.poses().context("the dataset has no object poses")?;
    for p in pairs.iter().filter(|p| !p.targets.is_empty()) {
        let out = dir.join(format!("pair_{}_{}", p.a, p.b));
        crate::regrasp::render_replay(ds, p.a, &p.targets, &out, (640, 480), &mut |_, _| {})
            .map_err(anyhow::Error::msg)?;
    }
    eprintln!(
        "wrote the frames of {} pair(s) to {}",
        pairs.len(),
        dir.display()
    );
    Ok(())
}

pub(super) fn run(args: SimulateArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let Some((path, ds)) = super::load_or_bundled(&args.data, &args.load)? else {
        return Ok(Status::Failed);
    };
    let index = |i: usize| super::grasp_index(&ds, &path, i);
    if let Some(n) = args.pairs {
        let model = match &args.model {
            Some(dir) => Some(
                crate::model::checkpoint::TrainedModel::load(dir).map_err(anyhow::Error::msg)?,
            ),
            None => None,
        };
        let settings = crate::eval::paths::PathSettings {
            steps: args.steps,
            ..Default::default()
        };
        let simulated = match &model {
            Some(m) => crate::eval::simulate_paths(m, &ds, args.algorithm, &settings, n, args.seed)
                .map_err(anyhow::Error::msg)?,
            None => draw_pairs(ds.labels(), n, args.seed)
                .into_iter()
                .map(|(a, b)| {
                    let targets = interpolation(&ds, a, b, args.steps);
                    let outcome = replay(&ds, a, &targets)?.0;
                    Ok(crate::eval::SimulatedPair {
                        a,
                        b,
                        outcome,
                        targets,
                    })
                })
                .collect::<anyhow::Result<Vec<_>>>()?,
        };
        if let Some(dir) = &args.render {
            render_pairs(&ds, &simulated, dir)?;
        }
        let results: Vec<(usize, usize, ReplayOutcome)> = simulated
            .into_iter()
            .map(|p| (p.a, p.b, p.outcome))
            .collect();
        let ok = results
            .iter()
            .filter(|r| r.2 == ReplayOutcome::Success)
            .count();
        if args.json {
            let list: Vec<_> = results
                .iter()
                .map(|(a, b, o)| json!({"a": a, "b": b, "outcome": outcome_json(o)}))
                .collect();
            writeln!(
                out,
                "{}",
                serde_json::to_string_pretty(
                    &json!({"pairs": list, "successful": ok, "failed": results.len() - ok})
                )?
            )?;
        } else {
            let mut t = Table::new(&[">a", ">b", ">object", "outcome"]);
            for (a, b, o) in &results {
                t.row(vec![
                    a.to_string(),
                    b.to_string(),
                    ds.labels()[*a].object.to_string(),
                    crate::regrasp::outcome_text(o),
                ]);
            }
            write!(out, "{t}")?;
            let what = match &args.model {
                Some(dir) => format!("{} paths decoded by {}", args.algorithm.id(), dir.display()),
                None => "joint-space interpolations".to_string(),
            };
            writeln!(
                out,
                "{ok} of {} regrasps ({what}) succeeded ({:.0}%)",
                results.len(),
                100.0 * ok as f64 / results.len().max(1) as f64
            )?;
        }
        return Ok(Status::Done);
    }
    let (start, targets) = match (&args.from_pair, &args.sequence) {
        (Some(p), _) if p.len() == 2 => {
            let (a, b) = (index(p[0])?, index(p[1])?);
            if ds.labels()[a].object != ds.labels()[b].object {
                eprintln!("note: grasps {a} and {b} hold different objects; the replay keeps grasp {a}'s object");
            }
            (a, interpolation(&ds, a, b, args.steps))
        }
        (Some(_), _) => bail!("--from-pair takes two grasp indices, I,J"),
        (None, Some(file)) => (
            index(args.start.unwrap_or(0))?,
            crate::sequence::read(file, ds.spec())?,
        ),
        (None, None) => bail!("give --from-pair I,J, --sequence FILE --start I, or --pairs N"),
    };
    check_limits(&ds, &targets)?;
    let (outcome, steps) = replay(&ds, start, &targets)?;
    if args.json {
        let list: Vec<_> = steps
            .iter()
            .map(
                |s| json!({"min_fingers": s.min_fingers, "fingers": s.fingers, "drift_m": s.drift}),
            )
            .collect();
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(
                &json!({"start": start, "outcome": outcome_json(&outcome), "steps": list})
            )?
        )?;
    } else {
        let mut t = Table::new(&[">step", ">fewest fingers", ">fingers at end", ">drift mm"]);
        for (k, s) in steps.iter().enumerate() {
            t.row(vec![
                k.to_string(),
                s.min_fingers.to_string(),
                s.fingers.to_string(),
                format!("{:.1}", s.drift * 1000.0),
            ]);
        }
        write!(out, "{t}")?;
        writeln!(out, "{}", crate::regrasp::outcome_text(&outcome))?;
    }
    Ok(if outcome == ReplayOutcome::Success {
        Status::Done
    } else {
        Status::Failed
    })
}
