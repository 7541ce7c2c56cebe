//! The table that holds each of the thesis' findings against the study's numbers: reproduced
//! yes, no or partly.
//!
//! Every verdict is computed from the results, never written by hand. Smoothness comparisons use
//! the on-target means (paths whose decoded ends are within the goal tolerance of the recorded
//! grasps), averaged over latent sizes and seeds; collapsed cells are left out of them.

use std::collections::BTreeMap;

use crate::sweep::{CellResult, ModelSpec};

/// One thesis finding and what our numbers say.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// The thesis' claim.
    pub claim: &'static str,
    /// `yes`, `no` or `partly`.
    pub verdict: &'static str,
    /// Our numbers, in words.
    pub evidence: String,
}

const METRIC1: &str = "metric1-object-spread";
const METRIC3: &str = "metric3-nearest-neighbour";

fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// The hands of the results, in first-seen order.
fn hands(results: &[CellResult]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in results {
        if !out.contains(&r.cell.hand) {
            out.push(r.cell.hand.clone());
        }
    }
    out
}

/// Per model id: the mean of `value` over the hand's healthy (not collapsed) cells.
fn per_model(
    results: &[CellResult],
    hand: &str,
    value: &dyn Fn(&CellResult) -> Option<f64>,
) -> BTreeMap<String, f64> {
    let mut by: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for r in results
        .iter()
        .filter(|r| r.cell.hand == hand && r.error.is_none() && r.collapsed != Some(true))
    {
        if let Some(v) = value(r) {
            by.entry(r.cell.model.id().to_string()).or_default().push(v);
        }
    }
    by.into_iter()
        .filter_map(|(m, v)| mean(&v).map(|x| (m, x)))
        .collect()
}

fn on_target(alg: &'static str) -> impl Fn(&CellResult) -> Option<f64> {
    move |r: &CellResult| r.smoothness_on_target_mean.get(alg).copied()
}

