//! The CVAE network and its loss on dfdx, with every size chosen at run time.
//!
//! Route for runtime sizes: dfdx 0.13's `Linear` is const-generic only, so the network is built
//! from dfdx's runtime-shaped tensors (`Tensor<(usize, usize), f32, Cpu>`) held in a small
//! parameter list of our own ([`Network::params`]), updated by our own Adam
//! (`super::adam`). This keeps one compiled model for any D, C, d_z and hidden sizes and costs
//! nothing at run time; padding to maximum sizes would waste compute on zeros and make
//! checkpoints depend on the padding.
//!
//! Two dfdx traps shape this code (both are covered by tests):
//! - a binary op whose operands are two views of one tensor (same id, e.g. `q` broadcast along
//!   rows and along columns, or `m` and `mᵀ`) panics in backward: such a second use goes
//!   through [`copy`], a taped `× 1` that gives it a new id;
//! - an op on two untaped tensors records no backward, so a parameter that meets only constants
//!   silently gets no gradient: the condition one-hot is traced before it meets its weights.
//!
//! Only this module and `super::cvae` see dfdx types.

use dfdx::prelude::*;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::loss::{LossTerms, LossWeights};

pub(crate) type Dev = Cpu;
pub(crate) type Taped = OwnedTape<f32, Dev>;
pub(crate) type Mat<T = NoneTape> = Tensor<(usize, usize), f32, Dev, T>;
pub(crate) type Vect<T = NoneTape> = Tensor<(usize,), f32, Dev, T>;
pub(crate) type Scalar<T = NoneTape> = Tensor<(), f32, Dev, T>;

/// The sizes of a CVAE.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Sizes {
    /// Data size (joints), D.
    pub d: usize,
    /// Condition count (objects), C.
    pub c: usize,
    /// Latent size, d_z.
    pub dz: usize,
    /// Encoder hidden layer widths; the decoder mirrors them.
    pub hidden: Vec<usize>,
}

/// A fully connected layer `x W + b`.
#[derive(Clone)]
pub(crate) struct Linear {
    pub w: Mat,
    pub b: Vect,
}

impl Linear {
    fn new(dev: &Dev, rng: &mut ChaCha8Rng, fan_in: usize, out: usize) -> Self {
        // PyTorch's default: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights and biases.
        let a = 1.0 / (fan_in as f32).sqrt();
        let mut draw = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.gen_range(-a..a)).collect() };
        Self {
            w: dev.tensor_from_vec(draw(fan_in * out), (fan_in, out)),
            b: dev.tensor_from_vec(draw(out), (out,)),
        }
    }

    fn forward<T: Tape<f32, Dev> + Merge<NoneTape>>(&self, x: Mat<T>) -> Mat<T> {
        let n = x.shape().0;
        let out = self.w.shape().1;
        x.matmul(self.w.clone()) + self.b.clone().broadcast_like::<_, Axis<0>>(&(n, out))
    }
}

/// Push a layer's weight and bias, named `{name}.w` and `{name}.b`.
fn linear<'a>(out: &mut Vec<(String, Param<'a>)>, name: &str, layer: &'a mut Linear) {
    let Linear { w, b } = layer;
    out.push((format!("{name}.w"), Param::Matrix(w)));
    out.push((format!("{name}.b"), Param::Vector(b)));
}

/// A parameter, by kind.
pub(crate) enum Param<'a> {
    Matrix(&'a mut Mat),
    Vector(&'a mut Vect),
}

impl Param<'_> {
    /// Its values, row-major.
    pub fn values(&self) -> Vec<f32> {
        match self {
            Param::Matrix(t) => t.as_vec(),
            Param::Vector(t) => t.as_vec(),
        }
    }

    /// Replace its values (row-major, same size).
    pub fn set(&mut self, v: &[f32]) {
        match self {
            Param::Matrix(t) => t.copy_from(v),
            Param::Vector(t) => t.copy_from(v),
        }
    }
}

