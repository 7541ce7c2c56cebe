//! Where an object sits before the palm, how it is built, and the hand's pre-shapes and
//! squeeze for each grasp type.

use crate::catalogue::{Approach, Object, Shape};
use crate::spec::HandKind;

/// Largest object drift during the hold test (metres).
pub const MAX_DRIFT_M: f64 = 0.015;
/// How far past a recorded angle each flexion joint aims to keep its grip (degrees).
pub const SQUEEZE_DEG: f64 = 15.0;
/// Object density (kg/m³): light, hollow-ish household objects.
pub(super) const DENSITY: f64 = 250.0;

/// Size factor of the object set for a hand (the iCub hand is child-sized).
pub fn object_scale(hand: HandKind) -> f64 {
    match hand {
        HandKind::Shadow => 1.0,
        HandKind::ICub => 0.55,
    }
}

/// Where objects go for a hand: the centre point in front of the palm face (world frame) and
/// the palm body's world position (poses are recorded relative to it; the palm is not rotated).
pub(super) fn placement(hand: HandKind) -> ([f64; 3], [f64; 3]) {
    match hand {
        // The real hand's palm (openai_shadow::PALM_POS), face at y = -0.0111, knuckles at
        // z 0.095 above it.
        HandKind::Shadow => {
            let p = crate::openai_shadow::PALM_POS;
            ([p[0] + 0.012, p[1] - 0.012, p[2] + 0.115], p)
        }
        // Palm at (0.02, 0, 0.08), face at y ≈ -0.009, fingers along -x from x ≈ -0.03.
        HandKind::ICub => ([-0.045, -0.009, 0.10], [0.02, 0.0, 0.08]),
    }
}

/// MJCF geom attributes and the half-extent along the palm normal (y) of an object, sized for
/// the hand and oriented for its approach.
pub(super) fn object_geom(o: &Object, hand: HandKind) -> (String, f64, f64) {
    let scale = object_scale(hand);
    let mm = |v: f64| v * scale / 1000.0;
    // A quarter turn in the scene's angle unit: our iCub file is in degrees, the Shadow
    // model's files in radians.
    let quarter = match hand {
        HandKind::ICub => "90".to_string(),
        HandKind::Shadow => std::f64::consts::FRAC_PI_2.to_string(),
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

/// Closed pre-shape of a grasp type: per dataset joint, the fraction of its range to aim for.
/// The eight types differ as the grasp taxonomy describes them (Feix et al.): which fingers
/// close and how far, how the distal joints bend against the proximal ones, how far apart the
/// fingers spread and where the thumb goes ([`PRESHAPE_MIN_DISTANCE_DEG`] apart pairwise).
pub(super) fn closed_preshape(hand: HandKind, grasp: u8) -> Vec<f64> {
    match hand {
        HandKind::Shadow => {
            // Per finger (first, middle, ring, little): J4 spread (0.5 straight), J3 at the
            // knuckle, J2 and J1 at the middle and end joints; the thumb THJ5..THJ1.
            type F = [f64; 4];
            let (ff, mf, rf, lf, th): (F, F, F, F, [f64; 5]) = match grasp {
                // Tripod: thumb, index and middle pads; ring and little half closed.
                1 => (
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.45, 0.45, 0.45],
                    [0.5, 0.4, 0.4, 0.4],
                    [0.7, 0.9, 0.5, 0.5, 0.6],
                ),
                // Palmar pinch: thumb and index pads, the others flexed into the palm.
                2 => (
                    [0.5, 0.9, 0.9, 0.9],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.75, 0.9, 0.5, 0.5, 0.7],
                ),
                // Lateral: the thumb, adducted, presses on the side of the index.
                3 => (
                    [0.5, 0.8, 0.8, 0.8],
                    [0.5, 0.8, 0.8, 0.8],
                    [0.5, 0.8, 0.8, 0.8],
                    [0.5, 0.8, 0.8, 0.8],
                    [0.3, 0.5, 0.5, 0.6, 0.7],
                ),
                // Writing tripod: thumb and index pads, the object resting on the middle
                // finger, which curls with ring and little.
                4 => (
                    [0.65, 0.75, 0.6, 0.6],
                    [0.35, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.65, 0.85, 0.5, 0.4, 0.5],
                ),
                // Parallel extension: flexed knuckles, straight fingers, thumb opposed.
                5 => (
                    [0.5, 0.75, 0.15, 0.15],
                    [0.5, 0.75, 0.15, 0.15],
                    [0.5, 0.75, 0.15, 0.15],
                    [0.5, 0.75, 0.15, 0.15],
                    [0.7, 0.9, 0.5, 0.5, 0.3],
                ),
                // Adduction grip: between the sides of index and middle, spread apart then
                // closing; ring and little curled.
                6 => (
                    [0.2, 0.4, 0.3, 0.3],
                    [0.8, 0.4, 0.3, 0.3],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.5, 0.95, 0.95, 0.95],
                    [0.4, 0.4, 0.5, 0.5, 0.7],
                ),
                // Tip pinch: index and thumb tips, the others straight.
                7 => (
                    [0.5, 0.7, 0.95, 0.95],
                    [0.5, 0.2, 0.2, 0.2],
                    [0.5, 0.2, 0.2, 0.2],
                    [0.5, 0.2, 0.2, 0.2],
                    [0.75, 0.95, 0.5, 0.5, 0.9],
                ),
                // Lateral tripod: thumb on index and middle sides, ring and little half closed.
                _ => (
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.85, 0.85, 0.85],
                    [0.5, 0.6, 0.6, 0.6],
                    [0.5, 0.6, 0.6, 0.6],
                    [0.35, 0.55, 0.5, 0.6, 0.75],
                ),
            };
            let mut v = Vec::with_capacity(21);
            for f in [ff, mf, rf, lf] {
                v.extend(f);
            }
            v.extend(th);
            v
        }
        HandKind::ICub => {
            // hand_finger (the fingers' adduction: 0 spread apart, 1 together), thumb
            // oppose/proximal/distal, index proximal/distal, middle proximal/distal, pinky
            // (ring and little together). The adduction grip spreads index and middle apart
            // for the object to sit between them; lateral and parallel extension keep the
            // fingers together.
            let (spread, thumb, index, middle, pinky): (f64, [f64; 3], [f64; 2], [f64; 2], f64) =
                match grasp {
                    1 => (0.5, [0.9, 0.6, 0.6], [0.9, 0.9], [0.9, 0.9], 0.4),
                    2 => (0.5, [0.9, 0.6, 0.7], [0.9, 0.9], [0.95, 0.95], 0.95),
                    3 => (0.9, [0.3, 0.6, 0.6], [0.8, 0.8], [0.8, 0.8], 0.8),
                    4 => (0.3, [0.8, 0.6, 0.5], [0.75, 0.6], [0.95, 0.95], 0.95),
                    5 => (0.9, [0.9, 0.5, 0.3], [0.75, 0.15], [0.75, 0.15], 0.6),
                    6 => (0.1, [0.4, 0.4, 0.5], [0.4, 0.3], [0.4, 0.3], 0.95),
                    7 => (0.5, [0.95, 0.7, 0.9], [0.7, 0.95], [0.2, 0.2], 0.2),
                    _ => (0.7, [0.35, 0.6, 0.7], [0.85, 0.85], [0.85, 0.85], 0.6),
                };
            vec![
                spread, thumb[0], thumb[1], thumb[2], index[0], index[1], middle[0], middle[1],
                pinky,
            ]
        }
    }
}

