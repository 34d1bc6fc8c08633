//! AVX-512 blocks of 8 pairs for the passes of `crate::simd` (x86-64 only; the module's doc
//! comment says what each does). Every function here needs AVX-512F/VL, AVX2 and FMA: callers
//! reach them only through a resolved [`super::Backend::Avx512`].

use super::{KernelConsts, ViscConsts};
use std::arch::x86_64::*;

/// A kernel shape evaluated on 8 lanes: ∂W/∂r / r from S = r/h and 1/r.
pub trait Shape {
    /// # Safety
    /// The CPU must have AVX-512F.
    unsafe fn factor(s: __m512d, inv_r: __m512d, k: &KernelConsts) -> __m512d;
}
pub struct Cubic;
pub struct Wendland;

impl Shape for Cubic {
    #[inline(always)]
    unsafe fn factor(s: __m512d, inv_r: __m512d, k: &KernelConsts) -> __m512d {
        let one = _mm512_set1_pd(1.0);
        let inner = _mm512_mul_pd(_mm512_set1_pd(k.inner), _mm512_fmsub_pd(_mm512_set1_pd(12.0), s, _mm512_set1_pd(8.0)));
        let t = _mm512_max_pd(_mm512_sub_pd(one, s), _mm512_setzero_pd());
        let outer = _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(k.outer), _mm512_mul_pd(t, t)), inv_r);
        let is_inner = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(s, _mm512_set1_pd(0.5));
        _mm512_mask_blend_pd(is_inner, outer, inner)
    }
}

impl Shape for Wendland {
    #[inline(always)]
    unsafe fn factor(s: __m512d, _inv_r: __m512d, k: &KernelConsts) -> __m512d {
        let t = _mm512_max_pd(_mm512_sub_pd(_mm512_set1_pd(1.0), s), _mm512_setzero_pd());
        _mm512_mul_pd(_mm512_set1_pd(k.inner), _mm512_mul_pd(_mm512_mul_pd(t, t), t))
    }
}

#[inline(always)]
unsafe fn gather(idx: __m256i, base: *const f64) -> __m512d {
    _mm512_i32gather_pd::<8>(idx, base)
}

/// 1/√x to about 1 ulp: the 14-bit estimate and two Newton steps (inf/NaN at x = 0,
/// lanes the callers mask out).
#[inline(always)]
unsafe fn rsqrt(x: __m512d) -> __m512d {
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
unsafe fn recip(x: __m512d) -> __m512d {
    let two = _mm512_set1_pd(2.0);
    let mut y = _mm512_rcp14_pd(x);
    for _ in 0..2 {
        y = _mm512_mul_pd(y, _mm512_fnmadd_pd(x, y, two));
    }
    y
}

/// Monaghan's Π_IJ on 8 lanes (`forces::MonaghanViscosity::pi`) from vx = v_IJ·x_IJ, r²
/// and the pair's densities and sound speeds; zero except in the lanes of `valid` that
/// approach (vx < 0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn monaghan_pi(
    vx: __m512d,
    r2: __m512d,
    rho_i: __m512d,
    rho_j: __m512d,
    c_i: __m512d,
    c_j: __m512d,
    valid: __mmask8,
    v: &ViscConsts,
) -> __m512d {
    let half = _mm512_set1_pd(0.5);
    let q = _mm512_add_pd(r2, _mm512_set1_pd(v.eps_l2));
    let rb = _mm512_mul_pd(half, _mm512_add_pd(rho_i, rho_j));
    let cb = _mm512_mul_pd(half, _mm512_add_pd(c_i, c_j));
    // One reciprocal for 1/q and 1/ρ̄.
    let inv = recip(_mm512_mul_pd(q, rb));
    let inv_rb = _mm512_mul_pd(q, inv);
    let inv_q = _mm512_mul_pd(rb, inv);
    let mu = _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(v.l), vx), inv_q);
    // (−α c̄ μ + β μ²)/ρ̄ = μ (β μ − α c̄)/ρ̄
    let pi =
        _mm512_mul_pd(_mm512_mul_pd(mu, _mm512_fmsub_pd(_mm512_set1_pd(v.beta), mu, _mm512_mul_pd(_mm512_set1_pd(v.alpha), cb))), inv_rb);
    let approaching = valid & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(vx, _mm512_setzero_pd());
    _mm512_maskz_mov_pd(approaching, pi)
}

