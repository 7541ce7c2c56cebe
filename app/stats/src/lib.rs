//! Synergy Workbench's paired statistics (the app's `synergy::eval::paired`).
//!
//! Paired statistics: two models (or a model and a reference row) measured on the *same*
//! pairs, compared pair by pair. The pair is the unit of replication: repeats that share a pair
//! (seeds, latent sizes) are averaged per pair before anything is resampled, so n is the
//! number of pairs, never the number of replays.
//!
//! - successes: the exact McNemar test on the discordant pairs ([`mcnemar_exact`]);
//! - any per-pair number (success as 0/1, smoothness): the mean paired difference with a
//!   seeded percentile-bootstrap 95 % interval over pairs ([`paired_difference`]);
//! - sides pooled over several repeats (a model column's seeds and latent sizes): the same
//!   mean, with a two-stage bootstrap that resamples each side's repeats as well as the pairs
//!   ([`pooled_difference`]), so the interval holds the spread between seeds, not only between
//!   pairs;
//! - a [`Verdict`] read off that interval against a stated margin.

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// Bootstrap resamples behind every interval.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;

/// Two-sided exact McNemar p-value for `b` pairs where only the first succeeded and `c` where
/// only the second did: the binomial test of min(b, c) in b + c fair coin flips, doubled
/// (capped at 1); 1 when no pair is discordant.
pub fn mcnemar_exact(b: usize, c: usize) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    let k = b.min(c);
    // Σ_{i ≤ k} C(n, i) / 2^n, in logs so that n in the thousands stays finite.
    let ln_choose = |i: usize| ln_factorial(n) - ln_factorial(i) - ln_factorial(n - i);
    let tail: f64 = (0..=k)
        .map(|i| (ln_choose(i) - n as f64 * std::f64::consts::LN_2).exp())
        .sum();
    (2.0 * tail).min(1.0)
}

fn ln_factorial(n: usize) -> f64 {
    (2..=n).map(|k| (k as f64).ln()).sum()
}

/// The mean of per-pair differences and its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    /// Pairs compared.
    pub n: usize,
    /// Mean of first − second over the pairs.
    pub mean: f64,
    /// 2.5th percentile of the bootstrap means.
    pub lo: f64,
    /// 97.5th percentile of the bootstrap means.
    pub hi: f64,
}

/// Mean of `first[i] − second[i]` over the pairs where both are present, with a percentile
/// bootstrap interval over those pairs (`seed` seeds the resampling); `None` without a pair.
pub fn paired_difference(
    first: &[Option<f64>],
    second: &[Option<f64>],
    seed: u64,
) -> Option<Difference> {
    let d: Vec<f64> = first
        .iter()
        .zip(second)
        .filter_map(|(a, b)| Some((*a)? - (*b)?))
        .collect();
    if d.is_empty() {
        return None;
    }
    let n = d.len();
    let mean = d.iter().sum::<f64>() / n as f64;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| (0..n).map(|_| d[rng.gen_range(0..n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (means.len() - 1) as f64).round() as usize).min(means.len() - 1)];
    Some(Difference {
        n,
        mean,
        lo: at(0.025),
        hi: at(0.975),
    })
}

