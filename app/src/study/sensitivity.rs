//! Physics sensitivity: a slice of the study (PCA, Original and metric 3 against the joint-space
//! line, simulated) rerun under each of several physics settings, one resumable sweep per
//! setting, and a table that says for every verdict whether it holds across them. A setting
//! that breaks the physics (a frictionless object) is the negative control: every row must fail
//! there.

use std::path::PathBuf;

use synergy_hands::grasp::Physics;

use crate::eval::paired::Verdict;
use crate::sweep::compare::{success_against_reference, success_between, Column, Replayed};
use crate::sweep::references::read_references;
use crate::sweep::{
    execute, read_results, CellResult, ModelSpec, SweepError, SweepObserver, SweepSpec,
};

/// The slice's model columns.
pub const MODELS: [&str; 3] = ["pca", "original", "metric3-nearest-neighbour"];

/// The settings varied by default, after the default physics: friction, mass, squeeze and
/// gravity one at a time.
pub const SETTINGS: [&str; 8] = [
    "friction=0.5",
    "friction=0.7",
    "mass=0.5",
    "mass=2",
    "squeeze=5",
    "squeeze=10",
    "gravity=palm-up",
    "gravity=sideways",
];

/// The negative control's setting: nothing should hold a frictionless object.
pub const BROKEN: &str = "friction=0";

/// The most any row may succeed under [`BROKEN`] for the control to pass.
pub const BROKEN_CEILING: f64 = 0.10;

/// A sensitivity run.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityPlan {
    /// One dataset per hand.
    pub data: Vec<PathBuf>,
    /// Where each setting's sweep and `report.md` go.
    pub out: PathBuf,
    /// Physics settings, the default first (added when missing), the control last.
    pub settings: Vec<Physics>,
    /// Latent sizes.
    pub dzs: Vec<usize>,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Test pairs per hand.
    pub pairs: usize,
    /// Cells at once.
    pub jobs: Option<usize>,
    /// Where the goals and their neighbours are held from.
    pub goal_reference: crate::regrasp::GoalReference,
}

impl SensitivityPlan {
    /// The default settings, the given data and folder, d_z 3 and 7, seeds 0–2, 100 pairs.
    pub fn new(data: Vec<PathBuf>, out: PathBuf) -> Self {
        let mut settings = vec![Physics::default()];
        settings.extend(SETTINGS.iter().filter_map(|s| Physics::parse(s).ok()));
        settings.extend(Physics::parse(BROKEN).ok());
        Self {
            data,
            out,
            settings,
            dzs: vec![3, 7],
            seeds: vec![0, 1, 2],
            pairs: crate::sweep::spec::defaults::PAIRS,
            jobs: None,
            goal_reference: crate::regrasp::GoalReference::default(),
        }
    }

    /// The folder of one setting's sweep: `default`, or the setting with `=` and `,` made
    /// file-name safe (`friction-0.5`, `gravity-palm-up`).
    pub fn folder(&self, physics: &Physics) -> PathBuf {
        self.out
            .join(physics.to_string().replace('=', "-").replace(',', "_"))
    }

    /// One setting's sweep request.
    pub fn sweep(&self, physics: &Physics) -> SweepSpec {
        let mut s = SweepSpec::new(self.data.clone(), self.folder(physics));
        s.models = MODELS.iter().map(|m| ModelSpec::parse(m)).collect();
        s.dzs = self.dzs.clone();
        s.seeds = self.seeds.clone();
        s.eval.pairs = self.pairs;
        s.eval.physics = *physics;
        s.eval.goal_reference = self.goal_reference;
        s.simulate = true;
        if let Some(j) = self.jobs {
            s.jobs = j;
        }
        s
    }

    /// The command that reruns one setting's sweep.
    pub fn command(&self, physics: &Physics) -> String {
        let data: Vec<String> = self
            .data
            .iter()
            .map(|d| format!("--data {}", d.display()))
            .collect();
        format!(
            "synergy sweep {} --models {} --dz {} --seeds {} --pairs {} --simulate --physics {physics} --goal-reference {} --out {}",
            data.join(" "),
            MODELS.join(","),
            self.dzs.iter().map(ToString::to_string).collect::<Vec<_>>().join(","),
            self.seeds.iter().map(ToString::to_string).collect::<Vec<_>>().join(","),
            self.pairs,
            self.goal_reference.name(),
            self.folder(physics).display()
        )
    }
}

