//! `synergy data ...`: info, check, convert, pairs.

use std::io::Write;
use std::path::Path;

use anyhow::Context as _;
use serde_json::json;

use super::table::Table;
use super::{DataCommand, Status};
use crate::dataset::{self, prepare, DatasetError, Format, Summary};

pub(super) fn run(cmd: DataCommand, out: &mut dyn Write) -> anyhow::Result<Status> {
    match cmd {
        DataCommand::Info { file, load, json } => {
            let Some(ds) = load.load(&file)? else {
                return Ok(Status::Failed);
            };
            let summary = Summary::of(&ds);
            if json {
                let mut value = serde_json::to_value(&summary)?;
                value["file"] = json!(file.display().to_string());
                writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
            } else {
                write_summary(out, &file, &summary)?;
            }
            Ok(Status::Done)
        }
        DataCommand::Check { file, load, json } => {
            let result = dataset::load(&file, &load.options()?);
            if json {
                let value = match &result {
                    Ok(ds) => {
                        let mut v = json!({
                            "file": file.display().to_string(), "ok": true,
                            "hand": ds.hand().id(), "n": ds.len(), "problems": [],
                        });
                        if let Some(c) = coupling_report(ds) {
                            v["coupling"] = json!({"off": c.off, "largest_deg": c.largest_deg,
                                                   "largest_row": c.largest_row});
                        }
                        v
                    }
                    Err(e) => json!({
                        "file": file.display().to_string(), "ok": false,
                        "problems": e.problems, "omitted": e.omitted,
                    }),
                };
                writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
            }
            match result {
                Ok(ds) => {
                    if !json {
                        let objects = ds.grasps_by_object().len();
                        writeln!(
                            out,
                            "ok: {}: {} {} grasps of {objects} objects, D = {}{}",
                            file.display(),
                            ds.len(),
                            ds.spec().name,
                            ds.dof(),
                            if ds.poses().is_some() {
                                ", with object poses"
                            } else {
                                ""
                            }
                        )?;
                        if let Some(c) = coupling_report(&ds) {
                            writeln!(
                                out,
                                "note: {} of {} grasps have a finger's J2/J1 off the tendon \
                                 coupling of the simulated hand (largest {:.1}° at data row {}); \
                                 simulation moves them onto the nearest coupled posture",
                                c.off,
                                ds.len(),
                                c.largest_deg,
                                c.largest_row
                            )?;
                        }
                    }
                    Ok(Status::Done)
                }
                Err(e) => {
                    if !json {
                        report(&e);
                    }
                    Ok(Status::Failed)
                }
            }
        }
        DataCommand::Convert {
            input,
            output,
            load,
            force,
        } => {
            let Some(ds) = load.load(&input)? else {
                return Ok(Status::Failed);
            };
            let format = Format::of_path(&output).map_err(anyhow::Error::msg)?;
            let existing = match &format {
                Format::Csv(p) => p.exists().then(|| p.clone()),
                Format::NumpyPair(dir) => [
                    dataset::numpy::GRASPS_FILE,
                    dataset::numpy::LABELS_FILE,
                    dataset::numpy::POSES_FILE,
                ]
                .iter()
                .map(|f| dir.join(f))
                .find(|p| p.exists()),
            };
            if let (Some(p), false) = (existing, force) {
                anyhow::bail!("{} exists: pass --force to replace it", p.display());
            }
            dataset::save(&ds, &output)
                .with_context(|| format!("cannot write {}", output.display()))?;
            let what = match format {
                Format::Csv(_) => "CSV".to_string(),
                Format::NumpyPair(_) if ds.poses().is_some() => {
                    "NumPy pair (grasps.npy, labels.npy, poses.npy)".to_string()
                }
                Format::NumpyPair(_) => "NumPy pair (grasps.npy, labels.npy)".to_string(),
            };
            writeln!(
                out,
                "wrote {}: {} {} grasps as {what}",
                output.display(),
                ds.len(),
                ds.spec().name
            )?;
            Ok(Status::Done)
        }
        DataCommand::Generate {
            hand,
            count,
            seed,
            out: path,
            force,
        } => {
            if path.exists() && !force {
                anyhow::bail!("{} exists: pass --force to replace it", path.display());
            }
            let started = std::time::Instant::now();
            let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let mut last = std::time::Instant::now();
            let mut progress = |kept: usize, attempts: usize| {
                if last.elapsed() >= std::time::Duration::from_millis(if tty { 100 } else { 5000 })
                    || kept == count
                {
                    last = std::time::Instant::now();
                    let msg = format!(
                        "generating: {kept}/{count} held, {attempts} attempts ({:.0} s)",
                        started.elapsed().as_secs_f64()
                    );
                    if tty {
                        crate::stderr_text!("\r\x1b[2K{msg}");
                    } else {
                        crate::stderr_line!("{msg}");
                    }
                }
            };
            let (grasps, tally) = synergy_hands::grasp::generate(hand, count, seed, &mut progress)
                .map_err(anyhow::Error::msg)?;
            if tty {
                crate::stderr_line!();
            }
            let d = hand.spec().dof();
            let angles: Vec<f64> = grasps
                .iter()
                .flat_map(|g| g.degrees.iter().copied())
                .collect();
            let labels = grasps
                .iter()
                .map(|g| dataset::Label {
                    object: g.object,
                    grasp: g.grasp,
                })
                .collect();
            let poses = grasps.iter().map(|g| g.pose).collect();
            let ds = dataset::Dataset::new(
                hand,
                angles,
                labels,
                Some(poses),
                &dataset::LoadOptions::default(),
            )
            .map_err(|e| {
                anyhow::anyhow!("the generated grasps do not form a valid dataset:\n{e}")
            })?;
            debug_assert_eq!(ds.dof(), d);
            dataset::save(&ds, &path)
                .with_context(|| format!("cannot write {}", path.display()))?;
            let mut t = Table::new(&[">object", ">grasp type", ">kept", ">rejected"]);
            let (mut k_all, mut r_all) = (0, 0);
            for ((o, g), (k, r)) in &tally {
                t.row(vec![
                    o.to_string(),
                    g.to_string(),
                    k.to_string(),
                    r.to_string(),
                ]);
                k_all += k;
                r_all += r;
            }
            write!(out, "{t}")?;
            writeln!(
                out,
                "wrote {}: {} {} grasps ({k_all} kept, {r_all} rejected, {:.0}% accepted) in {:.1} s, seed {seed}",
                path.display(),
                ds.len(),
                hand.spec().name,
                100.0 * k_all as f64 / (k_all + r_all).max(1) as f64,
                started.elapsed().as_secs_f64()
            )?;
            Ok(Status::Done)
        }
        DataCommand::Pairs {
            file,
            load,
            count,
            seed,
            json,
        } => {
            let Some(ds) = load.load(&file)? else {
                return Ok(Status::Failed);
            };
            let pairs = prepare::draw_pairs(ds.labels(), count, seed);
            if pairs.len() < count {
                crate::stderr_line!(
                    "note: {} has only {} same-object pairs; drew all of them",
                    file.display(),
                    pairs.len()
                );
            }
            if json {
                let list: Vec<_> = pairs
                    .iter()
                    .map(|&(a, b)| json!({"a": a, "b": b, "object": ds.labels()[a].object}))
                    .collect();
                let value = json!({"seed": seed, "pairs": list});
                writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
            } else {
                writeln!(out, "a,b,object")?;
                for (a, b) in pairs {
                    writeln!(out, "{a},{b},{}", ds.labels()[a].object)?;
                }
            }
            Ok(Status::Done)
        }
    }
}

