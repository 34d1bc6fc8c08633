//! The candidate scan of the neighbour search in blocks of 8 (`CellGrid`).

use super::*;
use std::arch::x86_64::*;

/// Writes to `out` (in order) the `idx[t]` ≠ `skip` whose point (coords[·][t]) is closer
/// to `x` than √r2, 8 candidates at a time (compress store); returns how many. The squared
/// distance is summed in the order of `neighbours::cell_grid::distance_squared` without
/// FMA, so the selection is bit-identical to the scalar test.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512VL; every slice and `out` have idx.len() entries.
#[target_feature(enable = "avx512f,avx512vl,avx2")]
pub unsafe fn select_within<const D: usize>(
    x: &crate::math::Vector<D>,
    coords: &[&[f64]; D],
    idx: &[u32],
    skip: u32,
    r2: f64,
    out: &mut [u32],
) -> usize {
    let n = idx.len();
    let mut xi = [_mm512_setzero_pd(); D];
    for a in 0..D {
        xi[a] = _mm512_set1_pd(x[a]);
    }
    let r2v = _mm512_set1_pd(r2);
    let skipv = _mm256_set1_epi32(skip as i32);
    let mut q = 0usize;
    let mut t = 0usize;
    while t < n {
        let lanes = tail_mask(n, t);
        let mut d2 = _mm512_setzero_pd();
        for a in 0..D {
            let c = _mm512_maskz_loadu_pd(lanes, coords[a].as_ptr().add(t));
            let d = _mm512_sub_pd(xi[a], c);
            let dd = _mm512_mul_pd(d, d);
            d2 = if a == 0 { dd } else { _mm512_add_pd(d2, dd) };
        }
        let j = _mm256_maskz_loadu_epi32(lanes, idx.as_ptr().add(t) as *const i32);
        let keep = lanes & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(d2, r2v) & !_mm256_cmpeq_epi32_mask(j, skipv);
        _mm256_mask_compressstoreu_epi32(out.as_mut_ptr().add(q) as *mut i32, keep, j);
        q += keep.count_ones() as usize;
        t += 8;
    }
    q
}
