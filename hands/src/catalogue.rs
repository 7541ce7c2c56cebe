//! The label catalogues of the thesis (Appendix A): 20 objects (Table A.1) and 8 grasp types
//! (Table A.2). Ids are 1-based, as in the original tool's `labels.npy`.
//!
//! Table A.1 names each object and its size class only. The millimetre sizes below are ours,
//! chosen as typical household objects of those classes for an adult-sized hand (the Shadow
//! hand); models of the child-sized iCub hand scale them down. "Top"/"Side" and "Large
//! Side"/"Small Side" name the face the hand approaches: one physical object gives two labels.

use std::fmt;

/// The geometric primitive of an object, sizes in millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Diameter (mm).
        diameter_mm: f64,
    },
    /// An upright cylinder.
    Cylinder {
        /// Diameter (mm).
        diameter_mm: f64,
        /// Height (mm).
        height_mm: f64,
    },
    /// A rectangular box, edges sorted from longest to shortest.
    Box {
        /// Longest edge (mm).
        length_mm: f64,
        /// Middle edge (mm).
        width_mm: f64,
        /// Shortest edge (mm).
        depth_mm: f64,
    },
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Shape::Sphere { diameter_mm } => write!(f, "sphere Ø{diameter_mm} mm"),
            Shape::Cylinder {
                diameter_mm,
                height_mm,
            } => write!(f, "cylinder Ø{diameter_mm} × {height_mm} mm"),
            Shape::Box {
                length_mm,
                width_mm,
                depth_mm,
            } => write!(f, "box {length_mm} × {width_mm} × {depth_mm} mm"),
        }
    }
}

/// Which side of the object the hand approaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Approach {
    /// Any side (balls, the pen, the cube).
    Any,
    /// From the top (cylinder end face).
    Top,
    /// From the side (cylinder mantle).
    Side,
    /// Across the box's largest face.
    LargeSide,
    /// Across the box's middle face.
    MediumSide,
    /// Across the box's smallest face.
    SmallSide,
}

/// One object label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Object {
    /// 1-based id (the label in datasets).
    pub id: u8,
    /// Name as in Table A.1 (`Cylinder Top Big`).
    pub name: &'static str,
    /// The shape and its size.
    pub shape: Shape,
    /// The side the hand approaches.
    pub approach: Approach,
}

impl Object {
    /// The object's colour for renders (RGB, 0..1): the colour its Table A.1 name says (the
    /// blue, orange, red and yellow boxes), else plum, a colour neither hand nor the scenes
    /// use.
    pub fn colour(&self) -> [f64; 3] {
        let word = |w: &str| self.name.split_whitespace().any(|n| n == w);
        if word("Blue") {
            [0.15, 0.35, 0.85]
        } else if word("Orange") {
            [0.95, 0.5, 0.1]
        } else if word("Red") {
            [0.8, 0.12, 0.1]
        } else if word("Yellow") {
            [0.95, 0.82, 0.15]
        } else {
            [0.6, 0.3, 0.55]
        }
    }
}

/// One grasp-type label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GraspType {
    /// 1-based id (the label in datasets).
    pub id: u8,
    /// Name as in Table A.2.
    pub name: &'static str,
    /// How the hand holds the object.
    pub description: &'static str,
}

const fn sphere(id: u8, name: &'static str, diameter_mm: f64) -> Object {
    Object {
        id,
        name,
        shape: Shape::Sphere { diameter_mm },
        approach: Approach::Any,
    }
}

const fn cylinder(
    id: u8,
    name: &'static str,
    diameter_mm: f64,
    height_mm: f64,
    approach: Approach,
) -> Object {
    Object {
        id,
        name,
        shape: Shape::Cylinder {
            diameter_mm,
            height_mm,
        },
        approach,
    }
}

const fn cuboid(id: u8, name: &'static str, edges_mm: [f64; 3], approach: Approach) -> Object {
    Object {
        id,
        name,
        shape: Shape::Box {
            length_mm: edges_mm[0],
            width_mm: edges_mm[1],
            depth_mm: edges_mm[2],
        },
        approach,
    }
}

const BLUE_BOX: [f64; 3] = [100.0, 60.0, 30.0];
const ORANGE_BOX: [f64; 3] = [140.0, 90.0, 50.0];
const RED_BOX: [f64; 3] = [120.0, 70.0, 40.0];
const YELLOW_BOX: [f64; 3] = [80.0, 50.0, 25.0];

