//! The command line's definitions (clap): the commands, the flags several commands share,
//! and the parsers that refuse bad values with a message naming what was expected.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use synergy_hands::Hand;

use super::{
    eval, model, plugins, render, sample, sensitivity, shell, simulate, study, sweep, train, tui,
};
use crate::dataset::LoadOptions;

/// Learn and use hand synergy spaces: grasp datasets, latent models, metric plugins, regrasp
/// evaluation and simulation.
#[derive(Debug, Parser)]
#[command(
    name = "synergy",
    version,
    about,
    long_about = None,
    propagate_version = true,
    after_help = "Without a command, synergy opens the terminal workbench on the bundled iCub \
                  dataset (see `synergy tui --help`)."
)]
pub struct Cli {
    /// Without a subcommand, the terminal workbench opens on the bundled iCub dataset.
    #[command(subcommand)]
    pub(super) command: Option<Command>,
    /// Seconds a metric plugin may take to describe itself or compute G before its worker
    /// process is stopped and the call fails.
    #[arg(long, global = true, value_name = "SECONDS", default_value_t = 30.0, value_parser = plugin_timeout)]
    pub(super) plugin_timeout: f64,
    /// A folder of hand files to search after the bundled ones and `$SYNERGY_HAND_PATH`
    /// (repeatable; read before any other argument, so `--hand` can name its hands).
    #[arg(long = "hands", global = true, value_name = "DIR")]
    #[allow(dead_code)] // read before clap runs (dispatch::add_hand_dirs)
    pub(super) hand_dirs: Vec<std::path::PathBuf>,
}

/// `--plugin-timeout`: more than 0 and at most a day.
pub(super) fn plugin_timeout(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 86_400.0 => Ok(v),
        _ => Err(format!(
            "expected seconds more than 0 and at most 86400 (a day), got '{s}'"
        )),
    }
}

#[derive(Debug, Subcommand)]
pub(super) enum Command {
    /// Inspect, validate and convert grasp datasets.
    #[command(subcommand)]
    Data(DataCommand),
    /// Show the hands, objects and grasp types the workbench knows.
    #[command(subcommand)]
    Hands(HandsCommand),
    /// Train a synergy model (CVAE or PCA) on a dataset.
    // `--lr -1` is a (refused) value, not an unknown flag.
    #[command(allow_negative_numbers = true)]
    Train(train::TrainArgs),
    /// Encode grasps to latent codes (CSV: object, grasp, z1..zK, s1..sK).
    Encode(model::EncodeArgs),
    /// Decode latent codes to grasps (degrees).
    Decode(model::DecodeArgs),
    /// Reconstruct grasps through a model and report the error per joint (degrees²).
    Reconstruct(model::ReconstructArgs),
    /// Inspect trained models.
    #[command(subcommand)]
    Model(ModelCommand),
    /// Evaluate a model: reconstruction error and regrasp-path smoothness over seeded pairs.
    // `--lr -1` is a (refused) value, not an unknown flag.
    #[command(allow_negative_numbers = true)]
    Eval(eval::EvalArgs),
    /// Train and evaluate a grid of models × latent sizes × KL weights (resumable, parallel).
    // `--lr -1` is a (refused) value, not an unknown flag.
    #[command(allow_negative_numbers = true)]
    Sweep(sweep::SweepArgs),
    /// Run the thesis' chapter 5 (the grid, the KL study, Table 5.1) and hold its findings
    /// against our numbers.
    Study(study::StudyArgs),
    /// Render grasps or joint-space interpolations to PNG frames off-screen (OSMesa).
    Render(render::RenderArgs),
    /// Replay regrasps in MuJoCo from recorded grasps and judge them by contact.
    Simulate(simulate::SimulateArgs),
    /// The generative test: draw codes from a model, decode a grasp per object and hold it to
    /// the dataset generator's hold test in MuJoCo, beside held-out, random and mean+noise rows.
    Sample(sample::SampleArgs),
    /// Rerun the study's slice (PCA, Original, metric 3, the line) under several physics
    /// settings and say whether each verdict holds across them (a frictionless control last).
    Sensitivity(sensitivity::SensitivityArgs),
    /// Print a sweep's tables and write its report.md with the plots.
    Report {
        /// The sweep's results folder (with --merge: the folder to join the shards into).
        dir: PathBuf,
        /// Shard folders of one sweep (`synergy sweep --shard K/N`) to join into DIR first.
        #[arg(long, value_name = "SHARD_DIR", num_args = 1..)]
        merge: Vec<PathBuf>,
        /// With --merge: join the shards given even when slices or cells are missing; the
        /// report names them (without it, a merge refuses an incomplete set).
        #[arg(long, requires = "merge")]
        allow_partial: bool,
    },
    /// Compare two sweep folders measured on the same test pairs, column by column: paired
    /// differences in simulated success and smoothness with bootstrap intervals and verdicts.
    Compare(sweep::CompareArgs),
    /// Find, inspect and check metric plugins.
    #[command(subcommand)]
    Plugins(plugins::PluginsCommand),
    /// Open the terminal workbench (the default), or replay a key script on a headless one.
    #[command(after_long_help = tui::SCRIPT_HELP)]
    Tui(tui::TuiArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish or powershell) to stdout.
    Completions(shell::CompletionsArgs),
    /// Print the manual page synergy(1) in roff to stdout, or write one page per command
    /// into a folder (`--out DIR`: synergy.1, synergy-train.1, …).
    Man(shell::ManArgs),
    // The plugin worker (`synergy __plugin-worker FILE`, internal) is not a clap command: `main`
    // serves it before parsing, so completions and manual pages never offer it.
}

