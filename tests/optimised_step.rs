//! The vectorised neighbour loops (`sphsolid::simd`) give the same step as the plain
//! pair-by-pair loops (the reference implementation) to round-off: the same scenes are run for
//! a number of steps both ways and positions, velocities, stresses and densities compared.
//! On a CPU without AVX-512 both runs take the plain loops and the test is trivially true.
//!
//! One test function only: the switch is process-wide.

use sphsolid::kernel::KernelKind;
use sphsolid::scene::{self, Formulation, Scene};
use sphsolid::Simulation;
use std::path::Path;

fn load(name: &str) -> Scene {
    scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

struct State {
    x: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
    rho: Vec<f64>,
}

fn run<const D: usize>(scene: &Scene, steps: usize, fast: bool) -> State {
    sphsolid::simd::set_enabled(fast);
    let mut sim = Simulation::<D>::new(scene).unwrap();
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
    let n = sim.n_real;
    let p = &sim.particles;
    State {
        x: p.position[..n].iter().flat_map(|x| x.iter().copied().collect::<Vec<_>>()).collect(),
        v: p.velocity[..n].iter().flat_map(|x| x.iter().copied().collect::<Vec<_>>()).collect(),
        s: p.stress[..n].iter().flat_map(|s| s.0).collect(),
        rho: p.density[..n].to_vec(),
    }
}

/// max |a − b| / max |b| (with the reference's scale; 0 if both are zero).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

fn compare<const D: usize>(label: &str, scene: &Scene, steps: usize) {
    let plain = run::<D>(scene, steps, false);
    let fast = run::<D>(scene, steps, true);
    let errors = [
        ("position", rel(&fast.x, &plain.x)),
        ("velocity", rel(&fast.v, &plain.v)),
        ("stress", rel(&fast.s, &plain.s)),
        ("density", rel(&fast.rho, &plain.rho)),
    ];
    eprintln!("{label} ({} steps, vectorised loops available: {}): {errors:?}", steps, sphsolid::simd::available());
    for (what, e) in errors {
        assert!(e < 1e-9, "{label}: {what} differs by {e:e} (relative to its largest value) between the vectorised and the plain step");
    }
}

#[test]
fn vectorised_step_equals_plain_step_to_round_off() {
    // 3D, symmetry ghosts, plasticity, damping, Bonet–Lok correction (1000 particles: pass 1
    // stores the kernel factors for pass 2; the 4000-particle punch below is above
    // `kinematics::KERNEL_FACTOR_CACHE_BYTES` and evaluates them again).
    let cube = load("uniaxial_cube_perfect.toml");
    compare::<3>("uniaxial cube", &cube, 60);
    // 3D with artificial viscosity and a prescribed-velocity punch (plastic under the punch).
    let mut punch = load("punch_centred.toml");
    compare::<3>("punch", &punch, 30);
    // The same without the gradient correction (docs/theory.md (5.2), as in the paper), and with
    // Wendland C2.
    // The same with X gathered instead of packed (the loop of scenes above 2¹⁹ particles).
    sphsolid::forces::set_packed_x_max_particles(0);
    compare::<3>("punch, X gathered", &punch, 30);
    sphsolid::forces::set_packed_x_max_particles(sphsolid::forces::PACKED_X_MAX_PARTICLES);
    punch.sph.gradient_correction = false;
    compare::<3>("punch, uncorrected", &punch, 30);
    punch.sph.kernel = KernelKind::WendlandC2;
    compare::<3>("punch, uncorrected, Wendland C2", &punch, 30);
    // 2D, two bodies with penalty contact (the contact loop itself is plain in both).
    let blocks = load("two_blocks_2d.toml");
    compare::<2>("two blocks 2D", &blocks, 60);
    // 2D with artificial stress (the momentum pass is then plain; the gradient pass vectorised).
    let plate = load("oscillating_plate_updated_lagrangian.toml");
    compare::<2>("oscillating plate", &plate, 40);
    // Total-Lagrangian sums: 2D with hourglass control (the shipped plate), 3D with hourglass
    // control, viscosity and a prescribed punch, and 3D without either. The hourglass force is
    // the small difference (F_I + F_J) X_IJ − 2 x_IJ of two lengths of the pair's size, so the
    // round-off of either loop is amplified by 1/strain there: 1e-11 (velocity) and 3e-10
    // (stress, max-normed) on the plate after 200 steps, 1e-16 without hourglass control.
    let plate = load("oscillating_plate.toml");
    compare::<2>("oscillating plate, total-Lagrangian", &plate, 200);
    let mut punch = load("punch_centred.toml");
    punch.sph.formulation = Formulation::TotalLagrangian;
    punch.sph.hourglass_control = 1.0;
    compare::<3>("punch, total-Lagrangian", &punch, 30);
    punch.sph.hourglass_control = 0.0;
    punch.sph.artificial_viscosity = None;
    compare::<3>("punch, total-Lagrangian, no hourglass or viscosity", &punch, 30);
}