/// The encoder q(z | x, c) and decoder p(x | z, c). Hidden layers use tanh; the decoder output
/// is a sigmoid, since grasps are in the [0, 1] training scale.
#[derive(Clone)]
pub(crate) struct Network {
    pub sizes: Sizes,
    /// First encoder layer: x part (with the bias) and condition part.
    enc_x: Linear,
    enc_c: Mat,
    enc_hidden: Vec<Linear>,
    enc_mu: Linear,
    enc_logvar: Linear,
    /// First decoder layer: z part (with the bias) and condition part.
    dec_z: Linear,
    dec_c: Mat,
    dec_hidden: Vec<Linear>,
    dec_out: Linear,
    pub dev: Dev,
}

/// Make a second use of a taped tensor with its own id (see the module doc).
fn copy<S: Shape>(t: &Tensor<S, f32, Dev, Taped>) -> Tensor<S, f32, Dev, Taped> {
    t.retaped::<Taped>() * 1.0
}

impl Network {
    /// A freshly initialised network (seeded).
    pub fn new(sizes: Sizes, rng: &mut ChaCha8Rng) -> Self {
        let dev = Dev::default();
        let h = &sizes.hidden;
        let first = h[0];
        let last = h[h.len() - 1];
        let mut cond = |out: usize| {
            let a = 1.0 / (sizes.c as f32).sqrt();
            let v: Vec<f32> = (0..sizes.c * out).map(|_| rng.gen_range(-a..a)).collect();
            dev.tensor_from_vec(v, (sizes.c, out))
        };
        let enc_c = cond(first);
        let dec_c = cond(last);
        let enc_x = Linear::new(&dev, rng, sizes.d, first);
        let enc_hidden = h
            .windows(2)
            .map(|w| Linear::new(&dev, rng, w[0], w[1]))
            .collect();
        let enc_mu = Linear::new(&dev, rng, last, sizes.dz);
        let enc_logvar = Linear::new(&dev, rng, last, sizes.dz);
        let dec_z = Linear::new(&dev, rng, sizes.dz, last);
        let dec_hidden = h
            .windows(2)
            .rev()
            .map(|w| Linear::new(&dev, rng, w[1], w[0]))
            .collect();
        let dec_out = Linear::new(&dev, rng, first, sizes.d);
        Self {
            sizes,
            enc_x,
            enc_c,
            enc_hidden,
            enc_mu,
            enc_logvar,
            dec_z,
            dec_c,
            dec_hidden,
            dec_out,
            dev,
        }
    }

    /// Every parameter with its checkpoint name, in a fixed order.
    pub fn params(&mut self) -> Vec<(String, Param<'_>)> {
        let mut out = Vec::new();
        linear(&mut out, "enc.in.x", &mut self.enc_x);
        out.push(("enc.in.c.w".into(), Param::Matrix(&mut self.enc_c)));
        for (i, l) in self.enc_hidden.iter_mut().enumerate() {
            linear(&mut out, &format!("enc.h{}", i + 1), l);
        }
        linear(&mut out, "enc.mu", &mut self.enc_mu);
        linear(&mut out, "enc.logvar", &mut self.enc_logvar);
        linear(&mut out, "dec.in.z", &mut self.dec_z);
        out.push(("dec.in.c.w".into(), Param::Matrix(&mut self.dec_c)));
        for (i, l) in self.dec_hidden.iter_mut().enumerate() {
            linear(&mut out, &format!("dec.h{}", i + 1), l);
        }
        linear(&mut out, "dec.out", &mut self.dec_out);
        out
    }

    /// (μ, log σ²) for inputs `x` (n × D, training scale) and one-hot conditions `c` (n × C).
    pub fn encode<T: Tape<f32, Dev> + Merge<NoneTape> + Merge<T>>(
        &self,
        x: Mat<T>,
        c: Mat<T>,
    ) -> (Mat<T>, Mat<T>) {
        let h = self.hidden_in(&self.enc_x, &self.enc_c, x, c);
        let h = self.enc_hidden.iter().fold(h, |h, l| tanh(l.forward(h)));
        let (h, tape) = h.split_tape();
        let mu = self.enc_mu.forward(h.clone().put_tape(tape));
        let logvar = self.enc_logvar.forward(h.put_tape(T::default()));
        (mu, logvar)
    }

