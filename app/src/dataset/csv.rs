//! The CSV format.
//!
//! ```text
//! # comment lines and blank lines are skipped anywhere
//! object,grasp,hand_finger,thumb_oppose,...,pinky[,obj_px,obj_py,obj_pz,obj_qw,obj_qx,obj_qy,obj_qz]
//! 1,3,12.5,40,...
//! ```
//!
//! The header names the columns; joint columns may come in any order (rows are stored in the
//! hand's order) and must be exactly the joints of one hand. The seven object-pose columns are
//! all present or all absent. Angles are in degrees; numbers are written with the shortest text
//! that reads back to the same `f64`, so CSV → NumPy → CSV is bit-exact.

use std::fmt::Write as _;
use std::path::Path;

use synergy_hands::{Hand, HandSpec};

use super::problem::{self, Place, Problem, Problems};
use super::validate::{self, Field, Locate, RawRows};
use super::{Dataset, DatasetError, LoadOptions, POSE_COLUMNS};

/// Read and validate a CSV dataset.
pub fn read(path: &Path, options: &LoadOptions) -> Result<Dataset, DatasetError> {
    let bytes = super::read_file(path)?;
    parse(path, &bytes, options)
}

/// Parse and validate CSV text already in memory (`path` is used in messages only).
pub fn parse(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Dataset, DatasetError> {
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            return Err(problem::single(
                path,
                Place::Line(line),
                "the file is not UTF-8 text: expected a CSV file",
            ));
        }
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);

    // (1-based line number, content) of every line that holds data.
    let mut lines = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| {
            let t = l.trim();
            !t.is_empty() && !t.starts_with('#')
        });

    let Some((header_line, header)) = lines.next() else {
        return Err(problem::single(
            path,
            Place::File,
            "the file is empty: expected a header line such as \
             `object,grasp,hand_finger,...` followed by one line per grasp",
        ));
    };
    let columns = Columns::parse(path, header_line, header, options)?;
    let locator = CsvLocator {
        path,
        columns: &columns,
    };

    let spec = columns.hand.spec();
    let d = spec.dof();
    let mut problems = Problems::new(options.max_problems);
    let mut raw = RawRows {
        hand: columns.hand,
        origins: Vec::new(),
        angles: Vec::new(),
        labels: Vec::new(),
        poses: columns.pose.map(|_| Vec::new()),
        unparsed: Default::default(),
    };

    for (line, content) in lines {
        let fields: Vec<&str> = content.split(',').collect();
        if fields.len() != columns.names.len() {
            problems.push(Problem::new(
                path,
                Place::Line(line),
                format!(
                    "expected {} fields as in the header (line {header_line}), found {}",
                    columns.names.len(),
                    fields.len()
                ),
            ));
            continue;
        }
        // A field that does not parse is reported and holds a placeholder, and the row still
        // goes on to the checks of its other fields (which skip that one).
        let row = raw.origins.len();
        let mut unparsed: Vec<Field> = Vec::new();
        let mut int = |field: Field, what: &str| -> i64 {
            let col = columns.column(field);
            match parse_int(fields[col]) {
                Ok(v) => v,
                Err(msg) => {
                    problems.push(locator.problem(line, field, format!("{msg}: expected {what}")));
                    unparsed.push(field);
                    0
                }
            }
        };
        let object = int(Field::Object, "an integer object id (1..=20)");
        let grasp = int(Field::Grasp, "an integer grasp type id (1..=8)");
        let mut number = |field: Field| -> f64 {
            match parse_number(fields[columns.column(field)]) {
                Ok(v) => v,
                Err(msg) => {
                    problems.push(locator.problem(line, field, msg));
                    unparsed.push(field);
                    0.0
                }
            }
        };
        let angles: Vec<f64> = (0..d).map(|j| number(Field::Joint(j))).collect();
        let pose = columns
            .pose
            .map(|_| std::array::from_fn::<f64, 7, _>(|k| number(Field::Pose(k))));
        raw.unparsed.extend(unparsed.into_iter().map(|f| (row, f)));
        raw.origins.push(line);
        raw.labels.push((object, grasp));
        raw.angles.extend(angles);
        if let (Some(poses), Some(pose)) = (raw.poses.as_mut(), pose) {
            poses.push(pose);
        }
    }

    if raw.origins.is_empty() && problems.is_empty() {
        return Err(problem::single(
            path,
            Place::Line(header_line),
            "no grasps after the header: expected one line per grasp",
        ));
    }
    let dataset = validate::validate(raw, &locator, options, &mut problems);
    match dataset {
        Some(d) if problems.is_empty() => Ok(d),
        _ => Err(problems.into_error()),
    }
}

