//! The one API the rest of the workbench uses for a synergy model of any kind ([`Model`]),
//! the codes it gives ([`Encoding`]) and why a call fails ([`ModelError`]).

use nalgebra::DMatrix;

use super::{Cvae, Pca};

/// The latent distribution of a batch of grasps: mean and standard deviation, n × d_z each.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoding {
    /// μ, the code used for paths and metric terms.
    pub mu: DMatrix<f64>,
    /// σ (all zeros for PCA).
    pub sigma: DMatrix<f64>,
}

/// Why a model call failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// An object the model has no condition for.
    #[error("object {object} is not one of the model's conditions (objects {known:?})")]
    UnknownObject {
        /// The object id asked for.
        object: u8,
        /// The object ids the model knows.
        known: Vec<u8>,
    },
    /// A matrix with the wrong number of columns.
    #[error("expected {expected} {what}, found {found}")]
    Dimension {
        /// What the columns are.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Found count.
        found: usize,
    },
    /// Rows and object labels of different lengths.
    #[error("{rows} rows but {objects} object labels")]
    Rows {
        /// Matrix rows.
        rows: usize,
        /// Labels given.
        objects: usize,
    },
}

/// A synergy model of any kind.
#[derive(Clone)]
pub enum Model {
    /// Principal components.
    Pca(Pca),
    /// A conditional VAE.
    Cvae(Box<Cvae>),
}

/// Refuse a matrix of `m.ncols() != expected` columns, naming `what` they are.
fn columns(m: &DMatrix<f64>, what: &'static str, expected: usize) -> Result<(), ModelError> {
    if m.ncols() == expected {
        Ok(())
    } else {
        Err(ModelError::Dimension {
            what,
            expected,
            found: m.ncols(),
        })
    }
}

impl Model {
    /// `pca` or `cvae`.
    pub fn kind(&self) -> &'static str {
        match self {
            Model::Pca(_) => "pca",
            Model::Cvae(_) => "cvae",
        }
    }

    /// Latent size d_z.
    pub fn dz(&self) -> usize {
        match self {
            Model::Pca(p) => p.dz(),
            Model::Cvae(c) => c.sizes().dz,
        }
    }

    /// Data size D.
    pub fn d(&self) -> usize {
        match self {
            Model::Pca(p) => p.mean.len(),
            Model::Cvae(c) => c.sizes().d,
        }
    }

    /// μ and σ of the codes of grasps `x` (n × D) of `objects`.
    pub fn encode(&self, x: &DMatrix<f64>, objects: &[u8]) -> Result<Encoding, ModelError> {
        match self {
            Model::Pca(p) => {
                columns(x, "grasp columns", p.mean.len())?;
                if x.nrows() != objects.len() {
                    return Err(ModelError::Rows {
                        rows: x.nrows(),
                        objects: objects.len(),
                    });
                }
                let mu = p.encode(x);
                let sigma = DMatrix::zeros(mu.nrows(), mu.ncols());
                Ok(Encoding { mu, sigma })
            }
            Model::Cvae(c) => c.encode(x, objects),
        }
    }

    /// Grasps (n × D) decoded from codes `z` (n × d_z) of `objects`.
    pub fn decode(&self, z: &DMatrix<f64>, objects: &[u8]) -> Result<DMatrix<f64>, ModelError> {
        match self {
            Model::Pca(p) => {
                columns(z, "latent columns", p.dz())?;
                Ok(p.decode(z))
            }
            Model::Cvae(c) => c.decode(z, objects),
        }
    }

    /// ∂/∂z of Σ decode(z, c) ⊙ `upstream` (n × D, training scale): the decoder's
    /// vector–Jacobian product at `z` (n × d_z). PCA's decoder is linear, so it is
    /// `upstream · W`.
    pub fn decode_pullback(
        &self,
        z: &DMatrix<f64>,
        objects: &[u8],
        upstream: &DMatrix<f64>,
    ) -> Result<DMatrix<f64>, ModelError> {
        match self {
            Model::Pca(p) => {
                columns(z, "latent columns", p.dz())?;
                columns(upstream, "gradient columns", p.mean.len())?;
                Ok(upstream * &p.components)
            }
            Model::Cvae(c) => c.decode_pullback(z, objects, upstream),
        }
    }

    /// decode(μ(x, c), c): the reconstruction used for the reconstruction error.
    pub fn reconstruct(
        &self,
        x: &DMatrix<f64>,
        objects: &[u8],
    ) -> Result<DMatrix<f64>, ModelError> {
        let e = self.encode(x, objects)?;
        self.decode(&e.mu, objects)
    }
}
