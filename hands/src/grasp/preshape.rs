//! Where an object sits before the palm, how it is built, and the hand's pre-shapes and
//! squeeze for each grasp type.

use crate::catalogue::{Approach, Object, Shape};
use crate::spec::{AngleUnit, Hand};

/// Largest object drift during the hold test (metres).
pub const MAX_DRIFT_M: f64 = 0.015;
/// How far past a recorded angle each flexion joint aims to keep its grip (degrees).
pub const SQUEEZE_DEG: f64 = 15.0;
/// Object density (kg/m³): light, hollow-ish household objects.
pub(super) const DENSITY: f64 = 250.0;

/// Size factor of the object set for a hand (the iCub hand is child-sized).
pub fn object_scale(hand: Hand) -> f64 {
    hand.spec().object_scale
}

/// Where objects go for a hand: the centre point in front of the palm face (world frame) and
/// the palm body's world position (poses are recorded relative to it; the palm is not rotated).
pub(super) fn placement(hand: Hand) -> ([f64; 3], [f64; 3]) {
    let s = hand.spec();
    let (c, p) = (s.object_centre, s.sim.palm);
    ([p[0] + c[0], p[1] + c[1], p[2] + c[2]], p)
}

/// MJCF geom attributes and the half-extent along the palm normal (y) of an object, sized for
/// the hand and oriented for its approach.
pub(super) fn object_geom(o: &Object, hand: Hand) -> (String, f64, f64) {
    let scale = object_scale(hand);
    let mm = |v: f64| v * scale / 1000.0;
    // A quarter turn in the scene's angle unit.
    let quarter = match hand.spec().sim.angle {
        AngleUnit::Degree => "90".to_string(),
        AngleUnit::Radian => std::f64::consts::FRAC_PI_2.to_string(),
    };
    match o.shape {
        Shape::Sphere { diameter_mm } => {
            let r = mm(diameter_mm) / 2.0;
            (
                format!(r#"type="sphere" size="{r}""#),
                r,
                DENSITY * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
            )
        }
        Shape::Cylinder {
            diameter_mm,
            height_mm,
        } => {
            let (r, h) = (mm(diameter_mm) / 2.0, mm(height_mm) / 2.0);
            let mass = DENSITY * std::f64::consts::PI * r * r * 2.0 * h;
            match o.approach {
                // End face toward the palm: the axis along the palm normal.
                Approach::Top => (
                    format!(r#"type="cylinder" size="{r} {h}" euler="{quarter} 0 0""#),
                    h,
                    mass,
                ),
                // Mantle toward the palm: the axis across the palm (x).
                _ => (
                    format!(r#"type="cylinder" size="{r} {h}" euler="0 {quarter} 0""#),
                    r,
                    mass,
                ),
            }
        }
        Shape::Box {
            length_mm,
            width_mm,
            depth_mm,
        } => {
            let (l, w, d) = (mm(length_mm) / 2.0, mm(width_mm) / 2.0, mm(depth_mm) / 2.0);
            let mass = DENSITY * 8.0 * l * w * d;
            // (x, y, z) half-sizes: y is the extent along the palm normal.
            let (x, y, z) = match o.approach {
                Approach::LargeSide => (w, d, l),
                Approach::SmallSide => (d, l, w),
                Approach::MediumSide => (l, w, d),
                _ => (w, d, l),
            };
            (format!(r#"type="box" size="{x} {y} {z}""#), y, mass)
        }
    }
}

/// The grasp types that suit an object (ids of thesis Table A.2).
pub fn suitable_grasps(o: &Object) -> &'static [u8] {
    match (o.shape, o.approach) {
        (Shape::Sphere { .. }, _) => &[1, 2, 4, 5, 7, 8],
        (Shape::Cylinder { diameter_mm, .. }, _) if diameter_mm <= 15.0 => &[3, 4, 6, 7, 8],
        (Shape::Cylinder { .. }, Approach::Top) => &[1, 2, 4, 7, 8],
        (Shape::Cylinder { .. }, _) => &[2, 3, 5, 6, 8],
        (Shape::Box { .. }, _) => &[1, 2, 3, 5, 6, 7],
    }
}

/// Closed pre-shape of a grasp type: per dataset joint, the fraction of its range to aim for
/// (the hand file's `[grasps]`). The eight types differ as the grasp taxonomy describes them
/// (Feix et al.): which fingers close and how far, how the distal joints bend against the
/// proximal ones, how far apart the fingers spread and where the thumb goes
/// ([`PRESHAPE_MIN_DISTANCE_DEG`] apart pairwise on the bundled hands).
pub(super) fn closed_preshape(hand: Hand, grasp: u8) -> Vec<f64> {
    let shapes = &hand.spec().preshapes;
    let k = usize::from(grasp.clamp(1, shapes.len() as u8)) - 1;
    shapes[k].clone()
}

/// The least RMS difference (degrees over the hand's joints) between the closed pre-shapes of
/// any two grasp types, on either hand (tested).
pub const PRESHAPE_MIN_DISTANCE_DEG: f64 = 10.0;

/// Open pre-shape: each column at its `open` fraction of the closed pre-shape (fingers
/// nearly straight, spread and thumb rotation where the grasp wants them).
pub(super) fn open_preshape(hand: Hand, closed: &[f64]) -> Vec<f64> {
    closed
        .iter()
        .zip(hand.spec().joints)
        .map(|(c, j)| if j.open == 1.0 { *c } else { j.open * c })
        .collect()
}

/// The targets that hold a recorded posture: flexion joints aim [`SQUEEZE_DEG`] further.
pub fn squeeze_targets(hand: Hand, degrees: &[f64]) -> Vec<f64> {
    squeeze_targets_by(hand, degrees, SQUEEZE_DEG)
}

/// [`squeeze_targets`] with another squeeze (degrees).
pub fn squeeze_targets_by(hand: Hand, degrees: &[f64], squeeze_deg: f64) -> Vec<f64> {
    degrees
        .iter()
        .zip(hand.spec().joints)
        .map(|(d, joint)| {
            let extra = if joint.flexion { squeeze_deg } else { 0.0 };
            (d + extra).clamp(joint.min_deg, joint.max_deg)
        })
        .collect()
}
