//! The iCub right hand: 9 actuated axes (the dataset joints) coupled to 20 physical joints.
//!
//! Axis ranges are those of the iCub motor control boards; the coupling law is the one of
//! `couplingICubHandMk2` in the iCub software: every physical joint is driven by
//! at most one axis, as `joint = gain · axis + offset`, all in degrees.

use crate::spec::{Finger, HandKind, HandSpec, Joint};

const fn joint(
    name: &'static str,
    fingers: &'static [Finger],
    max_deg: f64,
    description: &'static str,
) -> Joint {
    Joint {
        name,
        fingers,
        min_deg: 0.0,
        max_deg,
        description,
    }
}

/// The iCub dataset joints (actuated axes), in column order.
pub static JOINTS: [Joint; 9] = [
    joint(
        "hand_finger",
        &[Finger::Index, Finger::Ring, Finger::Little],
        60.0,
        "finger adduction: 0 = fully spread, 60 = together",
    ),
    joint("thumb_oppose", &[Finger::Thumb], 90.0, "thumb opposition"),
    joint(
        "thumb_proximal",
        &[Finger::Thumb],
        90.0,
        "thumb proximal flexion",
    ),
    joint(
        "thumb_distal",
        &[Finger::Thumb],
        180.0,
        "thumb distal flexion (2 joints)",
    ),
    joint(
        "index_proximal",
        &[Finger::Index],
        90.0,
        "index proximal flexion",
    ),
    joint(
        "index_distal",
        &[Finger::Index],
        180.0,
        "index distal flexion (2 joints)",
    ),
    joint(
        "middle_proximal",
        &[Finger::Middle],
        90.0,
        "middle proximal flexion",
    ),
    joint(
        "middle_distal",
        &[Finger::Middle],
        180.0,
        "middle distal flexion (2 joints)",
    ),
    joint(
        "pinky",
        &[Finger::Ring, Finger::Little],
        270.0,
        "ring and little flexion (6 joints)",
    ),
];

/// The iCub hand.
pub static SPEC: HandSpec = HandSpec {
    kind: HandKind::ICub,
    name: "iCub",
    joints: &JOINTS,
    coupling_note: "9 axes drive 20 joints (couplingICubHandMk2): distal axes split equally over \
                    2 joints, pinky over the 6 ring and little joints, hand_finger spreads index, \
                    ring and little by 20 - a/3 degrees; middle_0 is fixed at 0",
    model: "our own MJCF (hands/src/mjcf.rs, the workbench's licence): capsules and boxes on the \
            iCub mk2 hand's published link offsets, axes and ranges",
};

/// One physical joint of the iCub hand and the axis that drives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupledJoint {
    /// URDF joint name without the `r_hand_` prefix and `_joint` suffix (`index_0`).
    pub name: &'static str,
    /// Index of the driving axis in [`JOINTS`], or `None` for a joint fixed at `offset_deg`.
    pub axis: Option<usize>,
    /// `joint = gain · axis + offset_deg`.
    pub gain: f64,
    /// Offset in degrees.
    pub offset_deg: f64,
}

const fn coupled(name: &'static str, axis: usize, gain: f64, offset_deg: f64) -> CoupledJoint {
    CoupledJoint {
        name,
        axis: Some(axis),
        gain,
        offset_deg,
    }
}

const THIRD: f64 = 1.0 / 3.0;

/// The 20 physical joints in URDF order (thumb, index, middle, ring, little; 0 to 3 each).
pub static COUPLED_JOINTS: [CoupledJoint; 20] = [
    coupled("thumb_0", 1, 1.0, 0.0),
    coupled("thumb_1", 2, 1.0, 0.0),
    coupled("thumb_2", 3, 0.5, 0.0),
    coupled("thumb_3", 3, 0.5, 0.0),
    coupled("index_0", 0, THIRD, -20.0),
    coupled("index_1", 4, 1.0, 0.0),
    coupled("index_2", 5, 0.5, 0.0),
    coupled("index_3", 5, 0.5, 0.0),
    CoupledJoint {
        name: "middle_0",
        axis: None,
        gain: 0.0,
        offset_deg: 0.0,
    },
    coupled("middle_1", 6, 1.0, 0.0),
    coupled("middle_2", 7, 0.5, 0.0),
    coupled("middle_3", 7, 0.5, 0.0),
    coupled("ring_0", 0, -THIRD, 20.0),
    coupled("ring_1", 8, THIRD, 0.0),
    coupled("ring_2", 8, THIRD, 0.0),
    coupled("ring_3", 8, THIRD, 0.0),
    coupled("little_0", 0, -THIRD, 20.0),
    coupled("little_1", 8, THIRD, 0.0),
    coupled("little_2", 8, THIRD, 0.0),
    coupled("little_3", 8, THIRD, 0.0),
];

