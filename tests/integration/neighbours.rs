//! Verification of the cell-grid neighbour search against the O(N²) brute-force reference, in 2D
//! and 3D: the same neighbour *sets* for every particle, on clouds built to hit the grid's weak
//! spots (particles exactly on cell faces and corners, coincident particles, pairs at distances
//! just inside, at and just outside the radius), and a result that does not depend on the number
//! of threads, nor on the backend's scan (plain, AVX2, AVX-512: the same lists). Comparisons are exact: both searches test `distance_squared(x_i, x_j) < r²` with the
//! same function, so any difference is a particle the grid failed to visit (or visited twice).

use rayon::ThreadPoolBuilder;
use sphsolid::math::Vector;
use sphsolid::neighbours::{brute_force, CellGrid, NeighbourList};
use sphsolid::simd::Backend;

/// splitmix64 (Steele, Lea & Flood 2014): a tiny deterministic generator, so failures reproduce.
struct SplitMix(u64);
impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// A random unit vector (rejection from the cube).
    fn unit<const D: usize>(&mut self) -> Vector<D> {
        loop {
            let v = Vector::<D>::from_fn(|_, _| 2.0 * self.f64() - 1.0);
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

/// Search radius: a power of two, so axis-aligned offsets by exactly `R` are exact in floating point.
const R: f64 = 0.0625;

/// What a test cloud contains (for the report and to prove the edge cases are really there).
#[derive(Debug, Default)]
struct CloudStats {
    random: usize,
    on_cell_faces: usize,
    coincident: usize,
    /// Particles in the pairs placed at distances near R.
    pairs_near_radius: usize,
}

/// A cloud in [0, L]^D with `n_random` uniform particles (mean neighbour count ≈ 30) plus
/// edge cases:
/// * a particle at the origin, so the grid's origin (the bounding-box corner) is exactly 0 and
///   cell faces are at k·c for the grid's cell size c = R·(1 + 1e-9); particles are placed on
///   those faces and on faces at k·R (where a grid with cell size exactly R would put them), on
///   one axis or on all (cell corners);
/// * coincident particles (distance 0 is a neighbour; a particle is not its own neighbour);
/// * pairs at distance R·(1 − 4ε), R, R·(1 + 4ε) in random directions (after rounding, within a
///   few ulps of R on either side), and axis-aligned pairs at exactly R (excluded: the test is
///   strict, |x_i − x_j| < R).
fn cloud<const D: usize>(n_random: usize, seed: u64) -> (Vec<Vector<D>>, CloudStats) {
    let mut rng = SplitMix(seed);
    // Mean count ≈ n · (ball volume) / L^D = 30.
    let ball = if D == 2 { std::f64::consts::PI * R * R } else { 4.0 / 3.0 * std::f64::consts::PI * R * R * R };
    let side = (n_random as f64 * ball / 30.0).powf(1.0 / D as f64);
    let cells_per_side = (side / R).floor() as usize;
    let mut pts = Vec::new();
    let mut stats = CloudStats::default();
    pts.push(Vector::<D>::zeros());
    for _ in 0..n_random {
        pts.push(Vector::<D>::from_fn(|_, _| rng.f64() * side));
    }
    stats.random = n_random;
    let grid_cell = R * (1.0 + 1e-9);
    for k in 0..=cells_per_side {
        for cell in [R, grid_cell] {
            let face = k as f64 * cell;
            for _ in 0..8 {
                // On one axis's face, random elsewhere.
                let axis = rng.below(D);
                pts.push(Vector::<D>::from_fn(|i, _| if i == axis { face } else { rng.f64() * side }));
                // On a cell corner (every coordinate on a face).
                pts.push(Vector::<D>::from_fn(|_, _| rng.below(cells_per_side + 1) as f64 * cell));
                stats.on_cell_faces += 2;
            }
        }
    }
    for _ in 0..100 {
        let p = pts[rng.below(pts.len())];
        pts.push(p);
        stats.coincident += 1;
    }
    let eps = f64::EPSILON;
    for _ in 0..300 {
        let a = Vector::<D>::from_fn(|_, _| R + rng.f64() * (side - 2.0 * R));
        let u = rng.unit::<D>();
        pts.push(a);
        for f in [1.0 - 4.0 * eps, 1.0, 1.0 + 4.0 * eps] {
            pts.push(a + u * (R * f));
        }
        // Axis-aligned at exactly R: coordinates on a 2^-12 grid, so a ± R is exact.
        let q = Vector::<D>::from_fn(|_, _| ((R + rng.f64() * (side - 2.0 * R)) * 4096.0).floor() / 4096.0);
        let mut e = Vector::<D>::zeros();
        e[rng.below(D)] = R;
        pts.push(q);
        pts.push(q + e);
        stats.pairs_near_radius += 6;
    }
    (pts, stats)
}

/// Asserts that `grid` has, for every particle, exactly the neighbours of `reference` (as sets:
/// the grid's order is by cell, the reference's by index), with no duplicates.
fn assert_same_sets(grid: &NeighbourList, reference: &NeighbourList, what: &str) {
    assert_eq!(grid.len(), reference.len(), "{what}: number of particles");
    assert_eq!(grid.indices.len(), reference.indices.len(), "{what}: total number of neighbour pairs");
    for i in 0..reference.len() {
        let mut g = grid.of(i).to_vec();
        g.sort_unstable();
        assert_eq!(g, reference.of(i), "{what}: neighbours of particle {i}");
    }
}

/// Counts pairs whose squared distance is exactly R² and within 1e-12 relative of R² on either
/// side, to show the cloud really probes the radius.
fn radius_pairs<const D: usize>(pts: &[Vector<D>]) -> (usize, usize, usize) {
    let r2 = R * R;
    let (mut inside, mut at, mut outside) = (0, 0, 0);
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let d2 = (pts[i] - pts[j]).norm_squared();
            if d2 == r2 {
                at += 1;
            } else if (d2 - r2).abs() < 1e-12 * r2 {
                if d2 < r2 {
                    inside += 1
                } else {
                    outside += 1
                }
            }
        }
    }
    (inside, at, outside)
}

