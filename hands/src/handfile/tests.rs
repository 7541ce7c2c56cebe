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
    assert!((angle(icub(), &open, "index_0") + 20.0).abs() < 1e-12);
    assert!((angle(icub(), &open, "ring_0") - 20.0).abs() < 1e-12);
    assert!((angle(icub(), &open, "little_0") - 20.0).abs() < 1e-12);
    let mut closed = [0.0; 9];
    closed[0] = 60.0;
    for name in ["index_0", "ring_0", "little_0"] {
        assert!(angle(icub(), &closed, name).abs() < 1e-12, "{name}");
    }
}

#[test]
fn icub_distal_axes_split_equally_and_pinky_in_thirds_and_read_back() {
    let axes = [30.0, 10.0, 20.0, 100.0, 40.0, 150.0, 50.0, 60.0, 270.0];
    let s = icub();
    assert_eq!(angle(s, &axes, "thumb_0"), 10.0);
    assert!((angle(s, &axes, "thumb_2") + angle(s, &axes, "thumb_3") - 100.0).abs() < 1e-9);
    assert!((angle(s, &axes, "index_2") - 75.0).abs() < 1e-9);
    assert!((angle(s, &axes, "middle_3") - 30.0).abs() < 1e-9);
    for name in [
        "ring_1", "ring_2", "ring_3", "little_1", "little_2", "little_3",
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
    // middle_0 is fixed (no joint), so no column drives it.
    assert!(mapped.joints.iter().all(|(n, _)| *n != "middle_0"));
    assert_eq!(mapped.joints.len(), 19);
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