/// The 20 physical joint angles (degrees, [`COUPLED_JOINTS`] order) for 9 axis values.
pub fn coupled_joint_angles(axes_deg: &[f64; 9]) -> [f64; 20] {
    COUPLED_JOINTS.map(|j| match j.axis {
        Some(a) => j.gain * axes_deg[a] + j.offset_deg,
        None => j.offset_deg,
    })
}

/// The moving physical joints (all but middle_0) and their angles for dataset axes (degrees).
pub fn moving_joint_angles(axes_deg: &[f64]) -> Vec<(&'static str, f64)> {
    let axes: [f64; 9] = std::array::from_fn(|i| axes_deg.get(i).copied().unwrap_or(0.0));
    COUPLED_JOINTS
        .iter()
        .zip(coupled_joint_angles(&axes))
        .filter(|(j, _)| j.axis.is_some())
        .map(|(j, a)| (j.name, a))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn angle(all: &[f64; 20], name: &str) -> f64 {
        let i = COUPLED_JOINTS
            .iter()
            .position(|j| j.name == name)
            .expect("joint exists");
        all[i]
    }

    #[test]
    fn spread_axis_follows_the_mk2_law() {
        // a0 = 0 is the widest spread: index -20, ring and little +20 (docs/hands.md, the coupling law).
        let open = coupled_joint_angles(&[0.0; 9]);
        assert_eq!(angle(&open, "index_0"), -20.0);
        assert_eq!(angle(&open, "ring_0"), 20.0);
        assert_eq!(angle(&open, "little_0"), 20.0);
        let mut axes = [0.0; 9];
        axes[0] = 60.0;
        let closed = coupled_joint_angles(&axes);
        for name in ["index_0", "middle_0", "ring_0", "little_0"] {
            assert!(angle(&closed, name).abs() < 1e-12, "{name}");
        }
    }

    #[test]
    fn distal_axes_split_equally_and_pinky_in_thirds() {
        let axes = [30.0, 10.0, 20.0, 100.0, 40.0, 150.0, 50.0, 60.0, 270.0];
        let j = coupled_joint_angles(&axes);
        assert_eq!(angle(&j, "thumb_0"), 10.0);
        assert_eq!(angle(&j, "thumb_2") + angle(&j, "thumb_3"), 100.0);
        assert_eq!(angle(&j, "index_2"), 75.0);
        assert_eq!(angle(&j, "middle_3"), 30.0);
        for name in [
            "ring_1", "ring_2", "ring_3", "little_1", "little_2", "little_3",
        ] {
            assert!((angle(&j, name) - 90.0).abs() < 1e-12, "{name}");
        }
        // The inverse of the coupling law (docs/hands.md): a0 = 3·(20 − ring_0).
        assert!((3.0 * (20.0 - angle(&j, "ring_0")) - 30.0).abs() < 1e-12);
    }

    #[test]
    fn every_axis_drives_a_joint_and_stays_within_joint_limits() {
        // At the axis limits every coupled joint stays in its URDF range (0..90, index_0 -20..0,
        // ring_0/little_0 0..20).
        let max: [f64; 9] = std::array::from_fn(|i| JOINTS[i].max_deg);
        for axes in [[0.0; 9], max] {
            for (j, a) in COUPLED_JOINTS.iter().zip(coupled_joint_angles(&axes)) {
                let (lo, hi) = if j.name == "index_0" {
                    (-20.0, 0.0)
                } else {
                    (0.0, 90.0)
                };
                assert!(a >= lo - 1e-9 && a <= hi + 1e-9, "{} = {a}", j.name);
            }
        }
        for a in 0..9 {
            assert!(COUPLED_JOINTS.iter().any(|j| j.axis == Some(a)), "axis {a}");
        }
    }
}
