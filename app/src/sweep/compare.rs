//! Pooled paired comparisons of a sweep's columns on its test pairs: every verdict the sweep
//! report and the study's findings give comes from here.
//!
//! One side of a comparison is a model column of one hand (at one KL weight) over the latent
//! sizes both sides have, every seed pooled; the other is another column on the same cells'
//! latent sizes, or a reference row. Each side is reduced to one number per test pair (the mean
//! over its cells, [`per_pair_mean`]), so the pair stays the unit of replication, never the
//! replay; the interval resamples the pairs and, for a side pooled over several cells, those
//! cells too ([`pooled_difference`]), so that two seeds that disagree widen it
//! ([`crate::eval::paired`]).

use super::plan::ModelSpec;
use super::references::ReferenceRow;
use super::results::{CellResult, PairSeries, SimulationTally};
use crate::eval::paired::{
    paired_difference, per_pair_mean, pooled_difference, Difference, Verdict,
};

/// The smallest difference in success rate that matters (a share of the pairs).
pub const SUCCESS_MARGIN: f64 = 0.10;

/// The smallest difference in smoothness that matters, as a share of the second side's mean.
pub const SMOOTHNESS_MARGIN: f64 = 0.10;

/// The seed of every comparison's bootstrap.
pub const BOOTSTRAP_SEED: u64 = 0;

/// Which replays a success comparison reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replayed {
    /// The decoded interpolation paths (Table 5.1).
    Interpolation,
    /// The decoded geodesic paths.
    Geodesic,
}

impl Replayed {
    /// The tally of this kind a cell holds.
    pub fn of(self, r: &CellResult) -> Option<&SimulationTally> {
        match self {
            Replayed::Interpolation => r.simulation.as_ref(),
            Replayed::Geodesic => r.geodesic_simulation.as_ref(),
        }
    }
}

/// Which per-pair smoothness figure a comparison reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Smoothness {
    /// Accumulated smoothness of on-target paths (the thesis' figure).
    OnTarget,
    /// Recorded start → path → recorded goal.
    EndToEnd,
    /// End-to-end over the pair's direct joint distance.
    PerDistance,
}

impl Smoothness {
    /// Every figure, in table order.
    pub const ALL: [Smoothness; 3] = [
        Smoothness::OnTarget,
        Smoothness::EndToEnd,
        Smoothness::PerDistance,
    ];

    /// The series of this figure.
    pub fn series(self, s: &PairSeries) -> &[Option<f64>] {
        match self {
            Smoothness::OnTarget => &s.on_target,
            Smoothness::EndToEnd => &s.end_to_end,
            Smoothness::PerDistance => &s.per_distance,
        }
    }

    /// Its name in tables.
    pub fn text(self) -> &'static str {
        match self {
            Smoothness::OnTarget => "on-target smoothness",
            Smoothness::EndToEnd => "end-to-end smoothness",
            Smoothness::PerDistance => "end-to-end ÷ distance",
        }
    }
}

/// One side of a comparison: a model column of a hand at a KL weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column<'a> {
    /// The hand.
    pub hand: &'a str,
    /// The model column.
    pub model: &'a ModelSpec,
    /// The KL weight (PCA cells match any).
    pub kl: f64,
}

impl Column<'_> {
    /// The column's finished cells at latent sizes `dzs` (all when empty).
    fn cells<'r>(&self, results: &'r [CellResult], dzs: &[usize]) -> Vec<&'r CellResult> {
        results
            .iter()
            .filter(|r| {
                r.error.is_none() && r.cell.hand == self.hand && &r.cell.model == self.model
            })
            .filter(|r| *self.model == ModelSpec::Pca || r.cell.kl == self.kl)
            .filter(|r| dzs.is_empty() || dzs.contains(&r.cell.dz))
            .collect()
    }
}

/// A paired comparison's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// first − second over the pairs both have, with its interval.
    pub difference: Difference,
    /// What the interval lets one say of the first against the second.
    pub verdict: Verdict,
    /// The margin the verdict read the interval against (the difference's unit).
    pub margin: f64,
    /// Cells pooled on each side (a reference row counts as one).
    pub cells: (usize, usize),
}

