//! The vectorised neighbour loops (`sphsolid::simd`) give the same step as the plain
//! pair-by-pair loops (the reference implementation) to round-off: the same scenes are run for
//! a number of steps both ways and positions, velocities, stresses and densities compared.
//! The backend is each simulation's own setting, so the cases run as separate tests in
//! parallel. Every vectorised run asserts that its passes really took the vectorised loops.
//! Each scene is compared for both vectorised backends, AVX-512 and AVX2. On a
//! CPU without AVX-512 there is nothing to compare for it: each test says so on stderr
//! (SKIPPED) and goes on with AVX2; `SPHSOLID_REQUIRE_AVX512=1` turns that into a failure (for a
//! machine that should have it), and the same for AVX2 with `SPHSOLID_REQUIRE_AVX2=1`.

use sphsolid::kernel::KernelKind;
use sphsolid::scene::{self, Formulation, HourglassScaling, Scene};
use sphsolid::simd::{Backend, PACKED_X_MAX_PARTICLES};
use sphsolid::simulation::SimulationOptions;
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

fn run<const D: usize>(scene: &Scene, steps: usize, backend: Backend, packed_x_max_particles: usize) -> State {
    let mut sim = Simulation::<D>::with_options(scene, SimulationOptions { backend, packed_x_max_particles }).unwrap();
    assert_eq!(sim.backend(), backend);
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
    let (vectorised, plain) = sim.passes_by_backend();
    match backend {
        // Pass 1 (and pass 2 unless the artificial stress keeps it plain) of every step.
        Backend::Avx512 => assert!(
            vectorised >= steps as u64,
            "the AVX-512 backend ran {vectorised} vectorised passes in {steps} steps: the fast path did not run"
        ),
        Backend::Avx2 => assert!(
            vectorised >= steps as u64,
            "the AVX2 backend ran {vectorised} vectorised passes in {steps} steps: the fast path did not run"
        ),
        _ => assert_eq!(vectorised, 0, "the plain backend ran vectorised passes"),
    }
    let _ = plain;
    let n = sim.n_real();
    let p = &sim.particles();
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
    if scale == 0.0 {
        diff
    } else {
        diff / scale
    }
}

/// Whether this CPU runs the AVX-512 loops; if not, says so loudly (and fails when the machine
/// is required to have them).
fn avx512_or_skip(label: &str) -> bool {
    if Backend::avx512_available() {
        return true;
    }
    let required = std::env::var("SPHSOLID_REQUIRE_AVX512").is_ok_and(|v| v == "1");
    assert!(!required, "{label}: SPHSOLID_REQUIRE_AVX512=1 but this CPU has no AVX-512F/VL");
    eprintln!("SKIPPED {label}: this CPU has no AVX-512; the vectorised loops cannot run here, nothing was compared");
    false
}

fn compare<const D: usize>(label: &str, scene: &Scene, steps: usize) {
    compare_packed::<D>(label, scene, steps, PACKED_X_MAX_PARTICLES)
}

/// Whether this CPU runs the AVX2 loops (as [`avx512_or_skip`], with `SPHSOLID_REQUIRE_AVX2`).
fn avx2_or_skip(label: &str) -> bool {
    if Backend::avx2_available() {
        return true;
    }
    let required = std::env::var("SPHSOLID_REQUIRE_AVX2").is_ok_and(|v| v == "1");
    assert!(!required, "{label}: SPHSOLID_REQUIRE_AVX2=1 but this CPU has no AVX2/FMA");
    eprintln!("SKIPPED {label}: this CPU has no AVX2 and FMA; the AVX2 loops cannot run here, nothing was compared");
    false
}

