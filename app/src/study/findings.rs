//! The table that holds each of the thesis' findings against the study's numbers.
//!
//! Every verdict is computed from paired comparisons on the sweep's test pairs
//! ([`crate::sweep::compare`]): each side pooled per pair over its latent sizes and seeds, a
//! bootstrap interval over pairs, and the comparison's verdict read off that interval. A
//! finding makes one or more comparisons, each with the outcome the thesis claims; it is
//! - **yes** when every comparison comes out as claimed,
//! - **no** when at least one comes out against the claim (its interval excludes 0 on the
//!   other side, or excludes the claimed bound),
//! - **not shown** otherwise (intervals that hold 0: too few pairs, or no difference),
//!
//! and its evidence lists every comparison with its interval. No raw means or pooled counts,
//! and no ties broken by name.

use crate::eval::paired::Verdict;
use crate::model::train::JointScale;
use crate::sweep::compare::{
    generalisation_gap, reconstruction_between, smoothness_between, success_between,
    success_of_replays, Column, Comparison, Replayed, Smoothness,
};
use crate::sweep::{CellResult, ModelSpec};

/// One KL study: the unit its loss measured joints in, and its cells.
pub type KlPart<'a> = (JointScale, &'a [CellResult]);

/// One thesis finding and what our numbers say.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// The thesis' claim.
    pub claim: String,
    /// `yes`, `no` or `not shown`.
    pub verdict: &'static str,
    /// Every comparison behind it, with its interval and verdict.
    pub evidence: String,
}

const METRIC1: &str = "metric1-object-spread";
const METRIC3: &str = "metric3-nearest-neighbour";
/// The model columns the thesis ranks.
const RANKED: [&str; 5] = [
    "pca",
    "original",
    METRIC1,
    "metric2-closest-grasps",
    METRIC3,
];

/// What a claim says one comparison shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Claimed {
    /// The first side is better.
    Better,
    /// The first side is worse.
    Worse,
    /// The first side is not worse by more than the margin (better or within it).
    NotWorse,
}

/// Whether a comparison bears a claim out (`Some(true)`), contradicts it (`Some(false)`) or
/// shows neither (`None`).
fn holds(verdict: Verdict, claimed: Claimed) -> Option<bool> {
    match (claimed, verdict) {
        (Claimed::Better, Verdict::Better) | (Claimed::Worse, Verdict::Worse) => Some(true),
        (Claimed::Better, Verdict::Worse) | (Claimed::Worse, Verdict::Better) => Some(false),
        (Claimed::NotWorse, Verdict::Better | Verdict::NoDetectableDifference) => Some(true),
        (Claimed::NotWorse, Verdict::Worse) => Some(false),
        _ => None,
    }
}

/// A finding's comparisons as they go: each one's outcome and its line of evidence.
#[derive(Default)]
struct Evidence {
    outcomes: Vec<Option<bool>>,
    lines: Vec<String>,
}

impl Evidence {
    fn add(
        &mut self,
        what: String,
        c: Option<Comparison>,
        claimed: Claimed,
        scale: f64,
        unit: &str,
    ) {
        match c {
            Some(c) => {
                self.outcomes.push(holds(c.verdict, claimed));
                self.lines.push(format!("{what}: {}", c.text(scale, unit)));
            }
            None => self.lines.push(format!("{what}: no shared pairs")),
        }
    }

    fn finding(self, claim: impl Into<String>, nothing: &str) -> Finding {
        let verdict = if self.outcomes.is_empty() {
            "not shown"
        } else if self.outcomes.contains(&Some(false)) {
            "no"
        } else if self.outcomes.iter().all(|o| *o == Some(true)) {
            "yes"
        } else {
            "not shown"
        };
        Finding {
            claim: claim.into(),
            verdict,
            evidence: if self.lines.is_empty() {
                nothing.to_string()
            } else {
                self.lines.join("; ")
            },
        }
    }
}

/// The hands of the results, in first-seen order.
fn hands(results: &[CellResult]) -> Vec<String> {
    crate::sweep::hands_and_kls(results).0
}

