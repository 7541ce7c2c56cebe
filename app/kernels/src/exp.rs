//! `exp` over a slice of `f32`, with the values of the C library's `expf`, vectorised.
//!
//! dfdx's sigmoid calls the C library's scalar `expf` once per element; on this workbench's
//! machines that is glibc's `__expf_fma` (selected at load time on CPUs with FMA), and the
//! call is a quarter of a plain epoch. Its algorithm (glibc `sysdeps/ieee754/flt-32/e_expf.c`,
//! from Arm's optimized-routines) is a table of 32 values of 2^(i/32) and a cubic in double
//! precision; as compiled for FMA it fuses five of its operations. Written here with the same
//! table, constants and fused operations, it vectorises (four doubles per AVX2 instruction) and
//! gives the same `f32` for every input in its main range; inputs outside it (|x| ≥ 88,
//! infinities, NaN) still go to the library.
//!
//! Whether this machine's `expf` is that function is checked, not assumed: before first use
//! the vector path is compared with the library on a sweep of inputs across the main range
//! (and needs AVX2 and FMA); on any difference every call goes to the library instead.

use std::sync::OnceLock;

use num_traits::Float;

/// 2^(i/32) as f64 bits, less i << 47: glibc's `__exp2f_data.tab`.
const TABLE: [u64; 32] = [
    0x3ff0000000000000,
    0x3fefd9b0d3158574,
    0x3fefb5586cf9890f,
    0x3fef9301d0125b51,
    0x3fef72b83c7d517b,
    0x3fef54873168b9aa,
    0x3fef387a6e756238,
    0x3fef1e9df51fdee1,
    0x3fef06fe0a31b715,
    0x3feef1a7373aa9cb,
    0x3feedea64c123422,
    0x3feece086061892d,
    0x3feebfdad5362a27,
    0x3feeb42b569d4f82,
    0x3feeab07dd485429,
    0x3feea47eb03a5585,
    0x3feea09e667f3bcd,
    0x3fee9f75e8ec5f74,
    0x3feea11473eb0187,
    0x3feea589994cce13,
    0x3feeace5422aa0db,
    0x3feeb737b0cdc5e5,
    0x3feec49182a3f090,
    0x3feed503b23e255d,
    0x3feee89f995ad3ad,
    0x3feeff76f2fb5e47,
    0x3fef199bdd85529c,
    0x3fef3720dcef9069,
    0x3fef5818dcfba487,
    0x3fef7c97337b9b5f,
    0x3fefa4afa2a490da,
    0x3fefd0765b6e4540,
];
/// 32 / ln 2.
const INV_LN2_N: f64 = 46.16624130844683;
/// 1.5 · 2^52: adding it rounds to an integer held in the low bits.
const SHIFT: f64 = 6755399441055744.0;
/// The cubic's coefficients, scaled by 32^-3, 32^-2, 32^-1.
const C0: f64 = 1.6938359250920212e-06;
const C1: f64 = 0.00023459809789509004;
const C2: f64 = 0.021660849396613134;

/// Whether `x` is outside the main range (|x| ≥ 88, or not finite): `expf`'s special cases.
#[inline(always)]
fn special(x: f32) -> bool {
    (x.to_bits() >> 20) & 0x7ff > 0x42a
}

/// The main-range computation of `__expf_fma`, operation for operation (meaningless for a
/// [`special`] input, which the callers send to the library).
#[inline(always)]
fn main_range(x: f32) -> f32 {
    main_range_with(&TABLE, x)
}

/// [`main_range`] with a given table (the tests' negative control changes an entry).
#[inline(always)]
fn main_range_with(table: &[u64; 32], x: f32) -> f32 {
    let xd = f64::from(x);
    let kd = INV_LN2_N.mul_add(xd, SHIFT);
    let ki = kd.to_bits();
    let kd = kd - SHIFT;
    let r = INV_LN2_N.mul_add(xd, -kd);
    let s = f64::from_bits(table[(ki & 31) as usize].wrapping_add(ki << 47));
    let z = r.mul_add(C0, C1);
    let r2 = r * r;
    let y = r.mul_add(C2, 1.0);
    (z.mul_add(r2, y) * s) as f32
}

