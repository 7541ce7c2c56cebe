//! The training loop: seeded batches, the chosen engine's steps, Adam, early stopping and the
//! epoch reports.

use std::time::Instant;

use dfdx::prelude::*;
use nalgebra::{DMatrix, DVector};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::super::adam::Adam;
use super::super::cvae::Cvae;
use super::super::loss::LossTerms;
use super::super::network::{self, Batch, BatchParts, MetricTensors, Sizes};
use super::events::{EpochReport, StopHandle, TrainError, TrainEvent, TrainOutcome};
use super::fused::FusedState;
use super::params::{Plateau, TrainConfig};

/// Training data: grasps in the training scale with their objects and the §4.1 quantities the
/// metric terms compare against.
pub struct TrainData<'a> {
    /// N × D grasps (training scale).
    pub rows: &'a DMatrix<f64>,
    /// Object id per grasp.
    pub objects: Vec<u8>,
    /// The data centre (training scale).
    pub centre: &'a DVector<f64>,
    /// Each joint's range in degrees (the training scale's divisors), which
    /// [`TrainConfig::joint_scale`] turns into the loss's unit.
    pub span_deg: &'a [f64],
    /// Grasps kept out of the gradient whose reconstruction error decides when to stop
    /// ([`TrainConfig::validation`]); `None` watches the training loss.
    pub validation: Option<Validation<'a>>,
}

/// The validation grasps of a training: rows in the training scale and their objects.
pub struct Validation<'a> {
    /// M × D grasps (training scale).
    pub rows: &'a DMatrix<f64>,
    /// Object id per grasp (each one the training side has).
    pub objects: Vec<u8>,
}

/// The reconstruction error decode(μ(x, c), c) of the validation grasps, degrees² (mean over
/// grasps and joints): deterministic, so its plateau is not the noise of the sampled codes.
fn validation_error(model: &Cvae, v: &Validation<'_>, span_deg: &[f64]) -> Result<f64, TrainError> {
    let config = |e: crate::model::ModelError| TrainError::Config(e.to_string());
    let mu = model.encode(v.rows, &v.objects).map_err(config)?.mu;
    let x_hat = model.decode(&mu, &v.objects).map_err(config)?;
    let (m, d) = v.rows.shape();
    let mut sum = 0.0;
    for i in 0..m {
        for (j, span) in span_deg.iter().enumerate().take(d) {
            sum += ((x_hat[(i, j)] - v.rows[(i, j)]) * span).powi(2);
        }
    }
    Ok(sum / (m * d).max(1) as f64)
}

/// Threads one training uses for dfdx's matrix products. The matrices are small (N × 64):
/// handing blocks to a second thread costs more than it saves (benches/epoch.rs measured
/// 2.7 ms vs 4.7 ms per plain epoch at N = 536), and a sweep gets its parallelism from running
/// cells side by side instead.
pub const TRAIN_THREADS: usize = 1;

/// Up to this many training grasps a training computes every pair distance D_z can use once,
/// at the start (an N × N table of f32: 16 MiB at the cap); above it a batch's are computed
/// for that batch.
const KEPT_DISTANCES_MAX_N: usize = 2048;

/// The real-space distances between a batch's grasps that D_z compares with: each
/// √(Σ_k (a_k − b_k)²) summed in joint order in f64 and rounded to f32, the operations of
/// nalgebra's `(row(i) - row(j)).norm()` in its order, so the same bits (unit test). With
/// `keep` every pair's is computed at once ([`synergy_kernels::pair_distances`], vectorised)
/// and batches look theirs up; else the whole set in order is computed the same way, and any
/// other batch computes its own, each unordered pair once (distance is symmetric bit for bit:
/// a − b and b − a square alike).
struct PairDistances {
    rows: Vec<f64>,
    n: usize,
    d: usize,
    table: Option<Vec<f32>>,
}

