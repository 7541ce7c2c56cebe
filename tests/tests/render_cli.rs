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
        stderr(&o).contains("cannot create /proc/no-such-dir/frames"),
        "{}",
        stderr(&o)
    );
}
