//! What a hand is, as data: its dataset columns in order (ranges in degrees, the fingers each
//! one moves), how the columns drive the simulated model's joints, the model's files and
//! mount, the fingers' contact bodies and the pre-shapes of the grasp types.
//!
//! Every hand comes from a hand file ([`crate::handfile`]); this module is the ground floor
//! the rest of the crate builds on and knows no hand by name. A dataset row of a hand holds
//! exactly `joints.len()` angles, in column order, in degrees.

use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;

/// A hand the workbench knows: a handle on its specification, loaded once per process from
/// its hand file. Copy, compared and ordered by id. [`crate::registry`] lists and names them
/// (`Hand::all`, `Hand::named`, `"icub".parse()`).
#[derive(Clone, Copy)]
pub struct Hand(&'static HandSpec);

impl Hand {
    /// The handle of a specification that lives for the whole process.
    pub(crate) fn new(spec: &'static HandSpec) -> Self {
        Self(spec)
    }

    /// The short lower-case name used on the command line and in files (`icub`, `shadow`):
    /// the hand file's name without `.toml`.
    pub fn id(self) -> &'static str {
        self.0.id
    }

    /// This hand's specification.
    pub fn spec(self) -> &'static HandSpec {
        self.0
    }
}

impl PartialEq for Hand {
    fn eq(&self, other: &Self) -> bool {
        self.0.id == other.0.id
    }
}

impl Eq for Hand {}

impl std::hash::Hash for Hand {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.0.id.hash(state);
    }
}

impl PartialOrd for Hand {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Hand {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.id.cmp(other.0.id)
    }
}

impl fmt::Debug for Hand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Hand({})", self.0.id)
    }
}

impl fmt::Display for Hand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.name)
    }
}

/// A finger of a hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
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
    /// Every finger, thumb first.
    pub const ALL: [Finger; 5] = [
        Finger::Thumb,
        Finger::Index,
        Finger::Middle,
        Finger::Ring,
        Finger::Little,
    ];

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

    /// The finger of a lower-case name.
    pub fn from_name(name: &str) -> Option<Finger> {
        Finger::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// One model joint a column drives: `joint = gain · column + offset` (degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// The model's joint.
    pub joint: &'static str,
    /// Degrees of joint per degree of column (−1 where the model measures the other way).
    pub gain: f64,
    /// Degrees.
    pub offset_deg: f64,
    /// The position actuator that aims this joint, if it has one (a joint without follows
    /// another, e.g. by tendon or equality).
    pub actuator: Option<&'static str>,
}

impl Drive {
    /// The joint's angle (degrees) for a column angle.
    pub fn joint_deg(&self, column_deg: f64) -> f64 {
        // Only a nonzero offset is added, so that a gain of ±1 carries the column exactly.
        if self.offset_deg != 0.0 {
            self.gain * column_deg + self.offset_deg
        } else {
            self.gain * column_deg
        }
    }
}

/// How a column is read back from the model: `scale · (shift + Σ joint angles)` (degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct ReadBack {
    /// The joints summed.
    pub joints: Vec<&'static str>,
    /// The factor.
    pub scale: f64,
    /// Degrees added before scaling.
    pub shift_deg: f64,
}

impl ReadBack {
    /// The column's angle (degrees) from the joints' angles (degrees, in `joints` order).
    pub fn column_deg(&self, joints_deg: impl IntoIterator<Item = f64>) -> f64 {
        let mut it = joints_deg.into_iter();
        let first = it.next().unwrap_or(0.0);
        let sum = it.fold(first, |s, q| s + q);
        let shifted = if self.shift_deg != 0.0 {
            self.shift_deg + sum
        } else {
            sum
        };
        if self.scale != 1.0 {
            self.scale * shifted
        } else {
            shifted
        }
    }
}

/// One dataset column (an actuated axis for the iCub, a joint for the Shadow hand).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The column name in dataset files.
    pub name: &'static str,
    /// The fingers this column moves (several for coupled iCub axes).
    pub fingers: &'static [Finger],
    /// Lower limit in degrees.
    pub min_deg: f64,
    /// Upper limit in degrees.
    pub max_deg: f64,
    /// What the column does, in a few words.
    pub description: &'static str,
    /// Whether the hand closes when the angle grows (abduction and rotation columns do not):
    /// the squeeze that holds a grasp aims flexion columns further.
    pub flexion: bool,
    /// The open pre-shape's fraction of the closed pre-shape for this column.
    pub open: f64,
    /// The model joints it drives.
    pub drives: Vec<Drive>,
    /// How it is read back from the model.
    pub read: ReadBack,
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