/// One setting's results.
struct Setting {
    physics: Physics,
    results: Vec<CellResult>,
    references: Vec<crate::sweep::references::ReferenceRow>,
}

/// Which of a row's verdicts a comparison reads.
type VerdictOf = fn(&Row) -> Option<Verdict>;

/// One cell of the table: success and the verdicts of a model column under one setting.
struct Row {
    success: Option<f64>,
    vs_line: Option<Verdict>,
    vs_original: Option<Verdict>,
}

fn line<'a>(s: &'a Setting, hand: &str) -> Option<&'a crate::sweep::references::ReferenceRow> {
    s.references
        .iter()
        .find(|r| r.hand == hand && r.path == "interpolation" && !r.calibration)
}

fn row(s: &Setting, hand: &str, model: &ModelSpec) -> Row {
    let kl = s
        .results
        .iter()
        .find(|r| r.cell.hand == hand && r.cell.model != ModelSpec::Pca)
        .map_or(0.0, |r| r.cell.kl);
    let col = Column { hand, model, kl };
    let original = ModelSpec::Original;
    let cells: Vec<&CellResult> = s
        .results
        .iter()
        .filter(|r| r.cell.hand == hand && &r.cell.model == model)
        .collect();
    let (ok, n) = cells
        .iter()
        .filter_map(|r| r.simulation.as_ref())
        .fold((0, 0), |(k, n), t| (k + t.successes, n + t.pairs));
    Row {
        success: (n > 0).then(|| ok as f64 / n as f64),
        vs_line: line(s, hand)
            .and_then(|l| success_against_reference(&s.results, col, l, Replayed::Interpolation))
            .map(|c| c.verdict),
        vs_original: (model != &original)
            .then(|| {
                success_between(
                    &s.results,
                    col,
                    Column {
                        hand,
                        model: &original,
                        kl,
                    },
                    Replayed::Interpolation,
                )
            })
            .flatten()
            .map(|c| c.verdict),
    }
}

/// Run every setting's sweep (resuming) and write `OUT/report.md`; returns its text and
/// whether the negative control passed.
pub fn run(
    plan: &SensitivityPlan,
    on_setting: &dyn Fn(&str),
    observer: &dyn SweepObserver,
) -> Result<(String, bool), SweepError> {
    let mut settings = Vec::new();
    for physics in &plan.settings {
        on_setting(&physics.to_string());
        let spec = plan.sweep(physics);
        execute(&spec, observer)?;
        settings.push(Setting {
            physics: *physics,
            results: read_results(&spec.out).map_err(SweepError::Run)?,
            references: read_references(&spec.out),
        });
    }
    let (md, control) = report(plan, &settings);
    let file = plan.out.join("report.md");
    crate::dataset::write_atomically(&file, md.as_bytes())
        .map_err(|e| SweepError::Run(format!("cannot write {}: {e}", file.display())))?;
    Ok((md, control))
}

fn pct(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{:.0} %", 100.0 * v))
}

fn verdict_text(v: Option<Verdict>) -> &'static str {
    v.map_or("–", Verdict::text)
}

