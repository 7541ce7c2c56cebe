//! The fused training step ([`synergy_kernels::Step`]) with host copies of the parameters:
//! what the trainer calls instead of dfdx's autodiff.

use super::super::adam::Adam;
use super::super::cvae::Cvae;
use super::super::loss::{LossTerms, PairCodes};
use super::super::network::BatchParts;
use super::params::TrainConfig;

/// The fused step with host copies of the parameters.
pub(super) struct FusedState {
    step: synergy_kernels::Step,
    params: Vec<Vec<f32>>,
    grads: Vec<Vec<f32>>,
    metric: synergy_kernels::Metric,
    weights: synergy_kernels::Weights,
    codes: synergy_kernels::Codes,
}

impl FusedState {
    pub(super) fn new(model: &mut Cvae, g_row_major: &[f32], config: &TrainConfig) -> Self {
        let s = model.sizes();
        let step = synergy_kernels::Step::new(&synergy_kernels::Sizes {
            d: s.d,
            c: s.c,
            dz: s.dz,
            hidden: s.hidden.clone(),
        });
        let d = s.d;
        let params = model.param_values();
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
    pub(super) fn step(&mut self, parts: &BatchParts, adam: &mut Adam) -> LossTerms {
        let batch = synergy_kernels::Batch {
            x: &parts.x,
            c: &parts.c,
            eps: &parts.eps,
            dist: parts.dist.as_deref(),
            dist_centre: &parts.dist_centre,
            units: parts.units.as_deref(),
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
    pub(super) fn write_back(self, model: &mut Cvae) {
        self.load_into(model);
    }

    /// Copy the current values into the model's tensors (to evaluate it mid-training).
    pub(super) fn load_into(&self, model: &mut Cvae) {
        model.set_param_values(&self.params);
    }

    /// The current parameter values, in the network's order.
    pub(super) fn params(&self) -> &[Vec<f32>] {
        &self.params
    }
}