/// A linear band the model keeps some columns in (a coupling tendon with slack): the length
/// `Σ coef · column` (columns in radians) stays within ±`slack`.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// (column index, coefficient).
    pub terms: Vec<(usize, f64)>,
    /// Half-width of the band.
    pub slack: f64,
}

/// The unit of angles in the scene's MJCF.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngleUnit {
    /// `<compiler angle="degree">`.
    Degree,
    /// `<compiler angle="radian">`.
    Radian,
}

impl AngleUnit {
    /// The compiler attribute's value.
    pub fn name(self) -> &'static str {
        match self {
            AngleUnit::Degree => "degree",
            AngleUnit::Radian => "radian",
        }
    }
}

/// Where a model file goes in the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartPlace {
    /// Its `<mujoco>` element's children go at the scene's top level (defaults, tendons,
    /// actuators, contact pairs; a `<visual>` is dropped, the scene's own wins).
    Top,
    /// Its children go inside the scene's `<asset>`.
    Asset,
    /// Its children go inside the scene's `<worldbody>`.
    Worldbody,
    /// A whole model: its `<asset>` and `<worldbody>` go there, the rest at the top level
    /// (its `<compiler>`, `<option>`, `<size>` and `<visual>` are the scene's own).
    Model,
}

/// A model file of a hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The file.
    pub file: PathBuf,
    /// Where it goes.
    pub place: PartPlace,
    /// The SHA-256 (hex) of the published file, when the hand file pins it: a file that differs
    /// is still used, with a note ([`crate::mjcf::take_model_notes`]).
    pub sha256: Option<String>,
}

/// A camera of the scene, in the palm frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Its name (`front` faces the palm).
    pub name: &'static str,
    /// Position relative to the palm (metres).
    pub pos: [f64; 3],
    /// MJCF `xyaxes`.
    pub xyaxes: [f64; 6],
}

/// A model joint no column drives, held still.
#[derive(Debug, Clone, PartialEq)]
pub struct Held {
    /// The joint.
    pub joint: &'static str,
    /// The actuator that holds it at 0, if it has one.
    pub actuator: Option<&'static str>,
}

/// The simulated model of a hand and how the scene mounts it.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The folder the parts, meshes and textures are read from.
    pub root: PathBuf,
    /// The angle unit of the files.
    pub angle: AngleUnit,
    /// Mesh folder (absolute), if the model has meshes.
    pub meshdir: Option<PathBuf>,
    /// Texture folder (absolute).
    pub texturedir: Option<PathBuf>,
    /// The files, in scene order.
    pub parts: Vec<Part>,
    /// The body the hand hangs from (its pose is replaced by the scene's).
    pub mount: &'static str,
    /// The mount's orientation in the scene (w x y z), so that the palm faces −y; none keeps
    /// the model's axes.
    pub mount_quat: Option<[f64; 4]>,
    /// The body whose origin is the palm frame's, checked to sit at [`Model::palm`].
    pub palm_body: Option<&'static str>,
    /// Materials recoloured in the scene (name, rgba).
    pub materials: Vec<(&'static str, [f64; 4])>,
    /// The palm frame's position in the mount body (metres).
    pub palm_in_mount: [f64; 3],
    /// Where the scene puts the palm (world frame, metres; not rotated).
    pub palm: [f64; 3],
    /// Gravity along the palm, across the fingers (m/s²).
    pub sideways_gravity: [f64; 3],
    /// Joints held at 0.
    pub held: Vec<Held>,
    /// MJCF attributes the object's geom carries (its contact softness).
    pub object_contact: &'static str,
    /// The cameras.
    pub cameras: Vec<Camera>,
}

