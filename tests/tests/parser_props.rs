//! Property tests: no input, however broken, makes a dataset reader panic; valid rows that
//! pass through a reader come back unchanged.

use std::path::Path;

use proptest::prelude::*;
use synergy::dataset::{csv, numpy, LoadOptions};

const ICUB_HEADER: &str = "object,grasp,hand_finger,thumb_oppose,thumb_proximal,thumb_distal,\
                           index_proximal,index_distal,middle_proximal,middle_distal,pinky";

fn options() -> LoadOptions {
    LoadOptions::default()
}

/// A field that is sometimes fine and often subtly wrong.
fn field() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u32..400).prop_map(|v| v.to_string()),
        (-50.0f64..300.0).prop_map(|v| v.to_string()),
        Just(String::new()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("1e999".to_string()),
        Just("\"3\"".to_string()),
        Just("-0".to_string()),
        Just("9223372036854775808".to_string()),
        "[a-z ,#\"]{0,6}",
        any::<String>(),
    ]
}

/// Valid-looking rows (objects 1..=3, angles inside every iCub range), a few of whose fields
/// are then replaced by [`field`]s, plus the occasional broken row or header.
fn near_valid_csv() -> impl Strategy<Value = String> {
    let good_row =
        (1u8..=3, 1u8..=8, prop::collection::vec(0.0f64..60.0, 9)).prop_map(|(o, g, a)| {
            let mut f = vec![o.to_string(), g.to_string()];
            f.extend(a.iter().map(|v| v.to_string()));
            f
        });
    let rows = prop::collection::vec(good_row, 4..12);
    let mutations = prop::collection::vec((0usize..12, 0usize..11, field()), 0..3);
    let junk_rows = prop::collection::vec(prop::collection::vec(field(), 0..14), 0..2);
    let header = prop_oneof![
        6 => Just(ICUB_HEADER.to_string()),
        1 => Just(ICUB_HEADER.replace("pinky", "pinkie")),
        1 => Just(format!("{ICUB_HEADER},obj_px,obj_py,obj_pz,obj_qw,obj_qx,obj_qy,obj_qz")),
        1 => Just(ICUB_HEADER.replace(",pinky", "")),
        1 => "[a-z_,]{0,40}",
    ];
    let ending = prop_oneof![Just("\n"), Just("\r\n")];
    (header, rows, mutations, junk_rows, ending).prop_map(|(h, mut rows, muts, junk, end)| {
        for (r, c, v) in muts {
            let n = rows.len();
            rows[r % n][c] = v;
        }
        rows.extend(junk);
        let body: Vec<String> = rows.iter().map(|r| r.join(",")).collect();
        format!("{h}{end}{}", body.join(end))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, .. ProptestConfig::default() })]

    #[test]
    fn csv_parser_never_panics_on_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = csv::parse(Path::new("fuzz.csv"), &bytes, &options());
    }

    #[test]
    fn csv_parser_never_panics_on_near_valid_text(text in near_valid_csv()) {
        match csv::parse(Path::new("fuzz.csv"), text.as_bytes(), &options()) {
            // Whatever it accepts, it writes back and reads back identically.
            Ok(ds) => {
                let again = csv::parse(Path::new("again.csv"), csv::to_string(&ds).as_bytes(), &options());
                prop_assert_eq!(again.as_ref().ok(), Some(&ds));
            }
            Err(e) => prop_assert!(!e.problems.is_empty()),
        }
    }

    #[test]
    fn numpy_reader_never_panics_on_random_bytes(
        grasps in prop::collection::vec(any::<u8>(), 0..300),
        labels in prop::collection::vec(any::<u8>(), 0..300),
        cut in 0usize..200,
    ) {
        let _ = numpy::parse(Path::new("fuzz"), &grasps, &labels, None, &options());
        // A real header followed by random or cut-short data.
        let mut real = b"\x93NUMPY\x01\x00".to_vec();
        let dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 9), }          \n";
        real.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        real.extend_from_slice(dict.as_bytes());
        real.extend_from_slice(&grasps);
        let _ = numpy::parse(Path::new("fuzz"), &real, &labels, Some(&grasps), &options());
        let cut = cut.min(real.len());
        let _ = numpy::parse(Path::new("fuzz"), &real[..cut], &real, None, &options());
    }
}