impl Comparison {
    fn new(d: Difference, higher_is_better: bool, margin: f64, cells: (usize, usize)) -> Self {
        Self {
            verdict: Verdict::of(&d, higher_is_better, margin),
            difference: d,
            margin,
            cells,
        }
    }

    /// "+3.0 (−1.0 to +7.0), better" with `scale` applied (100 for percentage points) and
    /// `unit` after the numbers.
    pub fn text(&self, scale: f64, unit: &str) -> String {
        let d = &self.difference;
        format!(
            "{:+.1}{unit} ({:+.1} to {:+.1}), {}",
            scale * d.mean,
            scale * d.lo,
            scale * d.hi,
            self.verdict.text()
        )
    }
}

/// Per cell of `cells` that replayed `kind`, its success (0/1) per test pair.
fn success_repeats(cells: &[&CellResult], kind: Replayed) -> Vec<Vec<Option<f64>>> {
    cells
        .iter()
        .filter_map(|r| kind.of(r))
        .filter(|t| !t.outcomes.is_empty())
        .map(|t| {
            t.outcomes
                .iter()
                .map(|&s| Some(f64::from(u8::from(s))))
                .collect()
        })
        .collect()
}

/// Per test pair, the share of `cells` whose replays of `kind` succeeded.
fn success_per_pair(cells: &[&CellResult], kind: Replayed) -> Vec<Option<f64>> {
    per_pair_mean(&success_repeats(cells, kind))
}

/// [`pooled_difference`] of two sides' repeats, when they cover the same pairs.
fn pooled(first: &[Vec<Option<f64>>], second: &[Vec<Option<f64>>]) -> Option<Difference> {
    if per_pair_mean(first).len() != per_pair_mean(second).len() {
        return None;
    }
    pooled_difference(first, second, BOOTSTRAP_SEED)
}

/// Success of `first` against `second` (both replaying `kind`) on their shared latent sizes.
pub fn success_between(
    results: &[CellResult],
    first: Column<'_>,
    second: Column<'_>,
    kind: Replayed,
) -> Option<Comparison> {
    success_across((results, first), (results, second), kind)
}

