//! Verification of the smoothing kernels (docs/theory.md §2): the paper's cubic spline with support
//! radius h and constants C = 2/h, 60/(7πh²), 12/(πh³), and the Wendland C2 option, in 1D
//! (`Kernel<1>`), 2D and 3D.
//!
//! Checked: lattice sums Σ V_J W_IJ = 1 and Σ V_J ∇W_IJ = 0; normalisation ∫W = 1 by exact
//! quadrature; ∇W against a central finite difference of W; W ≥ 0, W non-increasing,
//! W(h) = dW/dr(h) = 0, W = 0 beyond h; continuity of W and dW/dr at S = ½ (cubic spline).
//! Each test prints the error it measured (`cargo test --test integration kernel:: -- --nocapture`).

use sphsolid::kernel::{cubic_spline, wendland_c2, Kernel, KernelKind};
use sphsolid::math::{Matrix, Vector};

const KINDS: [KernelKind; 2] = [KernelKind::CubicSpline, KernelKind::WendlandC2];

/// Calls `f` for every point of the integer lattice {−m..=m}^D.
fn for_each_lattice_point<const D: usize>(m: i64, mut f: impl FnMut([i64; D])) {
    let side = (2 * m + 1) as usize;
    for lin in 0..side.pow(D as u32) {
        let mut rest = lin;
        let mut idx = [0i64; D];
        for k in idx.iter_mut() {
            *k = (rest % side) as i64 - m;
            rest /= side;
        }
        f(idx);
    }
}

/// (Σ_J V_J W(x − x_J), Σ_J V_J ∇W(x − x_J)) over the infinite lattice x_J = dx·ℤ^D with V_J = dx^D
/// (only the points within h contribute), for an evaluation point x = dx·offset.
fn lattice_sums<const D: usize>(kernel: &Kernel<D>, dx: f64, offset: [f64; D]) -> (f64, Vector<D>) {
    let h = kernel.support_radius;
    let m = (h / dx).ceil() as i64 + 1;
    let vol = dx.powi(D as i32);
    let x = Vector::<D>::from_fn(|k, _| offset[k] * dx);
    let mut sum = 0.0;
    let mut grad = Vector::<D>::zeros();
    for_each_lattice_point::<D>(m, |idx| {
        let xj = Vector::<D>::from_fn(|k, _| idx[k] as f64 * dx);
        let xij = x - xj;
        let r = xij.norm();
        sum += vol * kernel.w(r);
        grad += kernel.gradient(&xij, r) * vol;
    });
    (sum, grad)
}

/// Largest |Σ V W − 1| and |Σ V ∇W|·h over the given evaluation points (in units of dx).
fn worst_lattice_error<const D: usize>(kind: KernelKind, ratio: f64, offsets: &[[f64; 3]]) -> (f64, f64) {
    let dx = 1e-3;
    let kernel = Kernel::<D>::new(kind, ratio * dx);
    let (mut e0, mut e1) = (0.0f64, 0.0f64);
    for o in offsets {
        let (s, g) = lattice_sums::<D>(&kernel, dx, std::array::from_fn(|k| o[k]));
        e0 = e0.max((s - 1.0).abs());
        e1 = e1.max(g.norm() * kernel.support_radius);
    }
    (e0, e1)
}

/// max |Σ_J V_J (x_J − x_I) ⊗ ∇_I W_IJ − I| for the lattice node I = 0: the SPH gradient of the
/// linear field f = x (docs/theory.md (3.3), difference form) must be the identity (3.5).
fn linear_consistency_error<const D: usize>(kind: KernelKind, ratio: f64) -> f64 {
    let dx = 1e-3;
    let kernel = Kernel::<D>::new(kind, ratio * dx);
    let vol = dx.powi(D as i32);
    let mut a = Matrix::<D>::zeros();
    for_each_lattice_point::<D>(ratio.ceil() as i64 + 1, |idx| {
        let xj = Vector::<D>::from_fn(|k, _| idx[k] as f64 * dx);
        let xij = -xj;
        a += xj * kernel.gradient(&xij, xij.norm()).transpose() * vol;
    });
    (a - Matrix::<D>::identity()).abs().max()
}

