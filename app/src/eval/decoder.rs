//! The decoder a path is drawn through, and the smoothness of what it decodes.
//!
//! The vocabulary every path algorithm shares ([`Decoder`], [`accumulated_smoothness`]), kept
//! below `paths` and `geodesic` so neither imports the other for it. A decoder maps latent
//! points to grasps in degrees under one fixed object condition.

use nalgebra::{DMatrix, DVector};

use crate::model::checkpoint::TrainedModel;

/// Maps latent points (rows) to grasps in degrees (rows), for one fixed object condition.
pub trait Decoder {
    /// Decode every row of `z`.
    fn decode(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, String>;

    /// The vector–Jacobian product at `z`: for `upstream` = ∂L/∂decode(z) (rows, per degree),
    /// ∂L/∂z (rows). The geodesic's gradient comes through it.
    fn pullback(&self, z: &DMatrix<f64>, upstream: &DMatrix<f64>) -> Result<DMatrix<f64>, String>;
}

/// Σ of the distances between consecutive rows.
pub fn accumulated_smoothness(grasps: &DMatrix<f64>) -> f64 {
    (1..grasps.nrows())
        .map(|k| (grasps.row(k) - grasps.row(k - 1)).norm())
        .sum()
}

/// A trained model's decoder under one object's condition, in degrees.
pub struct ModelDecoder<'a> {
    /// The model.
    pub model: &'a TrainedModel,
    /// The condition (object id).
    pub object: u8,
}

impl Decoder for ModelDecoder<'_> {
    fn decode(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
        Ok(self
            .model
            .decode_degrees(z, &vec![self.object; z.nrows()])?)
    }

    fn pullback(&self, z: &DMatrix<f64>, upstream: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
        Ok(self
            .model
            .decode_degrees_pullback(z, &vec![self.object; z.nrows()], upstream)?)
    }
}

/// An identity decoder (codes are grasps), for tests and for reasoning about paths.
#[derive(Debug, Clone, Copy, Default)]
pub struct IdentityDecoder;

impl Decoder for IdentityDecoder {
    fn decode(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
        Ok(z.clone())
    }

    fn pullback(&self, _: &DMatrix<f64>, upstream: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
        Ok(upstream.clone())
    }
}

/// A linear decoder `x = A z + b`, for tests.
#[derive(Debug, Clone)]
pub struct LinearDecoder {
    /// D × d_z.
    pub a: DMatrix<f64>,
    /// D.
    pub b: DVector<f64>,
}

impl Decoder for LinearDecoder {
    fn decode(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
        let mut x = z * self.a.transpose();
        for mut row in x.row_iter_mut() {
            row += self.b.transpose();
        }
        Ok(x)
    }

    fn pullback(&self, _: &DMatrix<f64>, upstream: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
        Ok(upstream * &self.a)
    }
}