/// The 20 objects of Table A.1, in id order.
pub static OBJECTS: [Object; 20] = [
    sphere(1, "Ball Big", 90.0),
    sphere(2, "Ball Medium", 65.0),
    sphere(3, "Ball Small", 40.0),
    cylinder(4, "Cylinder Top Big", 80.0, 120.0, Approach::Top),
    cylinder(5, "Cylinder Side Big", 80.0, 120.0, Approach::Side),
    cylinder(6, "Cylinder Top Medium", 60.0, 100.0, Approach::Top),
    cylinder(7, "Cylinder Side Medium", 60.0, 100.0, Approach::Side),
    cylinder(8, "Cylinder Top Small", 30.0, 80.0, Approach::Top),
    cylinder(9, "Cylinder Side Small", 30.0, 80.0, Approach::Side),
    cylinder(10, "Pen", 10.0, 140.0, Approach::Any),
    cuboid(11, "Cube Small", [40.0, 40.0, 40.0], Approach::Any),
    cuboid(12, "Blue Box Large Side", BLUE_BOX, Approach::LargeSide),
    cuboid(13, "Blue Box Small Side", BLUE_BOX, Approach::SmallSide),
    cuboid(14, "Orange Box Large Side", ORANGE_BOX, Approach::LargeSide),
    cuboid(15, "Orange Box Small Side", ORANGE_BOX, Approach::SmallSide),
    cuboid(16, "Red Box Large Side", RED_BOX, Approach::LargeSide),
    cuboid(17, "Red Box Small Side", RED_BOX, Approach::SmallSide),
    cuboid(18, "Red Box Medium Side", RED_BOX, Approach::MediumSide),
    cuboid(19, "Yellow Box Small Side", YELLOW_BOX, Approach::SmallSide),
    cuboid(20, "Yellow Box Large Side", YELLOW_BOX, Approach::LargeSide),
];

/// The 8 grasp types of Table A.2, in id order.
pub static GRASP_TYPES: [GraspType; 8] = [
    GraspType {
        id: 1,
        name: "Tripod",
        description: "thumb, index and middle pads around the object",
    },
    GraspType {
        id: 2,
        name: "Palmar Pinch",
        description: "thumb and index pads, fingers flexed toward the palm",
    },
    GraspType {
        id: 3,
        name: "Lateral",
        description: "thumb pad presses the object against the side of the index",
    },
    GraspType {
        id: 4,
        name: "Writing Tripod",
        description: "thumb and index pads with the object resting on the middle finger",
    },
    GraspType {
        id: 5,
        name: "Parallel Extension",
        description: "thumb opposed to the extended, adducted fingers",
    },
    GraspType {
        id: 6,
        name: "Adduction Grip",
        description: "object held between the sides of index and middle",
    },
    GraspType {
        id: 7,
        name: "Tip Pinch",
        description: "thumb and index fingertips",
    },
    GraspType {
        id: 8,
        name: "Lateral Tripod",
        description: "thumb against the index side with the middle finger supporting",
    },
];

/// The object with a 1-based id, if it exists.
pub fn object(id: u8) -> Option<&'static Object> {
    OBJECTS.get(usize::from(id).checked_sub(1)?)
}

/// The grasp type with a 1-based id, if it exists.
pub fn grasp_type(id: u8) -> Option<&'static GraspType> {
    GRASP_TYPES.get(usize::from(id).checked_sub(1)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_one_based_and_dense() {
        for (i, o) in OBJECTS.iter().enumerate() {
            assert_eq!(usize::from(o.id), i + 1);
        }
        for (i, g) in GRASP_TYPES.iter().enumerate() {
            assert_eq!(usize::from(g.id), i + 1);
        }
        assert_eq!(object(0), None);
        assert_eq!(object(21), None);
        assert_eq!(object(10).map(|o| o.name), Some("Pen"));
        assert_eq!(grasp_type(8).map(|g| g.name), Some("Lateral Tripod"));
        assert_eq!(grasp_type(9), None);
    }

    #[test]
    fn box_edges_are_sorted_and_sizes_positive() {
        for o in &OBJECTS {
            match o.shape {
                Shape::Sphere { diameter_mm } => assert!(diameter_mm > 0.0),
                Shape::Cylinder {
                    diameter_mm,
                    height_mm,
                } => assert!(diameter_mm > 0.0 && height_mm > 0.0),
                Shape::Box {
                    length_mm,
                    width_mm,
                    depth_mm,
                } => assert!(length_mm >= width_mm && width_mm >= depth_mm && depth_mm > 0.0),
            }
        }
    }
}
