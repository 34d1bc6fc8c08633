//! AVX2 blocks of 4 pairs for the passes of `crate::simd` (the two updated-Lagrangian passes,
//! the two total-Lagrangian loops and the candidate scan of the neighbour search; x86-64 only;
//! that module's doc comment says what each pass does). Every function here needs AVX2 and
//! FMA: callers reach them only through a resolved [`super::Backend::Avx2`].
//!
//! The structure is that of `super::avx512` with 4 f64 lanes per 256-bit register: the same
//! 64-byte records (a block is 4 × 2 aligned loads and two 4×4 transposes), the same kernel
//! constants and branch-free kernel, the same list partition and kernel-factor array for pass 2.
//! What AVX2 lacks is done otherwise:
//!
//! - masks are vectors (all ones or zero per lane, from compares) applied by `and`/blend, and
//!   their 4 bits (`movemask`) drive the partition, which is scalar (no compress store), so a
//!   list ends up in exactly the order the AVX-512 loop leaves it in;
//! - 1/√ comes from the 12-bit single-precision estimate and three Newton steps, taken of
//!   S² = r²/h² (so the estimate stays inside the f32 range for any h): 1/r = (1/S)/h;
//! - Monaghan's 1/(q ρ̄) is one division per block;
//! - the few per-particle values outside the records are loaded lane by lane.
//!
//! The lane sums are reduced by a fixed tree (four sums at a time, `reduce4`), so results do
//! not depend on the number of threads; they differ from the AVX-512 sums only by round-off
//! (another summation order).
//!
//! - this file: kernel shapes and primitives (reciprocals, transpose, reductions, masks);
//! - `gradient.rs`: pass 1 (velocity gradient, list partition, kernel factors);
//! - `momentum.rs`: pass 2 (momentum and viscosity);
//! - `total_lagrangian.rs`: the two total-Lagrangian pair loops (all gathers by lane; 1/r of
//!   the hourglass term by a correctly rounded square root and division);
//! - `search.rs`: the candidate scan of the neighbour search;
//! - `tests.rs`: unit tests of the primitives against scalar arithmetic.

mod gradient;
mod momentum;
mod search;
#[cfg(test)]
mod tests;
mod total_lagrangian;

pub use gradient::velocity_gradient_sums_packed;
pub use momentum::momentum_sums_packed;
pub use search::select_within;
pub use total_lagrangian::{tl_deformation_rate_sums, tl_force_sums};

use super::{KernelConsts, PairSpacing, ViscConsts};
use std::arch::x86_64::*;

/// A kernel shape evaluated on 4 lanes: ∂W/∂r / r from S = r/h and 1/r (docs/theory.md, the
/// kernel of §2 in the form of `crate::simd::KernelConsts`).
pub trait Shape {
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    unsafe fn factor(s: __m256d, inv_r: __m256d, k: &Lanes) -> __m256d;
    /// W/C at S = r/h (`kernel::cubic_spline::shape`, `kernel::wendland_c2::shape`): the
    /// artificial stress's pair weight (7.2).
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    unsafe fn value(s: __m256d) -> __m256d;
}
pub struct Cubic;
pub struct Wendland;

impl Shape for Cubic {
    #[inline(always)]
    unsafe fn factor(s: __m256d, inv_r: __m256d, k: &Lanes) -> __m256d {
        let one = _mm256_set1_pd(1.0);
        let inner = _mm256_mul_pd(k.inner, _mm256_fmsub_pd(_mm256_set1_pd(12.0), s, _mm256_set1_pd(8.0)));
        let t = _mm256_max_pd(_mm256_sub_pd(one, s), _mm256_setzero_pd());
        let outer = _mm256_mul_pd(_mm256_mul_pd(k.outer, _mm256_mul_pd(t, t)), inv_r);
        let is_inner = _mm256_cmp_pd::<_CMP_LE_OQ>(s, _mm256_set1_pd(0.5));
        _mm256_blendv_pd(outer, inner, is_inner)
    }
    #[inline(always)]
    unsafe fn value(s: __m256d) -> __m256d {
        let t = _mm256_max_pd(_mm256_sub_pd(_mm256_set1_pd(1.0), s), _mm256_setzero_pd());
        let s2 = _mm256_mul_pd(s, s);
        // (2/3)(1 − 6S² + 6S³) and (4/3)(1 − S)³
        let inner = _mm256_mul_pd(
            _mm256_set1_pd(2.0 / 3.0),
            _mm256_fmadd_pd(_mm256_mul_pd(_mm256_set1_pd(6.0), s2), _mm256_sub_pd(s, _mm256_set1_pd(1.0)), _mm256_set1_pd(1.0)),
        );
        let outer = _mm256_mul_pd(_mm256_set1_pd(4.0 / 3.0), _mm256_mul_pd(_mm256_mul_pd(t, t), t));
        let is_inner = _mm256_cmp_pd::<_CMP_LE_OQ>(s, _mm256_set1_pd(0.5));
        _mm256_blendv_pd(outer, inner, is_inner)
    }
}

