//! Unit tests of the primitives against scalar arithmetic. Each test needs AVX-512: on a CPU
//! without it, it says so on stderr (SKIPPED) and returns, and fails instead with
//! `SPHSOLID_REQUIRE_AVX512=1`. The checks run inside `#[target_feature]` functions, as the
//! solver's own loops do.

use super::*;
use crate::kernel::{Kernel, KernelKind};
use crate::math::Vector;
use crate::simd::scatter_check::Scatter;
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
    velocity_gradient_sums_packed::<3, Cubic>(i, list, rec.as_ptr(), cache.as_mut_ptr(), k, None)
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
        let s = Scatter::new(n_neighbours);
        let original = s.list();
        let mut list = original.clone();
        let mut cache = vec![f64::NAN; list.len()];
        // SAFETY: AVX-512 checked above; records for every index; cache sized to the list.
        let sums = unsafe { pass1(0, &mut list, &s.rec, &mut cache, &consts) };
        s.check_pass1(&kernel, h, &original, &list, &cache, sums, MAX_PARTITION, false);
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

#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
unsafe fn shape_values<K: Shape>(s: &[f64; 8]) -> [f64; 8] {
    lanes(K::value(_mm512_loadu_pd(s.as_ptr())))
}

#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
unsafe fn powers(x: &[f64; 8], n: u32) -> [f64; 8] {
    lanes(powi(_mm512_loadu_pd(x.as_ptr()), n))
}

/// As the AVX2 test of the same name: the artificial stress's kernel values against the scalar
/// shapes, and square-and-multiply against `f64::powi` bit for bit.
#[test]
fn shape_values_and_powers_match_the_scalar_ones() {
    if !available("Shape::value, powi") {
        return;
    }
    for q in 0..15 {
        let s: [f64; 8] = std::array::from_fn(|l| (8 * q + l) as f64 / 100.0);
        // SAFETY: AVX-512 checked above.
        let (c, w) = unsafe { (shape_values::<Cubic>(&s), shape_values::<Wendland>(&s)) };
        for l in 0..8 {
            let (ec, ew) = (crate::kernel::cubic_spline::shape(s[l]), crate::kernel::wendland_c2::shape(s[l]));
            assert!((c[l] - ec).abs() <= 4.0 * f64::EPSILON, "cubic at {}: {} against {ec}", s[l], c[l]);
            assert!((w[l] - ew).abs() <= 4.0 * f64::EPSILON, "Wendland at {}: {} against {ew}", s[l], w[l]);
        }
    }
    let x = [0.0, 0.37, 1.0, 1.9, 0.5, 2.0, 1e-3, 0.999];
    for n in 1..=16 {
        // SAFETY: AVX-512 checked above.
        let p = unsafe { powers(&x, n) };
        for l in 0..8 {
            assert_eq!(p[l], x[l].powi(n as i32), "{}^{n}", x[l]);
        }
    }
}
