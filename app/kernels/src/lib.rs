//! One training step of Synergy Workbench's CVAE, written out by hand on host buffers.
//!
//! The workbench's network and loss are defined on dfdx (`synergy::model::network`), whose
//! autodiff records every element-wise operation as its own pass with its own buffer and index
//! iteration. For this one fixed network that overhead is most of an epoch, so the step is also
//! written out here: the same forward, the same loss terms and the same backward, with each chain
//! of element-wise operations fused into one loop and every buffer kept between steps.
//!
//! It is written to give dfdx's numbers bit for bit, not merely close ones: every matrix product
//! is the call dfdx's CPU kernel makes (`gemm::gemm` with the same operands, strides,
//! accumulation flag and thread count), every element-wise operation is the same `f32`
//! expression through the same `num_traits::Float` methods (and `exp` the C library's values,
//! computed vectorised by its own algorithm: [`exp`]), every reduction adds in dfdx's
//! order, and a tensor used more than once accumulates its gradient contributions in the order
//! dfdx's tape replays them (the reverse of recording). Two products are not made at all, as
//! their values are known exactly: one-hot conditions times their weights (a row of the
//! weights) and a gradient times a row of ones (the gradient, repeated). The app's tests train with both and
//! compare weights for equality. (Where dfdx adds a contribution into a zeroed gradient buffer,
//! `0 + g`, this writes `g`: the two differ only in the sign of a zero, which no later
//! operation here can turn into a different non-zero value.)
//!
//! Parameters are in the app's checkpoint order ([`Layout::shapes`]):
//! `enc.in.x.{w,b}`, `enc.in.c.w`, `enc.h{i}.{w,b}`, `enc.mu.{w,b}`, `enc.logvar.{w,b}`,
//! `dec.in.z.{w,b}`, `dec.in.c.w`, `dec.h{i}.{w,b}`, `dec.out.{w,b}`; matrices row-major
//! fan_in × fan_out.

use num_traits::Float;

mod adam;
mod distance;
mod exp;

pub use adam::{adam_update, AdamStep};
pub use distance::{pair_distance, pair_distances};

/// Squared distances are clamped to at least this before the square root (as in the app's loss).
pub const SQRT_EPS: f32 = 1e-10;

/// The sizes of the network.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sizes {
    /// Joints, D.
    pub d: usize,
    /// Conditions, C.
    pub c: usize,
    /// Latent size, d_z.
    pub dz: usize,
    /// Encoder hidden widths; the decoder mirrors them.
    pub hidden: Vec<usize>,
}

/// Which codes the pair terms measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Codes {
    /// The encoder means μ.
    Mu,
    /// The step's sampled z = μ + σ ε.
    Sample,
}

/// The loss weights, as the `f32` factors the loss multiplies by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// On the per-element MSE (1 for the mean, D for the sum over joints).
    pub recon: f32,
    /// On the KL divergence.
    pub kl: f32,
    /// On D_z; `None` leaves the term out (weight 0).
    pub dz: Option<f32>,
    /// On C_z; `None` leaves the term out.
    pub cz: Option<f32>,
}

/// One batch, row-major.
#[derive(Debug, Clone, Copy)]
pub struct Batch<'a> {
    /// Grasps, n × D (training scale).
    pub x: &'a [f32],
    /// One-hot conditions, n × C.
    pub c: &'a [f32],
    /// Standard normal noise, n × d_z.
    pub eps: &'a [f32],
    /// Real-space distances, n × n (needed when D_z is on).
    pub dist: Option<&'a [f32]>,
    /// Distances to the data centre, n.
    pub dist_centre: &'a [f32],
    /// Per joint (D), the factor from the training scale to the loss's unit; `None` weighs
    /// every joint 1 (and skips the multiplication).
    pub units: Option<&'a [f32]>,
}

/// The metric tensor G (d_z × d_z, row-major) and −2G, the forms the pair terms multiply by.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    g: Vec<f32>,
    minus_2g: Vec<f32>,
}

impl Metric {
    /// From G's row-major values.
    pub fn new(g: &[f32]) -> Self {
        Self {
            g: g.to_vec(),
            minus_2g: g.iter().map(|v| -2.0 * v).collect(),
        }
    }
}

/// The loss terms of one step (each as the `f32` the loss computed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terms {
    /// Per-element reconstruction MSE.
    pub mse: f32,
    /// KL divergence, summed over latent dims, mean over grasps.
    pub kl: f32,
    /// D_z, when on.
    pub dz: Option<f32>,
    /// C_z, when on.
    pub cz: Option<f32>,
    /// The weighted sum.
    pub total: f32,
}

/// dfdx's CPU matrix product, called as dfdx calls it: C (m × n) = A (m × k) · B (k × n), or
/// C += A · B when `accum`, with `[row, column]` strides.
#[allow(clippy::too_many_arguments)]
fn matmul(
    (m, k, n): (usize, usize, usize),
    accum: bool,
    a: &[f32],
    astr: [usize; 2],
    b: &[f32],
    bstr: [usize; 2],
    c: &mut [f32],
    cstr: [usize; 2],
) {
    let end = |rows: usize, cols: usize, s: [usize; 2]| (rows - 1) * s[0] + (cols - 1) * s[1] + 1;
    assert!(m > 0 && k > 0 && n > 0, "empty product {m}×{k}·{k}×{n}");
    assert!(a.len() >= end(m, k, astr), "lhs too short");
    assert!(b.len() >= end(k, n, bstr), "rhs too short");
    assert!(c.len() >= end(m, n, cstr), "destination too short");
    // SAFETY: the asserts above keep every index gemm reads or writes inside the slices, and
    // the destination is borrowed mutably, so it cannot overlap an operand.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            cstr[1] as isize,
            cstr[0] as isize,
            accum,
            a.as_ptr(),
            astr[1] as isize,
            astr[0] as isize,
            b.as_ptr(),
            bstr[1] as isize,
            bstr[0] as isize,
            if accum { 1.0 } else { 0.0 },
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::Rayon(rayon::current_num_threads()),
        )
    }
}

