//! AVX-512 blocks of 8 pairs for the passes of `crate::simd` (x86-64 only; that module's doc
//! comment says what each does). Every function here needs AVX-512F/VL, AVX2 and FMA: callers
//! reach them only through a resolved [`super::Backend::Avx512`].
//!
//! - this file: the kernel shapes and the primitives (reciprocals, transpose, reductions,
//!   blocks, masks) shared by the passes;
//! - `gradient.rs`: pass 1 (velocity gradient, list partition, kernel factors);
//! - `momentum.rs`: pass 2 (momentum and viscosity);
//! - `total_lagrangian.rs`: the two total-Lagrangian pair loops;
//! - `search.rs`: the candidate scan of the neighbour search;
//! - `tests.rs`: unit tests of the primitives against scalar arithmetic.

mod gradient;
mod momentum;
mod search;
#[cfg(test)]
mod tests;
mod total_lagrangian;

pub use gradient::{velocity_gradient_sums_packed, MAX_PARTITION};
pub use momentum::momentum_sums_packed;
pub use search::select_within;
pub use total_lagrangian::{tl_deformation_rate_sums, tl_force_sums, TlArrays};

use super::{KernelConsts, ViscConsts};
use std::arch::x86_64::*;

/// A kernel shape evaluated on 8 lanes: ∂W/∂r / r from S = r/h and 1/r.
pub trait Shape {
    /// # Safety
    /// The CPU must have AVX-512F.
    unsafe fn factor(s: __m512d, inv_r: __m512d, k: &Lanes) -> __m512d;
    /// W/C at S = r/h (`kernel::cubic_spline::shape`, `kernel::wendland_c2::shape`): the
    /// artificial stress's pair weight (7.2).
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    unsafe fn value(s: __m512d) -> __m512d;
}
pub struct Cubic;
pub struct Wendland;

impl Shape for Cubic {
    #[inline(always)]
    unsafe fn factor(s: __m512d, inv_r: __m512d, k: &Lanes) -> __m512d {
        let one = _mm512_set1_pd(1.0);
        let inner = _mm512_mul_pd(k.inner, _mm512_fmsub_pd(_mm512_set1_pd(12.0), s, _mm512_set1_pd(8.0)));
        let t = _mm512_max_pd(_mm512_sub_pd(one, s), _mm512_setzero_pd());
        let outer = _mm512_mul_pd(_mm512_mul_pd(k.outer, _mm512_mul_pd(t, t)), inv_r);
        let is_inner = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(s, _mm512_set1_pd(0.5));
        _mm512_mask_blend_pd(is_inner, outer, inner)
    }
    #[inline(always)]
    unsafe fn value(s: __m512d) -> __m512d {
        let t = _mm512_max_pd(_mm512_sub_pd(_mm512_set1_pd(1.0), s), _mm512_setzero_pd());
        let s2 = _mm512_mul_pd(s, s);
        // (2/3)(1 − 6S² + 6S³) and (4/3)(1 − S)³
        let inner = _mm512_mul_pd(
            _mm512_set1_pd(2.0 / 3.0),
            _mm512_fmadd_pd(_mm512_mul_pd(_mm512_set1_pd(6.0), s2), _mm512_sub_pd(s, _mm512_set1_pd(1.0)), _mm512_set1_pd(1.0)),
        );
        let outer = _mm512_mul_pd(_mm512_set1_pd(4.0 / 3.0), _mm512_mul_pd(_mm512_mul_pd(t, t), t));
        let is_inner = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(s, _mm512_set1_pd(0.5));
        _mm512_mask_blend_pd(is_inner, outer, inner)
    }
}

impl Shape for Wendland {
    #[inline(always)]
    unsafe fn factor(s: __m512d, _inv_r: __m512d, k: &Lanes) -> __m512d {
        let t = _mm512_max_pd(_mm512_sub_pd(_mm512_set1_pd(1.0), s), _mm512_setzero_pd());
        _mm512_mul_pd(k.inner, _mm512_mul_pd(_mm512_mul_pd(t, t), t))
    }
    #[inline(always)]
    unsafe fn value(s: __m512d) -> __m512d {
        let t = _mm512_max_pd(_mm512_sub_pd(_mm512_set1_pd(1.0), s), _mm512_setzero_pd());
        let t2 = _mm512_mul_pd(t, t);
        _mm512_mul_pd(_mm512_mul_pd(t2, t2), _mm512_fmadd_pd(_mm512_set1_pd(4.0), s, _mm512_set1_pd(1.0)))
    }
}

