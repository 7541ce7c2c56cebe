//! The checks every dataset gets, whatever file it came from.
//!
//! Readers parse their format into [`RawRows`] (numbers already finite, rows that failed to
//! parse left out) and a [`Locate`] that names the place of any cell; [`validate`] then checks
//! labels, ranges, poses and per-object counts, and builds the [`Dataset`].

use std::path::PathBuf;

use synergy_hands::{catalogue, Hand};

use super::problem::{Place, Problem, Problems};
use super::{Dataset, Label, LoadOptions, ObjectPose, POSE_COLUMNS};

/// A cell of a grasp row, by meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Field {
    Object,
    Grasp,
    Joint(usize),
    Pose(usize),
}

/// Names the file and place of a cell, given the row's origin (line or array index).
pub(crate) trait Locate {
    fn locate(&self, origin: usize, field: Field) -> (PathBuf, Place);
}

/// Parsed rows, before semantic checks.
#[derive(Debug)]
pub(crate) struct RawRows {
    pub hand: Hand,
    /// Per row: where it came from (CSV line number, array row index).
    pub origins: Vec<usize>,
    /// N × D row-major, degrees, all finite.
    pub angles: Vec<f64>,
    /// (object id, grasp id) as read.
    pub labels: Vec<(i64, i64)>,
    pub poses: Option<Vec<ObjectPose>>,
    /// (row, field) that failed to parse and hold a placeholder: reported already, so the
    /// checks here skip them, and the row's other fields are still checked.
    pub unparsed: std::collections::HashSet<(usize, Field)>,
}

/// Places in array files: labels in one file, angles in another, poses in a third.
pub(crate) struct ArrayLocator {
    pub hand: Hand,
    pub grasps: PathBuf,
    pub labels: PathBuf,
    pub poses: PathBuf,
}

impl ArrayLocator {
    /// Places for data held in memory.
    pub fn memory(hand: Hand) -> Self {
        let m = PathBuf::from("<memory>");
        Self {
            hand,
            grasps: m.clone(),
            labels: m.clone(),
            poses: m,
        }
    }
}

impl Locate for ArrayLocator {
    fn locate(&self, origin: usize, field: Field) -> (PathBuf, Place) {
        let (file, column, name) = match field {
            Field::Object => (&self.labels, 0, "object".to_string()),
            Field::Grasp => (&self.labels, 1, "grasp".to_string()),
            Field::Joint(j) => (&self.grasps, j, self.hand.spec().joints[j].name.to_string()),
            Field::Pose(k) => (&self.poses, k, POSE_COLUMNS[k].to_string()),
        };
        let place = Place::Element {
            row: origin,
            column,
            name,
        };
        (file.clone(), place)
    }
}

fn problem(locator: &dyn Locate, origin: usize, field: Field, message: String) -> Problem {
    let (file, place) = locator.locate(origin, field);
    Problem {
        file,
        place,
        message,
    }
}

/// Check parsed rows and build the dataset. Problems go to `problems`; the dataset is returned
/// only when there were none (here or before, in the reader) and there is at least one row.
pub(crate) fn validate(
    raw: RawRows,
    locator: &dyn Locate,
    options: &LoadOptions,
    problems: &mut Problems,
) -> Option<Dataset> {
    let spec = raw.hand.spec();
    let d = spec.dof();
    let tol = options.range_tolerance_deg;
    let n_objects = catalogue::OBJECTS.len() as i64;
    let n_grasps = catalogue::GRASP_TYPES.len() as i64;
    let mut labels = Vec::with_capacity(raw.labels.len());

    for (row, &origin) in raw.origins.iter().enumerate() {
        let (object, grasp) = raw.labels[row];
        let parsed = |field: Field| !raw.unparsed.contains(&(row, field));
        if parsed(Field::Object) && !(1..=n_objects).contains(&object) {
            let msg = format!("unknown object id {object}: expected 1..={n_objects} (Table A.1)");
            problems.push(problem(locator, origin, Field::Object, msg));
        }
        if parsed(Field::Grasp) && !(1..=n_grasps).contains(&grasp) {
            let msg = format!("unknown grasp type id {grasp}: expected 1..={n_grasps} (Table A.2)");
            problems.push(problem(locator, origin, Field::Grasp, msg));
        }
        labels.push(Label {
            object: u8::try_from(object).unwrap_or(0),
            grasp: u8::try_from(grasp).unwrap_or(0),
        });
        for (j, joint) in spec.joints.iter().enumerate() {
            let a = raw.angles[row * d + j];
            if parsed(Field::Joint(j)) && (a < joint.min_deg - tol || a > joint.max_deg + tol) {
                // The number as the CSV writer writes it: `1e308`, not 309 digits.
                let msg = format!(
                    "angle {} is outside the range of {} ({}..{} degrees, tolerance {tol})",
                    super::csv::number(a),
                    joint.name,
                    joint.min_deg,
                    joint.max_deg
                );
                problems.push(problem(locator, origin, Field::Joint(j), msg));
            }
        }
        if let (Some(poses), true) = (&raw.poses, (3..7).all(|k| parsed(Field::Pose(k)))) {
            let q = &poses[row][3..7];
            let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-3 {
                let msg = format!(
                    "object orientation (obj_qw..obj_qz) has norm {norm:.6}: expected a unit \
                     quaternion (norm 1 within 0.001)"
                );
                problems.push(problem(locator, origin, Field::Pose(3), msg));
            }
        }
    }

    // Test pairs are two grasps of one object: an object seen once cannot form any.
    let mut rows_of_object = std::collections::BTreeMap::<u8, Vec<usize>>::new();
    for (row, l) in labels.iter().enumerate() {
        // Unknown ids are reported already; counting their grasps would report them twice.
        if l.object != 0 && catalogue::object(l.object).is_some() {
            rows_of_object.entry(l.object).or_default().push(row);
        }
    }
    for (object, rows) in &rows_of_object {
        if let [only] = rows.as_slice() {
            let name = catalogue::object(*object).map_or("?", |o| o.name);
            let msg = format!(
                "object {object} ({name}) has only 1 grasp: every object needs at least 2 to \
                 form same-object test pairs"
            );
            problems.push(problem(locator, raw.origins[*only], Field::Object, msg));
        }
    }

    if !problems.is_empty() || labels.is_empty() {
        return None;
    }
    Some(Dataset {
        hand: raw.hand,
        angles: raw.angles,
        labels,
        poses: raw.poses,
    })
}
