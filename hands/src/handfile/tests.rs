//! Hand files: the bundled hands' couplings against known answers, and a broken file refused
//! with its file, line and field.

use std::path::Path;

use super::*;
use crate::mjcf::check_model;
use crate::spec::Hand;

fn icub() -> &'static HandSpec {
    Hand::named("icub").expect("bundled").spec()
}

fn shadow() -> &'static HandSpec {
    Hand::named("shadow").expect("bundled").spec()
}

/// A driven joint's angle (degrees) in a mapped posture.
fn angle(spec: &HandSpec, degrees: &[f64], joint: &str) -> f64 {
    spec.to_model(degrees)
        .expect("maps")
        .joints
        .iter()
        .find(|(n, _)| *n == joint)
        .map(|(_, r)| r.to_degrees())
        .unwrap_or_else(|| panic!("no joint {joint}"))
}

#[test]
fn the_icub_spread_axis_follows_the_mk2_law() {
    // a0 = 0 is the widest spread: index -20, ring and little +20 (docs/hands.md).
    let open = [0.0; 9];
    assert!((angle(icub(), &open, "r_hand_index_0_joint") + 20.0).abs() < 1e-12);
    assert!((angle(icub(), &open, "r_hand_ring_0_joint") - 20.0).abs() < 1e-12);
    assert!((angle(icub(), &open, "r_hand_little_0_joint") - 20.0).abs() < 1e-12);
    let mut closed = [0.0; 9];
    closed[0] = 60.0;
    for name in [
        "r_hand_index_0_joint",
        "r_hand_ring_0_joint",
        "r_hand_little_0_joint",
    ] {
        assert!(angle(icub(), &closed, name).abs() < 1e-12, "{name}");
    }
}

#[test]
fn icub_distal_axes_split_equally_and_pinky_in_thirds_and_read_back() {
    let axes = [30.0, 10.0, 20.0, 100.0, 40.0, 150.0, 50.0, 60.0, 270.0];
    let s = icub();
    assert_eq!(angle(s, &axes, "r_hand_thumb_0_joint"), 10.0);
    assert!(
        (angle(s, &axes, "r_hand_thumb_2_joint") + angle(s, &axes, "r_hand_thumb_3_joint") - 100.0)
            .abs()
            < 1e-9
    );
    assert!((angle(s, &axes, "r_hand_index_2_joint") - 75.0).abs() < 1e-9);
    assert!((angle(s, &axes, "r_hand_middle_3_joint") - 30.0).abs() < 1e-9);
    for name in [
        "r_hand_ring_1_joint",
        "r_hand_ring_2_joint",
        "r_hand_ring_3_joint",
        "r_hand_little_1_joint",
        "r_hand_little_2_joint",
        "r_hand_little_3_joint",
    ] {
        assert!((angle(s, &axes, name) - 90.0).abs() < 1e-9, "{name}");
    }
    // Read back through the file's `read` rules: a0 = 3·(20 + index_0), sums of the splits.
    let mapped = s.to_model(&axes).expect("maps");
    let back = s
        .from_model(|n| {
            mapped
                .joints
                .iter()
                .find(|(j, _)| *j == n)
                .map(|(_, r)| r.to_degrees())
        })
        .expect("reads");
    for (a, b) in axes.iter().zip(&back) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    // middle_0 is driven by no column: it is held at 0.
    let held: Vec<_> = mapped
        .joints
        .iter()
        .filter(|(n, _)| *n == "r_hand_middle_0_joint")
        .collect();
    assert_eq!(held, [&("r_hand_middle_0_joint", 0.0)]);
    assert_eq!(mapped.joints.len(), 20);
}

