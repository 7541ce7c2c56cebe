//! The study as a request: its settings, the two sweeps they make, and the run that writes
//! `grid/`, `kl/` and `report.md` into one folder.

use std::path::PathBuf;
use std::time::Instant;

use super::findings::{findings, findings_markdown, Finding, KlPart};
use crate::model::train::JointScale;
use crate::sweep::spec::{latent_sizes_text, parse_latent_sizes};
use crate::sweep::{
    execute, read_results, CellResult, ModelSpec, Shard, SweepError, SweepObserver, SweepSpec,
};

/// The main grid's model columns.
pub const GRID_MODELS: &str =
    "pca,original,metric1-object-spread,metric2-closest-grasps,metric3-nearest-neighbour";
/// The KL study's model column.
pub const KL_MODEL: &str = "metric3-nearest-neighbour";

/// Everything a study is run from.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPlan {
    /// One dataset per hand (the bundled ones when empty).
    pub data: Vec<PathBuf>,
    /// The study folder.
    pub out: PathBuf,
    /// Training seeds of every CVAE cell.
    pub seeds: Vec<u64>,
    /// Latent sizes.
    pub dzs: Vec<usize>,
    /// The KL weights of the KL study.
    pub kls: Vec<f64>,
    /// The unit the grid's loss measures joints in.
    pub joint_scale: JointScale,
    /// The physics the grid's regrasps are simulated under.
    pub physics: synergy_hands::grasp::Physics,
    /// Where the grid's simulated regrasps' goals and their neighbours are held from.
    pub goal_reference: crate::regrasp::GoalReference,
    /// The KL study is run once per unit listed (`kl/` for `unit`, `kl-<unit>/` otherwise).
    pub kl_scales: Vec<JointScale>,
    /// Epoch cap per cell (the sweep's default when `None`).
    pub epochs: Option<usize>,
    /// Same-object test pairs per cell.
    pub pairs: usize,
    /// The held-out split of every cell (`None`: train on every grasp).
    pub holdout: Option<crate::dataset::Holdout>,
    /// Cells run at once (the number of cores when `None`).
    pub jobs: Option<usize>,
    /// Extra plugin folders.
    pub plugin_dirs: Vec<PathBuf>,
    /// Run only this slice of each part's cells.
    pub shard: Option<Shard>,
    /// Postures per object and source of the sample test on the grid's middle latent size
    /// (0: no sample section).
    pub sample_per_object: usize,
}

/// The datasets the study runs by default: the thesis' chapter 5 hands.
const THESIS_DATASETS: [&str; 2] = ["icub.csv", "shadow.csv"];

impl StudyPlan {
    /// `synergy study --out OUT` with every other flag at its default.
    pub fn new(out: PathBuf) -> Self {
        Self {
            data: Vec::new(),
            out,
            seeds: vec![0, 1, 2],
            dzs: parse_latent_sizes("2..=9").unwrap_or_default(),
            kls: vec![1.0, 5.0, 10.0, 15.0],
            joint_scale: JointScale::Unit,
            physics: synergy_hands::grasp::Physics::default(),
            goal_reference: crate::regrasp::GoalReference::default(),
            kl_scales: vec![JointScale::Unit, JointScale::Degrees],
            epochs: None,
            pairs: crate::sweep::spec::defaults::PAIRS,
            holdout: Some(crate::dataset::Holdout {
                fraction: crate::sweep::spec::defaults::HOLDOUT,
                seed: 0,
            }),
            jobs: None,
            plugin_dirs: Vec::new(),
            shard: None,
            sample_per_object: super::sample::PER_OBJECT,
        }
    }

    /// The datasets: those given, else the thesis' two (the bundled `data/icub.csv` and
    /// `data/shadow.csv`: chapter 5 studies those hands), named relative to the current
    /// folder when run from the repository (so the shipped results name `data/icub.csv`, not
    /// this machine's absolute path).
    pub fn datasets(&self) -> Vec<PathBuf> {
        if !self.data.is_empty() {
            return self.data.clone();
        }
        let cwd = std::env::current_dir().unwrap_or_default();
        let data = crate::dataset::data_dir();
        THESIS_DATASETS
            .iter()
            .map(|name| {
                let file = data.join(name);
                let file = std::fs::canonicalize(&file).unwrap_or(file);
                file.strip_prefix(&cwd).map(PathBuf::from).unwrap_or(file)
            })
            .collect()
    }