/// `out[k] = exp(x[k])` for every k, as the library's `expf` gives it.
pub(crate) fn exp_into(x: &[f32], out: &mut [f32]) {
    assert_eq!(x.len(), out.len(), "exp: lengths differ");
    #[cfg(target_arch = "x86_64")]
    if vector_path_agrees() {
        // SAFETY: `vector_path_agrees` is true only where AVX2 and FMA were detected.
        unsafe { exp_avx2(x, out) };
        return;
    }
    for (o, x) in out.iter_mut().zip(x) {
        *o = Float::exp(*x);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn exp_avx2(x: &[f32], out: &mut [f32]) {
    let mut specials = 0usize;
    for (o, x) in out.iter_mut().zip(x) {
        *o = main_range(*x);
        specials += usize::from(special(*x));
    }
    if specials > 0 {
        for (o, x) in out.iter_mut().zip(x) {
            if special(*x) {
                *o = Float::exp(*x);
            }
        }
    }
}

/// AVX2 and FMA are here, and the vector path equals the library on a sweep of the main range.
#[cfg(target_arch = "x86_64")]
fn vector_path_agrees() -> bool {
    static AGREES: OnceLock<bool> = OnceLock::new();
    *AGREES.get_or_init(|| {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return false;
        }
        let probes = probes();
        let mut got = vec![0.0f32; probes.len()];
        // SAFETY: both features were detected just above.
        unsafe { exp_avx2(&probes, &mut got) };
        probes
            .iter()
            .zip(&got)
            .all(|(x, g)| g.to_bits() == Float::exp(*x).to_bits())
    })
}

/// Evenly spaced values across the main range among the probes: each uses every one of the
/// table's 32 entries 256 times.
#[cfg(target_arch = "x86_64")]
const EVEN_PROBES: usize = 8192;

/// Bit patterns between two probes of the bit-pattern sweep: odd, so that the probes' low
/// mantissa bits vary from one to the next.
#[cfg(target_arch = "x86_64")]
const PROBE_STRIDE: usize = 1_048_573;

/// Inputs across the main range and its edges: [`EVEN_PROBES`] evenly spaced values in
/// (−88, 88), every [`PROBE_STRIDE`]th bit pattern of the positive and negative floats below
/// 88 (the tiny magnitudes, which even spacing skips), ±0, the smallest normals and the range's
/// last values: 10 334 inputs. A check, not the proof: the unit tests compare every 61st
/// pattern of all 2^32; this tells whether the library loaded here is the `expf` they compared
/// with, and runs once in every process that trains (a sweep of every 4099th pattern, half a
/// million inputs, cost a 1-epoch `train` 8 ms).
#[cfg(target_arch = "x86_64")]
fn probes() -> Vec<f32> {
    let limit = 88.0f32.to_bits();
    let mut v: Vec<f32> = (0..EVEN_PROBES)
        .map(|k| -88.0 + 176.0 * (k as f32 + 0.5) / EVEN_PROBES as f32)
        .collect();
    v.extend(
        (0..limit)
            .step_by(PROBE_STRIDE)
            .flat_map(|b| [f32::from_bits(b), -f32::from_bits(b)]),
    );
    v.extend([0.0, -0.0, f32::MIN_POSITIVE, -f32::MIN_POSITIVE]);
    v.extend([f32::from_bits(limit - 1), -f32::from_bits(limit - 1)]);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Compare with the library on every input, a million at a time; returns the count.
    fn check(inputs: impl Iterator<Item = u32>) -> usize {
        let mut checked = 0;
        let mut x = Vec::with_capacity(1 << 20);
        let mut got = vec![0.0f32; 1 << 20];
        let mut inputs = inputs.peekable();
        while inputs.peek().is_some() {
            x.clear();
            x.extend(inputs.by_ref().take(1 << 20).map(f32::from_bits));
            exp_into(&x, &mut got[..x.len()]);
            for (x, g) in x.iter().zip(&got) {
                let want = Float::exp(*x);
                assert!(
                    g.to_bits() == want.to_bits() || (g.is_nan() && want.is_nan()),
                    "exp({x:e}) = {g:e}, the library gives {want:e}"
                );
            }
            checked += x.len();
        }
        checked
    }

    /// The library's value for every 61st bit pattern of all 2^32 (main range, both edges,
    /// overflow, underflow, subnormals, infinities, NaNs): 70 million inputs.
    #[test]
    fn equals_the_library_on_a_sweep_of_every_float() {
        assert!(check((0..=u32::MAX).step_by(61)) > 70_000_000);
    }

    /// Every float (4.3 billion; about a minute): `cargo test -p synergy-kernels --release
    /// -- --ignored`.
    #[test]
    #[ignore]
    fn equals_the_library_on_every_float() {
        assert_eq!(check(0..=u32::MAX), 1 << 32);
    }

    /// The check's probes see a wrong value (negative control): one table entry off by 2^-12
    /// of itself gives other values for the probes that use it, whichever entry it is.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn a_wrong_table_entry_shows_in_the_probes() {
        let probes = probes();
        assert_eq!(probes.len(), 10_334);
        for entry in [0, 7, 31] {
            let mut table = TABLE;
            table[entry] += 1 << 40;
            let differ = probes
                .iter()
                .filter(|x| !special(**x))
                .filter(|x| main_range_with(&table, **x).to_bits() != Float::exp(**x).to_bits())
                .count();
            assert!(differ > 100, "entry {entry}: only {differ} probes differ");
        }
        // And with the right table none does.
        assert!(probes
            .iter()
            .filter(|x| !special(**x))
            .all(|x| main_range(*x).to_bits() == Float::exp(*x).to_bits()));
    }
}