/// Transposes 8 rows of 8 f64 (row l = lane l's record) into 8 columns (column q = field q
/// of the 8 lanes).
#[inline(always)]
unsafe fn transpose8(r: [__m512d; 8]) -> [__m512d; 8] {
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
unsafe fn block_indices(list: &[u32], c: usize, i: usize) -> [u32; 8] {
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
unsafe fn load_rows(rec: *const super::Record, j: &[u32; 8]) -> [__m512d; 8] {
    let mut rows = [_mm512_setzero_pd(); 8];
    for l in 0..8 {
        rows[l] = _mm512_load_pd(rec.add(j[l] as usize) as *const f64);
    }
    transpose8(rows)
}

/// The lanes of the block starting at entry `c` of an `n`-entry list that hold entries.
#[inline(always)]
fn tail_mask(n: usize, c: usize) -> __mmask8 {
    if n - c >= 8 {
        0xff
    } else {
        ((1u32 << (n - c)) - 1) as u8
    }
}

/// (X_I g + s)_a for the column-major D×D factor X_I at `factor` + i·D²: the momentum
/// loops sum Σ w_J (X_I + X_J)·g as X_I Σ w_J g + Σ w_J X_J g and apply X_I once here.
#[inline(always)]
unsafe fn own_factor_applied<const D: usize>(factor: *const f64, i: usize, g: &[f64], s: &[f64]) -> [f64; D] {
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
unsafe fn reduce8(v: &[__m512d; 8]) -> __m512d {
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
unsafe fn reduce_all(v: &[__m512d; 16], count: usize) -> [f64; 16] {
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
unsafe fn separation<const D: usize>(xi: &[__m512d; D], f: &[__m512d; 8]) -> ([__m512d; D], __m512d) {
    let mut dx = [_mm512_setzero_pd(); D];
    let mut r2 = _mm512_setzero_pd();
    for a in 0..D {
        dx[a] = _mm512_sub_pd(xi[a], f[a]);
        r2 = _mm512_fmadd_pd(dx[a], dx[a], r2);
    }
    (dx, r2)
}

/// Longest list that pass 1 partitions (its skin entries wait in a stack buffer); longer
/// lists are left as they are and reported as all active.
pub const MAX_PARTITION: usize = 256;

/// Pass 1 sums of particle i from packed records: (Σ V_J (v_J − v_I) ⊗ ∇W,
/// −Σ V_J x_IJ ⊗ ∇W, −Σ m_J (v_J − v_I)·∇W), matrices as [row][column], and the number of
/// neighbours inside the support, which it moves to the front of `list` (order kept within
/// both parts). The correction sum is symmetric, so only its upper triangle is accumulated.
///
/// With a non-null `cache` (room for `list.len()` values) it also stores each pair's kernel
/// factor ∂W/∂r / r at the pair's new position in the list (0 for pairs outside the
/// support), for the momentum pass of the same positions.
///
/// # Safety
/// The CPU must have AVX-512F/VL, AVX2 and FMA; `rec` holds an aligned record (x, v, m, V)
/// for `i` and every index in `list`; `cache` is null or valid for `list.len()` writes;
/// D ≤ 3.
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
pub unsafe fn velocity_gradient_sums_packed<const D: usize, K: Shape>(
    i: usize,
    list: &mut [u32],
    rec: *const super::Record,
    cache: *mut f64,
    k: &KernelConsts,
) -> ([[f64; D]; D], [[f64; D]; D], f64, usize) {
    let zero = _mm512_setzero_pd();
    let own = &(*rec.add(i)).0;
    let mut xi = [zero; D];
    let mut vi = [zero; D];
    for a in 0..D {
        xi[a] = _mm512_set1_pd(own[a]);
        vi[a] = _mm512_set1_pd(own[D + a]);
    }
    let mut l = [[zero; D]; D];
    let mut m = [[zero; D]; D];
    let mut drho = zero;
    let inv_h = _mm512_set1_pd(k.inv_h);
    let n = list.len();
    let partition = n <= MAX_PARTITION;
    // Uninitialised: only the n_rest entries written by the compress stores are read.
    let mut rest = [std::mem::MaybeUninit::<u32>::uninit(); MAX_PARTITION];
    let (mut n_active, mut n_rest) = (0usize, 0usize);
    let mut c = 0;
    while c < n {
        let j = block_indices(list, c, i);
        let f = load_rows(rec, &j);
        let lanes = tail_mask(n, c);
        c += 8;
        let (dx, r2) = separation::<D>(&xi, &f);
        let mask = active(r2, k);
        let block_start = n_active;
        if partition {
            // The block is in registers and n_active + its count ≤ c: the in-place store
            // overwrites only entries already read (the skin ones among them are in `rest`).
            let idx = _mm256_loadu_si256(j.as_ptr() as *const __m256i);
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
        let w = K::factor(_mm512_mul_pd(r, inv_h), inv_r, k);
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

/// Lanes with 0 < r² < h²: real pairs inside the support.
#[inline(always)]
unsafe fn active(r2: __m512d, k: &KernelConsts) -> __mmask8 {
    _mm512_cmp_pd_mask::<_CMP_LT_OQ>(r2, _mm512_set1_pd(k.h2)) & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(r2, _mm512_setzero_pd())
}

/// Pass 2 sums of particle i: (Σ w_J (X_I + X_J)·∇W, −Σ m_J Π_IJ ∇W), over `list` (the
/// active prefix from pass 1, or a whole list). X is column-major D×D per particle
/// (nalgebra's layout). Without `VISC` the second sum is zero. With `XREC` X (then w, c in
/// 2D) comes from the records `xrec`, without it (large scenes, to save their memory) it is
/// gathered from `factor`, `weight` and `sound`.
///
/// With `CACHED` the kernel factors come from `cache` (what pass 1 stored for these
/// positions, one per entry of `list`) instead of being evaluated again: the same values,
/// so the same sums, without the square root and the kernel per pair.
///
/// # Safety
/// The CPU must have AVX-512F/VL, AVX2 and FMA; for `i` and every index in `list`, `rec`
/// holds the record x, v, m, ρ (current ρ) and, with `XREC`, `xrec` the record X (then w, c
/// in 2D); `factor` holds D² values, `weight` and `sound` one per particle; with `CACHED`,
/// `cache` holds `list.len()` kernel factors; indices·D² < 2³¹; D ≤ 3.
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub unsafe fn momentum_sums_packed<const D: usize, K: Shape, const VISC: bool, const XREC: bool, const CACHED: bool>(
    i: usize,
    list: &[u32],
    cache: *const f64,
    rec: *const super::Record,
    xrec: *const super::Record,
    factor: *const f64,
    weight: *const f64,
    sound: *const f64,
    k: &KernelConsts,
    v: &ViscConsts,
) -> ([f64; D], [f64; D]) {
    let zero = _mm512_setzero_pd();
    let own = &(*rec.add(i)).0;
    let mut xi = [zero; D];
    let mut vi = [zero; D];
    for a in 0..D {
        xi[a] = _mm512_set1_pd(own[a]);
        vi[a] = _mm512_set1_pd(own[D + a]);
    }
    let rho_i = _mm512_set1_pd(own[2 * D + 1]);
    let c_i = _mm512_set1_pd(*sound.add(i));
    let mut acc = [zero; D];
    let mut gsum = [zero; D];
    let mut num = [zero; D];
    let inv_h = _mm512_set1_pd(k.inv_h);
    let mut c = 0;
    while c < list.len() {
        let j = block_indices(list, c, i);
        let lanes = tail_mask(list.len(), c);
        let cached_fk = if CACHED { _mm512_maskz_loadu_pd(lanes, cache.add(c)) } else { zero };
        c += 8;
        let f = load_rows(rec, &j);
        let g = if XREC { load_rows(xrec, &j) } else { [zero; 8] };
        let idx = _mm256_loadu_si256(j.as_ptr() as *const __m256i);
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
            _mm512_mul_pd(monaghan_pi(vx, r2, rho_i, f[2 * D + 1], c_i, cj, 0xff, v), f[2 * D])
        } else {
            zero
        };
        let fk = if CACHED {
            cached_fk
        } else {
            let inv_r = rsqrt(r2);
            let r = _mm512_mul_pd(r2, inv_r);
            _mm512_maskz_mov_pd(active(r2, k), K::factor(_mm512_mul_pd(r, inv_h), inv_r, k))
        };
        let gw = _mm512_mul_pd(fk, wj);
        // Σ w_J (X_I + X_J) g = X_I Σ w_J g + Σ w_J X_J g: X_I applied once after the loop.
        for b in 0..D {
            let gb = _mm512_mul_pd(dx[b], gw);
            gsum[b] = _mm512_add_pd(gsum[b], gb);
            for a in 0..D {
                acc[a] = _mm512_fmadd_pd(x_entry(b * D + a), gb, acc[a]);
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
    }
    let s = reduce_all(&vs, 3 * D);
    let ao = own_factor_applied::<D>(factor, i, &s[D..2 * D], &s[..D]);
    let no: [f64; D] = std::array::from_fn(|a| s[2 * D + a]);
    (ao, no)
}

/// The 8 neighbour indices of block `c` of `list` as a vector (padded with `i`), with the
/// mask of the real lanes.
#[inline(always)]
unsafe fn block_index_vector(list: &[u32], c: usize, i: usize) -> (__m256i, __mmask8) {
    let lanes = tail_mask(list.len(), c);
    let idx = _mm256_mask_loadu_epi32(_mm256_set1_epi32(i as i32), lanes, list.as_ptr().add(c) as *const i32);
    (idx, lanes)
}

/// Index × `k` for the gathers of per-particle arrays with k values per particle, by
/// shifts for the k of D ≤ 3 (a 32-bit multiply has 10 cycles of latency).
#[inline(always)]
unsafe fn scaled(idx: __m256i, k: usize) -> __m256i {
    match k {
        1 => idx,
        2 => _mm256_slli_epi32::<1>(idx),
        3 => _mm256_add_epi32(_mm256_slli_epi32::<1>(idx), idx),
        4 => _mm256_slli_epi32::<2>(idx),
        9 => _mm256_add_epi32(_mm256_slli_epi32::<3>(idx), idx),
        _ => _mm256_mullo_epi32(idx, _mm256_set1_epi32(k as i32)),
    }
}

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
        let mut g = [zero; D];
        for b in 0..D {
            // Padding lanes read no gradient: they add zero.
            g[b] = _mm512_maskz_loadu_pd(lanes, grad[b].add(c));
        }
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
}

// SAFETY: read-only pointers into slices that outlive the parallel loop using them.
unsafe impl Send for TlArrays {}
unsafe impl Sync for TlArrays {}

/// Total-Lagrangian force sums of particle i: (Σ_J V₀_J (X_I + X_J) ∇₀W_IJ, the hourglass
/// force Σ_J ½ αE_I w_IJ [((F_I + F_J) X_IJ − 2 x_IJ)·x̂_IJ] x̂_IJ, −Σ_J m_J Π_IJ ∇₀W_IJ), the
/// sums of `total_lagrangian::TotalLagrangian::accelerations` in blocks of 8 pairs.
/// `hg_weight` is w_IJ per pair (from i's first pair), `hg_modulus` αE_I. Without `HG`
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
    let (mut acc, mut gsum, mut f_num, mut a_visc) = ([zero; D], [zero; D], [zero; D], [zero; D]);
    let mut c = 0;
    while c < list.len() {
        let (idx, lanes) = block_index_vector(list, c, i);
        let mut g = [zero; D];
        for b in 0..D {
            g[b] = _mm512_maskz_loadu_pd(lanes, grad[b].add(c));
        }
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
            let coef = _mm512_mul_pd(_mm512_mul_pd(half_hg, hw), t);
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
            let pi = monaghan_pi(vx, r2, rho_i, gather(idx, p.density), c_i, gather(idx, p.sound), valid, v);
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

/// Unit tests of the primitives against scalar arithmetic. Each test needs AVX-512: on a CPU
/// without it, it says so on stderr (SKIPPED) and returns, and fails instead with
/// `SPHSOLID_REQUIRE_AVX512=1`. The checks run inside `#[target_feature]` functions, as the
/// solver's own loops do.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, KernelKind};
    use crate::math::Vector;
    use crate::simd::{Backend, KernelConsts, Record};

    fn available(what: &str) -> bool {
        if Backend::avx512_available() {
            return true;
        }
        assert!(std::env::var("SPHSOLID_REQUIRE_AVX512").map_or(true, |v| v != "1"), "{what}: no AVX-512 on this CPU");
        eprintln!("SKIPPED {what}: this CPU has no AVX-512; nothing was tested");
        false
    }

    fn lanes(v: __m512d) -> [f64; 8] {
        let mut out = [0.0; 8];
        // SAFETY: an unaligned store of 8 f64 into a local array (AVX-512F checked by callers).
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), v) };
        out
    }

    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    unsafe fn transposed(rows: &[[f64; 8]; 8]) -> [[f64; 8]; 8] {
        let r: [__m512d; 8] = std::array::from_fn(|l| _mm512_loadu_pd(rows[l].as_ptr()));
        let t = transpose8(r);
        std::array::from_fn(|q| lanes(t[q]))
    }

    #[test]
    fn transpose8_swaps_rows_and_columns() {
        if !available("transpose8") {
            return;
        }
        let rows: [[f64; 8]; 8] = std::array::from_fn(|l| std::array::from_fn(|q| (10 * l + q) as f64));
        // SAFETY: AVX-512 checked above.
        let cols = unsafe { transposed(&rows) };
        for q in 0..8 {
            for l in 0..8 {
                assert_eq!(cols[q][l], rows[l][q], "field {q} of lane {l}");
            }
        }
    }

    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    unsafe fn reduced(v: &[[f64; 8]; 16], count: usize) -> ([f64; 8], [f64; 16]) {
        let regs: [__m512d; 16] = std::array::from_fn(|k| _mm512_loadu_pd(v[k].as_ptr()));
        let first: &[__m512d; 8] = &*(regs.as_ptr() as *const [__m512d; 8]);
        (lanes(reduce8(first)), reduce_all(&regs, count))
    }

    /// Lane k of reduce8 is the sum of vector k's lanes, by a fixed tree: exact for integers,
    /// and the same bits whatever else is in the other vectors.
    #[test]
    fn reductions_sum_each_vector() {
        if !available("reduce8") {
            return;
        }
        let v: [[f64; 8]; 16] = std::array::from_fn(|k| std::array::from_fn(|l| (100 * k + l) as f64));
        // SAFETY: AVX-512 checked above.
        let (eight, all) = unsafe { reduced(&v, 16) };
        for k in 0..16 {
            let expect: f64 = v[k].iter().sum();
            if k < 8 {
                assert_eq!(eight[k], expect);
            }
            assert_eq!(all[k], expect);
        }
        // Only the first `count` sums are formed.
        // SAFETY: as above.
        let (_, part) = unsafe { reduced(&v, 8) };
        assert!(part[8..].iter().all(|&s| s == 0.0));
    }

    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    unsafe fn reciprocals(x: &[f64; 8]) -> ([f64; 8], [f64; 8]) {
        let v = _mm512_loadu_pd(x.as_ptr());
        (lanes(rsqrt(v)), lanes(recip(v)))
    }

    /// The estimate-and-Newton reciprocals are within a few ulp of the correctly rounded ones
    /// over 600 orders of magnitude.
    #[test]
    fn reciprocal_estimates_are_accurate_to_a_few_ulp() {
        if !available("rsqrt/recip") {
            return;
        }
        let mut worst = (0.0f64, 0.0f64);
        for e in -300..300 {
            let x: [f64; 8] = std::array::from_fn(|l| (1.0 + 0.123 * l as f64) * 10f64.powi(e));
            // SAFETY: AVX-512 checked above.
            let (rs, rc) = unsafe { reciprocals(&x) };
            for l in 0..8 {
                worst.0 = worst.0.max((rs[l] * x[l].sqrt() - 1.0).abs());
                worst.1 = worst.1.max((rc[l] * x[l] - 1.0).abs());
            }
        }
        assert!(worst.0 < 4.0 * f64::EPSILON && worst.1 < 4.0 * f64::EPSILON, "rsqrt {:e}, recip {:e}", worst.0, worst.1);
    }

    #[test]
    fn tail_masks_and_block_indices_cover_the_list() {
        assert_eq!(tail_mask(8, 0), 0xff);
        assert_eq!(tail_mask(20, 8), 0xff);
        assert_eq!(tail_mask(20, 16), 0b1111);
        assert_eq!(tail_mask(1, 0), 0b1);
        let list: Vec<u32> = (100..111).collect();
        // SAFETY: plain array code.
        let (a, b) = unsafe { (block_indices(&list, 0, 7), block_indices(&list, 8, 7)) };
        assert_eq!(a, [100, 101, 102, 103, 104, 105, 106, 107]);
        assert_eq!(b, [108, 109, 110, 7, 7, 7, 7, 7], "the tail is padded with the particle itself");
    }

    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    unsafe fn pass1(
        i: usize,
        list: &mut [u32],
        rec: &[Record],
        cache: &mut [f64],
        k: &KernelConsts,
    ) -> ([[f64; 3]; 3], [[f64; 3]; 3], f64, usize) {
        velocity_gradient_sums_packed::<3, Cubic>(i, list, rec.as_ptr(), cache.as_mut_ptr(), k)
    }

    /// A particle and a scatter of neighbours, some inside the support, some in the skin:
    /// pass 1 moves the inside ones to the front in their order, then the skin ones in theirs,
    /// returns their number, stores each one's kernel factor, and its sums equal the scalar
    /// sums over the same pairs (docs/theory.md (4.1), (4.2), (4.4)) to round-off. Lists longer
    /// than `MAX_PARTITION` keep their order and report every entry as active.
    #[test]
    fn pass1_partitions_the_list_and_sums_like_the_scalar_loop() {
        if !available("velocity_gradient_sums_packed") {
            return;
        }
        let h = 1.0;
        let kernel = Kernel::<3>::new(KernelKind::CubicSpline, h);
        let consts = KernelConsts::from(&kernel);
        for n_neighbours in [5usize, 8, 13, 40, MAX_PARTITION + 3] {
            // Deterministic pseudo-random positions in [−1.2, 1.2]³ (some beyond h = 1).
            let mut state = 0x9e37_79b9_7f4a_7c15u64 ^ n_neighbours as u64;
            let mut next = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            let n = n_neighbours + 1;
            let x: Vec<Vector<3>> =
                (0..n).map(|j| if j == 0 { Vector::<3>::zeros() } else { Vector::<3>::from_fn(|_, _| 2.4 * next() - 1.2) }).collect();
            let v: Vec<Vector<3>> = (0..n).map(|_| Vector::<3>::from_fn(|_, _| next() - 0.5)).collect();
            let m: Vec<f64> = (0..n).map(|_| 1.0 + next()).collect();
            let rho: Vec<f64> = (0..n).map(|_| 2.0 + next()).collect();
            let rec: Vec<Record> = (0..n)
                .map(|j| {
                    let mut r = Record::default();
                    for a in 0..3 {
                        r.0[a] = x[j][a];
                        r.0[3 + a] = v[j][a];
                    }
                    r.0[6] = m[j];
                    r.0[7] = m[j] / rho[j];
                    r
                })
                .collect();
            let original: Vec<u32> = (1..n as u32).collect();
            let mut list = original.clone();
            let mut cache = vec![f64::NAN; list.len()];
            // SAFETY: AVX-512 checked above; records for every index; cache sized to the list.
            let (l, mm, drho, n_active) = unsafe { pass1(0, &mut list, &rec, &mut cache, &consts) };
            let inside = |j: u32| {
                let r = x[j as usize].norm();
                r > 0.0 && r < h
            };
            let expect_active: Vec<u32> = original.iter().copied().filter(|&j| inside(j)).collect();
            if n_neighbours <= MAX_PARTITION {
                let expect: Vec<u32> = expect_active.iter().copied().chain(original.iter().copied().filter(|&j| !inside(j))).collect();
                assert_eq!(list, expect, "{n_neighbours} neighbours: inside first, then the skin, each in order");
                assert_eq!(n_active, expect_active.len());
            } else {
                assert_eq!(list, original, "a list above MAX_PARTITION keeps its order");
                assert_eq!(n_active, list.len());
            }
            // Scalar sums over the same pairs.
            let mut ls = [[0.0; 3]; 3];
            let mut ms = [[0.0; 3]; 3];
            let mut drs = 0.0;
            for (k, &j) in list.iter().enumerate() {
                let j = j as usize;
                let x_ij = x[0] - x[j];
                let r = x_ij.norm();
                let g = kernel.gradient(&x_ij, r);
                let vol = m[j] / rho[j];
                let v_ji = v[j] - v[0];
                if inside(j as u32) {
                    let factor = if r > 0.0 { g.norm() / r } else { 0.0 };
                    let stored = cache[k].abs();
                    assert!((stored - factor).abs() <= 1e-14 * factor.max(1.0), "kernel factor of pair {k}: {stored} vs {factor}");
                }
                for a in 0..3 {
                    for b in 0..3 {
                        ls[a][b] += v_ji[a] * vol * g[b];
                        ms[a][b] -= x_ij[a] * vol * g[b];
                    }
                }
                drs -= m[j] * v_ji.dot(&g);
            }
            let scale = ls.iter().flatten().chain(ms.iter().flatten()).fold(drs.abs(), |s, v| s.max(v.abs()));
            for a in 0..3 {
                for b in 0..3 {
                    assert!((l[a][b] - ls[a][b]).abs() <= 1e-13 * scale, "L[{a}][{b}]: {} vs {}", l[a][b], ls[a][b]);
                    if b >= a {
                        assert!((mm[a][b] - ms[a][b]).abs() <= 1e-13 * scale, "M[{a}][{b}]: {} vs {}", mm[a][b], ms[a][b]);
                    }
                }
            }
            assert!((drho - drs).abs() <= 1e-13 * scale, "dρ/dt: {drho} vs {drs}");
        }
    }

    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    unsafe fn selected(x: &Vector<3>, coords: &[&[f64]; 3], idx: &[u32], skip: u32, r2: f64) -> Vec<u32> {
        let mut out = vec![0u32; idx.len()];
        let k = select_within::<3>(x, coords, idx, skip, r2, &mut out);
        out.truncate(k);
        out
    }

    /// The candidate scan keeps exactly the candidates within the radius, the particle itself
    /// excluded, in their order — as the scalar test does.
    #[test]
    fn select_within_equals_the_scalar_test() {
        if !available("select_within") {
            return;
        }
        for n in [1usize, 7, 8, 9, 31] {
            let xs: Vec<[f64; 3]> = (0..n).map(|t| [0.1 * t as f64 - 1.0, (t % 3) as f64 * 0.3, -(t as f64) * 0.05]).collect();
            let coords: [Vec<f64>; 3] = std::array::from_fn(|a| xs.iter().map(|p| p[a]).collect());
            let idx: Vec<u32> = (0..n as u32).map(|t| 1000 + 3 * t).collect();
            let x = Vector::<3>::new(-0.5, 0.2, -0.3);
            let r2 = 0.5;
            let skip = idx[n / 2];
            let refs: [&[f64]; 3] = std::array::from_fn(|a| &coords[a][..]);
            // SAFETY: AVX-512 checked above; all slices have n entries.
            let got = unsafe { selected(&x, &refs, &idx, skip, r2) };
            let expect: Vec<u32> =
                (0..n).filter(|&t| idx[t] != skip && (0..3).map(|a| (x[a] - xs[t][a]).powi(2)).sum::<f64>() < r2).map(|t| idx[t]).collect();
            assert_eq!(got, expect, "{n} candidates");
        }
    }
}