const NODE: [[f64; 3]; 1] = [[0.0; 3]];
const BETWEEN: [[f64; 3]; 4] = [[0.5, 0.5, 0.5], [0.3, 0.17, 0.41], [0.5, 0.0, 0.25], [0.11, 0.73, 0.9]];

/// For an interior particle of a fine lattice (h = 8 dx, 16 particles across the support):
/// Σ V_J W_IJ = 1 and Σ V_J ∇W_IJ = 0 within 1e-3 (the tolerance), and the SPH gradient
/// of a linear field exact within 1e-3. The first and last are discretisation errors of ∫W = 1
/// and ∫ y ⊗ ∇W dy = −I, measured ≤ 2.4e-4 for both kernels in 1D/2D/3D at this spacing (they
/// shrink as dx/h → 0), so 1e-3 leaves margin yet fails for a wrong constant or slope. Σ V ∇W at
/// a node vanishes by the lattice's symmetry, so it is held to round-off (1e-12, made
/// dimensionless by ×h).
#[test]
fn lattice_sums_at_an_interior_particle_of_a_fine_lattice() {
    for kind in KINDS {
        let results = [
            (1, worst_lattice_error::<1>(kind, 8.0, &NODE), linear_consistency_error::<1>(kind, 8.0)),
            (2, worst_lattice_error::<2>(kind, 8.0, &NODE), linear_consistency_error::<2>(kind, 8.0)),
            (3, worst_lattice_error::<3>(kind, 8.0, &NODE), linear_consistency_error::<3>(kind, 8.0)),
        ];
        for (dim, (e0, e1), e2) in results {
            eprintln!("{kind:?} {dim}D h = 8dx node: |ΣVW − 1| = {e0:.2e}, |ΣV∇W|·h = {e1:.2e}, |ΣV x_JI⊗∇W − I| = {e2:.2e}");
            assert!(e0 < 1e-3, "{kind:?} {dim}D: |ΣVW − 1| = {e0:e}");
            assert!(e1 < 1e-12, "{kind:?} {dim}D: |ΣV∇W|·h = {e1:e}");
            assert!(e2 < 1e-3, "{kind:?} {dim}D: linear consistency {e2:e}");
        }
    }
}

/// The same sums at points between the particles of the h = 8 dx lattice, where symmetry no
/// longer cancels Σ V ∇W. Measured: |ΣVW − 1| ≤ 1.1e-4 and |ΣV∇W|·h ≤ 4.9e-3 (Wendland C2 in
/// 1D; ≤ 2.2e-4 for the cubic spline). Tolerances 1e-3 and 1e-2: the discretisation error at
/// this spacing with margin; a kernel of the wrong shape misses them by orders of magnitude.
#[test]
fn lattice_sums_between_particles_of_a_fine_lattice() {
    for kind in KINDS {
        for (dim, (e0, e1)) in [
            (1, worst_lattice_error::<1>(kind, 8.0, &BETWEEN)),
            (2, worst_lattice_error::<2>(kind, 8.0, &BETWEEN)),
            (3, worst_lattice_error::<3>(kind, 8.0, &BETWEEN)),
        ] {
            eprintln!("{kind:?} {dim}D h = 8dx between nodes: max |ΣVW − 1| = {e0:.2e}, max |ΣV∇W|·h = {e1:.2e}");
            assert!(e0 < 1e-3, "{kind:?} {dim}D: |ΣVW − 1| = {e0:e}");
            assert!(e1 < 1e-2, "{kind:?} {dim}D: |ΣV∇W|·h = {e1:e}");
        }
    }
}

