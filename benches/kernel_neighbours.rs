//! Throughput of the two innermost pieces of every time step:
//!
//! * kernel evaluation: W(r) and ∇W for 100 k pair distances spread over the support, 3D, both
//!   kernels (elements/s = pair evaluations per second);
//! * neighbour search on 100 k particles (a 47³ cubic lattice, spacing dx) with radius 2.4·dx,
//!   the scenes' h/dx: the cell grid build alone, the neighbour-list gather alone, and both.
//!   The mean neighbour count is printed to stderr (56 in the interior of such a lattice, 53.1 over all of it).
//!
//! Run with `cargo bench --bench kernel_neighbours`; the thread count is rayon's default
//! (set `RAYON_NUM_THREADS` to compare).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use sphsolid::kernel::{Kernel, KernelKind};
use sphsolid::math::Vector;
use sphsolid::neighbours::CellGrid;

fn kernel_evaluation(c: &mut Criterion) {
    let h = 2.4e-3;
    let n = 100_000;
    // Pair separations with r spread over [0, 1.05h] along varying directions.
    let pairs: Vec<(Vector<3>, f64)> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let r = 1.05 * h * t;
            let (a, b) = (7.0 * t, 13.0 * t);
            let x = Vector::<3>::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos()) * r;
            (x, r)
        })
        .collect();
    let mut group = c.benchmark_group("kernel");
    group.throughput(Throughput::Elements(n as u64));
    for kind in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
        let k = Kernel::<3>::new(kind, h);
        group.bench_function(format!("{kind:?}/w"), |b| b.iter(|| pairs.iter().map(|(_, r)| k.w(*r)).sum::<f64>()));
        group.bench_function(format!("{kind:?}/gradient"), |b| {
            b.iter(|| pairs.iter().fold(Vector::<3>::zeros(), |acc, (x, r)| acc + k.gradient(x, *r)))
        });
    }
    group.finish();
}

/// A lattice of n[0] × n[1] × n[2] sites at spacing `dx` from `origin`, the first axis fastest.
fn lattice(n: [usize; 3], dx: f64, origin: [f64; 3]) -> Vec<Vector<3>> {
    let mut p = Vec::with_capacity(n.iter().product());
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                p.push(Vector::<3>::new(origin[0] + i as f64 * dx, origin[1] + j as f64 * dx, origin[2] + k as f64 * dx));
            }
        }
    }
    p
}

fn neighbour_search(c: &mut Criterion) {
    let dx = 1e-3;
    let radius = 2.4 * dx;
    let pts = lattice([47; 3], dx, [0.0; 3]);
    let n = pts.len();
    let list = CellGrid::build(&pts, radius).neighbour_list(&pts, radius);
    eprintln!(
        "neighbour search: {n} particles (47³ lattice), radius 2.4·dx, mean neighbour count {:.2}, {} threads",
        list.mean_count(),
        rayon::current_num_threads()
    );

    let mut group = c.benchmark_group("neighbours_3d_100k");
    group.sample_size(20);
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("grid_build", |b| b.iter(|| CellGrid::build(black_box(&pts), radius)));
    let grid = CellGrid::build(&pts, radius);
    group.bench_function("neighbour_list", |b| b.iter(|| grid.neighbour_list(black_box(&pts), radius)));
    group.bench_function("build_and_list", |b| b.iter(|| CellGrid::build(black_box(&pts), radius).neighbour_list(&pts, radius)));
    group.finish();
}

/// Variable resolution (docs/theory.md (27.2)): a 16 mm cube at 1 mm whose slab x < 4 mm is
/// filled at 0.25 mm (a 4:1 refined zone; h = 2.4 dx each, lists to h_IJ (1 + 0.1)), searched
/// by `neighbour_list_by_support` on cells of the smallest radius (each particle scanning its
/// own reach) and, for comparison, on cells of the largest, as the search was before.
fn refined_neighbour_search(c: &mut Criterion) {
    let (coarse, fine) = (1e-3, 0.25e-3);
    let mut pts = Vec::new();
    let mut support = Vec::new();
    for (dx, from, to) in [(fine, 0.0, 4e-3), (coarse, 4e-3, 16e-3)] {
        let (nx, n) = (((to - from) / dx) as usize, (16e-3 / dx) as usize);
        let zone = lattice([nx, n, n], dx, [from + 0.5 * dx, 0.5 * dx, 0.5 * dx]);
        support.extend(std::iter::repeat_n(2.4 * dx, zone.len()));
        pts.extend(zone);
    }
    let (n, reach) = (pts.len(), 1.1);
    let (smallest, largest) = (reach * 2.4 * fine, reach * 2.4 * coarse);
    let list = CellGrid::build(&pts, smallest).neighbour_list_by_support(&pts, n, &support, reach);
    eprintln!(
        "refined neighbour search: {n} particles (4:1 zone), mean list length {:.2}, {} threads",
        list.mean_count(),
        rayon::current_num_threads()
    );
    let mut group = c.benchmark_group("neighbours_3d_refined");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    for (name, cell) in [("cells_of_the_smallest_radius", smallest), ("cells_of_the_largest_radius", largest)] {
        group.bench_function(name, |b| {
            b.iter(|| CellGrid::build(black_box(&pts), cell).neighbour_list_by_support(&pts, n, &support, reach))
        });
    }
    group.finish();
}

criterion_group!(benches, kernel_evaluation, neighbour_search, refined_neighbour_search);
criterion_main!(benches);