fn grid_matches_brute_force<const D: usize>(seed: u64) {
    let (pts, stats) = cloud::<D>(5000, seed);
    let reference = brute_force::neighbour_list(&pts, R);
    let grid = CellGrid::build(&pts, R).neighbour_list(&pts, R);
    let (inside, at, outside) = radius_pairs(&pts);
    eprintln!(
        "{D}D: {} particles ({stats:?}); pairs with d² just inside / exactly at / just outside R²: {inside} / {at} / {outside}; mean neighbours {:.1}",
        pts.len(),
        reference.mean_count()
    );
    assert!(pts.len() >= 5000);
    assert!(inside > 0 && at > 0 && outside > 0, "the cloud must probe the radius");
    assert_same_sets(&grid, &reference, &format!("{D}D"));
    // Each vectorised scan (where the CPU has it) gives the plain scan's lists, entry for entry.
    let plain = CellGrid::build(&pts, R).with_backend(Backend::Plain).neighbour_list(&pts, R);
    for (backend, available) in [(Backend::Avx2, Backend::avx2_available()), (Backend::Avx512, Backend::avx512_available())] {
        if !available {
            eprintln!("SKIPPED {D}D {} scan: not on this CPU", backend.name());
            continue;
        }
        let fast = CellGrid::build(&pts, R).with_backend(backend).neighbour_list(&pts, R);
        assert_eq!((&fast.offsets, &fast.indices), (&plain.offsets, &plain.indices), "{D}D: the {} scan", backend.name());
    }
}

/// Grid and brute force give exactly the same neighbour sets for ≈ 7600 particles in 2D (no
/// tolerance: both searches use the same distance function, see the file's doc).
#[test]
fn cell_grid_matches_brute_force_2d() {
    grid_matches_brute_force::<2>(1);
}

