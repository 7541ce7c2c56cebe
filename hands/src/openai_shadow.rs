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
//! (tendon `T_xxJ1c`: the distal joint turns about 1.14 times the middle one, with a little
//! slack); a dataset's independent J2 and J1 are honoured when the tendon allows them and
//! otherwise projected onto the nearest posture it allows ([`couple`]); the change is reported
//! ([`Mapped::moved_rms_deg`], and `synergy data check --hand shadow`).
//!
//! [`scene_xml`] builds the workbench's scene around the model: the three files of the hand
//! (`shared.xml`, `shared_asset.xml`, `robot.xml`) spliced into one document with our lights,
//! cameras, floor and object, the hand mounted so that its palm frame is the world's axes
//! (fingers along +z, palm facing −y) with the palm at [`PALM_POS`].

use std::path::PathBuf;

use crate::mjcf::Quality;
use crate::sim::{SimError, Simulation};

/// Where the scene puts the palm body (world frame, metres; the palm is not rotated).
pub const PALM_POS: [f64; 3] = [0.0, 0.0, 0.30];

/// The mount's offset to the palm in `robot.xml` (forearm 0.01 in y, wrist 0.256 and palm
/// 0.034 in z), and the mount pose the file ships with (placed for OpenAI's reach task).
const MOUNT_TO_PALM: [f64; 3] = [0.0, 0.01, 0.29];
const SHIPPED_MOUNT: &str = r#"pos="1 1.25 0.15" euler="1.5708 0 3.14159""#;

/// Where the model came from, for `hands show` and the docs.
pub const SOURCE: &str = "OpenAI's Shadow Dexterous Hand MJCF with its meshes, from the \
                          PyPI wheel gymnasium-robotics 1.4.2 (MIT licence; the model's notices \
                          in .deps/shadow-hand/assets/LICENSE.md), fetched by scripts/setup";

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
    j("THJ2", "robot0:THJ1", -1.0, -30.0, 30.0),
    j("THJ1", "robot0:THJ0", -1.0, 0.0, 90.0),
];

/// Model joints no dataset column drives, held at 0: the wrist and the little finger's
/// metacarpal (our LFJ5).
pub const HELD: [&str; 3] = ["robot0:WRJ1", "robot0:WRJ0", "robot0:LFJ4"];