/// `out (n × fo) = x (n × fi) · W`.
fn product_forward(x: &[f32], n: usize, fi: usize, w: &[f32], fo: usize, out: &mut [f32]) {
    matmul((n, fi, fo), false, x, [fi, 1], w, [fo, 1], out, [fo, 1]);
}

/// `out (n × fo) = x (n × fi) · W + b`.
fn dense_forward(x: &[f32], n: usize, fi: usize, w: &[f32], b: &[f32], out: &mut [f32]) {
    let fo = b.len();
    product_forward(x, n, fi, w, fo, out);
    for row in out[..n * fo].chunks_exact_mut(fo) {
        for (o, b) in row.iter_mut().zip(b) {
            *o += *b;
        }
    }
}

/// The backward of [`product_forward`] for the upstream gradient `g` (n × fo): the weight
/// gradient `xᵀ g`, and the input gradient `g Wᵀ` when asked for, written (`false`) or added
/// into what `gx` holds (`true`). dfdx adds every product into a gradient buffer; where that
/// buffer is still zero this writes instead, which differs only in the sign of a zero sum.
#[allow(clippy::too_many_arguments)]
fn product_backward(
    x: &[f32],
    n: usize,
    fi: usize,
    w: &[f32],
    g: &[f32],
    gw: &mut [f32],
    gx: Option<(&mut [f32], bool)>,
) {
    let fo = gw.len() / fi;
    if let Some((gx, accumulate)) = gx {
        matmul((n, fo, fi), accumulate, g, [fo, 1], w, [1, fo], gx, [fi, 1]);
    }
    matmul((fi, n, fo), false, x, [1, fi], g, [fo, 1], gw, [fo, 1]);
}

/// Column sums of `g` (rows of `gb.len()`), added row by row as dfdx's broadcast backward does.
fn bias_backward(g: &[f32], gb: &mut [f32]) {
    gb.fill(0.0);
    for row in g.chunks_exact(gb.len()) {
        for (s, v) in gb.iter_mut().zip(row) {
            *s += *v;
        }
    }
}

/// What a trunk's first layer adds to `x W + b` before its tanh: the condition's part.
#[derive(Clone, Copy)]
enum Extra<'a> {
    /// Nothing (a hidden layer).
    Nothing,
    /// Row `objects[i]` of the condition weights for row i (one-hot conditions).
    Gathered { w: &'a [f32], objects: &'a [usize] },
    /// The product c W_c, n × fo.
    Product(&'a [f32]),
}

/// tanh(x W + b + extra) as 2σ(2a) − 1: `s` receives σ(2a) (kept for the backward) and `h`
/// the output. exp(−2a) goes through [`exp::exp_into`], the library's values vectorised.
#[allow(clippy::too_many_arguments)]
fn tanh_layer_forward(
    x: &[f32],
    n: usize,
    fi: usize,
    w: &[f32],
    b: &[f32],
    extra: Extra<'_>,
    s: &mut [f32],
    h: &mut [f32],
) {
    let fo = b.len();
    product_forward(x, n, fi, w, fo, s);
    // a = (x W + b) + extra, then t = 2a, stored negated in h for exp(−t).
    for (i, (row, t)) in s.chunks_exact(fo).zip(h.chunks_exact_mut(fo)).enumerate() {
        let extra = match extra {
            Extra::Nothing => None,
            Extra::Gathered { w, objects } => Some(&w[objects[i] * fo..(objects[i] + 1) * fo]),
            Extra::Product(m) => Some(&m[i * fo..(i + 1) * fo]),
        };
        match extra {
            None => {
                for ((t, v), b) in t.iter_mut().zip(row).zip(b) {
                    *t = -((*v + *b) * 2.0);
                }
            }
            Some(e) => {
                for (((t, v), b), e) in t.iter_mut().zip(row).zip(b).zip(e) {
                    *t = -(((*v + *b) + *e) * 2.0);
                }
            }
        }
    }
    exp::exp_into(&h[..n * fo], &mut s[..n * fo]);
    for (s, h) in s.iter_mut().zip(h.iter_mut()) {
        let sig = 1.0 / (1.0 + *s);
        *s = sig;
        *h = sig * 2.0 - 1.0;
    }
}

/// The backward of [`tanh_layer_forward`]'s activation and bias in one pass: `g` holds ∂/∂h
/// on entry and ∂/∂a on exit; `gb` receives the bias gradient (column sums in row order).
fn tanh_layer_backward(s: &[f32], g: &mut [f32], gb: &mut [f32]) {
    let fo = gb.len();
    gb.fill(0.0);
    for (s_row, g_row) in s.chunks_exact(fo).zip(g.chunks_exact_mut(fo)) {
        for ((s, g), b) in s_row.iter().zip(g_row.iter_mut()).zip(gb.iter_mut()) {
            let g_u = 1.0 * *g;
            let g_s = 2.0 * g_u;
            let g_t = (*s * (1.0 - *s)) * g_s;
            *g = 2.0 * g_t;
            *b += *g;
        }
    }
}

/// Where one dense layer's parameters are, and its sizes.
#[derive(Debug, Clone, Copy)]
struct Dense {
    w: usize,
    b: usize,
    fi: usize,
    fo: usize,
}

/// A tanh trunk: a first layer on (input, condition), then hidden layers.
#[derive(Debug, Clone)]
struct Trunk {
    first: Dense,
    cond: usize,
    hidden: Vec<Dense>,
}

impl Trunk {
    fn widths(&self) -> impl Iterator<Item = usize> + '_ {
        std::iter::once(self.first.fo).chain(self.hidden.iter().map(|l| l.fo))
    }
}

/// Where every parameter is in the parameter list.
#[derive(Debug, Clone)]
pub struct Layout {
    sizes: Sizes,
    enc: Trunk,
    mu: Dense,
    logvar: Dense,
    dec: Trunk,
    out: Dense,
    shapes: Vec<(usize, usize)>,
}