/// Grid and brute force give exactly the same neighbour sets for ≈ 7200 particles in 3D.
#[test]
fn cell_grid_matches_brute_force_3d() {
    grid_matches_brute_force::<3>(2);
}

/// The strict radius test, checked on exact numbers: at |x_i − x_j| = R (exactly representable)
/// not a neighbour, one ulp below R a neighbour, one ulp above not; coincident particles are
/// neighbours of each other but not of themselves. The pairs sit 4R apart so they don't interact.
#[test]
fn radius_is_strict_and_self_is_excluded() {
    fn check<const D: usize>() {
        let mut pts = Vec::new();
        for (k, d) in [R, R.next_down(), R.next_up(), 0.0].into_iter().enumerate() {
            let mut a = Vector::<D>::zeros();
            a[D - 1] = 4.0 * R * k as f64;
            let mut b = a;
            b[0] += d;
            pts.push(a);
            pts.push(b);
        }
        let grid = CellGrid::build(&pts, R).neighbour_list(&pts, R);
        assert_same_sets(&grid, &brute_force::neighbour_list(&pts, R), &format!("{D}D exact"));
        let expect: [&[u32]; 8] = [&[], &[], &[3], &[2], &[], &[], &[7], &[6]];
        for (i, e) in expect.iter().enumerate() {
            assert_eq!(grid.of(i), *e, "{D}D: particle {i}");
        }
    }
    check::<2>();
    check::<3>();
}

/// The neighbour lists (offsets and indices, order included) are identical with 1 and 2 rayon
/// threads — the solver's results must not depend on the thread count. ≈ 7000 particles make four
/// of the grid's 2048-particle chunks, so the parallel gather really splits the work.
#[test]
fn result_is_identical_with_one_and_two_threads() {
    fn run<const D: usize>(pts: &[Vector<D>], threads: usize) -> NeighbourList {
        let pool = ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| CellGrid::build(pts, R).neighbour_list(pts, R))
    }
    fn check<const D: usize>(seed: u64) {
        let (pts, _) = cloud::<D>(5000, seed);
        let one = run(&pts, 1);
        let two = run(&pts, 2);
        assert_eq!(one.offsets, two.offsets, "{D}D offsets");
        assert_eq!(one.indices, two.indices, "{D}D indices");
    }
    check::<2>(3);
    check::<3>(4);
}

/// A particle far outside the cloud (as after an escape) makes the grid enlarge its cells to
/// bound their number; the neighbour sets must still equal brute force exactly.
#[test]
fn far_outlier_enlarges_cells_without_losing_neighbours() {
    fn check<const D: usize>(seed: u64) {
        let (mut pts, _) = cloud::<D>(5000, seed);
        let mut far = Vector::<D>::zeros();
        far[0] = 1e6;
        pts.push(far);
        let grid = CellGrid::build(&pts, R).neighbour_list(&pts, R);
        assert_same_sets(&grid, &brute_force::neighbour_list(&pts, R), &format!("{D}D with outlier"));
    }
    check::<2>(5);
    check::<3>(6);
}

/// Non-finite positions (a run that blew up before the solver's check caught it) must not make
/// the grid hang or panic: such particles have no neighbours and the others keep theirs.
/// (Before the fix the cell-size loop never ended for a coordinate of ±inf, or for a bounding
/// box whose extent overflowed to inf.)
#[test]
fn non_finite_positions_do_not_hang_the_grid() {
    fn check<const D: usize>(seed: u64) {
        let (mut pts, _) = cloud::<D>(2000, seed);
        let mut bad = Vector::<D>::zeros();
        bad[0] = f64::INFINITY;
        pts.push(bad);
        bad[0] = f64::NAN;
        pts.push(bad);
        bad[0] = f64::NEG_INFINITY;
        pts.push(bad);
        bad[0] = 1.5e308;
        pts.push(bad);
        bad[0] = -1.5e308;
        pts.push(bad);
        let grid = CellGrid::build(&pts, R).neighbour_list(&pts, R);
        assert_same_sets(&grid, &brute_force::neighbour_list(&pts, R), &format!("{D}D non-finite"));
        let first_bad = pts.len() - 5;
        for (i, p) in pts.iter().enumerate().skip(first_bad) {
            assert!(grid.of(i).is_empty(), "{D}D: particle {i} at {p:?}");
        }
    }
    check::<2>(7);
    check::<3>(8);
}

