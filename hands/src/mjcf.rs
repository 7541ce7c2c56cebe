//! The MJCF scene of a hand: the model files its hand file names, mounted so that the palm
//! frame sits at the hand file's palm position with the world's axes, with the workbench's
//! lights, cameras (`front` facing the palm, `side`), floor and, for grasps, an object. And
//! [`check_model`]: a hand file checked against its compiled model.
//!
//! Contact choices, made so that grasps hold without jitter: `impratio 10` with elliptic
//! cones for less slip; the hands' geoms carry MuJoCo Menagerie's hand contact softness
//! (`solref 0.005 1`, `solimp 0.5 0.99 0.0001`), in the model's defaults or, for a model left
//! as published, on the object ([`crate::spec::Model::object_contact`]); objects have
//! `condim 4` (torsional friction) and friction (1, 0.02, 0.002).

use std::collections::{BTreeMap, HashSet};
use std::sync::Mutex;

use mujoco_rs::prelude::MjModel;
use mujoco_rs::wrappers::mj_model::{MjtJoint, MjtObjBase};

use crate::error::SimError;
use crate::handfile::HandFileError;
use crate::spec::{Hand, HandSpec, PartPlace};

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

/// The floor's checker colours: warm sand, so that no hand's colour (the iCub's grey-blue,
/// the Shadow hand's white) appears on it ([`crate::render::is_hand_colour`]).
pub const FLOOR_RGB: (&str, &str) = ("0.80 0.73 0.60", "0.70 0.63 0.50");

/// Largest frame the scenes allow (MuJoCo's offscreen buffer size).
pub const MAX_FRAME: (u32, u32) = (1920, 1440);

/// The scene's lights, relative to the palm (metres): a key light casting shadows and a fill.
const KEY_LIGHT: [f64; 3] = [0.3, -0.5, 0.74];
const FILL_LIGHT: [f64; 3] = [-0.4, -0.3, 0.54];

/// The scene of a hand holding nothing (gravity on).
pub fn scene(hand: Hand, quality: Quality) -> Result<String, SimError> {
    checked(hand)?;
    build(hand.spec(), quality, None).map_err(load_error)
}

/// The scene of a hand with a free object body `object` (MJCF `<body>` text), placed in the
/// world body. Gravity is off: the grasp tests apply the object's weight as an external force
/// in chosen directions. The object's angles are in the scene's unit
/// ([`crate::spec::Model::angle`]).
pub fn scene_with_object(hand: Hand, quality: Quality, object: &str) -> Result<String, SimError> {
    checked(hand)?;
    build(hand.spec(), quality, Some(object)).map_err(load_error)
}

/// A hand file's error as a load error of its scene.
fn load_error(e: HandFileError) -> SimError {
    SimError::Load(e.to_string())
}

/// [`check_model`] once per hand and process.
fn checked(hand: Hand) -> Result<(), SimError> {
    static DONE: Mutex<BTreeMap<&'static str, Result<(), HandFileError>>> =
        Mutex::new(BTreeMap::new());
    let mut done = DONE
        .lock()
        .map_err(|_| SimError::Load("hand checks poisoned".into()))?;
    done.entry(hand.id())
        .or_insert_with(|| check_model(hand.spec()))
        .clone()
        .map_err(load_error)
}

fn file_error(spec: &HandSpec, field: &str, message: String) -> HandFileError {
    HandFileError {
        file: spec.file.clone(),
        line: spec.line_of(field),
        field: field.to_string(),
        message,
    }
}

/// The inside of a document's `<mujoco …>` element.
fn inside_mujoco(text: &str) -> Option<&str> {
    let open = text.find("<mujoco")?;
    let start = open + text[open..].find('>')? + 1;
    let end = text.rfind("</mujoco>")?;
    (start <= end).then(|| &text[start..end])
}

