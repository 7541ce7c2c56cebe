//! The PCA baseline ("eigengrasps"): the top d_z principal directions of the training data.
//!
//! Codes are `z = (x − mean) W` with W the D × d_z matrix of eigenvectors of the covariance,
//! by decreasing eigenvalue; `decode(z) = z Wᵀ + mean`. Conditions are ignored and σ is 0. At
//! d_z = D the reconstruction is exact up to rounding.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// A fitted PCA.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// Mean of the training data (training scale), length D.
    pub mean: DVector<f64>,
    /// D × d_z principal directions, by decreasing variance.
    pub components: DMatrix<f64>,
    /// Variance along each direction, length d_z.
    pub variances: DVector<f64>,
}

impl Pca {
    /// Fit to `rows` (N × D, training scale), keeping `dz` directions (1 ≤ dz ≤ D).
    pub fn fit(rows: &DMatrix<f64>, dz: usize) -> Result<Self, String> {
        let (n, d) = rows.shape();
        if dz == 0 || dz > d {
            return Err(format!(
                "PCA latent size must be 1..={d} (the data size), got {dz}"
            ));
        }
        if n < 2 {
            return Err(format!("PCA needs at least 2 grasps, got {n}"));
        }
        let mean = DVector::from_iterator(d, rows.column_iter().map(|c| c.mean()));
        let centred = DMatrix::from_fn(n, d, |i, j| rows[(i, j)] - mean[j]);
        let cov = (centred.transpose() * &centred) / (n as f64 - 1.0);
        let eig = SymmetricEigen::new(cov);
        let mut order: Vec<usize> = (0..d).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let mut components = DMatrix::zeros(d, dz);
        for (k, &i) in order.iter().take(dz).enumerate() {
            let mut v = eig.eigenvectors.column(i).clone_owned();
            // Sign convention: the largest-magnitude entry is positive, so fits are reproducible.
            let big = v.iamax();
            if v[big] < 0.0 {
                v = -v;
            }
            components.set_column(k, &v);
        }
        let variances = DVector::from_iterator(
            dz,
            order.iter().take(dz).map(|&i| eig.eigenvalues[i].max(0.0)),
        );
        Ok(Self {
            mean,
            components,
            variances,
        })
    }

    /// Latent size.
    pub fn dz(&self) -> usize {
        self.components.ncols()
    }

    /// Codes of `rows` (N × D), N × d_z.
    pub fn encode(&self, rows: &DMatrix<f64>) -> DMatrix<f64> {
        let centred = DMatrix::from_fn(rows.nrows(), rows.ncols(), |i, j| {
            rows[(i, j)] - self.mean[j]
        });
        centred * &self.components
    }

    /// Grasps (N × D) for codes (N × d_z).
    pub fn decode(&self, codes: &DMatrix<f64>) -> DMatrix<f64> {
        let mut x = codes * self.components.transpose();
        for mut row in x.row_iter_mut() {
            row += self.mean.transpose();
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_known_principal_axis() {
        // Points on the line y = 2x (plus a tiny orthogonal wiggle): the first direction is
        // (1, 2)/sqrt(5) and the variance along it dominates.
        let pts: Vec<f64> = (0..10)
            .flat_map(|i| {
                let t = i as f64;
                let w = if i % 2 == 0 { 0.01 } else { -0.01 };
                [t - 2.0 * w, 2.0 * t + w]
            })
            .collect();
        let rows = DMatrix::from_row_slice(10, 2, &pts);
        let pca = Pca::fit(&rows, 1).expect("fits");
        let v = pca.components.column(0);
        let s5 = 5f64.sqrt();
        assert!(
            (v[0] - 1.0 / s5).abs() < 2e-3 && (v[1] - 2.0 / s5).abs() < 2e-3,
            "{v}"
        );
        // Variance of t·(1,2) with t = 0..9: 5 · var(0..9) = 5 · 9.1667.
        assert!(
            (pca.variances[0] - 5.0 * 55.0 / 6.0).abs() < 1e-2,
            "{}",
            pca.variances[0]
        );
    }

    #[test]
    fn full_rank_reconstruction_is_exact_and_errors_are_clear() {
        let rows = DMatrix::from_fn(7, 3, |i, j| ((i * 3 + j) as f64 * 0.37).sin());
        let pca = Pca::fit(&rows, 3).expect("fits");
        let back = pca.decode(&pca.encode(&rows));
        assert!((back - &rows).abs().max() < 1e-12);
        assert!(Pca::fit(&rows, 4).unwrap_err().contains("1..=3"));
        assert!(Pca::fit(&rows, 0).is_err());
    }
}