impl Shape for Wendland {
    #[inline(always)]
    unsafe fn factor(s: __m256d, _inv_r: __m256d, k: &Lanes) -> __m256d {
        let t = _mm256_max_pd(_mm256_sub_pd(_mm256_set1_pd(1.0), s), _mm256_setzero_pd());
        _mm256_mul_pd(k.inner, _mm256_mul_pd(_mm256_mul_pd(t, t), t))
    }
    #[inline(always)]
    unsafe fn value(s: __m256d) -> __m256d {
        let t = _mm256_max_pd(_mm256_sub_pd(_mm256_set1_pd(1.0), s), _mm256_setzero_pd());
        let t2 = _mm256_mul_pd(t, t);
        _mm256_mul_pd(_mm256_mul_pd(t2, t2), _mm256_fmadd_pd(_mm256_set1_pd(4.0), s, _mm256_set1_pd(1.0)))
    }
}

/// 1/√x to about 1 ulp for x inside the f32 normal range (the callers pass S² = r²/h²): the
/// 12-bit single-precision estimate and three Newton steps (relative error 3.7e-4 → 2e-7 →
/// 6e-14 → round-off); inf/NaN at x = 0, lanes the callers mask out.
#[inline(always)]
pub(super) unsafe fn rsqrt(x: __m256d) -> __m256d {
    let half_x = _mm256_mul_pd(_mm256_set1_pd(0.5), x);
    let c = _mm256_set1_pd(1.5);
    let mut y = _mm256_cvtps_pd(_mm_rsqrt_ps(_mm256_cvtpd_ps(x)));
    for _ in 0..3 {
        y = _mm256_mul_pd(y, _mm256_fnmadd_pd(half_x, _mm256_mul_pd(y, y), c));
    }
    y
}

/// S = r/h and 1/r from r² (lanes with r² = 0 hold inf/NaN; callers mask them out).
#[inline(always)]
pub(super) unsafe fn scaled_distance(r2: __m256d, k: &Lanes) -> (__m256d, __m256d) {
    let inv_h = k.inv_h;
    let s2 = _mm256_mul_pd(r2, _mm256_mul_pd(inv_h, inv_h));
    let inv_s = rsqrt(s2);
    (_mm256_mul_pd(s2, inv_s), _mm256_mul_pd(inv_s, inv_h))
}

/// Monaghan's Π_IJ on 4 lanes (`forces::MonaghanViscosity::pi`, docs/theory.md (6.1–6.2)) from
/// vx = v_IJ·x_IJ, r² and the pair's densities and sound speeds; zero in the lanes that do not
/// approach (vx ≥ 0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) unsafe fn monaghan_pi(
    vx: __m256d,
    r2: __m256d,
    rho_i: __m256d,
    rho_j: __m256d,
    c_i: __m256d,
    c_j: __m256d,
    v: &ViscConsts,
    k: &Lanes,
) -> __m256d {
    let half = _mm256_set1_pd(0.5);
    let q = _mm256_add_pd(r2, k.eps_l2);
    let rb = _mm256_mul_pd(half, _mm256_add_pd(rho_i, rho_j));
    let cb = _mm256_mul_pd(half, _mm256_add_pd(c_i, c_j));
    // One division for 1/q and 1/ρ̄.
    let inv = _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_mul_pd(q, rb));
    let inv_rb = _mm256_mul_pd(q, inv);
    let inv_q = _mm256_mul_pd(rb, inv);
    let mu = _mm256_mul_pd(_mm256_mul_pd(k.l, vx), inv_q);
    // (−α c̄ μ + β μ²)/ρ̄ = μ (β μ − α c̄)/ρ̄
    let pi =
        _mm256_mul_pd(_mm256_mul_pd(mu, _mm256_fmsub_pd(_mm256_set1_pd(v.beta), mu, _mm256_mul_pd(_mm256_set1_pd(v.alpha), cb))), inv_rb);
    let approaching = _mm256_cmp_pd::<_CMP_LT_OQ>(vx, _mm256_setzero_pd());
    _mm256_and_pd(approaching, pi)
}