impl PairDistances {
    fn new(rows: &DMatrix<f64>, keep: bool) -> Self {
        let (n, d) = rows.shape();
        let rows: Vec<f64> = (0..n)
            .flat_map(|i| (0..d).map(move |k| rows[(i, k)]))
            .collect();
        let table = keep.then(|| synergy_kernels::pair_distances(&rows, n, d));
        Self { rows, n, d, table }
    }

    fn distance(&self, i: usize, j: usize) -> f32 {
        if let Some(t) = &self.table {
            return t[i * self.n + j];
        }
        let d = self.d;
        synergy_kernels::pair_distance(
            &self.rows[i * d..(i + 1) * d],
            &self.rows[j * d..(j + 1) * d],
        )
    }

    /// The b × b distances of the batch `idx`, row-major.
    fn batch(&self, idx: &[usize]) -> Vec<f32> {
        let b = idx.len();
        if b == self.n && idx.iter().enumerate().all(|(k, &i)| k == i) {
            return match &self.table {
                Some(t) => t.clone(),
                None => synergy_kernels::pair_distances(&self.rows, self.n, self.d),
            };
        }
        let mut out = vec![0.0f32; b * b];
        for (r, &i) in idx.iter().enumerate() {
            for (c, &j) in idx.iter().enumerate().skip(r) {
                let v = self.distance(i, j);
                out[r * b + c] = v;
                out[c * b + r] = v;
            }
        }
        out
    }
}

/// What computes a training step. Both give the same weights bit for bit (tests in
/// `tests::engines_give_identical_weights`); the fused step is the one training uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// The loss on dfdx's tensors and its autodiff (`network::loss`): the reference.
    Dfdx,
    /// The same step written out by hand (`synergy_kernels::Step`): fused element-wise loops,
    /// buffers kept between steps, no tape.
    #[default]
    Fused,
}

/// Train a CVAE with metric tensor `g` (d_z × d_z).
pub fn train_cvae(
    data: &TrainData<'_>,
    g: &DMatrix<f64>,
    config: &TrainConfig,
    on_event: &mut (dyn FnMut(&TrainEvent) + Send),
    stop: &StopHandle,
) -> Result<(Cvae, TrainOutcome), TrainError> {
    train_cvae_on(Engine::default(), data, g, config, on_event, stop)
}

/// [`train_cvae`] with the step computed by `engine`.
pub fn train_cvae_on(
    engine: Engine,
    data: &TrainData<'_>,
    g: &DMatrix<f64>,
    config: &TrainConfig,
    on_event: &mut (dyn FnMut(&TrainEvent) + Send),
    stop: &StopHandle,
) -> Result<(Cvae, TrainOutcome), TrainError> {
    config.check().map_err(TrainError::Config)?;
    match rayon::ThreadPoolBuilder::new()
        .num_threads(TRAIN_THREADS)
        .build()
    {
        Ok(pool) => pool.install(|| train_in_pool(engine, data, g, config, on_event, stop)),
        // No thread for a pool: run on the caller's pool, slower but the same numbers.
        Err(_) => train_in_pool(engine, data, g, config, on_event, stop),
    }
}