impl Layout {
    /// The layout of a network of these sizes.
    pub fn new(sizes: &Sizes) -> Self {
        assert!(!sizes.hidden.is_empty(), "at least one hidden layer");
        let mut shapes: Vec<(usize, usize)> = Vec::new();
        let dense = |shapes: &mut Vec<(usize, usize)>, fi: usize, fo: usize| {
            shapes.push((fi, fo));
            shapes.push((1, fo));
            Dense {
                w: shapes.len() - 2,
                b: shapes.len() - 1,
                fi,
                fo,
            }
        };
        let h = &sizes.hidden;
        let (first, last) = (h[0], h[h.len() - 1]);
        let enc_first = dense(&mut shapes, sizes.d, first);
        shapes.push((sizes.c, first));
        let enc_cond = shapes.len() - 1;
        let enc_hidden = h
            .windows(2)
            .map(|w| dense(&mut shapes, w[0], w[1]))
            .collect();
        let mu = dense(&mut shapes, last, sizes.dz);
        let logvar = dense(&mut shapes, last, sizes.dz);
        let dec_first = dense(&mut shapes, sizes.dz, last);
        shapes.push((sizes.c, last));
        let dec_cond = shapes.len() - 1;
        let dec_hidden = h
            .windows(2)
            .rev()
            .map(|w| dense(&mut shapes, w[1], w[0]))
            .collect();
        let out = dense(&mut shapes, first, sizes.d);
        Self {
            sizes: sizes.clone(),
            enc: Trunk {
                first: enc_first,
                cond: enc_cond,
                hidden: enc_hidden,
            },
            mu,
            logvar,
            dec: Trunk {
                first: dec_first,
                cond: dec_cond,
                hidden: dec_hidden,
            },
            out,
            shapes,
        }
    }

    /// Every parameter's (rows, columns) in order; a bias is (1, fan_out).
    pub fn shapes(&self) -> &[(usize, usize)] {
        &self.shapes
    }
}

/// A trunk's activations: per layer σ(2a) and the output h, n × width each.
#[derive(Debug, Default)]
struct TrunkActs {
    s: Vec<Vec<f32>>,
    h: Vec<Vec<f32>>,
}

/// Every buffer of a step, sized for n grasps and kept between steps.
#[derive(Debug, Default)]
struct Workspace {
    n: usize,
    enc: TrunkActs,
    dec: TrunkActs,
    /// n × width scratch (the condition product, then gradients through a trunk).
    tmp: Vec<f32>,
    /// Each grasp's condition (the column of its one-hot row).
    objects: Vec<usize>,
    grad_h: Vec<f32>,
    grad_h2: Vec<f32>,
    mu: Vec<f32>,
    logvar: Vec<f32>,
    /// exp(log σ² / 2).
    sigma: Vec<f32>,
    z: Vec<f32>,
    codes: Vec<f32>,
    x_hat: Vec<f32>,
    diff: Vec<f32>,
    lv_exp: Vec<f32>,
    g_mu: Vec<f32>,
    g_lv: Vec<f32>,
    g_z: Vec<f32>,
    g_codes: Vec<f32>,
    pair: PairBuffers,
    centre: CentreBuffers,
}

/// Buffers of D_z, for `n` grasps (0: not yet sized).
#[derive(Debug, Default)]
struct PairBuffers {
    n: usize,
    /// d_z × 1 ones: q = (mG ⊙ m) · 1 is the product dfdx makes.
    ones: Vec<f32>,
    mg: Vec<f32>,
    q: Vec<f32>,
    left: Vec<f32>,
    right: Vec<f32>,
    g2: Vec<f32>,
    root: Vec<f32>,
    dd: Vec<f32>,
    g_g2: Vec<f32>,
    g_left: Vec<f32>,
    g_right: Vec<f32>,
    g_mm2: Vec<f32>,
    g_q: Vec<f32>,
    g_mg: Vec<f32>,
}

/// Buffers of C_z.
#[derive(Debug, Default)]
struct CentreBuffers {
    mean: Vec<f32>,
    diff: Vec<f32>,
    dg: Vec<f32>,
    g2: Vec<f32>,
    root: Vec<f32>,
    e: Vec<f32>,
    g_diff: Vec<f32>,
    g_dg: Vec<f32>,
    g_mean: Vec<f32>,
}

impl PairBuffers {
    fn fit(&mut self, dz: usize, n: usize) {
        self.n = n;
        self.ones = vec![1.0; dz];
        let k2 = dz + 2;
        for v in [&mut self.mg, &mut self.g_mm2, &mut self.g_mg] {
            sized(v, n * dz);
        }
        for v in [
            &mut self.left,
            &mut self.right,
            &mut self.g_left,
            &mut self.g_right,
        ] {
            sized(v, n * k2);
        }
        for v in [&mut self.g2, &mut self.root, &mut self.dd, &mut self.g_g2] {
            sized(v, n * n);
        }
        sized(&mut self.q, n);
        sized(&mut self.g_q, n);
    }
}

fn sized(v: &mut Vec<f32>, len: usize) {
    v.clear();
    v.resize(len, 0.0);
}

impl Workspace {
    /// Size every buffer for n grasps; D_z's n × n buffers only when `pair` (memory stays
    /// linear in n without the pair term).
    fn fit(&mut self, layout: &Layout, n: usize, pair: bool) {
        if pair && self.pair.n != n {
            self.pair.fit(layout.sizes.dz, n);
        }
        if self.n == n && !self.mu.is_empty() {
            return;
        }
        let s = &layout.sizes;
        let widest = s.hidden.iter().copied().max().unwrap_or(1).max(s.d);
        self.n = n;
        for (acts, trunk) in [(&mut self.enc, &layout.enc), (&mut self.dec, &layout.dec)] {
            acts.s = trunk.widths().map(|w| vec![0.0; n * w]).collect();
            acts.h = trunk.widths().map(|w| vec![0.0; n * w]).collect();
        }
        for v in [&mut self.tmp, &mut self.grad_h, &mut self.grad_h2] {
            sized(v, n * widest);
        }
        for v in [
            &mut self.mu,
            &mut self.logvar,
            &mut self.sigma,
            &mut self.z,
            &mut self.codes,
            &mut self.lv_exp,
            &mut self.g_mu,
            &mut self.g_lv,
            &mut self.g_z,
            &mut self.g_codes,
        ] {
            sized(v, n * s.dz);
        }
        sized(&mut self.x_hat, n * s.d);
        sized(&mut self.diff, n * s.d);
        let c = &mut self.centre;
        for v in [&mut c.diff, &mut c.dg, &mut c.g_diff, &mut c.g_dg] {
            sized(v, n * s.dz);
        }
        for v in [&mut c.g2, &mut c.root, &mut c.e] {
            sized(v, n);
        }
        sized(&mut c.mean, s.dz);
        sized(&mut c.g_mean, s.dz);
    }
}

