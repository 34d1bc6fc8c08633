//! The total-Lagrangian pair loops in blocks of 4: Ḟ, and the stress, hourglass and viscous
//! forces (the sums of `avx512::total_lagrangian`, the same arrays `TlArrays`).

use super::*;
use crate::simd::avx512::TlArrays;
use crate::simd::ViscConsts;
use std::arch::x86_64::*;

/// The block of pairs starting at entry `c` of the per-pair array `p` (padding lanes hold 0).
#[inline(always)]
unsafe fn pair_block(p: *const f64, c: usize, n: usize) -> __m256d {
    if c + 4 <= n {
        _mm256_loadu_pd(p.add(c))
    } else {
        let mut t = [0.0; 4];
        t[..n - c].copy_from_slice(std::slice::from_raw_parts(p.add(c), n - c));
        _mm256_loadu_pd(t.as_ptr())
    }
}

/// Total-Lagrangian Ḟ sum of particle i (before B₀), as `avx512::tl_deformation_rate_sums`.
///
/// # Safety
/// The CPU must have AVX2 and FMA; `grad[b]` holds `list.len()` values; `velocity` holds D
/// values and `volume` one per particle for `i` and every index in `list`; D ≤ 3.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn tl_deformation_rate_sums<const D: usize>(
    i: usize,
    list: &[u32],
    grad: [*const f64; D],
    velocity: *const f64,
    volume: *const f64,
) -> [[f64; D]; D] {
    let zero = _mm256_setzero_pd();
    let mut vi = [zero; D];
    for a in 0..D {
        vi[a] = _mm256_set1_pd(*velocity.add(i * D + a));
    }
    let mut acc = [[zero; D]; D];
    let n = list.len();
    let mut c = 0;
    while c < n {
        let j = block_indices(list, c, i);
        let g: [__m256d; D] = std::array::from_fn(|b| pair_block(grad[b], c, n));
        c += 4;
        let vol = gather(&j, volume, 1, 0);
        for a in 0..D {
            let d = _mm256_mul_pd(_mm256_sub_pd(gather(&j, velocity, D, a), vi[a]), vol);
            for b in 0..D {
                acc[a][b] = _mm256_fmadd_pd(d, g[b], acc[a][b]);
            }
        }
    }
    let mut v = [zero; 16];
    for a in 0..D {
        for b in 0..D {
            v[a * D + b] = acc[a][b];
        }
    }
    let s = reduce_all(&v, D * D);
    let mut out = [[0.0; D]; D];
    for a in 0..D {
        for b in 0..D {
            out[a][b] = s[a * D + b];
        }
    }
    out
}

