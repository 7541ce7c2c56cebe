//! Hand files: a hand described in TOML (docs/hands.md, "Hand files"), read into a
//! [`HandSpec`]. The one place that knows what a hand file holds.
//!
//! Every error names the file, the line and the field. What can only be checked against the
//! compiled model (joint and actuator names, ranges, meshes) is checked by
//! [`crate::mjcf::check_model`].

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::catalogue::GRASP_TYPES;
use crate::spec::{
    AngleUnit, Band, Camera, Drive, Finger, HandSpec, Held, Joint, Model, Part, PartPlace, ReadBack,
};

/// A problem with a hand file: where, which field, what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HandFileError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// The field (`column[2].range`), or empty for the file as a whole.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for HandFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: ", self.file.display(), self.line)?;
        if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for HandFileError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHand {
    name: Spanned<String>,
    licence: String,
    source: String,
    coupling: String,
    #[serde(default = "default_open")]
    open: f64,
    model: Spanned<RawModel>,
    contacts: Spanned<BTreeMap<String, Vec<String>>>,
    objects: Spanned<RawObjects>,
    #[serde(default)]
    band: Vec<Spanned<RawBand>>,
    column: Vec<Spanned<RawColumn>>,
    grasps: Spanned<BTreeMap<String, Spanned<Vec<f64>>>>,
}

