//! Training a CVAE: seeded, deterministic, observable and cancellable.
//!
//! The trainer reports each epoch's loss terms to a callback ([`TrainEvent`]); the CLI runs it
//! on a worker thread and forwards the events through a channel to its progress line, as the
//! TUI will. A [`StopHandle`] stops it cooperatively after the current step. The same seed on
//! the same machine gives bit-identical weights: initialisation, noise and batch order come
//! from one `ChaCha8Rng` seeded with it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use dfdx::prelude::*;
use nalgebra::{DMatrix, DVector};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::adam::Adam;
use super::cvae::Cvae;
use super::network::{self, Batch, BatchParts, LossTerms, LossWeights, MetricTensors, Sizes};

/// How to train a CVAE.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainConfig {
    /// Latent size d_z.
    pub dz: usize,
    /// Encoder hidden widths (the decoder mirrors them).
    pub hidden: Vec<usize>,
    /// Passes over the data.
    pub epochs: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Mini-batch size; `None` trains on the full batch (pair terms over all pairs).
    pub batch: Option<usize>,
    /// Loss weights.
    pub weights: LossWeights,
    /// Seed of every random choice.
    pub seed: u64,
    /// Stop when the total loss has not improved by `min_gain` (relative) on its best for
    /// this many epochs (a plateau); `None` runs every epoch.
    pub early_stop: Option<usize>,
    /// The relative improvement on the best total loss that resets the early-stop patience.
    #[serde(default = "default_min_gain")]
    pub min_gain: f64,
    /// How the host rescales the metric's G before training.
    #[serde(default)]
    pub metric_scale: MetricScale,
    /// How the reconstruction term is reduced (absent in older manifests: `mean`).
    #[serde(default)]
    pub reconstruction: Reconstruction,
    /// Which codes D_z and C_z measure. Absent means `mu` (it is not written then, so results
    /// keyed on a configuration stay the same as before the option existed).
    #[serde(default, skip_serializing_if = "PairCodes::is_mu")]
    pub pair_codes: PairCodes,
}

/// The latent codes the pair terms D_z and C_z compare with real-space distances.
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
pub enum PairCodes {
    /// The encoder means μ: the codes that evaluation, paths and the TUI use.
    #[default]
    Mu,
    /// The sampled codes z = μ + σε of the same step: the terms also see the posterior's
    /// spread, as the decoder does.
    Sample,
}

impl PairCodes {
    /// Whether this is `Mu` (the default, not written to manifests).
    pub fn is_mu(&self) -> bool {
        *self == PairCodes::Mu
    }
}

/// The reconstruction term of the loss, on the [0, 1]-scaled grasps. Training defaults to
/// `Sum` ([`TrainConfig::default`], the CLI); `Mean` is what a manifest without the field means.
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
pub enum Reconstruction {
    /// The mean over grasps and joints of (x̂ − x)².
    #[default]
    Mean,
    /// The thesis' −E[log p(x | z, c)] up to a constant: Σ over joints of (x̂ − x)², mean over
    /// grasps (a Gaussian decoder with variance ½), so w_KL = 1 is the ordinary ELBO.
    Sum,
}

impl Reconstruction {
    /// The factor on the per-element MSE for `d` joints.
    pub fn factor(self, d: usize) -> f64 {
        match self {
            Reconstruction::Mean => 1.0,
            Reconstruction::Sum => d as f64,
        }
    }
}

/// How the host rescales a metric's G before training. Training defaults to `Unit`
/// ([`TrainConfig::default`], the CLI); `None` is what a manifest without the field means.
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
pub enum MetricScale {
    /// Use G as the metric gives it.
    #[default]
    None,
    /// Divide G by its mean eigenvalue (trace / d_z): the metric sets the shape, w_Dz and
    /// w_Cz the strength.
    Unit,
}

impl MetricScale {
    /// Apply to `g`; returns the rescaled G and the divisor used (1 for `None`).
    pub fn apply(self, g: &nalgebra::DMatrix<f64>) -> (nalgebra::DMatrix<f64>, f64) {
        match self {
            MetricScale::None => (g.clone(), 1.0),
            MetricScale::Unit => {
                let mean_eigenvalue = g.trace() / g.nrows().max(1) as f64;
                (g / mean_eigenvalue, mean_eigenvalue)
            }
        }
    }
}

/// Default of [`TrainConfig::min_gain`]: 0.1 % of the best total loss.
pub const DEFAULT_MIN_GAIN: f64 = 1e-3;

fn default_min_gain() -> f64 {
    DEFAULT_MIN_GAIN
}

/// Early stopping on a plateau: `patience` epochs in a row without a total loss below
/// `best − min_gain·|best|`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plateau {
    patience: usize,
    min_gain: f64,
    best: Option<f64>,
    since_best: usize,
}

impl Plateau {
    /// A detector with this patience and minimum relative gain.
    pub fn new(patience: usize, min_gain: f64) -> Self {
        Self {
            patience,
            min_gain,
            best: None,
            since_best: 0,
        }
    }