/// Remove every `<tag …/>` and `<tag …>…</tag>` element from `text`; the insides of the
/// removed elements, in order.
fn take_elements(text: &mut String, tag: &str) -> Vec<String> {
    let mut taken = Vec::new();
    let open = format!("<{tag}");
    let close = format!("</{tag}>");
    let mut from = 0;
    while let Some(rel) = text[from..].find(&open) {
        let a = from + rel;
        // `<tag` must end the name (`<asset>` is not `<assets>`).
        let next = text[a + open.len()..].chars().next();
        if !matches!(next, Some('>' | ' ' | '/' | '\n' | '\t' | '\r')) {
            from = a + open.len();
            continue;
        }
        let Some(gt) = text[a..].find('>') else { break };
        let tag_end = a + gt + 1;
        if text[..tag_end].ends_with("/>") {
            text.replace_range(a..tag_end, "");
            from = a;
            continue;
        }
        let Some(c) = text[tag_end..].find(&close) else {
            break;
        };
        let end = tag_end + c + close.len();
        taken.push(text[tag_end..tag_end + c].to_string());
        text.replace_range(a..end, "");
        from = a;
    }
    taken
}

/// The mount body's start tag with its pose replaced by `pos` and `quat` (none: the
/// model's own orientation dropped, the world's axes).
fn remount(text: &str, body: &str, pos: [f64; 3], quat: Option<[f64; 4]>) -> Option<String> {
    let name = format!("name=\"{body}\"");
    let mut from = 0;
    while let Some(rel) = text[from..].find("<body") {
        let a = from + rel;
        let end = a + text[a..].find('>')?;
        let tag = &text[a..end];
        if tag.contains(&name) {
            let self_closing = tag.ends_with('/');
            let mut attrs = String::new();
            let mut rest = tag["<body".len()..].trim_end_matches('/');
            while let Some(eq) = rest.find("=\"") {
                let key = rest[..eq].trim();
                let after = &rest[eq + 2..];
                let q = after.find('"')?;
                let value = &after[..q];
                if !matches!(
                    key,
                    "pos" | "quat" | "euler" | "axisangle" | "xyaxes" | "zaxis"
                ) {
                    attrs.push_str(&format!(" {key}=\"{value}\""));
                }
                rest = &after[q + 1..];
            }
            let quat = quat.map_or(String::new(), |q| {
                format!(" quat=\"{} {} {} {}\"", q[0], q[1], q[2], q[3])
            });
            let new = format!(
                "<body{attrs} pos=\"{} {} {}\"{quat}{}",
                pos[0],
                pos[1],
                pos[2],
                if self_closing { "/" } else { "" }
            );
            return Some(format!("{}{}{}", &text[..a], new, &text[end..]));
        }
        from = end;
    }
    None
}

/// The `<material name="…">` element of `text` with its rgba set.
fn recolour(text: &str, name: &str, rgba: [f64; 4]) -> Option<String> {
    let a = text.find(&format!("<material name=\"{name}\""))?;
    let end = a + text[a..].find('>')?;
    let tag = &text[a..end];
    let colour = format!("rgba=\"{} {} {} {}\"", rgba[0], rgba[1], rgba[2], rgba[3]);
    let new = match tag.find("rgba=\"") {
        Some(r) => {
            let close = r + 6 + tag[r + 6..].find('"')?;
            format!("{}{colour}{}", &tag[..r], &tag[close + 1..])
        }
        None => format!(
            "{} {colour}{}",
            tag.trim_end_matches('/'),
            if tag.ends_with('/') { "/" } else { "" }
        ),
    };
    Some(format!("{}{new}{}", &text[..a], &text[end..]))
}

/// Notes about the models in use not yet taken, and every note ever made (each is made once).
fn model_notes() -> &'static std::sync::Mutex<(Vec<String>, std::collections::BTreeSet<String>)> {
    static NOTES: std::sync::OnceLock<
        std::sync::Mutex<(Vec<String>, std::collections::BTreeSet<String>)>,
    > = std::sync::OnceLock::new();
    NOTES.get_or_init(Default::default)
}

/// The notes about the models in use since the last call, each said once per process: a model
/// file that is not the published one it pins (a hand file's `sha256`), so that results of a
/// changed model (another joint range, a gain, a moved mount) never pass as the published
/// model's. The program shows them (the CLI on stderr, the workbench in its status line).
pub fn take_model_notes() -> Vec<String> {
    model_notes()
        .lock()
        .map(|mut n| std::mem::take(&mut n.0))
        .unwrap_or_default()
}

