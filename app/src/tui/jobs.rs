//! Long work off the draw loop: each job runs on its own thread and reports through a channel
//! that the UI drains every frame (`Job::poll`), so input and drawing never wait on it.

use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::DMatrix;
use synergy_hands::grasp::ReplayStep;
use synergy_hands::judge::Verdict;
use synergy_hands::render::Frame;

use super::workbench::Run;
use crate::dataset::Dataset;
use crate::eval::{evaluate, EvalSettings};
use crate::model::fit::ModelKind;
use crate::model::train::{StopHandle, TrainConfig, TrainEvent};
use crate::model::Metric;

/// What a job sends while it runs.
pub enum Message {
    /// A training event (epochs, warnings).
    Train(TrainEvent),
    /// The job moved to another phase (`evaluating`, `rendering`, ...).
    Phase(String),
    /// Units done of a total.
    Progress(usize, usize),
    /// The job ended.
    Done(Result<Output, String>),
}

/// What a finished job hands back.
pub enum Output {
    /// A dataset read from a file, or its problems.
    Dataset {
        /// The file.
        path: PathBuf,
        /// The grasps, or every problem found.
        loaded: Box<Result<Dataset, crate::dataset::DatasetError>>,
    },
    /// A trained and evaluated model.
    Run(Box<Run>),
    /// A model folder of an earlier session, read and evaluated anew.
    Opened(Box<Run>),
    /// A replayed regrasp.
    Simulated {
        /// How it ended, with its measurements.
        verdict: Verdict,
        /// Per control step.
        steps: Vec<ReplayStep>,
    },
    /// A rendered regrasp.
    Rendered {
        /// How the replay ended, with its measurements.
        verdict: Verdict,
        /// The frames, for the preview.
        frames: Vec<Frame>,
        /// The PNG files written.
        files: Vec<PathBuf>,
    },
    /// Grasps sampled from a run's prior for one object and held in MuJoCo.
    Sampled {
        /// The run (index into the workbench's runs).
        run: usize,
        /// The object.
        object: u8,
        /// The draw's seed.
        seed: u64,
        /// Each code, its decoding and how it held.
        samples: Vec<crate::eval::sample::ObjectSample>,
    },
}

/// Which kind of job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Reading a dataset.
    Load,
    /// Training (and evaluating) a model.
    Train,
    /// Replaying a regrasp.
    Simulate,
    /// Rendering a regrasp to PNG.
    Render,
    /// Sampling grasps from a model's prior.
    Sample,
}

/// A job running on its thread.
pub struct Job {
    /// Its kind.
    pub kind: Kind,
    /// What it does, for the status line.
    pub label: String,
    /// The current phase.
    pub phase: String,
    /// Units done and total, when known.
    pub progress: Option<(usize, usize)>,
    /// When it started.
    pub started: Instant,
    stop: StopHandle,
    rx: Receiver<Message>,
    finished: bool,
}

impl Job {
    /// Run `work` on a new thread. A panic in it ends the job with an error, not the UI.
    pub fn spawn(
        kind: Kind,
        label: String,
        work: impl FnOnce(&Sender<Message>, &StopHandle) -> Result<Output, String> + Send + 'static,
    ) -> Self {
        let (tx, rx) = mpsc::channel();
        let stop = StopHandle::default();
        let worker_stop = stop.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("job-{kind:?}"))
            .spawn(move || {
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    work(&tx, &worker_stop)
                }))
                .unwrap_or_else(|panic| {
                    let what = panic
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_default();
                    Err(format!("the job panicked: {what}"))
                });
                let _ = tx.send(Message::Done(result));
            });
        let rx = match spawned {
            Ok(_) => rx,
            Err(e) => {
                // No thread: report the failure as the job's end.
                let (tx, rx) = mpsc::channel();
                let _ = tx.send(Message::Done(Err(format!("cannot start a thread: {e}"))));
                rx
            }
        };
        Self {
            kind,
            phase: label.clone(),
            label,
            progress: None,
            started: Instant::now(),
            stop,
            rx,
            finished: false,
        }
    }

    /// Ask the job to stop at its next check.
    pub fn cancel(&self) {
        self.stop.stop();
    }

    /// Whether a stop was asked for.
    pub fn cancelling(&self) -> bool {
        self.stop.is_stopped()
    }

    /// Every message that arrived since the last call; phase and progress are kept here.
    pub fn poll(&mut self) -> Vec<Message> {
        let mut out = Vec::new();
        loop {
            match self.rx.try_recv() {
                Ok(m) => {
                    match &m {
                        Message::Phase(p) => self.phase = p.clone(),
                        Message::Progress(d, t) => self.progress = Some((*d, *t)),
                        Message::Train(TrainEvent::Epoch(e)) => {
                            self.progress = Some((e.epoch, e.epochs))
                        }
                        Message::Done(_) => self.finished = true,
                        Message::Train(TrainEvent::Warning(_) | TrainEvent::Note(_)) => {}
                    }
                    out.push(m);
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if !self.finished {
                        self.finished = true;
                        out.push(Message::Done(Err("the job ended without a result".into())));
                    }
                    break;
                }
            }
        }
        out
    }

    /// Time since the start.
    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }
}