/// Transposes 4 rows of 4 f64 (row l = lane l's fields) into 4 columns (column q = field q of
/// the 4 lanes).
#[inline(always)]
pub(super) unsafe fn transpose4(r: [__m256d; 4]) -> [__m256d; 4] {
    // t0 = [r0_0 r1_0 r0_2 r1_2], t1 = [r0_1 r1_1 r0_3 r1_3], t2, t3 the same for rows 2, 3.
    let t0 = _mm256_unpacklo_pd(r[0], r[1]);
    let t1 = _mm256_unpackhi_pd(r[0], r[1]);
    let t2 = _mm256_unpacklo_pd(r[2], r[3]);
    let t3 = _mm256_unpackhi_pd(r[2], r[3]);
    [
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
        _mm256_permute2f128_pd::<0x31>(t1, t3),
    ]
}

/// The 4 neighbour indices of block `c` of `list`, padded with `i` itself (whose r = 0 is
/// masked out).
#[inline(always)]
pub(super) fn block_indices(list: &[u32], c: usize, i: usize) -> [u32; 4] {
    let n = list.len();
    let mut j = [i as u32; 4];
    if c + 4 <= n {
        j.copy_from_slice(&list[c..c + 4]);
    } else {
        j[..n - c].copy_from_slice(&list[c..]);
    }
    j
}

/// The records of the 4 particles `j`, transposed to their 8 fields.
#[inline(always)]
pub(super) unsafe fn load_rows(rec: *const super::Record, j: &[u32; 4]) -> [__m256d; 8] {
    let p: [*const f64; 4] = std::array::from_fn(|l| rec.add(j[l] as usize) as *const f64);
    let lo = transpose4(std::array::from_fn(|l| _mm256_load_pd(p[l])));
    let hi = transpose4(std::array::from_fn(|l| _mm256_load_pd(p[l].add(4))));
    [lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]]
}

/// Entry `t` of the `stride` values per particle at `base`, for the 4 particles `j`.
#[inline(always)]
pub(super) unsafe fn gather(j: &[u32; 4], base: *const f64, stride: usize, t: usize) -> __m256d {
    _mm256_setr_pd(
        *base.add(j[0] as usize * stride + t),
        *base.add(j[1] as usize * stride + t),
        *base.add(j[2] as usize * stride + t),
        *base.add(j[3] as usize * stride + t),
    )
}

/// The bits (lane l → bit l) of the lanes of the block starting at entry `c` of an `n`-entry
/// list that hold entries.
#[inline(always)]
pub(super) fn tail_bits(n: usize, c: usize) -> u32 {
    if n - c >= 4 {
        0xf
    } else {
        (1u32 << (n - c)) - 1
    }
}

/// Lane sums of 4 vectors by a fixed tree: lane k of the result is the sum of v[k]'s lanes,
/// (v_0 + v_1) + (v_2 + v_3) in lane order.
#[inline(always)]
pub(super) unsafe fn reduce4(v: &[__m256d; 4]) -> __m256d {
    // [a0+a1, b0+b1, a2+a3, b2+b3] and the same for c, d.
    let ab = _mm256_hadd_pd(v[0], v[1]);
    let cd = _mm256_hadd_pd(v[2], v[3]);
    _mm256_add_pd(_mm256_permute2f128_pd::<0x20>(ab, cd), _mm256_permute2f128_pd::<0x31>(ab, cd))
}

/// The lane sums of the first `count` ≤ 16 vectors of `v`, in order (the rest are 0).
#[inline(always)]
pub(super) unsafe fn reduce_all(v: &[__m256d; 16], count: usize) -> [f64; 16] {
    let mut out = [0.0; 16];
    let mut q = 0;
    while q < count {
        let four: &[__m256d; 4] = &*(v.as_ptr().add(q) as *const [__m256d; 4]);
        _mm256_storeu_pd(out.as_mut_ptr().add(q), reduce4(four));
        q += 4;
    }
    out
}

/// x_I − x_J and r² for a block (the operations of `avx512::separation`, lane by lane, so both
/// backends and both passes agree on which pairs are inside the support).
#[inline(always)]
pub(super) unsafe fn separation<const D: usize>(xi: &[__m256d; D], f: &[__m256d; 8]) -> ([__m256d; D], __m256d) {
    let mut dx = [_mm256_setzero_pd(); D];
    let mut r2 = _mm256_setzero_pd();
    for a in 0..D {
        dx[a] = _mm256_sub_pd(xi[a], f[a]);
        r2 = _mm256_fmadd_pd(dx[a], dx[a], r2);
    }
    (dx, r2)
}

/// Lanes with 0 < r² < h²: real pairs inside the support (a lane mask).
#[inline(always)]
pub(super) unsafe fn active(r2: __m256d, k: &Lanes) -> __m256d {
    _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, k.h2), _mm256_cmp_pd::<_CMP_GT_OQ>(r2, _mm256_setzero_pd()))
}

