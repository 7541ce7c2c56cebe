//! `synergy hands ...`: the hands, objects and grasp types.

use std::io::Write;

use serde_json::json;
use synergy_hands::{Hand, GRASP_TYPES, OBJECTS};

use super::table::Table;
use super::{HandsCommand, Status};

pub(super) fn run(cmd: HandsCommand, out: &mut dyn Write) -> anyhow::Result<Status> {
    match cmd {
        HandsCommand::List => {
            let registry = synergy_hands::registry::registry();
            let mut t = Table::new(&["id", "hand", ">joints", "file"]);
            for h in Hand::all() {
                let s = h.spec();
                t.row(vec![
                    h.id().into(),
                    s.name.into(),
                    s.dof().to_string(),
                    file_label(s),
                ]);
            }
            write!(out, "{t}")?;
            for p in &registry.problems {
                writeln!(out, "not loaded: {p}")?;
            }
            let dirs: Vec<String> = registry
                .dirs
                .iter()
                .map(|d| d.display().to_string())
                .collect();
            writeln!(
                out,
                "search path: bundled{}{}",
                if dirs.is_empty() { "" } else { ", " },
                dirs.join(", ")
            )?;
        }
        HandsCommand::Check { hand } => {
            let registry = synergy_hands::registry::registry();
            let mut failed = false;
            if hand.is_none() {
                for p in &registry.problems {
                    writeln!(out, "{p}")?;
                    failed = true;
                }
            }
            for h in hand.map_or_else(Hand::all, |h| vec![h]) {
                match synergy_hands::mjcf::check_model(h.spec()) {
                    Ok(()) => writeln!(
                        out,
                        "{}: ok ({} columns drive {} model joints, {} held)",
                        h.id(),
                        h.spec().dof(),
                        h.spec()
                            .joints
                            .iter()
                            .map(|j| j.drives.len())
                            .sum::<usize>(),
                        h.spec().sim.held.len()
                    )?,
                    Err(e) => {
                        writeln!(out, "{e}")?;
                        failed = true;
                    }
                }
            }
            if failed {
                return Ok(Status::Failed);
            }
        }
        HandsCommand::Show { hand, json } => {
            let s = hand.spec();
            let drives = |j: &synergy_hands::Joint| -> String {
                j.drives
                    .iter()
                    .map(|d| {
                        let gain = if d.gain == 1.0 {
                            String::new()
                        } else {
                            format!("{}·", short(d.gain).replace('-', "−"))
                        };
                        let offset = if d.offset_deg == 0.0 {
                            String::new()
                        } else {
                            format!(
                                " {} {}",
                                if d.offset_deg < 0.0 { "−" } else { "+" },
                                short(d.offset_deg.abs())
                            )
                        };
                        format!("{} = {gain}x{offset}", d.joint)
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            if json {
                let joints: Vec<_> = s
                    .joints
                    .iter()
                    .map(|j| {
                        let d: Vec<_> = j
                            .drives
                            .iter()
                            .map(|d| json!({"joint": d.joint, "gain": d.gain, "offset_deg": d.offset_deg, "actuator": d.actuator}))
                            .collect();
                        json!({"name": j.name, "finger": j.finger_names(),
                               "min_deg": j.min_deg, "max_deg": j.max_deg,
                               "description": j.description, "flexion": j.flexion,
                               "drives": d})
                    })
                    .collect();
                let held: Vec<&str> = s.sim.held.iter().map(|h| h.joint).collect();
                let value = json!({"hand": hand.id(), "name": s.name, "joints": joints,
                                   "coupling": s.coupling_note, "model": s.model,
                                   "licence": s.licence, "held": held,
                                   "file": file_label(s)});
                writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
            } else {
                writeln!(
                    out,
                    "{} hand: {} dataset joints, in column order",
                    s.name,
                    s.dof()
                )?;
                let mut t = Table::new(&[
                    ">#",
                    "joint",
                    "finger",
                    ">min",
                    ">max",
                    "what",
                    "drives (x = the column, degrees)",
                ]);
                for (i, j) in s.joints.iter().enumerate() {
                    t.row(vec![
                        (i + 1).to_string(),
                        j.name.into(),
                        j.finger_names(),
                        j.min_deg.to_string(),
                        j.max_deg.to_string(),
                        j.description.into(),
                        drives(j),
                    ]);
                }
                write!(out, "{t}")?;
                writeln!(out, "coupling: {}", s.coupling_note)?;
                if !s.sim.held.is_empty() {
                    let held: Vec<&str> = s.sim.held.iter().map(|h| h.joint).collect();
                    writeln!(out, "held at 0: {}", held.join(", "))?;
                }
                writeln!(out, "model: {}", s.model)?;
                writeln!(out, "licence: {}", s.licence)?;
                writeln!(
                    out,
                    "hand file: {}{}",
                    s.file.display(),
                    if s.bundled { " (bundled)" } else { "" }
                )?;
            }
        }
        HandsCommand::Objects => {
            let mut t = Table::new(&[">id", "object", "shape"]);
            for o in &OBJECTS {
                t.row(vec![o.id.to_string(), o.name.into(), o.shape.to_string()]);
            }
            write!(out, "{t}")?;
        }
        HandsCommand::GraspTypes => {
            let mut t = Table::new(&[">id", "grasp type", "how"]);
            for g in &GRASP_TYPES {
                t.row(vec![g.id.to_string(), g.name.into(), g.description.into()]);
            }
            write!(out, "{t}")?;
        }
    }
    Ok(Status::Done)
}

/// A coupling factor, short: `0.333` for a third.
fn short(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    r.to_string()
}

/// Where a hand came from: `bundled`, or its hand file.
fn file_label(s: &synergy_hands::HandSpec) -> String {
    if s.bundled {
        "bundled".into()
    } else {
        s.file.display().to_string()
    }
}
