//! Every pairwise Euclidean distance of a set of rows, as D_z's real-space side needs them.
//!
//! Each distance is √(Σ_k (a_k − b_k)²) in `f64`, summed in column order from 0, rounded to
//! `f32`: the operations nalgebra's `(row(i) - row(j)).norm()` makes, in its order, so the same
//! bits. The loops run over j for a fixed i and column k, so they vectorise (four pairs per
//! AVX2 instruction where the CPU has it) without changing any pair's own order of operations;
//! no multiply-add is fused (the reference does not fuse), and a square root is correctly
//! rounded in any width.

/// The distance of two rows, one pair at a time: the reference [`pair_distances`] keeps to.
pub fn pair_distance(a: &[f64], b: &[f64]) -> f32 {
    let mut sum = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        let t = x - y;
        sum += t * t;
    }
    sum.sqrt() as f32
}

/// The n × n distances (row-major) between the n rows of `rows` (row-major n × d).
pub fn pair_distances(rows: &[f64], n: usize, d: usize) -> Vec<f32> {
    assert_eq!(rows.len(), n * d, "pair_distances: {n} rows of {d}");
    // Column-major copy: for one column, every row's value side by side.
    let mut cols = vec![0.0f64; n * d];
    for i in 0..n {
        for k in 0..d {
            cols[k * n + i] = rows[i * d + k];
        }
    }
    let mut out = vec![0.0f32; n * n];
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected just above.
        unsafe { rows_avx2(&cols, n, d, &mut out) };
        return out;
    }
    rows_of(&cols, n, d, &mut out);
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rows_avx2(cols: &[f64], n: usize, d: usize, out: &mut [f32]) {
    rows_of(cols, n, d, out)
}

/// Every row's distances to every row, one output row at a time. Both halves are computed
/// (the same bits either way round: a − b and b − a square alike) so that the writes stay
/// sequential: mirroring the upper half instead wrote a column per row, a cache miss per
/// distance, and cost 5× the arithmetic it saved.
#[inline(always)]
fn rows_of(cols: &[f64], n: usize, d: usize, out: &mut [f32]) {
    let mut acc = vec![0.0f64; n];
    for (i, row) in out.chunks_exact_mut(n).enumerate() {
        acc.fill(0.0);
        for k in 0..d {
            let col = &cols[k * n..(k + 1) * n];
            let xi = col[i];
            for (a, x) in acc.iter_mut().zip(col) {
                let t = xi - x;
                *a += t * t;
            }
        }
        for (o, a) in row.iter_mut().zip(&acc) {
            *o = a.sqrt() as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the per-pair loop in the reference's order, on values with many digits,
    /// both halves of the matrix; and the portable loop gives the same bits as the AVX2 one.
    #[test]
    fn equals_the_per_pair_sum_bit_for_bit() {
        let (n, d) = (37, 9);
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let rows: Vec<f64> = (0..n * d)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state % 1_000_003) as f64 / 7.3 - 60.0
            })
            .collect();
        let got = pair_distances(&rows, n, d);
        for i in 0..n {
            for j in 0..n {
                let want = pair_distance(&rows[i * d..(i + 1) * d], &rows[j * d..(j + 1) * d]);
                assert_eq!(got[i * n + j].to_bits(), want.to_bits(), "({i}, {j})");
            }
        }
        let mut cols = vec![0.0; n * d];
        for i in 0..n {
            for k in 0..d {
                cols[k * n + i] = rows[i * d + k];
            }
        }
        let mut portable = vec![0.0f32; n * n];
        rows_of(&cols, n, d, &mut portable);
        assert_eq!(portable, got);
        // Control: not all alike, zero on the diagonal.
        assert!(got.iter().any(|v| *v > 10.0) && got[0] == 0.0 && got[n + 1] == 0.0);
    }
}