/// [`paired_difference`] of two sides each measured by several repeats on the same pairs
/// (`first[r][i]`: repeat r's value on pair i; cells of one model column at its seeds and
/// latent sizes): the mean of the per-pair differences of the per-pair means
/// ([`per_pair_mean`]), with a two-stage percentile bootstrap: each resample draws each side's
/// repeats with replacement, averages them per pair, then draws the pairs both have with
/// replacement. Two seeds of one model can differ on many pairs at once (a decoder that lands
/// nearer a neighbour grasp than the goal does so for a seed, not for a pair), and resampling
/// the pairs alone would read that spread as certainty. With at most one repeat per side it is
/// [`paired_difference`] of the two, bit for bit.
pub fn pooled_difference(
    first: &[Vec<Option<f64>>],
    second: &[Vec<Option<f64>>],
    seed: u64,
) -> Option<Difference> {
    let whole = paired_difference(&per_pair_mean(first), &per_pair_mean(second), seed)?;
    if first.len() <= 1 && second.len() <= 1 {
        return Some(whole);
    }
    let n = per_pair_mean(first).len().max(per_pair_mean(second).len());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // Per pair, the sum and count of the drawn repeats' values (buffers reused: 10 000
    // resamples).
    let draw =
        |side: &[Vec<Option<f64>>], rng: &mut rand_chacha::ChaCha8Rng, at: &mut [(f64, u32)]| {
            at.fill((0.0, 0));
            for _ in 0..side.len() {
                for (slot, v) in at.iter_mut().zip(&side[rng.gen_range(0..side.len())]) {
                    if let Some(v) = v {
                        *slot = (slot.0 + v, slot.1 + 1);
                    }
                }
            }
        };
    let (mut a, mut b) = (vec![(0.0, 0); n], vec![(0.0, 0); n]);
    let mut d = Vec::with_capacity(n);
    let mut means = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
    while means.len() < BOOTSTRAP_RESAMPLES {
        draw(first, &mut rng, &mut a);
        draw(second, &mut rng, &mut b);
        d.clear();
        d.extend(
            a.iter()
                .zip(&b)
                .filter(|(x, y)| x.1 > 0 && y.1 > 0)
                .map(|(x, y)| x.0 / f64::from(x.1) - y.0 / f64::from(y.1)),
        );
        // A resample of repeats that share no pair says nothing; draw again.
        if d.is_empty() {
            continue;
        }
        let k = d.len();
        means.push((0..k).map(|_| d[rng.gen_range(0..k)]).sum::<f64>() / k as f64);
    }
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (means.len() - 1) as f64).round() as usize).min(means.len() - 1)];
    Some(Difference {
        lo: at(0.025),
        hi: at(0.975),
        ..whole
    })
}