    /// The settings both parts share, as a sweep request into `out`.
    fn common(&self, out: PathBuf) -> SweepSpec {
        let mut s = SweepSpec::new(self.datasets(), out);
        s.seeds = self.seeds.clone();
        s.dzs = self.dzs.clone();
        s.eval.pairs = self.pairs;
        s.train.holdout = self.holdout;
        if let Some(e) = self.epochs {
            s.train.epochs = e;
        }
        if let Some(j) = self.jobs {
            s.jobs = j;
        }
        s.plugin_dirs = self.plugin_dirs.clone();
        s.shard = self.shard;
        s
    }

    /// The main grid: every model column, simulated for Table 5.1.
    pub fn grid(&self) -> SweepSpec {
        let mut s = self.common(self.out.join("grid"));
        s.models = GRID_MODELS.split(',').map(ModelSpec::parse).collect();
        s.simulate = true;
        s.train.joint_scale = self.joint_scale;
        s.eval.physics = self.physics;
        s.eval.goal_reference = self.goal_reference;
        s
    }

    /// The KL study's folder name for a joint scale: `kl` on the [0, 1] scale (as before
    /// the option existed), `kl-degrees` and `kl-radians` otherwise.
    pub fn kl_folder(scale: JointScale) -> String {
        match scale {
            JointScale::Unit => "kl".into(),
            other => format!("kl-{}", other.name()),
        }
    }

    /// The KL study on one joint scale: metric 3 at each KL weight.
    pub fn kl_study(&self, scale: JointScale) -> SweepSpec {
        let mut s = self.common(self.out.join(Self::kl_folder(scale)));
        s.models = vec![ModelSpec::parse(KL_MODEL)];
        s.kls = self.kls.clone();
        s.train.joint_scale = scale;
        s
    }
}

/// What a study run produced.
#[derive(Debug, Clone)]
pub struct StudyOutcome {
    /// The findings table's rows.
    pub findings: Vec<Finding>,
    /// The findings as Markdown.
    pub table: String,
    /// Whether some cell failed (its error is in its part's results).
    pub failed: bool,
}