fn compare_packed<const D: usize>(label: &str, scene: &Scene, steps: usize, packed_x_max_particles: usize) {
    let mut backends = Vec::new();
    if avx512_or_skip(&format!("{label}, AVX-512")) {
        backends.push(Backend::Avx512);
    }
    if avx2_or_skip(&format!("{label}, AVX2")) {
        backends.push(Backend::Avx2);
    }
    if backends.is_empty() {
        return;
    }
    let plain = run::<D>(scene, steps, Backend::Plain, packed_x_max_particles);
    for backend in backends {
        let fast = run::<D>(scene, steps, backend, packed_x_max_particles);
        let errors = [
            ("position", rel(&fast.x, &plain.x)),
            ("velocity", rel(&fast.v, &plain.v)),
            ("stress", rel(&fast.s, &plain.s)),
            ("density", rel(&fast.rho, &plain.rho)),
        ];
        let name = backend.name();
        eprintln!("{label}, {name} ({steps} steps): {errors:?}");
        for (what, e) in errors {
            assert!(e < 1e-9, "{label}: {what} differs by {e:e} (relative to its largest value) between the {name} and the plain step");
        }
    }
}

// 3D, symmetry ghosts, plasticity, damping, Bonet–Lok correction (1000 particles: pass 1
// stores the kernel factors for pass 2; the 4000-particle punch below is above
// `kinematics::KERNEL_FACTOR_CACHE_BYTES` and evaluates them again).
#[test]
fn uniaxial_cube() {
    compare::<3>("uniaxial cube", &load("uniaxial_cube_perfect.toml"), 60);
}

/// 3D with artificial viscosity and a prescribed-velocity punch (plastic under the punch); the
/// same with X gathered instead of packed (the loop of scenes above 2¹⁹ particles); without the
/// gradient correction (docs/theory.md (5.2), as in the paper), and with Wendland C2.
#[test]
fn punch() {
    let mut punch = load("punch_centred.toml");
    compare::<3>("punch", &punch, 30);
    compare_packed::<3>("punch, X gathered", &punch, 30, 0);
    punch.sph.gradient_correction = false;
    compare::<3>("punch, uncorrected", &punch, 30);
    punch.sph.kernel = KernelKind::WendlandC2;
    compare::<3>("punch, uncorrected, Wendland C2", &punch, 30);
}

/// 2D, two bodies with penalty contact (the contact loop itself is plain in both).
#[test]
fn two_dimensional() {
    compare::<2>("two blocks 2D", &load("two_blocks_2d.toml"), 60);
}

/// The passes (vectorised, plain) that `steps` steps of `scene` run on `backend`.
fn passes<const D: usize>(scene: &Scene, steps: usize, backend: Backend) -> (u64, u64) {
    let mut sim =
        Simulation::<D>::with_options(scene, SimulationOptions { backend, packed_x_max_particles: PACKED_X_MAX_PARTICLES }).unwrap();
    let before = sim.passes_by_backend();
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
    let after = sim.passes_by_backend();
    (after.0 - before.0, after.1 - before.1)
}

/// Artificial stress (docs/theory.md (7.1)–(7.3)) in the vectorised momentum pass: the shipped
/// 2D plate (ε = 0.3, n = 4, in bending: tensile and compressive principal stresses), the 3D
/// punch with it (viscosity, plasticity, symmetry ghosts), with Wendland C2, whose value the
/// pair weight takes, and the paper's collision (two bodies sharing the sums: the term acts
/// within each body only, a mask per lane). Every pass of these runs vectorised; a fractional exponent (fⁿ by
/// `powf`) keeps the momentum pass plain, as does variable resolution.
#[test]
fn artificial_stress() {
    let plate = load("oscillating_plate_updated_lagrangian.toml");
    assert!(plate.sph.artificial_stress.is_some());
    compare::<2>("oscillating plate, artificial stress", &plate, 40);
    let mut punch = load("punch_centred.toml");
    punch.sph.artificial_stress = Some(scene::ArtificialStress { epsilon: 0.3, exponent: 4.0 });
    compare::<3>("punch, artificial stress", &punch, 30);
    let mut wendland = punch.clone();
    wendland.sph.kernel = KernelKind::WendlandC2;
    compare::<3>("punch, artificial stress, Wendland C2", &wendland, 30);
    // Two bodies sharing the sums (the paper's collision): the term only within each body.
    let mut collision = load("paper_offset_collision.toml");
    collision.sph.artificial_stress = Some(scene::ArtificialStress { epsilon: 0.3, exponent: 4.0 });
    compare::<3>("offset collision, artificial stress", &collision, 40);
    let mut fractional = punch.clone();
    fractional.sph.artificial_stress = Some(scene::ArtificialStress { epsilon: 0.3, exponent: 2.5 });
    compare::<3>("punch, artificial stress n = 2.5", &fractional, 10);
    for (backend, available) in [(Backend::Avx512, Backend::avx512_available()), (Backend::Avx2, Backend::avx2_available())] {
        if !available {
            continue;
        }
        let name = backend.name();
        assert_eq!(passes::<2>(&plate, 3, backend), (6, 0), "plate: the {name} backend ran plain passes");
        assert_eq!(passes::<3>(&punch, 3, backend), (6, 0), "punch: the {name} backend ran plain passes");
        assert_eq!(passes::<3>(&fractional, 3, backend), (3, 3), "n = 2.5: the {name} momentum pass is the plain one");
    }
}