/// The training step: forward, loss and backward of the app's CVAE loss.
#[derive(Debug)]
pub struct Step {
    layout: Layout,
    ws: Workspace,
}

impl Step {
    /// A step for a network of these sizes.
    pub fn new(sizes: &Sizes) -> Self {
        Self {
            layout: Layout::new(sizes),
            ws: Workspace::default(),
        }
    }

    /// The parameter layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Run one step on a batch of `n` grasps: the loss terms, with every parameter's gradient
    /// of the weighted total written into `grads` (same order and sizes as `params`).
    pub fn run(
        &mut self,
        params: &[Vec<f32>],
        grads: &mut [Vec<f32>],
        batch: &Batch<'_>,
        metric: &Metric,
        weights: &Weights,
        codes: Codes,
    ) -> Terms {
        let l = &self.layout;
        let s = &l.sizes;
        let (d, dz) = (s.d, s.dz);
        let n = batch.dist_centre.len();
        assert!(n >= 1, "an empty batch");
        assert_eq!(params.len(), l.shapes.len(), "parameter count");
        assert_eq!(grads.len(), l.shapes.len(), "gradient count");
        for (k, &(r, c)) in l.shapes.iter().enumerate() {
            assert_eq!(params[k].len(), r * c, "parameter {k} size");
            assert_eq!(grads[k].len(), r * c, "gradient {k} size");
        }
        assert_eq!(batch.x.len(), n * d, "x is n × D");
        assert_eq!(batch.c.len(), n * s.c, "c is n × C");
        assert_eq!(batch.eps.len(), n * dz, "eps is n × d_z");
        assert_eq!(metric.g.len(), dz * dz, "G is d_z × d_z");
        self.ws.fit(l, n, weights.dz.is_some());
        let ws = &mut self.ws;
        let p = params;

        // Encoder and reparameterisation.
        let one_hot = one_hot_rows(batch.c, s.c, &mut ws.objects);
        let objects = one_hot.then_some(&ws.objects[..]);
        trunk_forward(
            p,
            &l.enc,
            n,
            batch.x,
            batch.c,
            s.c,
            objects,
            &mut ws.enc,
            &mut ws.tmp,
        );
        let h_enc = ws.enc.h.last().expect("a layer");
        dense_forward(h_enc, n, l.mu.fi, &p[l.mu.w], &p[l.mu.b], &mut ws.mu);
        dense_forward(
            h_enc,
            n,
            l.logvar.fi,
            &p[l.logvar.w],
            &p[l.logvar.b],
            &mut ws.logvar,
        );
        // σ = exp(log σ² / 2), with log σ² / 2 held in `lv_exp` until the KL term's exp.
        for (t, lv) in ws.lv_exp.iter_mut().zip(&ws.logvar) {
            *t = *lv * 0.5;
        }
        exp::exp_into(&ws.lv_exp, &mut ws.sigma);
        for ((z, mu), (sigma, eps)) in
            ws.z.iter_mut()
                .zip(&ws.mu)
                .zip(ws.sigma.iter().zip(batch.eps))
        {
            *z = *mu + *sigma * *eps;
        }
        if codes == Codes::Sample {
            for (c, z) in ws.codes.iter_mut().zip(&ws.z) {
                *c = *z * 1.0;
            }
        }

        // Decoder and reconstruction.
        trunk_forward(
            p,
            &l.dec,
            n,
            &ws.z,
            batch.c,
            s.c,
            objects,
            &mut ws.dec,
            &mut ws.tmp,
        );
        let h_dec = ws.dec.h.last().expect("a layer");
        dense_forward(h_dec, n, l.out.fi, &p[l.out.w], &p[l.out.b], &mut ws.x_hat);
        // x̂ = σ(o): exp(−o) through the vectorised library exp, with −o held in `diff`.
        for (t, o) in ws.diff.iter_mut().zip(&ws.x_hat) {
            *t = -*o;
        }
        exp::exp_into(&ws.diff, &mut ws.x_hat);
        let mut sq_sum = 0.0f32;
        for ((x_hat, diff), x) in ws.x_hat.iter_mut().zip(ws.diff.iter_mut()).zip(batch.x) {
            *x_hat = 1.0 / (1.0 + *x_hat);
            *diff = *x_hat - *x;
        }
        // In the loss's unit, `diff` holds (x̂ − x)·u_j, as dfdx's product does.
        if let Some(units) = batch.units {
            assert_eq!(units.len(), d, "one unit factor per joint");
            for row in ws.diff[..n * d].chunks_exact_mut(d) {
                for (e, u) in row.iter_mut().zip(units) {
                    *e *= *u;
                }
            }
        }
        for diff in &ws.diff[..n * d] {
            sq_sum += Float::powi(*diff, 2);
        }
        let mse = (sq_sum * 1.0) * (1.0 / (n * d) as f64) as f32;
        let mut total = mse * weights.recon;

        let code_rows: &[f32] = match codes {
            Codes::Mu => &ws.mu,
            Codes::Sample => &ws.codes,
        };
        let dz_term = weights.dz.map(|w| {
            let dist = batch.dist.expect("D_z needs the batch's distances");
            assert_eq!(dist.len(), n * n, "distances are n × n");
            let v = pair_forward(code_rows, n, dz, metric, dist, &mut ws.pair);
            total += v * w;
            v
        });
        let cz_term = weights.cz.map(|w| {
            let v = centre_forward(code_rows, n, dz, metric, batch.dist_centre, &mut ws.centre);
            total += v * w;
            v
        });
        exp::exp_into(&ws.logvar, &mut ws.lv_exp);
        let mut kl_sum = 0.0f32;
        for ((lv_exp, lv), mu) in ws.lv_exp.iter().zip(&ws.logvar).zip(&ws.mu) {
            kl_sum += lv_exp + Float::powi(*mu, 2) - lv - 1.0;
        }
        let kl = (kl_sum * 1.0) * (0.5 / n as f64) as f32;
        total += kl * weights.kl;

        // Backward, in the reverse of the order the loss recorded its operations.
        let g_kl_sum = (0.5 / n as f64) as f32 * (weights.kl * 1.0);
        for k in 0..n * dz {
            ws.g_mu[k] = (ws.mu[k] + ws.mu[k]) * g_kl_sum;
            ws.g_lv[k] = -g_kl_sum;
            ws.g_lv[k] += ws.lv_exp[k] * g_kl_sum;
        }
        // The pair terms' gradients go to μ directly, or to the sampled codes first.
        let code_grads: &mut [f32] = match codes {
            Codes::Mu => &mut ws.g_mu,
            Codes::Sample => {
                ws.g_codes.fill(0.0);
                &mut ws.g_codes
            }
        };
        let code_rows: &[f32] = match codes {
            Codes::Mu => &ws.mu,
            Codes::Sample => &ws.codes,
        };
        if let Some(w) = weights.cz {
            centre_backward(n, dz, metric, w * 1.0, &mut ws.centre, code_grads);
        }
        if let Some(w) = weights.dz {
            pair_backward(code_rows, n, dz, metric, w * 1.0, &mut ws.pair, code_grads);
        }

        // ∂/∂x̂ of the reconstruction term, through the output sigmoid.
        let g_sq = (1.0 / (n * d) as f64) as f32 * (weights.recon * 1.0);
        let g_out = &mut ws.grad_h[..n * d];
        for (k, ((g, diff), x_hat)) in g_out.iter_mut().zip(&ws.diff).zip(&ws.x_hat).enumerate() {
            let mut g_diff = (diff + diff) * (g_sq * 1.0);
            if let Some(units) = batch.units {
                g_diff *= units[k % d];
            }
            *g = (x_hat * (1.0 - x_hat)) * (1.0 * g_diff);
        }
        let h_dec = ws.dec.h.last().expect("a layer");
        let fo_last = l.out.fi;
        let (gw, gb) = pair_mut(grads, l.out.w, l.out.b);
        let g_h = &mut ws.grad_h2[..n * fo_last];
        bias_backward(g_out, gb);
        product_backward(
            h_dec,
            n,
            fo_last,
            &p[l.out.w],
            g_out,
            gw,
            Some((g_h, false)),
        );
        std::mem::swap(&mut ws.grad_h, &mut ws.grad_h2);
        trunk_backward(
            p,
            grads,
            &l.dec,
            n,
            &ws.z,
            batch.c,
            s.c,
            &mut ws.dec,
            &mut ws.grad_h,
            &mut ws.grad_h2,
            Some(&mut ws.g_z),
        );
        if codes == Codes::Sample {
            for (g, c) in ws.g_z.iter_mut().zip(&ws.g_codes) {
                *g += 1.0 * *c;
            }
        }
        for k in 0..n * dz {
            let g_z = ws.g_z[k];
            ws.g_mu[k] += 1.0 * g_z;
            let g_sigma = ws.sigma[k] * (batch.eps[k] * (1.0 * g_z));
            ws.g_lv[k] += 0.5 * g_sigma;
        }

        // Encoder: log σ², then μ (the reverse of their recording), into the last hidden layer.
        let h_enc = ws.enc.h.last().expect("a layer");
        let width = l.mu.fi;
        let g_h = &mut ws.grad_h[..n * width];
        let (gw, gb) = pair_mut(grads, l.logvar.w, l.logvar.b);
        bias_backward(&ws.g_lv, gb);
        let w = &p[l.logvar.w];
        product_backward(h_enc, n, width, w, &ws.g_lv, gw, Some((&mut *g_h, false)));
        let (gw, gb) = pair_mut(grads, l.mu.w, l.mu.b);
        bias_backward(&ws.g_mu, gb);
        let w = &p[l.mu.w];
        product_backward(h_enc, n, width, w, &ws.g_mu, gw, Some((&mut *g_h, true)));
        trunk_backward(
            p,
            grads,
            &l.enc,
            n,
            batch.x,
            batch.c,
            s.c,
            &mut ws.enc,
            &mut ws.grad_h,
            &mut ws.grad_h2,
            None,
        );

        Terms {
            mse,
            kl,
            dz: dz_term,
            cz: cz_term,
            total,
        }
    }
}

