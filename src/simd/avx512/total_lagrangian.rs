//! The total-Lagrangian pair loops in blocks of 8: Ḟ, and the stress, hourglass and viscous
//! forces.

use super::*;
use crate::simd::ViscConsts;
use std::arch::x86_64::*;

/// Total-Lagrangian Ḟ sum of particle i (before B₀): Σ_J V₀_J (v_J − v_I) ⊗ ∇₀W_IJ as
/// [row][column], over `list` with the pair gradients `grad[b]` (component b of pair k at
/// `grad[b].add(k)`, from i's first pair).
///
/// # Safety
/// The CPU must have AVX-512F/VL, AVX2 and FMA; `grad[b]` holds `list.len()` values;
/// `velocity` holds D values and `volume` one per particle for `i` and every index in
/// `list`; indices·D < 2³¹; D ≤ 3.
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
pub unsafe fn tl_deformation_rate_sums<const D: usize>(
    i: usize,
    list: &[u32],
    grad: [*const f64; D],
    velocity: *const f64,
    volume: *const f64,
) -> [[f64; D]; D] {
    let zero = _mm512_setzero_pd();
    let mut vi = [zero; D];
    for a in 0..D {
        vi[a] = _mm512_set1_pd(*velocity.add(i * D + a));
    }
    let mut acc = [[zero; D]; D];
    let mut c = 0;
    while c < list.len() {
        let (idx, lanes) = block_index_vector(list, c, i);
        let g = block_gradient::<D>(&grad, c, lanes);
        c += 8;
        let vol = gather(idx, volume);
        let idd = scaled(idx, D);
        for a in 0..D {
            let d = _mm512_mul_pd(_mm512_sub_pd(gather(idd, velocity.add(a)), vi[a]), vol);
            for b in 0..D {
                acc[a][b] = _mm512_fmadd_pd(d, g[b], acc[a][b]);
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

/// Per-particle arrays of the total-Lagrangian force sums (each D, D² or 1 values per
/// particle, ghosts included; matrices column-major).
#[derive(Clone, Copy)]
pub struct TlArrays {
    pub factor: *const f64,
    pub volume: *const f64,
    pub position: *const f64,
    pub velocity: *const f64,
    pub initial_position: *const f64,
    pub deformation_gradient: *const f64,
    pub mass: *const f64,
    pub density: *const f64,
    pub sound: *const f64,
    /// α E_t per particle (tangent-scaled hourglass, docs/theory.md (12.9)), or null: α E_I.
    pub hourglass_modulus: *const f64,
}

// SAFETY: read-only pointers into slices that outlive the parallel loop using them.
unsafe impl Send for TlArrays {}
unsafe impl Sync for TlArrays {}

/// Total-Lagrangian force sums of particle i: (Σ_J V₀_J (X_I + X_J) ∇₀W_IJ, the hourglass
/// force Σ_J ½ αE_I w_IJ [((F_I + F_J) X_IJ − 2 x_IJ)·x̂_IJ] x̂_IJ, −Σ_J m_J Π_IJ ∇₀W_IJ), the
/// sums of `total_lagrangian::TotalLagrangian::accelerations` in blocks of 8 pairs.
/// `hg_weight` is w_IJ per pair (from i's first pair), `hg_modulus` αE_I (or, when
/// `p.hourglass_modulus` is set, the smaller of the pair's entries). Without `HG`
/// the second sum, without `VISC` the third is zero.
///
/// # Safety
/// The CPU must have AVX-512F/VL, AVX2 and FMA; `grad[b]` and `hg_weight` hold `list.len()`
/// values; every array of `p` is valid for `i` and every index in `list`;
/// indices·D² < 2³¹; D ≤ 3.
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
pub unsafe fn tl_force_sums<const D: usize, const HG: bool, const VISC: bool>(
    i: usize,
    list: &[u32],
    grad: [*const f64; D],
    hg_weight: *const f64,
    hg_modulus: f64,
    p: &TlArrays,
    v: &ViscConsts,
) -> ([f64; D], [f64; D], [f64; D]) {
    let zero = _mm512_setzero_pd();
    // Only ℓ and 0.01 ℓ² of the lanes are read (the viscosity's one smoothing length).
    let visc_lanes = Lanes::splat(&crate::simd::KernelConsts::default(), v);
    let (mut xi, mut vi, mut x0i) = ([zero; D], [zero; D], [zero; D]);
    let mut fi = [[zero; D]; D];
    for a in 0..D {
        xi[a] = _mm512_set1_pd(*p.position.add(i * D + a));
        vi[a] = _mm512_set1_pd(*p.velocity.add(i * D + a));
        x0i[a] = _mm512_set1_pd(*p.initial_position.add(i * D + a));
        for b in 0..D {
            fi[a][b] = _mm512_set1_pd(*p.deformation_gradient.add(i * D * D + b * D + a));
        }
    }
    let rho_i = _mm512_set1_pd(*p.density.add(i));
    let c_i = _mm512_set1_pd(*p.sound.add(i));
    let half_hg = _mm512_set1_pd(0.5 * hg_modulus);
    // Tangent scaling: the smaller of the pair's per-particle moduli, halved.
    let pair_modulus = !p.hourglass_modulus.is_null();
    let m_i = if pair_modulus { _mm512_set1_pd(*p.hourglass_modulus.add(i)) } else { zero };
    let (mut acc, mut gsum, mut f_num, mut a_visc) = ([zero; D], [zero; D], [zero; D], [zero; D]);
    let mut c = 0;
    while c < list.len() {
        let (idx, lanes) = block_index_vector(list, c, i);
        let g = block_gradient::<D>(&grad, c, lanes);
        let hw = if HG { _mm512_maskz_loadu_pd(lanes, hg_weight.add(c)) } else { zero };
        c += 8;
        let idd = scaled(idx, D);
        let idf = scaled(idx, D * D);
        // Stress: Σ V₀_J (X_I + X_J) g = X_I Σ V₀_J g + Σ V₀_J X_J g.
        let vol = gather(idx, p.volume);
        for b in 0..D {
            let gb = _mm512_mul_pd(g[b], vol);
            gsum[b] = _mm512_add_pd(gsum[b], gb);
            for a in 0..D {
                acc[a] = _mm512_fmadd_pd(gather(idf, p.factor.add(b * D + a)), gb, acc[a]);
            }
        }
        if !(HG || VISC) {
            continue;
        }
        let mut x_ij = [zero; D];
        let mut r2 = zero;
        for a in 0..D {
            x_ij[a] = _mm512_sub_pd(xi[a], gather(idd, p.position.add(a)));
            r2 = _mm512_fmadd_pd(x_ij[a], x_ij[a], r2);
        }
        // Real pairs with r > 0 (the padding lanes have r = 0).
        let valid = lanes & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(r2, zero);
        if HG {
            let inv_r = _mm512_maskz_mov_pd(valid, rsqrt(r2));
            let mut e = [zero; D];
            let mut x0_ij = [zero; D];
            for a in 0..D {
                e[a] = _mm512_mul_pd(x_ij[a], inv_r);
                x0_ij[a] = _mm512_sub_pd(x0i[a], gather(idd, p.initial_position.add(a)));
            }
            // ((F_I + F_J) X_IJ − 2 x_IJ) · x̂_IJ
            let mut t = zero;
            for a in 0..D {
                let mut pred = zero;
                for b in 0..D {
                    let fab = _mm512_add_pd(fi[a][b], gather(idf, p.deformation_gradient.add(b * D + a)));
                    pred = _mm512_fmadd_pd(fab, x0_ij[b], pred);
                }
                let gap = _mm512_fnmadd_pd(_mm512_set1_pd(2.0), x_ij[a], pred);
                t = _mm512_fmadd_pd(gap, e[a], t);
            }
            let half = if pair_modulus {
                _mm512_mul_pd(_mm512_set1_pd(0.5), _mm512_min_pd(m_i, gather(idx, p.hourglass_modulus)))
            } else {
                half_hg
            };
            let coef = _mm512_mul_pd(_mm512_mul_pd(half, hw), t);
            for a in 0..D {
                f_num[a] = _mm512_fmadd_pd(e[a], coef, f_num[a]);
            }
        }
        if VISC {
            let mut vx = zero;
            for a in 0..D {
                let vij = _mm512_sub_pd(vi[a], gather(idd, p.velocity.add(a)));
                vx = _mm512_fmadd_pd(vij, x_ij[a], vx);
            }
            let pi = monaghan_pi(vx, r2, rho_i, gather(idx, p.density), c_i, gather(idx, p.sound), valid, v, &visc_lanes);
            let mpi = _mm512_mul_pd(gather(idx, p.mass), pi);
            for a in 0..D {
                a_visc[a] = _mm512_fnmadd_pd(g[a], mpi, a_visc[a]);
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
    let st = own_factor_applied::<D>(p.factor, i, &s[D..2 * D], &s[..D]);
    let hg: [f64; D] = std::array::from_fn(|a| s[2 * D + a]);
    let av: [f64; D] = std::array::from_fn(|a| s[3 * D + a]);
    (st, hg, av)
}
