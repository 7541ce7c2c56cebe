//! Adam (Kingma & Ba, 2015) over the network's parameter list, on host memory.
//!
//! The parameters are small (a few thousand floats), so one copy out and in per step costs
//! microseconds and keeps the update plain and bit-reproducible.

use dfdx::prelude::*;

use super::network::{Dev, Param};

/// Adam state: first and second moment estimates per parameter.
pub(crate) struct Adam {
    lr: f32,
    beta1: f32,
    beta2: f32,
    eps: f32,
    t: i32,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
}

impl Adam {
    /// Adam with PyTorch's defaults (β = 0.9, 0.999; ε = 1e-8).
    pub fn new(lr: f64) -> Self {
        Self {
            lr: lr as f32,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            t: 0,
            m: Vec::new(),
            v: Vec::new(),
        }
    }

    /// One update of every parameter from its gradient (a missing gradient counts as zero).
    pub fn step(&mut self, params: Vec<(String, Param<'_>)>, grads: &mut Gradients<f32, Dev>) {
        let bc = self.begin_step();
        for (k, (_, p)) in params.into_iter().enumerate() {
            let (mut values, grad) = match &p {
                Param::Matrix(t) => (t.as_vec(), grad_of(grads, &**t)),
                Param::Vector(t) => (t.as_vec(), grad_of(grads, &**t)),
            };
            self.update(k, bc, &mut values, &grad);
            match p {
                Param::Matrix(t) => t.copy_from(&values),
                Param::Vector(t) => t.copy_from(&values),
            }
        }
    }

    /// The same update on host copies of the parameters, in the same order.
    pub fn step_host(&mut self, params: &mut [Vec<f32>], grads: &[Vec<f32>]) {
        let bc = self.begin_step();
        for (k, (values, grad)) in params.iter_mut().zip(grads).enumerate() {
            self.update(k, bc, values, grad);
        }
    }

    /// Advance the step count; the bias corrections of this step.
    fn begin_step(&mut self) -> (f32, f32) {
        self.t += 1;
        (1.0 - self.beta1.powi(self.t), 1.0 - self.beta2.powi(self.t))
    }

    /// Update parameter `k` in place with this step's bias corrections.
    fn update(&mut self, k: usize, (bc1, bc2): (f32, f32), values: &mut [f32], grad: &[f32]) {
        if self.m.len() <= k {
            self.m.push(vec![0.0; values.len()]);
            self.v.push(vec![0.0; values.len()]);
        }
        let step = synergy_kernels::AdamStep {
            lr: self.lr,
            beta1: self.beta1,
            beta2: self.beta2,
            eps: self.eps,
            bias_correction: (bc1, bc2),
        };
        synergy_kernels::adam_update(&step, values, grad, &mut self.m[k], &mut self.v[k]);
    }
}

/// The gradient of a parameter as host values.
pub(crate) fn grad_of<S: Shape>(
    grads: &mut Gradients<f32, Dev>,
    t: &Tensor<S, f32, Dev>,
) -> Vec<f32> {
    match grads.get_or_alloc_mut(t) {
        Ok(g) => g.to_vec(),
        Err(_) => vec![0.0; t.shape().num_elements()],
    }
}
