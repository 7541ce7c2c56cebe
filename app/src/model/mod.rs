//! Synergy models: the latent spaces grasps are encoded into and decoded from.
//!
//! [`Model`] is the one API the rest of the workbench uses: PCA (eigengrasps), the plain CVAE
//! ("Original" in the thesis) and CVAEs trained with metric terms are treated alike. Inputs
//! and outputs are `nalgebra` matrices of `f64`, one grasp or code per row, grasps in the
//! [0, 1] training scale ([`crate::dataset::prepare::Scaler`]); no dfdx type leaves this module.
//!
//! Charter: no dfdx type leaves this module; the loss vocabulary (`loss`) stands below the
//! network and the trainer, which stand below checkpoints and `fit`.

pub(crate) mod adam;
pub mod api;
pub mod checkpoint;
pub mod cvae;
pub mod diagnostics;
pub mod fit;
pub mod history;
pub mod loss;
pub mod metric;
pub(crate) mod network;
pub mod pca;
pub mod train;

pub use api::{Encoding, Model, ModelError};
pub use cvae::Cvae;
pub use loss::{LossTerms, LossWeights};
pub use metric::{Euclidean, Metric, MetricInput};
pub use network::Sizes;
pub use pca::Pca;
