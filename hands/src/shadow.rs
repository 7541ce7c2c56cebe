//! The Shadow Dexterous Hand (right), as used by the thesis: 21 joints, without the two wrist
//! joints and the little-finger metacarpal LFJ5.
//!
//! Order follows Shadow's own joint convention: the four fingers first (J4 abduction, J3, J2,
//! J1 flexion), then the thumb THJ5..THJ1. The ranges are those of the hand model the
//! workbench simulates (OpenAI's, [`crate::openai_shadow`]; tested against the model's file),
//! so validation accepts exactly the postures the simulated hand can take. On the real hand J1
//! and J2 of each finger are driven together by one tendon; the dataset keeps both angles.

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
    joint("FFJ3", FF, 0.0, 90.0, "first finger proximal flexion"),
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
    joint("MFJ3", MF, 0.0, 90.0, "middle finger proximal flexion"),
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
    joint("RFJ3", RF, 0.0, 90.0, "ring finger proximal flexion"),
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
    joint("LFJ3", LF, 0.0, 90.0, "little finger proximal flexion"),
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
    joint("THJ2", TH, -30.0, 30.0, "thumb middle"),
    joint("THJ1", TH, 0.0, 90.0, "thumb distal flexion"),
];

/// The Shadow hand.
pub static SPEC: HandSpec = HandSpec {
    kind: HandKind::Shadow,
    name: "Shadow",
    joints: &JOINTS,
    coupling_note: "J1 and J2 of each finger are coupled by a tendon, as on the real hand (J1 \
                    turns about 1.14 times J2, a few degrees of slack); the simulator moves a \
                    posture off the coupling onto the nearest one it allows",
    model: crate::openai_shadow::SOURCE,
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
    fn ranges_are_the_simulated_models() {
        for (j, m) in JOINTS.iter().zip(&crate::openai_shadow::JOINTS) {
            assert_eq!(j.name, m.column);
            assert_eq!((j.min_deg, j.max_deg), m.range_deg, "{}", j.name);
        }
    }
}