/// Write a dataset as CSV (atomically).
pub fn write(dataset: &Dataset, path: &Path) -> std::io::Result<()> {
    super::write_atomically(path, to_string(dataset).as_bytes())
}

/// The shortest text that reads back as exactly `v`: plain digits, or with an exponent when
/// that is shorter (1e308 would otherwise be 309 digits, 1e-300 over 300).
pub fn number(v: f64) -> String {
    let mut s = String::new();
    push_number(&mut s, v);
    s
}

/// [`number`] appended to `out`. The exponent form is written only when it can be the shorter:
/// both forms hold the same significant digits, and the exponent form adds at least two
/// characters (`e` and a digit), so it wins only over a plain form with two or more zeros
/// the digits do not need: leading (`0.00…`) or trailing without a point (`…00`). Elsewhere
/// the plain form is at most as long, and a tie keeps it.
fn push_number(out: &mut String, v: f64) {
    let start = out.len();
    let _ = write!(out, "{v}");
    let plain = out[start..].trim_start_matches('-');
    let padded = plain.starts_with("0.00") || (!plain.contains('.') && plain.ends_with("00"));
    if padded {
        let exp = format!("{v:e}");
        if exp.len() < out.len() - start {
            out.truncate(start);
            out.push_str(&exp);
        }
    }
}

/// The CSV text of a dataset.
pub fn to_string(dataset: &Dataset) -> String {
    let spec = dataset.spec();
    let mut out = String::from("object,grasp");
    for name in spec.joint_names() {
        out.push(',');
        out.push_str(name);
    }
    if dataset.poses().is_some() {
        for name in POSE_COLUMNS {
            out.push(',');
            out.push_str(name);
        }
    }
    out.push('\n');
    for (i, label) in dataset.labels().iter().enumerate() {
        let _ = write!(out, "{},{}", label.object, label.grasp);
        for &a in dataset.grasp(i) {
            out.push(',');
            push_number(&mut out, a);
        }
        if let Some(poses) = dataset.poses() {
            for &v in &poses[i] {
                out.push(',');
                push_number(&mut out, v);
            }
        }
        out.push('\n');
    }
    out
}

/// The header's columns: which field holds what.
#[derive(Debug)]
struct Columns {
    hand: Hand,
    names: Vec<String>,
    object: usize,
    grasp: usize,
    /// Field index of each of the hand's joints, in the hand's order.
    joints: Vec<usize>,
    pose: Option<[usize; 7]>,
}

impl Columns {
    fn column(&self, field: Field) -> usize {
        match field {
            Field::Object => self.object,
            Field::Grasp => self.grasp,
            Field::Joint(j) => self.joints[j],
            Field::Pose(k) => self.pose.map_or(0, |p| p[k]),
        }
    }