#[derive(Debug, Subcommand)]
pub(super) enum ModelCommand {
    /// Show a model's manifest: kind, sizes, metric and G, training, dataset.
    Info {
        /// The model folder.
        dir: PathBuf,
        /// Print the manifest as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Subcommand)]
pub(super) enum DataCommand {
    /// Summarise a dataset: hand, size, grasps per object and grasp type, joint statistics.
    Info {
        /// Dataset: a .csv file, or a folder (or .npy file) of the NumPy pair.
        file: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
        /// Print JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
    /// Validate a dataset and list every problem (exit 1 if there is any).
    Check {
        /// Dataset: a .csv file, or a folder (or .npy file) of the NumPy pair.
        file: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
        /// Print the result as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Convert between CSV and the NumPy pair (lossless both ways).
    Convert {
        /// The dataset to read.
        input: PathBuf,
        /// Where to write: a .csv file, or a folder for grasps.npy + labels.npy (+ poses.npy).
        output: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
        /// Replace the output if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Generate a dataset of grasps the simulated hand holds (MuJoCo), seeded.
    Generate {
        /// The hand, by id: a bundled one (`icub`, `shadow`, `inspire`) or one on the hand search
        /// path (`synergy hands list`).
        #[arg(long, value_parser = parse_hand)]
        hand: Hand,
        /// Grasps to keep.
        #[arg(long, default_value_t = 100)]
        count: usize,
        /// Random seed; the same seed gives the same file.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output: a .csv file, or a folder for the NumPy pair.
        #[arg(long)]
        out: PathBuf,
        /// Replace the output if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Draw same-object test pairs (0-based grasp indices) with a seed.
    Pairs {
        /// The dataset.
        file: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
        /// How many pairs (fewer if the dataset has fewer).
        #[arg(long, default_value_t = 30)]
        count: usize,
        /// Random seed; the same seed gives the same pairs.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print JSON instead of CSV.
        #[arg(long)]
        json: bool,
    },
}

/// How to read a dataset (shared by every command that reads one).
#[derive(Debug, Args)]
pub(super) struct LoadArgs {
    /// The hand the file is for (default: inferred from the CSV header or the array width).
    #[arg(long, value_parser = parse_hand)]
    pub(super) hand: Option<Hand>,
    /// Degrees an angle may lie outside its joint's range and still be accepted.
    #[arg(long, default_value_t = 0.5, value_name = "DEGREES")]
    pub(super) tolerance: f64,
    /// List at most this many problems (the rest are counted).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub(super) max_errors: usize,
}

/// `--goal-tolerance`: a finite, non-negative number of degrees (RMS over the joints).
pub(super) fn goal_tolerance(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!(
            "expected a non-negative number of degrees (RMS over the hand's joints), got '{s}'"
        )),
    }
}

/// `--goal-pose-weight`: a finite, non-negative weight (degrees per millimetre).
pub(super) fn pose_weight(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!(
            "expected a non-negative weight in degrees (joint RMS) per millimetre (object position), got '{s}'"
        )),
    }
}

/// `--physics`: `default`, or overrides `key=value,…` onto the default physics.
pub(super) fn physics(s: &str) -> Result<synergy_hands::grasp::Physics, String> {
    if s.trim() == "default" {
        return Ok(synergy_hands::grasp::Physics::default());
    }
    synergy_hands::grasp::Physics::parse(s)
}

/// `--plugins DIR`: a folder that exists (a mistyped one would silently find nothing).
pub(super) fn plugin_folder(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    if p.is_dir() {
        Ok(p)
    } else if p.exists() {
        Err(format!(
            "'{s}' is not a folder: --plugins takes a folder of plugin libraries"
        ))
    } else {
        Err(format!(
            "no folder '{s}': --plugins takes a folder of plugin libraries"
        ))
    }
}

/// The held-out split of a sweep or study (shared by both).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct HoldoutArgs {
    /// Keep this share (0–0.9) of each object's grasps out of every cell's training,
    /// stratified by grasp type, and draw the test pairs among them; 0 trains on every grasp
    /// and tests on pairs of trained grasps.
    #[arg(long, value_name = "SHARE", default_value_t = crate::sweep::spec::defaults::HOLDOUT, value_parser = holdout_share)]
    holdout: f64,
    /// Seed of the --holdout split.
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    split_seed: u64,
}

impl HoldoutArgs {
    /// The split these flags give (`None` for a share of 0).
    pub(crate) fn holdout(&self) -> Option<crate::dataset::Holdout> {
        (self.holdout > 0.0).then_some(crate::dataset::Holdout {
            fraction: self.holdout,
            seed: self.split_seed,
        })
    }
}

/// `--validation`: a share of the trained grasps above 0 and at most 0.5.
pub(super) fn validation_share(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 0.5 => Ok(v),
        _ => Err(format!(
            "expected a share of the trained grasps above 0 and at most 0.5 (0.1 keeps a tenth for validation), got '{s}'"
        )),
    }
}

