//! MJCF scenes of both hands. The Shadow hand is OpenAI's model with its meshes
//! ([`crate::openai_shadow`]); the iCub hand is our own, built from primitives (capsules,
//! boxes) with its published kinematics: link offsets, joint axes and ranges.
//!
//! Each scene has a floor, lights and two cameras that frame the hand: `front` (facing the
//! palm) and `side`. The iCub scene's joints carry the iCub's 20 physical joint names
//! (`thumb_0` …, see [`crate::icub::COUPLED_JOINTS`]), tied to its 9 axes by joint equalities
//! (middle_0 is fixed and left out); its angles are degrees (`<compiler angle="degree">`).

//!
//! Contact choices, made so that grasps hold without jitter: MuJoCo Menagerie's hand contact
//! softness (`solref 0.005 1`, `solimp 0.5 0.99 0.0001`), friction 1 on the hand, objects with
//! `condim 4` (torsional friction) and friction (1, 0.02, 0.002), `impratio 10` with elliptic
//! cones for less slip, and contype/conaffinity so that hand geoms touch only the object: the
//! capsules of these primitive models overlap the palm where the real links are nested.

use std::fmt::Write as _;

use crate::icub::COUPLED_JOINTS;
use crate::openai_shadow;
use crate::sim::SimError;
use crate::spec::HandKind;

/// Rendering quality, a property of the scene (shadow map size and multisampling).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quality {
    /// No shadows' detail to speak of, no multisampling: previews.
    Fast,
    /// MuJoCo's defaults (4096 shadow map, 4× multisampling).
    Default,
    /// 8192 shadow map, 8× multisampling.
    High,
}

impl Quality {
    pub(crate) fn visual(self) -> (u32, u32) {
        match self {
            Quality::Fast => (1024, 0),
            Quality::Default => (4096, 4),
            Quality::High => (8192, 8),
        }
    }
}

/// The floor's checker colours: warm sand, so that neither hand's colour (the iCub's blue,
/// the Shadow hand's white) appears on it ([`crate::render::is_hand_colour`]).
pub const FLOOR_RGB: (&str, &str) = ("0.80 0.73 0.60", "0.70 0.63 0.50");

/// Largest frame the scenes allow (MuJoCo's offscreen buffer size).
pub const MAX_FRAME: (u32, u32) = (1920, 1440);

fn header(name: &str, quality: Quality, camera: &str) -> String {
    let (shadow, samples) = quality.visual();
    format!(
        r#"<mujoco model="{name}">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" impratio="10" cone="elliptic"/>
  <visual>
    <global offwidth="{}" offheight="{}"/>
    <quality shadowsize="{shadow}" offsamples="{samples}"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="{}" rgb2="{}" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="hand" rgba="0.84 0.84 0.86 1"/>
    <material name="palm" rgba="0.72 0.72 0.75 1"/>
  </asset>
  <default>
    <joint damping="0.05" armature="0.0002" frictionloss="0.01"/>
    <geom material="hand" solref="0.005 1" solimp="0.5 0.99 0.0001" friction="1 0.005 0.0001" contype="1" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="key" pos="0.3 -0.5 0.8" dir="-0.3 0.5 -0.8" diffuse="0.8 0.8 0.8" castshadow="true"/>
    <light name="fill" pos="-0.4 -0.3 0.6" dir="0.4 0.3 -0.6" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" type="plane" size="1 1 0.05" material="floor" contype="2" conaffinity="2"/>
    {camera}
"#,
        MAX_FRAME.0, MAX_FRAME.1, FLOOR_RGB.0, FLOOR_RGB.1
    )
}

/// The scene of a hand holding nothing.
pub fn scene(hand: HandKind, quality: Quality) -> Result<String, SimError> {
    match hand {
        HandKind::Shadow => openai_shadow::scene_xml(quality, None),
        HandKind::ICub => Ok(icub(quality)),
    }
}

