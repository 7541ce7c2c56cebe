//! `synergy hands ...`: the hands, objects and grasp types.

use std::io::Write;

use serde_json::json;
use synergy_hands::{HandKind, GRASP_TYPES, OBJECTS};

use super::table::Table;
use super::{HandsCommand, Status};

pub(super) fn run(cmd: HandsCommand, out: &mut dyn Write) -> anyhow::Result<Status> {
    match cmd {
        HandsCommand::List => {
            let mut t = Table::new(&["id", "hand", ">joints", "coupling"]);
            for h in HandKind::ALL {
                let s = h.spec();
                t.row(vec![
                    h.id().into(),
                    s.name.into(),
                    s.dof().to_string(),
                    s.coupling_note.into(),
                ]);
            }
            write!(out, "{t}")?;
        }
        HandsCommand::Show { hand, json } => {
            let s = hand.spec();
            if json {
                let joints: Vec<_> = s
                    .joints
                    .iter()
                    .map(|j| {
                        json!({"name": j.name, "finger": j.finger_names(),
                               "min_deg": j.min_deg, "max_deg": j.max_deg,
                               "description": j.description})
                    })
                    .collect();
                let value = json!({"hand": hand.id(), "name": s.name, "joints": joints,
                                   "coupling": s.coupling_note, "model": s.model});
                writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
            } else {
                writeln!(
                    out,
                    "{} hand: {} dataset joints, in column order",
                    s.name,
                    s.dof()
                )?;
                let mut t = Table::new(&[">#", "joint", "finger", ">min", ">max", "what"]);
                for (i, j) in s.joints.iter().enumerate() {
                    t.row(vec![
                        (i + 1).to_string(),
                        j.name.into(),
                        j.finger_names(),
                        j.min_deg.to_string(),
                        j.max_deg.to_string(),
                        j.description.into(),
                    ]);
                }
                write!(out, "{t}")?;
                writeln!(out, "coupling: {}", s.coupling_note)?;
                writeln!(out, "model: {}", s.model)?;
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