    /// Record an epoch's loss; true when the plateau has lasted `patience` epochs.
    pub fn observe(&mut self, loss: f64) -> bool {
        let improved = match self.best {
            None => true,
            Some(b) => loss < b - self.min_gain * b.abs(),
        };
        if improved {
            self.best = Some(loss);
            self.since_best = 0;
        } else {
            self.since_best += 1;
        }
        self.since_best >= self.patience
    }
}

impl Default for TrainConfig {
    /// d_z = 3, hidden 64×2, 1000 epochs, lr 3e-3, full batch, w_KL = 1e-3, no metric terms,
    /// seed 0, no early stop, G rescaled to unit mean eigenvalue, the summed reconstruction
    /// term (docs/results/kl-weight.md).
    fn default() -> Self {
        Self {
            dz: 3,
            hidden: vec![64, 64],
            epochs: 1000,
            lr: 3e-3,
            batch: None,
            weights: LossWeights {
                kl: 1e-3,
                dz: 0.0,
                cz: 0.0,
            },
            seed: 0,
            early_stop: None,
            min_gain: DEFAULT_MIN_GAIN,
            metric_scale: MetricScale::Unit,
            reconstruction: Reconstruction::Sum,
            pair_codes: PairCodes::Mu,
        }
    }
}

impl TrainConfig {
    /// Check every setting; the message names the setting and the value.
    pub fn check(&self) -> Result<(), String> {
        if !(1..=64).contains(&self.dz) {
            return Err(format!("latent size must be 1..=64, got {}", self.dz));
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(format!(
                "hidden sizes must be one or more positive widths, got {:?}",
                self.hidden
            ));
        }
        if self.epochs == 0 {
            return Err("epochs must be at least 1".into());
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return Err(format!("learning rate must be positive, got {}", self.lr));
        }
        if self.batch.is_some_and(|b| b < 2) {
            return Err("batch size must be at least 2 (pair terms need pairs)".into());
        }
        let w = &self.weights;
        for (name, v) in [("w-kl", w.kl), ("w-dz", w.dz), ("w-cz", w.cz)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("{name} must be a finite weight >= 0, got {v}"));
            }
        }
        if self.early_stop == Some(0) {
            return Err("early-stop patience must be at least 1 epoch".into());
        }
        if !(0.0..1.0).contains(&self.min_gain) {
            return Err(format!(
                "min-gain must be a relative gain in 0..1, got {}",
                self.min_gain
            ));
        }
        Ok(())
    }
}

/// What the trainer reports.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainEvent {
    /// An epoch finished.
    Epoch(EpochReport),
    /// Something the user should know that does not stop training.
    Warning(String),
}

/// One finished epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct EpochReport {
    /// 1-based epoch number.
    pub epoch: usize,
    /// Epochs planned.
    pub epochs: usize,
    /// The epoch's loss terms (mean over its batches).
    pub terms: LossTerms,
    /// Time since training started.
    pub elapsed: Duration,
}

impl EpochReport {
    /// Estimated time left, from the mean epoch time so far.
    pub fn eta(&self) -> Duration {
        let per = self.elapsed.as_secs_f64() / self.epoch.max(1) as f64;
        Duration::from_secs_f64(per * self.epochs.saturating_sub(self.epoch) as f64)
    }
}

/// Asks a running training to stop after its current step.
#[derive(Debug, Clone, Default)]
pub struct StopHandle(Arc<AtomicBool>);

impl StopHandle {
    /// Request the stop.
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was requested.
    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// Why training ended without a model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A setting is invalid.
    #[error("invalid training setting: {0}")]
    Config(String),
    /// A loss term became NaN or infinite.
    #[error("the {term} loss term became {value} at epoch {epoch}: lower the learning rate or the term's weight")]
    NonFinite {
        /// 1-based epoch.
        epoch: usize,
        /// Which term (`MSE`, `KL`, `D_z`, `C_z`).
        term: &'static str,
        /// Its value.
        value: f64,
    },
    /// Stopped through the [`StopHandle`].
    #[error("training was cancelled during epoch {epoch}")]
    Cancelled {
        /// 1-based epoch.
        epoch: usize,
    },
}

/// How a finished training went.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainOutcome {
    /// Epochs actually run.
    pub epochs_run: usize,
    /// Whether early stopping ended it: the total loss reached a plateau, i.e. training
    /// converged (false when it ran out of epochs first, or had no early stopping).
    pub stopped_early: bool,
    /// Loss terms of the first epoch.
    pub first_terms: LossTerms,
    /// Loss terms of the last epoch.
    pub final_terms: LossTerms,
    /// Wall time in seconds.
    pub seconds: f64,
}

/// Training data: grasps in the training scale with their objects and the §4.1 quantities the
/// metric terms compare against.
pub struct TrainData<'a> {
    /// N × D grasps (training scale).
    pub rows: &'a DMatrix<f64>,
    /// Object id per grasp.
    pub objects: Vec<u8>,
    /// The data centre (training scale).
    pub centre: &'a DVector<f64>,
}