#[inline(always)]
pub(super) unsafe fn gather(idx: __m256i, base: *const f64) -> __m512d {
    _mm512_i32gather_pd::<8>(idx, base)
}

/// 1/√x to about 1 ulp: the 14-bit estimate and two Newton steps (inf/NaN at x = 0,
/// lanes the callers mask out).
#[inline(always)]
pub(super) unsafe fn rsqrt(x: __m512d) -> __m512d {
    let half_x = _mm512_mul_pd(_mm512_set1_pd(0.5), x);
    let c = _mm512_set1_pd(1.5);
    let mut y = _mm512_rsqrt14_pd(x);
    for _ in 0..2 {
        y = _mm512_mul_pd(y, _mm512_fnmadd_pd(half_x, _mm512_mul_pd(y, y), c));
    }
    y
}

/// 1/x to about 1 ulp: the 14-bit estimate and two Newton steps.
#[inline(always)]
pub(super) unsafe fn recip(x: __m512d) -> __m512d {
    let two = _mm512_set1_pd(2.0);
    let mut y = _mm512_rcp14_pd(x);
    for _ in 0..2 {
        y = _mm512_mul_pd(y, _mm512_fnmadd_pd(x, y, two));
    }
    y
}

/// Monaghan's Π_IJ on 8 lanes (`forces::MonaghanViscosity::pi`) from vx = v_IJ·x_IJ, r²
/// and the pair's densities and sound speeds, with ℓ and 0.01 ℓ² of `k` (the scene's, or each
/// pair's ½h_IJ); zero except in the lanes of `valid` that approach (vx < 0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) unsafe fn monaghan_pi(
    vx: __m512d,
    r2: __m512d,
    rho_i: __m512d,
    rho_j: __m512d,
    c_i: __m512d,
    c_j: __m512d,
    valid: __mmask8,
    v: &ViscConsts,
    k: &Lanes,
) -> __m512d {
    let half = _mm512_set1_pd(0.5);
    let q = _mm512_add_pd(r2, k.eps_l2);
    let rb = _mm512_mul_pd(half, _mm512_add_pd(rho_i, rho_j));
    let cb = _mm512_mul_pd(half, _mm512_add_pd(c_i, c_j));
    // One reciprocal for 1/q and 1/ρ̄.
    let inv = recip(_mm512_mul_pd(q, rb));
    let inv_rb = _mm512_mul_pd(q, inv);
    let inv_q = _mm512_mul_pd(rb, inv);
    let mu = _mm512_mul_pd(_mm512_mul_pd(k.l, vx), inv_q);
    // (−α c̄ μ + β μ²)/ρ̄ = μ (β μ − α c̄)/ρ̄
    let pi =
        _mm512_mul_pd(_mm512_mul_pd(mu, _mm512_fmsub_pd(_mm512_set1_pd(v.beta), mu, _mm512_mul_pd(_mm512_set1_pd(v.alpha), cb))), inv_rb);
    let approaching = valid & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(vx, _mm512_setzero_pd());
    _mm512_maskz_mov_pd(approaching, pi)
}