/// [`success_between`] with each side read from its own results (two sweeps on the same test
/// pairs).
pub fn success_across(
    (first_results, first): (&[CellResult], Column<'_>),
    (second_results, second): (&[CellResult], Column<'_>),
    kind: Replayed,
) -> Option<Comparison> {
    let dzs = shared_dzs((first_results, first), (second_results, second));
    let (a, b) = (
        first.cells(first_results, &dzs),
        second.cells(second_results, &dzs),
    );
    let d = pooled(&success_repeats(&a, kind), &success_repeats(&b, kind))?;
    Some(Comparison::new(d, true, SUCCESS_MARGIN, (a.len(), b.len())))
}

/// The latent sizes both sides have cells at.
fn shared_dzs(
    (first_results, first): (&[CellResult], Column<'_>),
    (second_results, second): (&[CellResult], Column<'_>),
) -> Vec<usize> {
    let mine: Vec<usize> = first
        .cells(first_results, &[])
        .iter()
        .map(|r| r.cell.dz)
        .collect();
    let mut dzs: Vec<usize> = second
        .cells(second_results, &[])
        .iter()
        .map(|r| r.cell.dz)
        .filter(|d| mine.contains(d))
        .collect();
    dzs.sort_unstable();
    dzs.dedup();
    dzs
}

/// One column's replays of `first` against its own replays of `second` (the geodesic's
/// against interpolation's), per pair over its cells (the same cells on both sides, so the
/// pairs alone are resampled: a seed's spread is on both sides of each difference).
pub fn success_of_replays(
    results: &[CellResult],
    column: Column<'_>,
    first: Replayed,
    second: Replayed,
) -> Option<Comparison> {
    let cells = column.cells(results, &[]);
    let (pa, pb) = (
        success_per_pair(&cells, first),
        success_per_pair(&cells, second),
    );
    if pa.len() != pb.len() {
        return None;
    }
    let d = paired_difference(&pa, &pb, BOOTSTRAP_SEED)?;
    Some(Comparison::new(
        d,
        true,
        SUCCESS_MARGIN,
        (cells.len(), cells.len()),
    ))
}

/// Success of `first` (replaying `kind`) against a reference row on the same pairs.
pub fn success_against_reference(
    results: &[CellResult],
    first: Column<'_>,
    reference: &ReferenceRow,
    kind: Replayed,
) -> Option<Comparison> {
    let a = first.cells(results, &[]);
    let pb: Vec<Option<f64>> = reference
        .tally
        .outcomes
        .iter()
        .map(|&s| Some(f64::from(u8::from(s))))
        .collect();
    let d = pooled(&success_repeats(&a, kind), &[pb])?;
    Some(Comparison::new(d, true, SUCCESS_MARGIN, (a.len(), 1)))
}

/// Per cell of `cells`, `figure` of algorithm `alg` per test pair.
fn smoothness_repeats(
    cells: &[&CellResult],
    alg: &str,
    figure: Smoothness,
) -> Vec<Vec<Option<f64>>> {
    cells
        .iter()
        .filter_map(|r| r.per_pair.get(alg))
        .map(|s| figure.series(s).to_vec())
        .collect()
}

/// Smoothness (`figure` of algorithm `alg`, lower is better) of `first` against `second`
/// on their shared latent sizes, over the pairs both reach; the margin is
/// [`SMOOTHNESS_MARGIN`] of the second's mean on those pairs.
pub fn smoothness_between(
    results: &[CellResult],
    (first, first_alg): (Column<'_>, &str),
    (second, second_alg): (Column<'_>, &str),
    figure: Smoothness,
) -> Option<Comparison> {
    smoothness_across(
        (results, first, first_alg),
        (results, second, second_alg),
        figure,
    )
}

/// [`smoothness_between`] with each side read from its own results.
pub fn smoothness_across(
    (first_results, first, first_alg): (&[CellResult], Column<'_>, &str),
    (second_results, second, second_alg): (&[CellResult], Column<'_>, &str),
    figure: Smoothness,
) -> Option<Comparison> {
    let dzs = shared_dzs((first_results, first), (second_results, second));
    let (a, b) = (
        first.cells(first_results, &dzs),
        second.cells(second_results, &dzs),
    );
    let pa = smoothness_repeats(&a, first_alg, figure);
    let pb = smoothness_repeats(&b, second_alg, figure);
    // Two algorithms of one column are the same cells on both sides: their seed's spread is in
    // both sides of each difference, so the pairs alone are resampled (as for
    // [`success_of_replays`]); resampling each side's cells apart would treat them as
    // independent models.
    if first == second && std::ptr::eq(first_results, second_results) {
        return lower_is_better(
            &[per_pair_mean(&pa)],
            &[per_pair_mean(&pb)],
            (a.len(), b.len()),
        );
    }
    lower_is_better(&pa, &pb, (a.len(), b.len()))
}

/// first − second of per-unit values where lower is better (each side's repeats averaged per
/// unit, [`pooled_difference`]), over the units both have; the margin is
/// [`SMOOTHNESS_MARGIN`] of the second's mean on those units. `None` when the two do not cover
/// the same units or share none.
fn lower_is_better(
    first: &[Vec<Option<f64>>],
    second: &[Vec<Option<f64>>],
    cells: (usize, usize),
) -> Option<Comparison> {
    let (pa, pb) = (per_pair_mean(first), per_pair_mean(second));
    let shared: Vec<f64> = pa.iter().zip(&pb).filter_map(|(x, y)| x.and(*y)).collect();
    let d = pooled(first, second)?;
    let margin = SMOOTHNESS_MARGIN * shared.iter().sum::<f64>() / shared.len().max(1) as f64;
    Some(Comparison::new(d, false, margin, cells))
}

/// Held-out reconstruction (degrees² per held-out grasp, lower is better) of `first` against
/// `second` on their shared latent sizes: each side pooled per grasp over its cells, a
/// bootstrap interval over the held-out grasps (the unit here), the margin
/// [`SMOOTHNESS_MARGIN`] of the second's mean.
pub fn held_out_reconstruction_across(
    (first_results, first): (&[CellResult], Column<'_>),
    (second_results, second): (&[CellResult], Column<'_>),
) -> Option<Comparison> {
    let dzs = shared_dzs((first_results, first), (second_results, second));
    let (a, b) = (
        first.cells(first_results, &dzs),
        second.cells(second_results, &dzs),
    );
    let per_grasp = |cells: &[&CellResult]| {
        cells
            .iter()
            .filter(|r| !r.held_out_errors_deg2.is_empty())
            .map(|r| r.held_out_errors_deg2.iter().map(|&e| Some(e)).collect())
            .collect::<Vec<_>>()
    };
    let (pa, pb) = (per_grasp(&a), per_grasp(&b));
    lower_is_better(&pa, &pb, (a.len(), b.len()))
}

/// The generalisation gap (held-out − training reconstruction MSE, degrees²) of a column's
/// cells: its mean with a bootstrap interval over the cells (latent sizes and seeds), and the
/// verdict of "held-out is worse" read against `margin_deg2`.
pub fn generalisation_gap(
    results: &[CellResult],
    column: Column<'_>,
    margin_deg2: f64,
) -> Option<Comparison> {
    let cells = column.cells(results, &[]);
    let splits: Vec<_> = cells
        .iter()
        .filter_map(|r| r.split_reconstruction_mse_deg2)
        .collect();
    let held: Vec<Option<f64>> = splits.iter().map(|s| Some(s.held_out)).collect();
    let trained: Vec<Option<f64>> = splits.iter().map(|s| Some(s.training)).collect();
    let d = paired_difference(&held, &trained, BOOTSTRAP_SEED)?;
    Some(Comparison::new(
        d,
        false,
        margin_deg2,
        (splits.len(), splits.len()),
    ))
}

/// Reconstruction MSE (degrees², lower is better) of `first` against `second`, paired by
/// cell (the same latent size and seed), with a bootstrap interval over those cells; the
/// margin is [`SMOOTHNESS_MARGIN`] of the second's mean.
pub fn reconstruction_between(
    results: &[CellResult],
    first: Column<'_>,
    second: Column<'_>,
) -> Option<Comparison> {
    let a = first.cells(results, &[]);
    let b = second.cells(results, &[]);
    let mut pa = Vec::new();
    let mut pb = Vec::new();
    for x in &a {
        if let Some(y) = b
            .iter()
            .find(|y| y.cell.dz == x.cell.dz && y.cell.seed == x.cell.seed)
        {
            pa.push(x.reconstruction_mse_deg2);
            pb.push(y.reconstruction_mse_deg2);
        }
    }
    let cells = (pa.len(), pb.len());
    lower_is_better(&[pa], &[pb], cells)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Cell;

    fn cell(model: &str, dz: usize, seed: u64, outcomes: &[bool]) -> CellResult {
        let mut r = CellResult::empty(Cell {
            hand: "icub".into(),
            model: ModelSpec::parse(model),
            dz,
            kl: 0.001,
            seed,
        });
        r.simulation = Some(SimulationTally {
            pairs: outcomes.len(),
            successes: outcomes.iter().filter(|s| **s).count(),
            outcomes: outcomes.to_vec(),
            ..Default::default()
        });
        r
    }

    fn column(model: &ModelSpec) -> Column<'_> {
        Column {
            hand: "icub",
            model,
            kl: 0.001,
        }
    }

    /// Pooling averages each pair over the cells first: two seeds that disagree on a pair
    /// count it as half a success, and n is the number of pairs.
    #[test]
    fn cells_are_pooled_per_pair_before_the_bootstrap() {
        let a = [true, true, false, false];
        let b = [true, false, false, false];
        let results = vec![
            cell("original", 3, 0, &a),
            cell("original", 3, 1, &b),
            cell("metric3-nearest-neighbour", 3, 0, &[false; 4]),
        ];
        let (o, m) = (
            ModelSpec::parse("original"),
            ModelSpec::parse("metric3-nearest-neighbour"),
        );
        let c = success_between(&results, column(&o), column(&m), Replayed::Interpolation)
            .expect("shared pairs");
        assert_eq!(c.difference.n, 4);
        // Per pair: 1, 0.5, 0, 0 against 0: mean 0.375.
        assert!((c.difference.mean - 0.375).abs() < 1e-12);
        assert_eq!(c.cells, (2, 1));
        // Cells at a latent size the other column lacks are left out.
        let mut more = results.clone();
        more.push(cell("original", 5, 0, &[false; 4]));
        let c2 = success_between(&more, column(&o), column(&m), Replayed::Interpolation)
            .expect("shared pairs");
        assert_eq!(c2.difference.mean, c.difference.mean);
    }

    /// Two seeds far apart (smoothness 0 and 100 on every pair) whose two algorithms agree on
    /// every pair: within the column the difference is 0 with the interval [0, 0] (the same
    /// cells on both sides, the pairs alone resampled); against another column whose one cell
    /// sits at 50, the seeds' spread is resampled and the interval is wide (control).
    #[test]
    fn one_column_against_itself_resamples_the_pairs_and_two_columns_their_cells_too() {
        let with_smoothness = |model: &str, seed: u64, v: f64| {
            let mut r = cell(model, 3, seed, &[false; 40]);
            for alg in ["interpolation", "a-star"] {
                let series = vec![Some(v); 40];
                r.per_pair.insert(
                    alg.into(),
                    PairSeries {
                        on_target: series.clone(),
                        end_to_end: series.clone(),
                        per_distance: series,
                    },
                );
            }
            r
        };
        let results = vec![
            with_smoothness("original", 0, 0.0),
            with_smoothness("original", 1, 100.0),
            with_smoothness("pca", 0, 50.0),
        ];
        let (o, p) = (ModelSpec::parse("original"), ModelSpec::parse("pca"));
        let within = smoothness_between(
            &results,
            (column(&o), "interpolation"),
            (column(&o), "a-star"),
            Smoothness::OnTarget,
        )
        .expect("pairs");
        let d = within.difference;
        assert_eq!((d.mean, d.lo, d.hi), (0.0, 0.0, 0.0), "{d:?}");
        let across = smoothness_between(
            &results,
            (column(&o), "interpolation"),
            (column(&p), "interpolation"),
            Smoothness::OnTarget,
        )
        .expect("pairs");
        let d = across.difference;
        assert_eq!(d.mean, 0.0);
        assert_eq!((d.lo, d.hi), (-50.0, 50.0), "{d:?}");
    }

    /// A column that wins on every pair is better; one that agrees everywhere shows no
    /// detectable difference only once the pairs are many enough to bound the interval.
    #[test]
    fn verdicts_follow_the_interval() {
        let n = 100;
        let all: Vec<bool> = vec![true; n];
        let half: Vec<bool> = (0..n).map(|i| i % 2 == 0).collect();
        let results = vec![
            cell("original", 3, 0, &all),
            cell("metric3-nearest-neighbour", 3, 0, &half),
        ];
        let (o, m) = (
            ModelSpec::parse("original"),
            ModelSpec::parse("metric3-nearest-neighbour"),
        );
        let better = success_between(&results, column(&o), column(&m), Replayed::Interpolation)
            .expect("pairs");
        assert_eq!(better.verdict, Verdict::Better);
        let worse = success_between(&results, column(&m), column(&o), Replayed::Interpolation)
            .expect("pairs");
        assert_eq!(worse.verdict, Verdict::Worse);
        let same = vec![
            cell("original", 3, 0, &half),
            cell("metric3-nearest-neighbour", 3, 0, &half),
        ];
        let none =
            success_between(&same, column(&o), column(&m), Replayed::Interpolation).expect("pairs");
        assert_eq!(none.verdict, Verdict::NoDetectableDifference);
        // Negative control: 6 pairs with 2 discordant each way cannot bound the interval.
        let x = [true, true, false, false, true, false];
        let y = [false, false, true, true, true, false];
        let few = vec![
            cell("original", 3, 0, &x),
            cell("metric3-nearest-neighbour", 3, 0, &y),
        ];
        let unsure =
            success_between(&few, column(&o), column(&m), Replayed::Interpolation).expect("pairs");
        assert_eq!(unsure.verdict, Verdict::Inconclusive);
    }
}