/// Threads one training uses for dfdx's matrix products. The matrices are small (N × 64):
/// handing blocks to a second thread costs more than it saves (benches/epoch.rs measured
/// 2.7 ms vs 4.7 ms per plain epoch at N = 536), and a sweep gets its parallelism from running
/// cells side by side instead.
pub const TRAIN_THREADS: usize = 1;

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
    let one_hot = model
        .one_hot(&data.objects)
        .map_err(|e| TrainError::Config(e.to_string()))?;
    let centre_dist: Vec<f32> = (0..n)
        .map(|i| (data.rows.row(i).transpose() - data.centre).norm() as f32)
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
    let cut = |idx: &[usize], eps: Vec<f32>| -> BatchParts {
        let take = |src: &[f32], width: usize| -> Vec<f32> {
            idx.iter()
                .flat_map(|&i| src[i * width..(i + 1) * width].iter().copied())
                .collect()
        };
        // The b × b real-space distances only when D_z uses them: memory stays linear in N
        // without pair terms (computed in f64 as before, then rounded).
        let dist = pair_term.then(|| {
            idx.iter()
                .flat_map(|&i| {
                    idx.iter()
                        .map(move |&j| (data.rows.row(i) - data.rows.row(j)).norm() as f32)
                })
                .collect()
        });
        BatchParts {
            x: take(&x, d),
            c: take(&one_hot, c),
            eps,
            dist,
            dist_centre: take(&centre_dist, 1),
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
    let mut plateau = config
        .early_stop
        .map(|patience| Plateau::new(patience, config.min_gain));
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
        on_event(&TrainEvent::Epoch(EpochReport {
            epoch,
            epochs: config.epochs,
            terms: sum,
            elapsed: started.elapsed(),
        }));
        if plateau.as_mut().is_some_and(|p| p.observe(sum.total)) {
            stopped_early = true;
            break;
        }
    }
    if let Some(state) = fused {
        state.write_back(&mut model);
    }
    let outcome = TrainOutcome {
        epochs_run,
        stopped_early,
        first_terms: first_terms.unwrap_or(sum_zero()),
        final_terms: last_terms.unwrap_or(sum_zero()),
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok((model, outcome))
}

/// The fused step with host copies of the parameters.
struct FusedState {
    step: synergy_kernels::Step,
    params: Vec<Vec<f32>>,
    grads: Vec<Vec<f32>>,
    metric: synergy_kernels::Metric,
    weights: synergy_kernels::Weights,
    codes: synergy_kernels::Codes,
}

impl FusedState {
    fn new(model: &mut Cvae, g_row_major: &[f32], config: &TrainConfig) -> Self {
        let s = model.sizes();
        let step = synergy_kernels::Step::new(&synergy_kernels::Sizes {
            d: s.d,
            c: s.c,
            dz: s.dz,
            hidden: s.hidden.clone(),
        });
        let d = s.d;
        let params: Vec<Vec<f32>> = model.net.params().iter().map(|(_, p)| p.values()).collect();
        let shapes = step.layout().shapes();
        assert_eq!(params.len(), shapes.len(), "parameter lists differ");
        for (p, (r, c)) in params.iter().zip(shapes) {
            assert_eq!(p.len(), r * c, "parameter sizes differ");
        }
        let grads = params.iter().map(|p| vec![0.0; p.len()]).collect();
        let w = &config.weights;
        Self {
            step,
            params,
            grads,
            metric: synergy_kernels::Metric::new(g_row_major),
            // The same f32 factors `network::loss` multiplies by.
            weights: synergy_kernels::Weights {
                recon: config.reconstruction.factor(d) as f32,
                kl: w.kl as f32,
                dz: (w.dz != 0.0).then_some(w.dz as f32),
                cz: (w.cz != 0.0).then_some(w.cz as f32),
            },
            codes: match config.pair_codes {
                PairCodes::Mu => synergy_kernels::Codes::Mu,
                PairCodes::Sample => synergy_kernels::Codes::Sample,
            },
        }
    }

    /// One step on a batch: loss, gradients, Adam update.
    fn step(&mut self, parts: &BatchParts, adam: &mut Adam) -> LossTerms {
        let batch = synergy_kernels::Batch {
            x: &parts.x,
            c: &parts.c,
            eps: &parts.eps,
            dist: parts.dist.as_deref(),
            dist_centre: &parts.dist_centre,
        };
        let t = self.step.run(
            &self.params,
            &mut self.grads,
            &batch,
            &self.metric,
            &self.weights,
            self.codes,
        );
        adam.step_host(&mut self.params, &self.grads);
        LossTerms {
            mse: f64::from(t.mse),
            kl: f64::from(t.kl),
            dz: t.dz.map(f64::from),
            cz: t.cz.map(f64::from),
            total: f64::from(t.total),
        }
    }

    /// Put the trained values into the model's tensors.
    fn write_back(self, model: &mut Cvae) {
        for ((_, mut p), v) in model.net.params().into_iter().zip(&self.params) {
            p.set(v);
        }
    }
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
        };
        train_cvae(&data, &g, config, &mut |_| {}, stop)
    }

    fn weights_of(model: &mut Cvae) -> Vec<Vec<f32>> {
        model.net.params().iter().map(|(_, p)| p.values()).collect()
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
        (weights_of(&mut model), outcome, seen)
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
