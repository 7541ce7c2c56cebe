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
    /// G for a latent size, d_z × d_z (checked by the caller: see [`check_or_project`]).
    fn tensor(&self, input: &MetricInput<'_>, dz: usize) -> Result<DMatrix<f64>, String>;
    /// [`Self::tensor`], stopped early when `cancel` is set (a plugin's worker is killed).
    fn tensor_cancellable(
        &self,
        input: &MetricInput<'_>,
        dz: usize,
        cancel: &std::sync::atomic::AtomicBool,
    ) -> Result<DMatrix<f64>, String> {
        let _ = cancel;
        self.tensor(input, dz)
    }
    /// The file it was loaded from, for a plugin.
    fn source(&self) -> Option<String> {
        None
    }
    /// The SHA-256 (hex) of that file.
    fn source_sha256(&self) -> Option<String> {
        None
    }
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

/// Relative floor for eigenvalues when projecting onto the SPD cone: λ ≥ ε · λ_max.
pub const PROJECTION_EPS: f64 = 1e-6;

/// Check G ([`check_tensor`]); a G that is only not positive definite is, unless `strict`,
/// replaced by the nearest SPD matrix with eigenvalues clamped at ε·λ_max, and a warning
/// with the eigenvalues before and after comes back with it.
pub fn check_or_project(
    g: DMatrix<f64>,
    dz: usize,
    strict: bool,
) -> Result<(DMatrix<f64>, Option<String>), String> {
    match check_tensor(&g, dz) {
        Ok(()) => Ok((g, None)),
        Err(e) if strict || !e.starts_with("G is not positive definite") => Err(e),
        Err(_) => {
            let eig = g.clone().symmetric_eigen();
            let before: Vec<f64> = eig.eigenvalues.iter().copied().collect();
            let max = before.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if max <= 0.0 {
                return Err(format!(
                    "G has no positive eigenvalue ({before:?}): it cannot be projected to a metric and is refused"
                ));
            }
            let floor = PROJECTION_EPS * max;
            let clamped = eig.eigenvalues.map(|l| l.max(floor));
            let projected =
                &eig.eigenvectors * DMatrix::from_diagonal(&clamped) * eig.eigenvectors.transpose();
            // Symmetrise away rounding.
            let projected = (&projected + projected.transpose()) * 0.5;
            let warning = format!(
                "G is not positive definite (eigenvalues {}); projected to the nearest SPD matrix \
                 with eigenvalues clamped at {floor:.3e} ({})",
                fmt_list(&before),
                fmt_list(clamped.as_slice())
            );
            Ok((projected, Some(warning)))
        }
    }
}

/// Ascending, 4 decimals (scientific below 1e-3).
fn fmt_list(v: &[f64]) -> String {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let items: Vec<String> = v
        .iter()
        .map(|x| {
            if x.abs() >= 1e-3 || *x == 0.0 {
                format!("{x:.4}")
            } else {
                format!("{x:.2e}")
            }
        })
        .collect();
    format!("[{}]", items.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_clamps_negative_eigenvalues_and_keeps_the_rest() {
        // Eigenvalues 3 and -1, eigenvectors (1, 1)/√2 and (1, -1)/√2.
        let g = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let (p, warning) = check_or_project(g.clone(), 2, false).expect("projects");
        let warning = warning.expect("warns");
        assert!(
            warning.contains("eigenvalues [-1.0000, 3.0000]"),
            "{warning}"
        );
        // P = 3 v1 v1ᵀ + 3e-6 v2 v2ᵀ.
        let e = 3e-6;
        let expected = DMatrix::from_row_slice(
            2,
            2,
            &[
                (3.0 + e) / 2.0,
                (3.0 - e) / 2.0,
                (3.0 - e) / 2.0,
                (3.0 + e) / 2.0,
            ],
        );
        assert!((p - expected).abs().max() < 1e-12);
        assert!(check_or_project(g.clone(), 2, true)
            .unwrap_err()
            .contains("not positive definite"));
        assert!(check_or_project(-DMatrix::<f64>::identity(2, 2), 2, false)
            .unwrap_err()
            .contains("no positive eigenvalue"));
        let (same, none) = check_or_project(DMatrix::identity(2, 2), 2, false).expect("ok");
        assert_eq!((same, none), (DMatrix::identity(2, 2), None));
    }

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