/// An empty set of particles and a single particle are valid inputs with no neighbours (exact).
#[test]
fn empty_and_single_particle() {
    let none: Vec<Vector<3>> = Vec::new();
    let l = CellGrid::build(&none, R).neighbour_list(&none, R);
    assert!(l.is_empty() && l.indices.is_empty() && l.offsets == [0]);
    let one = vec![Vector::<2>::new(0.3, -7.0)];
    let l = CellGrid::build(&one, R).neighbour_list(&one, R);
    assert_eq!(l.len(), 1);
    assert!(l.of(0).is_empty());
}

/// Variable resolution (docs/theory.md (27.2)): `neighbour_list_by_support` on cells of the
/// smallest radius gives, for each of the first `n` particles, exactly the set of an O(N²)
/// search with each pair's radius reach · ½(h_i + h_j), over all binned particles (the last
/// ones stand for mirror ghosts: binned, found, but listing nothing themselves). Supports on
/// three lattices' levels (R, R/2, R/4, regions of the cloud like refined zones) and, for a
/// tenth of the particles, anywhere between, so ties, the strictly smaller and the strictly
/// larger side of a pair all occur; no entry twice; the same lists on 1 and 2 threads and on a
/// grid of the largest radius' cells (only the order may differ there).
#[test]
fn variable_supports_match_brute_force() {
    fn check<const D: usize>(seed: u64) {
        let (pts, _) = cloud::<D>(4000, seed);
        let mut rng = SplitMix(seed ^ 0x5eed);
        let support: Vec<f64> = pts
            .iter()
            .map(|x| {
                if rng.below(10) == 0 {
                    R * (0.25 + 0.75 * rng.f64())
                } else if x[0] < 0.3 {
                    0.25 * R
                } else if x[0] < 0.6 {
                    0.5 * R
                } else {
                    R
                }
            })
            .collect();
        let n = pts.len() - pts.len() / 10;
        let reach = 1.1;
        let mut offsets = vec![0];
        let mut indices = Vec::new();
        for i in 0..n {
            for (j, xj) in pts.iter().enumerate() {
                let r = reach * (0.5 * (support[i] + support[j]));
                if i != j && sphsolid::neighbours::cell_grid::distance_squared(&pts[i], xj) < r * r {
                    indices.push(j as u32);
                }
            }
            offsets.push(indices.len());
        }
        let reference = NeighbourList::new(offsets, indices);
        let smallest = support.iter().copied().fold(f64::INFINITY, f64::min);
        let run = |threads: usize, cell: f64| {
            let pool = ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| CellGrid::build(&pts, cell).neighbour_list_by_support(&pts, n, &support, reach))
        };
        let one = run(1, reach * smallest);
        assert_same_sets(&one, &reference, &format!("{D}D variable supports"));
        let (mut larger, mut smaller) = (0usize, 0usize);
        for i in 0..n {
            for &j in reference.of(i) {
                let (hi, hj) = (support[i], support[j as usize]);
                larger += (hj > hi) as usize;
                smaller += (hj < hi) as usize;
            }
        }
        eprintln!(
            "{D}D: {n} listed of {} binned, {} pairs ({larger} to a larger support, {smaller} to a smaller)",
            pts.len(),
            reference.indices.len()
        );
        assert!(larger > 1000 && smaller > 1000, "the cloud must mix supports");
        let two = run(2, reach * smallest);
        assert_eq!((&one.offsets, &one.indices), (&two.offsets, &two.indices), "{D}D: 1 against 2 threads");
        assert_same_sets(&run(2, reach * R), &reference, &format!("{D}D variable supports, cells of the largest radius"));
    }
    check::<2>(11);
    check::<3>(12);
}
