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

    /// Every parameter's values (row-major), in the network's order.
    pub(crate) fn param_values(&mut self) -> Vec<Vec<f32>> {
        self.net.params().iter().map(|(_, p)| p.values()).collect()
    }

    /// Replace every parameter's values, given in the order and sizes of
    /// [`Cvae::param_values`].
    pub(crate) fn set_param_values(&mut self, values: &[Vec<f32>]) {
        for ((_, mut p), v) in self.net.params().into_iter().zip(values) {
            p.set(v);
        }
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

    /// ∂/∂z of Σ decode(z, c) ⊙ `upstream` (n × D, training scale): the decoder's
    /// vector–Jacobian product at `z`, n × d_z.
    pub fn decode_pullback(
        &self,
        z: &DMatrix<f64>,
        objects: &[u8],
        upstream: &DMatrix<f64>,
    ) -> Result<DMatrix<f64>, ModelError> {
        self.check(z, self.sizes().dz, "latent columns", objects)?;
        self.check(upstream, self.sizes().d, "gradient columns", objects)?;
        let g = self.net.decode_pullback(
            self.matrix(z),
            self.conditions_tensor(objects)?,
            self.matrix(upstream),
        );
        Ok(to_matrix(&g, z.nrows(), self.sizes().dz))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The decoder's pullback (dfdx's autodiff with respect to the codes) against central
    /// finite differences of `decode`, on a random network: ⟨upstream, ∂decode/∂z_rc⟩.
    #[test]
    fn the_decoder_pullback_matches_finite_differences() {
        let sizes = Sizes {
            d: 5,
            c: 3,
            dz: 3,
            hidden: vec![8, 6],
        };
        let cvae = Cvae::new(sizes, vec![2, 7, 9], 11);
        let z = DMatrix::from_row_slice(
            4,
            3,
            &[
                0.3, -0.5, 1.1, -1.2, 0.2, 0.0, 0.7, 0.9, -0.4, 0.0, 0.0, 0.5,
            ],
        );
        let objects = [2, 7, 9, 7];
        let up = DMatrix::from_fn(4, 5, |r, c| ((r * 5 + c) as f64 * 0.37).sin());
        let g = cvae.decode_pullback(&z, &objects, &up).expect("pullback");
        assert_eq!(g.shape(), (4, 3));
        let h = 1e-2;
        for r in 0..4 {
            for c in 0..3 {
                let at = |d: f64| {
                    let mut zz = z.clone();
                    zz[(r, c)] += d;
                    cvae.decode(&zz, &objects)
                        .expect("decodes")
                        .component_mul(&up)
                        .sum()
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                assert!(
                    (fd - g[(r, c)]).abs() < 2e-3 + 1e-2 * fd.abs(),
                    "z[{r},{c}]: autodiff {} vs finite difference {fd}",
                    g[(r, c)]
                );
            }
        }
        // Negative control: the rows of another object condition give another gradient.
        let other = cvae
            .decode_pullback(&z, &[9, 9, 2, 2], &up)
            .expect("pullback");
        assert!((&other - &g).abs().max() > 1e-3);
    }
}