fn default_open() -> f64 {
    0.1
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    root: Spanned<String>,
    #[serde(default)]
    root_env: Option<String>,
    angle: Spanned<String>,
    #[serde(default)]
    meshdir: Option<Spanned<String>>,
    #[serde(default)]
    texturedir: Option<Spanned<String>>,
    parts: Spanned<Vec<RawPart>>,
    mount: Spanned<String>,
    #[serde(default)]
    mount_quat: Option<[f64; 4]>,
    #[serde(default)]
    palm_body: Option<Spanned<String>>,
    #[serde(default)]
    materials: BTreeMap<String, [f64; 4]>,
    palm_in_mount: [f64; 3],
    palm: [f64; 3],
    sideways_gravity: [f64; 3],
    #[serde(default)]
    held: Vec<Spanned<RawHeld>>,
    #[serde(default)]
    object_contact: String,
    cameras: Spanned<Vec<RawCamera>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPart {
    file: String,
    into: String,
    #[serde(default)]
    sha256: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeld {
    joint: String,
    #[serde(default)]
    actuator: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    name: String,
    pos: [f64; 3],
    xyaxes: [f64; 6],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObjects {
    scale: f64,
    centre: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBand {
    columns: Vec<String>,
    coef: Vec<f64>,
    slack: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawColumn {
    name: Spanned<String>,
    fingers: Spanned<Vec<String>>,
    range: Spanned<[f64; 2]>,
    #[serde(default = "yes")]
    flexion: bool,
    #[serde(default)]
    open: Option<Spanned<f64>>,
    description: String,
    joints: Spanned<Vec<RawDrive>>,
    #[serde(default)]
    actuator: Option<String>,
    #[serde(default)]
    read: Option<Spanned<RawRead>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDrive {
    joint: String,
    #[serde(default)]
    actuator: Option<String>,
    #[serde(default = "one")]
    gain: f64,
    #[serde(default)]
    offset: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRead {
    joints: Vec<String>,
    #[serde(default = "one")]
    scale: f64,
    #[serde(default)]
    shift: f64,
}

/// Where `deps:` model roots start: the home's runtime folder (the checkout's `.deps`, which
/// `scripts/setup` fills, or an install's `deps`; see [`crate::home`]).
pub fn deps_dir() -> PathBuf {
    crate::home::home().deps()
}

/// The folder of the hand files that ship with the workbench.
pub fn bundled_dir() -> PathBuf {
    crate::home::home().hand_files()
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

/// The grasp type's key in a hand file's `[grasps]` (`palmar-pinch`).
pub fn grasp_key(name: &str) -> String {
    name.to_ascii_lowercase().replace(' ', "-")
}

/// Read a hand file from disk; its id is the file name without `.toml`.
pub fn read(path: &Path) -> Result<HandSpec, HandFileError> {
    let text = std::fs::read_to_string(path).map_err(|e| HandFileError {
        file: path.to_path_buf(),
        line: 1,
        field: String::new(),
        message: format!("cannot read the hand file: {e}"),
    })?;
    parse(path, &text, false)
}

/// Parse a hand file's text. `path` names it in errors, gives the hand its id (the file
/// stem) and the folder its relative model paths start at.
pub fn parse(path: &Path, text: &str, bundled: bool) -> Result<HandSpec, HandFileError> {
    // A span's line: the newlines before it, found once (every field asks).
    let newlines: Vec<usize> = text.match_indices('\n').map(|(k, _)| k).collect();
    let at = |span: std::ops::Range<usize>| newlines.partition_point(|&k| k < span.start) + 1;
    let err = |line: usize, field: &str, message: String| HandFileError {
        file: path.to_path_buf(),
        line,
        field: field.to_string(),
        message,
    };
    let raw: RawHand = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, at);
        err(line, "", e.message().trim().to_string())
    })?;
    let id = path
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        })
        .ok_or_else(|| {
            err(
                1,
                "",
                "the file name must be the hand's id: letters, digits, '-' or '_', then .toml"
                    .into(),
            )
        })?
        .to_ascii_lowercase();
    let mut lines = BTreeMap::new();

    // The model.
    let model_line = at(raw.model.span());
    let m = raw.model.into_inner();
    let here = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let env_root = m
        .root_env
        .as_deref()
        .and_then(std::env::var_os)
        .filter(|v| !v.is_empty())
        .map(PathBuf::from);
    let root = match env_root {
        Some(r) => r,
        None => match m.root.get_ref().strip_prefix("deps:") {
            Some(rest) => deps_dir().join(rest),
            None => here.join(m.root.get_ref()),
        },
    };
    lines.insert("model.root".to_string(), at(m.root.span()));
    let angle = match m.angle.get_ref().as_str() {
        "degree" => AngleUnit::Degree,
        "radian" => AngleUnit::Radian,
        other => {
            return Err(err(
                at(m.angle.span()),
                "model.angle",
                format!("'{other}': expected \"degree\" or \"radian\""),
            ))
        }
    };
    let dir = |d: &Option<Spanned<String>>, field: &str, lines: &mut BTreeMap<String, usize>| {
        d.as_ref().map(|d| {
            lines.insert(field.to_string(), at(d.span()));
            root.join(d.get_ref())
        })
    };
    let meshdir = dir(&m.meshdir, "model.meshdir", &mut lines);
    let texturedir = dir(&m.texturedir, "model.texturedir", &mut lines);
    let parts_line = at(m.parts.span());
    lines.insert("model.parts".to_string(), parts_line);
    let mut parts = Vec::new();
    for (k, p) in m.parts.get_ref().iter().enumerate() {
        let place = match p.into.as_str() {
            "top" => PartPlace::Top,
            "asset" => PartPlace::Asset,
            "worldbody" => PartPlace::Worldbody,
            "model" => PartPlace::Model,
            other => {
                return Err(err(
                    parts_line,
                    &format!("model.parts[{k}].into"),
                    format!("'{other}': expected top, asset, worldbody or model"),
                ))
            }
        };
        if let Some(h) = &p.sha256 {
            if h.len() != 64
                || !h
                    .bytes()
                    .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
            {
                return Err(err(
                    parts_line,
                    &format!("model.parts[{k}].sha256"),
                    format!("'{h}': expected 64 lowercase hex digits (the file's SHA-256)"),
                ));
            }
        }
        parts.push(Part {
            file: root.join(&p.file),
            place,
            sha256: p.sha256.clone(),
        });
    }
    if parts.is_empty() {
        return Err(err(
            parts_line,
            "model.parts",
            "no model file: expected at least one { file, into }".into(),
        ));
    }
    lines.insert("model.mount".to_string(), at(m.mount.span()));
    if let Some(q) = m.mount_quat {
        let n = (q.iter().map(|v| v * v).sum::<f64>()).sqrt();
        if !(n.is_finite() && n > 0.0) {
            return Err(err(
                at(m.mount.span()),
                "model.mount_quat",
                "expected a nonzero quaternion [w, x, y, z]".into(),
            ));
        }
    }
    if let Some(p) = &m.palm_body {
        lines.insert("model.palm_body".to_string(), at(p.span()));
    }
    let mut held = Vec::new();
    for (k, h) in m.held.iter().enumerate() {
        lines.insert(format!("model.held[{k}]"), at(h.span()));
        let h = h.get_ref();
        held.push(Held {
            joint: leak(h.joint.clone()),
            actuator: h.actuator.clone().map(leak),
        });
    }
    lines.insert("model.cameras".to_string(), at(m.cameras.span()));
    let cameras: Vec<Camera> = m
        .cameras
        .get_ref()
        .iter()
        .map(|c| Camera {
            name: leak(c.name.clone()),
            pos: c.pos,
            xyaxes: c.xyaxes,
        })
        .collect();
    if !cameras.iter().any(|c| c.name == "front") {
        return Err(err(
            at(m.cameras.span()),
            "model.cameras",
            "no camera named \"front\" (the camera that faces the palm, which renders use)".into(),
        ));
    }
    let model = Model {
        root,
        angle,
        meshdir,
        texturedir,
        parts,
        mount: leak(m.mount.into_inner()),
        mount_quat: m.mount_quat,
        palm_body: m.palm_body.map(|p| leak(p.into_inner())),
        materials: m.materials.into_iter().map(|(k, v)| (leak(k), v)).collect(),
        palm_in_mount: m.palm_in_mount,
        palm: m.palm,
        sideways_gravity: m.sideways_gravity,
        held,
        object_contact: leak(m.object_contact),
        cameras,
    };
    lines.insert("model".to_string(), model_line);

    // The columns.
    let mut joints = Vec::new();
    for (k, c) in raw.column.iter().enumerate() {
        let line = at(c.span());
        let c = c.get_ref();
        let field = |f: &str| format!("column[{k}].{f}");
        let name = c.name.get_ref().trim().to_string();
        if name.is_empty() || name.contains(',') {
            return Err(err(
                at(c.name.span()),
                &field("name"),
                format!("'{name}': expected a column name without commas"),
            ));
        }
        if joints.iter().any(|j: &Joint| j.name == name) {
            return Err(err(
                at(c.name.span()),
                &field("name"),
                format!("'{name}' is a column already"),
            ));
        }
        let mut fingers = Vec::new();
        for f in c.fingers.get_ref() {
            fingers.push(Finger::from_name(f).ok_or_else(|| {
                err(
                    at(c.fingers.span()),
                    &field("fingers"),
                    format!("'{f}': expected thumb, index, middle, ring or little"),
                )
            })?);
        }
        if fingers.is_empty() {
            return Err(err(
                at(c.fingers.span()),
                &field("fingers"),
                "no finger: expected the fingers the column moves".into(),
            ));
        }
        let [lo, hi] = *c.range.get_ref();
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(err(
                at(c.range.span()),
                &field("range"),
                format!("[{lo}, {hi}]: expected [min, max] in degrees with min < max"),
            ));
        }
        lines.insert(field("range"), at(c.range.span()));
        lines.insert(field("joints"), at(c.joints.span()));
        lines.insert(field("actuator"), line);
        if c.joints.get_ref().is_empty() {
            return Err(err(
                at(c.joints.span()),
                &field("joints"),
                "no model joint: expected the joints the column drives, [{ joint = \"…\" }]".into(),
            ));
        }
        let mut drives = Vec::new();
        for d in c.joints.get_ref() {
            if d.gain == 0.0 || !d.gain.is_finite() || !d.offset.is_finite() {
                return Err(err(
                    at(c.joints.span()),
                    &field("joints"),
                    format!("joint '{}': expected a finite, nonzero gain", d.joint),
                ));
            }
            drives.push(Drive {
                joint: leak(d.joint.clone()),
                gain: d.gain,
                offset_deg: d.offset,
                actuator: d.actuator.clone().map(leak),
            });
        }
        // A column's own `actuator` is its first joint's.
        if let Some(a) = &c.actuator {
            if drives[0].actuator.is_some() {
                return Err(err(
                    line,
                    &field("actuator"),
                    "given twice: on the column and on its first joint".into(),
                ));
            }
            drives[0].actuator = Some(leak(a.clone()));
        }
        let read = match &c.read {
            Some(r) => {
                lines.insert(field("read"), at(r.span()));
                let r = r.get_ref();
                if r.joints.is_empty() {
                    return Err(err(line, &field("read"), "no joint to read the column from".into()));
                }
                ReadBack {
                    joints: r.joints.iter().cloned().map(leak).collect(),
                    scale: r.scale,
                    shift_deg: r.shift,
                }
            }
            None if drives.len() == 1 => ReadBack {
                joints: vec![drives[0].joint],
                scale: 1.0 / drives[0].gain,
                shift_deg: -drives[0].offset_deg,
            },
            None => {
                return Err(err(
                    line,
                    &field("read"),
                    "the column drives several joints: say how it is read back, read = { joints = [...], scale, shift }".into(),
                ))
            }
        };
        let open = match &c.open {
            Some(o) if !(0.0..=1.0).contains(o.get_ref()) => {
                return Err(err(
                    at(o.span()),
                    &field("open"),
                    format!("{}: expected a fraction in [0, 1]", o.get_ref()),
                ))
            }
            Some(o) => *o.get_ref(),
            None => raw.open,
        };
        joints.push(Joint {
            name: leak(name),
            fingers: Box::leak(fingers.into_boxed_slice()),
            min_deg: lo,
            max_deg: hi,
            description: leak(c.description.clone()),
            flexion: c.flexion,
            open,
            drives,
            read,
        });
    }
    if joints.is_empty() {
        return Err(err(
            1,
            "column",
            "no column: expected [[column]] tables, one per dataset column".into(),
        ));
    }

    // Bands.
    let mut bands = Vec::new();
    for (k, b) in raw.band.iter().enumerate() {
        let line = at(b.span());
        let b = b.get_ref();
        if b.columns.len() != b.coef.len() || b.columns.is_empty() {
            return Err(err(
                line,
                &format!("band[{k}]"),
                "expected as many coef as columns".into(),
            ));
        }
        let mut terms = Vec::new();
        for (c, k2) in b.columns.iter().zip(&b.coef) {
            let i = joints.iter().position(|j| j.name == c).ok_or_else(|| {
                err(
                    line,
                    &format!("band[{k}].columns"),
                    format!("'{c}' is not a column"),
                )
            })?;
            terms.push((i, *k2));
        }
        bands.push(Band {
            terms,
            slack: b.slack,
        });
    }

    // Contacts.
    let contacts_line = at(raw.contacts.span());
    let mut contacts = Vec::new();
    for (finger, prefixes) in raw.contacts.get_ref() {
        let f = Finger::from_name(finger).ok_or_else(|| {
            err(
                contacts_line,
                &format!("contacts.{finger}"),
                "expected thumb, index, middle, ring or little".into(),
            )
        })?;
        contacts.push((f, prefixes.iter().cloned().map(leak).collect()));
    }
    lines.insert("contacts".to_string(), contacts_line);
    if contacts.len() < 2 {
        return Err(err(
            contacts_line,
            "contacts",
            "expected the contact bodies of at least two fingers (a grasp needs two)".into(),
        ));
    }

    // Objects.
    let o = raw.objects.get_ref();
    if !(o.scale > 0.0 && o.scale.is_finite()) {
        return Err(err(
            at(raw.objects.span()),
            "objects.scale",
            format!("{}: expected a positive factor", o.scale),
        ));
    }

    // Pre-shapes: one per grasp type, a fraction per column.
    let grasps_line = at(raw.grasps.span());
    let mut preshapes = Vec::new();
    for g in &GRASP_TYPES {
        let key = grasp_key(g.name);
        let shape = raw.grasps.get_ref().get(&key).ok_or_else(|| {
            err(
                grasps_line,
                &format!("grasps.{key}"),
                format!(
                    "missing: every grasp type needs its closed pre-shape ({} fractions)",
                    joints.len()
                ),
            )
        })?;
        let v = shape.get_ref();
        if v.len() != joints.len() || v.iter().any(|f| !(0.0..=1.0).contains(f)) {
            return Err(err(
                at(shape.span()),
                &format!("grasps.{key}"),
                format!(
                    "expected {} fractions in [0, 1], one per column; got {}",
                    joints.len(),
                    v.len()
                ),
            ));
        }
        preshapes.push(v.clone());
    }
    for (key, shape) in raw.grasps.get_ref() {
        if !GRASP_TYPES.iter().any(|g| grasp_key(g.name) == *key) {
            let known: Vec<String> = GRASP_TYPES.iter().map(|g| grasp_key(g.name)).collect();
            return Err(err(
                at(shape.span()),
                &format!("grasps.{key}"),
                format!("not a grasp type: expected one of {}", known.join(", ")),
            ));
        }
    }

    let name = raw.name.into_inner();
    Ok(HandSpec {
        id: leak(id),
        name: leak(name),
        joints: Box::leak(joints.into_boxed_slice()),
        coupling_note: leak(raw.coupling),
        model: leak(raw.source),
        licence: leak(raw.licence),
        file: path.to_path_buf(),
        bundled,
        sim: model,
        contacts,
        object_scale: o.scale,
        object_centre: o.centre,
        bands,
        preshapes,
        lines,
    })
}

#[cfg(test)]
mod tests;