fn train_in_pool(
    engine: Engine,
    data: &TrainData<'_>,
    g: &DMatrix<f64>,
    config: &TrainConfig,
    on_event: &mut (dyn FnMut(&TrainEvent) + Send),
    stop: &StopHandle,
) -> Result<(Cvae, TrainOutcome), TrainError> {
    let (n, d) = data.rows.shape();
    if n < 2 {
        return Err(TrainError::Config(format!(
            "need at least 2 grasps, got {n}"
        )));
    }
    if g.shape() != (config.dz, config.dz) {
        return Err(TrainError::Config(format!(
            "G is {}×{} but the latent size is {}",
            g.nrows(),
            g.ncols(),
            config.dz
        )));
    }
    let mut conditions = data.objects.clone();
    conditions.sort_unstable();
    conditions.dedup();
    let sizes = Sizes {
        d,
        c: conditions.len(),
        dz: config.dz,
        hidden: config.hidden.clone(),
    };
    let mut model = Cvae::new(sizes, conditions, config.seed);
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    rng.set_stream(1); // initialisation used stream 0

    // Host copies of everything a batch is cut from.
    let x: Vec<f32> = (0..n)
        .flat_map(|i| (0..d).map(move |j| data.rows[(i, j)] as f32))
        .collect();
    // The loss's unit: reconstruction weighs each joint by its factor, and D_z and C_z compare
    // with distances between grasps measured in that unit.
    let units = config.joint_scale.factors(data.span_deg);
    if units.as_ref().is_some_and(|u| u.len() != d) {
        return Err(TrainError::Config(format!(
            "{} joint ranges for {d} joints",
            data.span_deg.len()
        )));
    }
    let in_unit = |m: &DMatrix<f64>| -> DMatrix<f64> {
        match &units {
            Some(u) => DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * u[j]),
            None => m.clone(),
        }
    };
    let real_rows = in_unit(data.rows);
    let real_centre = in_unit(&DMatrix::from_row_slice(1, d, data.centre.as_slice()));
    let units32: Option<Vec<f32>> = units
        .as_ref()
        .map(|u| u.iter().map(|v| *v as f32).collect());
    let one_hot = model
        .one_hot(&data.objects)
        .map_err(|e| TrainError::Config(e.to_string()))?;
    let centre_dist: Vec<f32> = (0..n)
        .map(|i| (real_rows.row(i) - real_centre.row(0)).norm() as f32)
        .collect();
    let dev = model.net.dev.clone();
    // Reuse buffers between steps instead of asking the allocator (and the kernel) each time.
    dev.enable_cache();
    let g32: Vec<f32> = g.transpose().iter().map(|v| *v as f32).collect(); // row-major
    let metric = MetricTensors::new(&dev, config.dz, &g32);
    let c = model.sizes().c;
    let dz = config.dz;
    let pair_term = config.weights.dz != 0.0;
    let noise = |b: usize, rng: &mut ChaCha8Rng| -> Vec<f32> {
        (0..b * dz).map(|_| StandardNormal.sample(rng)).collect()
    };
    // The full batch is cut once (below): only mini-batches look pairs up again.
    let pair_distances = PairDistances::new(
        &real_rows,
        pair_term && config.batch.is_some() && n <= KEPT_DISTANCES_MAX_N,
    );
    let cut = |idx: &[usize], eps: Vec<f32>| -> BatchParts {
        let take = |src: &[f32], width: usize| -> Vec<f32> {
            idx.iter()
                .flat_map(|&i| src[i * width..(i + 1) * width].iter().copied())
                .collect()
        };
        // The b × b real-space distances only when D_z uses them: memory stays linear in N
        // without pair terms ([`PairDistances`]).
        let dist = pair_term.then(|| pair_distances.batch(idx));
        BatchParts {
            x: take(&x, d),
            c: take(&one_hot, c),
            eps,
            dist,
            dist_centre: take(&centre_dist, 1),
            units: units32.clone(),
        }
    };
    let to_tensors = |parts: BatchParts| Batch::new(&dev, d, c, dz, parts);
    // The full batch is cut once; each step only draws new noise.
    let all: Vec<usize> = (0..n).collect();
    let mut full = config.batch.is_none().then(|| cut(&all, vec![0.0; n * dz]));
    let mut full_tensors = match (engine, &full) {
        (Engine::Dfdx, Some(parts)) => Some(to_tensors(parts.clone())),
        _ => None,
    };
    // The fused step's state: host copies of the parameters (written back at the end), their
    // gradients, and the step's buffers.
    let mut fused = (engine == Engine::Fused).then(|| FusedState::new(&mut model, &g32, config));

    let mut adam = Adam::new(config.lr);
    let started = Instant::now();
    let mut order: Vec<usize> = (0..n).collect();
    let batch_size = config.batch.unwrap_or(n).min(n);
    let mut first_terms = None;
    let mut last_terms = None;
    // With validation grasps the plateau watches their error (and is kept without early
    // stopping too, to know the best epoch); else the training loss.
    let validation = data.validation.as_ref();
    let mut plateau = match (config.early_stop, validation) {
        (Some(patience), _) => Some(Plateau::new(patience, config.min_gain)),
        (None, Some(_)) => Some(Plateau::new(usize::MAX, config.min_gain)),
        (None, None) => None,
    };
    let mut best: Option<(usize, f64, Vec<Vec<f32>>)> = None;
    let mut stopped_early = false;
    let mut epochs_run = 0;

    for epoch in 1..=config.epochs {
        if config.batch.is_some() {
            order.shuffle(&mut rng);
        }
        let mut sum = LossTerms {
            mse: 0.0,
            kl: 0.0,
            dz: None,
            cz: None,
            total: 0.0,
        };
        for chunk in order.chunks(batch_size) {
            if stop.is_stopped() {
                return Err(TrainError::Cancelled { epoch });
            }
            // A trailing chunk of one grasp has no pairs; it joins the next epoch instead.
            if chunk.len() < 2 {
                continue;
            }
            let eps = noise(chunk.len(), &mut rng);
            let terms = match (fused.as_mut(), full.as_mut()) {
                (Some(state), Some(parts)) => {
                    parts.eps = eps;
                    state.step(parts, &mut adam)
                }
                (Some(state), None) => state.step(&cut(chunk, eps), &mut adam),
                (None, _) => {
                    let fresh;
                    let batch = match full_tensors.as_mut() {
                        Some(b) => {
                            b.eps = dev.tensor_from_vec(eps, (n, dz));
                            &*b
                        }
                        None => {
                            fresh = to_tensors(cut(chunk, eps));
                            &fresh
                        }
                    };
                    let (loss, terms) = network::loss(
                        &model.net,
                        batch,
                        &metric,
                        &config.weights,
                        config.reconstruction.factor(d),
                        config.pair_codes,
                    );
                    let mut grads = loss.backward();
                    adam.step(model.net.params(), &mut grads);
                    terms
                }
            };
            check_finite(epoch, &terms)?;
            let share = chunk.len() as f64 / n as f64;
            sum.mse += terms.mse * share;
            sum.kl += terms.kl * share;
            sum.dz = terms.dz.map(|v| sum.dz.unwrap_or(0.0) + v * share);
            sum.cz = terms.cz.map(|v| sum.cz.unwrap_or(0.0) + v * share);
            sum.total += terms.total * share;
        }
        epochs_run = epoch;
        first_terms.get_or_insert(sum);
        last_terms = Some(sum);
        let validation_mse = match validation {
            Some(v) => {
                if let Some(state) = &fused {
                    state.load_into(&mut model);
                }
                Some(validation_error(&model, v, data.span_deg)?)
            }
            None => None,
        };
        on_event(&TrainEvent::Epoch(EpochReport {
            epoch,
            epochs: config.epochs,
            terms: sum,
            elapsed: started.elapsed(),
            validation_mse_deg2: validation_mse,
        }));
        if let Some(p) = plateau.as_mut() {
            let ended = p.observe(validation_mse.unwrap_or(sum.total));
            if let Some(v) = validation_mse.filter(|_| p.improved_last()) {
                let weights = match &fused {
                    Some(state) => state.params().to_vec(),
                    None => model.param_values(),
                };
                best = Some((epoch, v, weights));
            }
            if ended {
                stopped_early = true;
                break;
            }
        }
    }
    if let Some(state) = fused {
        state.write_back(&mut model);
    }
    // With validation the model is its best epoch's.
    if let Some((_, _, weights)) = &best {
        model.set_param_values(weights);
    }
    let outcome = TrainOutcome {
        epochs_run,
        stopped_early,
        first_terms: first_terms.unwrap_or(sum_zero()),
        final_terms: last_terms.unwrap_or(sum_zero()),
        seconds: started.elapsed().as_secs_f64(),
        best_epoch: best.as_ref().map(|b| b.0),
        validation_mse_deg2: best.as_ref().map(|b| b.1),
    };
    Ok((model, outcome))
}