/// `--validation` of a sweep: 0 (none) or a share above 0 and at most 0.5.
pub(super) fn validation_or_zero(s: &str) -> Result<f64, String> {
    if s.parse::<f64>() == Ok(0.0) {
        Ok(0.0)
    } else {
        validation_share(s)
    }
}

/// `--holdout`: a share of the grasps from 0 to 0.9.
pub(super) fn holdout_share(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=0.9).contains(&v) => Ok(v),
        _ => Err(format!(
            "expected a share of the grasps from 0 to 0.9 (0.2 holds a fifth out), got '{s}'"
        )),
    }
}

/// How the `geodesic` path algorithm optimises (shared by every command that finds paths).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct GeodesicArgs {
    /// Geodesic: the initial curve, `line` (interpolation's straight line) or `a-star` (A*'s
    /// path resampled to --steps points; the line when A* finds none).
    #[arg(long, value_enum, default_value_t = crate::eval::geodesic::GeodesicInit::Line)]
    geodesic_init: crate::eval::geodesic::GeodesicInit,
    /// Geodesic: stop when an iteration lowers the objective by less than this fraction.
    #[arg(long, value_name = "REL", default_value_t = crate::eval::geodesic::DEFAULT_TOLERANCE, value_parser = geodesic_tolerance)]
    geodesic_tolerance: f64,
    /// Geodesic: the most L-BFGS iterations per path.
    #[arg(long, value_name = "N", default_value_t = crate::eval::geodesic::DEFAULT_MAX_ITERATIONS)]
    geodesic_iterations: usize,
    /// Geodesic: weight of the term that keeps the path near the codes of its object (0: the
    /// decoded curve energy alone).
    #[arg(long, value_name = "WEIGHT", default_value_t = crate::eval::geodesic::DEFAULT_DATA_WEIGHT, value_parser = geodesic_weight)]
    geodesic_data_weight: f64,
}

