//! What a hand is, as data: its dataset joints in order, their ranges in degrees and the fingers
//! each one moves.
//!
//! A dataset row of a hand holds exactly `joints().len()` angles, in this order, in degrees.

use std::fmt;
use std::str::FromStr;

/// The hands the workbench knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum HandKind {
    /// The iCub robot's right hand: 9 actuated axes coupled to 20 joints.
    ICub,
    /// The Shadow Dexterous Hand (right), without the wrist and LFJ5: 21 joints.
    Shadow,
}

impl HandKind {
    /// Every hand, in the order they are listed to users.
    pub const ALL: [HandKind; 2] = [HandKind::ICub, HandKind::Shadow];

    /// The short lower-case name used on the command line and in files (`icub`, `shadow`).
    pub fn id(self) -> &'static str {
        match self {
            HandKind::ICub => "icub",
            HandKind::Shadow => "shadow",
        }
    }

    /// This hand's specification.
    pub fn spec(self) -> &'static HandSpec {
        match self {
            HandKind::ICub => &crate::icub::SPEC,
            HandKind::Shadow => &crate::shadow::SPEC,
        }
    }
}

impl fmt::Display for HandKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.spec().name)
    }
}

/// The error of parsing a hand name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown hand '{0}': expected one of icub, shadow")]
pub struct UnknownHand(pub String);

impl FromStr for HandKind {
    type Err = UnknownHand;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "icub" => Ok(HandKind::ICub),
            "shadow" => Ok(HandKind::Shadow),
            _ => Err(UnknownHand(s.to_string())),
        }
    }
}

/// A finger of a hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Finger {
    /// The thumb.
    Thumb,
    /// The index (Shadow: first finger, FF).
    Index,
    /// The middle finger (MF).
    Middle,
    /// The ring finger (RF).
    Ring,
    /// The little finger (LF; iCub: pinky).
    Little,
}

impl Finger {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Finger::Thumb => "thumb",
            Finger::Index => "index",
            Finger::Middle => "middle",
            Finger::Ring => "ring",
            Finger::Little => "little",
        }
    }
}

/// One dataset joint (an actuated axis for the iCub, a joint for the Shadow hand).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The column name in dataset files.
    pub name: &'static str,
    /// The fingers this joint moves (several for coupled iCub axes).
    pub fingers: &'static [Finger],
    /// Lower limit in degrees.
    pub min_deg: f64,
    /// Upper limit in degrees.
    pub max_deg: f64,
    /// What the joint does, in a few words.
    pub description: &'static str,
}

impl Joint {
    /// `max_deg - min_deg`: the divisor of the [0, 1] training scale.
    pub fn span_deg(&self) -> f64 {
        self.max_deg - self.min_deg
    }

    /// The fingers as a `+`-joined list (`ring+little`).
    pub fn finger_names(&self) -> String {
        self.fingers
            .iter()
            .map(|f| f.name())
            .collect::<Vec<_>>()
            .join("+")
    }
}

/// A hand: its name and the dataset joints in order.
#[derive(Debug, Clone, PartialEq)]
pub struct HandSpec {
    /// Which hand.
    pub kind: HandKind,
    /// Display name (`iCub`, `Shadow`).
    pub name: &'static str,
    /// The dataset joints, in column order.
    pub joints: &'static [Joint],
    /// How the dataset joints drive the physical joints (couplings), in a sentence or two.
    pub coupling_note: &'static str,
    /// The simulated model of the hand, where it comes from and its licence.
    pub model: &'static str,
}

impl HandSpec {
    /// Number of dataset joints (D).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joint names in column order.
    pub fn joint_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.joints.iter().map(|j| j.name)
    }

    /// The index of a joint by name (exact match).
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}
