//! Geodesic regrasp paths: K latent points with fixed ends, moved by L-BFGS (a quasi-Newton
//! descent) on the
//! decoded curve energy `E = Σ ‖decode(z_{k+1}) − decode(z_k)‖²` (degrees²).
//!
//! The latent space of a decoder is a Riemannian manifold under the pull-back metric JᵀJ; the
//! discrete curves of least energy are its geodesics, the paths of least decoded motion
//! (Arvanitidis et al., "Latent Space Oddity", ICLR 2018; Shao et al., "The Riemannian
//! Geometry of Deep Generative Models", 2018). Minimising E also spaces the decoded points
//! evenly, and by Cauchy–Schwarz bounds the accumulated smoothness: AS² ≤ (K − 1)·E.
//!
//! The gradient of E reaches the latent points through the decoder's vector–Jacobian product
//! ([`Decoder::pullback`], dfdx's autodiff for a CVAE), the network's weights frozen. An
//! optional data term keeps the points near the codes of the pair's object, where the decoder
//! was trained: `P = mean over interior points of max(0, d/s − 1)²`, d the distance to the
//! nearest code of the object and s the median distance between a code and its nearest
//! neighbour. The objective is `E / E₀ + λ P` (E₀ the initial energy), descended with a
//! backtracking line search that accepts a step only when the objective falls and E stays at
//! or below E₀, so the optimised energy never exceeds the initial one and the ends never move.

use nalgebra::DMatrix;

use super::decoder::{accumulated_smoothness, Decoder};

/// Where the optimisation starts.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum GeodesicInit {
    /// The straight line in latent space (interpolation's path).
    #[default]
    Line,
    /// A*'s path through the codes, resampled to K points evenly spaced along it (the line
    /// when A* finds no path).
    AStar,
}

impl GeodesicInit {
    /// The command-line name.
    pub fn id(self) -> &'static str {
        match self {
            GeodesicInit::Line => "line",
            GeodesicInit::AStar => "a-star",
        }
    }
}

/// How to optimise a geodesic.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeodesicSettings {
    /// The initial curve.
    pub init: GeodesicInit,
    /// Stop when an iteration lowers the objective by less than this fraction of it.
    pub tolerance: f64,
    /// Stop after this many iterations even if still improving.
    pub max_iterations: usize,
    /// λ, the weight of the data term (0: the energy alone).
    pub data_weight: f64,
}

/// The default tolerance: a relative improvement of 10⁻⁴ per iteration.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;
/// The default iteration cap.
pub const DEFAULT_MAX_ITERATIONS: usize = 300;
/// The default data weight λ (chosen by measurement, see the README's geodesic section).
pub const DEFAULT_DATA_WEIGHT: f64 = 0.0;

impl Default for GeodesicSettings {
    fn default() -> Self {
        Self {
            init: GeodesicInit::Line,
            tolerance: DEFAULT_TOLERANCE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            data_weight: DEFAULT_DATA_WEIGHT,
        }
    }
}

/// What the optimisation did to one path.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GeodesicReport {
    /// The initial curve actually used (A* falls back to the line when it finds no path).
    pub init: GeodesicInit,
    /// Curve energy of the initial curve, degrees².
    pub energy_before: f64,
    /// Curve energy of the optimised curve, degrees² (≤ `energy_before`).
    pub energy_after: f64,
    /// Accumulated smoothness of the initial curve, degrees.
    pub smoothness_before: f64,
    /// The data term P of the initial curve (mean squared excess over one code spacing).
    pub off_data_before: f64,
    /// The data term P of the optimised curve.
    pub off_data_after: f64,
    /// Iterations run (accepted steps).
    pub iterations: usize,
    /// Whether it stopped on the tolerance (or at a stationary point) rather than the cap.
    pub converged: bool,
}

/// An optimised curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Geodesic {
    /// The latent points (rows), the ends those of the initial curve.
    pub latent: DMatrix<f64>,
    /// Their decoded grasps, degrees (rows).
    pub grasps: DMatrix<f64>,
    /// What happened.
    pub report: GeodesicReport,
}

