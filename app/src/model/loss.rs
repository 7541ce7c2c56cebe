//! The loss's vocabulary: its weights and terms, and the choices that shape it (which codes
//! the pair terms measure, how reconstruction is reduced). Shared by the network, the trainer
//! and the manifests, so it stands below all of them.

/// The loss weights.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LossWeights {
    /// Weight of the KL divergence.
    pub kl: f64,
    /// Weight of the pairwise geodesic term D_z.
    pub dz: f64,
    /// Weight of the centre term C_z.
    pub cz: f64,
}

/// The value of each loss term for one evaluation; `None` for a term with weight 0 (it is not
/// computed).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LossTerms {
    /// Reconstruction MSE (training scale).
    pub mse: f64,
    /// KL divergence to N(0, I), summed over latent dims, mean over grasps.
    pub kl: f64,
    /// Mean over pairs of (g(μ_i, μ_j) − ‖x_i − x_j‖)².
    pub dz: Option<f64>,
    /// Mean over grasps of (g(μ_i, μ̄) − ‖x_i − x̄‖)².
    pub cz: Option<f64>,
    /// The weighted sum that is minimised.
    pub total: f64,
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

/// The unit the loss measures joints in: the reconstruction error and the real-space
/// distances D_z and C_z compare with. The network always reads and writes the [0, 1] scale
/// (its output is a sigmoid); only the loss is weighted. On `unit` a joint's whole range
/// counts 1, so a 1° error on a 90° joint costs 1/8100: the thesis' KL weights 1–15 then
/// outweigh reconstruction and the latent collapses (docs/results/joint-scale.md).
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
pub enum JointScale {
    /// Each joint's range maps onto [0, 1] (the thesis' §4.1 scale).
    #[default]
    Unit,
    /// Degrees: an error counts (range_j · Δ)².
    Degrees,
    /// Radians: an error counts (range_j · π/180 · Δ)².
    Radians,
}

impl JointScale {
    /// Whether this is `Unit` (the default, not written to manifests, so keys stay as they
    /// were before the option existed).
    pub fn is_unit(&self) -> bool {
        *self == JointScale::Unit
    }

    /// The name the CLI and manifests use.
    pub fn name(self) -> &'static str {
        match self {
            JointScale::Unit => "unit",
            JointScale::Degrees => "degrees",
            JointScale::Radians => "radians",
        }
    }

    /// Per joint, the factor from the [0, 1] scale to this unit, given each joint's range in
    /// degrees; `None` for `Unit` (every factor 1, and the loss keeps its unweighted form).
    pub fn factors(self, span_deg: &[f64]) -> Option<Vec<f64>> {
        match self {
            JointScale::Unit => None,
            JointScale::Degrees => Some(span_deg.to_vec()),
            JointScale::Radians => Some(span_deg.iter().map(|s| s.to_radians()).collect()),
        }
    }
}