/// A hand: its name, its dataset columns in order and its simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct HandSpec {
    /// Short name, the hand file's name (`icub`).
    pub id: &'static str,
    /// Display name (`iCub`, `Shadow`).
    pub name: &'static str,
    /// The dataset columns, in order.
    pub joints: &'static [Joint],
    /// How the columns drive the physical joints (couplings), in a sentence or two.
    pub coupling_note: &'static str,
    /// The simulated model of the hand, where it comes from.
    pub model: &'static str,
    /// The model's licence.
    pub licence: &'static str,
    /// The hand file it was read from.
    pub file: PathBuf,
    /// Whether that file ships with the workbench.
    pub bundled: bool,
    /// The simulated model.
    pub sim: Model,
    /// Body-name prefixes of each finger (for counting finger contacts).
    pub contacts: Vec<(Finger, Vec<&'static str>)>,
    /// Size factor of the object set for the hand.
    pub object_scale: f64,
    /// Where objects are placed, in the palm frame (metres).
    pub object_centre: [f64; 3],
    /// Bands the model keeps columns in.
    pub bands: Vec<Band>,
    /// The closed pre-shape of each grasp type (index: id − 1), per column the fraction of
    /// its range.
    pub preshapes: Vec<Vec<f64>>,
    /// The hand file's line of each field (`column[2].joints`, `model.parts`), for errors
    /// found later against the compiled model.
    pub lines: BTreeMap<String, usize>,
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

    /// The line of a field in the hand file (1 when unknown).
    pub fn line_of(&self, field: &str) -> usize {
        self.lines.get(field).copied().unwrap_or(1)
    }

    /// A posture on the model: the columns fitted into their ranges and the model's bands,
    /// each driven joint's angle (radians) and every held joint at 0.
    pub fn to_model(&self, degrees: &[f64]) -> Result<Mapped, String> {
        if degrees.len() != self.dof() {
            return Err(format!(
                "{} angles given, the {} hand has {}",
                degrees.len(),
                self.name,
                self.dof()
            ));
        }
        let fitted = self.fit(degrees);
        let moved = (degrees
            .iter()
            .zip(&fitted)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / degrees.len() as f64)
            .sqrt();
        let mut joints = Vec::new();
        for (j, v) in self.joints.iter().zip(&fitted) {
            for d in &j.drives {
                joints.push((d.joint, d.joint_deg(*v).to_radians()));
            }
        }
        joints.extend(self.sim.held.iter().map(|h| (h.joint, 0.0)));
        Ok(Mapped {
            joints,
            fitted,
            moved_rms_deg: moved,
        })
    }

    /// The columns clamped into their ranges, then moved onto every band they leave (and
    /// clamped again).
    pub fn fit(&self, degrees: &[f64]) -> Vec<f64> {
        let mut fitted: Vec<f64> = degrees
            .iter()
            .zip(self.joints)
            .map(|(v, j)| v.clamp(j.min_deg, j.max_deg))
            .collect();
        for band in &self.bands {
            let moved = band.project(&fitted);
            for (&(c, _), v) in band.terms.iter().zip(moved) {
                fitted[c] = v.clamp(self.joints[c].min_deg, self.joints[c].max_deg);
            }
        }
        fitted
    }

    /// How far a posture (degrees) lies off the model's bands: the largest distance (degrees)
    /// any band moves its columns; 0 when every band holds.
    pub fn band_offset_deg(&self, degrees: &[f64]) -> f64 {
        self.bands
            .iter()
            .filter(|b| b.terms.iter().all(|&(c, _)| c < degrees.len()))
            .map(|b| {
                b.project(degrees)
                    .iter()
                    .zip(&b.terms)
                    .map(|(v, &(c, _))| (v - degrees[c]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
    }

    /// The columns (degrees) of model joint angles given by name (degrees), clamped to the
    /// columns' ranges; the inverse of [`HandSpec::to_model`] for postures that fit.
    pub fn from_model(&self, joint_deg: impl Fn(&str) -> Option<f64>) -> Result<Vec<f64>, String> {
        self.joints
            .iter()
            .map(|j| {
                let angles = j
                    .read
                    .joints
                    .iter()
                    .map(|n| joint_deg(n).ok_or_else(|| format!("the model has no joint '{n}'")))
                    .collect::<Result<Vec<f64>, String>>()?;
                Ok(j.read.column_deg(angles).clamp(j.min_deg, j.max_deg))
            })
            .collect()
    }
}

impl Band {
    /// The band's columns of `degrees` moved onto the band (least squares): unchanged inside
    /// the slack, else straight onto the nearer edge. In `terms` order.
    pub fn project(&self, degrees: &[f64]) -> Vec<f64> {
        let x: Vec<f64> = self
            .terms
            .iter()
            .map(|&(c, _)| degrees[c].to_radians())
            .collect();
        let mut terms = self.terms.iter().zip(&x);
        let length = match terms.next() {
            Some((&(_, k), v)) => terms.fold(k * v, |s, (&(_, k), v)| s + k * v),
            None => 0.0,
        };
        let excess = length.abs() - self.slack;
        if excess <= 0.0 {
            return self.terms.iter().map(|&(c, _)| degrees[c]).collect();
        }
        let mut coefs = self.terms.iter().map(|&(_, k)| k);
        let first = coefs.next().unwrap_or(0.0);
        let norm2 = coefs.fold(first * first, |s, k| s + k * k);
        let step = excess.copysign(length) / norm2;
        self.terms
            .iter()
            .zip(&x)
            .map(|(&(_, k), v)| (v - step * k).to_degrees())
            .collect()
    }
}

/// A dataset posture on the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Mapped {
    /// (model joint, radians) for every driven and held joint.
    pub joints: Vec<(&'static str, f64)>,
    /// The columns as fitted (degrees).
    pub fitted: Vec<f64>,
    /// RMS change from the dataset posture (degrees): range clamps and bands.
    pub moved_rms_deg: f64,
}