impl GeodesicArgs {
    /// The settings these flags give.
    pub(crate) fn settings(&self) -> crate::eval::geodesic::GeodesicSettings {
        crate::eval::geodesic::GeodesicSettings {
            init: self.geodesic_init,
            tolerance: self.geodesic_tolerance,
            max_iterations: self.geodesic_iterations,
            data_weight: self.geodesic_data_weight,
        }
    }
}

/// `--geodesic-tolerance`: a fraction in (0, 1).
pub(super) fn geodesic_tolerance(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1.0 => Ok(v),
        _ => Err(format!(
            "expected a relative improvement between 0 and 1 (e.g. 1e-4); got '{s}'"
        )),
    }
}

/// `--geodesic-data-weight`: a finite weight ≥ 0.
pub(super) fn geodesic_weight(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a weight of 0 or more; got '{s}'")),
    }
}

/// The most points a path may have (`--steps`).
pub(super) const MAX_STEPS: usize = 1000;

/// The most test pairs a run may draw (`--pairs`, `--count`).
pub(super) const MAX_PAIRS: usize = 100_000;

/// `--steps`: points on a path, ends included, 2 to [`MAX_STEPS`].
pub(super) fn path_steps(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(v) if (2..=MAX_STEPS).contains(&v) => Ok(v),
        _ => Err(format!(
            "expected the number of points on a path, ends included, from 2 to {MAX_STEPS}; got '{s}'"
        )),
    }
}

/// `--pairs`: how many test pairs, 1 to [`MAX_PAIRS`].
pub(super) fn pair_count(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(v) if (1..=MAX_PAIRS).contains(&v) => Ok(v),
        _ => Err(format!(
            "expected a number of pairs from 1 to {MAX_PAIRS}; got '{s}'"
        )),
    }
}

impl LoadArgs {
    /// Read a dataset; on problems, print them all (stderr) and return `None`.
    pub(super) fn load(
        &self,
        path: &std::path::Path,
    ) -> anyhow::Result<Option<crate::dataset::Dataset>> {
        match crate::dataset::load(path, &self.options()?) {
            Ok(ds) => Ok(Some(ds)),
            Err(e) => {
                crate::stderr_line!("{e}");
                Ok(None)
            }
        }
    }

    pub(super) fn options(&self) -> anyhow::Result<LoadOptions> {
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            anyhow::bail!(
                "--tolerance must be a finite number of degrees >= 0, got {}",
                self.tolerance
            );
        }
        Ok(LoadOptions {
            hand: self.hand,
            range_tolerance_deg: self.tolerance,
            max_problems: self.max_errors.max(1),
        })
    }
}

#[derive(Debug, Subcommand)]
pub(super) enum HandsCommand {
    /// List the hands: every hand file on the search path (bundled, `$SYNERGY_HAND_PATH`,
    /// `--hands DIR`), and the files that did not load.
    List,
    /// Check hand files against their compiled models (joints, ranges, actuators, meshes,
    /// contact bodies); exit 1 on any problem.
    Check {
        /// The hand to check (default: every hand on the search path).
        #[arg(value_parser = parse_hand)]
        hand: Option<Hand>,
    },
    /// Show one hand's columns (order, finger, range in degrees, the model joints each
    /// drives), its model and its hand file.
    Show {
        /// A hand id (`synergy hands list`).
        #[arg(value_parser = parse_hand)]
        hand: Hand,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// List the 20 objects (thesis Table A.1) with their shapes and sizes.
    Objects,
    /// List the 8 grasp types (thesis Table A.2).
    GraspTypes,
}

pub(super) fn parse_hand(s: &str) -> Result<Hand, String> {
    s.parse()
        .map_err(|e: synergy_hands::UnknownHand| e.to_string())
}

/// `--epochs`: 1 to [`crate::model::train::MAX_EPOCHS`].
pub(super) fn epoch_count(s: &str) -> Result<usize, String> {
    let max = crate::model::train::MAX_EPOCHS;
    match s.parse::<usize>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a number of epochs from 1 to {max}, got '{s}'"
        )),
    }
}

/// `--jobs`: at least one worker.
pub(super) fn worker_count(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!(
            "expected a number of workers of at least 1, got '{s}'"
        )),
    }
}