/// The sums at the scenes' ratio h = 2.4 dx, for the record (printed): at this coarse spacing
/// the lattice errors are no longer small — cubic spline |ΣVW − 1| ≈ 2e-4…2e-3, Wendland C2
/// ≈ 1.5e-2…1.8e-2, linear-consistency errors 1e-2…6e-2 — which is what gradient correction is
/// for. The bounds (ΣVW: cubic 3e-3, Wendland 3e-2; linear field 1e-1) only guard against
/// regressions; Σ V ∇W at a node is still zero to round-off.
#[test]
fn lattice_sums_at_the_scene_ratio() {
    for kind in KINDS {
        let bound = match kind {
            KernelKind::CubicSpline => 3e-3,
            KernelKind::WendlandC2 => 3e-2,
        };
        let results = [
            (1, worst_lattice_error::<1>(kind, 2.4, &NODE), linear_consistency_error::<1>(kind, 2.4)),
            (2, worst_lattice_error::<2>(kind, 2.4, &NODE), linear_consistency_error::<2>(kind, 2.4)),
            (3, worst_lattice_error::<3>(kind, 2.4, &NODE), linear_consistency_error::<3>(kind, 2.4)),
        ];
        for (dim, (e0, e1), e2) in results {
            eprintln!("{kind:?} {dim}D h = 2.4dx node: |ΣVW − 1| = {e0:.2e}, |ΣV∇W|·h = {e1:.2e}, |ΣV x_JI⊗∇W − I| = {e2:.2e}");
            assert!(e0 < bound, "{kind:?} {dim}D: |ΣVW − 1| = {e0:e}");
            assert!(e1 < 1e-12, "{kind:?} {dim}D: |ΣV∇W|·h = {e1:e}");
            assert!(e2 < 1e-1, "{kind:?} {dim}D: linear consistency {e2:e}");
        }
    }
}

/// Gauss–Legendre rule with 5 points on [a, b]: exact for polynomials of degree ≤ 9.
fn gauss5(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let s = (10.0f64 / 7.0).sqrt();
    let x1 = (5.0 - 2.0 * s).sqrt() / 3.0;
    let x2 = (5.0 + 2.0 * s).sqrt() / 3.0;
    let w0 = 128.0 / 225.0;
    let w1 = (322.0 + 13.0 * 70f64.sqrt()) / 900.0;
    let w2 = (322.0 - 13.0 * 70f64.sqrt()) / 900.0;
    let (c, r) = (0.5 * (a + b), 0.5 * (b - a));
    r * (w0 * f(c) + w1 * (f(c - r * x1) + f(c + r * x1)) + w2 * (f(c - r * x2) + f(c + r * x2)))
}

/// ∫W dV over the support for a radial kernel: 2∫₀ʰ W dr (1D), 2π∫₀ʰ W r dr (2D), 4π∫₀ʰ W r² dr (3D),
/// with Gauss–Legendre separately on [0, h/2] and [h/2, h] (the spline's two pieces).
fn integral<const D: usize>(kernel: &Kernel<D>) -> f64 {
    let h = kernel.support_radius;
    let measure = |r: f64| match D {
        1 => 2.0,
        2 => 2.0 * std::f64::consts::PI * r,
        3 => 4.0 * std::f64::consts::PI * r * r,
        _ => unreachable!(),
    };
    let f = |r: f64| kernel.w(r) * measure(r);
    gauss5(0.0, 0.5 * h, f) + gauss5(0.5 * h, h, f)
}