/// Σ ‖x_{k+1} − x_k‖² over consecutive rows.
pub fn curve_energy(x: &DMatrix<f64>) -> f64 {
    (1..x.nrows())
        .map(|k| (x.row(k) - x.row(k - 1)).norm_squared())
        .sum()
}

/// ∂E/∂x_k = 2(x_k − x_{k−1}) − 2(x_{k+1} − x_k), the missing neighbour's term left out at
/// the ends.
fn energy_gradient_x(x: &DMatrix<f64>) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(x.nrows(), x.ncols());
    for k in 1..x.nrows() {
        let d = x.row(k) - x.row(k - 1);
        let mut row = g.row_mut(k);
        row += 2.0 * &d;
        let mut prev = g.row_mut(k - 1);
        prev -= 2.0 * &d;
    }
    g
}

/// The codes a path should stay near, with their typical spacing.
pub struct DataRegion {
    /// The codes (rows).
    codes: DMatrix<f64>,
    /// Median distance from a code to its nearest other code (> 0).
    spacing: f64,
}

impl DataRegion {
    /// The region of `codes` (rows); `None` with fewer than two distinct codes.
    pub fn of(codes: DMatrix<f64>) -> Option<Self> {
        let n = codes.nrows();
        let mut nearest: Vec<f64> = (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i)
                    .map(|j| (codes.row(i) - codes.row(j)).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .filter(|d| d.is_finite())
            .collect();
        nearest.sort_by(f64::total_cmp);
        let spacing = *nearest.get(nearest.len() / 2)?;
        (spacing > 0.0).then_some(Self { codes, spacing })
    }

    /// The nearest code to `z` and the distance to it.
    fn nearest(&self, z: &[f64]) -> (usize, f64) {
        (0..self.codes.nrows())
            .map(|j| {
                let d2: f64 = z
                    .iter()
                    .enumerate()
                    .map(|(c, v)| (v - self.codes[(j, c)]).powi(2))
                    .sum();
                (j, d2.sqrt())
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0))
    }

    /// P over the interior rows of `z`, and its gradient (zero on the ends).
    fn penalty(&self, z: &DMatrix<f64>) -> (f64, DMatrix<f64>) {
        let k = z.nrows();
        let mut grad = DMatrix::zeros(k, z.ncols());
        if k <= 2 {
            return (0.0, grad);
        }
        let m = (k - 2) as f64;
        let mut p = 0.0;
        for r in 1..k - 1 {
            let row: Vec<f64> = z.row(r).iter().copied().collect();
            let (j, d) = self.nearest(&row);
            let excess = d / self.spacing - 1.0;
            if excess > 0.0 {
                p += excess * excess / m;
                // ∂/∂z of excess² = 2·excess·(z − c)/(d·s).
                let f = 2.0 * excess / (d * self.spacing * m);
                for c in 0..z.ncols() {
                    grad[(r, c)] = f * (row[c] - self.codes[(j, c)]);
                }
            }
        }
        (p, grad)
    }
}

/// Optimise the curve `init` (K × d_z, K ≥ 2; its first and last rows are the fixed ends)
/// under `decoder`, keeping it near `region` when the data weight is positive.
pub fn optimise(
    decoder: &dyn Decoder,
    init: DMatrix<f64>,
    init_used: GeodesicInit,
    region: Option<&DataRegion>,
    settings: &GeodesicSettings,
) -> Result<Geodesic, String> {
    let k = init.nrows();
    let mut z = init;
    let mut x = decoder.decode(&z)?;
    let energy_before = curve_energy(&x);
    let smoothness_before = accumulated_smoothness(&x);
    let lambda = if region.is_some() {
        settings.data_weight.max(0.0)
    } else {
        0.0
    };
    let penalty = |z: &DMatrix<f64>| match region {
        Some(r) if lambda > 0.0 => r.penalty(z),
        _ => (0.0, DMatrix::zeros(z.nrows(), z.ncols())),
    };
    let off_data_before = penalty(&z).0;
    let mut report = GeodesicReport {
        init: init_used,
        energy_before,
        energy_after: energy_before,
        smoothness_before,
        off_data_before,
        off_data_after: off_data_before,
        iterations: 0,
        converged: true,
    };
    // Nothing to move (two points) or nothing to lower (the decoded ends coincide).
    if k <= 2 || energy_before <= 0.0 || !energy_before.is_finite() {
        return Ok(Geodesic {
            latent: z,
            grasps: x,
            report,
        });
    }
    let e0 = energy_before;
    let objective = |energy: f64, p: f64| energy / e0 + lambda * p;
    let mut energy = energy_before;
    let mut p = off_data_before;
    let mut f = objective(energy, p);
    // A first step moves the furthest point by a tenth of the curve's mean latent spacing.
    let spacing = (1..k)
        .map(|r| (z.row(r) - z.row(r - 1)).norm())
        .sum::<f64>()
        / (k - 1) as f64;
    // L-BFGS (the last `MEMORY` steps) with a backtracking line search: the curve energy of a
    // chain of points is badly conditioned (≈ K²), where plain gradient descent crawls.
    let mut history: std::collections::VecDeque<(DMatrix<f64>, DMatrix<f64>)> =
        std::collections::VecDeque::new();
    let mut previous: Option<(DMatrix<f64>, DMatrix<f64>)> = None;
    report.converged = false;
    for _ in 0..settings.max_iterations {
        let mut grad = decoder.pullback(&z, &energy_gradient_x(&x))? / e0;
        if lambda > 0.0 {
            grad += lambda * penalty(&z).1;
        }
        grad.row_mut(0).fill(0.0);
        grad.row_mut(k - 1).fill(0.0);
        if grad.norm_squared() == 0.0 || !grad.norm_squared().is_finite() {
            report.converged = true;
            break;
        }
        if let Some((pz, pg)) = previous.take() {
            let (s, y) = (&z - pz, &grad - pg);
            if s.dot(&y) > 1e-12 * s.norm() * y.norm() {
                if history.len() == MEMORY {
                    history.pop_front();
                }
                history.push_back((s, y));
            }
        }
        // The first step, and any after a reset, moves the furthest point by a tenth of the
        // curve's mean latent spacing along −∇.
        let steepest = |grad: &DMatrix<f64>| {
            let biggest = grad.row_iter().map(|r| r.norm()).fold(0.0, f64::max);
            -(0.1 * spacing.max(1e-9) / biggest) * grad
        };
        let mut direction = if history.is_empty() {
            steepest(&grad)
        } else {
            lbfgs_direction(&grad, &history)
        };
        if grad.dot(&direction) >= 0.0 {
            history.clear();
            direction = steepest(&grad);
        }
        let slope = grad.dot(&direction);
        // Backtracking (Armijo, c = 10⁻⁴) under the constraint E ≤ E₀.
        let mut accepted = None;
        let mut t = 1.0;
        for _ in 0..40 {
            let trial = &z + t * &direction;
            let tx = decoder.decode(&trial)?;
            let te = curve_energy(&tx);
            let tp = penalty(&trial).0;
            let tf = objective(te, tp);
            if tf.is_finite() && tf <= f + 1e-4 * t * slope && te <= e0 {
                accepted = Some((trial, tx, te, tp, tf));
                break;
            }
            t *= 0.5;
        }
        let Some((nz, nx, ne, np, nf)) = accepted else {
            if history.is_empty() {
                // Not even a steepest-descent step lowers the objective: a stationary point
                // at this precision.
                report.converged = true;
                break;
            }
            // The quasi-Newton model misled; start it afresh from the gradient.
            history.clear();
            continue;
        };
        let gain = f - nf;
        previous = Some((z, grad));
        (z, x, energy, p, f) = (nz, nx, ne, np, nf);
        report.iterations += 1;
        if gain < settings.tolerance * f.abs().max(f64::MIN_POSITIVE) {
            report.converged = true;
            break;
        }
    }
    report.energy_after = energy;
    report.off_data_after = p;
    Ok(Geodesic {
        latent: z,
        grasps: x,
        report,
    })
}

/// Steps of history L-BFGS keeps.
const MEMORY: usize = 8;

/// L-BFGS's two-loop recursion: −H ∇ for the inverse-Hessian estimate H of the (s, y) pairs,
/// oldest first, scaled by sᵀy / yᵀy of the newest.
fn lbfgs_direction(
    grad: &DMatrix<f64>,
    history: &std::collections::VecDeque<(DMatrix<f64>, DMatrix<f64>)>,
) -> DMatrix<f64> {
    let mut q = grad.clone();
    let mut alphas = Vec::with_capacity(history.len());
    for (s, y) in history.iter().rev() {
        let alpha = s.dot(&q) / s.dot(y);
        q -= alpha * y;
        alphas.push(alpha);
    }
    let (s, y) = history.back().expect("history is not empty");
    let mut r = (s.dot(y) / y.dot(y)) * q;
    for ((s, y), alpha) in history.iter().zip(alphas.iter().rev()) {
        let beta = y.dot(&r) / s.dot(y);
        r += (alpha - beta) * s;
    }
    -r
}

/// The straight line from `za` to `zb`, `n` points.
pub fn line(za: &[f64], zb: &[f64], n: usize) -> DMatrix<f64> {
    let n = n.max(2);
    DMatrix::from_fn(n, za.len(), |k, c| {
        let t = k as f64 / (n - 1) as f64;
        (1.0 - t) * za[c] + t * zb[c]
    })
}

/// The polyline through the rows of `points`, resampled to `n` points evenly spaced along its
/// length (the first and last points kept exactly).
pub fn resample(points: &DMatrix<f64>, n: usize) -> DMatrix<f64> {
    let n = n.max(2);
    let m = points.nrows();
    let dims = points.ncols();
    let mut at = vec![0.0];
    for r in 1..m {
        at.push(at[r - 1] + (points.row(r) - points.row(r - 1)).norm());
    }
    let total = at[m - 1];
    let mut out = DMatrix::zeros(n, dims);
    let mut seg = 0;
    for k in 0..n {
        if k == 0 || m == 1 || total <= 0.0 {
            out.row_mut(k)
                .copy_from(&points.row(if k == 0 { 0 } else { m - 1 }));
            continue;
        }
        if k == n - 1 {
            out.row_mut(k).copy_from(&points.row(m - 1));
            continue;
        }
        let s = total * k as f64 / (n - 1) as f64;
        while seg + 2 < m && at[seg + 1] < s {
            seg += 1;
        }
        let len = at[seg + 1] - at[seg];
        let t = if len > 0.0 { (s - at[seg]) / len } else { 0.0 };
        let row = (1.0 - t) * points.row(seg) + t * points.row(seg + 1);
        out.row_mut(k).copy_from(&row);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::paths::LinearDecoder;
    use nalgebra::DVector;

    /// A decoder that maps the latent line z₂ = 0 onto the unit circle's arc at angle
    /// φ = (π/2)·z₁², unevenly (fast near z₁ = 1, slow near 0), and lifts points off the
    /// line along a third axis: x = (cos φ, sin φ, 3 z₂). Its least-energy curve from z = (0, 0)
    /// to (1, 0) stays on the arc with the decoded points at equal angles.
    struct ArcDecoder;

    impl Decoder for ArcDecoder {
        fn decode(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
            Ok(DMatrix::from_fn(z.nrows(), 3, |r, c| {
                let phi = std::f64::consts::FRAC_PI_2 * z[(r, 0)].powi(2);
                match c {
                    0 => phi.cos(),
                    1 => phi.sin(),
                    _ => 3.0 * z[(r, 1)],
                }
            }))
        }

        fn pullback(&self, z: &DMatrix<f64>, g: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
            Ok(DMatrix::from_fn(z.nrows(), 2, |r, c| {
                let phi = std::f64::consts::FRAC_PI_2 * z[(r, 0)].powi(2);
                let dphi = std::f64::consts::PI * z[(r, 0)];
                match c {
                    0 => (-phi.sin() * g[(r, 0)] + phi.cos() * g[(r, 1)]) * dphi,
                    _ => 3.0 * g[(r, 2)],
                }
            }))
        }
    }

    fn tight() -> GeodesicSettings {
        GeodesicSettings {
            tolerance: 1e-12,
            max_iterations: 20_000,
            data_weight: 0.0,
            ..GeodesicSettings::default()
        }
    }

    #[test]
    fn under_a_linear_decoder_the_geodesic_is_the_straight_line() {
        let dec = LinearDecoder {
            a: DMatrix::from_row_slice(3, 2, &[1.0, 2.0, -1.0, 0.5, 3.0, 0.0]),
            b: DVector::from_vec(vec![10.0, 20.0, 30.0]),
        };
        let (za, zb) = ([0.0, 0.0], [1.0, -2.0]);
        let straight = line(&za, &zb, 7);
        // Start from a bent curve: the optimum is the evenly spaced line whatever the start.
        let mut bent = straight.clone();
        for r in 1..6 {
            bent[(r, 0)] += 0.3 * (r as f64 * 0.9).sin();
            bent[(r, 1)] -= 0.2;
        }
        let g = optimise(&dec, bent, GeodesicInit::Line, None, &tight()).expect("runs");
        assert!((&g.latent - &straight).abs().max() < 1e-4, "{}", g.latent);
        assert!(g.report.energy_after < g.report.energy_before);
        // From the line itself nothing improves: it stays, and E is its known value
        // ‖A(zb − za)‖² / (K − 1).
        let g = optimise(&dec, straight.clone(), GeodesicInit::Line, None, &tight()).expect("runs");
        assert!((&g.latent - &straight).abs().max() < 1e-9);
        let d = &dec.a * DVector::from_vec(vec![1.0, -2.0]);
        assert!((g.report.energy_after - d.norm_squared() / 6.0).abs() < 1e-9);
    }

    #[test]
    fn under_the_arc_decoder_it_finds_the_arc_at_equal_angles() {
        let k = 9;
        let init = line(&[0.0, 0.0], &[1.0, 0.0], k);
        let g = optimise(&ArcDecoder, init, GeodesicInit::Line, None, &tight()).expect("runs");
        for r in 0..k {
            let x = g.grasps.row(r);
            let radius = (x[0] * x[0] + x[1] * x[1]).sqrt();
            assert!((radius - 1.0).abs() < 1e-9 && x[2].abs() < 1e-6, "{x}");
            let angle = x[1].atan2(x[0]);
            let expected = std::f64::consts::FRAC_PI_2 * r as f64 / (k - 1) as f64;
            assert!(
                (angle - expected).abs() < 1e-3,
                "point {r}: {angle} vs {expected}"
            );
            // φ = (π/2) z₁² at equal angles: z₁ = √(r / (K − 1)).
            let z1 = (r as f64 / (k - 1) as f64).sqrt();
            assert!((g.latent[(r, 0)] - z1).abs() < 1e-3);
        }
        // Negative control: the straight line's decoded points are not at equal angles.
        let x = ArcDecoder
            .decode(&line(&[0.0, 0.0], &[1.0, 0.0], k))
            .expect("decodes");
        let first = x[(1, 1)].atan2(x[(1, 0)]);
        assert!((first - std::f64::consts::FRAC_PI_2 / 8.0).abs() > 0.1);
    }

    #[test]
    fn the_energy_never_rises_and_the_ends_never_move() {
        let dec = ArcDecoder;
        let region = DataRegion::of(DMatrix::from_row_slice(
            4,
            2,
            &[0.0, 0.0, 0.3, 0.4, 0.7, 0.9, 1.0, 0.0],
        ))
        .expect("region");
        for (za, zb, weight, init) in [
            ([0.0, 0.0], [1.0, 0.0], 0.0, GeodesicInit::Line),
            ([0.1, 0.5], [0.9, -0.4], 1.0, GeodesicInit::Line),
            ([0.2, 0.0], [1.0, 0.3], 10.0, GeodesicInit::AStar),
        ] {
            let start = resample(
                &DMatrix::from_row_slice(3, 2, &[za[0], za[1], 0.5, 0.8, zb[0], zb[1]]),
                8,
            );
            let settings = GeodesicSettings {
                data_weight: weight,
                ..GeodesicSettings::default()
            };
            let g = optimise(&dec, start.clone(), init, Some(&region), &settings).expect("runs");
            assert!(g.report.energy_after <= g.report.energy_before);
            assert_eq!(g.latent.row(0), start.row(0));
            assert_eq!(g.latent.row(7), start.row(7));
            assert_eq!(g.grasps, dec.decode(&g.latent).expect("decodes"));
        }
    }

    #[test]
    fn the_data_term_pulls_points_toward_the_codes() {
        // A linear decoder's geodesic is the line; codes only above it pull it up.
        let dec = LinearDecoder {
            a: DMatrix::identity(2, 2),
            b: DVector::zeros(2),
        };
        let codes =
            DMatrix::from_row_slice(5, 2, &[0.0, 0.0, 4.0, 0.0, 1.0, 1.5, 2.0, 1.5, 3.0, 1.5]);
        let region = DataRegion::of(codes).expect("region");
        let init = line(&[0.0, 0.0], &[4.0, 0.0], 5);
        let settings = GeodesicSettings {
            data_weight: 10.0,
            ..GeodesicSettings::default()
        };
        // The line is already least energy, so E ≤ E₀ forbids any move (beyond steps so small
        // that E's change rounds away): the constraint wins.
        let g = optimise(
            &dec,
            init.clone(),
            GeodesicInit::Line,
            Some(&region),
            &settings,
        )
        .expect("runs");
        assert!((&g.latent - &init).abs().max() < 1e-6, "{}", g.latent);
        assert!(g.report.energy_after <= g.report.energy_before);
        // From the curve through the codes the energy may fall. Without the term it drops to
        // the line, away from the codes; with it, it stays nearer them.
        let mut lifted = init.clone();
        for r in 1..4 {
            lifted[(r, 1)] = 1.5;
        }
        let held = optimise(
            &dec,
            lifted.clone(),
            GeodesicInit::Line,
            Some(&region),
            &settings,
        )
        .expect("runs");
        let free =
            optimise(&dec, lifted, GeodesicInit::Line, Some(&region), &tight()).expect("runs");
        let height = |m: &DMatrix<f64>| (1..4).map(|r| m[(r, 1)]).sum::<f64>();
        assert!(height(&free.latent) < 0.01, "{}", free.latent);
        assert!(height(&held.latent) > 0.5, "{}", held.latent);
        assert!(held.report.energy_after > free.report.energy_after);
        assert!(region.penalty(&held.latent).0 < region.penalty(&free.latent).0);
    }

    #[test]
    fn resampling_spaces_points_evenly_along_the_polyline() {
        let poly = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 3.0, 0.0, 3.0, 1.0]);
        let r = resample(&poly, 5);
        let expected = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.0, 1.0]];
        for (k, e) in expected.iter().enumerate() {
            assert!((r[(k, 0)] - e[0]).abs() < 1e-12 && (r[(k, 1)] - e[1]).abs() < 1e-12);
        }
        assert_eq!(resample(&poly, 2).row(1), poly.row(2));
    }

    #[test]
    fn the_energy_gradient_matches_finite_differences() {
        let x = DMatrix::from_row_slice(4, 2, &[0.0, 1.0, 2.0, -1.0, 0.5, 0.5, 3.0, 2.0]);
        let g = energy_gradient_x(&x);
        for r in 0..4 {
            for c in 0..2 {
                let mut p = x.clone();
                p[(r, c)] += 1e-6;
                let fd = (curve_energy(&p) - curve_energy(&x)) / 1e-6;
                assert!((fd - g[(r, c)]).abs() < 1e-4);
            }
        }
    }
}