fn report(e: &DatasetError) {
    crate::stderr_line!("{e}");
}

fn write_summary(out: &mut dyn Write, file: &Path, s: &Summary) -> std::io::Result<()> {
    let hand = synergy_hands::Hand::all()
        .into_iter()
        .find(|h| h.id() == s.hand)
        .map_or(s.hand, |h| h.spec().name);
    writeln!(out, "{}", file.display())?;
    writeln!(out, "  hand          {hand}")?;
    writeln!(out, "  grasps (N)    {}", s.n)?;
    writeln!(out, "  joints (D)    {}", s.d)?;
    writeln!(
        out,
        "  object poses  {}",
        if s.has_poses { "yes" } else { "no" }
    )?;

    writeln!(out, "\ngrasps per object ({} objects)", s.objects.len())?;
    let mut t = Table::new(&[">id", "object", ">grasps"]);
    for o in &s.objects {
        t.row(vec![
            o.id.to_string(),
            o.name.to_string(),
            o.count.to_string(),
        ]);
    }
    write!(out, "{t}")?;

    writeln!(
        out,
        "\ngrasps per grasp type ({} types)",
        s.grasp_types.len()
    )?;
    let mut t = Table::new(&[">id", "grasp type", ">grasps"]);
    for g in &s.grasp_types {
        t.row(vec![
            g.id.to_string(),
            g.name.to_string(),
            g.count.to_string(),
        ]);
    }
    write!(out, "{t}")?;

    writeln!(out, "\njoints (degrees)")?;
    let mut t = Table::new(&["joint", "finger", ">range", ">min", ">mean", ">max"]);
    for j in &s.joints {
        t.row(vec![
            j.name.to_string(),
            j.finger.clone(),
            format!("{}..{}", j.range_min, j.range_max),
            format!("{:.1}", j.min),
            format!("{:.1}", j.mean),
            format!("{:.1}", j.max),
        ]);
    }
    write!(out, "{t}")
}

/// How far off the coupling a grasp may lie unremarked (degrees): the simulated hand itself
/// records postures up to 1.3° outside its tendon's slack (the limit is a soft constraint).
const COUPLING_NOTE_DEG: f64 = 2.0;

/// Shadow grasps off the simulated hand's J2/J1 tendon coupling (more than
/// [`COUPLING_NOTE_DEG`] from it).
struct CouplingReport {
    off: usize,
    largest_deg: f64,
    /// 1-based data row of the largest.
    largest_row: usize,
}

fn coupling_report(ds: &dataset::Dataset) -> Option<CouplingReport> {
    let spec = ds.hand().spec();
    if spec.bands.is_empty() {
        return None;
    }
    let offsets: Vec<f64> = (0..ds.len())
        .map(|i| spec.band_offset_deg(ds.grasp(i)))
        .collect();
    let off = offsets.iter().filter(|d| **d > COUPLING_NOTE_DEG).count();
    let (row, largest) =
        offsets.iter().enumerate().fold(
            (0, 0.0f64),
            |(bi, bd), (i, d)| if *d > bd { (i, *d) } else { (bi, bd) },
        );
    (off > 0).then_some(CouplingReport {
        off,
        largest_deg: largest,
        largest_row: row + 1,
    })
}
