//! Pass 2 in blocks of 4: the momentum sum, the Monaghan viscosity and the artificial stress.

use super::*;
use crate::simd::{ArtConsts, KernelConsts, MomentumArrays, ViscConsts};
use std::arch::x86_64::*;

/// Pass 2 sums of particle i, as `avx512::momentum_sums_packed` (the same contract and
/// parameters: `XREC` X from the records, else from `arrays.factor`; `CACHED` the kernel
/// factors of pass 1 from `arrays.cache`; `ART` the artificial stress), in blocks of 4.
///
/// # Safety
/// The CPU must have AVX2 and FMA; for `i` and every index in `list`, `arrays.rec` holds the
/// record x, v, m, ρ (current ρ) and, with `XREC`, `arrays.xrec` the record X (then w, c in
/// 2D); `factor` holds D² values, `weight` and `sound` one per particle, and with `ART`
/// `art_r` D² values; with `CACHED`, `cache` holds `list.len()` kernel factors; `pairs`
/// (variable resolution, docs/theory.md (27.1): h_IJ and ℓ = ½h_IJ per pair, as the plain
/// loop; not with `ART`) holds a spacing for every particle; D ≤ 3.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn momentum_sums_packed<const D: usize, K: Shape, const VISC: bool, const XREC: bool, const CACHED: bool, const ART: bool>(
    i: usize,
    list: &[u32],
    arrays: &MomentumArrays,
    k: &KernelConsts,
    v: &ViscConsts,
    pairs: Option<&PairSpacing<'_>>,
    art: &ArtConsts,
) -> ([f64; D], [f64; D]) {
    match pairs {
        None => sums::<D, K, VISC, XREC, CACHED, ART, _>(i, list, arrays, v, art, Uniform(Lanes::splat(k, v))),
        Some(p) if p.own_support_only(i) => {
            sums::<D, K, VISC, XREC, CACHED, ART, _>(i, list, arrays, v, art, Uniform(PerPair::<D>::new(p, i).own()))
        }
        Some(p) => sums::<D, K, VISC, XREC, CACHED, ART, _>(i, list, arrays, v, art, PerPair::<D>::new(p, i)),
    }
}