/// The scene of a hand with a free object body `object` (MJCF `<body>` text), placed in the
/// world body. Gravity is off: the grasp tests apply the object's weight as an external force
/// in chosen directions. Hand geoms collide only with the object (contype 1, conaffinity 0;
/// the object has contype 2, conaffinity 1), never with each other or the floor.
///
/// Angles in `object` are in the scene's unit: degrees for the iCub, radians for the Shadow
/// model.
pub fn scene_with_object(
    hand: HandKind,
    quality: Quality,
    object: &str,
) -> Result<String, SimError> {
    match hand {
        HandKind::Shadow => openai_shadow::scene_xml(quality, Some(object)),
        HandKind::ICub => {
            let s = icub(quality).replacen(
                r#"<option timestep="0.002""#,
                r#"<option gravity="0 0 0" timestep="0.002""#,
                1,
            );
            Ok(s.replacen("  </worldbody>", &format!("{object}\n  </worldbody>"), 1))
        }
    }
}

fn capsule(from: [f64; 3], to: [f64; 3], r: f64) -> String {
    format!(
        r#"<geom type="capsule" fromto="{} {} {} {} {} {}" size="{r}"/>"#,
        from[0], from[1], from[2], to[0], to[1], to[2]
    )
}

/// (name, parent, pos, quat) of the iCub links, docs/hands.md (r_hand frame: fingers
/// along -x, palm facing -y; every joint turns about its link's local z). The quaternions are
/// the table's four-digit values (MuJoCo normalises them), not approximations of constants.
#[allow(clippy::approx_constant)]
const ICUB_LINKS: [(&str, &str, [f64; 3], [f64; 4]); 20] = [
    (
        "thumb_0",
        "palm",
        [-0.03185, -0.00406, 0.01920],
        [0.0383, 0.6149, -0.0162, 0.7875],
    ),
    (
        "thumb_1",
        "thumb_0",
        [0.0211, 0.0049, 0.0],
        [0.7071, -0.7071, 0.0, 0.0],
    ),
    (
        "thumb_2",
        "thumb_1",
        [0.026, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
    (
        "thumb_3",
        "thumb_2",
        [0.022, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
    (
        "index_0",
        "palm",
        [-0.05256, 0.00514, 0.03947],
        [0.1201, 0.1143, -0.7273, 0.6659],
    ),
    (
        "index_1",
        "index_0",
        [0.0148, 0.00175, 0.0],
        [0.7071, 0.7071, 0.0, 0.0],
    ),
    (
        "index_2",
        "index_1",
        [0.0259, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
    (
        "index_3",
        "index_2",
        [0.022, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
    (
        "middle_0",
        "palm",
        [-0.05754, 0.00604, 0.02378],
        [0.0923, 0.0923, -0.7011, 0.7011],
    ),
    (
        "middle_1",
        "middle_0",
        [0.0153, 0.0022, 0.0],
        [0.7071, 0.7071, 0.0, 0.0],
    ),
    (
        "middle_2",
        "middle_1",
        [0.0258, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
    (
        "middle_3",
        "middle_2",
        [0.024, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
    (
        "ring_0",
        "palm",
        [-0.06069, 0.00544, 0.00866],
        [0.0851, 0.0245, -0.6987, 0.7100],
    ),
    (
        "ring_1",
        "ring_0",
        [0.0148, 0.00175, 0.0],
        [0.7071, 0.7071, 0.0, 0.0],
    ),
    ("ring_2", "ring_1", [0.0259, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]),
    ("ring_3", "ring_2", [0.022, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]),
    (
        "little_0",
        "palm",
        [-0.06363, 0.00444, -0.01011],
        [0.0851, 0.0245, -0.6987, 0.7100],
    ),
    (
        "little_1",
        "little_0",
        [0.0148, -0.00175, 0.0],
        [0.7071, 0.7071, 0.0, 0.0],
    ),
    (
        "little_2",
        "little_1",
        [0.0219, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
    (
        "little_3",
        "little_2",
        [0.019, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ),
];

/// Length and radius of each link's capsule along its +x (collision-mesh bounding boxes, docs/hands.md).
fn icub_capsule(name: &str) -> (f64, f64) {
    match name {
        "thumb_0" => (0.021, 0.0065),
        "thumb_1" | "index_1" | "ring_1" | "middle_1" => (0.026, 0.0065),
        "little_1" => (0.022, 0.0065),
        "thumb_2" | "index_2" | "ring_2" => (0.022, 0.006),
        "middle_2" => (0.024, 0.006),
        "little_2" => (0.019, 0.006),
        "index_0" | "ring_0" | "little_0" | "middle_0" => (0.015, 0.006),
        _ => (0.018, 0.0065), // distal links (x_3)
    }
}

fn icub(quality: Quality) -> String {
    let camera = r#"<camera name="front" pos="-0.02 -0.26 0.16" xyaxes="1 0 0 0 0.3 1"/>
    <camera name="side" pos="-0.05 0.05 0.45" xyaxes="1 0 0 0 1 0.5"/>"#;
    let mut s = header("icub_hand", quality, camera);
    s.push_str(
        r#"    <body name="palm" pos="0.02 0 0.08">
      <geom name="palm" type="box" size="0.0394 0.0335 0.0149" pos="-0.0257 0.0063 0.0067" quat="0.7011 -0.7011 0.0923 0.0923" material="palm"/>
"#,
    );
    // Nest the links: write each body, recursing into its children.
    fn write_body(s: &mut String, name: &str, depth: usize) {
        let Some((_, _, pos, quat)) = ICUB_LINKS.iter().find(|l| l.0 == name) else {
            return;
        };
        let pad = "  ".repeat(depth + 3);
        // middle_0 is fixed at 0 (no axis drives it): a body without a joint.
        let joint = COUPLED_JOINTS
            .iter()
            .find(|j| j.name == name && j.axis.is_some());
        let range = match name {
            "index_0" => "-20 0".to_string(),
            "ring_0" | "little_0" => "0 20".to_string(),
            _ => "0 90".to_string(),
        };
        let (len, r) = icub_capsule(name);
        let _ = writeln!(
            s,
            r#"{pad}<body name="{name}" pos="{} {} {}" quat="{} {} {} {}">"#,
            pos[0], pos[1], pos[2], quat[0], quat[1], quat[2], quat[3]
        );
        if joint.is_some() {
            let _ = writeln!(
                s,
                r#"{pad}  <joint name="{name}" axis="0 0 1" range="{range}"/>"#
            );
        }
        let _ = writeln!(s, "{pad}  {}", capsule([0.0; 3], [len, 0.0, 0.0], r));
        for child in ICUB_LINKS.iter().filter(|l| l.1 == name) {
            write_body(s, child.0, depth + 1);
        }
        let _ = writeln!(s, "{pad}</body>");
    }
    for root in ICUB_LINKS.iter().filter(|l| l.1 == "palm") {
        write_body(&mut s, root.0, 0);
    }
    s.push_str("    </body>\n  </worldbody>\n  <equality>\n");
    // The couplingICubHandMk2 law as joint equalities (joint1 = polycoef(joint2)).
    let ties = [
        ("thumb_3", "thumb_2", 1.0),
        ("index_3", "index_2", 1.0),
        ("middle_3", "middle_2", 1.0),
        ("ring_0", "index_0", -1.0),
        ("little_0", "ring_0", 1.0),
        ("ring_2", "ring_1", 1.0),
        ("ring_3", "ring_1", 1.0),
        ("little_1", "ring_1", 1.0),
        ("little_2", "ring_1", 1.0),
        ("little_3", "ring_1", 1.0),
    ];
    for (a, b, k) in ties {
        let _ = writeln!(
            s,
            r#"    <joint joint1="{a}" joint2="{b}" polycoef="0 {k} 0 0 0"/>"#
        );
    }
    s.push_str("  </equality>\n  <actuator>\n");
    // The 9 axes drive their leader joints (the equalities carry the followers).
    for (axis, leader) in [
        ("hand_finger", "index_0"),
        ("thumb_oppose", "thumb_0"),
        ("thumb_proximal", "thumb_1"),
        ("thumb_distal", "thumb_2"),
        ("index_proximal", "index_1"),
        ("index_distal", "index_2"),
        ("middle_proximal", "middle_1"),
        ("middle_distal", "middle_2"),
        ("pinky", "ring_1"),
    ] {
        let _ = writeln!(
            s,
            r#"    <position name="{axis}" joint="{leader}" kp="0.5" forcerange="-2 2"/>"#
        );
    }
    s.push_str("  </actuator>\n</mujoco>\n");
    s
}