/// Particle i's position and velocity from its record, each component broadcast to 4 lanes.
#[inline(always)]
pub(super) unsafe fn own_position_velocity<const D: usize>(own: &[f64; 8]) -> ([__m256d; D], [__m256d; D]) {
    (std::array::from_fn(|a| _mm256_set1_pd(own[a])), std::array::from_fn(|a| _mm256_set1_pd(own[D + a])))
}

/// The kernel and viscosity constants of a block's 4 pairs (those of `KernelConsts` and
/// `ViscConsts`, one value per lane): the scene's, broadcast, or those of each pair's h_IJ.
#[derive(Clone, Copy)]
pub struct Lanes {
    pub inv_h: __m256d,
    pub h2: __m256d,
    pub inner: __m256d,
    pub outer: __m256d,
    /// Monaghan's ℓ and 0.01 ℓ² (zero without viscosity).
    pub l: __m256d,
    pub eps_l2: __m256d,
}

impl Lanes {
    /// One support radius: the scene's constants in every lane.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[inline(always)]
    pub unsafe fn splat(k: &KernelConsts, v: &ViscConsts) -> Self {
        Lanes {
            inv_h: _mm256_set1_pd(k.inv_h),
            h2: _mm256_set1_pd(k.h2),
            inner: _mm256_set1_pd(k.inner),
            outer: _mm256_set1_pd(k.outer),
            l: _mm256_set1_pd(v.l),
            eps_l2: _mm256_set1_pd(v.eps_l2),
        }
    }
}

/// Where a block's constants come from.
pub(super) trait Support: Copy {
    /// # Safety
    /// The CPU must have AVX2 and FMA; every index in `j` is a particle.
    unsafe fn lanes(&self, j: &[u32; 4]) -> Lanes;
}

/// One support radius for every pair (the constants hoisted out of the loop).
#[derive(Clone, Copy)]
pub(super) struct Uniform(pub Lanes);

impl Support for Uniform {
    #[inline(always)]
    unsafe fn lanes(&self, _j: &[u32; 4]) -> Lanes {
        self.0
    }
}

/// h_IJ = ½(h_I + h_J) per lane (27.1), h_J loaded lane by lane, with the constants of
/// that h: 1/h (one division per block), h², the kernel factors and ℓ = ½h_IJ (as
/// `MonaghanViscosity::of_pair`).
#[derive(Clone, Copy)]
pub(super) struct PerPair<const D: usize> {
    pub support: *const f64,
    pub h_i: __m256d,
    pub inner: __m256d,
    pub outer: __m256d,
    pub viscous: __m256d,
}

impl<const D: usize> PerPair<D> {
    #[inline(always)]
    pub unsafe fn new(p: &PairSpacing<'_>, i: usize) -> Self {
        PerPair {
            support: p.support.as_ptr(),
            h_i: _mm256_set1_pd(p.support[i]),
            inner: _mm256_set1_pd(p.unit.inner),
            outer: _mm256_set1_pd(p.unit.outer),
            viscous: _mm256_set1_pd(if p.viscous { 1.0 } else { 0.0 }),
        }
    }

    /// The constants of h_IJ = ½(h_I + h_J) per lane.
    ///
    /// # Safety
    /// The CPU must have the backend's features.
    #[inline(always)]
    unsafe fn of_support(&self, h_j: __m256d) -> Lanes {
        // The operations of `PairKernel::support`: ½(h_I + h_J).
        let h = _mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_add_pd(self.h_i, h_j));
        let inv_h = _mm256_div_pd(_mm256_set1_pd(1.0), h);
        // inv_h^(D+1)
        let mut p = inv_h;
        for _ in 0..D {
            p = _mm256_mul_pd(p, inv_h);
        }
        let l = _mm256_mul_pd(self.viscous, _mm256_mul_pd(_mm256_set1_pd(0.5), h));
        Lanes {
            inv_h,
            h2: _mm256_mul_pd(h, h),
            inner: _mm256_mul_pd(_mm256_mul_pd(self.inner, p), inv_h),
            outer: _mm256_mul_pd(self.outer, p),
            l,
            eps_l2: _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(0.01), l), l),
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
    unsafe fn lanes(&self, j: &[u32; 4]) -> Lanes {
        let h_j = gather(j, self.support, 1, 0);
        self.of_support(h_j)
    }
}

/// xⁿ by square-and-multiply, the operations of `f64::powi` for n ≥ 1 (the artificial
/// stress's fⁿ, (7.2)).
#[inline(always)]
pub(super) unsafe fn powi(mut x: __m256d, mut n: u32) -> __m256d {
    let mut r = _mm256_set1_pd(1.0);
    loop {
        if n & 1 == 1 {
            r = _mm256_mul_pd(r, x);
        }
        n >>= 1;
        if n == 0 {
            return r;
        }
        x = _mm256_mul_pd(x, x);
    }
}