    fn parse(
        path: &Path,
        line: usize,
        header: &str,
        options: &LoadOptions,
    ) -> Result<Self, DatasetError> {
        let names: Vec<String> = header.split(',').map(|f| unquote(f).to_string()).collect();
        let mut problems = Problems::new(options.max_problems);
        let at = |column: usize, name: &str| Place::Field {
            line,
            column: column + 1,
            name: name.to_string(),
        };
        let find = |wanted: &str| names.iter().position(|n| n.eq_ignore_ascii_case(wanted));

        for (i, name) in names.iter().enumerate() {
            if name.is_empty() {
                problems.push(Problem::new(
                    path,
                    at(i, ""),
                    "empty column name in the header",
                ));
            } else if let Some(first) = names[..i].iter().position(|n| n == name) {
                problems.push(Problem::new(
                    path,
                    at(i, name),
                    format!(
                        "duplicate column: {} is also column {}",
                        problem::quoted(name),
                        first + 1
                    ),
                ));
            }
        }
        let object = find("object");
        let grasp = find("grasp");
        for (wanted, found) in [("object", object), ("grasp", grasp)] {
            if found.is_none() {
                problems.push(Problem::new(
                    path,
                    Place::Line(line),
                    format!("the header has no '{wanted}' column: expected `object,grasp,<joint names>`"),
                ));
            }
        }

        let is_label_or_pose = |n: &str| {
            n.eq_ignore_ascii_case("object")
                || n.eq_ignore_ascii_case("grasp")
                || POSE_COLUMNS.contains(&n)
        };
        let hand = match options.hand {
            Some(h) => h,
            None => match best_matching_hand(&names) {
                Some(h) => h,
                None => {
                    problems.push(Problem::new(
                        path,
                        Place::Line(line),
                        format!(
                            "the header names no joint of a known hand: expected {}",
                            Hand::all()
                                .iter()
                                .map(|h| format!("the {} columns ({})", h, joined(h.spec())))
                                .collect::<Vec<_>>()
                                .join(" or ")
                        ),
                    ));
                    return Err(problems.into_error());
                }
            },
        };
        let spec = hand.spec();

        let mut joints = Vec::with_capacity(spec.dof());
        let mut missing = Vec::new();
        for name in spec.joint_names() {
            match names.iter().position(|n| n == name) {
                Some(i) => joints.push(i),
                None => missing.push(name),
            }
        }
        if !missing.is_empty() {
            problems.push(Problem::new(
                path,
                Place::Line(line),
                format!(
                    "the header does not match the {} hand: missing column{} {}",
                    spec.name,
                    if missing.len() == 1 { "" } else { "s" },
                    missing.join(", ")
                ),
            ));
        }
        for (i, name) in names.iter().enumerate() {
            if name.is_empty() || is_label_or_pose(name) || spec.joint_index(name).is_some() {
                continue;
            }
            let hint = closest(name, spec.joint_names().chain(POSE_COLUMNS))
                .map(|c| format!(" (did you mean '{c}'?)"))
                .unwrap_or_default();
            problems.push(Problem::new(
                path,
                at(i, name),
                format!(
                    "unknown column {} for the {} hand{hint}: expected object, grasp, its \
                     {} joints ({}) and optionally {}",
                    problem::quoted(name),
                    spec.name,
                    spec.dof(),
                    joined(spec),
                    POSE_COLUMNS.join(",")
                ),
            ));
        }

        let pose_found: Vec<Option<usize>> = POSE_COLUMNS
            .iter()
            .map(|p| names.iter().position(|n| n == p))
            .collect();
        let present = pose_found.iter().filter(|p| p.is_some()).count();
        let pose = if present == 0 {
            None
        } else if present == POSE_COLUMNS.len() {
            Some(std::array::from_fn(|k| pose_found[k].unwrap_or(0)))
        } else {
            let missing: Vec<&str> = POSE_COLUMNS
                .iter()
                .zip(&pose_found)
                .filter(|(_, f)| f.is_none())
                .map(|(n, _)| *n)
                .collect();
            problems.push(Problem::new(
                path,
                Place::Line(line),
                format!(
                    "object-pose columns are all present or all absent: missing {}",
                    missing.join(", ")
                ),
            ));
            None
        };

        match (object, grasp) {
            (Some(object), Some(grasp)) if problems.is_empty() => Ok(Columns {
                hand,
                names,
                object,
                grasp,
                joints,
                pose,
            }),
            _ => Err(problems.into_error()),
        }
    }
}

/// Places of CSV cells.
struct CsvLocator<'a> {
    path: &'a Path,
    columns: &'a Columns,
}

impl CsvLocator<'_> {
    fn problem(&self, line: usize, field: Field, message: String) -> Problem {
        let (file, place) = self.locate(line, field);
        Problem {
            file,
            place,
            message,
        }
    }
}

impl Locate for CsvLocator<'_> {
    fn locate(&self, line: usize, field: Field) -> (std::path::PathBuf, Place) {
        let column = self.columns.column(field);
        let place = Place::Field {
            line,
            column: column + 1,
            name: self.columns.names[column].clone(),
        };
        (self.path.to_path_buf(), place)
    }
}

fn unquote(field: &str) -> &str {
    let t = field.trim();
    t.strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .map_or(t, str::trim)
}

/// A finite number, or a message saying what was found.
fn parse_number(field: &str) -> Result<f64, String> {
    let t = unquote(field);
    if t.is_empty() {
        return Err("empty field: expected a number".into());
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!(
            "expected a finite number, found {}",
            problem::quoted(t)
        )),
        Err(_) => Err(format!("expected a number, found {}", problem::quoted(t))),
    }
}

/// An integer (also written as an integral decimal such as `3.0`), or what was found.
fn parse_int(field: &str) -> Result<i64, String> {
    let t = unquote(field);
    if t.is_empty() {
        return Err("empty field".into());
    }
    if let Ok(v) = t.parse::<i64>() {
        return Ok(v);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 => Ok(v as i64),
        _ => Err(format!("found {}", problem::quoted(t))),
    }
}

fn joined(spec: &HandSpec) -> String {
    spec.joint_names().collect::<Vec<_>>().join(",")
}

/// The hand whose joint names the header shares most of, if it shares any.
fn best_matching_hand(names: &[String]) -> Option<Hand> {
    Hand::all()
        .into_iter()
        .map(|h| {
            let shared = h
                .spec()
                .joint_names()
                .filter(|j| names.iter().any(|n| n == j))
                .count();
            (shared, h)
        })
        .filter(|(shared, _)| *shared > 0)
        .max_by_key(|(shared, _)| *shared)
        .map(|(_, h)| h)
}