fn sum_zero() -> LossTerms {
    LossTerms {
        mse: 0.0,
        kl: 0.0,
        dz: None,
        cz: None,
        total: 0.0,
    }
}

fn check_finite(epoch: usize, t: &LossTerms) -> Result<(), TrainError> {
    let terms = [
        ("MSE", Some(t.mse)),
        ("KL", Some(t.kl)),
        ("D_z", t.dz),
        ("C_z", t.cz),
        ("total", Some(t.total)),
    ];
    for (term, v) in terms {
        if let Some(value) = v.filter(|v| !v.is_finite()) {
            return Err(TrainError::NonFinite { epoch, term, value });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::prepare::Prepared;
    use crate::dataset::{csv, LoadOptions};
    use crate::model::loss::{JointScale, LossWeights, PairCodes, Reconstruction};
    use crate::model::train::MetricScale;

    fn fixture() -> crate::dataset::Dataset {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/icub.csv");
        csv::read(&path, &LoadOptions::default()).expect("fixture loads")
    }

    fn run(
        g: DMatrix<f64>,
        config: &TrainConfig,
        stop: &StopHandle,
    ) -> Result<(Cvae, TrainOutcome), TrainError> {
        let ds = fixture();
        let p = Prepared::new(&ds);
        let data = TrainData {
            rows: &p.scaled,
            objects: ds.labels().iter().map(|l| l.object).collect(),
            centre: &p.centre,
            span_deg: p.scaler.span_deg(),
            validation: None,
        };
        train_cvae(&data, &g, config, &mut |_| {}, stop)
    }

    fn train_on(
        engine: Engine,
        g: &DMatrix<f64>,
        config: &TrainConfig,
    ) -> (Vec<Vec<f32>>, TrainOutcome, Vec<LossTerms>) {
        let ds = fixture();
        let p = Prepared::new(&ds);
        let data = TrainData {
            rows: &p.scaled,
            objects: ds.labels().iter().map(|l| l.object).collect(),
            centre: &p.centre,
            span_deg: p.scaler.span_deg(),
            validation: None,
        };
        let mut seen = Vec::new();
        let mut on_event = |e: &TrainEvent| {
            if let TrainEvent::Epoch(r) = e {
                seen.push(r.terms);
            }
        };
        let (mut model, outcome) = train_cvae_on(
            engine,
            &data,
            g,
            config,
            &mut on_event,
            &StopHandle::default(),
        )
        .expect("trains");
        (model.param_values(), outcome, seen)
    }

    /// Batch distances, kept or not, are `(row(i) - row(j)).norm()` rounded to f32 bit for
    /// bit, on a second look-up too, for batches in any order and the whole set in order.
    #[test]
    fn pair_distances_are_the_rows_norms_kept_or_not() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let rows = DMatrix::from_fn(40, 9, |_, _| {
            let v: f64 = StandardNormal.sample(&mut rng);
            v * 37.0
        });
        let batches: Vec<Vec<usize>> =
            vec![vec![0, 5, 9, 17], vec![5, 39, 0, 21, 9], (0..40).collect()];
        let kept = PairDistances::new(&rows, true);
        let fresh = PairDistances::new(&rows, false);
        for (k, idx) in batches.iter().enumerate() {
            let expected: Vec<u32> = idx
                .iter()
                .flat_map(|&i| {
                    let rows = &rows;
                    idx.iter()
                        .map(move |&j| ((rows.row(i) - rows.row(j)).norm() as f32).to_bits())
                })
                .collect();
            let bits = |v: Vec<f32>| v.into_iter().map(f32::to_bits).collect::<Vec<u32>>();
            assert_eq!(bits(kept.batch(idx)), expected, "kept, batch {k}");
            assert_eq!(
                bits(kept.batch(idx)),
                expected,
                "kept, looked up again, batch {k}"
            );
            assert_eq!(bits(fresh.batch(idx)), expected, "computed anew, batch {k}");
        }
        assert!(kept.table.is_some() && fresh.table.is_none());
        // Control: the distances are not all alike.
        let all = kept.batch(&batches[2]);
        assert!(all.iter().any(|v| *v > 10.0) && all[0] == 0.0);
    }

    /// The fused step gives dfdx's numbers exactly: every weight after training and every
    /// epoch's loss terms, for the plain loss, the full loss with a non-identity G, and sampled
    /// pair codes with mini-batches and three hidden layers. Negative control: a learning rate
    /// one part in 10⁶ away changes the weights, so equality is not a property of any two runs.
    #[test]
    fn engines_give_identical_weights() {
        let g = DMatrix::from_row_slice(3, 3, &[1.5, 0.3, 0.0, 0.3, 0.8, 0.1, 0.0, 0.1, 1.1]);
        let configs = [
            TrainConfig {
                dz: 3,
                epochs: 25,
                hidden: vec![16, 16],
                ..TrainConfig::default()
            },
            TrainConfig {
                dz: 3,
                epochs: 25,
                hidden: vec![16, 16],
                weights: LossWeights {
                    kl: 0.3,
                    dz: 0.7,
                    cz: 0.5,
                },
                ..TrainConfig::default()
            },
            TrainConfig {
                dz: 3,
                epochs: 6,
                hidden: vec![12, 8],
                weights: LossWeights {
                    kl: 1e-2,
                    dz: 1.0,
                    cz: 2.0,
                },
                pair_codes: PairCodes::Sample,
                ..TrainConfig::default()
            },
            TrainConfig {
                dz: 3,
                epochs: 6,
                hidden: vec![12, 8, 10],
                batch: Some(16),
                weights: LossWeights {
                    kl: 1e-2,
                    dz: 1.0,
                    cz: 2.0,
                },
                reconstruction: Reconstruction::Mean,
                pair_codes: PairCodes::Sample,
                ..TrainConfig::default()
            },
            // The loss in degrees and in radians: weighted reconstruction, distances in the unit.
            TrainConfig {
                dz: 3,
                epochs: 12,
                hidden: vec![16, 16],
                weights: LossWeights {
                    kl: 5.0,
                    dz: 0.7,
                    cz: 0.5,
                },
                joint_scale: JointScale::Degrees,
                ..TrainConfig::default()
            },
            TrainConfig {
                dz: 3,
                epochs: 6,
                hidden: vec![12, 8],
                batch: Some(16),
                weights: LossWeights {
                    kl: 1.0,
                    dz: 1.0,
                    cz: 0.0,
                },
                pair_codes: PairCodes::Sample,
                joint_scale: JointScale::Radians,
                ..TrainConfig::default()
            },
        ];
        for config in &configs {
            let (w_ref, out_ref, terms_ref) = train_on(Engine::Dfdx, &g, config);
            let (w, out, terms) = train_on(Engine::Fused, &g, config);
            assert_eq!(terms, terms_ref, "epoch terms, {config:?}");
            assert_eq!(out.epochs_run, out_ref.epochs_run);
            for (k, (a, b)) in w.iter().zip(&w_ref).enumerate() {
                assert_eq!(a, b, "parameter {k}, {config:?}");
            }
        }
        let nudged = TrainConfig {
            lr: configs[1].lr * (1.0 + 1e-6),
            ..configs[1].clone()
        };
        let (w_ref, _, _) = train_on(Engine::Dfdx, &g, &configs[1]);
        let (w, _, _) = train_on(Engine::Fused, &g, &nudged);
        assert_ne!(w, w_ref, "a nudged learning rate must show");
        // The joint scale is not a no-op: the degree-scale config at `unit` trains otherwise.
        let on_unit = TrainConfig {
            joint_scale: JointScale::Unit,
            ..configs[4].clone()
        };
        let (w_unit, _, terms_unit) = train_on(Engine::Fused, &g, &on_unit);
        let (w_deg, _, terms_deg) = train_on(Engine::Fused, &g, &configs[4]);
        assert_ne!(w_unit, w_deg);
        // Reconstruction is reported in the unit: deg² per element is about range² larger.
        assert!(
            terms_deg[0].mse > 100.0 * terms_unit[0].mse,
            "{terms_deg:?}"
        );
    }

    #[test]
    fn an_overflowing_term_is_reported_with_its_epoch() {
        // g² = μᵀ (1e38 I) μ overflows f32: D_z is infinite in the first epoch.
        let config = TrainConfig {
            dz: 2,
            epochs: 5,
            weights: LossWeights {
                kl: 0.0,
                dz: 1.0,
                cz: 0.0,
            },
            ..TrainConfig::default()
        };
        let err = run(
            DMatrix::identity(2, 2) * 1e38,
            &config,
            &StopHandle::default(),
        )
        .err()
        .expect("must fail");
        assert!(
            matches!(
                err,
                TrainError::NonFinite {
                    epoch: 1,
                    term: "D_z",
                    ..
                }
            ),
            "{err}"
        );
        assert!(
            err.to_string()
                .contains("the D_z loss term became inf at epoch 1"),
            "{err}"
        );
    }

    #[test]
    fn a_stopped_training_reports_cancellation() {
        let stop = StopHandle::default();
        stop.stop();
        let config = TrainConfig {
            dz: 2,
            epochs: 5,
            ..TrainConfig::default()
        };
        let err = run(DMatrix::identity(2, 2), &config, &stop)
            .err()
            .expect("cancelled");
        assert_eq!(err, TrainError::Cancelled { epoch: 1 });
    }

    #[test]
    fn early_stop_ends_a_converged_run() {
        let config = TrainConfig {
            dz: 2,
            epochs: 5000,
            lr: 1e-2,
            early_stop: Some(20),
            ..TrainConfig::default()
        };
        let (_, outcome) =
            run(DMatrix::identity(2, 2), &config, &StopHandle::default()).expect("trains");
        // It stops on a plateau, not at the patience: the loss improves for many epochs first
        // (the old test passed while every run stopped at exactly epoch 20).
        assert!(
            outcome.stopped_early && outcome.epochs_run > 2 * 20 && outcome.epochs_run < 5000,
            "{outcome:?}"
        );
        assert!(outcome.final_terms.total < outcome.first_terms.total / 5.0);
    }

    /// With validation grasps the model is the epoch where their reconstruction error was
    /// lowest: that error is the minimum of the reported curve, and the weights are bit for
    /// bit those of a plain run stopped at that epoch (validation draws no random numbers and
    /// never reaches the gradient). Control: the last epoch's weights differ, since the
    /// fixture overfits. With early stopping the run ends `patience` epochs after that best.
    #[test]
    fn validation_keeps_the_best_epoch_and_stops_on_its_plateau() {
        let ds = fixture();
        let split = crate::dataset::Holdout {
            fraction: 0.25,
            seed: 3,
        }
        .split(ds.labels());
        let (train, val) = (ds.subset(&split.train), ds.subset(&split.held_out));
        let p = Prepared::new(&train);
        let val_rows = p.scaler.scale_dataset(&val);
        let data = |validated: bool| TrainData {
            rows: &p.scaled,
            objects: train.labels().iter().map(|l| l.object).collect(),
            centre: &p.centre,
            span_deg: p.scaler.span_deg(),
            validation: validated.then(|| Validation {
                rows: &val_rows,
                objects: val.labels().iter().map(|l| l.object).collect(),
            }),
        };
        let config = TrainConfig {
            dz: 2,
            epochs: 400,
            lr: 1e-2,
            min_gain: 0.0,
            ..TrainConfig::default()
        };
        let g = DMatrix::identity(2, 2);
        let stop = StopHandle::default();
        let mut curve = Vec::new();
        let (mut best_model, outcome) = train_cvae(
            &data(true),
            &g,
            &config,
            &mut |e| {
                if let TrainEvent::Epoch(r) = e {
                    curve.push(r.validation_mse_deg2.expect("validated"));
                }
            },
            &stop,
        )
        .expect("trains");
        let best = outcome.best_epoch.expect("a best epoch");
        assert_eq!(curve.len(), 400);
        let lowest = curve.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(outcome.validation_mse_deg2, Some(lowest));
        assert_eq!(curve[best - 1], lowest);
        assert!(best > 20 && best < 400, "best epoch {best}: {curve:?}");
        let plain = |epochs: usize| {
            let c = TrainConfig {
                epochs,
                ..config.clone()
            };
            let (mut m, o) = train_cvae(&data(false), &g, &c, &mut |_| {}, &stop).expect("trains");
            assert_eq!(o.best_epoch, None);
            m.param_values()
        };
        assert_eq!(best_model.param_values(), plain(best));
        assert_ne!(best_model.param_values(), plain(400));
        // Early stopping on the validation error: `patience` epochs past its best.
        let patient = TrainConfig {
            early_stop: Some(25),
            ..config.clone()
        };
        let (_, o) = train_cvae(&data(true), &g, &patient, &mut |_| {}, &stop).expect("trains");
        let b = o.best_epoch.expect("best");
        assert!(o.stopped_early && o.epochs_run == b + 25, "{o:?}");
        assert!(b <= best);
        // A validation grasp of an object the model has no condition for is refused by name.
        let stranger = TrainData {
            validation: Some(Validation {
                rows: &val_rows,
                objects: vec![99; val_rows.nrows()],
            }),
            ..data(false)
        };
        let err = train_cvae(&stranger, &g, &config, &mut |_| {}, &stop)
            .err()
            .expect("refused");
        assert!(
            err.to_string()
                .contains("object 99 is not one of the model's conditions"),
            "{err}"
        );
    }

    #[test]
    fn unit_scale_divides_g_by_its_mean_eigenvalue() {
        // Eigenvalues of [[5, 1], [1, 3]]: 4 ± √2, mean 4 = trace / 2.
        let g = DMatrix::from_row_slice(2, 2, &[5.0, 1.0, 1.0, 3.0]);
        let (u, d) = MetricScale::Unit.apply(&g);
        assert_eq!(d, 4.0);
        assert_eq!(u, DMatrix::from_row_slice(2, 2, &[1.25, 0.25, 0.25, 0.75]));
        let eig = u.clone().symmetric_eigen().eigenvalues;
        assert!((eig.sum() / 2.0 - 1.0).abs() < 1e-12);
        // The shape is kept: the same eigenvectors, eigenvalue ratios unchanged.
        let e0 = g.clone().symmetric_eigen().eigenvalues;
        assert!(((e0[0] / e0[1]) - (eig[0] / eig[1])).abs() < 1e-12);
        assert_eq!(MetricScale::None.apply(&g), (g, 1.0));
    }

    #[test]
    fn plateau_waits_for_patience_epochs_without_a_real_gain() {
        // A loss that halves for 10 epochs, then creeps down by 0.01 % per epoch: with a
        // minimum gain of 0.1 % and patience 5 it stops 5 epochs into the creep.
        let mut p = Plateau::new(5, 1e-3);
        let mut loss = 1.0;
        let mut stopped_at = None;
        for epoch in 1..=100 {
            loss *= if epoch <= 10 { 0.5 } else { 0.9999 };
            if p.observe(loss) {
                stopped_at = Some(epoch);
                break;
            }
        }
        assert_eq!(stopped_at, Some(15));
        // A loss that keeps improving by 1 % never stops.
        let mut p = Plateau::new(5, 1e-3);
        assert!(!(1..=1000).any(|k| p.observe(0.99f64.powi(k))));
        // Noise below the gain does not reset the patience: 0.05 % up and down.
        let mut p = Plateau::new(3, 1e-3);
        let seen: Vec<bool> = [1.0, 0.9995, 1.0004, 0.9996]
            .iter()
            .map(|&l| p.observe(l))
            .collect();
        assert_eq!(seen, vec![false, false, false, true]);
    }
}
