//! Small statistics: summaries of a sample, Wilson score intervals and Fisher's exact test.

use serde::Serialize;

/// The Wilson score interval (95 %, z = 1.96) of `k` successes out of `n`, as shares.
pub fn wilson_interval(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

fn ln_factorial(n: usize) -> f64 {
    (1..=n).map(|k| (k as f64).ln()).sum()
}

/// Two-sided p-value of Fisher's exact test on the 2×2 table [[a, b], [c, d]]: the total
/// probability, with the margins fixed, of every table no more likely than the observed one.
pub fn fisher_exact_two_sided(a: usize, b: usize, c: usize, d: usize) -> f64 {
    let (row1, col1, n) = (a + b, a + c, a + b + c + d);
    let ln_p = |x: usize| {
        // P(a = x) = C(col1, x) C(n − col1, row1 − x) / C(n, row1)
        ln_factorial(col1) - ln_factorial(x) - ln_factorial(col1 - x) + ln_factorial(n - col1)
            - ln_factorial(row1 - x)
            - ln_factorial(n - col1 - (row1 - x))
            - (ln_factorial(n) - ln_factorial(row1) - ln_factorial(n - row1))
    };
    let lo = row1.saturating_sub(n - col1);
    let hi = row1.min(col1);
    let observed = ln_p(a);
    let total: f64 = (lo..=hi)
        .map(ln_p)
        .filter(|&l| l <= observed + 1e-7)
        .map(f64::exp)
        .sum();
    total.min(1.0)
}

/// Summary statistics of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Sample size.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Standard deviation (n − 1 in the denominator; 0 for one value).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// Statistics of `values`; `None` when empty.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let n = values.len();
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mean = values.iter().sum::<f64>() / n as f64;
        let median = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
        };
        let var = if n > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Some(Self {
            count: n,
            mean,
            median,
            std: var.sqrt(),
            min: sorted[0],
            max: sorted[n - 1],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_known_values() {
        // 29 of 30: (0.8333, 0.9941), computed independently in Python from the formula.
        let (lo, hi) = wilson_interval(29, 30);
        assert!(
            (lo - 0.8333).abs() < 1e-3 && (hi - 0.9941).abs() < 1e-3,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_interval(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-3, "{hi}");
    }

    #[test]
    fn fisher_known_values() {
        // The tea-tasting table [[3, 1], [1, 3]]: p = 0.4857 (two-sided).
        assert!((fisher_exact_two_sided(3, 1, 1, 3) - 0.485_714).abs() < 1e-5);
        // Thesis Table 5.1, metric 1 (23/30) against Original (29/30): 0.0523, summed
        // independently in Python with math.comb.
        assert!((fisher_exact_two_sided(23, 7, 29, 1) - 0.052_32).abs() < 1e-3);
        // Identical rows: p = 1.
        assert!((fisher_exact_two_sided(5, 5, 5, 5) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn stats_known_values() {
        let s = Stats::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).expect("stats");
        assert_eq!(
            (s.count, s.mean, s.median, s.min, s.max),
            (8, 5.0, 4.5, 2.0, 9.0)
        );
        // Sample variance: Σ(x − 5)² = 32, / 7.
        assert!((s.std - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(
            Stats::of(&[3.0]).map(|s| (s.median, s.std)),
            Some((3.0, 0.0))
        );
        assert_eq!(Stats::of(&[]), None);
    }
}
