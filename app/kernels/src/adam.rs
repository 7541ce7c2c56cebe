//! Adam's per-element update, vectorised where the CPU allows, with the scalar loop's numbers.
//!
//! Every operation is a correctly rounded IEEE one (multiply, add, subtract, divide, square
//! root) applied lane by lane in the scalar loop's order, and nothing is fused (no FMA
//! contraction: Rust does not contract), so the 8-wide loop gives the scalar loop's bits. With
//! mini-batches the update runs once per step over every parameter, a fifth of a step's time in
//! scalar code.

/// Adam's constants for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdamStep {
    /// Learning rate.
    pub lr: f32,
    /// First-moment decay β₁.
    pub beta1: f32,
    /// Second-moment decay β₂.
    pub beta2: f32,
    /// ε added to √v̂.
    pub eps: f32,
    /// This step's bias corrections 1 − β₁ᵗ and 1 − β₂ᵗ.
    pub bias_correction: (f32, f32),
}

/// Update `values` in place from `grad` and the moments `m`, `v` (all of one length):
/// m ← β₁m + (1−β₁)g, v ← β₂v + (1−β₂)g², w ← w − lr·(m/bc₁)/(√(v/bc₂) + ε).
pub fn adam_update(s: &AdamStep, values: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32]) {
    assert!(grad.len() == values.len() && m.len() == values.len() && v.len() == values.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected just above.
        unsafe { adam_avx2(s, values, grad, m, v) };
        return;
    }
    adam_scalar(s, values, grad, m, v);
}

#[inline(always)]
fn adam_scalar(s: &AdamStep, values: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32]) {
    let (bc1, bc2) = s.bias_correction;
    for ((w, g), (m, v)) in values
        .iter_mut()
        .zip(grad)
        .zip(m.iter_mut().zip(v.iter_mut()))
    {
        *m = s.beta1 * *m + (1.0 - s.beta1) * g;
        *v = s.beta2 * *v + (1.0 - s.beta2) * g * g;
        let m_hat = *m / bc1;
        let v_hat = *v / bc2;
        *w -= s.lr * m_hat / (v_hat.sqrt() + s.eps);
    }
}

/// The scalar loop compiled for AVX2 (8 lanes): the same operations, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn adam_avx2(s: &AdamStep, values: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32]) {
    adam_scalar(s, values, grad, m, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vectorised update gives the scalar loop's bits, on lengths that leave every
    /// remainder, with gradients across magnitudes (zeros, tiny, huge) and many steps.
    #[test]
    fn the_vectorised_update_equals_the_scalar_loop_bit_for_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 40) as f32 / (1u64 << 24) as f32 - 0.5;
            let scale = [0.0, 1e-30, 1e-6, 1.0, 1e6][(state % 5) as usize];
            unit * scale
        };
        for n in [1usize, 7, 8, 9, 63, 64, 100, 4096] {
            let mut w1: Vec<f32> = (0..n).map(|i| (i as f32 * 0.37).sin()).collect();
            let (mut m1, mut v1) = (vec![0.0f32; n], vec![0.0f32; n]);
            let (mut w2, mut m2, mut v2) = (w1.clone(), m1.clone(), v1.clone());
            let w0 = w1.clone();
            for t in 1..=20 {
                let g: Vec<f32> = (0..n).map(|_| next()).collect();
                let s = AdamStep {
                    lr: 3e-3,
                    beta1: 0.9,
                    beta2: 0.999,
                    eps: 1e-8,
                    bias_correction: (1.0 - 0.9f32.powi(t), 1.0 - 0.999f32.powi(t)),
                };
                adam_update(&s, &mut w1, &g, &mut m1, &mut v1);
                adam_scalar(&s, &mut w2, &g, &mut m2, &mut v2);
            }
            let bits = |x: &[f32]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&w1), bits(&w2), "n = {n}");
            assert_eq!(bits(&m1), bits(&m2), "n = {n}");
            assert_eq!(bits(&v1), bits(&v2), "n = {n}");
            // The update moved the weights (a test that compared untouched values would pass).
            assert_ne!(bits(&w1), bits(&w0), "n = {n}");
        }
    }
}
