//! The metric tensor G of the latent space, and where it comes from.
//!
//! The loss compares latent *geodesic* distances `g(z_i, z_j) = sqrt((z_i − z_j)ᵀ G (z_i − z_j))`
//! with real-space ones. A [`Metric`] computes G (d_z × d_z, symmetric positive definite) from
//! the prepared dataset; the identity ([`Euclidean`]) is built in, plugin metrics implement the
//! same trait.

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use crate::dataset::prepare::Prepared;
use crate::dataset::Dataset;

/// What a metric sees: the dataset in degrees and its §4.1 preparation (training scale).
pub struct MetricInput<'a> {
    /// The dataset (degrees, labels).
    pub dataset: &'a Dataset,
    /// Its preparation: scaled values, centres, distance matrix.
    pub prepared: &'a Prepared,
}

/// A source of the metric tensor G.
pub trait Metric: Send + Sync {
    /// Short name (`euclidean`, or the plugin's name).
    fn name(&self) -> String;
    /// Version text (`builtin`, or the plugin's version).
    fn version(&self) -> String;
    /// The parameter values used, for the run record.
    fn params(&self) -> BTreeMap<String, f64>;
    /// G for a latent size, d_z × d_z.
    fn tensor(&self, input: &MetricInput<'_>, dz: usize) -> Result<DMatrix<f64>, String>;
}

/// The identity metric: geodesic distance is the Euclidean one.
#[derive(Debug, Clone, Copy, Default)]
pub struct Euclidean;

impl Metric for Euclidean {
    fn name(&self) -> String {
        "euclidean".into()
    }
    fn version(&self) -> String {
        "builtin".into()
    }
    fn params(&self) -> BTreeMap<String, f64> {
        BTreeMap::new()
    }
    fn tensor(&self, _: &MetricInput<'_>, dz: usize) -> Result<DMatrix<f64>, String> {
        Ok(DMatrix::identity(dz, dz))
    }
}

/// Check that G is a usable metric tensor: d_z × d_z, finite, symmetric (relative 1e-9) and
/// positive definite (Cholesky succeeds).
pub fn check_tensor(g: &DMatrix<f64>, dz: usize) -> Result<(), String> {
    if g.shape() != (dz, dz) {
        return Err(format!(
            "G must be {dz}×{dz}, got {}×{}",
            g.nrows(),
            g.ncols()
        ));
    }
    if let Some(v) = g.iter().find(|v| !v.is_finite()) {
        return Err(format!("G has a non-finite entry ({v})"));
    }
    let scale = g
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for i in 0..dz {
        for j in (i + 1)..dz {
            if (g[(i, j)] - g[(j, i)]).abs() > 1e-9 * scale {
                return Err(format!(
                    "G is not symmetric: G[{i},{j}] = {} but G[{j},{i}] = {}",
                    g[(i, j)],
                    g[(j, i)]
                ));
            }
        }
    }
    if g.clone().cholesky().is_none() {
        let eig = g.clone().symmetric_eigenvalues();
        return Err(format!(
            "G is not positive definite: eigenvalues {:?}",
            eig.as_slice()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_size_symmetry_and_definiteness() {
        assert!(check_tensor(&DMatrix::identity(3, 3), 3).is_ok());
        assert!(check_tensor(&DMatrix::identity(2, 2), 3)
            .unwrap_err()
            .contains("must be 3×3"));
        let asym = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.4, 1.0]);
        assert!(check_tensor(&asym, 2)
            .unwrap_err()
            .contains("not symmetric"));
        // Eigenvalues 3 and -1.
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(check_tensor(&indefinite, 2)
            .unwrap_err()
            .contains("not positive definite"));
        let nan = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert!(check_tensor(&nan, 1).unwrap_err().contains("non-finite"));
    }
}