    /// x̂ (n × D, training scale) for codes `z` (n × d_z) and one-hot conditions `c`.
    pub fn decode<T: Tape<f32, Dev> + Merge<NoneTape> + Merge<T>>(
        &self,
        z: Mat<T>,
        c: Mat<T>,
    ) -> Mat<T> {
        let h = self.hidden_in(&self.dec_z, &self.dec_c, z, c);
        let h = self.dec_hidden.iter().fold(h, |h, l| tanh(l.forward(h)));
        self.dec_out.forward(h).sigmoid()
    }

    /// ∂/∂z of Σ decode(z, c) ⊙ `upstream` with the weights held fixed: the decoder's
    /// vector–Jacobian product, by dfdx's autodiff (row-major, n × d_z). The weights' own
    /// gradients are computed by the same backward pass and dropped.
    pub fn decode_pullback(&self, z: Mat, c: Mat, upstream: Mat) -> Vec<f32> {
        let x = self.decode(z.clone().leaky_traced(), c.leaky_traced());
        let grads = (x * upstream).sum().backward();
        grads.get(&z).as_vec()
    }

    fn hidden_in<T: Tape<f32, Dev> + Merge<NoneTape> + Merge<T>>(
        &self,
        input: &Linear,
        cond: &Mat,
        x: Mat<T>,
        c: Mat<T>,
    ) -> Mat<T> {
        tanh(input.forward(x) + c.matmul(cond.clone()))
    }
}

/// tanh(a) computed as 2 σ(2a) − 1, the same function: dfdx's CPU tanh calls libm's scalar
/// `tanhf`, which measured about twice the cost of these four cheap passes (benches/epoch.rs).
fn tanh<T: Tape<f32, Dev>>(a: Mat<T>) -> Mat<T> {
    (a * 2.0).sigmoid() * 2.0 - 1.0
}

/// A batch of training data as tensors.
pub(crate) struct Batch {
    /// n × D inputs (training scale).
    pub x: Mat,
    /// n × C one-hot conditions.
    pub c: Mat,
    /// n × d_z standard normal noise for the reparameterisation.
    pub eps: Mat,
    /// n × n real-space distances between the batch's grasps (training scale); only when
    /// the pairwise term is on.
    pub dist: Option<Mat>,
    /// n distances of each grasp to the data centre (training scale).
    pub dist_centre: Vect,
    /// n × 1 ones.
    pub ones: Mat,
    /// n × D: each joint's factor from the training scale to the loss's unit, repeated per
    /// grasp; `None` on the [0, 1] scale (no product, so its numbers stay as they were).
    pub units: Option<Mat>,
}

impl Batch {
    /// A batch from row-major host values: `x` n × D, `c` n × C one-hot, `eps` n × d_z,
    /// `dist` n × n, `dist_centre` n.
    pub fn new(dev: &Dev, d: usize, c: usize, dz: usize, parts: BatchParts) -> Self {
        let n = parts.dist_centre.len();
        Self {
            x: dev.tensor_from_vec(parts.x, (n, d)),
            c: dev.tensor_from_vec(parts.c, (n, c)),
            eps: dev.tensor_from_vec(parts.eps, (n, dz)),
            dist: parts.dist.map(|d| dev.tensor_from_vec(d, (n, n))),
            dist_centre: dev.tensor_from_vec(parts.dist_centre, (n,)),
            ones: dev.tensor_from_vec(vec![1.0; n], (n, 1)),
            units: parts.units.map(|u| {
                let rows: Vec<f32> = (0..n).flat_map(|_| u.iter().copied()).collect();
                dev.tensor_from_vec(rows, (n, d))
            }),
        }
    }
}

/// Host values of a [`Batch`], row-major.
#[derive(Clone)]
pub(crate) struct BatchParts {
    pub x: Vec<f32>,
    pub c: Vec<f32>,
    pub eps: Vec<f32>,
    pub dist: Option<Vec<f32>>,
    pub dist_centre: Vec<f32>,
    /// Per joint (D), the factor to the loss's unit (`None`: the [0, 1] scale).
    pub units: Option<Vec<f32>>,
}

