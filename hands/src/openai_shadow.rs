//! OpenAI's Shadow Dexterous Hand: the MJCF model (with meshes) that Isaac Gym's Shadow hand
//! task loads, the model behind the thesis' simulations. `scripts/setup` takes it from the
//! MIT-licensed PyPI wheel `gymnasium-robotics==1.4.2` into `.deps/shadow-hand/` (nothing of
//! it is committed); this module maps our dataset's Shadow columns onto its joints.
//!
//! Its joint names are shifted by one from Shadow's own convention, which the dataset columns
//! use (our `FFJ4..FFJ1` are its `FFJ3..FFJ0`, our `THJ5..THJ1` its `THJ4..THJ0`); its wrist
//! (`WRJ1`, `WRJ0`) and little-finger metacarpal (`LFJ4`, our LFJ5) are held at 0. Where the
//! ranges differ, a dataset angle is clamped into the model's range (table in [`JOINTS`]), and
//! the thumb's distal joint flexes the other way (our THJ1 0..90 is its THJ0 0..−90). Each
//! finger's two distal joints (our J2 and J1) are coupled on the real hand and in the model
//! (tendon `T_xxJ1c`); a dataset's independent J2 and J1 are projected onto the coupling by
//! giving both their mean, the nearest coupled posture, and the difference is reported.

use std::path::PathBuf;

use crate::sim::{SimError, Simulation};

/// Where the model came from, for `hands show` and the docs.
pub const SOURCE: &str = "OpenAI's Shadow Dexterous Hand MJCF (gymnasium-robotics 1.4.2, MIT; \
                          model notices in assets/LICENSE.md)";

/// One dataset column on the model: the model joint, the sign from our angle to its, and the
/// model's range in degrees (our convention's sign).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMap {
    /// Our dataset column.
    pub column: &'static str,
    /// The model's joint.
    pub model_joint: &'static str,
    /// +1, or −1 where the model measures the other way.
    pub sign: f64,
    /// The model's range, in our convention (degrees).
    pub range_deg: (f64, f64),
}

const fn j(
    column: &'static str,
    model_joint: &'static str,
    sign: f64,
    lo: f64,
    hi: f64,
) -> JointMap {
    JointMap {
        column,
        model_joint,
        sign,
        range_deg: (lo, hi),
    }
}

/// Every Shadow dataset column, in the dataset's order, on the model. Ranges are the model's
/// (`robot.xml`, radians there), rounded to 0.1°; where ours differ: J3 −15..90 (model 0..90),
/// THJ2 ±40 (model ±30), THJ1 −15..90 (model 0..90 after the sign).
pub const JOINTS: [JointMap; 21] = [
    j("FFJ4", "robot0:FFJ3", 1.0, -20.0, 20.0),
    j("FFJ3", "robot0:FFJ2", 1.0, 0.0, 90.0),
    j("FFJ2", "robot0:FFJ1", 1.0, 0.0, 90.0),
    j("FFJ1", "robot0:FFJ0", 1.0, 0.0, 90.0),
    j("MFJ4", "robot0:MFJ3", 1.0, -20.0, 20.0),
    j("MFJ3", "robot0:MFJ2", 1.0, 0.0, 90.0),
    j("MFJ2", "robot0:MFJ1", 1.0, 0.0, 90.0),
    j("MFJ1", "robot0:MFJ0", 1.0, 0.0, 90.0),
    j("RFJ4", "robot0:RFJ3", 1.0, -20.0, 20.0),
    j("RFJ3", "robot0:RFJ2", 1.0, 0.0, 90.0),
    j("RFJ2", "robot0:RFJ1", 1.0, 0.0, 90.0),
    j("RFJ1", "robot0:RFJ0", 1.0, 0.0, 90.0),
    j("LFJ4", "robot0:LFJ3", 1.0, -20.0, 20.0),
    j("LFJ3", "robot0:LFJ2", 1.0, 0.0, 90.0),
    j("LFJ2", "robot0:LFJ1", 1.0, 0.0, 90.0),
    j("LFJ1", "robot0:LFJ0", 1.0, 0.0, 90.0),
    j("THJ5", "robot0:THJ4", 1.0, -60.0, 60.0),
    j("THJ4", "robot0:THJ3", 1.0, 0.0, 70.0),
    j("THJ3", "robot0:THJ2", 1.0, -12.0, 12.0),
    j("THJ2", "robot0:THJ1", 1.0, -30.0, 30.0),
    j("THJ1", "robot0:THJ0", -1.0, 0.0, 90.0),
];

