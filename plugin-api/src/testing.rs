//! Datasets in memory for plugin unit tests: build one from rows and object ids, then call
//! your [`crate::MetricPlugin`] on [`TestData::view`].

use abi_stable::std_types::{RSlice, RStr};

use crate::{DatasetView, Params};

/// Rows (training scale) and labels owned by the test.
#[derive(Debug, Clone)]
pub struct TestData {
    d: usize,
    values: Vec<f64>,
    objects: Vec<u8>,
    grasps: Vec<u8>,
    names: Vec<RStr<'static>>,
    joints: Vec<RStr<'static>>,
}

impl TestData {
    /// One row per grasp, all of the same length, with the object id of each.
    pub fn new(rows: &[&[f64]], objects: &[u8]) -> Self {
        let d = rows.first().map_or(0, |r| r.len());
        assert!(
            rows.iter().all(|r| r.len() == d),
            "rows of different lengths"
        );
        assert_eq!(rows.len(), objects.len(), "one object id per row");
        Self {
            d,
            values: rows.iter().flat_map(|r| r.iter().copied()).collect(),
            objects: objects.to_vec(),
            grasps: vec![1; objects.len()],
            names: (1..=20).map(|_| RStr::from_str("object")).collect(),
            joints: (0..d).map(|_| RStr::from_str("joint")).collect(),
        }
    }

    /// The grasp type of each row (default: all 1).
    pub fn with_grasp_types(mut self, types: &[u8]) -> Self {
        assert_eq!(types.len(), self.objects.len(), "one grasp type per row");
        self.grasps = types.to_vec();
        self
    }

    /// The joint names, in column order (default: all `joint`).
    pub fn with_joint_names(mut self, names: &[&'static str]) -> Self {
        assert_eq!(names.len(), self.d, "one name per column");
        self.joints = names.iter().map(|n| RStr::from_str(n)).collect();
        self
    }

    /// The view a plugin receives (degrees equal the values here).
    pub fn view(&self) -> DatasetView<'_> {
        DatasetView {
            n: self.objects.len(),
            d: self.d,
            values: RSlice::from_slice(&self.values),
            degrees: RSlice::from_slice(&self.values),
            objects: RSlice::from_slice(&self.objects),
            grasp_types: RSlice::from_slice(&self.grasps),
            object_names: RSlice::from_slice(&self.names),
            joint_names: RSlice::from_slice(&self.joints),
        }
    }
}

/// Parameters from `(name, value)` pairs.
pub fn params(pairs: &[(&str, f64)]) -> Params {
    Params(pairs.iter().map(|(n, v)| (n.to_string(), *v)).collect())
}