/// The metric tensor in the forms the loss uses.
pub(crate) struct MetricTensors {
    /// G, d_z × d_z.
    pub g: Mat,
    /// −2 G.
    pub minus_2g: Mat,
    /// d_z × 1 ones.
    pub ones: Mat,
}

impl MetricTensors {
    /// From G's row-major values.
    pub fn new(dev: &Dev, dz: usize, g: &[f32]) -> Self {
        Self {
            g: dev.tensor_from_vec(g.to_vec(), (dz, dz)),
            minus_2g: dev.tensor_from_vec(g.iter().map(|v| -2.0 * v).collect(), (dz, dz)),
            ones: dev.tensor_from_vec(vec![1.0; dz], (dz, 1)),
        }
    }
}

/// Squared distances are clamped to at least this before the square root, which keeps it
/// differentiable where a distance is 0 (the diagonal of the pair matrix, whose error then
/// contributes at most 1e-10 and no gradient).
const SQRT_EPS: f32 = 1e-10;

/// The full loss on a batch, with the tape for backward, and each term's value. The
/// reconstruction term enters the total as `recon_factor` × the per-element MSE: 1 for the
/// mean over grasps and joints, D for the thesis' sum over joints (mean over grasps).
pub(crate) fn loss(
    net: &Network,
    batch: &Batch,
    g: &MetricTensors,
    w: &LossWeights,
    recon_factor: f64,
    pair_codes: super::loss::PairCodes,
) -> (Scalar<Taped>, LossTerms) {
    let x_t = batch.x.clone().leaky_traced();
    let c_enc = batch.c.clone().leaky_traced();
    let c_dec = batch.c.clone().leaky_traced();
    let (mu, logvar) = net.encode(x_t, c_enc);

    // z = μ + σ ε, σ = exp(log σ² / 2).
    let sigma = logvar.retaped::<Taped>() * 0.5;
    let z = mu.retaped::<Taped>() + sigma.exp() * batch.eps.clone();
    // The codes the pair terms measure: μ itself (no extra op, so μ-trained models keep their
    // numbers), or a copy of the sampled z (its tape is shared with μ's).
    let sampled = (pair_codes == super::loss::PairCodes::Sample).then(|| copy(&z));
    let codes = sampled.as_ref().unwrap_or(&mu);
    let x_hat = net.decode(z, c_dec);
    let diff = x_hat - batch.x.clone();
    let diff = match &batch.units {
        Some(u) => diff * u.clone(),
        None => diff,
    };
    let mse = diff.square().mean();

    let mse_v = f64::from(mse.array());
    let mut terms = LossTerms {
        mse: mse_v,
        kl: 0.0,
        dz: None,
        cz: None,
        total: 0.0,
    };
    let mut total = mse * (recon_factor as f32);
    debug_assert!(
        w.dz == 0.0 || batch.dist.is_some(),
        "D_z needs the batch's distances"
    );
    if let (true, Some(dist)) = (w.dz != 0.0, &batch.dist) {
        let dz = pairwise_term(codes, g, batch, dist);
        terms.dz = Some(f64::from(dz.array()));
        total = total + dz * (w.dz as f32);
    }
    if w.cz != 0.0 {
        let cz = centre_term(codes, g, batch);
        terms.cz = Some(f64::from(cz.array()));
        total = total + cz * (w.cz as f32);
    }

    // KL(q || N(0, I)) = -1/2 Σ (1 + log σ² − μ² − σ²), summed over dims, mean over grasps.
    // It consumes μ and log σ² themselves, and with them the encoder's part of the tape.
    let n = batch.x.shape().0 as f64;
    let kl_sum = (logvar.retaped::<Taped>().exp() + mu.square() - logvar - 1.0).sum();
    let kl = kl_sum * (0.5 / n) as f32;
    terms.kl = f64::from(kl.array());
    total = total + kl * (w.kl as f32);
    terms.total = f64::from(total.array());
    // The sampled codes' own tape holds the copy that links the pair terms to z; the terms
    // used only `retaped` views of it, so it is merged in here or their gradient never
    // reaches the encoder (found by the fused step's finite-difference test).
    if let Some(codes) = sampled {
        let (_, codes_tape) = codes.split_tape();
        let (value, tape) = total.split_tape();
        total = value.put_tape(tape.merge(codes_tape));
    }
    (total, terms)
}