/// Per pair, the mean over repeats (`repeats[r][i]`: repeat r's value on pair i; a missing
/// value is left out of that pair's mean, a pair missing everywhere stays missing).
pub fn per_pair_mean(repeats: &[Vec<Option<f64>>]) -> Vec<Option<f64>> {
    let n = repeats.iter().map(Vec::len).max().unwrap_or(0);
    (0..n)
        .map(|i| {
            let v: Vec<f64> = repeats
                .iter()
                .filter_map(|r| r.get(i).copied().flatten())
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect()
}

/// What a paired comparison lets one say of the first against the second.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The interval excludes 0 on the good side (and reaches past the margin).
    Better,
    /// The interval excludes 0 on the bad side (and reaches past the margin).
    Worse,
    /// The whole interval lies within ± the margin: any difference there is is smaller than
    /// what matters (even when the interval excludes 0: two seeds of one model differ a
    /// little, measurably, on many pairs).
    NoDetectableDifference,
    /// The interval holds 0 but reaches past the margin: too few pairs to tell.
    Inconclusive,
}

impl Verdict {
    /// The verdict on `d` when higher is better (`higher_is_better`) or lower is, with
    /// `margin` the smallest difference that matters (in the difference's unit): equivalence
    /// first (the interval within ± the margin), then a difference (the interval excludes 0),
    /// else inconclusive.
    pub fn of(d: &Difference, higher_is_better: bool, margin: f64) -> Self {
        let good = |x: f64| if higher_is_better { x > 0.0 } else { x < 0.0 };
        if d.lo >= -margin && d.hi <= margin {
            Verdict::NoDetectableDifference
        } else if d.lo > 0.0 || d.hi < 0.0 {
            if good(d.mean) {
                Verdict::Better
            } else {
                Verdict::Worse
            }
        } else {
            Verdict::Inconclusive
        }
    }

    /// The words tables use.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Better => "better",
            Verdict::Worse => "worse",
            Verdict::NoDetectableDifference => "no detectable difference",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

/// Successes as 0/1 per pair (`None` where the pair was not replayed).
pub fn as_numbers(outcomes: &[Option<bool>]) -> Vec<Option<f64>> {
    outcomes
        .iter()
        .map(|o| o.map(|s| if s { 1.0 } else { 0.0 }))
        .collect()
}

/// The discordant counts of two outcome lists over the pairs both have: (first only, second
/// only).
pub fn discordant(first: &[Option<bool>], second: &[Option<bool>]) -> (usize, usize) {
    first
        .iter()
        .zip(second)
        .fold((0, 0), |(b, c), (x, y)| match (x, y) {
            (Some(true), Some(false)) => (b + 1, c),
            (Some(false), Some(true)) => (b, c + 1),
            _ => (b, c),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-built paired table of 12 pairs: the first succeeds alone on 5, the second alone
    /// on 1, both on 4, neither on 2.
    fn table() -> (Vec<Option<bool>>, Vec<Option<bool>>) {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (x, y, k) in [
            (true, false, 5),
            (false, true, 1),
            (true, true, 4),
            (false, false, 2),
        ] {
            for _ in 0..k {
                a.push(Some(x));
                b.push(Some(y));
            }
        }
        (a, b)
    }

    #[test]
    fn mcnemar_matches_the_binomial_sum() {
        let (a, b) = table();
        assert_eq!(discordant(&a, &b), (5, 1));
        // 2 · (C(6,0) + C(6,1)) / 2^6 = 2 · 7 / 64.
        assert!((mcnemar_exact(5, 1) - 14.0 / 64.0).abs() < 1e-12);
        // 2 · (1 + 12 + 66) / 4096, summed by hand.
        assert!((mcnemar_exact(10, 2) - 158.0 / 4096.0).abs() < 1e-12);
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        assert_eq!(mcnemar_exact(3, 3), 1.0);
        // Symmetric, and finite for thousands of pairs.
        assert_eq!(mcnemar_exact(2, 10), mcnemar_exact(10, 2));
        assert!(mcnemar_exact(2000, 1000) < 1e-20);
    }

    /// The bootstrap interval of 4 pairs against the exact bootstrap distribution, enumerated:
    /// all 4^4 resamples are equally likely.
    #[test]
    fn the_bootstrap_interval_matches_the_enumerated_distribution() {
        let first = [Some(3.0), Some(1.0), Some(4.0), Some(1.0)];
        let second = [Some(1.0), Some(1.0), Some(1.0), Some(2.0)];
        let d = [2.0, 0.0, 3.0, -1.0];
        let mut exact: Vec<f64> = Vec::new();
        for i in 0..256usize {
            let idx = [i % 4, (i / 4) % 4, (i / 16) % 4, i / 64];
            exact.push(idx.iter().map(|&k| d[k]).sum::<f64>() / 4.0);
        }
        exact.sort_by(f64::total_cmp);
        // The exact 2.5 % and 97.5 % points: the 7th and 250th of 256 sorted means.
        let (lo, hi) = (exact[6], exact[249]);
        let got = paired_difference(&first, &second, 7).expect("pairs");
        assert_eq!(got.n, 4);
        assert!((got.mean - 1.0).abs() < 1e-12);
        assert!((got.lo - lo).abs() <= 0.25 + 1e-12, "{} vs {lo}", got.lo);
        assert!((got.hi - hi).abs() <= 0.25 + 1e-12, "{} vs {hi}", got.hi);
        // Seeded: the same seed, the same interval.
        assert_eq!(paired_difference(&first, &second, 7), Some(got));
        // Pairs missing on either side are left out.
        let some = paired_difference(&[Some(1.0), None], &[Some(0.0), Some(5.0)], 1).expect("one");
        assert_eq!((some.n, some.mean), (1, 1.0));
        assert_eq!(paired_difference(&[None], &[Some(1.0)], 1), None);
    }

    #[test]
    fn verdicts_follow_the_interval_and_the_margin() {
        let d = |mean, lo, hi| Difference {
            n: 30,
            mean,
            lo,
            hi,
        };
        assert_eq!(Verdict::of(&d(0.2, 0.05, 0.35), true, 0.1), Verdict::Better);
        assert_eq!(Verdict::of(&d(0.2, 0.05, 0.35), false, 0.1), Verdict::Worse);
        assert_eq!(
            Verdict::of(&d(-5.0, -8.0, -2.0), false, 1.0),
            Verdict::Better
        );
        assert_eq!(
            Verdict::of(&d(0.01, -0.05, 0.06), true, 0.1),
            Verdict::NoDetectableDifference
        );
        assert_eq!(
            Verdict::of(&d(0.05, -0.2, 0.3), true, 0.1),
            Verdict::Inconclusive
        );
        // A difference the interval shows but smaller than the margin is none that matters
        // (equivalence comes first); one past the margin on one end is a difference.
        assert_eq!(
            Verdict::of(&d(-0.05, -0.09, -0.01), true, 0.1),
            Verdict::NoDetectableDifference
        );
        assert_eq!(
            Verdict::of(&d(-0.06, -0.11, -0.01), true, 0.1),
            Verdict::Worse
        );
        // The hand-built table: 5 against 1 discordant of 12 pairs is +1/3 on average, but its
        // interval reaches 0 (as McNemar's p = 0.22 says): too few pairs to tell. The same
        // table four times over (20 against 4 of 48) is better, with p = 0.0015.
        let (a, b) = table();
        let diff = paired_difference(&as_numbers(&a), &as_numbers(&b), 3).expect("pairs");
        assert!((diff.mean - 4.0 / 12.0).abs() < 1e-12);
        assert!(diff.lo <= 0.0 && diff.hi > 0.1, "{diff:?}");
        assert_eq!(Verdict::of(&diff, true, 0.1), Verdict::Inconclusive);
        let (a4, b4) = (a.repeat(4), b.repeat(4));
        let diff = paired_difference(&as_numbers(&a4), &as_numbers(&b4), 3).expect("pairs");
        assert!(diff.lo > 0.0, "{diff:?}");
        assert_eq!(Verdict::of(&diff, true, 0.1), Verdict::Better);
        let (only_a, only_b) = discordant(&a4, &b4);
        // 2 · Σ_{i ≤ 4} C(24, i) / 2^24 = 2 · 12951 / 16777216.
        assert!((mcnemar_exact(only_a, only_b) - 2.0 * 12951.0 / 16_777_216.0).abs() < 1e-12);
    }

    /// Two repeats of the first side that disagree on every pair (all 1, all 0) against one
    /// repeat of 0.5: per pair the means agree (Δ 0), and a bootstrap over pairs alone says
    /// [0, 0]. Resampling the repeats too gives, exactly, Δ +0.5 when both draws are the
    /// first repeat (¼), −0.5 when both are the second (¼), 0 otherwise (the pairs no longer
    /// matter: every pair's difference is alike within a resample), so the 2.5 % and 97.5 %
    /// points are −0.5 and +0.5. One repeat a side is the pairs' bootstrap bit for bit.
    #[test]
    fn pooled_sides_resample_their_repeats_as_well_as_the_pairs() {
        let ones = vec![Some(1.0); 40];
        let zeros = vec![Some(0.0); 40];
        let half = vec![vec![Some(0.5); 40]];
        let seeds = vec![ones.clone(), zeros.clone()];
        let pairs_only = paired_difference(&per_pair_mean(&seeds), &half[0], 5).expect("pairs");
        assert_eq!(
            (pairs_only.mean, pairs_only.lo, pairs_only.hi),
            (0.0, 0.0, 0.0)
        );
        let pooled = pooled_difference(&seeds, &half, 5).expect("pairs");
        assert_eq!((pooled.n, pooled.mean), (40, 0.0));
        assert_eq!((pooled.lo, pooled.hi), (-0.5, 0.5), "{pooled:?}");
        // Negative control: repeats that agree leave the interval as narrow as the pairs'.
        let alike = pooled_difference(&[ones.clone(), ones.clone()], &half, 5).expect("pairs");
        assert_eq!((alike.lo, alike.hi), (0.5, 0.5));
        // One repeat a side: exactly the pairs' bootstrap.
        let mixed: Vec<Option<f64>> = (0..40).map(|i| Some(f64::from(i % 3 == 0))).collect();
        assert_eq!(
            pooled_difference(std::slice::from_ref(&mixed), &half, 9),
            paired_difference(&mixed, &half[0], 9)
        );
        // Seeded.
        assert_eq!(pooled_difference(&seeds, &half, 5), Some(pooled));
    }

    #[test]
    fn repeats_are_averaged_per_pair_before_resampling() {
        let r = vec![
            vec![Some(1.0), Some(0.0), None],
            vec![Some(0.0), Some(0.0), None],
        ];
        assert_eq!(per_pair_mean(&r), vec![Some(0.5), Some(0.0), None]);
    }
}
