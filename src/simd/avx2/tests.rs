//! Unit tests of the AVX2 primitives against scalar arithmetic. Each test needs AVX2 and FMA:
//! on a CPU without them, it says so on stderr (SKIPPED) and returns, and fails instead with
//! `SPHSOLID_REQUIRE_AVX2=1`. The checks run inside `#[target_feature]` functions, as the
//! solver's own loops do.

use super::*;
use crate::kernel::{Kernel, KernelKind};
use crate::math::Vector;
use crate::simd::avx512::MAX_PARTITION;
use crate::simd::scatter_check::Scatter;
use crate::simd::{Backend, KernelConsts, Record, ViscConsts};

fn available(what: &str) -> bool {
    if Backend::avx2_available() {
        return true;
    }
    assert!(std::env::var("SPHSOLID_REQUIRE_AVX2").map_or(true, |v| v != "1"), "{what}: no AVX2/FMA on this CPU");
    eprintln!("SKIPPED {what}: this CPU has no AVX2 and FMA; nothing was tested");
    false
}

fn lanes(v: __m256d) -> [f64; 4] {
    let mut out = [0.0; 4];
    // SAFETY: an unaligned store of 4 f64 into a local array (AVX checked by callers).
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
    out
}

#[target_feature(enable = "avx2,fma")]
unsafe fn transposed(rows: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let r: [__m256d; 4] = std::array::from_fn(|l| _mm256_loadu_pd(rows[l].as_ptr()));
    let t = transpose4(r);
    std::array::from_fn(|q| lanes(t[q]))
}

#[test]
fn transpose4_swaps_rows_and_columns() {
    if !available("transpose4") {
        return;
    }
    let rows: [[f64; 4]; 4] = std::array::from_fn(|l| std::array::from_fn(|q| (10 * l + q) as f64));
    // SAFETY: AVX2 checked above.
    let cols = unsafe { transposed(&rows) };
    for q in 0..4 {
        for l in 0..4 {
            assert_eq!(cols[q][l], rows[l][q], "field {q} of lane {l}");
        }
    }
}

#[target_feature(enable = "avx2,fma")]
unsafe fn records_loaded(rec: &[Record], j: &[u32; 4]) -> [[f64; 4]; 8] {
    let f = load_rows(rec.as_ptr(), j);
    std::array::from_fn(|q| lanes(f[q]))
}

/// A block of 4 records comes out as the 8 fields of the 4 lanes, in the order of `j`.
#[test]
fn load_rows_transposes_records() {
    if !available("load_rows") {
        return;
    }
    let rec: Vec<Record> = (0..10).map(|p| Record(std::array::from_fn(|q| (100 * p + q) as f64))).collect();
    let j = [7u32, 2, 9, 2];
    // SAFETY: AVX2 checked above; every index has a record.
    let f = unsafe { records_loaded(&rec, &j) };
    for q in 0..8 {
        for l in 0..4 {
            assert_eq!(f[q][l], rec[j[l] as usize].0[q]);
        }
    }
}

#[target_feature(enable = "avx2,fma")]
unsafe fn reduced(v: &[[f64; 4]; 16], count: usize) -> ([f64; 4], [f64; 16]) {
    let regs: [__m256d; 16] = std::array::from_fn(|k| _mm256_loadu_pd(v[k].as_ptr()));
    let first: &[__m256d; 4] = &*(regs.as_ptr() as *const [__m256d; 4]);
    (lanes(reduce4(first)), reduce_all(&regs, count))
}

/// Lane k of reduce4 is the sum of vector k's lanes, (v0 + v1) + (v2 + v3): exact for
/// integers, the fixed-tree rounding for values that round, and the same bits whatever else
/// is in the other vectors.
#[test]
fn reductions_sum_each_vector() {
    if !available("reduce4") {
        return;
    }
    let v: [[f64; 4]; 16] = std::array::from_fn(|k| std::array::from_fn(|l| (100 * k + l) as f64));
    // SAFETY: AVX2 checked above.
    let (four, all) = unsafe { reduced(&v, 16) };
    for k in 0..16 {
        let expect: f64 = v[k].iter().sum();
        if k < 4 {
            assert_eq!(four[k], expect);
        }
        assert_eq!(all[k], expect);
    }
    // The tree's order, seen where rounding differs from left-to-right: (1 + ε/2) + (ε/2 − 1).
    let e = f64::EPSILON;
    let mut w = [[0.0; 4]; 16];
    w[0] = [1.0, 0.5 * e, 0.5 * e, -1.0];
    // SAFETY: as above.
    let (t, _) = unsafe { reduced(&w, 4) };
    assert_eq!(t[0], (1.0 + 0.5 * e) + (0.5 * e - 1.0));
    // Only the first `count` sums (rounded up to a multiple of 4) are formed.
    // SAFETY: as above.
    let (_, part) = unsafe { reduced(&v, 5) };
    assert!(part[8..].iter().all(|&s| s == 0.0));
    assert_eq!(part[4], v[4].iter().sum::<f64>());
}