/// D_z = mean over unordered pairs (g(μ_i, μ_j) − d_ij)², with g² in the expanded form
/// q_i + q_j − 2 μ_iᵀ G μ_j (q_i = μ_iᵀ G μ_i) computed as one matrix product
/// `[−2 μG | q | 1] · [μ | 1 | q]ᵀ`, so no n × n broadcast passes are needed; clamped at
/// [`SQRT_EPS`] before the square root. Summing over the full matrix counts every pair twice
/// (the diagonal adds at most n · 1e-10).
fn pairwise_term(mu: &Mat<Taped>, g: &MetricTensors, batch: &Batch, dist: &Mat) -> Scalar<Taped> {
    let n = mu.shape().0;
    let mu_g = mu.retaped::<Taped>().matmul(g.g.clone());
    let q = (mu_g * mu.retaped::<Taped>()).matmul(g.ones.clone());
    let left = (mu.retaped::<Taped>().matmul(g.minus_2g.clone()), copy(&q)).concat_along(Axis::<1>);
    let left = (left, batch.ones.clone()).concat_along(Axis::<1>);
    let right = (copy(mu), batch.ones.clone()).concat_along(Axis::<1>);
    let right = (right, q).concat_along(Axis::<1>);
    let g2 = left.matmul(right.permute::<(usize, usize), _>());
    let err = (g2.clamp(SQRT_EPS, f32::MAX).sqrt() - dist.clone()).square();
    let ordered_pairs = (n * (n - 1)).max(1) as f64;
    err.sum() * (1.0 / ordered_pairs) as f32
}

