//! The Shadow Dexterous Hand (right), as used by the thesis: 21 joints, without the two wrist
//! joints and the little-finger metacarpal LFJ5.
//!
//! Order and ranges follow the MuJoCo Menagerie model of the Shadow hand: the four
//! fingers first (J4 abduction, J3, J2, J1 flexion), then the thumb THJ5..THJ1. On the real hand
//! J1 and J2 of each finger are driven together by one tendon (J0 = J1 + J2); the dataset keeps
//! both angles.

use crate::spec::{Finger, HandKind, HandSpec, Joint};

const fn joint(
    name: &'static str,
    finger: &'static [Finger],
    min_deg: f64,
    max_deg: f64,
    description: &'static str,
) -> Joint {
    Joint {
        name,
        fingers: finger,
        min_deg,
        max_deg,
        description,
    }
}

const FF: &[Finger] = &[Finger::Index];
const MF: &[Finger] = &[Finger::Middle];
const RF: &[Finger] = &[Finger::Ring];
const LF: &[Finger] = &[Finger::Little];
const TH: &[Finger] = &[Finger::Thumb];

/// The Shadow dataset joints, in column order.
pub static JOINTS: [Joint; 21] = [
    joint("FFJ4", FF, -20.0, 20.0, "first finger abduction"),
    joint("FFJ3", FF, -15.0, 90.0, "first finger proximal flexion"),
    joint(
        "FFJ2",
        FF,
        0.0,
        90.0,
        "first finger middle flexion (tendon with J1)",
    ),
    joint(
        "FFJ1",
        FF,
        0.0,
        90.0,
        "first finger distal flexion (tendon with J2)",
    ),
    joint("MFJ4", MF, -20.0, 20.0, "middle finger abduction"),
    joint("MFJ3", MF, -15.0, 90.0, "middle finger proximal flexion"),
    joint(
        "MFJ2",
        MF,
        0.0,
        90.0,
        "middle finger middle flexion (tendon with J1)",
    ),
    joint(
        "MFJ1",
        MF,
        0.0,
        90.0,
        "middle finger distal flexion (tendon with J2)",
    ),
    joint("RFJ4", RF, -20.0, 20.0, "ring finger abduction"),
    joint("RFJ3", RF, -15.0, 90.0, "ring finger proximal flexion"),
    joint(
        "RFJ2",
        RF,
        0.0,
        90.0,
        "ring finger middle flexion (tendon with J1)",
    ),
    joint(
        "RFJ1",
        RF,
        0.0,
        90.0,
        "ring finger distal flexion (tendon with J2)",
    ),
    joint("LFJ4", LF, -20.0, 20.0, "little finger abduction"),
    joint("LFJ3", LF, -15.0, 90.0, "little finger proximal flexion"),
    joint(
        "LFJ2",
        LF,
        0.0,
        90.0,
        "little finger middle flexion (tendon with J1)",
    ),
    joint(
        "LFJ1",
        LF,
        0.0,
        90.0,
        "little finger distal flexion (tendon with J2)",
    ),
    joint("THJ5", TH, -60.0, 60.0, "thumb base rotation"),
    joint("THJ4", TH, 0.0, 70.0, "thumb base flexion"),
    joint("THJ3", TH, -12.0, 12.0, "thumb hub"),
    joint("THJ2", TH, -40.0, 40.0, "thumb middle"),
    joint("THJ1", TH, -15.0, 90.0, "thumb distal flexion"),
];

/// The Shadow hand.
pub static SPEC: HandSpec = HandSpec {
    kind: HandKind::Shadow,
    name: "Shadow",
    joints: &JOINTS,
    coupling_note: "J1 and J2 of each finger share one tendon actuator (J0 = J1 + J2, 0..180 \
                    degrees); the split between them is left to the dynamics",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_joints_per_finger_and_five_for_the_thumb() {
        for (finger, count) in [
            (Finger::Index, 4),
            (Finger::Middle, 4),
            (Finger::Ring, 4),
            (Finger::Little, 4),
            (Finger::Thumb, 5),
        ] {
            let n = JOINTS.iter().filter(|j| j.fingers == [finger]).count();
            assert_eq!(n, count, "{finger:?}");
        }
    }

    #[test]
    // The literals are the file's own radians, not approximations of π fractions.
    #[allow(clippy::approx_constant)]
    fn ranges_match_the_menagerie_radians() {
        // hands-facts §1.3, in radians: FFJ3 -0.261799..1.5708, THJ5 ±1.0472, THJ4 0..1.22173.
        let deg = |r: f64| r.to_degrees();
        let ffj3 = &JOINTS[SPEC.joint_index("FFJ3").expect("FFJ3")];
        assert!((ffj3.min_deg - deg(-0.261799)).abs() < 1e-3);
        assert!((ffj3.max_deg - deg(1.5708)).abs() < 1e-2);
        let thj4 = &JOINTS[SPEC.joint_index("THJ4").expect("THJ4")];
        assert!((thj4.max_deg - deg(1.22173)).abs() < 1e-3);
        let thj5 = &JOINTS[SPEC.joint_index("THJ5").expect("THJ5")];
        assert!((thj5.max_deg - deg(1.0472)).abs() < 1e-3);
    }
}