/// The candidate closest to `name` by edit distance, if it is close enough to be a typo.
fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    candidates
        .map(|c| (edit_distance(&lower, &c.to_ascii_lowercase()), c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 4))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let subst = prev[j] + usize::from(ca != cb);
            cur[j + 1] = subst.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_read_back_exactly() {
        for v in [
            1e308,
            1e-300,
            0.1,
            12.5,
            -3.0,
            5e-324,
            123456789.125,
            f64::MAX,
        ] {
            let t = number(v);
            assert_eq!(t.parse::<f64>(), Ok(v), "{t}");
            assert!(t.len() <= 24, "{t}");
        }
        assert_eq!(number(1e308), "1e308");
        assert_eq!(number(12.5), "12.5");
        assert_eq!(number(-3.0), "-3");
    }

    /// The shortcut that skips the exponent form gives what comparing both forms gives, on
    /// values of every magnitude and on the edges where the exponent form starts to win
    /// (0.001, 1000, their neighbours and negatives).
    #[test]
    fn number_is_the_shorter_of_both_forms() {
        let both = |v: f64| {
            let (plain, exp) = (format!("{v}"), format!("{v:e}"));
            if exp.len() < plain.len() {
                exp
            } else {
                plain
            }
        };
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut values = vec![
            0.0,
            -0.0,
            0.001,
            0.01,
            0.0015,
            100.0,
            1000.0,
            1200.0,
            10_000.0,
            1e21,
            1e22,
            0.1,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
        ];
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Random bit patterns (every magnitude), and short decimals (the datasets' kind).
            values.push(f64::from_bits(state));
            values.push((state % 2_000_001) as f64 / 10f64.powi((state >> 40) as i32 % 8) - 100.0);
        }
        let mut expected_exponent = 0;
        for v in values.iter().flat_map(|v| [*v, -*v]) {
            let want = both(v);
            expected_exponent += usize::from(want.contains('e'));
            assert_eq!(number(v), want, "{v:?}");
        }
        // Control: both forms occur.
        assert!(expected_exponent > 1000, "{expected_exponent}");
    }

    fn icub_header() -> String {
        format!(
            "object,grasp,{}",
            joined(Hand::named("icub").expect("bundled").spec())
        )
    }

    fn parse_str(text: &str) -> Result<Dataset, DatasetError> {
        parse(Path::new("t.csv"), text.as_bytes(), &LoadOptions::default())
    }

    #[test]
    fn reads_reordered_columns_into_hand_order() {
        let spec = Hand::named("icub").expect("bundled").spec();
        let mut names: Vec<&str> = spec.joint_names().collect();
        names.reverse();
        let text = format!(
            "grasp,{},object\n2,9,8,7,6,5,4,3,2,1,1\n3,1,2,3,4,5,6,7,8,9,1\n",
            names.join(",")
        );
        let ds = parse_str(&text).expect("valid");
        assert_eq!(ds.grasp(0), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        assert_eq!(ds.labels()[1].grasp, 3);
    }

    #[test]
    fn suggests_the_joint_a_typo_meant() {
        let text =
            icub_header().replace("thumb_distal", "thumb_dist") + "\n1,1,0,0,0,0,0,0,0,0,0\n";
        let err = parse_str(&text).expect_err("bad header").to_string();
        assert!(err.contains("missing column thumb_distal"), "{err}");
        assert!(
            err.contains("t.csv:1:6 (thumb_dist): unknown column 'thumb_dist'"),
            "{err}"
        );
        assert!(err.contains("did you mean 'thumb_distal'?"), "{err}");
    }

    #[test]
    fn integral_decimals_are_accepted_as_ids() {
        assert_eq!(parse_int(" 3.0 "), Ok(3));
        assert_eq!(parse_int("\"4\""), Ok(4));
        assert!(parse_int("3.5").is_err());
        assert!(parse_number("inf").is_err());
        assert!(parse_number("NaN").unwrap_err().contains("finite"));
    }

    #[test]
    fn crlf_comments_and_bom_are_tolerated() {
        let text = format!(
            "\u{feff}# fixture\r\n{}\r\n\r\n1,1,0,0,0,0,0,0,0,0,0\r\n# mid\r\n1,2,1,1,1,1,1,1,1,1,1\r\n",
            icub_header()
        );
        let ds = parse_str(&text).expect("valid");
        assert_eq!(ds.len(), 2);
    }

    #[test]
    fn edit_distance_known_values() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("FFJ4", "FFJ4"), 0);
    }
}
