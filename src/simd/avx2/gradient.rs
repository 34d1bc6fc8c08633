//! Pass 1 in blocks of 4: the velocity-gradient, correction and continuity sums, the in-place
//! partition of each list (neighbours inside the support first) and the kernel factors for pass 2.

use super::*;
use crate::simd::avx512::MAX_PARTITION;
use crate::simd::{KernelConsts, ViscConsts};
use std::arch::x86_64::*;

/// Pass 1 sums of particle i from packed records, as `avx512::velocity_gradient_sums_packed`
/// (the same contract: sums, partition of `list` in the same order, kernel factors in
/// `cache`), in blocks of 4. With `pairs` (variable resolution, docs/theory.md (27.1)) each
/// pair takes its own h_IJ, also in the support test of the partition; without, the scene's `k`.
///
/// # Safety
/// The CPU must have AVX2 and FMA; `rec` holds an aligned record (x, v, m, V) for `i` and every
/// index in `list`; `cache` is null or valid for `list.len()` writes; `pairs` holds a spacing
/// for every particle; D ≤ 3.
#[target_feature(enable = "avx2,fma")]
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

#[target_feature(enable = "avx2,fma")]
unsafe fn sums<const D: usize, K: Shape, S: Support>(
    i: usize,
    list: &mut [u32],
    rec: *const crate::simd::Record,
    cache: *mut f64,
    sup: S,
) -> ([[f64; D]; D], [[f64; D]; D], f64, usize) {
    let zero = _mm256_setzero_pd();
    let own = &(*rec.add(i)).0;
    let (xi, vi) = own_position_velocity::<D>(own);
    let mut l = [[zero; D]; D];
    let mut m = [[zero; D]; D];
    let mut drho = zero;
    let n = list.len();
    let partition = n <= MAX_PARTITION;
    // Uninitialised: only the n_rest entries written below are read.
    let mut rest = [std::mem::MaybeUninit::<u32>::uninit(); MAX_PARTITION];
    let (mut n_active, mut n_rest) = (0usize, 0usize);
    let mut c = 0;
    while c < n {
        let j = block_indices(list, c, i);
        let f = load_rows(rec, &j);
        let kl = sup.lanes(&j);
        let k = &kl;
        let lanes = tail_bits(n, c);
        let real = (n - c).min(4);
        c += 4;
        let (dx, r2) = separation::<D>(&xi, &f);
        let mask = active(r2, k);
        let bits = _mm256_movemask_pd(mask) as u32;
        let block_start = n_active;
        if partition {
            // Entries n_active.. ≤ the ones of this block: only entries already read (and
            // copied to `j`) are overwritten; the skin ones wait in `rest`. In the steady state
            // the front blocks are all inside and stay where they are: not stored again.
            if bits == lanes && n_rest == 0 {
                n_active += real;
            } else {
                for (t, &jt) in j.iter().enumerate().take(real) {
                    let inside = ((bits >> t) & 1) as usize;
                    // Branch-free: written at both, kept where the count advances.
                    *list.get_unchecked_mut(n_active) = jt;
                    rest.get_unchecked_mut(n_rest).write(jt);
                    n_active += inside;
                    n_rest += 1 - inside;
                }
            }
        }
        if bits == 0 {
            // The whole block is in the skin (typically the tail of a list partitioned at
            // the last step): nothing to add.
            if !cache.is_null() && !partition {
                for t in 0..real {
                    *cache.add(c - 4 + t) = 0.0;
                }
            }
            continue;
        }
        let mj = f[2 * D];
        let vol = f[2 * D + 1];
        let (s, inv_r) = scaled_distance(r2, k);
        let w = K::factor(s, inv_r, k);
        let gfac = _mm256_and_pd(mask, w);
        if !cache.is_null() {
            let mut wl = [0.0; 4];
            _mm256_storeu_pd(wl.as_mut_ptr(), if partition { w } else { gfac });
            if partition {
                // The active lanes' factors at their new positions (a written skin value is
                // overwritten by the next active one, or lies past the active prefix).
                let mut q = block_start;
                for (t, &wt) in wl.iter().enumerate().take(real) {
                    *cache.add(q) = wt;
                    q += ((bits >> t) & 1) as usize;
                }
            } else {
                for (t, &wt) in wl.iter().enumerate().take(real) {
                    *cache.add(c - 4 + t) = wt;
                }
            }
        }
        let gvfac = _mm256_and_pd(mask, _mm256_mul_pd(w, vol));
        let mut gv = [zero; D];
        let mut vji = [zero; D];
        let mut vdx = zero;
        for a in 0..D {
            gv[a] = _mm256_mul_pd(dx[a], gvfac);
            vji[a] = _mm256_sub_pd(f[D + a], vi[a]);
            vdx = _mm256_fmadd_pd(vji[a], dx[a], vdx);
        }
        for a in 0..D {
            for b in 0..D {
                l[a][b] = _mm256_fmadd_pd(vji[a], gv[b], l[a][b]);
                if b >= a {
                    m[a][b] = _mm256_fnmadd_pd(dx[a], gv[b], m[a][b]);
                }
            }
        }
        drho = _mm256_fnmadd_pd(vdx, _mm256_mul_pd(mj, gfac), drho);
    }
    if partition {
        debug_assert_eq!(n_active + n_rest, n);
        std::ptr::copy_nonoverlapping(rest.as_ptr() as *const u32, list.as_mut_ptr().add(n_active), n_rest);
    } else {
        n_active = n;
    }
    // Reduce the D² + D(D+1)/2 + 1 ≤ 16 sums four at a time.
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