/// Total-Lagrangian force sums of particle i, as `avx512::tl_force_sums` (the same contract:
/// stress, hourglass and viscous sums; without `HG` the second, without `VISC` the third is
/// zero). 1/r of the hourglass direction is a division of a square root (correctly rounded:
/// the hourglass force is a small difference that amplifies round-off).
///
/// # Safety
/// The CPU must have AVX2 and FMA; `grad[b]` and `hg_weight` hold `list.len()` values; every
/// array of `p` is valid for `i` and every index in `list`; D ≤ 3.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn tl_force_sums<const D: usize, const HG: bool, const VISC: bool>(
    i: usize,
    list: &[u32],
    grad: [*const f64; D],
    hg_weight: *const f64,
    hg_modulus: f64,
    p: &TlArrays,
    v: &ViscConsts,
) -> ([f64; D], [f64; D], [f64; D]) {
    let zero = _mm256_setzero_pd();
    // Only Monaghan's ℓ of these is read.
    let vl = Lanes::splat(&crate::simd::KernelConsts { inv_h: 0.0, h2: 0.0, inner: 0.0, outer: 0.0 }, v);
    let (mut xi, mut vi, mut x0i) = ([zero; D], [zero; D], [zero; D]);
    let mut fi = [[zero; D]; D];
    for a in 0..D {
        xi[a] = _mm256_set1_pd(*p.position.add(i * D + a));
        vi[a] = _mm256_set1_pd(*p.velocity.add(i * D + a));
        x0i[a] = _mm256_set1_pd(*p.initial_position.add(i * D + a));
        for b in 0..D {
            fi[a][b] = _mm256_set1_pd(*p.deformation_gradient.add(i * D * D + b * D + a));
        }
    }
    let rho_i = _mm256_set1_pd(*p.density.add(i));
    let c_i = _mm256_set1_pd(*p.sound.add(i));
    let half_hg = _mm256_set1_pd(0.5 * hg_modulus);
    // Tangent scaling: the smaller of the pair's per-particle moduli, halved.
    let pair_modulus = !p.hourglass_modulus.is_null();
    let m_i = if pair_modulus { _mm256_set1_pd(*p.hourglass_modulus.add(i)) } else { zero };
    let (mut acc, mut gsum, mut f_num, mut a_visc) = ([zero; D], [zero; D], [zero; D], [zero; D]);
    let n = list.len();
    let mut c = 0;
    while c < n {
        let j = block_indices(list, c, i);
        let g: [__m256d; D] = std::array::from_fn(|b| pair_block(grad[b], c, n));
        let hw = if HG { pair_block(hg_weight, c, n) } else { zero };
        c += 4;
        // Stress: Σ V₀_J (X_I + X_J) g = X_I Σ V₀_J g + Σ V₀_J X_J g.
        let vol = gather(&j, p.volume, 1, 0);
        for b in 0..D {
            let gb = _mm256_mul_pd(g[b], vol);
            gsum[b] = _mm256_add_pd(gsum[b], gb);
            for a in 0..D {
                acc[a] = _mm256_fmadd_pd(gather(&j, p.factor, D * D, b * D + a), gb, acc[a]);
            }
        }
        if !(HG || VISC) {
            continue;
        }
        let mut x_ij = [zero; D];
        let mut r2 = zero;
        for a in 0..D {
            x_ij[a] = _mm256_sub_pd(xi[a], gather(&j, p.position, D, a));
            r2 = _mm256_fmadd_pd(x_ij[a], x_ij[a], r2);
        }
        // Real pairs with r > 0 (the padding lanes have r = 0).
        let valid = _mm256_cmp_pd::<_CMP_GT_OQ>(r2, zero);
        if HG {
            let inv_r = _mm256_and_pd(valid, _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sqrt_pd(r2)));
            let mut e = [zero; D];
            let mut x0_ij = [zero; D];
            for a in 0..D {
                e[a] = _mm256_mul_pd(x_ij[a], inv_r);
                x0_ij[a] = _mm256_sub_pd(x0i[a], gather(&j, p.initial_position, D, a));
            }
            // ((F_I + F_J) X_IJ − 2 x_IJ) · x̂_IJ
            let mut t = zero;
            for a in 0..D {
                let mut pred = zero;
                for b in 0..D {
                    let fab = _mm256_add_pd(fi[a][b], gather(&j, p.deformation_gradient, D * D, b * D + a));
                    pred = _mm256_fmadd_pd(fab, x0_ij[b], pred);
                }
                let gap = _mm256_fnmadd_pd(_mm256_set1_pd(2.0), x_ij[a], pred);
                t = _mm256_fmadd_pd(gap, e[a], t);
            }
            let half = if pair_modulus {
                _mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_min_pd(m_i, gather(&j, p.hourglass_modulus, 1, 0)))
            } else {
                half_hg
            };
            let coef = _mm256_mul_pd(_mm256_mul_pd(half, hw), t);
            for a in 0..D {
                f_num[a] = _mm256_fmadd_pd(e[a], coef, f_num[a]);
            }
        }
        if VISC {
            let mut vx = zero;
            for a in 0..D {
                let vij = _mm256_sub_pd(vi[a], gather(&j, p.velocity, D, a));
                vx = _mm256_fmadd_pd(vij, x_ij[a], vx);
            }
            let pi = _mm256_and_pd(valid, monaghan_pi(vx, r2, rho_i, gather(&j, p.density, 1, 0), c_i, gather(&j, p.sound, 1, 0), v, &vl));
            let mpi = _mm256_mul_pd(gather(&j, p.mass, 1, 0), pi);
            for a in 0..D {
                a_visc[a] = _mm256_fnmadd_pd(g[a], mpi, a_visc[a]);
            }
        }
    }
    let mut vs = [zero; 16];
    for a in 0..D {
        vs[a] = acc[a];
        vs[D + a] = gsum[a];
        vs[2 * D + a] = f_num[a];
        vs[3 * D + a] = a_visc[a];
    }
    let s = reduce_all(&vs, 4 * D);
    let st = crate::simd::avx512::own_factor_applied::<D>(p.factor, i, &s[D..2 * D], &s[..D]);
    let hg: [f64; D] = std::array::from_fn(|a| s[2 * D + a]);
    let av: [f64; D] = std::array::from_fn(|a| s[3 * D + a]);
    (st, hg, av)
}