/// Run both parts (each a resumable sweep) and write `report.md`; `observer` hears each
/// part's cells, `on_part` names the part before it starts.
pub fn run(
    plan: &StudyPlan,
    on_part: &dyn Fn(&str),
    observer: &dyn SweepObserver,
) -> Result<StudyOutcome, SweepError> {
    let mut failed = false;
    let mut times = Vec::new();
    let mut parts = vec![("grid".to_string(), plan.grid())];
    for &scale in &plan.kl_scales {
        parts.push((
            format!("KL study ({} joint scale)", scale.name()),
            plan.kl_study(scale),
        ));
    }
    for (name, spec) in &parts {
        on_part(name);
        let t = Instant::now();
        let results = execute(spec, observer)?;
        failed |= results.iter().any(|r| r.error.is_some());
        times.push((name.clone(), t.elapsed().as_secs_f64()));
    }
    let grid = read_results(&parts[0].1.out).map_err(SweepError::Run)?;
    let mut kl_results = Vec::new();
    for (&scale, (_, spec)) in plan.kl_scales.iter().zip(&parts[1..]) {
        kl_results.push((scale, read_results(&spec.out).map_err(SweepError::Run)?));
    }
    let kl_parts: Vec<KlPart<'_>> = kl_results.iter().map(|(s, r)| (*s, r.as_slice())).collect();
    let kl: Vec<CellResult> = kl_results.iter().flat_map(|(_, r)| r.clone()).collect();
    // The sample test on the grid's middle latent size (before the findings: it adds one).
    let (sample_md, sample_runs) = match (plan.dzs.get(plan.dzs.len() / 2), plan.seeds.first()) {
        (Some(&dz), Some(&seed)) if plan.sample_per_object > 0 && plan.shard.is_none() => {
            on_part("sample test");
            super::sample::sample_section(
                &plan.out,
                &parts[0].1.out,
                &grid,
                dz,
                seed,
                plan.sample_per_object,
                &|m| on_part(&format!("sample test: {m}")),
            )?
        }
        _ => (String::new(), Vec::new()),
    };
    let mut found = findings(&grid, &kl_parts);
    if !sample_runs.is_empty() {
        let priors: Vec<_> = sample_runs
            .iter()
            .filter_map(|(h, m, r)| Some((h.clone(), m.clone(), r.first()?.clone())))
            .collect();
        found.push(super::findings::sample_finding(&priors));
    }
    let table = findings_markdown(&found);
    let mut md = String::from("# Study: thesis chapter 5 on the bundled hands\n\n");
    md.push_str(&format!(
        "Made by `synergy study --out {}` (seeds {:?}, d_z {}, {} pairs per cell). The main grid — PCA, Original and metrics 1–3, simulated for Table 5.1, loss on the {} joint scale — is in [`grid/report.md`](grid/report.md) ({} cells); the KL study — metric 3 × w_KL {:?} — in {} ({} cells). Compute time, summed over cells (one core each): grid {:.1} min, KL studies {:.1} min; this invocation took {} (cells already done are reused).\n\n",
        plan.out.display(),
        plan.seeds,
        latent_sizes_text(&plan.dzs),
        plan.pairs,
        plan.joint_scale.name(),
        grid.len(),
        plan.kls,
        plan.kl_scales
            .iter()
            .map(|s| {
                let f = StudyPlan::kl_folder(*s);
                format!("[`{f}/report.md`]({f}/report.md) ({} joint scale)", s.name())
            })
            .collect::<Vec<_>>()
            .join(", "),
        kl.len(),
        grid.iter().map(|r| r.seconds).sum::<f64>() / 60.0,
        kl.iter().map(|r| r.seconds).sum::<f64>() / 60.0,
        times
            .iter()
            .map(|(n, s)| format!("{n} {:.1} min", s / 60.0))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if !plan.physics.is_default() {
        md.push_str(&format!(
            "Physics of the grid's simulated regrasps: `{}` (not the default; see the README's *Physics*).\n\n",
            plan.physics
        ));
    }
    md.push_str(&format!(
        "Test pairs: {}. The goal test: at least two fingers on the object throughout, held at the end, the end posture within the goal tolerance of the goal as the hand holds it, and nearer to it than to any other recorded grasp of the object; {}.\n\n",
        match plan.holdout {
            Some(h) => format!(
                "up to {} per hand among the {:.0} % of each object's grasps held out of every model's training (split seed {}), stratified by object and start–goal distance, pairs whose start lies within the goal tolerance of the goal set apart",
                plan.pairs,
                100.0 * h.fraction,
                h.seed
            ),
            None => format!("{} per hand among the grasps the models trained on (no held-out split)", plan.pairs),
        },
        match plan.goal_reference {
            crate::regrasp::GoalReference::InPlace => "each grasp held from where the regrasp's path left the hand and the object (`--goal-reference in-place`, `docs/results/goal-reference.md`), so that the end and every grasp it is compared with differ in the grasp only",
            crate::regrasp::GoalReference::Recorded => "each grasp held from its own recorded state, the object at its recorded pose (`--goal-reference recorded`)",
        }
    ));
    md.push_str("## Findings\n\nEach verdict is computed from paired comparisons on the test pairs (`app/src/study/findings.rs`, `app/src/sweep/compare.rs`): each model column pooled per pair over its latent sizes and seeds, a bootstrap 95 % interval that resamples the pairs and each column's cells (seeds, latent sizes), and a verdict read off the interval. A finding is **yes** when every comparison it makes comes out as the thesis claims, **no** when one comes out against it, **not shown** otherwise.\n\n");
    md.push_str(&table);
    let gap = super::findings::generalisation_markdown(&grid);
    if !gap.is_empty() {
        md.push_str("\n## Generalisation gap\n\nReconstruction on the held-out grasps against the grasps trained on, per model column (mean over its cells, bootstrap interval over cells):\n\n");
        md.push_str(&gap);
    }
    md.push_str(&super::kl::kl_section(&plan.out, &kl_parts)?);
    md.push_str(&sample_md);
    md.push('\n');
    md.push_str(&crate::sweep::verdicts::success_section(
        &parts[0].1.out,
        &grid,
    ));
    let report = plan.out.join("report.md");
    crate::dataset::write_atomically(&report, md.as_bytes())
        .map_err(|e| SweepError::Run(format!("cannot write {}: {e}", report.display())))?;
    Ok(StudyOutcome {
        findings: found,
        table,
        failed,
    })
}