/// The model columns of a hand's results among `wanted`, and the KL weight of its CVAE cells.
fn columns(results: &[CellResult], hand: &str, wanted: &[&str]) -> (Vec<ModelSpec>, f64) {
    let mut models: Vec<ModelSpec> = Vec::new();
    for r in results.iter().filter(|r| r.cell.hand == hand) {
        if wanted.iter().any(|w| *w == r.cell.model.id()) && !models.contains(&r.cell.model) {
            models.push(r.cell.model.clone());
        }
    }
    let kl = results
        .iter()
        .find(|r| r.cell.hand == hand && r.cell.model != ModelSpec::Pca)
        .map_or(0.0, |r| r.cell.kl);
    (models, kl)
}

/// "`best` is the smoothest under `alg`": `best` against every other ranked column.
fn smoothest(grid: &[CellResult], hand: &str, best: &str, alg: &str, ev: &mut Evidence) {
    let (models, kl) = columns(grid, hand, &RANKED);
    let Some(champion) = models.iter().find(|m| m.id() == best) else {
        ev.lines.push(format!("{hand}: no {best} cells"));
        return;
    };
    let col = |model| Column { hand, model, kl };
    for other in models.iter().filter(|m| *m != champion) {
        ev.add(
            format!("{hand} {alg} {best} − {}", other.id()),
            smoothness_between(
                grid,
                (col(champion), alg),
                (col(other), alg),
                Smoothness::OnTarget,
            ),
            Claimed::Better,
            1.0,
            "°",
        );
    }
}

