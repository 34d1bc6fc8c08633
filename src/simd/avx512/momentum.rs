//! Pass 2 in blocks of 8: the momentum sum, the Monaghan viscosity and the artificial stress.

use super::*;
use crate::simd::{ArtConsts, KernelConsts, MomentumArrays, PairSpacing, ViscConsts};
use std::arch::x86_64::*;

/// Pass 2 sums of particle i: (Σ w_J (X_I + X_J)·∇W, −Σ m_J Π_IJ ∇W + Σ m_J fⁿ (R_I + R_J)·∇W),
/// over `list` (the active prefix from pass 1, or a whole list). X and R are column-major D×D
/// per particle (nalgebra's layout). Without `VISC` the viscous term is zero, without `ART` the
/// artificial stress (7.3) (`art`: its fⁿ, docs/theory.md (7.2)). With `XREC` X (then w, c in
/// 2D) comes from the records `arrays.xrec`, without it (large scenes, to save their memory) it
/// is gathered from `arrays.factor`, `weight` and `sound`.
///
/// With `CACHED` the kernel factors come from `arrays.cache` (what pass 1 stored for these
/// positions, one per entry of `list`) instead of being evaluated again: the same values,
/// so the same sums, without the square root and the kernel per pair (`ART` still takes r for
/// its W(r)).
///
/// # Safety
/// The CPU must have AVX-512F/VL, AVX2 and FMA; for `i` and every index in `list`,
/// `arrays.rec` holds the record x, v, m, ρ (current ρ) and, with `XREC`, `arrays.xrec` the
/// record X (then w, c in 2D); `factor` holds D² values, `weight` and `sound` one per
/// particle, and with `ART` `art_r` D² values; with `CACHED`, `cache` holds `list.len()` kernel
/// factors; `pairs` (variable resolution, docs/theory.md (27.1): h_IJ and ℓ = ½h_IJ per pair,
/// as the plain loop; not with `ART`) holds a spacing for every particle; indices·D² < 2³¹;
/// D ≤ 3.
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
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

#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
unsafe fn sums<const D: usize, K: Shape, const VISC: bool, const XREC: bool, const CACHED: bool, const ART: bool, S: Support>(
    i: usize,
    list: &[u32],
    arrays: &MomentumArrays,
    v: &ViscConsts,
    art: &ArtConsts,
    sup: S,
) -> ([f64; D], [f64; D]) {
    let MomentumArrays { cache, rec, xrec, factor, weight, sound, art_r, body } = *arrays;
    let zero = _mm512_setzero_pd();
    let own = &(*rec.add(i)).0;
    let (xi, vi) = own_position_velocity::<D>(own);
    let rho_i = _mm512_set1_pd(own[2 * D + 1]);
    let c_i = _mm512_set1_pd(*sound.add(i));
    // The artificial stress acts within i's body only (docs/theory.md (7.3)).
    let body_i = if ART { *body.add(i) } else { 0 };
    let mut acc = [zero; D];
    let mut gsum = [zero; D];
    let mut num = [zero; D];
    // Artificial stress: Σ m_J fⁿ g (R_I applied after the loop) and Σ m_J fⁿ R_J g.
    let mut art_sum = [zero; D];
    let mut art_acc = [zero; D];
    let (art_norm, art_inv_w) = (_mm512_set1_pd(art.norm), _mm512_set1_pd(art.inv_w));
    let mut c = 0;
    while c < list.len() {
        let j = block_indices(list, c, i);
        let lanes = tail_mask(list.len(), c);
        let cached_fk = if CACHED { _mm512_maskz_loadu_pd(lanes, cache.add(c)) } else { zero };
        c += 8;
        let f = load_rows(rec, &j);
        let g = if XREC { load_rows(xrec, &j) } else { [zero; 8] };
        let idx = _mm256_loadu_si256(j.as_ptr() as *const __m256i);
        let kl = sup.lanes(idx);
        let k = &kl;
        let (dx, r2) = separation::<D>(&xi, &f);
        // X_J (D² entries), w_J, c_J: from the record where they fit, else gathered.
        let idf = scaled(idx, D * D);
        let x_entry = |t: usize| if XREC && t < 8 { g[t] } else { gather(idf, factor.add(t)) };
        let wj = if XREC && D * D < 8 { g[D * D] } else { gather(idx, weight) };
        let pi = if VISC {
            let cj = if XREC && D * D + 1 < 8 { g[D * D + 1] } else { gather(idx, sound) };
            let mut vx = zero;
            for a in 0..D {
                let vij = _mm512_sub_pd(vi[a], f[D + a]);
                vx = _mm512_fmadd_pd(vij, dx[a], vx);
            }
            _mm512_mul_pd(monaghan_pi(vx, r2, rho_i, f[2 * D + 1], c_i, cj, 0xff, v, k), f[2 * D])
        } else {
            zero
        };
        // S = r/h and 1/r, unless the stored factors make them unnecessary.
        let (s_r, inv_r) = if !CACHED || ART {
            let inv_r = rsqrt(r2);
            (_mm512_mul_pd(_mm512_mul_pd(r2, inv_r), k.inv_h), inv_r)
        } else {
            (zero, zero)
        };
        let fk = if CACHED { cached_fk } else { _mm512_maskz_mov_pd(active(r2, k), K::factor(s_r, inv_r, k)) };
        let gw = _mm512_mul_pd(fk, wj);
        // Σ w_J (X_I + X_J) g = X_I Σ w_J g + Σ w_J X_J g: X_I applied once after the loop.
        for b in 0..D {
            let gb = _mm512_mul_pd(dx[b], gw);
            gsum[b] = _mm512_add_pd(gsum[b], gb);
            for a in 0..D {
                acc[a] = _mm512_fmadd_pd(x_entry(b * D + a), gb, acc[a]);
            }
        }
        if ART {
            // fⁿ m_J g, zero outside the support (the pad lanes' S is NaN: masked).
            let ratio = _mm512_mul_pd(_mm512_mul_pd(art_norm, K::value(s_r)), art_inv_w);
            let mut same: __mmask8 = 0;
            for (l, &jl) in j.iter().enumerate() {
                same |= ((*body.add(jl as usize) == body_i) as u8) << l;
            }
            let w = _mm512_maskz_mov_pd(active(r2, k) & same, _mm512_mul_pd(_mm512_mul_pd(powi(ratio, art.exponent), f[2 * D]), fk));
            for b in 0..D {
                let t = _mm512_mul_pd(dx[b], w);
                art_sum[b] = _mm512_add_pd(art_sum[b], t);
                for a in 0..D {
                    art_acc[a] = _mm512_fmadd_pd(gather(idf, art_r.add(b * D + a)), t, art_acc[a]);
                }
            }
        }
        if VISC {
            let fp = _mm512_mul_pd(fk, pi);
            for a in 0..D {
                num[a] = _mm512_fnmadd_pd(dx[a], fp, num[a]);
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
    let ao = own_factor_applied::<D>(factor, i, &s[D..2 * D], &s[..D]);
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