#[target_feature(enable = "avx2,fma")]
unsafe fn inverse_roots(x: &[f64; 4]) -> [f64; 4] {
    lanes(rsqrt(_mm256_loadu_pd(x.as_ptr())))
}

/// The estimate-and-Newton 1/√x is within a few ulp of the correctly rounded one over the
/// normal f32 range it is used in (S² = r²/h² of real pairs, far inside it).
#[test]
fn inverse_square_root_is_accurate_to_a_few_ulp() {
    if !available("rsqrt") {
        return;
    }
    let mut worst = 0.0f64;
    for e in -36..37 {
        let x: [f64; 4] = std::array::from_fn(|l| (1.0 + 0.237 * l as f64) * 10f64.powi(e));
        // SAFETY: AVX2 checked above.
        let rs = unsafe { inverse_roots(&x) };
        for l in 0..4 {
            worst = worst.max((rs[l] * x[l].sqrt() - 1.0).abs());
        }
    }
    assert!(worst < 4.0 * f64::EPSILON, "rsqrt {worst:e}");
}

#[test]
fn tail_bits_and_block_indices_cover_the_list() {
    assert_eq!(tail_bits(4, 0), 0xf);
    assert_eq!(tail_bits(10, 4), 0xf);
    assert_eq!(tail_bits(10, 8), 0b11);
    assert_eq!(tail_bits(1, 0), 0b1);
    let list: Vec<u32> = (100..107).collect();
    assert_eq!(block_indices(&list, 0, 7), [100, 101, 102, 103]);
    assert_eq!(block_indices(&list, 4, 7), [104, 105, 106, 7], "the tail is padded with the particle itself");
}

#[target_feature(enable = "avx2,fma")]
unsafe fn pass1(
    i: usize,
    list: &mut [u32],
    rec: &[Record],
    cache: &mut [f64],
    k: &KernelConsts,
) -> ([[f64; 3]; 3], [[f64; 3]; 3], f64, usize) {
    velocity_gradient_sums_packed::<3, Cubic>(i, list, rec.as_ptr(), cache.as_mut_ptr(), k, None)
}

#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn pass2<const XREC: bool, const CACHED: bool>(
    list: &[u32],
    cache: &[f64],
    rec: &[Record],
    xrec: &[Record],
    factor: &[f64],
    weight: &[f64],
    sound: &[f64],
    k: &KernelConsts,
    v: &ViscConsts,
) -> ([f64; 3], [f64; 3]) {
    let arrays = crate::simd::MomentumArrays {
        cache: cache.as_ptr(),
        rec: rec.as_ptr(),
        xrec: xrec.as_ptr(),
        factor: factor.as_ptr(),
        weight: weight.as_ptr(),
        sound: sound.as_ptr(),
        art_r: std::ptr::null(),
        body: std::ptr::null(),
    };
    momentum_sums_packed::<3, Cubic, true, XREC, CACHED, false>(0, list, &arrays, k, v, None, &crate::simd::ArtConsts::default())
}

/// A particle and a scatter of neighbours, some inside the support, some in the skin:
/// pass 1 moves the inside ones to the front in their order, then the skin ones in theirs
/// (the order the AVX-512 loop leaves), returns their number, stores each one's kernel factor,
/// and its sums equal the scalar sums over the same pairs (docs/theory.md (4.1), (4.2), (4.4))
/// to round-off. Lists longer than `MAX_PARTITION` keep their order and report every entry as
/// active. Pass 2 over the active prefix gives the same bits with the stored factors as with
/// its own evaluation, and with X from the records as with X gathered.
#[test]
fn pass1_partitions_the_list_and_sums_like_the_scalar_loop() {
    if !available("velocity_gradient_sums_packed") {
        return;
    }
    let h = 1.0;
    let kernel = Kernel::<3>::new(KernelKind::CubicSpline, h);
    let consts = KernelConsts::from(&kernel);
    let visc = ViscConsts { alpha: 1.0, beta: 2.0, l: h, eps_l2: 0.01 * h * h };
    for n_neighbours in [1usize, 3, 4, 5, 13, 40, MAX_PARTITION, MAX_PARTITION + 3] {
        let mut s = Scatter::new(n_neighbours);
        let n = n_neighbours + 1;
        let original = s.list();
        let mut list = original.clone();
        let mut cache = vec![f64::NAN; list.len()];
        // SAFETY: AVX2 checked above; records for every index; cache sized to the list.
        let sums = unsafe { pass1(0, &mut list, &s.rec, &mut cache, &consts) };
        s.check_pass1(&kernel, h, &original, &list, &cache, sums, MAX_PARTITION, true);
        let n_active = sums.3;
        let (rec, rho) = (s.rec.clone(), s.rho.clone());
        let mut next = || s.next();

        // Pass 2 on the active prefix: records x, v, m, ρ; X (9 entries), w, c per particle.
        let rec2: Vec<Record> =
            rec.iter().zip(&rho).map(|(r, &d)| Record(std::array::from_fn(|q| if q == 7 { d } else { r.0[q] }))).collect();
        let factor: Vec<f64> = (0..9 * n).map(|_| next() - 0.5).collect();
        let weight: Vec<f64> = (0..n).map(|_| 0.5 + next()).collect();
        let sound: Vec<f64> = (0..n).map(|_| 1.0 + next()).collect();
        let xrec: Vec<Record> = (0..n).map(|j| Record(std::array::from_fn(|q| factor[9 * j + q]))).collect();
        let active = &list[..n_active];
        let c = &cache[..n_active];
        // SAFETY: AVX2 checked above; every array covers every index; `c` one factor per entry.
        let runs = unsafe {
            [
                pass2::<true, true>(active, c, &rec2, &xrec, &factor, &weight, &sound, &consts, &visc),
                pass2::<true, false>(active, c, &rec2, &xrec, &factor, &weight, &sound, &consts, &visc),
                pass2::<false, true>(active, c, &rec2, &xrec, &factor, &weight, &sound, &consts, &visc),
                pass2::<false, false>(active, c, &rec2, &xrec, &factor, &weight, &sound, &consts, &visc),
            ]
        };
        for r in &runs[1..] {
            assert_eq!(*r, runs[0], "{n_neighbours} neighbours: pass 2 variants differ");
        }
    }
}