fn report(plan: &SensitivityPlan, settings: &[Setting]) -> (String, bool) {
    let broken = Physics::parse(BROKEN).ok();
    let mut md = format!(
        "# Physics sensitivity\n\nA slice of the study — {} at d_z {}, seeds {:?}, against the joint-space line — simulated on the same {} held-out test pairs per hand under each physics setting (one resumable sweep each; the command below each row reruns it). Success pools each column's cells; verdicts are the paired comparisons of the study (bootstrap 95 % interval over pairs and the columns' cells, 10-point margin). `{BROKEN}` is the negative control: a frictionless object, which no row may hold on more than {:.0} % of the pairs. Goals and their neighbours held {} (`--goal-reference {}`).\n\n",
        MODELS.join(", "),
        plan.dzs.iter().map(ToString::to_string).collect::<Vec<_>>().join(" and "),
        plan.seeds,
        plan.pairs,
        100.0 * BROKEN_CEILING,
        match plan.goal_reference {
            crate::regrasp::GoalReference::InPlace => "from where each regrasp's path left the hand and the object",
            crate::regrasp::GoalReference::Recorded => "from their recorded states",
        },
        plan.goal_reference.name()
    );
    let mut hands: Vec<String> = Vec::new();
    for s in settings {
        for r in &s.results {
            if !hands.contains(&r.cell.hand) {
                hands.push(r.cell.hand.clone());
            }
        }
    }
    let models: Vec<ModelSpec> = MODELS.iter().map(|m| ModelSpec::parse(m)).collect();
    let mut control_ok = true;
    let mut holds = String::from(
        "\n## Does each verdict hold across physics?\n\nThe verdict under the default physics against the verdicts under every other setting (the negative control left out).\n\n| hand | comparison | default | holds across settings? | where it differs |\n|---|---|---|---|---|\n",
    );
    for hand in &hands {
        md.push_str(&format!("## {hand}\n\n| physics | line | "));
        for m in &models {
            md.push_str(&format!("{} | vs line | ", m.id()));
        }
        md.push_str("metric 3 / PCA vs Original |\n|---|---|");
        for _ in &models {
            md.push_str("---|---|");
        }
        md.push_str("---|\n");
        let mut commands = String::new();
        // Every setting's rows, computed once (each holds bootstrap comparisons).
        let table: Vec<Vec<Row>> = settings
            .iter()
            .map(|s| models.iter().map(|m| row(s, hand, m)).collect())
            .collect();
        for (s, rows) in settings.iter().zip(&table) {
            let line_share =
                line(s, hand).map(|l| l.tally.successes as f64 / l.tally.pairs.max(1) as f64);
            if Some(s.physics) == broken {
                let worst = rows
                    .iter()
                    .filter_map(|r| r.success)
                    .chain(line_share)
                    .fold(0.0, f64::max);
                control_ok &= worst <= BROKEN_CEILING;
            }
            md.push_str(&format!("| `{}` | {} | ", s.physics, pct(line_share)));
            for r in rows {
                md.push_str(&format!(
                    "{} | {} | ",
                    pct(r.success),
                    verdict_text(r.vs_line)
                ));
            }
            md.push_str(&format!(
                "{} / {} |\n",
                verdict_text(rows[2].vs_original),
                verdict_text(rows[0].vs_original)
            ));
            commands.push_str(&format!(
                "- `{}`: `{}`\n",
                s.physics,
                plan.command(&s.physics)
            ));
        }
        md.push_str(&format!("\nCommands:\n\n{commands}\n"));
        // Verdicts across settings.
        let Some(base) = table.first() else {
            continue;
        };
        for (k, m) in models.iter().enumerate() {
            let picks: [(&str, VerdictOf); 2] = [
                ("vs line", |r| r.vs_line),
                ("vs Original", |r| r.vs_original),
            ];
            for (what, pick) in picks {
                let Some(v0) = pick(&base[k]) else {
                    continue;
                };
                let differs: Vec<String> = settings
                    .iter()
                    .zip(&table)
                    .skip(1)
                    .filter(|(s, _)| Some(s.physics) != broken)
                    .filter_map(|(s, rows)| {
                        let v = pick(&rows[k])?;
                        (v != v0).then(|| format!("`{}`: {}", s.physics, v.text()))
                    })
                    .collect();
                holds.push_str(&format!(
                    "| {hand} | {} {what} | {} | {} | {} |\n",
                    m.id(),
                    v0.text(),
                    if differs.is_empty() { "yes" } else { "no" },
                    if differs.is_empty() {
                        "—".to_string()
                    } else {
                        differs.join(", ")
                    }
                ));
            }
        }
    }
    md.push_str(&holds);
    md.push_str(&format!(
        "\nNegative control (`{BROKEN}`): {}.\n",
        if control_ok {
            format!(
                "every row at or below {:.0} %, passed",
                100.0 * BROKEN_CEILING
            )
        } else {
            format!("a row above {:.0} %, **failed**", 100.0 * BROKEN_CEILING)
        }
    ));
    (md, control_ok)
}