/// Note `file` (read as `text`) when its SHA-256 is not `pin`.
fn check_published(spec: &HandSpec, file: &std::path::Path, text: &str, pin: &str) {
    use sha2::Digest as _;
    let found: String = sha2::Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    if found == pin {
        return;
    }
    let note = format!(
        "the {} hand's model file {} is not the published one (SHA-256 {}… expected, found {}…): \
         the results are of a changed model; to restore it, remove its folder and run scripts/setup",
        spec.name,
        file.display(),
        &pin[..12],
        &found[..12]
    );
    if let Ok(mut n) = model_notes().lock() {
        if n.1.insert(note.clone()) {
            n.0.push(note);
        }
    }
}

/// The scene's MJCF text.
fn build(spec: &HandSpec, quality: Quality, object: Option<&str>) -> Result<String, HandFileError> {
    let m = &spec.sim;
    m.root.canonicalize().map_err(|e| {
        file_error(
            spec,
            "model.root",
            format!(
                "{}: {e}; {}",
                m.root.display(),
                crate::home::home().setup_hint()
            ),
        )
    })?;
    let (mut top, mut asset, mut body) = (String::new(), String::new(), String::new());
    for part in &m.parts {
        let text = std::fs::read_to_string(&part.file).map_err(|e| {
            file_error(
                spec,
                "model.parts",
                format!(
                    "{}: {e}; {}",
                    part.file.display(),
                    crate::home::home().setup_hint()
                ),
            )
        })?;
        if let Some(pin) = &part.sha256 {
            check_published(spec, &part.file, &text, pin);
        }
        let inner = inside_mujoco(&text).ok_or_else(|| {
            file_error(
                spec,
                "model.parts",
                format!("{}: no <mujoco> element", part.file.display()),
            )
        })?;
        let mut inner = inner.to_string();
        // The scene's own <visual> wins (one per document: frame size and quality are ours).
        take_elements(&mut inner, "visual");
        match part.place {
            PartPlace::Top => top.push_str(&inner),
            PartPlace::Asset => asset.push_str(&inner),
            PartPlace::Worldbody => body.push_str(&inner),
            PartPlace::Model => {
                for tag in ["compiler", "option"] {
                    take_elements(&mut inner, tag);
                }
                for a in take_elements(&mut inner, "asset") {
                    asset.push_str(&a);
                }
                for w in take_elements(&mut inner, "worldbody") {
                    body.push_str(&w);
                }
                top.push_str(&inner);
            }
        }
    }
    let palm = m.palm;
    let mount = [
        palm[0] - m.palm_in_mount[0],
        palm[1] - m.palm_in_mount[1],
        palm[2] - m.palm_in_mount[2],
    ];
    let body = remount(&body, m.mount, mount, m.mount_quat).ok_or_else(|| {
        file_error(
            spec,
            "model.mount",
            format!(
                "the model has no body named '{}' to mount the hand by",
                m.mount
            ),
        )
    })?;
    for (name, rgba) in &m.materials {
        asset = recolour(&asset, name, *rgba).ok_or_else(|| {
            file_error(
                spec,
                "model.materials",
                format!("the model has no material '{name}' to recolour"),
            )
        })?;
    }
    let dir = |d: &Option<std::path::PathBuf>, attr: &str| {
        d.as_ref().map_or(String::new(), |d| {
            let d = d.canonicalize().unwrap_or_else(|_| d.clone());
            format!(r#" {attr}="{}""#, d.display())
        })
    };
    let (shadow, samples) = quality.visual();
    let gravity = if object.is_some() {
        "0 0 0"
    } else {
        "0 0 -9.81"
    };
    let near = |rel: [f64; 3]| {
        format!(
            "{} {} {}",
            palm[0] + rel[0],
            palm[1] + rel[1],
            palm[2] + rel[2]
        )
    };
    let cameras: String = m
        .cameras
        .iter()
        .map(|c| {
            let xy: Vec<String> = c.xyaxes.iter().map(|v| v.to_string()).collect();
            format!(
                "    <camera name=\"{}\" pos=\"{}\" xyaxes=\"{}\"/>\n",
                c.name,
                near(c.pos),
                xy.join(" ")
            )
        })
        .collect();
    Ok(format!(
        r#"<mujoco model="{id}_hand">
  <compiler angle="{angle}" autolimits="true"{meshdir}{texturedir}/>
  <option timestep="0.002" gravity="{gravity}" impratio="10" cone="elliptic"/>
  <visual>
    <global offwidth="{w}" offheight="{h}"/>
    <quality shadowsize="{shadow}" offsamples="{samples}"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
{top}
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="{rgb1}" rgb2="{rgb2}" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
{asset}
  </asset>
  <worldbody>
    <light name="key" pos="{key}" dir="-0.3 0.5 -0.8" diffuse="0.8 0.8 0.8" castshadow="true"/>
    <light name="fill" pos="{fill}" dir="0.4 0.3 -0.6" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" type="plane" size="1 1 0.05" material="floor" contype="2" conaffinity="2"/>
{cameras}{body}
{object}
  </worldbody>
</mujoco>
"#,
        id = spec.id,
        angle = m.angle.name(),
        meshdir = dir(&m.meshdir, "meshdir"),
        texturedir = dir(&m.texturedir, "texturedir"),
        w = MAX_FRAME.0,
        h = MAX_FRAME.1,
        rgb1 = FLOOR_RGB.0,
        rgb2 = FLOOR_RGB.1,
        key = near(KEY_LIGHT),
        fill = near(FILL_LIGHT),
        object = object.unwrap_or(""),
    ))
}

/// Check a hand file against its compiled model: the files compile (meshes readable), every
/// column's joints, read-back joints and actuator exist, each column's range maps inside its
/// joints' ranges (to 0.1°), every held joint exists, every hinge or slide joint of the model
/// is driven by a column or held, and every finger's contact prefix names a body.
pub fn check_model(spec: &HandSpec) -> Result<(), HandFileError> {
    let xml = build(spec, Quality::Fast, None)?;
    // A missing folder is named before MuJoCo runs: its message is cut at a fixed length, so
    // on a long path it may end before the file name that would tell a mesh from a model.
    for (field, what, dir) in [
        ("model.meshdir", "mesh", &spec.sim.meshdir),
        ("model.texturedir", "texture", &spec.sim.texturedir),
    ] {
        if let Some(dir) = dir.as_ref().filter(|d| !d.is_dir()) {
            return Err(file_error(
                spec,
                field,
                format!(
                    "the {what} folder {} is not a readable folder; {}",
                    dir.display(),
                    crate::home::home().setup_hint()
                ),
            ));
        }
    }
    let model = MjModel::from_xml_string(&xml).map_err(|e| {
        let msg = e.to_string();
        let lower = msg.to_ascii_lowercase();
        let about_mesh = [".stl", ".obj", ".msh", "mesh"]
            .iter()
            .any(|w| lower.contains(w))
            || spec
                .sim
                .meshdir
                .as_ref()
                .is_some_and(|d| msg.contains(&d.display().to_string()));
        let field = if about_mesh && spec.sim.meshdir.is_some() {
            "model.meshdir"
        } else {
            "model.parts"
        };
        let what = if field == "model.meshdir" {
            "MuJoCo cannot read a mesh of the model"
        } else {
            "MuJoCo cannot compile the model"
        };
        file_error(spec, field, format!("{what}: {msg}"))
    })?;
    let joint = |name: &str| model.name_to_id(MjtObjBase::mjOBJ_JOINT, name);
    let mut covered: HashSet<&str> = HashSet::new();
    for (k, j) in spec.joints.iter().enumerate() {
        let field = |f: &str| format!("column[{k}].{f}");
        for d in &j.drives {
            let Some(id) = joint(d.joint) else {
                return Err(file_error(
                    spec,
                    &field("joints"),
                    format!("column '{}': the model has no joint '{}'", j.name, d.joint),
                ));
            };
            covered.insert(d.joint);
            let kind = model.jnt_type()[id];
            if !matches!(kind, MjtJoint::mjJNT_HINGE | MjtJoint::mjJNT_SLIDE) {
                return Err(file_error(
                    spec,
                    &field("joints"),
                    format!(
                        "column '{}': joint '{}' is not a hinge or slide",
                        j.name, d.joint
                    ),
                ));
            }
            if model.jnt_limited()[id] {
                let r = model.jnt_range()[id];
                let (lo, hi) = if kind == MjtJoint::mjJNT_HINGE {
                    (r[0].to_degrees(), r[1].to_degrees())
                } else {
                    (r[0], r[1])
                };
                let (a, b) = (d.joint_deg(j.min_deg), d.joint_deg(j.max_deg));
                let (a, b) = (a.min(b), a.max(b));
                if a < lo - 0.1 || b > hi + 0.1 {
                    return Err(file_error(
                        spec,
                        &field("range"),
                        format!(
                            "column '{}' {}..{}° drives joint '{}' over {a:.1}..{b:.1}°, outside \
                             the model's range {lo:.1}..{hi:.1}°",
                            j.name, j.min_deg, j.max_deg, d.joint
                        ),
                    ));
                }
            }
        }
        for r in &j.read.joints {
            if joint(r).is_none() {
                return Err(file_error(
                    spec,
                    &field("read"),
                    format!("column '{}': the model has no joint '{r}' to read", j.name),
                ));
            }
        }
        for a in j.drives.iter().filter_map(|d| d.actuator) {
            if model.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, a).is_none() {
                return Err(file_error(
                    spec,
                    &field("joints"),
                    format!("column '{}': the model has no actuator '{a}'", j.name),
                ));
            }
        }
    }
    // The palm sits where the file says (a model whose bodies moved would put every object
    // and camera beside the hand).
    if let Some(b) = spec.sim.palm_body {
        let Some(id) = model.name_to_id(MjtObjBase::mjOBJ_BODY, b) else {
            return Err(file_error(
                spec,
                "model.palm_body",
                format!("the model has no body '{b}'"),
            ));
        };
        let mut data = mujoco_rs::prelude::MjData::new(&model);
        data.forward();
        let at = data.xpos()[id];
        let want = spec.sim.palm;
        let off = (0..3)
            .map(|i| (at[i] - want[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        if off > 0.001 {
            return Err(file_error(
                spec,
                "model.palm_body",
                format!(
                    "body '{b}' is at ({:.4}, {:.4}, {:.4}) in the scene, {:.1} mm from the palm \
                     position ({}, {}, {}): palm_in_mount does not match the model",
                    at[0],
                    at[1],
                    at[2],
                    off * 1000.0,
                    want[0],
                    want[1],
                    want[2]
                ),
            ));
        }
    }
    for (k, h) in spec.sim.held.iter().enumerate() {
        let field = format!("model.held[{k}]");
        if joint(h.joint).is_none() {
            return Err(file_error(
                spec,
                &field,
                format!("the model has no joint '{}' to hold", h.joint),
            ));
        }
        covered.insert(h.joint);
        if let Some(a) = h.actuator {
            if model.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, a).is_none() {
                return Err(file_error(
                    spec,
                    &field,
                    format!("the model has no actuator '{a}'"),
                ));
            }
        }
    }
    for id in 0..model.ffi().njnt as usize {
        if !matches!(
            model.jnt_type()[id],
            MjtJoint::mjJNT_HINGE | MjtJoint::mjJNT_SLIDE
        ) {
            continue;
        }
        let name = model.id_to_name(MjtObjBase::mjOBJ_JOINT, id).unwrap_or("");
        if !covered.contains(name) {
            return Err(file_error(
                spec,
                "model",
                format!(
                    "the model's joint '{name}' is missing from the hand file: no column drives \
                     it and model.held does not hold it"
                ),
            ));
        }
    }
    let bodies: Vec<String> = (0..model.ffi().nbody as usize)
        .filter_map(|b| model.id_to_name(MjtObjBase::mjOBJ_BODY, b))
        .map(|n| n.to_ascii_lowercase())
        .collect();
    for (finger, prefixes) in &spec.contacts {
        for p in prefixes {
            let p = p.to_ascii_lowercase();
            if !bodies.iter().any(|b| b.starts_with(&p)) {
                return Err(file_error(
                    spec,
                    "contacts",
                    format!("{}: no body of the model starts with '{p}'", finger.name()),
                ));
            }
        }
    }
    Ok(())
}