/// The least RMS difference (degrees over the hand's joints) between the closed pre-shapes of
/// any two grasp types, on either hand (tested).
pub const PRESHAPE_MIN_DISTANCE_DEG: f64 = 10.0;

/// Open pre-shape: fingers nearly straight, thumb part-way opposed.
pub(super) fn open_preshape(hand: HandKind, closed: &[f64]) -> Vec<f64> {
    match hand {
        HandKind::Shadow => {
            let mut v: Vec<f64> = closed.iter().map(|c| 0.12 * c).collect();
            for j in [0, 4, 8, 12, 18] {
                v[j] = closed[j]; // abduction and THJ3 stay where the grasp wants them
            }
            v[16] = closed[16];
            v[17] = 0.5 * closed[17];
            v
        }
        HandKind::ICub => {
            let mut v: Vec<f64> = closed.iter().map(|c| 0.1 * c).collect();
            v[0] = closed[0];
            v[1] = closed[1];
            v
        }
    }
}

/// Whether a dataset joint closes the hand when its angle grows (abduction joints do not).
pub(super) fn is_flexion(hand: HandKind, j: usize) -> bool {
    match hand {
        HandKind::Shadow => !matches!(j, 0 | 4 | 8 | 12 | 16 | 18),
        HandKind::ICub => j != 0,
    }
}

/// The targets that hold a recorded posture: flexion joints aim [`SQUEEZE_DEG`] further.
pub fn squeeze_targets(hand: HandKind, degrees: &[f64]) -> Vec<f64> {
    squeeze_targets_by(hand, degrees, SQUEEZE_DEG)
}

/// [`squeeze_targets`] with another squeeze (degrees).
pub fn squeeze_targets_by(hand: HandKind, degrees: &[f64], squeeze_deg: f64) -> Vec<f64> {
    hand.spec()
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let extra = if is_flexion(hand, j) {
                squeeze_deg
            } else {
                0.0
            };
            (degrees[j] + extra).clamp(joint.min_deg, joint.max_deg)
        })
        .collect()
}