/// Variable resolution (docs/theory.md §27): the refined off-centre punch (1, 0.5 and 0.25 mm
/// lattices, h_IJ = ½(h_I + h_J) per pair (27.1), Monaghan's ℓ = ½h_IJ). Both vectorised
/// loops take h_IJ per lane (`compare` asserts that every pass of each ran vectorised). The same
/// 1e-9 bound as the uniform scenes: the per-lane constants (1/h by division, h^−(D+2) by
/// products of it) differ from the plain kernel's by round-off only. Also: one thread and two
/// give the same step on each backend, bit for bit; `auto` runs no plain pass.
#[test]
fn variable_resolution() {
    let label = "punch, refined zones";
    let scene = load("punch_offset_refined.toml");
    let steps = 40;
    compare::<3>(label, &scene, steps);
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    for (backend, available) in [(Backend::Avx512, Backend::avx512_available()), (Backend::Avx2, Backend::avx2_available())] {
        if !available {
            continue;
        }
        let one = pool(1).install(|| run::<3>(&scene, steps, backend, PACKED_X_MAX_PARTICLES));
        let two = pool(2).install(|| run::<3>(&scene, steps, backend, PACKED_X_MAX_PARTICLES));
        for (what, a, b) in
            [("position", &one.x, &two.x), ("velocity", &one.v, &two.v), ("stress", &one.s, &two.s), ("density", &one.rho, &two.rho)]
        {
            assert!(a == b, "{label}: the {} {what} depends on the thread count", backend.name());
        }
    }
    let mut auto = Simulation::<3>::new(&scene).unwrap();
    let before = auto.passes_by_backend();
    for _ in 0..2 {
        auto.step(f64::INFINITY).unwrap();
    }
    let after = auto.passes_by_backend();
    if auto.backend().vectorised() {
        assert_eq!((after.0 - before.0, after.1 - before.1), (4, 0), "{label}: `auto` ({:?}) ran plain passes", auto.backend());
    }
}

/// Under variable resolution a particle whose neighbours all share its support takes the
/// constants of its h once (`simd::Scratch::own_support_only`) instead of per block: the same
/// operations on h_J = h_I, so the step must be the same bit for bit as with the per-lane
/// constants everywhere (the flags cleared after set-up and after every step; no rebuild
/// happens in these steps, so none sets them again).
#[test]
fn one_lattice_constants_are_the_per_lane_ones() {
    let scene = load("punch_offset_refined.toml");
    let steps = 30;
    for (backend, available) in [(Backend::Avx512, Backend::avx512_available()), (Backend::Avx2, Backend::avx2_available())] {
        if !available {
            eprintln!("SKIPPED one-lattice constants, {}: this CPU cannot run its loops", backend.name());
            continue;
        }
        let opts = SimulationOptions { backend, packed_x_max_particles: PACKED_X_MAX_PARTICLES };
        let mut flagged = Simulation::<3>::with_options(&scene, opts).unwrap();
        let mut per_lane = Simulation::<3>::with_options(&scene, opts).unwrap();
        let flags = &flagged.workspace.simd.own_support_only;
        let own = flags.iter().filter(|f| **f).count();
        eprintln!("one-lattice constants, {}: {own} of {} particles", backend.name(), flags.len());
        assert!(own > 0 && own < flags.len(), "the refined punch has particles of both kinds: {own} of {}", flags.len());
        let rebuilds = per_lane.state.order.rebuilds;
        for _ in 0..steps {
            per_lane.workspace.simd.own_support_only.clear();
            flagged.step(f64::INFINITY).unwrap();
            per_lane.step(f64::INFINITY).unwrap();
        }
        assert_eq!(per_lane.state.order.rebuilds, rebuilds, "a rebuild would set the flags again");
        let (a, b) = (flagged.particles(), per_lane.particles());
        assert!(a.position == b.position && a.velocity == b.velocity, "{}: the motion differs", backend.name());
        assert!(a.stress == b.stress && a.density == b.density, "{}: the stress or density differs", backend.name());
    }
}