fn lowest(map: &BTreeMap<String, f64>) -> Option<(&String, f64)> {
    map.iter()
        .map(|(m, v)| (m, *v))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

fn list(map: &BTreeMap<String, f64>, unit: &str) -> String {
    map.iter()
        .map(|(m, v)| format!("{m} {v:.1}{unit}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// yes when every check holds, no when none does, partly otherwise.
fn verdict(checks: &[bool]) -> &'static str {
    match checks.iter().filter(|c| **c).count() {
        0 => "no",
        n if n == checks.len() => "yes",
        _ => "partly",
    }
}

/// The thesis' findings held against the main grid `grid` and the KL study `kl`.
pub fn findings(grid: &[CellResult], kl: &[CellResult]) -> Vec<Finding> {
    let hands = hands(grid);
    let mut out = Vec::new();

    // 1. Metric 1 gives the smoothest paths under real neighbours and A*.
    let mut checks = Vec::new();
    let mut evidence = Vec::new();
    for hand in &hands {
        for alg in ["real-neighbours", "a-star"] {
            let m = per_model(grid, hand, &on_target(alg));
            let best = lowest(&m);
            checks.push(best.is_some_and(|(b, _)| b == METRIC1));
            evidence.push(format!(
                "{hand} {alg}: smoothest {} ({})",
                best.map_or("—".to_string(), |(b, v)| format!("{b} {v:.1}°")),
                list(&m, "°")
            ));
        }
    }
    out.push(Finding {
        claim: "Metric 1 gives the smoothest regrasp paths under real neighbours and A*",
        verdict: verdict(&checks),
        evidence: evidence.join("; "),
    });

    // 2. Interpolation is competitive with A* (within 10 % of its smoothness).
    let mut checks = Vec::new();
    let mut evidence = Vec::new();
    for hand in &hands {
        let interp = per_model(grid, hand, &on_target("interpolation"));
        let astar = per_model(grid, hand, &on_target("a-star"));
        for (m, a) in &astar {
            if let Some(i) = interp.get(m) {
                checks.push(*i <= 1.1 * a);
                evidence.push(format!("{hand} {m}: {i:.1}° vs {a:.1}°"));
            }
        }
    }
    out.push(Finding {
        claim: "Interpolation is competitive with A* (its smoothness within 10 % of A*'s)",
        verdict: verdict(&checks),
        evidence: format!(
            "interpolation vs A*, on-target means: {}",
            evidence.join("; ")
        ),
    });

    // 3. Metric 3 has the best latent-neighbour paths on the Shadow hand.
    let (claim3, mut checks, mut evidence) = (
        "Metric 3 gives the smoothest latent-neighbour paths on the Shadow hand",
        Vec::new(),
        Vec::new(),
    );
    if hands.iter().any(|h| h == "shadow") {
        let m = per_model(grid, "shadow", &on_target("latent-neighbours"));
        let best = lowest(&m);
        checks.push(best.is_some_and(|(b, _)| b == METRIC3));
        evidence.push(format!(
            "shadow latent-neighbours: smoothest {} ({})",
            best.map_or("—".to_string(), |(b, v)| format!("{b} {v:.1}°")),
            list(&m, "°")
        ));
    }
    out.push(Finding {
        claim: claim3,
        verdict: if checks.is_empty() {
            "no"
        } else {
            verdict(&checks)
        },
        evidence: if evidence.is_empty() {
            "no Shadow cells".into()
        } else {
            evidence.join("; ")
        },
    });

    // 4. The KL weight changes reconstruction: a jump at w = 15 on iCub, a dip from 1 to 5 on
    // Shadow. Judged on the KL study's means over latent sizes and seeds; a collapsed model
    // reconstructs every grasp as its object's mean, so changes between collapsed cells are not
    // the effect the thesis describes.
    let rec = |hand: &str, w: f64| -> (Option<f64>, usize, usize) {
        let cells: Vec<&CellResult> = kl
            .iter()
            .filter(|r| r.cell.hand == hand && r.cell.kl == w && r.error.is_none())
            .collect();
        let values: Vec<f64> = cells
            .iter()
            .filter_map(|r| r.reconstruction_mse_deg2)
            .collect();
        let collapsed = cells.iter().filter(|r| r.collapsed == Some(true)).count();
        (mean(&values), collapsed, cells.len())
    };
    let mut checks = Vec::new();
    let mut evidence = Vec::new();
    let describe = |hand: &str, w: f64| {
        let (v, c, n) = rec(hand, w);
        format!(
            "{hand} w_KL {w}: {} deg² ({c}/{n} collapsed)",
            v.map_or("—".into(), |v| format!("{v:.1}"))
        )
    };
    if let (Some(a), Some(b)) = (rec("icub", 10.0).0, rec("icub", 15.0).0) {
        let healthy = rec("icub", 15.0).1 == 0;
        checks.push(b > 1.1 * a && healthy);
        evidence.push(format!(
            "{}; {}",
            describe("icub", 10.0),
            describe("icub", 15.0)
        ));
    }
    if let (Some(a), Some(b)) = (rec("shadow", 1.0).0, rec("shadow", 5.0).0) {
        let healthy = rec("shadow", 5.0).1 == 0;
        checks.push(b < 0.9 * a && healthy);
        evidence.push(format!(
            "{}; {}",
            describe("shadow", 1.0),
            describe("shadow", 5.0)
        ));
    }
    out.push(Finding {
        claim: "The KL weight changes reconstruction: a jump at w_KL = 15 on iCub, a dip from 1 to 5 on Shadow (metric 3)",
        verdict: if checks.is_empty() { "no" } else { verdict(&checks) },
        evidence: if evidence.is_empty() {
            "no KL study cells".into()
        } else {
            evidence.join("; ")
        },
    });

    // 5. Table 5.1: Original 29, metric 1 23, metric 2 28, metric 3 29 of 30 — metric 1 the
    // least successful, Original and metric 3 the most.
    let mut checks = Vec::new();
    let mut evidence = Vec::new();
    for hand in &hands {
        let mut rate: BTreeMap<String, (usize, usize)> = BTreeMap::new();
        for r in grid.iter().filter(|r| r.cell.hand == *hand) {
            if let Some(t) = &r.simulation {
                if r.cell.model == ModelSpec::Pca {
                    continue;
                }
                let e = rate.entry(r.cell.model.id().to_string()).or_default();
                e.0 += t.successes;
                e.1 += t.pairs;
            }
        }
        if rate.is_empty() {
            continue;
        }
        let mut ordered: Vec<(&String, f64)> = rate
            .iter()
            .map(|(m, (k, n))| (m, *k as f64 / (*n).max(1) as f64))
            .collect();
        ordered.sort_by(|a, b| b.1.total_cmp(&a.1));
        let m1_lowest = ordered.last().is_some_and(|(m, _)| m.as_str() == METRIC1);
        let top_two: Vec<&str> = ordered.iter().take(2).map(|(m, _)| m.as_str()).collect();
        let top = top_two.contains(&"original") && top_two.contains(&METRIC3);
        checks.push(m1_lowest);
        checks.push(top);
        evidence.push(format!(
            "{hand}: {}",
            ordered
                .iter()
                .map(|(m, s)| {
                    let (k, n) = rate[*m];
                    format!("{m} {k}/{n} ({:.0} %)", 100.0 * s)
                })
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    out.push(Finding {
        claim: "Table 5.1's ordering: Original 29, metric 1 23, metric 2 28, metric 3 29 of 30 regrasps (metric 1 least successful, Original and metric 3 most)",
        verdict: if checks.is_empty() { "no" } else { verdict(&checks) },
        evidence: if evidence.is_empty() {
            "no simulated cells".into()
        } else {
            format!(
                "successes over every d_z and seed, goal-aware criterion: {}",
                evidence.join("; ")
            )
        },
    });
    out.push(geodesic_finding(grid));
    out
}

/// Beyond the thesis: the geodesic against interpolation on the Original and metric-3 models,
/// per hand: at or below its mean smoothness at every d_z (means over seeds), and not fewer
/// simulated successes summed over d_z and seeds.
fn geodesic_finding(grid: &[CellResult]) -> Finding {
    use crate::eval::stats::fisher_exact_two_sided;
    let claim = "Beyond the thesis: geodesic paths are at least as smooth as interpolation (Original and metric 3, every d_z) and succeed as often in simulation";
    let mut checks = Vec::new();
    let mut evidence = Vec::new();
    for hand in hands(grid) {
        for model in ["original", METRIC3] {
            let mine: Vec<&CellResult> = grid
                .iter()
                .filter(|r| r.cell.hand == hand && r.cell.model.id() == model && r.error.is_none())
                .collect();
            let mut dzs: Vec<usize> = mine.iter().map(|r| r.cell.dz).collect();
            dzs.sort_unstable();
            dzs.dedup();
            let mut rows = 0;
            let mut smoother = 0;
            for dz in dzs {
                let at: Vec<&&CellResult> = mine.iter().filter(|r| r.cell.dz == dz).collect();
                let m = |alg: &str| {
                    mean(
                        &at.iter()
                            .filter_map(|r| r.smoothness_mean.get(alg).copied())
                            .collect::<Vec<_>>(),
                    )
                };
                if let (Some(i), Some(g)) = (m("interpolation"), m("geodesic")) {
                    rows += 1;
                    smoother += usize::from(g <= i + 1e-9);
                }
            }
            if rows == 0 {
                continue;
            }
            checks.push(smoother == rows);
            let tally = |f: &dyn Fn(&CellResult) -> Option<&crate::sweep::SimulationTally>| {
                mine.iter()
                    .filter_map(|r| f(r))
                    .fold((0, 0), |(s, n), t| (s + t.successes, n + t.pairs))
            };
            let (si, ni) = tally(&|r| r.simulation.as_ref());
            let (sg, ng) = tally(&|r| r.geodesic_simulation.as_ref());
            let sim = if ni > 0 && ng > 0 {
                checks.push(sg >= si);
                format!(
                    ", simulated successes {sg}/{ng} vs {si}/{ni} (Fisher p {:.2})",
                    fisher_exact_two_sided(sg, ng - sg, si, ni - si)
                )
            } else {
                String::new()
            };
            evidence.push(format!(
                "{hand} {model}: smoother at {smoother} of {rows} d_z{sim}"
            ));
        }
    }
    Finding {
        claim,
        verdict: if checks.is_empty() {
            "no"
        } else {
            verdict(&checks)
        },
        evidence: if evidence.is_empty() {
            "no geodesic cells".into()
        } else {
            evidence.join("; ")
        },
    }
}

/// The findings as a Markdown table.
pub fn findings_markdown(findings: &[Finding]) -> String {
    let mut md = String::from("| thesis finding | reproduced? | our numbers |\n|---|---|---|\n");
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{Cell, SimulationTally};

    fn cell(hand: &str, model: &str, kl: f64, smooth: f64, sim: usize) -> CellResult {
        let mut r = CellResult::empty(Cell {
            hand: hand.into(),
            model: ModelSpec::parse(model),
            dz: 3,
            kl,
            seed: 0,
        });
        for alg in ["real-neighbours", "latent-neighbours", "a-star"] {
            r.smoothness_on_target_mean.insert(alg.into(), smooth);
        }
        r.smoothness_on_target_mean
            .insert("interpolation".into(), smooth * 1.05);
        r.collapsed = Some(false);
        r.reconstruction_mse_deg2 = Some(10.0 * kl + 20.0);
        r.simulation = Some(SimulationTally {
            pairs: 30,
            successes: sim,
            failures: BTreeMap::new(),
            outcomes: Vec::new(),
        });
        r
    }

    #[test]
    fn findings_follow_the_numbers() {
        // Metric 1 smoothest and least successful, Original and metric 3 most successful:
        // the thesis' picture, so findings 1, 2 and 5 are reproduced.
        let thesis = vec![
            cell("shadow", "original", 0.001, 50.0, 29),
            cell("shadow", METRIC1, 0.001, 40.0, 23),
            cell("shadow", "metric2-closest-grasps", 0.001, 45.0, 28),
            cell("shadow", METRIC3, 0.001, 44.0, 29),
        ];
        let f = findings(&thesis, &[]);
        assert_eq!(f[0].verdict, "yes", "{:?}", f[0]);
        assert_eq!(f[1].verdict, "yes", "{:?}", f[1]);
        assert_eq!(
            f[2].verdict, "no",
            "metric 1, not 3, is smoothest: {:?}",
            f[2]
        );
        assert_eq!(f[3].verdict, "no", "no KL cells: {:?}", f[3]);
        assert_eq!(f[4].verdict, "yes", "{:?}", f[4]);
        assert!(f[0]
            .evidence
            .contains("smoothest metric1-object-spread 40.0°"));
        assert_eq!(f[5].verdict, "no", "no geodesic numbers: {:?}", f[5]);

        // The negative control: the same cells with metric 1's paths the roughest and its
        // regrasps the most successful turn findings 1 and 5 to no.
        let mut other = thesis.clone();
        other[1] = cell("shadow", METRIC1, 0.001, 90.0, 30);
        let f = findings(&other, &[]);
        assert_eq!(f[0].verdict, "no", "{:?}", f[0]);
        assert_eq!(f[4].verdict, "no", "{:?}", f[4]);
        // A collapsed metric-1 cell is left out of the comparison, whatever its smoothness.
        let mut collapsed = thesis.clone();
        collapsed[1].collapsed = Some(true);
        let f = findings(&collapsed, &[]);
        assert!(!f[0].evidence.contains("metric1"), "{:?}", f[0]);
    }

    #[test]
    fn the_geodesic_finding_follows_smoothness_and_successes() {
        let with = |model: &str, dz: usize, interp: f64, geo: f64, si: usize, sg: usize| {
            let mut r = cell("icub", model, 0.001, 50.0, si);
            r.cell.dz = dz;
            r.smoothness_mean.insert("interpolation".into(), interp);
            r.smoothness_mean.insert("geodesic".into(), geo);
            r.geodesic_simulation = Some(SimulationTally {
                pairs: 30,
                successes: sg,
                failures: BTreeMap::new(),
                outcomes: Vec::new(),
            });
            r
        };
        let good = vec![
            with("original", 2, 100.0, 90.0, 20, 21),
            with("original", 3, 95.0, 95.0, 18, 18),
            with(METRIC3, 2, 110.0, 99.0, 17, 19),
        ];
        let f = &findings(&good, &[])[5];
        assert_eq!(f.verdict, "yes", "{f:?}");
        assert!(
            f.evidence.contains(
                "icub original: smoother at 2 of 2 d_z, simulated successes 39/60 vs 38/60"
            ),
            "{f:?}"
        );
        // Negative controls: one d_z where the geodesic is rougher, or fewer successes.
        let mut rough = good.clone();
        rough[1] = with("original", 3, 95.0, 96.0, 18, 18);
        assert_eq!(findings(&rough, &[])[5].verdict, "partly");
        let mut worse = good.clone();
        worse[2] = with(METRIC3, 2, 110.0, 99.0, 17, 12);
        assert_eq!(findings(&worse, &[])[5].verdict, "partly");
    }

    #[test]
    fn the_kl_finding_needs_healthy_models() {
        let kl = |hand: &str, w: f64, mse: f64, collapsed: bool| {
            let mut r = cell(hand, METRIC3, w, 0.0, 0);
            r.reconstruction_mse_deg2 = Some(mse);
            r.collapsed = Some(collapsed);
            r
        };
        let healthy = vec![
            kl("icub", 10.0, 30.0, false),
            kl("icub", 15.0, 40.0, false),
            kl("shadow", 1.0, 20.0, false),
            kl("shadow", 5.0, 15.0, false),
        ];
        assert_eq!(findings(&[], &healthy)[3].verdict, "yes");
        // The same numbers from collapsed models do not count.
        let collapsed: Vec<CellResult> = healthy
            .iter()
            .map(|r| {
                let mut r = r.clone();
                r.collapsed = Some(true);
                r
            })
            .collect();
        assert_eq!(findings(&[], &collapsed)[3].verdict, "no");
    }
}