/// Two distinct gradients, mutably.
fn pair_mut(v: &mut [Vec<f32>], a: usize, b: usize) -> (&mut [f32], &mut [f32]) {
    assert!(a < b, "ordered indices");
    let (lo, hi) = v.split_at_mut(b);
    (&mut lo[a], &mut hi[0])
}

/// Forward through a trunk: first layer tanh(x W + b + c W_c), then tanh(h W + b) per layer.
#[allow(clippy::too_many_arguments)]
fn trunk_forward(
    p: &[Vec<f32>],
    t: &Trunk,
    n: usize,
    input: &[f32],
    cond: &[f32],
    c: usize,
    objects: Option<&[usize]>,
    acts: &mut TrunkActs,
    tmp: &mut [f32],
) {
    let f = t.first;
    let w_c = &p[t.cond];
    // c W_c for a one-hot c is a row of W_c: the product's sum has one nonzero term, so the
    // gathered row is exactly what the product gives (up to the sign of a zero).
    let extra = match objects {
        Some(objects) => Extra::Gathered { w: w_c, objects },
        None => {
            let cm = &mut tmp[..n * f.fo];
            matmul(
                (n, c, f.fo),
                false,
                cond,
                [c, 1],
                w_c,
                [f.fo, 1],
                cm,
                [f.fo, 1],
            );
            Extra::Product(cm)
        }
    };
    let (s, h) = (&mut acts.s[0], &mut acts.h[0]);
    tanh_layer_forward(input, n, f.fi, &p[f.w], &p[f.b], extra, s, h);
    for (i, layer) in t.hidden.iter().enumerate() {
        let (before, after) = acts.h.split_at_mut(i + 1);
        let s = &mut acts.s[i + 1];
        let (w, b) = (&p[layer.w], &p[layer.b]);
        tanh_layer_forward(
            &before[i],
            n,
            layer.fi,
            w,
            b,
            Extra::Nothing,
            s,
            &mut after[0],
        );
    }
}