/// The thesis' findings held against the main grid `grid` and the KL studies `kl_parts`
/// (one per joint scale; the thesis' KL finding is row 4 for the first, and each further
/// scale and the collapse finding of each come after the others).
pub fn findings(grid: &[CellResult], kl_parts: &[KlPart<'_>]) -> Vec<Finding> {
    let hands = hands(grid);
    let mut out = Vec::new();

    // 1. Metric 1 gives the smoothest paths under real neighbours and A*.
    let mut ev = Evidence::default();
    for hand in &hands {
        for alg in ["real-neighbours", "a-star"] {
            smoothest(grid, hand, METRIC1, alg, &mut ev);
        }
    }
    out.push(ev.finding(
        "Metric 1 gives the smoothest regrasp paths under real neighbours and A*",
        "no grid cells",
    ));

    // 2. Interpolation is competitive with A*: not worse than A*'s smoothness by more than the
    // margin, on the pairs both reach on target.
    let mut ev = Evidence::default();
    for hand in &hands {
        let (models, kl) = columns(grid, hand, &RANKED);
        for m in &models {
            let col = Column { hand, model: m, kl };
            ev.add(
                format!("{hand} {} interpolation − A*", m.id()),
                smoothness_between(
                    grid,
                    (col, "interpolation"),
                    (col, "a-star"),
                    Smoothness::OnTarget,
                ),
                Claimed::NotWorse,
                1.0,
                "°",
            );
        }
    }
    out.push(ev.finding(
        "Interpolation is competitive with A* (its on-target smoothness not worse than A*'s by more than 10 %)",
        "no grid cells",
    ));

    // 3. Metric 3 has the best latent-neighbour paths on the Shadow hand.
    let mut ev = Evidence::default();
    if hands.iter().any(|h| h == "shadow") {
        smoothest(grid, "shadow", METRIC3, "latent-neighbours", &mut ev);
    }
    out.push(ev.finding(
        "Metric 3 gives the smoothest latent-neighbour paths on the Shadow hand",
        "no Shadow cells",
    ));

    // 4. The KL weight changes reconstruction (for the first KL study; the others follow).
    let no_kl: KlPart<'_> = (JointScale::Unit, &[]);
    out.push(kl_finding(kl_parts.first().unwrap_or(&no_kl)));

    // 5. Table 5.1: Original 29, metric 1 23, metric 2 28, metric 3 29 of 30 — metric 1 the
    // least successful.
    let mut ev = Evidence::default();
    for hand in &hands {
        let (models, kl) = columns(grid, hand, &RANKED[1..]);
        let Some(m1) = models.iter().find(|m| m.id() == METRIC1) else {
            continue;
        };
        for other in models.iter().filter(|m| *m != m1) {
            let col = |model| Column { hand, model, kl };
            ev.add(
                format!("{hand} success metric 1 − {}", other.id()),
                success_between(grid, col(m1), col(other), Replayed::Interpolation),
                Claimed::Worse,
                100.0,
                " pp",
            );
        }
    }
    out.push(ev.finding(
        "Table 5.1: metric 1 is the least successful in simulated regrasps (thesis: Original 29, metric 1 23, metric 2 28, metric 3 29 of 30)",
        "no simulated cells",
    ));

    out.push(geodesic_finding(grid));
    out.push(pca_finding(grid));
    out.extend(kl_parts.iter().skip(1).map(kl_finding));
    out.extend(kl_parts.iter().map(kl_collapse_finding));
    out
}

/// The thesis' KL finding on one KL study: a jump at w = 15 on iCub, a dip from 1 to 5 on
/// Shadow. Paired by cell (latent size and seed), a bootstrap over those cells.
fn kl_finding((scale, kl): &KlPart<'_>) -> Finding {
    let mut ev = Evidence::default();
    let metric3 = ModelSpec::parse(METRIC3);
    let at = |hand, kl| Column {
        hand,
        model: &metric3,
        kl,
    };
    let kl_hands = self::hands(kl);
    if kl_hands.iter().any(|h| h == "icub") {
        ev.add(
            "icub reconstruction at w_KL 15 − at 10".into(),
            reconstruction_between(kl, at("icub", 15.0), at("icub", 10.0)),
            Claimed::Worse,
            1.0,
            " deg²",
        );
    }
    if kl_hands.iter().any(|h| h == "shadow") {
        ev.add(
            "shadow reconstruction at w_KL 5 − at 1".into(),
            reconstruction_between(kl, at("shadow", 5.0), at("shadow", 1.0)),
            Claimed::Better,
            1.0,
            " deg²",
        );
    }
    let collapsed = kl.iter().filter(|r| r.collapsed == Some(true)).count();
    if !kl.is_empty() {
        ev.lines.push(format!(
            "{collapsed} of {} KL-study cells collapsed",
            kl.len()
        ));
    }
    ev.finding(
        format!(
            "The KL weight changes reconstruction: a jump at w_KL = 15 on iCub, a dip from 1 to 5 on Shadow (metric 3; loss on the {} joint scale)",
            scale.name()
        ),
        "no KL study cells",
    )
}

/// What the thesis' KL weights need: on one KL study, every hand's reconstruction worse at
/// the largest w_KL than at the smallest (paired by cell) and no collapsed latent (every cell
/// keeping at least 80 % of the within-object variance).
fn kl_collapse_finding((scale, kl): &KlPart<'_>) -> Finding {
    const KEPT: f64 = 0.8;
    let mut ev = Evidence::default();
    let metric3 = ModelSpec::parse(METRIC3);
    for hand in hands(kl) {
        let mut ws: Vec<f64> = kl
            .iter()
            .filter(|r| r.cell.hand == hand)
            .map(|r| r.cell.kl)
            .collect();
        ws.sort_by(f64::total_cmp);
        ws.dedup();
        let cells: Vec<&CellResult> = kl.iter().filter(|r| r.cell.hand == hand).collect();
        let kept: Vec<f64> = cells.iter().filter_map(|r| r.variance_kept).collect();
        let least = kept.iter().copied().fold(f64::INFINITY, f64::min);
        let low = kept.iter().filter(|v| **v < KEPT).count();
        ev.outcomes
            .push(Some(low == 0 && kept.len() == cells.len()));
        ev.lines.push(format!(
            "{hand}: {low} of {} cells keep under {:.0} % of the within-object variance (least {:.1} %)",
            cells.len(),
            100.0 * KEPT,
            100.0 * least
        ));
        if let (Some(lo), Some(hi)) = (ws.first(), ws.last()) {
            if lo < hi {
                let at = |kl| Column {
                    hand: &hand,
                    model: &metric3,
                    kl,
                };
                ev.add(
                    format!("{hand} reconstruction at w_KL {hi} − at {lo}"),
                    reconstruction_between(kl, at(*hi), at(*lo)),
                    Claimed::Worse,
                    1.0,
                    " deg²",
                );
            }
        }
    }
    ev.finding(
        format!(
            "The thesis' KL weights train usable models: no collapse, reconstruction rising with w_KL (metric 3; loss on the {} joint scale)",
            scale.name()
        ),
        "no KL study cells",
    )
}

/// Beyond the thesis: the geodesic against interpolation on the Original and metric-3 models:
/// not less smooth (on-target smoothness) and not less successful in simulation.
fn geodesic_finding(grid: &[CellResult]) -> Finding {
    let mut ev = Evidence::default();
    for hand in hands(grid) {
        let (models, kl) = columns(grid, &hand, &["original", METRIC3]);
        for m in &models {
            let col = Column {
                hand: &hand,
                model: m,
                kl,
            };
            ev.add(
                format!("{hand} {} geodesic − interpolation smoothness", m.id()),
                smoothness_between(
                    grid,
                    (col, "geodesic"),
                    (col, "interpolation"),
                    Smoothness::OnTarget,
                ),
                Claimed::NotWorse,
                1.0,
                "°",
            );
            if grid.iter().any(|r| r.geodesic_simulation.is_some()) {
                ev.add(
                    format!("{hand} {} geodesic − interpolation success", m.id()),
                    success_of_replays(grid, col, Replayed::Geodesic, Replayed::Interpolation),
                    Claimed::NotWorse,
                    100.0,
                    " pp",
                );
            }
        }
    }
    ev.finding(
        "Beyond the thesis: geodesic paths are not less smooth than interpolation (Original and metric 3) and not less successful in simulation",
        "no geodesic cells",
    )
}

/// Beyond the thesis (a claim an earlier report made): PCA's paths are smoother than the
/// plain CVAE's, under every smoothness figure, for interpolation and real neighbours.
fn pca_finding(grid: &[CellResult]) -> Finding {
    let mut ev = Evidence::default();
    let (pca, original) = (ModelSpec::Pca, ModelSpec::Original);
    for hand in hands(grid) {
        let (models, kl) = columns(grid, &hand, &["pca", "original"]);
        if models.len() < 2 {
            continue;
        }
        let col = |model| Column {
            hand: &hand,
            model,
            kl,
        };
        for alg in ["interpolation", "real-neighbours"] {
            for figure in Smoothness::ALL {
                let unit = if figure == Smoothness::PerDistance {
                    ""
                } else {
                    "°"
                };
                ev.add(
                    format!("{hand} {alg} {} PCA − Original", figure.text()),
                    smoothness_between(grid, (col(&pca), alg), (col(&original), alg), figure),
                    Claimed::Better,
                    1.0,
                    unit,
                );
            }
        }
    }
    ev.finding(
        "Beyond the thesis: PCA's regrasp paths are smoother than the Original CVAE's (interpolation and real neighbours; on-target, end-to-end and per unit of distance)",
        "no PCA and Original cells",
    )
}

/// The generalisation gap of every model column: held-out − training reconstruction (deg²),
/// a bootstrap interval over the column's cells, as a Markdown table.
pub fn generalisation_markdown(grid: &[CellResult]) -> String {
    let mut rows = String::new();
    for hand in hands(grid) {
        let (models, kl) = columns(grid, &hand, &RANKED);
        for m in &models {
            let col = Column {
                hand: &hand,
                model: m,
                kl,
            };
            let cells: Vec<&CellResult> = grid
                .iter()
                .filter(|r| r.cell.hand == hand && &r.cell.model == m)
                .filter(|r| r.split_reconstruction_mse_deg2.is_some())
                .collect();
            let mean = |f: &dyn Fn(&CellResult) -> f64| {
                cells.iter().map(|r| f(r)).sum::<f64>() / cells.len().max(1) as f64
            };
            let training = mean(&|r| r.split_reconstruction_mse_deg2.map_or(0.0, |s| s.training));
            // The gap matters once it is a tenth of the training error.
            if let Some(c) = generalisation_gap(grid, col, 0.1 * training) {
                rows.push_str(&format!(
                    "| {hand} | {} | {} | {training:.2} | {:.2} | {:+.2} ({:+.2} to {:+.2}) | {} |\n",
                    m.id(),
                    c.cells.0,
                    mean(&|r| r.split_reconstruction_mse_deg2.map_or(0.0, |s| s.held_out)),
                    c.difference.mean,
                    c.difference.lo,
                    c.difference.hi,
                    match c.verdict {
                        Verdict::Worse => "held-out worse",
                        Verdict::Better => "held-out better",
                        Verdict::NoDetectableDifference => "no detectable gap",
                        Verdict::Inconclusive => "inconclusive",
                    }
                ));
            }
        }
    }
    if rows.is_empty() {
        return String::new();
    }
    format!(
        "| hand | model | cells | training MSE (deg²) | held-out MSE (deg²) | gap (95 % CI over cells) | verdict (margin: 10 % of training) |\n|---|---|---|---|---|---|---|\n{rows}"
    )
}

/// The findings as a Markdown table.
pub fn findings_markdown(findings: &[Finding]) -> String {
    let mut md = String::from(
        "| thesis finding | reproduced? | paired comparisons (Δ, bootstrap 95 % CI over pairs and cells, verdict) |\n|---|---|---|\n",
    );
    for f in findings {
        md.push_str(&format!(
            "| {} | **{}** | {} |\n",
            f.claim,
            f.verdict,
            f.evidence.replace('|', "/")
        ));
    }
    md
}

/// Beyond the thesis: a synergy space's own use, producing grasps. For each model column,
/// samples of its prior hold as often as the held-out grasps (not worse by more than 10
/// points, paired object by object). `runs`: (hand, model, the prior draw's report).
pub fn sample_finding(runs: &[(String, String, crate::eval::sample::SampleReport)]) -> Finding {
    let mut ev = Evidence::default();
    for (hand, model, r) in runs {
        let Some(c) = r
            .comparisons
            .iter()
            .find(|c| c.first == r.sources[0].name && c.second.starts_with("ref: held-out"))
        else {
            continue;
        };
        ev.outcomes.push(holds(c.verdict, Claimed::NotWorse));
        ev.lines.push(format!(
            "{hand} {model} prior samples − held-out grasps, valid share: {:+.1} pp ({:+.1} to {:+.1}), {}",
            100.0 * c.difference.mean,
            100.0 * c.difference.lo,
            100.0 * c.difference.hi,
            c.verdict.text()
        ));
    }
    ev.finding(
        "Beyond the thesis: every model's prior yields grasps that hold as often as held-out grasps (the sample test, not worse by more than 10 points)",
        "no sample test",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::results::{PairSeries, SplitReconstruction};
    use crate::sweep::{Cell, SimulationTally};

    const PAIRS: usize = 100;

    /// A grid cell whose every algorithm has on-target smoothness `smooth + noise` on each of
    /// 100 pairs, and whose interpolation replays succeed on the pairs `success` picks.
    fn cell(
        hand: &str,
        model: &str,
        seed: u64,
        smooth: f64,
        success: &dyn Fn(usize) -> bool,
    ) -> CellResult {
        let mut r = CellResult::empty(Cell {
            hand: hand.into(),
            model: ModelSpec::parse(model),
            dz: 3,
            kl: 0.001,
            seed,
        });
        for alg in crate::eval::paths::Algorithm::ALL.map(|a| a.id()) {
            // Pair-to-pair spread much larger than any model difference: pairing removes it.
            let v: Vec<Option<f64>> = (0..PAIRS)
                .map(|i| Some(smooth + 50.0 * ((i * 7) % 13) as f64))
                .collect();
            r.per_pair.insert(
                alg.into(),
                PairSeries {
                    on_target: v.clone(),
                    end_to_end: v.clone(),
                    per_distance: v.iter().map(|x| x.map(|x| x / 100.0)).collect(),
                },
            );
        }
        let outcomes: Vec<bool> = (0..PAIRS).map(success).collect();
        r.simulation = Some(SimulationTally {
            pairs: PAIRS,
            successes: outcomes.iter().filter(|s| **s).count(),
            outcomes,
            ..Default::default()
        });
        r.reconstruction_mse_deg2 = Some(20.0);
        r.split_reconstruction_mse_deg2 = Some(SplitReconstruction {
            training: 20.0 + seed as f64,
            held_out: 30.0 + seed as f64,
        });
        r.collapsed = Some(false);
        r
    }

    fn grid(m1_smooth: f64, m1_success: &dyn Fn(usize) -> bool) -> Vec<CellResult> {
        let mut g = Vec::new();
        for seed in [0, 1] {
            g.push(cell("icub", "pca", seed, 200.0, &|i| i % 2 == 0));
            g.push(cell("icub", "original", seed, 200.0, &|i| i % 2 == 0));
            g.push(cell("icub", METRIC1, seed, m1_smooth, m1_success));
            g.push(cell("icub", METRIC3, seed, 200.0, &|i| i % 2 == 0));
        }
        g
    }

    #[test]
    fn findings_follow_the_paired_intervals() {
        // Metric 1 smoother by 120° on every pair (past the margin, a tenth of the others'
        // mean of ~500°) and successful on a tenth of the pairs only.
        let f = findings(&grid(80.0, &|i| i % 10 == 0), &[]);
        assert_eq!(f[0].verdict, "yes", "{:?}", f[0]);
        assert!(f[0].evidence.contains("better"), "{:?}", f[0]);
        assert_eq!(f[4].verdict, "yes", "metric 1 least successful: {:?}", f[4]);
        // Interpolation and A* equal on every pair: competitive.
        assert_eq!(f[1].verdict, "yes", "{:?}", f[1]);
        // No Shadow, no KL study: nothing shown, said so.
        assert_eq!(f[2].verdict, "not shown");
        assert_eq!(f[2].evidence, "no Shadow cells");
        assert_eq!(f[3].verdict, "not shown");

        // Negative control: metric 1 rougher by 120° and as successful as the others: "no",
        // from intervals on the other side.
        let f = findings(&grid(320.0, &|i| i % 2 == 0), &[]);
        assert_eq!(f[0].verdict, "no", "{:?}", f[0]);
        assert!(f[0].evidence.contains("worse"), "{:?}", f[0]);
        assert_ne!(f[4].verdict, "yes", "{:?}", f[4]);
        // Smoother by 10° only, within the margin: no difference that matters, so the claim
        // is not shown (and never "partly").
        let f = findings(&grid(190.0, &|i| i % 2 == 0), &[]);
        assert_eq!(f[0].verdict, "not shown", "{:?}", f[0]);
        assert!(
            f[0].evidence.contains("no detectable difference"),
            "{:?}",
            f[0]
        );
        assert!(f.iter().all(|x| x.verdict != "partly"));
    }

    #[test]
    fn the_kl_finding_reads_cells_paired_by_seed() {
        let kl_cell = |hand: &str, w: f64, seed: u64, rec: f64| {
            let mut r = cell(hand, METRIC3, seed, 100.0, &|_| true);
            r.cell.kl = w;
            r.reconstruction_mse_deg2 = Some(rec);
            r
        };
        // iCub: w 15 worse than w 10 at every seed by 9–10 deg² (past the margin, a tenth of
        // w 10's mean) though seeds differ by 10.
        let mut kl = Vec::new();
        for seed in 0..6u64 {
            let base = 10.0 * seed as f64;
            kl.push(kl_cell("icub", 10.0, seed, base + 7.0));
            kl.push(kl_cell("icub", 15.0, seed, base + 16.0 + (seed % 2) as f64));
        }
        let f = findings(&[], &[(JointScale::Unit, &kl)]);
        assert_eq!(f[3].verdict, "yes", "{:?}", f[3]);
        // Negative control: w 15 better: "no".
        let flipped: Vec<CellResult> = kl
            .iter()
            .map(|r| {
                let mut r = r.clone();
                if r.cell.kl == 15.0 {
                    r.reconstruction_mse_deg2 = r.reconstruction_mse_deg2.map(|v| v - 20.0);
                }
                r
            })
            .collect();
        assert_eq!(
            findings(&[], &[(JointScale::Unit, &flipped)])[3].verdict,
            "no"
        );
    }

    #[test]
    fn the_generalisation_table_has_a_row_per_model_with_its_interval() {
        let md = generalisation_markdown(&grid(100.0, &|_| true));
        assert!(md.contains("| icub | original | 2 | 20.50 | 30.50 | +10.00 (+10.00 to +10.00) | held-out worse |"), "{md}");
    }
}