/// Read a dataset: a large file can take a while, and the screen keeps drawing meanwhile.
pub fn load_dataset(path: PathBuf, options: crate::dataset::LoadOptions) -> Result<Output, String> {
    let loaded = crate::dataset::load(&path, &options);
    Ok(Output::Dataset {
        path,
        loaded: Box::new(loaded),
    })
}

/// Everything a training job needs, owned so that it can move to the job's thread.
pub struct TrainRequest {
    /// The run's number.
    pub id: usize,
    /// The dataset and its file.
    pub data: Arc<Dataset>,
    /// Its file, recorded in the manifest.
    pub file: PathBuf,
    /// PCA or CVAE.
    pub kind: ModelKind,
    /// The settings.
    pub config: TrainConfig,
    /// The metric for D_z and C_z.
    pub metric: Box<dyn Metric>,
    /// Where to save the model (its evaluation goes to `dir/eval`).
    pub dir: PathBuf,
}

/// Train, save, evaluate and encode: the same steps as `synergy train` then `synergy eval`.
pub fn train(req: TrainRequest, tx: &Sender<Message>, stop: &StopHandle) -> Result<Output, String> {
    let started = Instant::now();
    let settings = EvalSettings::default();
    let saved = crate::training::train_and_save(
        &crate::training::FitRequest {
            dataset: &req.data,
            file: &req.file,
            kind: req.kind,
            config: &req.config,
            metric: req.metric.as_ref(),
            strict: false,
            out: &req.dir,
            lock: crate::training::FolderLock::Take,
            evaluate: Some(&settings),
        },
        &mut |e: &TrainEvent| {
            let _ = tx.send(Message::Train(e.clone()));
        },
        &|phase| {
            let _ = tx.send(Message::Phase(phase.to_string()));
        },
        stop,
    )
    .map_err(|e| e.to_string())?;
    for warning in saved.warnings {
        let _ = tx.send(Message::Train(TrainEvent::Warning(warning)));
    }
    let (trained, evaluation) = (saved.model, saved.evaluation.ok_or("no evaluation")?);
    let codes: DMatrix<f64> = trained.encode_dataset(&req.data)?.mu;
    Ok(Output::Run(Box::new(Run {
        id: req.id,
        dir: req.dir,
        kind: req.kind,
        metric: req.metric.name(),
        config: req.config,
        data: req.data,
        model: Arc::new(trained),
        evaluation,
        codes,
        seconds: started.elapsed().as_secs_f64(),
    })))
}

/// Open a model folder written earlier (by `synergy train` or a TUI session): read and check
/// it, take its dataset (the workbench's when it is the same file content, else the file the
/// manifest names, which must still hash the same), evaluate it as a run of this session.
pub fn open_run(
    dir: PathBuf,
    id: usize,
    current: Arc<Dataset>,
    tx: &Sender<Message>,
) -> Result<Output, String> {
    let started = Instant::now();
    let _ = tx.send(Message::Phase("reading the model".into()));
    let trained = crate::model::checkpoint::TrainedModel::load(&dir)?;
    let record = &trained.manifest.dataset;
    let data = if current.content_hash() == record.sha256 {
        current
    } else {
        let file = PathBuf::from(&record.file);
        let ds = crate::dataset::load(&file, &Default::default()).map_err(|e| {
            format!(
                "the run was trained on {}, which cannot be read now ({} problem(s)): load that                  dataset first",
                file.display(),
                e.problems.len()
            )
        })?;
        if ds.content_hash() != record.sha256 {
            return Err(format!(
                "the run was trained on {}, which has changed since: its SHA-256 is {}…, the                  manifest's {}…",
                file.display(),
                &ds.content_hash()[..12],
                &record.sha256[..12.min(record.sha256.len())]
            ));
        }
        Arc::new(ds)
    };
    let _ = tx.send(Message::Phase("evaluating 30 same-object pairs".into()));
    let evaluation = evaluate(&trained, &data, &EvalSettings::default())?;
    let codes: DMatrix<f64> = trained.encode_dataset(&data)?.mu;
    let m = &trained.manifest;
    let kind = if m.kind == "pca" {
        ModelKind::Pca
    } else {
        ModelKind::Cvae
    };
    let metric = m
        .metric
        .as_ref()
        .map_or_else(|| "euclidean".to_string(), |r| r.name.clone());
    let config = m.training.clone().unwrap_or_default();
    Ok(Output::Opened(Box::new(Run {
        id,
        dir,
        kind,
        metric,
        config,
        data,
        model: Arc::new(trained),
        evaluation,
        codes,
        seconds: started.elapsed().as_secs_f64(),
    })))
}