/// The column of the 1 in each row of `cond` (n × c), into `out`, when every row is one-hot.
fn one_hot_rows(cond: &[f32], c: usize, out: &mut Vec<usize>) -> bool {
    out.clear();
    for row in cond.chunks_exact(c) {
        match row.iter().position(|v| *v == 1.0) {
            Some(k) if row.iter().enumerate().all(|(j, v)| j == k || *v == 0.0) => out.push(k),
            _ => return false,
        }
    }
    true
}

/// Backward through a trunk: `g` holds ∂/∂h of its last layer on entry (n × width); `spare`
/// is scratch of the same size; `g_input` receives the first layer's input gradient when given.
#[allow(clippy::too_many_arguments)]
fn trunk_backward(
    p: &[Vec<f32>],
    grads: &mut [Vec<f32>],
    t: &Trunk,
    n: usize,
    input: &[f32],
    cond: &[f32],
    c: usize,
    acts: &mut TrunkActs,
    g: &mut Vec<f32>,
    spare: &mut Vec<f32>,
    g_input: Option<&mut [f32]>,
) {
    for (i, layer) in t.hidden.iter().enumerate().rev() {
        let width = layer.fo;
        let (gw, gb) = pair_mut(grads, layer.w, layer.b);
        tanh_layer_backward(&acts.s[i + 1], &mut g[..n * width], gb);
        let g_prev = &mut spare[..n * layer.fi];
        let (x, w) = (&acts.h[i], &p[layer.w]);
        product_backward(
            x,
            n,
            layer.fi,
            w,
            &g[..n * width],
            gw,
            Some((g_prev, false)),
        );
        std::mem::swap(g, spare);
    }
    let f = t.first;
    let g_a = &mut g[..n * f.fo];
    tanh_layer_backward(&acts.s[0], g_a, &mut grads[f.b]);
    let g_a = &*g_a;
    matmul(
        (c, n, f.fo),
        false,
        cond,
        [1, c],
        g_a,
        [f.fo, 1],
        &mut grads[t.cond],
        [f.fo, 1],
    );
    let (gw, _) = pair_mut(grads, f.w, f.b);
    product_backward(
        input,
        n,
        f.fi,
        &p[f.w],
        g_a,
        gw,
        g_input.map(|g| (g, false)),
    );
}

/// D_z = mean over ordered pairs (i ≠ j) of (g(m_i, m_j) − d_ij)², g² from one product
/// `[−2 mG | q | 1] · [m | 1 | q]ᵀ` with q_i = m_iᵀ G m_i, as the app's loss computes it.
fn pair_forward(
    m: &[f32],
    n: usize,
    dz: usize,
    metric: &Metric,
    dist: &[f32],
    b: &mut PairBuffers,
) -> f32 {
    let k2 = dz + 2;
    matmul(
        (n, dz, dz),
        false,
        m,
        [dz, 1],
        &metric.g,
        [dz, 1],
        &mut b.mg,
        [dz, 1],
    );
    // prod = mG ⊙ m, then q = prod · 1 (as dfdx's product with a d_z × 1 ones matrix).
    let prod = &mut b.g_mg; // scratch until the backward reuses it
    for k in 0..n * dz {
        prod[k] = b.mg[k] * m[k];
    }
    matmul(
        (n, dz, 1),
        false,
        prod,
        [dz, 1],
        &b.ones,
        [1, 1],
        &mut b.q,
        [1, 1],
    );
    // left = [m (−2G) | q·1 | 1], right = [m·1 | 1 | q].
    let mm2 = &mut b.g_mm2; // scratch until the backward reuses it
    matmul(
        (n, dz, dz),
        false,
        m,
        [dz, 1],
        &metric.minus_2g,
        [dz, 1],
        mm2,
        [dz, 1],
    );
    for i in 0..n {
        let (l, r) = (
            &mut b.left[i * k2..(i + 1) * k2],
            &mut b.right[i * k2..(i + 1) * k2],
        );
        l[..dz].copy_from_slice(&mm2[i * dz..(i + 1) * dz]);
        l[dz] = b.q[i] * 1.0;
        l[dz + 1] = 1.0;
        for j in 0..dz {
            r[j] = m[i * dz + j] * 1.0;
        }
        r[dz] = 1.0;
        r[dz + 1] = b.q[i];
    }
    matmul(
        (n, k2, n),
        false,
        &b.left,
        [k2, 1],
        &b.right,
        [1, k2],
        &mut b.g2,
        [n, 1],
    );
    // An element-wise pass that vectorises, then the sum in dfdx's order (one dependent chain).
    for ((root, dd), (g2, dist)) in b
        .root
        .iter_mut()
        .zip(b.dd.iter_mut())
        .zip(b.g2.iter().zip(dist))
    {
        *root = Float::sqrt(num_traits::clamp(*g2, SQRT_EPS, f32::MAX));
        *dd = *root - *dist;
    }
    let sum =
        b.dd.iter()
            .fold(0.0f32, |sum, dd| sum + Float::powi(*dd, 2));
    let ordered_pairs = (n * (n - 1)).max(1) as f64;
    (sum * 1.0) * (1.0 / ordered_pairs) as f32
}

