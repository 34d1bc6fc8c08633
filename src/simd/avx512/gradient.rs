//! Pass 1 in blocks of 8: the velocity-gradient, correction and continuity sums, the in-place
//! partition of each list (neighbours inside the support first) and the kernel factors for pass 2.

use super::*;
use crate::simd::{KernelConsts, PairSpacing, ViscConsts};
use std::arch::x86_64::*;

/// Longest list that pass 1 partitions (its skin entries wait in a stack buffer); longer
/// lists are left as they are and reported as all active.
pub const MAX_PARTITION: usize = 256;

/// Pass 1 sums of particle i from packed records: (Σ V_J (v_J − v_I) ⊗ ∇W,
/// −Σ V_J x_IJ ⊗ ∇W, −Σ m_J (v_J − v_I)·∇W with m_J the record's continuity weight), matrices as [row][column], and the number of
/// neighbours inside the support, which it moves to the front of `list` (order kept within
/// both parts). The correction sum is symmetric, so only its upper triangle is accumulated.
///
/// With a non-null `cache` (room for `list.len()` values) it also stores each pair's kernel
/// factor ∂W/∂r / r at the pair's new position in the list (0 for pairs outside the
/// support), for the momentum pass of the same positions. With `pairs` (variable resolution,
/// docs/theory.md (27.1)) each pair takes its own h_IJ, also in the support test of the
/// partition; without, the scene's `k`.
///
/// # Safety
/// The CPU must have AVX-512F/VL, AVX2 and FMA; `rec` holds an aligned record (x, v, m, V)
/// for `i` and every index in `list`; `cache` is null or valid for `list.len()` writes;
/// `pairs` holds a spacing for every particle; D ≤ 3.
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
pub unsafe fn velocity_gradient_sums_packed<const D: usize, K: Shape>(
    i: usize,
    list: &mut [u32],
    rec: *const crate::simd::Record,
    cache: *mut f64,
    k: &KernelConsts,
    pairs: Option<&PairSpacing<'_>>,
) -> ([[f64; D]; D], [[f64; D]; D], f64, usize) {
    match pairs {
        None => sums::<D, K, _>(i, list, rec, cache, Uniform(Lanes::splat(k, &ViscConsts::default()))),
        // One lattice around i: the constants once, the same bits as per block.
        Some(p) if p.own_support_only(i) => sums::<D, K, _>(i, list, rec, cache, Uniform(PerPair::<D>::new(p, i).own())),
        Some(p) => sums::<D, K, _>(i, list, rec, cache, PerPair::<D>::new(p, i)),
    }
}

#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
unsafe fn sums<const D: usize, K: Shape, S: Support>(
    i: usize,
    list: &mut [u32],
    rec: *const crate::simd::Record,
    cache: *mut f64,
    sup: S,
) -> ([[f64; D]; D], [[f64; D]; D], f64, usize) {
    let zero = _mm512_setzero_pd();
    let own = &(*rec.add(i)).0;
    let (xi, vi) = own_position_velocity::<D>(own);
    let mut l = [[zero; D]; D];
    let mut m = [[zero; D]; D];
    let mut drho = zero;
    let n = list.len();
    let partition = n <= MAX_PARTITION;
    // Uninitialised: only the n_rest entries written by the compress stores are read.
    let mut rest = [std::mem::MaybeUninit::<u32>::uninit(); MAX_PARTITION];
    let (mut n_active, mut n_rest) = (0usize, 0usize);
    let mut c = 0;
    while c < n {
        let j = block_indices(list, c, i);
        let f = load_rows(rec, &j);
        let idx = _mm256_loadu_si256(j.as_ptr() as *const __m256i);
        let kl = sup.lanes(idx);
        let k = &kl;
        let lanes = tail_mask(n, c);
        c += 8;
        let (dx, r2) = separation::<D>(&xi, &f);
        let mask = active(r2, k);
        let block_start = n_active;
        if partition {
            // The block is in registers and n_active + its count ≤ c: the in-place store
            // overwrites only entries already read (the skin ones among them are in `rest`).
            let skin = lanes & !mask;
            // In the steady state the front blocks are all inside and stay where they
            // are: storing them again would only dirty their cache lines.
            if !(mask == lanes && n_rest == 0) {
                _mm256_mask_compressstoreu_epi32(list.as_mut_ptr().add(n_active) as *mut i32, mask, idx);
            }
            if skin != 0 {
                _mm256_mask_compressstoreu_epi32(rest.as_mut_ptr().add(n_rest) as *mut i32, skin, idx);
            }
            n_active += mask.count_ones() as usize;
            n_rest += skin.count_ones() as usize;
        }
        if mask == 0 {
            // The whole block is in the skin (typically the tail of a list partitioned at
            // the last step): nothing to add.
            if !cache.is_null() && !partition {
                _mm512_mask_storeu_pd(cache.add(c - 8), lanes, zero);
            }
            continue;
        }
        let mj = f[2 * D];
        let vol = f[2 * D + 1];
        let inv_r = rsqrt(r2);
        let r = _mm512_mul_pd(r2, inv_r);
        let w = K::factor(_mm512_mul_pd(r, k.inv_h), inv_r, k);
        let gfac = _mm512_maskz_mov_pd(mask, w);
        if !cache.is_null() {
            if partition {
                _mm512_mask_compressstoreu_pd(cache.add(block_start), mask, w);
            } else {
                _mm512_mask_storeu_pd(cache.add(c - 8), lanes, gfac);
            }
        }
        let gvfac = _mm512_maskz_mov_pd(mask, _mm512_mul_pd(w, vol));
        let mut gv = [zero; D];
        let mut vji = [zero; D];
        let mut vdx = zero;
        for a in 0..D {
            gv[a] = _mm512_mul_pd(dx[a], gvfac);
            vji[a] = _mm512_sub_pd(f[D + a], vi[a]);
            vdx = _mm512_fmadd_pd(vji[a], dx[a], vdx);
        }
        for a in 0..D {
            for b in 0..D {
                l[a][b] = _mm512_fmadd_pd(vji[a], gv[b], l[a][b]);
                if b >= a {
                    m[a][b] = _mm512_fnmadd_pd(dx[a], gv[b], m[a][b]);
                }
            }
        }
        drho = _mm512_fnmadd_pd(vdx, _mm512_mul_pd(mj, gfac), drho);
    }
    if partition {
        debug_assert_eq!(n_active + n_rest, n);
        std::ptr::copy_nonoverlapping(rest.as_ptr() as *const u32, list.as_mut_ptr().add(n_active), n_rest);
    } else {
        n_active = n;
    }
    // Reduce the D² + D(D+1)/2 + 1 ≤ 16 sums in one or two trees.
    let mut v = [zero; 16];
    let mut q = 0;
    for a in 0..D {
        for b in 0..D {
            v[q] = l[a][b];
            q += 1;
        }
    }
    for a in 0..D {
        for b in a..D {
            v[q] = m[a][b];
            q += 1;
        }
    }
    v[q] = drho;
    let s = reduce_all(&v, q + 1);
    let mut lo = [[0.0; D]; D];
    let mut mo = [[0.0; D]; D];
    let mut q = 0;
    for a in 0..D {
        for b in 0..D {
            lo[a][b] = s[q];
            q += 1;
        }
    }
    for a in 0..D {
        for b in a..D {
            mo[a][b] = s[q];
            mo[b][a] = s[q];
            q += 1;
        }
    }
    (lo, mo, s[q], n_active)
}
