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