/// The backward of [`pair_forward`] for the upstream gradient `g_term`, added into `g_m`.
fn pair_backward(
    m: &[f32],
    n: usize,
    dz: usize,
    metric: &Metric,
    g_term: f32,
    b: &mut PairBuffers,
    g_m: &mut [f32],
) {
    let k2 = dz + 2;
    let ordered_pairs = (n * (n - 1)).max(1) as f64;
    let g_sum = (1.0 / ordered_pairs) as f32 * g_term;
    let inputs = b.dd.iter().zip(&b.root).zip(&b.g2);
    for (g, ((dd, root), g2)) in b.g_g2.iter_mut().zip(inputs) {
        let g_dd = (dd + dd) * (g_sum * 1.0);
        let g_root = Float::recip(root + root) * (1.0 * g_dd);
        let inside = (SQRT_EPS..=f32::MAX).contains(g2);
        *g = (if inside { 1.0 } else { 0.0 }) * g_root;
    }
    matmul(
        (n, n, k2),
        false,
        &b.g_g2,
        [n, 1],
        &b.right,
        [k2, 1],
        &mut b.g_left,
        [k2, 1],
    );
    matmul(
        (k2, n, n),
        false,
        &b.left,
        [1, k2],
        &b.g_g2,
        [n, 1],
        &mut b.g_right,
        [1, k2],
    );
    // The concatenations hand each block its slice; the copies of m and q add theirs.
    for i in 0..n {
        let (gl, gr) = (
            &b.g_left[i * k2..(i + 1) * k2],
            &b.g_right[i * k2..(i + 1) * k2],
        );
        b.g_q[i] = gr[dz + 1];
        for j in 0..dz {
            g_m[i * dz + j] += 1.0 * gr[j];
            b.g_mm2[i * dz + j] = gl[j];
        }
        b.g_q[i] += 1.0 * gl[dz];
    }
    matmul(
        (n, dz, dz),
        true,
        &b.g_mm2,
        [dz, 1],
        &metric.minus_2g,
        [1, dz],
        g_m,
        [dz, 1],
    );
    // ∂/∂(mG ⊙ m) is q's gradient broadcast along the row (the product with a 1 × d_z row of
    // ones, a single term per element), then the element-wise product's two sides.
    for (i, g_q) in b.g_q.iter().enumerate() {
        for k in i * dz..(i + 1) * dz {
            b.g_mg[k] = m[k] * *g_q;
            g_m[k] += b.mg[k] * *g_q;
        }
    }
    matmul(
        (n, dz, dz),
        true,
        &b.g_mg,
        [dz, 1],
        &metric.g,
        [1, dz],
        g_m,
        [dz, 1],
    );
}

/// C_z = mean over grasps of (g(m_i, m̄) − ‖x_i − x̄‖)², m̄ the batch's mean code.
fn centre_forward(
    m: &[f32],
    n: usize,
    dz: usize,
    metric: &Metric,
    dist_centre: &[f32],
    b: &mut CentreBuffers,
) -> f32 {
    let inv_n = (1.0 / n as f64) as f32;
    for j in 0..dz {
        let mut sum = 0.0f32;
        for i in 0..n {
            sum += m[i * dz + j];
        }
        b.mean[j] = sum * inv_n;
    }
    for i in 0..n {
        for j in 0..dz {
            b.diff[i * dz + j] = m[i * dz + j] * 1.0 - b.mean[j];
        }
    }
    matmul(
        (n, dz, dz),
        false,
        &b.diff,
        [dz, 1],
        &metric.g,
        [dz, 1],
        &mut b.dg,
        [dz, 1],
    );
    let mut sum = 0.0f32;
    let rows = b.dg.chunks_exact(dz).zip(b.diff.chunks_exact(dz));
    let outs = b.g2.iter_mut().zip(b.root.iter_mut()).zip(b.e.iter_mut());
    for (((dg, diff), ((g2, root), e)), dc) in rows.zip(outs).zip(dist_centre) {
        *g2 = dg.iter().zip(diff).fold(0.0f32, |s, (a, b)| s + a * b);
        *root = Float::sqrt(num_traits::clamp(*g2, SQRT_EPS, f32::MAX));
        *e = *root - dc;
        sum += Float::powi(*e, 2);
    }
    (sum * 1.0) * inv_n
}