/// Total-Lagrangian sums: 2D with hourglass control (the shipped plate), 3D with hourglass
/// control, viscosity and a prescribed punch, and 3D without either. The hourglass force is
/// the small difference (F_I + F_J) X_IJ − 2 x_IJ of two lengths of the pair's size, so the
/// round-off of either loop is amplified by 1/strain there: 1e-11 (velocity) and 3e-10
/// (stress, max-normed) on the plate after 200 steps, 1e-16 without hourglass control.
#[test]
fn total_lagrangian() {
    compare::<2>("oscillating plate, total-Lagrangian", &load("oscillating_plate.toml"), 200);
    let mut punch = load("punch_centred.toml");
    punch.sph.formulation = Formulation::TotalLagrangian;
    punch.sph.hourglass_control = 1.0;
    compare::<3>("punch, total-Lagrangian", &punch, 30);
    // Tangent-scaled (docs/theory.md (12.9)): 400 steps reach ~10 µm depth, where the plastic
    // zone under the footprint edge has formed (its IoU is verified there), so the pair minimum
    // of the per-particle moduli is exercised.
    punch.sph.hourglass_scaling = HourglassScaling::Tangent;
    compare::<3>("punch, total-Lagrangian, tangent-scaled hourglass", &punch, 400);
    punch.sph.hourglass_scaling = HourglassScaling::Elastic;
    punch.sph.hourglass_control = 0.0;
    punch.sph.artificial_viscosity = None;
    compare::<3>("punch, total-Lagrangian, no hourglass or viscosity", &punch, 30);
}

/// Asking for AVX-512 (or AVX2) on a CPU without it is refused at set-up, never a silent fallback.
#[test]
fn avx512_is_refused_where_the_cpu_lacks_it() {
    let scene = load("two_blocks_2d.toml");
    let r = Simulation::<2>::with_options(&scene, SimulationOptions { backend: Backend::Avx512, ..SimulationOptions::default() });
    if Backend::avx512_available() {
        assert_eq!(r.unwrap().backend(), Backend::Avx512);
    } else {
        let e = r.err().expect("AVX-512 accepted on a CPU without it").to_string();
        assert!(e.contains("backend") && e.contains("AVX-512"), "{e}");
    }
    let r = Simulation::<2>::with_options(&scene, SimulationOptions { backend: Backend::Avx2, ..SimulationOptions::default() });
    if Backend::avx2_available() {
        assert_eq!(r.unwrap().backend(), Backend::Avx2);
    } else {
        let e = r.err().expect("AVX2 accepted on a CPU without it").to_string();
        assert!(e.contains("backend") && e.contains("AVX2 and FMA"), "{e}");
    }
    let plain =
        Simulation::<2>::with_options(&scene, SimulationOptions { backend: Backend::Plain, ..SimulationOptions::default() }).unwrap();
    assert_eq!(plain.backend(), Backend::Plain);
    // `auto`: AVX-512 where the CPU has it, else AVX2 with FMA, else the plain loops.
    let auto = Simulation::<2>::with_options(&scene, SimulationOptions::default()).unwrap();
    let expected = if Backend::avx512_available() {
        Backend::Avx512
    } else if Backend::avx2_available() {
        Backend::Avx2
    } else {
        Backend::Plain
    };
    assert_eq!(auto.backend(), expected);
}
