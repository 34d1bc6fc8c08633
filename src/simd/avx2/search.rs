//! The candidate scan of the neighbour search in blocks of 4 (`CellGrid`).

use std::arch::x86_64::*;

/// As `avx512::select_within`: writes to `out` (in order) the `idx[t]` ≠ `skip` whose point
/// (coords[·][t]) is closer to `x` than √r2, 4 candidates at a time, and returns how many. The
/// squared distance is summed in the order of `neighbours::cell_grid::distance_squared` without
/// FMA, so the selection is bit-identical to the scalar test; the compare's bits pick the
/// entries (every candidate is written, the count advances only for a neighbour).
///
/// # Safety
/// The CPU must have AVX2; every slice and `out` have idx.len() entries.
#[target_feature(enable = "avx2")]
pub unsafe fn select_within<const D: usize>(
    x: &crate::math::Vector<D>,
    coords: &[&[f64]; D],
    idx: &[u32],
    skip: u32,
    r2: f64,
    out: &mut [u32],
) -> usize {
    let n = idx.len();
    let xi: [__m256d; D] = std::array::from_fn(|a| _mm256_set1_pd(x[a]));
    let r2v = _mm256_set1_pd(r2);
    let mut q = 0usize;
    let mut t = 0usize;
    while t < n {
        let real = (n - t).min(4);
        let mut d2 = _mm256_setzero_pd();
        for a in 0..D {
            let c = if real == 4 {
                _mm256_loadu_pd(coords[a].as_ptr().add(t))
            } else {
                let mut b = [0.0; 4];
                b[..real].copy_from_slice(&coords[a][t..]);
                _mm256_loadu_pd(b.as_ptr())
            };
            let d = _mm256_sub_pd(xi[a], c);
            let dd = _mm256_mul_pd(d, d);
            d2 = if a == 0 { dd } else { _mm256_add_pd(d2, dd) };
        }
        let bits = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, r2v)) as u32;
        for l in 0..real {
            let j = *idx.get_unchecked(t + l);
            *out.get_unchecked_mut(q) = j;
            q += (((bits >> l) & 1) as usize) & ((j != skip) as usize);
        }
        t += 4;
    }
    q
}