/// A regrasp to replay: from grasp `task.start` of `data` through `targets` (degrees), judged
/// against grasp `task.goal`.
pub struct RegraspRequest {
    /// The dataset (with object poses).
    pub data: Arc<Dataset>,
    /// Start and goal grasps, and the tolerance.
    pub task: crate::regrasp::Task,
    /// Joint targets.
    pub targets: Vec<Vec<f64>>,
}

/// Replay a regrasp in MuJoCo.
pub fn simulate(req: RegraspRequest) -> Result<Output, String> {
    let (verdict, replay) = crate::regrasp::replay(&req.data, req.task, &req.targets)?;
    Ok(Output::Simulated {
        verdict,
        steps: replay.steps,
    })
}

/// Replay and render a regrasp to `dir`, reporting each frame.
pub fn render(
    req: RegraspRequest,
    dir: PathBuf,
    size: (u32, u32),
    tx: &Sender<Message>,
    stop: &StopHandle,
) -> Result<Output, String> {
    // A stop asked for (`c`) ends the replay at the next frame; nothing is written.
    let rendered = crate::regrasp::render_replay(
        &req.data,
        req.task,
        &req.targets,
        &dir,
        size,
        true,
        &mut |done, total| {
            let _ = tx.send(Message::Progress(done, total));
            !stop.is_stopped()
        },
    )
    .map_err(|e| {
        if stop.is_stopped() {
            format!("{e}; nothing was written to {}", dir.display())
        } else {
            e
        }
    })?;
    Ok(Output::Rendered {
        verdict: rendered.verdict,
        frames: rendered.frames,
        files: rendered.files,
    })
}

/// What to sample: `n` codes of run `run`'s prior for `object`, seeded.
pub struct SampleRequest {
    /// The run (index into the workbench's runs).
    pub run: usize,
    /// Its dataset (the nearest recorded grasps are looked up in it).
    pub data: Arc<Dataset>,
    /// Its model.
    pub model: Arc<crate::model::checkpoint::TrainedModel>,
    /// The object.
    pub object: u8,
    /// How many codes.
    pub n: usize,
    /// The draw's seed.
    pub seed: u64,
}

/// Draw, decode and hold-test grasps of one object ([`crate::eval::sample::sample_object`]),
/// reporting each hold test; `c` stops at the next one.
pub fn sample(
    req: SampleRequest,
    tx: &Sender<Message>,
    stop: &StopHandle,
) -> Result<Output, String> {
    let samples = crate::eval::sample::sample_object(
        &req.model,
        &req.data,
        req.object,
        req.n,
        req.seed,
        &mut |done, total| {
            let _ = tx.send(Message::Progress(done, total));
            !stop.is_stopped()
        },
    )?;
    Ok(Output::Sampled {
        run: req.run,
        object: req.object,
        seed: req.seed,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn finish(job: &mut Job) -> Vec<Message> {
        let started = Instant::now();
        let mut all = Vec::new();
        while started.elapsed() < Duration::from_secs(10) {
            let got = job.poll();
            let done = got.iter().any(|m| matches!(m, Message::Done(_)));
            all.extend(got);
            if done {
                return all;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        panic!("the job did not finish");
    }

    #[test]
    fn a_panicking_job_ends_with_an_error_and_progress_is_kept() {
        let mut job = Job::spawn(Kind::Render, "boom".into(), |tx, _| {
            let _ = tx.send(Message::Phase("halfway".into()));
            let _ = tx.send(Message::Progress(3, 7));
            panic!("deliberate");
        });
        let msgs = finish(&mut job);
        match msgs.last() {
            Some(Message::Done(Err(e))) => assert_eq!(e, "the job panicked: deliberate"),
            _ => panic!("expected an error at the end"),
        }
        assert_eq!(job.phase, "halfway");
        assert_eq!(job.progress, Some((3, 7)));
    }

    #[test]
    fn a_cancelled_job_sees_its_stop_handle() {
        let mut job = Job::spawn(Kind::Train, "spin".into(), |_, stop| {
            let started = Instant::now();
            while !stop.is_stopped() {
                if started.elapsed() > Duration::from_secs(5) {
                    return Err("never stopped".into());
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            Err("cancelled".into())
        });
        job.cancel();
        assert!(job.cancelling());
        match finish(&mut job).last() {
            Some(Message::Done(Err(e))) => assert_eq!(e, "cancelled"),
            _ => panic!("expected the cancellation"),
        }
    }
}