#[target_feature(enable = "avx2,fma")]
unsafe fn sums<const D: usize, K: Shape, const VISC: bool, const XREC: bool, const CACHED: bool, const ART: bool, S: Support>(
    i: usize,
    list: &[u32],
    arrays: &MomentumArrays,
    v: &ViscConsts,
    art: &ArtConsts,
    sup: S,
) -> ([f64; D], [f64; D]) {
    let MomentumArrays { cache, rec, xrec, factor, weight, sound, art_r, body } = *arrays;
    let zero = _mm256_setzero_pd();
    let own = &(*rec.add(i)).0;
    let (xi, vi) = own_position_velocity::<D>(own);
    let rho_i = _mm256_set1_pd(own[2 * D + 1]);
    let c_i = _mm256_set1_pd(*sound.add(i));
    // The artificial stress acts within i's body only (docs/theory.md (7.3)).
    let body_i = if ART { *body.add(i) } else { 0 };
    let mut acc = [zero; D];
    let mut gsum = [zero; D];
    let mut num = [zero; D];
    // Artificial stress: Σ m_J fⁿ g (R_I applied after the loop) and Σ m_J fⁿ R_J g.
    let mut art_sum = [zero; D];
    let mut art_acc = [zero; D];
    let (art_norm, art_inv_w) = (_mm256_set1_pd(art.norm), _mm256_set1_pd(art.inv_w));
    let n = list.len();
    let mut c = 0;
    while c < n {
        let j = block_indices(list, c, i);
        let cached_fk = if CACHED {
            if c + 4 <= n {
                _mm256_loadu_pd(cache.add(c))
            } else {
                let mut t = [0.0; 4];
                t[..n - c].copy_from_slice(std::slice::from_raw_parts(cache.add(c), n - c));
                _mm256_loadu_pd(t.as_ptr())
            }
        } else {
            zero
        };
        c += 4;
        let f = load_rows(rec, &j);
        let kl = sup.lanes(&j);
        let k = &kl;
        let g = if XREC { load_rows(xrec, &j) } else { [zero; 8] };
        let (dx, r2) = separation::<D>(&xi, &f);
        // X_J (D² entries), w_J, c_J: from the record where they fit, else loaded by lane.
        let x_entry = |t: usize| if XREC && t < 8 { g[t] } else { gather(&j, factor, D * D, t) };
        let wj = if XREC && D * D < 8 { g[D * D] } else { gather(&j, weight, 1, 0) };
        let pi = if VISC {
            let cj = if XREC && D * D + 1 < 8 { g[D * D + 1] } else { gather(&j, sound, 1, 0) };
            let mut vx = zero;
            for a in 0..D {
                let vij = _mm256_sub_pd(vi[a], f[D + a]);
                vx = _mm256_fmadd_pd(vij, dx[a], vx);
            }
            _mm256_mul_pd(monaghan_pi(vx, r2, rho_i, f[2 * D + 1], c_i, cj, v, k), f[2 * D])
        } else {
            zero
        };
        // S = r/h and 1/r, unless the stored factors make them unnecessary.
        let (s_r, inv_r) = if !CACHED || ART { scaled_distance(r2, k) } else { (zero, zero) };
        let fk = if CACHED { cached_fk } else { _mm256_and_pd(active(r2, k), K::factor(s_r, inv_r, k)) };
        let gw = _mm256_mul_pd(fk, wj);
        // Σ w_J (X_I + X_J) g = X_I Σ w_J g + Σ w_J X_J g: X_I applied once after the loop.
        for b in 0..D {
            let gb = _mm256_mul_pd(dx[b], gw);
            gsum[b] = _mm256_add_pd(gsum[b], gb);
            for a in 0..D {
                acc[a] = _mm256_fmadd_pd(x_entry(b * D + a), gb, acc[a]);
            }
        }
        if ART {
            // fⁿ m_J g, zero outside the support (the pad lanes' S is NaN: masked).
            let ratio = _mm256_mul_pd(_mm256_mul_pd(art_norm, K::value(s_r)), art_inv_w);
            let lane = |l: usize| if *body.add(j[l] as usize) == body_i { -1i64 } else { 0 };
            let same = _mm256_castsi256_pd(_mm256_setr_epi64x(lane(0), lane(1), lane(2), lane(3)));
            let w =
                _mm256_and_pd(_mm256_and_pd(active(r2, k), same), _mm256_mul_pd(_mm256_mul_pd(powi(ratio, art.exponent), f[2 * D]), fk));
            for b in 0..D {
                let t = _mm256_mul_pd(dx[b], w);
                art_sum[b] = _mm256_add_pd(art_sum[b], t);
                for a in 0..D {
                    art_acc[a] = _mm256_fmadd_pd(gather(&j, art_r, D * D, b * D + a), t, art_acc[a]);
                }
            }
        }
        if VISC {
            let fp = _mm256_mul_pd(fk, pi);
            for a in 0..D {
                num[a] = _mm256_fnmadd_pd(dx[a], fp, num[a]);
            }
        }
    }
    let mut vs = [zero; 16];
    for a in 0..D {
        vs[a] = acc[a];
        vs[D + a] = gsum[a];
        vs[2 * D + a] = num[a];
        vs[3 * D + a] = art_sum[a];
        vs[4 * D + a] = art_acc[a];
    }
    let s = reduce_all(&vs, if ART { 5 * D } else { 3 * D });
    let ao = crate::simd::avx512::own_factor_applied::<D>(factor, i, &s[D..2 * D], &s[..D]);
    let mut no: [f64; D] = std::array::from_fn(|a| s[2 * D + a]);
    if ART {
        // + (R_I Σ m_J fⁿ g + Σ m_J fⁿ R_J g), R_I column-major as X_I.
        let art = crate::simd::avx512::own_factor_applied::<D>(art_r, i, &s[3 * D..4 * D], &s[4 * D..5 * D]);
        for a in 0..D {
            no[a] += art[a];
        }
    }
    (ao, no)
}
