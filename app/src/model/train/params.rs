//! How to train a CVAE: the settings, their defaults and their checks.

use super::super::loss::{JointScale, LossWeights, PairCodes, Reconstruction};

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
    /// The unit the loss measures joints in. Absent means `unit` (not written then, so keys
    /// of results trained on the [0, 1] scale stay as they were).
    #[serde(default, skip_serializing_if = "JointScale::is_unit")]
    pub joint_scale: JointScale,
    /// Grasps kept out of training (`None`: train on all). Not written when absent, so the
    /// keys of results trained on everything stay as they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout: Option<crate::dataset::Holdout>,
    /// Share of the trained side's grasps (stratified like the held-out split) kept out of the
    /// gradient to decide when to stop: the plateau rule watches their reconstruction error
    /// instead of the training loss, and the weights of their best epoch are the model's.
    /// `None`: the plateau watches the training loss and the last epoch's weights are kept.
    /// Not written when absent, so keys of results trained without it stay as they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<f64>,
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

/// A number for a message: as written for ordinary magnitudes, in exponent form beyond them
/// (1e308 is not printed as a 309-digit integer).
pub fn number_text(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The most epochs a training may ask for: a million, about 20 minutes of the bundled data on
/// one core. More is a typo, refused where it is typed (the CLI's `--epochs`, the TUI's field).
pub const MAX_EPOCHS: usize = 1_000_000;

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

    /// Whether the last observed loss was a new best (the one to keep weights of).
    pub fn improved_last(&self) -> bool {
        self.best.is_some() && self.since_best == 0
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
            joint_scale: JointScale::Unit,
            holdout: None,
            validation: None,
        }
    }
}

impl TrainConfig {
    /// Check every setting; the message names the setting and the value.
    pub fn check(&self) -> Result<(), String> {
        if let Some(h) = &self.holdout {
            h.check()?;
        }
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
            return Err(format!(
                "learning rate must be positive, got {}",
                number_text(self.lr)
            ));
        }
        if self.batch.is_some_and(|b| b < 2) {
            return Err("batch size must be at least 2 (pair terms need pairs)".into());
        }
        let w = &self.weights;
        for (name, v) in [("w-kl", w.kl), ("w-dz", w.dz), ("w-cz", w.cz)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!(
                    "{name} must be a finite weight >= 0, got {}",
                    number_text(v)
                ));
            }
        }
        if let Some(v) = self.validation {
            if !(v > 0.0 && v <= 0.5) {
                return Err(format!(
                    "validation share must be in (0, 0.5], got {}",
                    number_text(v)
                ));
            }
        }
        if self.early_stop == Some(0) {
            return Err("early-stop patience must be at least 1 epoch".into());
        }
        if !(0.0..1.0).contains(&self.min_gain) {
            return Err(format!(
                "min-gain must be a relative gain in 0..1, got {}",
                number_text(self.min_gain)
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(number_text(1e308), "1e308");
        assert_eq!(number_text(0.001), "0.001");
        assert_eq!(number_text(3.0), "3");
        assert_eq!(number_text(-2.5e-9), "-2.5e-9");
        assert_eq!(number_text(f64::NAN), "NaN");
        let c = TrainConfig {
            min_gain: 1e308,
            ..TrainConfig::default()
        };
        assert_eq!(
            c.check(),
            Err("min-gain must be a relative gain in 0..1, got 1e308".into())
        );
        for (v, ok) in [
            (0.1, true),
            (0.5, true),
            (0.0, false),
            (0.6, false),
            (f64::NAN, false),
        ] {
            let c = TrainConfig {
                validation: Some(v),
                ..TrainConfig::default()
            };
            if ok {
                assert_eq!(c.check(), Ok(()));
            } else {
                assert_eq!(
                    c.check(),
                    Err(format!(
                        "validation share must be in (0, 0.5], got {}",
                        number_text(v)
                    ))
                );
            }
        }
    }
}