/// How far a dataset posture (degrees, our column order) lies off the model's J2/J1 coupling:
/// the largest distance (degrees) any finger's (J2, J1) moves in [`couple`]; 0 when every
/// finger is within the tendon's slack.
pub fn coupling_offset_deg(degrees: &[f64]) -> f64 {
    COUPLED
        .iter()
        .filter(|(a, b)| *a < degrees.len() && *b < degrees.len())
        .map(|&(a, b)| {
            let (j2, j1) = couple(degrees[a], degrees[b]);
            ((j2 - degrees[a]).powi(2) + (j1 - degrees[b]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

/// The model's position actuator of a joint (`robot0:FFJ2` → `robot0:A_FFJ2`); the distal
/// joints (`…J0` of the fingers) have none, they follow by tendon.
pub fn actuator_name(model_joint: &str) -> String {
    match model_joint.split_once(':') {
        Some((prefix, joint)) => format!("{prefix}:A_{joint}"),
        None => format!("A_{model_joint}"),
    }
}

/// The coupled pairs (our J2, our J1) of the four fingers, as column indices.
const COUPLED: [(usize, usize); 4] = [(2, 3), (6, 7), (10, 11), (14, 15)];

/// The model's coupling tendon `T_xxJ1c`: `DISTAL_COEF·J0 − MIDDLE_COEF·J1` (model names,
/// radians → metres of tendon) stays within ±[`COUPLING_SLACK_M`].
const DISTAL_COEF: f64 = 0.00705;
const MIDDLE_COEF: f64 = 0.00805;
const COUPLING_SLACK_M: f64 = 0.001;

/// The nearest posture (least squares, degrees) of a finger's (our J2, our J1) that the
/// coupling tendon allows: unchanged inside the tendon's slack band, else moved straight
/// onto the band's edge.
pub fn couple(j2_deg: f64, j1_deg: f64) -> (f64, f64) {
    let (middle, distal) = (j2_deg.to_radians(), j1_deg.to_radians());
    let length = DISTAL_COEF * distal - MIDDLE_COEF * middle;
    let excess = length.abs() - COUPLING_SLACK_M;
    if excess <= 0.0 {
        return (j2_deg, j1_deg);
    }
    // Along the band's normal (−MIDDLE, DISTAL), by the excess.
    let norm2 = DISTAL_COEF * DISTAL_COEF + MIDDLE_COEF * MIDDLE_COEF;
    let step = excess.copysign(length) / norm2;
    (
        (middle + step * MIDDLE_COEF).to_degrees(),
        (distal - step * DISTAL_COEF).to_degrees(),
    )
}

/// The model's files: `$SYNERGY_SHADOW_HAND` (a folder holding `hand/reach.xml`), else the
/// checkout's `.deps/shadow-hand/assets` that `scripts/setup` fills. Set but empty counts as
/// unset, as for the shell's own variables.
pub fn assets_dir() -> PathBuf {
    std::env::var_os("SYNERGY_SHADOW_HAND")
        .filter(|v| !v.is_empty())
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
    for (v, m) in fitted.iter_mut().zip(&JOINTS) {
        *v = v.clamp(m.range_deg.0, m.range_deg.1);
    }
    for &(a, b) in &COUPLED {
        let (j2, j1) = couple(fitted[a], fitted[b]);
        fitted[a] = j2.clamp(JOINTS[a].range_deg.0, JOINTS[a].range_deg.1);
        fitted[b] = j1.clamp(JOINTS[b].range_deg.0, JOINTS[b].range_deg.1);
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

fn read(file: &str) -> Result<String, SimError> {
    let path = assets_dir().join("hand").join(file);
    std::fs::read_to_string(&path).map_err(|e| {
        SimError::Load(format!(
            "{}: {e}; run scripts/setup, which fetches the Shadow hand model",
            path.display()
        ))
    })
}

/// The inside of a file's `<mujoco>` element.
fn body_of(text: &str, file: &str) -> Result<String, SimError> {
    let start = text.find("<mujoco>").map(|i| i + "<mujoco>".len());
    let end = text.rfind("</mujoco>");
    match (start, end) {
        (Some(a), Some(b)) if a <= b => Ok(text[a..b].to_string()),
        _ => Err(SimError::Load(format!("{file}: no <mujoco> element"))),
    }
}

/// The workbench's Shadow scene: the real hand, our lights, cameras (`front` facing the palm,
/// `side`) and floor, and optionally an object body (MJCF `<body>` text, in radians) with
/// gravity off, as [`crate::mjcf::scene_with_object`] describes.
pub fn scene_xml(quality: Quality, object: Option<&str>) -> Result<String, SimError> {
    let assets = assets_dir();
    let assets = assets.canonicalize().map_err(|e| {
        SimError::Load(format!(
            "{}: {e}; run scripts/setup, which fetches the Shadow hand model",
            assets.display()
        ))
    })?;
    let shared = body_of(&read("shared.xml")?, "shared.xml")?;
    // Our <visual> replaces the file's (one per document): frame size and quality are ours.
    let shared = match (shared.find("<visual>"), shared.find("</visual>")) {
        (Some(a), Some(b)) if a < b => {
            format!("{}{}", &shared[..a], &shared[b + "</visual>".len()..])
        }
        _ => shared,
    };
    let asset = body_of(&read("shared_asset.xml")?, "shared_asset.xml")?;
    let robot = body_of(&read("robot.xml")?, "robot.xml")?;
    let mount = [
        PALM_POS[0] - MOUNT_TO_PALM[0],
        PALM_POS[1] - MOUNT_TO_PALM[1],
        PALM_POS[2] - MOUNT_TO_PALM[2],
    ];
    if !robot.contains(SHIPPED_MOUNT) {
        return Err(SimError::Load(format!(
            "robot.xml: the hand mount is not at {SHIPPED_MOUNT} as in gymnasium-robotics 1.4.2"
        )));
    }
    let robot = robot.replacen(
        SHIPPED_MOUNT,
        &format!(r#"pos="{} {} {}""#, mount[0], mount[1], mount[2]),
        1,
    );
    let (shadow, samples) = quality.visual();
    let gravity = if object.is_some() {
        "0 0 0"
    } else {
        "0 0 -9.81"
    };
    let (px, py, pz) = (PALM_POS[0], PALM_POS[1], PALM_POS[2]);
    Ok(format!(
        r#"<mujoco model="shadow_hand">
  <compiler angle="radian" meshdir="{mesh}" texturedir="{tex}"/>
  <option timestep="0.002" gravity="{gravity}" impratio="10" cone="elliptic"/>
  <visual>
    <global offwidth="{w}" offheight="{h}"/>
    <quality shadowsize="{shadow}" offsamples="{samples}"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
{shared}
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="{FLOOR_RGB1}" rgb2="{FLOOR_RGB2}" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
{asset}
  </asset>
  <worldbody>
    <light name="key" pos="{kx} {ky} {kz}" dir="-0.3 0.5 -0.8" diffuse="0.8 0.8 0.8" castshadow="true"/>
    <light name="fill" pos="{fx} {fy} {fz}" dir="0.4 0.3 -0.6" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" type="plane" size="1 1 0.05" material="floor" contype="2" conaffinity="2"/>
    <camera name="front" pos="{cx} {cy} {cz}" xyaxes="1 0 0 0 0.2 1"/>
    <camera name="side" pos="{sx} {sy} {sz}" xyaxes="0.26 0.97 0 -0.2 0.05 1"/>
{robot}
{object}
  </worldbody>
</mujoco>
"#,
        FLOOR_RGB1 = crate::mjcf::FLOOR_RGB.0,
        FLOOR_RGB2 = crate::mjcf::FLOOR_RGB.1,
        mesh = assets.join("stls").join("hand").display(),
        tex = assets.join("textures").display(),
        w = crate::mjcf::MAX_FRAME.0,
        h = crate::mjcf::MAX_FRAME.1,
        kx = px + 0.3,
        ky = py - 0.5,
        kz = pz + 0.74,
        fx = px - 0.4,
        fy = py - 0.3,
        fz = pz + 0.54,
        cx = px + 0.02,
        cy = py - 0.40,
        cz = pz + 0.14,
        sx = px + 0.45,
        sy = py - 0.12,
        sz = pz + 0.14,
        object = object.unwrap_or(""),
    ))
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
        // Inside the tendon's slack (J1 = 1.14·J2 exactly, and 5° off it): honoured as given.
        assert_eq!(
            couple(40.0, 40.0 * MIDDLE_COEF / DISTAL_COEF),
            (40.0, 40.0 * MIDDLE_COEF / DISTAL_COEF)
        );
        assert_eq!(couple(40.0, 50.0), (40.0, 50.0));
        // Far off it: moved onto the band's edge, along its normal (a projection).
        let (j2, j1) = couple(80.0, 20.0);
        let length = DISTAL_COEF * j1.to_radians() - MIDDLE_COEF * j2.to_radians();
        assert!((length + COUPLING_SLACK_M).abs() < 1e-12, "{length}");
        let (d2, d1) = ((j2 - 80.0).to_radians(), (j1 - 20.0).to_radians());
        assert!(
            (d2 * DISTAL_COEF + d1 * MIDDLE_COEF).abs() < 1e-12,
            "not along the normal"
        );
        assert!(
            d2 < 0.0 && d1 > 0.0,
            "the middle joint opens, the distal closes"
        );
        // Worked by hand: 80°, 20° → 48.7°, 47.4°.
        assert!(
            (j2 - 48.7).abs() < 0.05 && (j1 - 47.4).abs() < 0.05,
            "{j2} {j1}"
        );

        let mut posture = vec![0.0; 21];
        posture[2] = 80.0; // FFJ2
        posture[3] = 20.0; // FFJ1: off the coupling
        posture[1] = -15.0; // FFJ3: the model's range starts at 0
        let m = to_model(&posture).expect("maps");
        let angle = |name: &str| {
            m.joints
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, r)| r.to_degrees())
                .expect("joint")
        };
        assert!((angle("robot0:FFJ1") - j2).abs() < 1e-9);
        assert!((angle("robot0:FFJ0") - j1).abs() < 1e-9);
        assert!(angle("robot0:FFJ2").abs() < 1e-9);
        let expected = (((80.0 - j2).powi(2) + (20.0 - j1).powi(2) + 225.0) / 21.0f64).sqrt();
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