/// Transposes 8 rows of 8 f64 (row l = lane l's record) into 8 columns (column q = field q
/// of the 8 lanes).
#[inline(always)]
pub(super) unsafe fn transpose8(r: [__m512d; 8]) -> [__m512d; 8] {
    let t0 = _mm512_unpacklo_pd(r[0], r[1]);
    let t1 = _mm512_unpackhi_pd(r[0], r[1]);
    let t2 = _mm512_unpacklo_pd(r[2], r[3]);
    let t3 = _mm512_unpackhi_pd(r[2], r[3]);
    let t4 = _mm512_unpacklo_pd(r[4], r[5]);
    let t5 = _mm512_unpackhi_pd(r[4], r[5]);
    let t6 = _mm512_unpacklo_pd(r[6], r[7]);
    let t7 = _mm512_unpackhi_pd(r[6], r[7]);
    let lo = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
    let hi = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
    // u0 = [r0_0 r1_0 r2_0 r3_0 | r0_4 r1_4 r2_4 r3_4], u1 the same for fields 2 and 6, …
    let u0 = _mm512_permutex2var_pd(t0, lo, t2);
    let u1 = _mm512_permutex2var_pd(t0, hi, t2);
    let u2 = _mm512_permutex2var_pd(t1, lo, t3);
    let u3 = _mm512_permutex2var_pd(t1, hi, t3);
    let u4 = _mm512_permutex2var_pd(t4, lo, t6);
    let u5 = _mm512_permutex2var_pd(t4, hi, t6);
    let u6 = _mm512_permutex2var_pd(t5, lo, t7);
    let u7 = _mm512_permutex2var_pd(t5, hi, t7);
    [
        _mm512_shuffle_f64x2::<0x44>(u0, u4),
        _mm512_shuffle_f64x2::<0x44>(u2, u6),
        _mm512_shuffle_f64x2::<0x44>(u1, u5),
        _mm512_shuffle_f64x2::<0x44>(u3, u7),
        _mm512_shuffle_f64x2::<0xEE>(u0, u4),
        _mm512_shuffle_f64x2::<0xEE>(u2, u6),
        _mm512_shuffle_f64x2::<0xEE>(u1, u5),
        _mm512_shuffle_f64x2::<0xEE>(u3, u7),
    ]
}

/// The 8 neighbour indices of block `c` of `list`, padded with `i` itself (whose r = 0 is
/// masked out).
#[inline(always)]
pub(super) unsafe fn block_indices(list: &[u32], c: usize, i: usize) -> [u32; 8] {
    let n = list.len();
    let mut j = [i as u32; 8];
    if c + 8 <= n {
        j.copy_from_slice(&list[c..c + 8]);
    } else {
        j[..n - c].copy_from_slice(&list[c..]);
    }
    j
}

/// The records of the 8 particles `j`, transposed to fields.
#[inline(always)]
pub(super) unsafe fn load_rows(rec: *const super::Record, j: &[u32; 8]) -> [__m512d; 8] {
    let mut rows = [_mm512_setzero_pd(); 8];
    for l in 0..8 {
        rows[l] = _mm512_load_pd(rec.add(j[l] as usize) as *const f64);
    }
    transpose8(rows)
}

/// The lanes of the block starting at entry `c` of an `n`-entry list that hold entries.
#[inline(always)]
pub(super) fn tail_mask(n: usize, c: usize) -> __mmask8 {
    if n - c >= 8 {
        0xff
    } else {
        ((1u32 << (n - c)) - 1) as u8
    }
}

/// (X_I g + s)_a for the column-major D×D factor X_I at `factor` + i·D²: the momentum
/// loops sum Σ w_J (X_I + X_J)·g as X_I Σ w_J g + Σ w_J X_J g and apply X_I once here.
#[inline(always)]
pub(crate) unsafe fn own_factor_applied<const D: usize>(factor: *const f64, i: usize, g: &[f64], s: &[f64]) -> [f64; D] {
    let mut out = [0.0; D];
    for a in 0..D {
        let mut xi_g = 0.0;
        for b in 0..D {
            xi_g += *factor.add(i * D * D + b * D + a) * g[b];
        }
        out[a] = xi_g + s[a];
    }
    out
}

/// Lane sums of 8 vectors by a fixed tree: lane k of the result is the sum of v[k]'s lanes.
#[inline(always)]
pub(super) unsafe fn reduce8(v: &[__m512d; 8]) -> __m512d {
    // Pairwise within 128-bit lanes: [v_a (2L, 2L+1), v_b (2L, 2L+1)] in lane L.
    let pair = |a: __m512d, b: __m512d| _mm512_add_pd(_mm512_unpacklo_pd(a, b), _mm512_unpackhi_pd(a, b));
    let s01 = pair(v[0], v[1]);
    let s23 = pair(v[2], v[3]);
    let s45 = pair(v[4], v[5]);
    let s67 = pair(v[6], v[7]);
    // Then adjacent 128-bit lanes: [v_a, v_b] halves (0..4, 4..8) of a, then of b.
    let quad = |a: __m512d, b: __m512d| _mm512_add_pd(_mm512_shuffle_f64x2::<0x88>(a, b), _mm512_shuffle_f64x2::<0xDD>(a, b));
    let u0 = quad(s01, s23);
    let u1 = quad(s45, s67);
    quad(u0, u1)
}