#[test]
fn the_shadow_tendon_band_projects_onto_its_edge() {
    let s = shadow();
    let (ffj2, ffj1) = (2, 3);
    // Inside the slack (J1 = 1.14·J2, and 5° off it): honoured as given.
    let mut p = vec![0.0; 21];
    p[ffj2] = 40.0;
    p[ffj1] = 50.0;
    assert_eq!(s.fit(&p), p);
    assert_eq!(s.band_offset_deg(&p), 0.0);
    // Far off it: moved onto the band's edge along its normal. Worked by hand: 80°, 20° →
    // 48.7°, 47.4°.
    p[ffj2] = 80.0;
    p[ffj1] = 20.0;
    p[1] = -15.0; // FFJ3 below its range: clamped to 0
    let m = s.to_model(&p).expect("maps");
    let (j2, j1) = (m.fitted[ffj2], m.fitted[ffj1]);
    assert!(
        (j2 - 48.7).abs() < 0.05 && (j1 - 47.4).abs() < 0.05,
        "{j2} {j1}"
    );
    let length = 0.00705 * j1.to_radians() - 0.00805 * j2.to_radians();
    assert!((length + 0.001).abs() < 1e-12, "{length}");
    assert_eq!(m.fitted[1], 0.0);
    let expected = (((80.0 - j2).powi(2) + (20.0 - j1).powi(2) + 225.0) / 21.0f64).sqrt();
    assert!((m.moved_rms_deg - expected).abs() < 1e-9);
    // The thumb's distal joints measure the other way on the model.
    let mut t = vec![0.0; 21];
    t[20] = 30.0;
    assert!((angle(s, &t, "robot0:THJ0") + 30.0).abs() < 1e-9);
    assert!(s.to_model(&[0.0; 9]).is_err());
}

#[test]
fn the_bundled_hands_check_against_their_compiled_models() {
    for hand in Hand::all().into_iter().filter(|h| h.spec().bundled) {
        check_model(hand.spec()).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The bundled Shadow file with one edit, parsed as `broken.toml` beside it.
fn edited(find: &str, replace: &str) -> (String, Result<HandSpec, HandFileError>) {
    let text = std::fs::read_to_string(bundled_dir().join("shadow.toml")).expect("shadow.toml");
    assert!(text.contains(find), "{find}");
    let text = text.replacen(find, replace, 1);
    let spec = parse(&bundled_dir().join("broken.toml"), &text, false);
    (text, spec)
}

fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).unwrap_or_else(|| panic!("{needle}"));
    text[..at].matches('\n').count() + 1
}

/// The error of checking an edited file against its model.
fn model_error(find: &str, replace: &str) -> (String, HandFileError) {
    let (text, spec) = edited(find, replace);
    let spec = spec.unwrap_or_else(|e| panic!("parses: {e}"));
    let e = check_model(&spec).expect_err("refused");
    assert_eq!(e.file, bundled_dir().join("broken.toml"));
    (text, e)
}

