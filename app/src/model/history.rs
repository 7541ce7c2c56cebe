//! The loss terms of every epoch of a training, kept beside the model as `loss.csv` and
//! `loss.png` so that a run's curves can be read and redrawn later.

use std::fmt::Write as _;
use std::path::Path;

use super::loss::LossTerms;
use super::train::TrainEvent;
use crate::plot::{line_plot_as, Chart, Png, Series};

/// Loss terms per epoch, in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LossHistory {
    /// (1-based epoch, its terms).
    pub epochs: Vec<(usize, LossTerms)>,
    /// The validation grasps' error per epoch, degrees² (empty without validation).
    pub validation: Vec<Option<f64>>,
}

impl LossHistory {
    /// Take in a training event (epochs are kept, warnings ignored).
    pub fn record(&mut self, e: &TrainEvent) {
        if let TrainEvent::Epoch(r) = e {
            self.epochs.push((r.epoch, r.terms));
            self.validation.push(r.validation_mse_deg2);
        }
    }

    /// `epoch,mse,kl,dz,cz,total`, one row per epoch, and `validation_mse_deg2` last when the
    /// training had validation grasps; terms that were off are empty.
    pub fn to_csv(&self) -> String {
        let validated = self.validation.iter().any(Option::is_some);
        let mut s = String::from("epoch,mse,kl,dz,cz,total");
        s.push_str(if validated {
            ",validation_mse_deg2\n"
        } else {
            "\n"
        });
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        for (k, (epoch, t)) in self.epochs.iter().enumerate() {
            let _ = write!(
                s,
                "{epoch},{},{},{},{},{}",
                t.mse,
                t.kl,
                opt(t.dz),
                opt(t.cz),
                t.total
            );
            if validated {
                let _ = write!(s, ",{}", opt(self.validation.get(k).copied().flatten()));
            }
            s.push('\n');
        }
        s
    }

    /// Write `loss.csv` and `loss.png` (each term against the epoch on a log scale: blue MSE,
    /// orange KL, green D_z, red C_z, purple total) into `dir`; nothing for an empty history.
    /// A CSV that cannot be written is an error; a plot that cannot be drawn (no font, say) is
    /// returned as a warning, since the numbers are safe in the CSV.
    pub fn write(&self, dir: &Path) -> Result<Option<String>, String> {
        if self.epochs.is_empty() {
            return Ok(None);
        }
        let csv = dir.join("loss.csv");
        crate::dataset::write_atomically(&csv, self.to_csv().as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", csv.display()))?;
        let term = |name: &str, f: &dyn Fn(&LossTerms) -> Option<f64>| Series {
            name: name.to_string(),
            points: self
                .epochs
                .iter()
                .map(|(e, t)| (*e as f64, f(t).filter(|v| *v > 0.0)))
                .collect(),
            spread: Vec::new(),
        };
        let series: Vec<Series> = [
            term("MSE", &|t| Some(t.mse)),
            term("KL", &|t| Some(t.kl)),
            term("D_z", &|t| t.dz),
            term("C_z", &|t| t.cz),
            term("total", &|t| Some(t.total)),
        ]
        // All five always, so that each term keeps its colour; a term that was off has no
        // points and draws nothing.
        .into_iter()
        .collect();
        let chart = Chart {
            title: "Training loss per epoch (loss terms in the training scale)",
            x_label: "epoch",
            y_label: "loss term (log scale)",
            series: &series,
            log_y: true,
        };
        Ok(
            line_plot_as(&dir.join("loss.png"), &chart, 800, 450, Png::Quick)
                .err()
                .map(|e| format!("loss.png not drawn: {e}")),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::train::EpochReport;
    use std::time::Duration;

    fn epoch(k: usize, mse: f64, dz: Option<f64>) -> TrainEvent {
        TrainEvent::Epoch(EpochReport {
            epoch: k,
            epochs: 3,
            terms: LossTerms {
                mse,
                kl: 0.5,
                dz,
                cz: None,
                total: mse + 0.5,
            },
            elapsed: Duration::from_millis(k as u64),
            validation_mse_deg2: None,
        })
    }

    #[test]
    fn history_keeps_epochs_and_writes_csv_and_png() {
        let mut h = LossHistory::default();
        h.record(&epoch(1, 0.25, Some(2.0)));
        h.record(&TrainEvent::Warning("ignored".into()));
        h.record(&epoch(2, 0.125, Some(1.0)));
        assert_eq!(h.epochs.len(), 2);
        assert_eq!(
            h.to_csv(),
            "epoch,mse,kl,dz,cz,total\n1,0.25,0.5,2,,0.75\n2,0.125,0.5,1,,0.625\n"
        );
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(h.write(dir.path()).unwrap(), None);
        let png = image::open(dir.path().join("loss.png")).unwrap().to_rgb8();
        assert_eq!((png.width(), png.height()), (800, 450));
        // The blue MSE line is drawn.
        assert!(png.pixels().any(|p| p.0 == [31, 119, 180]));
        assert!(std::fs::read_to_string(dir.path().join("loss.csv"))
            .unwrap()
            .starts_with("epoch,"));
        // Nothing is written for a PCA fit, which has no epochs.
        let empty = tempfile::tempdir().unwrap();
        LossHistory::default().write(empty.path()).unwrap();
        assert!(!empty.path().join("loss.csv").exists());
    }
}