/// The lane sums of the first `count` ≤ 16 vectors of `v`, in order.
#[inline(always)]
pub(super) unsafe fn reduce_all(v: &[__m512d; 16], count: usize) -> [f64; 16] {
    let mut out = [0.0; 16];
    let lo: &[__m512d; 8] = &*(v.as_ptr() as *const [__m512d; 8]);
    _mm512_storeu_pd(out.as_mut_ptr(), reduce8(lo));
    if count > 8 {
        let hi: &[__m512d; 8] = &*(v.as_ptr().add(8) as *const [__m512d; 8]);
        _mm512_storeu_pd(out.as_mut_ptr().add(8), reduce8(hi));
    }
    out
}

/// x_I − x_J and r² for a block (the same operations in both passes, so they agree on
/// which pairs are inside the support).
#[inline(always)]
pub(super) unsafe fn separation<const D: usize>(xi: &[__m512d; D], f: &[__m512d; 8]) -> ([__m512d; D], __m512d) {
    let mut dx = [_mm512_setzero_pd(); D];
    let mut r2 = _mm512_setzero_pd();
    for a in 0..D {
        dx[a] = _mm512_sub_pd(xi[a], f[a]);
        r2 = _mm512_fmadd_pd(dx[a], dx[a], r2);
    }
    (dx, r2)
}

/// Lanes with 0 < r² < h²: real pairs inside the support.
#[inline(always)]
pub(super) unsafe fn active(r2: __m512d, k: &Lanes) -> __mmask8 {
    _mm512_cmp_pd_mask::<_CMP_LT_OQ>(r2, k.h2) & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(r2, _mm512_setzero_pd())
}

/// The kernel and viscosity constants of a block's 8 pairs (those of `KernelConsts` and
/// `ViscConsts`, one value per lane): the scene's, broadcast, or those of each pair's h_IJ
/// (as `super::avx2::Lanes`).
#[derive(Clone, Copy)]
pub struct Lanes {
    pub inv_h: __m512d,
    pub h2: __m512d,
    pub inner: __m512d,
    pub outer: __m512d,
    /// Monaghan's ℓ and 0.01 ℓ² (zero without viscosity).
    pub l: __m512d,
    pub eps_l2: __m512d,
}

impl Lanes {
    /// One support radius: the scene's constants in every lane.
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    #[inline(always)]
    pub unsafe fn splat(k: &KernelConsts, v: &ViscConsts) -> Self {
        Lanes {
            inv_h: _mm512_set1_pd(k.inv_h),
            h2: _mm512_set1_pd(k.h2),
            inner: _mm512_set1_pd(k.inner),
            outer: _mm512_set1_pd(k.outer),
            l: _mm512_set1_pd(v.l),
            eps_l2: _mm512_set1_pd(v.eps_l2),
        }
    }
}

/// Where a block's constants come from.
pub(super) trait Support: Copy {
    /// # Safety
    /// The CPU must have AVX-512F and AVX2; every index in `idx` is a particle.
    unsafe fn lanes(&self, idx: __m256i) -> Lanes;
}

/// One support radius for every pair (the constants hoisted out of the loop).
#[derive(Clone, Copy)]
pub(super) struct Uniform(pub Lanes);

impl Support for Uniform {
    #[inline(always)]
    unsafe fn lanes(&self, _idx: __m256i) -> Lanes {
        self.0
    }
}

/// h_IJ = ½(h_I + h_J) per lane (27.1), h_J gathered, with the constants of that h: 1/h (one
/// division per block), h², the kernel factors and ℓ = ½h_IJ — the operations of
/// `super::avx2::PerPair`, lane for lane, so both backends give the plain loop's constants.
#[derive(Clone, Copy)]
pub(super) struct PerPair<const D: usize> {
    pub support: *const f64,
    pub h_i: __m512d,
    pub inner: __m512d,
    pub outer: __m512d,
    pub viscous: __m512d,
}

impl<const D: usize> PerPair<D> {
    /// # Safety
    /// The CPU must have AVX-512F; `p.support` holds particle i's h.
    #[inline(always)]
    pub unsafe fn new(p: &super::PairSpacing<'_>, i: usize) -> Self {
        PerPair {
            support: p.support.as_ptr(),
            h_i: _mm512_set1_pd(p.support[i]),
            inner: _mm512_set1_pd(p.unit.inner),
            outer: _mm512_set1_pd(p.unit.outer),
            viscous: _mm512_set1_pd(if p.viscous { 1.0 } else { 0.0 }),
        }
    }