/// Model joints no dataset column drives, held at 0: the wrist and the little finger's
/// metacarpal (our LFJ5).
pub const HELD: [&str; 3] = ["robot0:WRJ1", "robot0:WRJ0", "robot0:LFJ4"];

/// The coupled pairs (our J2, our J1) of the four fingers, as column indices.
const COUPLED: [(usize, usize); 4] = [(2, 3), (6, 7), (10, 11), (14, 15)];

/// The model's files: `$SYNERGY_SHADOW_HAND` (a folder holding `hand/reach.xml`), else the
/// checkout's `.deps/shadow-hand/assets` that `scripts/setup` fills.
pub fn assets_dir() -> PathBuf {
    std::env::var_os("SYNERGY_SHADOW_HAND")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join(".deps")
                .join("shadow-hand")
                .join("assets")
        })
}

/// A dataset posture on the model: each model joint's angle (radians, the model's sign),
/// and how far it had to move to fit (degrees RMS over the columns: range clamps and the
/// J2/J1 coupling).
#[derive(Debug, Clone, PartialEq)]
pub struct Mapped {
    /// (model joint, radians) for every mapped and held joint.
    pub joints: Vec<(&'static str, f64)>,
    /// RMS change from the dataset posture, degrees.
    pub moved_rms_deg: f64,
}

/// Map a dataset posture (degrees, our column order) onto the model.
pub fn to_model(degrees: &[f64]) -> Result<Mapped, String> {
    if degrees.len() != JOINTS.len() {
        return Err(format!(
            "{} angles given, the Shadow hand has {}",
            degrees.len(),
            JOINTS.len()
        ));
    }
    let mut fitted: Vec<f64> = degrees.to_vec();
    for &(a, b) in &COUPLED {
        let mean = 0.5 * (fitted[a] + fitted[b]);
        fitted[a] = mean;
        fitted[b] = mean;
    }
    for (v, m) in fitted.iter_mut().zip(&JOINTS) {
        *v = v.clamp(m.range_deg.0, m.range_deg.1);
    }
    let moved = (degrees
        .iter()
        .zip(&fitted)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / degrees.len() as f64)
        .sqrt();
    let mut joints: Vec<(&'static str, f64)> = JOINTS
        .iter()
        .zip(&fitted)
        .map(|(m, v)| (m.model_joint, (m.sign * v).to_radians()))
        .collect();
    joints.extend(HELD.iter().map(|&h| (h, 0.0)));
    Ok(Mapped {
        joints,
        moved_rms_deg: moved,
    })
}

/// The dataset posture (degrees, our column order) of model joint angles (radians) given by
/// name; the inverse of [`to_model`] for postures that fit.
pub fn from_model(angle: impl Fn(&str) -> Option<f64>) -> Result<Vec<f64>, String> {
    JOINTS
        .iter()
        .map(|m| {
            angle(m.model_joint)
                .map(|rad| m.sign * rad.to_degrees())
                .ok_or_else(|| format!("the model has no joint '{}'", m.model_joint))
        })
        .collect()
}

/// Compile the model (the hand alone, as `reach.xml` places it) from [`assets_dir`].
pub fn load() -> Result<Simulation, SimError> {
    let file = assets_dir().join("hand").join("reach.xml");
    if !file.is_file() {
        return Err(SimError::Load(format!(
            "{} is missing: run scripts/setup, which fetches the Shadow hand model",
            file.display()
        )));
    }
    Simulation::from_mjcf_file(&file)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::HandKind;

    #[test]
    fn every_dataset_column_maps_to_one_model_joint_and_back() {
        let spec = HandKind::Shadow.spec();
        let columns: Vec<&str> = spec.joint_names().collect();
        let mapped: Vec<&str> = JOINTS.iter().map(|m| m.column).collect();
        assert_eq!(columns, mapped);
        let mut model: Vec<&str> = JOINTS.iter().map(|m| m.model_joint).collect();
        model.extend(HELD);
        model.sort_unstable();
        model.dedup();
        assert_eq!(model.len(), 24, "24 distinct model joints");
        // A posture inside both ranges, J2 = J1 (coupled): the round trip is exact.
        let posture: Vec<f64> = JOINTS
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let (lo, hi) = m.range_deg;
                lo + (hi - lo)
                    * if [2, 3, 6, 7, 10, 11, 14, 15].contains(&k) {
                        0.4
                    } else {
                        0.3
                    }
            })
            .collect();
        let m = to_model(&posture).expect("maps");
        assert!(m.moved_rms_deg < 1e-9, "{}", m.moved_rms_deg);
        let back = from_model(|name| m.joints.iter().find(|(n, _)| *n == name).map(|(_, r)| *r))
            .expect("back");
        for (a, b) in posture.iter().zip(&back) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
        // THJ1 flexes the other way on the model.
        let thj0 = m
            .joints
            .iter()
            .find(|(n, _)| *n == "robot0:THJ0")
            .expect("THJ0")
            .1;
        assert!(thj0 < 0.0);
    }