/// ∫W = 1 in 1D/2D/3D for both kernels and several h. The integrand is a polynomial of degree
/// ≤ 5 (cubic spline, on each piece) or 7 (Wendland C2) in r, so 5-point Gauss–Legendre on
/// [0, h/2] and [h/2, h] is exact and the only error is round-off: the issue asks for 1e-6,
/// docs/theory.md (2.8) for round-off; we assert 1e-13, which also catches a wrong constant C in
/// any digit.
#[test]
fn kernel_integrates_to_one() {
    for kind in KINDS {
        for h in [1e-3, 0.37, 2.0] {
            let e = [
                (integral(&Kernel::<1>::new(kind, h)) - 1.0).abs(),
                (integral(&Kernel::<2>::new(kind, h)) - 1.0).abs(),
                (integral(&Kernel::<3>::new(kind, h)) - 1.0).abs(),
            ];
            eprintln!("{kind:?} h = {h}: |∫W − 1| 1D {:.1e}, 2D {:.1e}, 3D {:.1e}", e[0], e[1], e[2]);
            for (d, e) in e.iter().enumerate() {
                assert!(*e < 1e-13, "{kind:?} {}D h = {h}: |∫W − 1| = {e:e}", d + 1);
            }
        }
    }
}

/// A small deterministic generator (splitmix64) for sample points.
struct SplitMix(u64);
impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Largest |∇W − FD(W)| / max|∇W| over random points in the ball of radius 1.1h.
fn gradient_fd_error<const D: usize>(kind: KernelKind) -> f64 {
    let h = 0.01;
    let kernel = Kernel::<D>::new(kind, h);
    // Scale of the gradient: max over r of |dW/dr|.
    let gmax = (0..=1000).map(|k| kernel.dw_dr(k as f64 * h / 1000.0).abs()).fold(0.0, f64::max);
    let eps = 1e-6 * h;
    let mut rng = SplitMix(42 + D as u64);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let x = Vector::<D>::from_fn(|_, _| (2.0 * rng.next_f64() - 1.0) * 1.1 * h / (D as f64).sqrt());
        let g = kernel.gradient(&x, x.norm());
        for k in 0..D {
            let mut e = Vector::<D>::zeros();
            e[k] = eps;
            let fd = (kernel.w((x + e).norm()) - kernel.w((x - e).norm())) / (2.0 * eps);
            worst = worst.max((g[k] - fd).abs() / gmax);
        }
    }
    worst
}

/// ∇W (analytic) against a central difference of W with step 1e-6 h at 2000 random points per
/// dimension and kernel. Truncation error ~ (1e-6)²·h²·W''' and round-off ~ 1e-16·W/(1e-6 h)
/// are both ≈ 1e-10 of max|∇W|; where W'' jumps (the spline at S = ½) the difference is still
/// O(step). Tolerance 1e-7 of max|∇W|: far above those, far below any wrong factor or sign.
#[test]
fn gradient_matches_finite_difference() {
    for kind in KINDS {
        let e = [gradient_fd_error::<1>(kind), gradient_fd_error::<2>(kind), gradient_fd_error::<3>(kind)];
        eprintln!("{kind:?}: max |∇W − FD| / max|∇W| 1D {:.1e}, 2D {:.1e}, 3D {:.1e}", e[0], e[1], e[2]);
        for (d, e) in e.iter().enumerate() {
            assert!(*e < 1e-7, "{kind:?} {}D: {e:e}", d + 1);
        }
    }
}

