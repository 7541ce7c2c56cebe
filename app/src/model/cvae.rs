//! The Conditional VAE behind the [`super::Model`] API: inputs and outputs are `nalgebra`
//! matrices of `f64` in the training scale, one grasp (or code) per row; dfdx stays inside.

use std::collections::HashMap;

use dfdx::prelude::*;
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::network::{Mat, Network, Param, Sizes};
use super::{Encoding, ModelError};

/// A CVAE: the network and the object ids its conditions stand for.
#[derive(Clone)]
pub struct Cvae {
    pub(crate) net: Network,
    /// Object id of each condition index (the one-hot position).
    conditions: Vec<u8>,
}

/// A named parameter tensor on the host: shape and row-major values.
pub(crate) type NamedTensor = (String, Vec<usize>, Vec<f32>);

impl Cvae {
    /// A freshly initialised CVAE (seeded) for these sizes; `conditions` lists the object id of
    /// each condition, so `sizes.c == conditions.len()`.
    pub fn new(sizes: Sizes, conditions: Vec<u8>, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        Self {
            net: Network::new(sizes, &mut rng),
            conditions,
        }
    }

    /// The sizes.
    pub fn sizes(&self) -> &Sizes {
        &self.net.sizes
    }

    /// Object id of each condition.
    pub fn conditions(&self) -> &[u8] {
        &self.conditions
    }

    /// One-hot rows (n × C, row-major) for object ids.
    pub(crate) fn one_hot(&self, objects: &[u8]) -> Result<Vec<f32>, ModelError> {
        let c = self.conditions.len();
        let mut out = vec![0.0; objects.len() * c];
        for (i, o) in objects.iter().enumerate() {
            let k = self.conditions.iter().position(|x| x == o).ok_or_else(|| {
                ModelError::UnknownObject {
                    object: *o,
                    known: self.conditions.clone(),
                }
            })?;
            out[i * c + k] = 1.0;
        }
        Ok(out)
    }

    fn matrix(&self, m: &DMatrix<f64>) -> Mat {
        let data: Vec<f32> = (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)] as f32))
            .collect();
        self.net.dev.tensor_from_vec(data, (m.nrows(), m.ncols()))
    }

    fn conditions_tensor(&self, objects: &[u8]) -> Result<Mat, ModelError> {
        let c = self.conditions.len();
        Ok(self
            .net
            .dev
            .tensor_from_vec(self.one_hot(objects)?, (objects.len(), c)))
    }

    fn check(
        &self,
        m: &DMatrix<f64>,
        cols: usize,
        what: &'static str,
        objects: &[u8],
    ) -> Result<(), ModelError> {
        if m.ncols() != cols {
            return Err(ModelError::Dimension {
                what,
                expected: cols,
                found: m.ncols(),
            });
        }
        if m.nrows() != objects.len() {
            return Err(ModelError::Rows {
                rows: m.nrows(),
                objects: objects.len(),
            });
        }
        Ok(())
    }

    /// μ and σ of q(z | x, c).
    pub fn encode(&self, x: &DMatrix<f64>, objects: &[u8]) -> Result<Encoding, ModelError> {
        self.check(x, self.sizes().d, "grasp columns", objects)?;
        let (mu, logvar) = self
            .net
            .encode(self.matrix(x), self.conditions_tensor(objects)?);
        let n = x.nrows();
        let dz = self.sizes().dz;
        let mu = to_matrix(&mu.as_vec(), n, dz);
        let sigma = to_matrix(&logvar.as_vec(), n, dz).map(|lv| (0.5 * lv).exp());
        Ok(Encoding { mu, sigma })
    }

    /// The decoder's mean output for codes `z` and conditions.
    pub fn decode(&self, z: &DMatrix<f64>, objects: &[u8]) -> Result<DMatrix<f64>, ModelError> {
        self.check(z, self.sizes().dz, "latent columns", objects)?;
        let x = self
            .net
            .decode(self.matrix(z), self.conditions_tensor(objects)?);
        Ok(to_matrix(&x.as_vec(), z.nrows(), self.sizes().d))
    }

    /// Every parameter by name, with its shape and values.
    pub(crate) fn named_tensors(&mut self) -> Vec<NamedTensor> {
        self.net
            .params()
            .into_iter()
            .map(|(name, p)| match p {
                Param::Matrix(t) => {
                    let (r, c) = *t.shape();
                    (name, vec![r, c], t.as_vec())
                }
                Param::Vector(t) => (name, vec![t.shape().0], t.as_vec()),
            })
            .collect()
    }

    /// Rebuild from named tensors (a checkpoint); every expected tensor must be present with
    /// its exact shape.
    pub(crate) fn from_named(
        sizes: Sizes,
        conditions: Vec<u8>,
        mut tensors: HashMap<String, (Vec<usize>, Vec<f32>)>,
    ) -> Result<Self, String> {
        let mut model = Self::new(sizes, conditions, 0);
        for (name, p) in model.net.params() {
            let (shape, values) = tensors
                .remove(&name)
                .ok_or_else(|| format!("tensor '{name}' is missing"))?;
            let expected: Vec<usize> = match &p {
                Param::Matrix(t) => vec![t.shape().0, t.shape().1],
                Param::Vector(t) => vec![t.shape().0],
            };
            if shape != expected {
                return Err(format!(
                    "tensor '{name}' has shape {shape:?}, the manifest's sizes need {expected:?}"
                ));
            }
            match p {
                Param::Matrix(t) => t.copy_from(&values),
                Param::Vector(t) => t.copy_from(&values),
            }
        }
        if let Some(extra) = tensors.keys().next() {
            return Err(format!(
                "unexpected tensor '{extra}' (not part of these sizes)"
            ));
        }
        Ok(model)
    }
}

pub(crate) fn to_matrix(row_major: &[f32], rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| f64::from(row_major[i * cols + j]))
}
