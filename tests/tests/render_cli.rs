//! `synergy render` through OSMesa: real PNG files that show the hand.

use std::path::Path;

use synergy_tests::{fixture, hand_pixels, stderr, stdout, synergy};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn grasps_and_interpolations_render_to_pngs_that_show_the_hand() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The Shadow fixture has no object poses: frames of the hand alone (the iCub hand is
    // rendered below, from a sequence and physically from the bundled data).
    for (data, name) in [("shadow.csv", "shadow")] {
        let out = dir.path().join(name);
        let o = synergy([
            "render",
            "--data",
            s(&fixture(data)),
            "--from-pair",
            "0,4",
            "--steps",
            "3",
            "--width",
            "320",
            "--height",
            "240",
            "--out",
            s(&out),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(stdout(&o).contains("wrote 3 frame(s)"), "{}", stdout(&o));
        for k in 0..3 {
            let (n, w, h) = hand_pixels(&out.join(format!("frame_{k:03}.png")));
            assert_eq!((w, h), (320, 240));
            assert!(
                n > 320 * 240 / 100,
                "{name} frame {k}: only {n} hand pixels"
            );
        }
        assert!(out.join("sheet.png").exists(), "{name}: no contact sheet");
        let first = std::fs::read(out.join("frame_000.png")).expect("png");
        let last = std::fs::read(out.join("frame_002.png")).expect("png");
        assert_ne!(
            first, last,
            "{name}: the interpolation's ends look the same"
        );
        // The same input renders the same image.
        let again = dir.path().join(format!("{name}-again"));
        let o = synergy([
            "render",
            "--data",
            s(&fixture(data)),
            "--grasp",
            "0",
            "--width",
            "320",
            "--height",
            "240",
            "--out",
            s(&again),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(
            std::fs::read(again.join("frame_000.png")).expect("png"),
            first
        );
        // A single grasp gets its contact sheet too, showing the hand.
        let (n, _, _) = hand_pixels(&again.join("sheet.png"));
        assert!(n > 100, "the one-frame sheet shows {n} hand pixels");
    }
    let o = synergy([
        "render",
        "--data",
        s(&fixture("icub.csv")),
        "--grasp",
        "99",
        "--out",
        s(&dir.path().join("x")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("grasp index 99 is out of range"),
        "{}",
        stderr(&o)
    );
    let o = synergy([
        "render",
        "--data",
        s(&fixture("icub.csv")),
        "--grasp",
        "0",
        "--out",
        "/proc/no-such-dir/frames",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        // Refused before rendering: the folder's lock cannot be made beside it.
        stderr(&o).contains("cannot create the folder /proc/no-such-dir"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_missing_or_altered_shadow_model_is_refused_in_words() {
    let dir = tempfile::tempdir().expect("tempdir");
    let render = |assets: &std::path::Path| {
        std::process::Command::new(synergy_tests::synergy_bin())
            .env("SYNERGY_SHADOW_HAND", assets)
            .args([
                "render",
                "--data",
                "data/shadow.csv",
                "--grasp",
                "0",
                "--out",
            ])
            .arg(dir.path().join("frames"))
            .current_dir(synergy_tests::repo_root())
            .output()
            .expect("runs")
    };
    // Not fetched: the message says how to get it.
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let o = render(&empty);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("shadow.toml:")
            && stderr(&o).contains("model.parts")
            && stderr(&o).contains("run scripts/setup, which fetches the published hand models"),
        "{}",
        stderr(&o)
    );
    // A robot.xml whose palm is not where the hand file says (the pinned wheel's layout):
    // refused, not silently misplaced.
    let real = synergy_tests::repo_root().join(".deps/shadow-hand/assets/hand");
    let altered = dir.path().join("altered");
    std::fs::create_dir_all(altered.join("hand")).expect("mkdir");
    for f in ["shared.xml", "shared_asset.xml", "robot.xml"] {
        let text = std::fs::read_to_string(real.join(f)).expect("model file");
        let text = text.replace(
            r#"<body name="robot0:palm" pos="0 0 0.034">"#,
            r#"<body name="robot0:palm" pos="0 0 0.05">"#,
        );
        std::fs::write(altered.join("hand").join(f), text).expect("write");
    }
    // The meshes and textures as fetched (the check compiles the model).
    for d in ["stls", "textures"] {
        std::os::unix::fs::symlink(real.join("..").join(d), altered.join(d)).expect("symlink");
    }
    let o = render(&altered);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("model.palm_body: body 'robot0:palm' is at (0.0000, 0.0000, 0.3160) in the scene, 16.0 mm from the palm"),
        "{}",
        stderr(&o)
    );
}