#[test]
fn an_unknown_model_joint_is_refused_with_its_line_and_field() {
    let (text, e) = model_error(r#"joint = "robot0:FFJ2" }"#, r#"joint = "robot0:FFJ9" }"#);
    assert_eq!(e.field, "column[1].joints", "{e}");
    assert_eq!(e.line, line_of(&text, "robot0:FFJ9"), "{e}");
    assert!(e.message.contains("no joint 'robot0:FFJ9'"), "{e}");
}

#[test]
fn a_model_joint_missing_from_the_file_is_refused() {
    let (text, e) = model_error(
        r#"  { joint = "robot0:LFJ4", actuator = "robot0:A_LFJ4" },"#,
        "",
    );
    assert_eq!(e.field, "model", "{e}");
    assert_eq!(e.line, line_of(&text, "[model]"), "{e}");
    assert!(e.message.contains("'robot0:LFJ4' is missing"), "{e}");
    // The control: the file as shipped passes (the_bundled_hands_check_...).
}

#[test]
fn a_range_outside_the_models_is_refused() {
    // FFJ3 (the model's FFJ2) turns 0..90°; 0..120 is beyond it.
    let (text, e) = model_error(
        "name = \"FFJ3\"\nfingers = [\"index\"]\nrange = [0.0, 90.0]",
        "name = \"FFJ3\"\nfingers = [\"index\"]\nrange = [0.0, 120.0]",
    );
    assert_eq!(e.field, "column[1].range", "{e}");
    assert_eq!(e.line, line_of(&text, "range = [0.0, 120.0]"), "{e}");
    assert!(
        e.message.contains("outside the model's range 0.0..90.0°"),
        "{e}"
    );
}

#[test]
fn an_unreadable_mesh_is_refused_with_the_mesh_folder_named() {
    let (text, e) = model_error(r#"meshdir = "stls/hand""#, r#"meshdir = "stls/nowhere""#);
    assert_eq!(e.field, "model.meshdir", "{e}");
    assert_eq!(e.line, line_of(&text, "stls/nowhere"), "{e}");
    assert!(e.message.to_ascii_lowercase().contains("mesh"), "{e}");
}

#[test]
fn a_missing_model_file_names_the_parts_field() {
    let (text, e) = model_error(r#"file = "hand/robot.xml""#, r#"file = "hand/robot9.xml""#);
    assert_eq!(e.field, "model.parts", "{e}");
    assert_eq!(e.line, line_of(&text, "parts = ["), "{e}");
    assert!(e.message.contains("robot9.xml"), "{e}");
}

#[test]
fn format_errors_name_the_line_and_field() {
    // A column without its joints: serde's missing field, at the column's table.
    let (text, spec) = edited(
        "description = \"first finger abduction\"\njoints = [{ joint = \"robot0:FFJ3\" }]\n",
        "description = \"first finger abduction\"\n",
    );
    let e = spec.expect_err("refused");
    assert!(e.message.contains("missing field `joints`"), "{e}");
    assert!(e.line >= line_of(&text, "[[column]]"), "{e}");
    // A typo in a field's name: unknown field, with the expected ones.
    let (text, spec) = edited("flexion = false", "flexon = false");
    let e = spec.expect_err("refused");
    assert_eq!(e.line, line_of(&text, "flexon"), "{e}");
    assert!(e.message.contains("unknown field `flexon`"), "{e}");
    // A range the wrong way round, and a pre-shape of the wrong length.
    let (text, spec) = edited("range = [-20.0, 20.0]", "range = [20.0, -20.0]");
    let e = spec.expect_err("refused");
    assert_eq!(
        (e.field.as_str(), e.line),
        ("column[0].range", line_of(&text, "[20.0, -20.0]"))
    );
    let (_, spec) = edited("tip-pinch = [0.5, ", "tip-pinch = [");
    let e = spec.expect_err("refused");
    assert_eq!(e.field, "grasps.tip-pinch", "{e}");
    assert!(e.message.contains("expected 21 fractions"), "{e}");
    assert!(e
        .to_string()
        .starts_with(&format!("{}:", Path::new(&e.file).display())));
}

/// Every refusal of the format, each with its field and the words that say what was expected
/// (an edit of the bundled Shadow file per case).
#[test]
fn every_format_refusal_names_its_field_and_what_was_expected() {
    let cases: [(&str, &str, &str, &str); 22] = [
        (r#"angle = "radian""#, r#"angle = "gradian""#, "model.angle", r#"expected "degree" or "radian""#),
        (r#"sha256 = "d23af9f9"#, r#"sha256 = "D23AF9F9"#, "model.parts[2].sha256", "expected 64 lowercase hex digits"),
        (r#"into = "worldbody""#, r#"into = "body""#, "model.parts[2].into", "expected top, asset, worldbody or model"),
        (r#"{ name = "front","#, r#"{ name = "back","#, "model.cameras", r#"no camera named "front""#),
        ("mount = \"robot0:hand mount\"\n", "mount = \"robot0:hand mount\"\nmount_quat = [0.0, 0.0, 0.0, 0.0]\n", "model.mount_quat", "expected a nonzero quaternion"),
        (r#"name = "FFJ4""#, r#"name = "FF,J4""#, "column[0].name", "without commas"),
        (r#"name = "MFJ4""#, r#"name = "FFJ4""#, "column[4].name", "'FFJ4' is a column already"),
        (r#"fingers = ["index"]"#, r#"fingers = ["pointer"]"#, "column[0].fingers", "'pointer': expected thumb, index, middle, ring or little"),
        (r#"fingers = ["index"]"#, "fingers = []", "column[0].fingers", "no finger"),
        (r#"joints = [{ joint = "robot0:FFJ3" }]"#, "joints = []", "column[0].joints", "no model joint"),
        (r#"joints = [{ joint = "robot0:FFJ3" }]"#, r#"joints = [{ joint = "robot0:FFJ3", gain = 0.0 }]"#, "column[0].joints", "expected a finite, nonzero gain"),
        (r#"joints = [{ joint = "robot0:FFJ3" }]"#, r#"joints = [{ joint = "robot0:FFJ3" }, { joint = "robot0:MFJ3" }]"#, "column[0].read", "say how it is read back"),
        ("open = 1.0", "open = 1.5", "column[0].open", "expected a fraction in [0, 1]"),
        (r#"joints = [{ joint = "robot0:FFJ2" }]"#, r#"joints = [{ joint = "robot0:FFJ2", actuator = "robot0:A_FFJ2" }]"#, "column[1].actuator", "given twice"),
        (r#"columns = ["FFJ1", "FFJ2"]"#, r#"columns = ["FFJ1", "FFJ9"]"#, "band[0].columns", "'FFJ9' is not a column"),
        ("coef = [0.00705, -0.00805]", "coef = [0.00705]", "band[0]", "expected as many coef as columns"),
        (r#"thumb = ["robot0:th"]"#, r#"toe = ["robot0:th"]"#, "contacts.toe", "expected thumb, index, middle, ring or little"),
        ("index = [\"robot0:ff\"]\nmiddle = [\"robot0:mf\"]\nring = [\"robot0:rf\"]\nlittle = [\"robot0:lf\"]\n", "", "contacts", "at least two fingers"),
        ("scale = 1.0", "scale = 0.0", "objects.scale", "expected a positive factor"),
        ("tripod = [", "tripo = [", "grasps.tripod", "missing: every grasp type needs its closed pre-shape (21 fractions)"),
        ("[grasps]\n", "[grasps]\nfist = [0.5]\n", "grasps.fist", "not a grasp type: expected one of tripod, palmar-pinch"),
        ("licence = ", "licence = 3\nx = ", "", "invalid type: integer `3`, expected a string"),
    ];
    for (find, replace, field, words) in cases {
        let (_, spec) = edited(find, replace);
        let e = spec.expect_err(replace);
        assert_eq!(e.field, field, "{replace}: {e}");
        assert!(e.message.contains(words), "{replace}: {e}");
        assert!(e.to_string().contains("broken.toml:"), "{e}");
    }
    // The file name is the hand's id.
    let text = std::fs::read_to_string(bundled_dir().join("shadow.toml")).expect("shadow.toml");
    let e = parse(Path::new("my hand.toml"), &text, false).expect_err("refused");
    assert!(
        e.message.contains("the file name must be the hand's id"),
        "{e}"
    );
}

/// Every refusal found against the compiled model, with its field.
#[test]
fn every_model_refusal_names_its_field() {
    let cases: [(&str, &str, &str, &str); 11] = [
        (
            r#"actuator = "robot0:A_FFJ3""#,
            r#"actuator = "robot0:A_NOPE""#,
            "column[0].joints",
            "no actuator 'robot0:A_NOPE'",
        ),
        (
            "joints = [{ joint = \"robot0:FFJ3\" }]\n",
            "joints = [{ joint = \"robot0:FFJ3\" }]\nread = { joints = [\"robot0:NOPE\"] }\n",
            "column[0].read",
            "no joint 'robot0:NOPE' to read",
        ),
        (
            r#"{ joint = "robot0:WRJ1","#,
            r#"{ joint = "robot0:WRJ9","#,
            "model.held[0]",
            "no joint 'robot0:WRJ9' to hold",
        ),
        (
            r#"actuator = "robot0:A_WRJ1""#,
            r#"actuator = "robot0:A_WRJ9""#,
            "model.held[0]",
            "no actuator 'robot0:A_WRJ9'",
        ),
        (
            r#"thumb = ["robot0:th"]"#,
            r#"thumb = ["robot0:toe"]"#,
            "contacts",
            "thumb: no body of the model starts with 'robot0:toe'",
        ),
        (
            r#"palm_body = "robot0:palm""#,
            r#"palm_body = "robot0:nobody""#,
            "model.palm_body",
            "the model has no body 'robot0:nobody'",
        ),
        (
            r#"mount = "robot0:hand mount""#,
            r#"mount = "robot0:nomount""#,
            "model.mount",
            "no body named 'robot0:nomount'",
        ),
        (
            "mount = \"robot0:hand mount\"\n",
            "mount = \"robot0:hand mount\"\nmaterials = { nope = [1, 1, 1, 1] }\n",
            "model.materials",
            "no material 'nope' to recolour",
        ),
        (
            r#"root = "deps:shadow-hand/assets""#,
            r#"root = "deps:nowhere""#,
            "model.root",
            "run scripts/setup",
        ),
        (
            r#"file = "hand/robot.xml""#,
            r#"file = "LICENSE.md""#,
            "model.parts",
            "no <mujoco> element",
        ),
        (
            r#"texturedir = "textures""#,
            r#"texturedir = "no-textures""#,
            "model.texturedir",
            "the texture folder",
        ),
    ];
    for (find, replace, field, words) in cases {
        let (_, e) = model_error(find, replace);
        assert_eq!(e.field, field, "{replace}: {e}");
        assert!(e.message.contains(words), "{replace}: {e}");
    }
}