/// C_z = mean over grasps (g(μ_i, μ̄) − ‖x_i − x̄‖)², μ̄ the mean code of the batch.
fn centre_term(mu: &Mat<Taped>, g: &MetricTensors, batch: &Batch) -> Scalar<Taped> {
    let (n, dz) = *mu.shape();
    let mean = mu.retaped::<Taped>().mean::<(usize,), Axis<0>>();
    let diff = copy(mu) - mean.broadcast_like::<_, Axis<0>>(&(n, dz));
    let g2 = (diff.retaped::<Taped>().matmul(g.g.clone()) * diff).sum::<(usize,), Axis<1>>();
    let gc = g2.clamp(SQRT_EPS, f32::MAX).sqrt();
    (gc - batch.dist_centre.clone()).square().mean()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::loss::PairCodes;
    use rand::SeedableRng;

    /// A small random problem: 7 grasps, D = 3, C = 2, d_z = 2, two hidden layers.
    fn problem() -> (Network, Batch, MetricTensors) {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let sizes = Sizes {
            d: 3,
            c: 2,
            dz: 2,
            hidden: vec![5, 4],
        };
        let net = Network::new(sizes, &mut rng);
        let dev = net.dev.clone();
        let n = 7;
        let x: Vec<f32> = (0..n * 3).map(|_| rng.gen_range(0.0..1.0)).collect();
        let c: Vec<f32> = (0..n)
            .flat_map(|i| if i % 3 == 0 { [1.0, 0.0] } else { [0.0, 1.0] })
            .collect();
        let eps: Vec<f32> = (0..n * 2).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let row = |i: usize| &x[i * 3..i * 3 + 3];
        let dist = |a: &[f32], b: &[f32]| {
            a.iter()
                .zip(b)
                .map(|(p, q)| (p - q) * (p - q))
                .sum::<f32>()
                .sqrt()
        };
        let centre: Vec<f32> = (0..3)
            .map(|j| (0..n).map(|i| row(i)[j]).sum::<f32>() / n as f32)
            .collect();
        let dist_centre: Vec<f32> = (0..n).map(|i| dist(row(i), &centre)).collect();
        let dist: Vec<f32> = (0..n * n).map(|k| dist(row(k / n), row(k % n))).collect();
        let batch = Batch::new(
            &dev,
            3,
            2,
            2,
            BatchParts {
                x: x.clone(),
                c,
                eps,
                dist: Some(dist),
                dist_centre,
                units: None,
            },
        );
        // A non-identity SPD metric (eigenvalues about 1.62 and 0.68).
        let g = MetricTensors::new(&dev, 2, &[1.5, 0.3, 0.3, 0.8]);
        (net, batch, g)
    }

    const WEIGHTS: LossWeights = LossWeights {
        kl: 0.3,
        dz: 0.7,
        cz: 0.5,
    };

    fn values(p: &Param<'_>) -> Vec<f32> {
        match p {
            Param::Matrix(t) => t.as_vec(),
            Param::Vector(t) => t.as_vec(),
        }
    }

    fn set(p: &mut Param<'_>, v: &[f32]) {
        match p {
            Param::Matrix(t) => t.copy_from(v),
            Param::Vector(t) => t.copy_from(v),
        }
    }

    /// Central finite differences agree with dfdx's gradients for the full loss (all four
    /// terms, non-identity G), element by element: |fd − grad| ≤ 1e-3 + 1e-2 |grad| (f32
    /// arithmetic, step 3e-3), with the pair terms on μ and on the sampled codes (whose tape
    /// was once dropped, losing their gradient to the encoder). Every parameter gets a nonzero
    /// gradient, which guards the "untaped copy drops gradients" trap; the pair term's m·mᵀ
    /// guards the same-tensor trap.
    #[test]
    fn gradients_match_finite_differences() {
        for codes in [PairCodes::Mu, PairCodes::Sample] {
            gradients_match_finite_differences_on(codes);
        }
    }

    fn gradients_match_finite_differences_on(codes: PairCodes) {
        let (mut net, batch, g) = problem();
        let (loss, terms) = loss(&net, &batch, &g, &WEIGHTS, 1.0, codes);
        assert!(terms.dz.is_some() && terms.cz.is_some());
        let mut grads = loss.backward();
        let analytic: Vec<Vec<f32>> = net
            .params()
            .iter()
            .map(|(_, p)| match p {
                Param::Matrix(t) => crate::model::adam::grad_of(&mut grads, &**t),
                Param::Vector(t) => crate::model::adam::grad_of(&mut grads, &**t),
            })
            .collect();
        let h = 3e-3f32;
        let mut checked = 0;
        for (k, analytic) in analytic.iter().enumerate() {
            let name = net.params()[k].0.clone();
            let base = values(&net.params()[k].1);
            assert!(analytic.iter().any(|g| *g != 0.0), "{name} got no gradient");
            for (e, an) in analytic.iter().enumerate() {
                let mut eval = |delta: f32| {
                    let mut v = base.clone();
                    v[e] += delta;
                    set(&mut net.params()[k].1, &v);
                    let (l, _) = super::loss(&net, &batch, &g, &WEIGHTS, 1.0, codes);
                    f64::from(l.array())
                };
                let fd = (eval(h) - eval(-h)) / (2.0 * f64::from(h));
                set(&mut net.params()[k].1, &base);
                let an = f64::from(*an);
                assert!(
                    (fd - an).abs() <= 1e-3 + 1e-2 * an.abs(),
                    "{codes:?} {name}[{e}]: fd {fd} vs dfdx {an}"
                );
                checked += 1;
            }
        }
        assert!(checked > 100, "checked {checked} elements");
    }

    #[test]
    fn sampled_pair_codes_measure_z_not_mu() {
        // With --pair-codes sample, D_z is the mean over pairs of (‖z_i − z_j‖ − d_ij)² for the
        // step's z = μ + σ ε, recomputed on the host; it differs from the μ value (ε ≠ 0).
        let (net, batch, _) = problem();
        let g = MetricTensors::new(&net.dev, 2, &[1.0, 0.0, 0.0, 1.0]);
        let w = LossWeights {
            kl: 0.0,
            dz: 1.0,
            cz: 0.0,
        };
        let (_, on_z) = loss(&net, &batch, &g, &w, 1.0, PairCodes::Sample);
        let (_, on_mu) = loss(&net, &batch, &g, &w, 1.0, PairCodes::Mu);
        let (mu_t, logvar_t) = net.encode(batch.x.clone(), batch.c.clone());
        let z = (mu_t + (logvar_t * 0.5).exp() * batch.eps.clone()).as_vec();
        let d = batch.dist.as_ref().expect("distances").as_vec();
        let n = 7;
        let mut sum = 0.0;
        for i in 0..n {
            for j in (i + 1)..n {
                let g = (f64::from(z[2 * i] - z[2 * j]).powi(2)
                    + f64::from(z[2 * i + 1] - z[2 * j + 1]).powi(2))
                .sqrt();
                sum += (g - f64::from(d[i * n + j])).powi(2);
            }
        }
        let by_hand = sum / 21.0;
        let on_z = on_z.dz.expect("computed");
        assert!((on_z - by_hand).abs() < 1e-5, "{on_z} vs {by_hand}");
        let on_mu = on_mu.dz.expect("computed");
        assert!((on_mu - on_z).abs() > 1e-3, "μ {on_mu} vs z {on_z}");
    }

    #[test]
    fn terms_match_their_definitions() {
        // With G = I and μ from the network, D_z is the mean over pairs of
        // (‖μ_i − μ_j‖ − d_ij)², recomputed here on the host.
        let (net, batch, _) = problem();
        let g = MetricTensors::new(&net.dev, 2, &[1.0, 0.0, 0.0, 1.0]);
        let (_, terms) = loss(
            &net,
            &batch,
            &g,
            &LossWeights {
                kl: 1.0,
                dz: 1.0,
                cz: 1.0,
            },
            1.0,
            PairCodes::Mu,
        );
        let (mu, logvar) = net.encode(batch.x.clone(), batch.c.clone());
        let (mu, lv, d) = (
            mu.as_vec(),
            logvar.as_vec(),
            batch.dist.as_ref().expect("distances").as_vec(),
        );
        let n = 7;
        let m = |i: usize| [f64::from(mu[2 * i]), f64::from(mu[2 * i + 1])];
        let mut sum = 0.0;
        for i in 0..n {
            for j in (i + 1)..n {
                let (a, b) = (m(i), m(j));
                let g = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                sum += (g - f64::from(d[i * n + j])).powi(2);
            }
        }
        let dz = sum / 21.0;
        assert!(
            (terms.dz.expect("computed") - dz).abs() < 1e-5,
            "{:?} vs {dz}",
            terms.dz
        );
        let kl: f64 = (0..n * 2)
            .map(|k| {
                let (m, l) = (f64::from(mu[k]), f64::from(lv[k]));
                -0.5 * (1.0 + l - m * m - l.exp())
            })
            .sum::<f64>()
            / n as f64;
        assert!((terms.kl - kl).abs() < 1e-5, "{} vs {kl}", terms.kl);
        assert!(terms.mse > 0.0 && terms.total > terms.mse);
        // The summed reconstruction term, by hand: Σ over grasps and joints of (x̂ − x)² / n,
        // with x̂ decoded from z = μ + σ ε; with only it weighted, the total is that sum.
        let (_, summed) = loss(
            &net,
            &batch,
            &g,
            &LossWeights {
                kl: 0.0,
                dz: 0.0,
                cz: 0.0,
            },
            batch.x.shape().1 as f64,
            PairCodes::Mu,
        );
        let (mu_t, logvar_t) = net.encode(batch.x.clone(), batch.c.clone());
        let z = mu_t + (logvar_t * 0.5).exp() * batch.eps.clone();
        let x_hat = net.decode(z, batch.c.clone()).as_vec();
        let x = batch.x.as_vec();
        let by_hand: f64 = x_hat
            .iter()
            .zip(&x)
            .map(|(a, b)| f64::from(a - b).powi(2))
            .sum::<f64>()
            / n as f64;
        assert!(
            (summed.total - by_hand).abs() < 1e-5 * by_hand.max(1.0),
            "{} vs {by_hand}",
            summed.total
        );
        assert!((summed.mse * x.len() as f64 / n as f64 - by_hand).abs() < 1e-5);
    }
}