/// The backward of [`centre_forward`] for the upstream gradient `g_term`, added into `g_m`.
fn centre_backward(
    n: usize,
    dz: usize,
    metric: &Metric,
    g_term: f32,
    b: &mut CentreBuffers,
    g_m: &mut [f32],
) {
    let inv_n = (1.0 / n as f64) as f32;
    let g_sum = inv_n * g_term;
    for i in 0..n {
        let g_e = (b.e[i] + b.e[i]) * (g_sum * 1.0);
        let g_root = Float::recip(b.root[i] + b.root[i]) * (1.0 * g_e);
        let inside = (SQRT_EPS..=f32::MAX).contains(&b.g2[i]);
        let g_g2 = (if inside { 1.0 } else { 0.0 }) * g_root;
        for j in 0..dz {
            let k = i * dz + j;
            b.g_dg[k] = b.diff[k] * g_g2;
            b.g_diff[k] = b.dg[k] * g_g2;
        }
    }
    matmul(
        (n, dz, dz),
        true,
        &b.g_dg,
        [dz, 1],
        &metric.g,
        [1, dz],
        &mut b.g_diff,
        [dz, 1],
    );
    b.g_mean.fill(0.0);
    for i in 0..n {
        for j in 0..dz {
            let g = b.g_diff[i * dz + j];
            b.g_mean[j] += -g;
            g_m[i * dz + j] += 1.0 * g;
        }
    }
    for j in 0..dz {
        let g_sum = inv_n * b.g_mean[j];
        for i in 0..n {
            g_m[i * dz + j] += g_sum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic pseudo-random stream (no dependency for a test).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.next()
        }
    }

    struct Problem {
        sizes: Sizes,
        params: Vec<Vec<f32>>,
        x: Vec<f32>,
        c: Vec<f32>,
        eps: Vec<f32>,
        dist: Vec<f32>,
        dist_centre: Vec<f32>,
        metric: Metric,
    }

    /// 7 grasps, D = 3, C = 2, d_z = 2, hidden 5, 4 (one hidden layer per trunk); `soft`
    /// conditions are not one-hot, which takes the condition product's general path.
    fn problem(soft: bool) -> Problem {
        let sizes = Sizes {
            d: 3,
            c: 2,
            dz: 2,
            hidden: vec![5, 4],
        };
        let mut r = Lcg(11);
        let layout = Layout::new(&sizes);
        let params = layout
            .shapes()
            .iter()
            .map(|(a, b)| (0..a * b).map(|_| r.range(-0.7, 0.7)).collect())
            .collect();
        let n = 7;
        let x: Vec<f32> = (0..n * 3).map(|_| r.range(0.0, 1.0)).collect();
        let c = (0..n)
            .flat_map(|i| match (soft, i % 3 == 0) {
                (false, true) => [1.0, 0.0],
                (false, false) => [0.0, 1.0],
                (true, _) => [0.25, 0.75],
            })
            .collect();
        let eps = (0..n * 2).map(|_| r.range(-1.0, 1.0)).collect();
        let dist = (0..n * n)
            .map(|k| {
                if k / n == k % n {
                    0.0
                } else {
                    r.range(0.1, 1.0)
                }
            })
            .collect();
        let dist_centre = (0..n).map(|_| r.range(0.1, 0.8)).collect();
        Problem {
            sizes,
            params,
            x,
            c,
            eps,
            dist,
            dist_centre,
            metric: Metric::new(&[1.5, 0.3, 0.3, 0.8]),
        }
    }

    const WEIGHTS: Weights = Weights {
        recon: 3.0,
        kl: 0.3,
        dz: Some(0.7),
        cz: Some(0.5),
    };

    fn run(p: &Problem, params: &[Vec<f32>], codes: Codes) -> (Terms, Vec<Vec<f32>>) {
        let mut step = Step::new(&p.sizes);
        let mut grads: Vec<Vec<f32>> = params.iter().map(|v| vec![0.0; v.len()]).collect();
        let batch = Batch {
            x: &p.x,
            c: &p.c,
            eps: &p.eps,
            dist: Some(&p.dist),
            dist_centre: &p.dist_centre,
            units: None,
        };
        let t = step.run(params, &mut grads, &batch, &p.metric, &WEIGHTS, codes);
        (t, grads)
    }

    /// Every parameter's gradient against central finite differences of the step's own loss
    /// (f32, step 3e-3: |fd − grad| ≤ 1e-3 + 1e-2 |grad|), for both pair codes and both paths
    /// of the condition product; every parameter gets a nonzero gradient.
    #[test]
    fn gradients_match_finite_differences() {
        for (codes, soft) in [
            (Codes::Mu, false),
            (Codes::Sample, false),
            (Codes::Mu, true),
        ] {
            let p = problem(soft);
            let (_, grads) = run(&p, &p.params, codes);
            let h = 3e-3f32;
            for (k, g) in grads.iter().enumerate() {
                assert!(g.iter().any(|v| *v != 0.0), "parameter {k} got no gradient");
                for (e, an) in g.iter().enumerate() {
                    let at = |delta: f32| {
                        let mut q = p.params.clone();
                        q[k][e] += delta;
                        f64::from(run(&p, &q, codes).0.total)
                    };
                    let fd = (at(h) - at(-h)) / (2.0 * f64::from(h));
                    let an = f64::from(*an);
                    assert!(
                        (fd - an).abs() <= 1e-3 + 1e-2 * an.abs(),
                        "{codes:?} soft {soft}: parameter {k}[{e}]: fd {fd} vs {an}"
                    );
                }
            }
        }
    }

    /// The terms by their definitions, recomputed here in f64 from the step's own μ: with
    /// G = I and ε = 0 (so z = μ), D_z is the mean over ordered pairs of (‖μ_i − μ_j‖ − d_ij)².
    /// Negative control: the sampled codes with ε ≠ 0 give another D_z.
    #[test]
    fn pair_term_matches_its_definition() {
        let mut p = problem(false);
        p.metric = Metric::new(&[1.0, 0.0, 0.0, 1.0]);
        let (t, _) = run(&p, &p.params, Codes::Mu);
        // μ by hand: the encoder's forward in f64.
        let l = Layout::new(&p.sizes);
        let n = 7;
        let params = &p.params;
        let dense = |x: &[f64], fi: usize, d: Dense| -> Vec<f64> {
            (0..n)
                .flat_map(|i| {
                    let x = &x[i * fi..(i + 1) * fi];
                    (0..d.fo).map(move |j| {
                        f64::from(params[d.b][j])
                            + (0..fi)
                                .map(|k| x[k] * f64::from(params[d.w][k * d.fo + j]))
                                .sum::<f64>()
                    })
                })
                .collect()
        };
        let x: Vec<f64> = p.x.iter().map(|v| f64::from(*v)).collect();
        let mut a = dense(&x, 3, l.enc.first);
        for i in 0..n {
            let k = usize::from(i % 3 != 0);
            for j in 0..5 {
                a[i * 5 + j] += f64::from(p.params[l.enc.cond][k * 5 + j]);
            }
        }
        let h: Vec<f64> = a.iter().map(|v| v.tanh()).collect();
        let h: Vec<f64> = dense(&h, 5, l.enc.hidden[0])
            .iter()
            .map(|v| v.tanh())
            .collect();
        let mu = dense(&h, 4, l.mu);
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    let g = ((mu[2 * i] - mu[2 * j]).powi(2)
                        + (mu[2 * i + 1] - mu[2 * j + 1]).powi(2))
                    .sqrt();
                    sum += (g - f64::from(p.dist[i * n + j])).powi(2);
                }
            }
        }
        let by_hand = sum / (n * (n - 1)) as f64;
        let dz = f64::from(t.dz.expect("on"));
        assert!((dz - by_hand).abs() < 1e-5, "{dz} vs {by_hand}");
        let (sampled, _) = run(&p, &p.params, Codes::Sample);
        assert!((f64::from(sampled.dz.expect("on")) - by_hand).abs() > 1e-3);
    }
}