    #[test]
    fn coupling_and_ranges_are_projected_and_reported() {
        let mut posture = vec![0.0; 21];
        posture[2] = 80.0; // FFJ2
        posture[3] = 20.0; // FFJ1: coupled with FFJ2, both become 50
        posture[1] = -15.0; // FFJ3: the model's range starts at 0
        let m = to_model(&posture).expect("maps");
        let angle = |name: &str| {
            m.joints
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, r)| r.to_degrees())
                .expect("joint")
        };
        assert!((angle("robot0:FFJ1") - 50.0).abs() < 1e-9);
        assert!((angle("robot0:FFJ0") - 50.0).abs() < 1e-9);
        assert!(angle("robot0:FFJ2").abs() < 1e-9);
        // RMS of the changes 30, 30 and 15 over 21 columns.
        let expected = ((900.0 + 900.0 + 225.0) / 21.0f64).sqrt();
        assert!((m.moved_rms_deg - expected).abs() < 1e-9);
        assert!(to_model(&[0.0; 9]).is_err());
    }

    #[test]
    fn the_real_model_compiles_with_the_joints_and_ranges_of_the_table() {
        let mut sim = load().expect("the model from scripts/setup compiles");
        for m in &JOINTS {
            let (lo, hi) = sim
                .joint_range(m.model_joint)
                .unwrap_or_else(|| panic!("no joint {}", m.model_joint));
            // In our convention: the sign flips the range.
            let (a, b) = (m.sign * lo.to_degrees(), m.sign * hi.to_degrees());
            let (lo, hi) = (a.min(b), a.max(b));
            assert!(
                (lo - m.range_deg.0).abs() < 0.1 && (hi - m.range_deg.1).abs() < 0.1,
                "{}: model {lo:.1}..{hi:.1}, table {:?}",
                m.column,
                m.range_deg
            );
        }
        for h in HELD {
            assert!(sim.joint_range(h).is_some(), "no joint {h}");
        }
        // A posture set through the mapping reads back from the model's state.
        let posture: Vec<f64> = JOINTS
            .iter()
            .map(|m| 0.5 * (m.range_deg.0 + m.range_deg.1))
            .collect();
        let mapped = to_model(&posture).expect("maps");
        sim.set_joints(&mapped.joints).expect("sets");
        let back = from_model(|n| sim.joint_position(n)).expect("reads");
        for (a, b) in posture.iter().zip(&back) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }
}