#[target_feature(enable = "avx2,fma")]
unsafe fn selected(x: &Vector<3>, coords: &[&[f64]; 3], idx: &[u32], skip: u32, r2: f64) -> Vec<u32> {
    let mut out = vec![0u32; idx.len()];
    let k = select_within::<3>(x, coords, idx, skip, r2, &mut out);
    out.truncate(k);
    out
}

/// The candidate scan keeps exactly the candidates within the radius, the particle itself
/// excluded, in their order — as the scalar test does (full blocks, a partial tail, one entry).
#[test]
fn select_within_equals_the_scalar_test() {
    if !available("select_within") {
        return;
    }
    for n in [1usize, 3, 4, 5, 8, 31] {
        let xs: Vec<[f64; 3]> = (0..n).map(|t| [0.1 * t as f64 - 1.0, (t % 3) as f64 * 0.3, -(t as f64) * 0.05]).collect();
        let coords: [Vec<f64>; 3] = std::array::from_fn(|a| xs.iter().map(|p| p[a]).collect());
        let idx: Vec<u32> = (0..n as u32).map(|t| 1000 + 3 * t).collect();
        let x = Vector::<3>::new(-0.5, 0.2, -0.3);
        let r2 = 0.5;
        let skip = idx[n / 2];
        let refs: [&[f64]; 3] = std::array::from_fn(|a| &coords[a][..]);
        // SAFETY: AVX2 checked above; all slices have n entries.
        let got = unsafe { selected(&x, &refs, &idx, skip, r2) };
        let expect: Vec<u32> = (0..n)
            .filter(|&t| idx[t] != skip && crate::neighbours::cell_grid::distance_squared(&x, &Vector::<3>::from(xs[t])) < r2)
            .map(|t| idx[t])
            .collect();
        assert_eq!(got, expect, "{n} candidates");
    }
}

#[target_feature(enable = "avx2,fma")]
unsafe fn shape_values<K: Shape>(s: &[f64; 4]) -> [f64; 4] {
    lanes(K::value(_mm256_loadu_pd(s.as_ptr())))
}

#[target_feature(enable = "avx2,fma")]
unsafe fn powers(x: &[f64; 4], n: u32) -> [f64; 4] {
    lanes(powi(_mm256_loadu_pd(x.as_ptr()), n))
}

/// The artificial stress's pair weight (7.2): the kernel values equal the scalar shapes to
/// round-off on both branches of the cubic spline and past the support, and xⁿ by
/// square-and-multiply is `f64::powi` bit for bit.
#[test]
fn shape_values_and_powers_match_the_scalar_ones() {
    if !available("Shape::value, powi") {
        return;
    }
    for q in 0..30 {
        let s: [f64; 4] = std::array::from_fn(|l| (4 * q + l) as f64 / 100.0);
        // SAFETY: AVX2 checked above.
        let (c, w) = unsafe { (shape_values::<Cubic>(&s), shape_values::<Wendland>(&s)) };
        for l in 0..4 {
            let (ec, ew) = (crate::kernel::cubic_spline::shape(s[l]), crate::kernel::wendland_c2::shape(s[l]));
            assert!((c[l] - ec).abs() <= 4.0 * f64::EPSILON, "cubic at {}: {} against {ec}", s[l], c[l]);
            assert!((w[l] - ew).abs() <= 4.0 * f64::EPSILON, "Wendland at {}: {} against {ew}", s[l], w[l]);
        }
    }
    let x = [0.0, 0.37, 1.0, 1.9];
    for n in 1..=16 {
        // SAFETY: AVX2 checked above.
        let p = unsafe { powers(&x, n) };
        for l in 0..4 {
            assert_eq!(p[l], x[l].powi(n as i32), "{}^{n}", x[l]);
        }
    }
}