    /// The constants of h_IJ = ½(h_I + h_J) per lane.
    ///
    /// # Safety
    /// The CPU must have the backend's features.
    #[inline(always)]
    unsafe fn of_support(&self, h_j: __m512d) -> Lanes {
        // The operations of `PairKernel::support`: ½(h_I + h_J).
        let h = _mm512_mul_pd(_mm512_set1_pd(0.5), _mm512_add_pd(self.h_i, h_j));
        let inv_h = _mm512_div_pd(_mm512_set1_pd(1.0), h);
        // inv_h^(D+1)
        let mut p = inv_h;
        for _ in 0..D {
            p = _mm512_mul_pd(p, inv_h);
        }
        let l = _mm512_mul_pd(self.viscous, _mm512_mul_pd(_mm512_set1_pd(0.5), h));
        Lanes {
            inv_h,
            h2: _mm512_mul_pd(h, h),
            inner: _mm512_mul_pd(_mm512_mul_pd(self.inner, p), inv_h),
            outer: _mm512_mul_pd(self.outer, p),
            l,
            eps_l2: _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(0.01), l), l),
        }
    }

    /// The constants of pairs whose h_J is particle I's own: [`Self::of_support`] with h_J = h_I
    /// in every lane, the same bits as the per-lane path gives such pairs.
    ///
    /// # Safety
    /// The CPU must have the backend's features.
    #[inline(always)]
    pub unsafe fn own(&self) -> Lanes {
        self.of_support(self.h_i)
    }
}

impl<const D: usize> Support for PerPair<D> {
    #[inline(always)]
    unsafe fn lanes(&self, idx: __m256i) -> Lanes {
        let h_j = gather(idx, self.support);
        self.of_support(h_j)
    }
}

/// The 8 neighbour indices of block `c` of `list` as a vector (padded with `i`), with the
/// mask of the real lanes.
#[inline(always)]
pub(super) unsafe fn block_index_vector(list: &[u32], c: usize, i: usize) -> (__m256i, __mmask8) {
    let lanes = tail_mask(list.len(), c);
    let idx = _mm256_mask_loadu_epi32(_mm256_set1_epi32(i as i32), lanes, list.as_ptr().add(c) as *const i32);
    (idx, lanes)
}

/// Index × `k` for the gathers of per-particle arrays with k values per particle, by
/// shifts for the k of D ≤ 3 (a 32-bit multiply has 10 cycles of latency).
#[inline(always)]
pub(super) unsafe fn scaled(idx: __m256i, k: usize) -> __m256i {
    match k {
        1 => idx,
        2 => _mm256_slli_epi32::<1>(idx),
        3 => _mm256_add_epi32(_mm256_slli_epi32::<1>(idx), idx),
        4 => _mm256_slli_epi32::<2>(idx),
        9 => _mm256_add_epi32(_mm256_slli_epi32::<3>(idx), idx),
        _ => _mm256_mullo_epi32(idx, _mm256_set1_epi32(k as i32)),
    }
}

/// Particle i's position and velocity from its record, each component broadcast to 8 lanes.
#[inline(always)]
pub(super) unsafe fn own_position_velocity<const D: usize>(own: &[f64; 8]) -> ([__m512d; D], [__m512d; D]) {
    (std::array::from_fn(|a| _mm512_set1_pd(own[a])), std::array::from_fn(|a| _mm512_set1_pd(own[D + a])))
}

/// The per-component reference gradients of the block of pairs starting at entry `c` (padding
/// lanes read nothing and hold zero).
#[inline(always)]
pub(super) unsafe fn block_gradient<const D: usize>(grad: &[*const f64; D], c: usize, lanes: __mmask8) -> [__m512d; D] {
    std::array::from_fn(|b| _mm512_maskz_loadu_pd(lanes, grad[b].add(c)))
}

/// xⁿ by square-and-multiply, the operations of `f64::powi` for n ≥ 1 (the artificial
/// stress's fⁿ, (7.2)).
#[inline(always)]
pub(super) unsafe fn powi(mut x: __m512d, mut n: u32) -> __m512d {
    let mut r = _mm512_set1_pd(1.0);
    loop {
        if n & 1 == 1 {
            r = _mm512_mul_pd(r, x);
        }
        n >>= 1;
        if n == 0 {
            return r;
        }
        x = _mm512_mul_pd(x, x);
    }
}