/// W ≥ 0 and non-increasing on [0, h], W(h) = dW/dr(h) = 0 exactly, W = ∇W = 0 beyond h, and
/// ∇W(0) = 0. These are exact properties of the formulas, so the checks are exact (W at h is
/// evaluated at S = 1 where (1 − S) = 0 exactly) except monotonicity, which allows 1e-15·W(0)
/// of round-off between neighbouring samples.
#[test]
fn kernel_is_nonnegative_decreasing_and_compact() {
    fn check<const D: usize>(kind: KernelKind) {
        let h = 0.02;
        let k = Kernel::<D>::new(kind, h);
        let w0 = k.w(0.0);
        assert!(w0 > 0.0);
        let n = 100_000;
        let mut prev = w0;
        for i in 0..=n {
            let r = 1.5 * h * i as f64 / n as f64;
            let w = k.w(r);
            assert!(w >= 0.0, "{kind:?} {D}D: W({r}) = {w}");
            assert!(w <= prev + 1e-15 * w0, "{kind:?} {D}D: W increases at r = {r}");
            assert!(k.dw_dr(r) <= 0.0, "{kind:?} {D}D: dW/dr({r}) > 0");
            if r >= h {
                assert_eq!(w, 0.0, "{kind:?} {D}D: W({r}) beyond h");
                assert_eq!(k.dw_dr(r), 0.0, "{kind:?} {D}D: dW/dr({r}) beyond h");
            }
            prev = w;
        }
        assert_eq!(k.w(h), 0.0);
        assert_eq!(k.dw_dr(h), 0.0);
        assert_eq!(k.gradient(&Vector::<D>::zeros(), 0.0), Vector::<D>::zeros());
    }
    for kind in KINDS {
        check::<1>(kind);
        check::<2>(kind);
        check::<3>(kind);
    }
}

/// The cubic spline's two pieces meet at S = ½ with equal value (1/6) and slope (−1): compared
/// exactly at S = ½ from the formulas, and numerically across the join (S = ½ and the next
/// double above it), where the jump may only be |dW/dS|·ulp ≈ 1e-16.
#[test]
fn cubic_spline_is_c1_at_one_half() {
    let inner = |s: f64| (2.0 / 3.0) * (1.0 - 6.0 * s * s + 6.0 * s * s * s);
    let outer = |s: f64| (4.0 / 3.0) * (1.0 - s).powi(3);
    assert!((inner(0.5) - outer(0.5)).abs() < 1e-16 && (inner(0.5) - 1.0 / 6.0).abs() < 1e-16);
    let above = f64::from_bits(0.5f64.to_bits() + 1);
    let dw = (cubic_spline::shape(0.5) - cubic_spline::shape(above)).abs();
    let dd = (cubic_spline::shape_derivative(0.5) - cubic_spline::shape_derivative(above)).abs();
    eprintln!("cubic spline jump across S = 1/2: W/C {dw:.1e}, dW/dS / C {dd:.1e}");
    assert!(dw < 1e-15, "W jumps by {dw:e}·C at S = 1/2");
    assert!(dd < 1e-14, "dW/dS jumps by {dd:e}·C at S = 1/2");
    assert!((cubic_spline::shape_derivative(0.5) + 1.0).abs() < 1e-15);
    // The Wendland C2 kernel is one polynomial piece; check its derivative formula once here too.
    for s in [0.1, 0.5, 0.9] {
        let fd = (wendland_c2::shape(s + 1e-7) - wendland_c2::shape(s - 1e-7)) / 2e-7;
        assert!((fd - wendland_c2::shape_derivative(s)).abs() < 1e-7);
    }
}

/// The constants C of docs/theory.md (2.3), literally, and W(0) = C·2/3: 1D exactly, 2D/3D to 1e-12
/// relative (the code may group the π and h factors differently, costing a few ulps).
#[test]
fn cubic_spline_constants_are_the_papers() {
    use std::f64::consts::PI;
    let h = 0.3;
    assert_eq!(cubic_spline::normalisation(1, h), 2.0 / h);
    assert!((cubic_spline::normalisation(2, h) - 60.0 / (7.0 * PI * h * h)).abs() < 1e-12 * cubic_spline::normalisation(2, h));
    assert!((cubic_spline::normalisation(3, h) - 12.0 / (PI * h * h * h)).abs() < 1e-12 * cubic_spline::normalisation(3, h));
    // W(0) = C·2/3.
    let k = Kernel::<3>::new(KernelKind::CubicSpline, h);
    assert!((k.w(0.0) - 12.0 / (PI * h * h * h) * 2.0 / 3.0).abs() < 1e-12 * k.w(0.0));
}
