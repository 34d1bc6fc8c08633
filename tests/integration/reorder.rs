//! Issue 5, item 2: particles are re-sorted into spatial order as they move (`sph.reorder`).
//! A re-sort only reorders the floating-point sums, so a run's results per particle id must not
//! depend on it beyond round-off — whether the solver re-sorts at every rebuild or never, or
//! starts from a random order — and it must stay independent of the thread count. Probes
//! follow their material particle across re-sorts, and `auto` leaves an ordered lattice under
//! small deformation alone (the accuracy tests keep their exact results) but restores the order
//! of a shuffled one.

use crate::common;
use common::*;
use sphsolid::scene::{self, Reorder, Scene};
use sphsolid::simulation::{RESORT_MIN_SPREAD, RESORT_SPREAD_GROWTH};
use sphsolid::Simulation;
use std::path::Path;

/// The paper's offset collision (`scenes/paper_offset_collision.toml`: plastic aluminium block,
/// rigid steel punch, SPH contact, fixed bottom), with the punch driven at 20 m/s instead of
/// 0.1 m/s so that it yields and the lists are rebuilt within a few hundred steps.
fn collision(reorder: Reorder) -> Scene {
    let mut s = scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper_offset_collision.toml")).unwrap();
    s.bodies[1].initial_velocity = scene::InitialVelocity::Uniform([0.0, 0.0, -20.0]);
    s.sph.reorder = reorder;
    s
}

/// Steps `steps` times, forcing a neighbour rebuild (and so, with `always`, a re-sort) every
/// `every` steps on top of the skin's own rebuilds.
fn run<const D: usize>(sim: &mut Simulation<D>, steps: usize, every: usize) {
    for k in 1..=steps {
        sim.step(f64::INFINITY).unwrap();
        if k % every == 0 {
            sim.force_neighbour_rebuild();
        }
    }
}

/// A fixed pseudo-random permutation that keeps each body's range.
fn shuffle_within_bodies<const D: usize>(sim: &Simulation<D>, seed: u64) -> Vec<u32> {
    let mut order = Vec::with_capacity(sim.n_real());
    for (k, b) in sim.bodies().iter().enumerate() {
        let local = sphsolid::particles::pseudo_random_permutation(b.range.len(), seed + k as u64);
        order.extend(local.iter().map(|&i| b.range.start as u32 + i));
    }
    order
}

/// Largest per-id difference between two runs of the same scene, relative to the largest
/// magnitude of each field: (position, velocity, stress, ε̄p).
fn per_id_difference<const D: usize>(a: &Simulation<D>, b: &Simulation<D>) -> [f64; 4] {
    assert_eq!(a.n_real(), b.n_real());
    let n = a.n_real();
    let (pa, pb) = (&a.particles(), &b.particles());
    let mut diff = [0.0f64; 4];
    let mut scale = [0.0f64; 4];
    for id in 0..n as u32 {
        let (i, j) = (a.index_of_id(id), b.index_of_id(id));
        assert_eq!((pa.id[i], pb.id[j]), (id, id), "index_of_id does not invert particles.id");
        let d = [
            (pa.position[i] - pb.position[j]).norm(),
            (pa.velocity[i] - pb.velocity[j]).norm(),
            (0..6).map(|c| (pa.stress[i].0[c] - pb.stress[j].0[c]).abs()).fold(0.0, f64::max),
            (a.plastic_point(i).plastic_strain_eq - b.plastic_point(j).plastic_strain_eq).abs(),
        ];
        let s = [
            pa.position[i].norm(),
            pa.velocity[i].norm(),
            pa.stress[i].0.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            a.plastic_point(i).plastic_strain_eq,
        ];
        for k in 0..4 {
            diff[k] = diff[k].max(d[k]);
            scale[k] = scale[k].max(s[k]);
        }
    }
    std::array::from_fn(|k| diff[k] / scale[k].max(f64::MIN_POSITIVE))
}

/// Asserts two runs agree per id to round-off (1e-12 of each field's scale), energies included.
fn assert_round_off<const D: usize>(what: &str, a: &mut Simulation<D>, b: &mut Simulation<D>) {
    let d = per_id_difference(a, b);
    let (ea, eb) = (a.energy_report(), b.energy_report());
    let balance = (ea.balance_error - eb.balance_error).abs();
    let strain = relative_error(eb.strain_energy, ea.strain_energy);
    let plastic =
        relative_error(eb.plastic_dissipation, ea.plastic_dissipation).min((eb.plastic_dissipation - ea.plastic_dissipation).abs());
    let contact = relative_error(eb.contact_energy, ea.contact_energy).min((eb.contact_energy - ea.contact_energy).abs());
    eprintln!(
        "{what}: per-id differences x {:.1e}, v {:.1e}, σ {:.1e}, ε̄p {:.1e}; strain energy {strain:.1e}, plastic {plastic:.1e}, contact {contact:.1e}, balance error {:.6e} vs {:.6e}",
        d[0], d[1], d[2], d[3], ea.balance_error, eb.balance_error
    );
    assert!(ea.strain_energy > 0.0, "{what}: nothing deformed");
    for (k, name) in ["position", "velocity", "stress", "eqps"].iter().enumerate() {
        assert!(d[k] <= 1e-12, "{what}: {name} differs by {:e} of its scale", d[k]);
    }
    assert!(strain <= 1e-12 && plastic <= 1e-12 && contact <= 1e-12 && balance <= 1e-12, "{what}: energies differ");
}

/// (a) `off` vs `always` (a re-sort at set-up and at every rebuild): the same physics. (Here
/// the sort cells line up with the search grid's and ties go by id, so each list keeps its
/// order and the per-particle sums even come out bit for bit; only the sums over particles —
/// the energies — are taken in another order. The shuffled start of (b) moves the lists.)
#[test]
fn off_and_always_agree_per_id_to_round_off() {
    let mut off = Simulation::<3>::new(&collision(Reorder::Off)).unwrap();
    let mut always = Simulation::<3>::new(&collision(Reorder::Always)).unwrap();
    assert!(always.particles().id.iter().enumerate().any(|(i, &id)| i != id as usize), "the set-up re-sort left the order unchanged");
    run(&mut off, 300, 25);
    run(&mut always, 300, 25);
    assert!(off.energy_report().plastic_dissipation > 0.0, "the block never yielded");
    assert_eq!(off.resorts(), 0);
    assert_eq!(always.resorts(), always.rebuilds(), "always re-sorts at every rebuild");
    assert!(always.rebuilds() >= 12, "{} rebuilds", always.rebuilds());
    assert_round_off("off vs always", &mut off, &mut always);
}

/// (b) A random order from the start gives the same results per id; a re-sort then brings
/// back the spatial order — the same order, and locality, as the unshuffled run's re-sort.
#[test]
fn a_shuffled_start_gives_the_same_results_and_a_resort_restores_the_order() {
    let mut plain = Simulation::<3>::new(&collision(Reorder::Off)).unwrap();
    let mut shuffled = Simulation::<3>::new(&collision(Reorder::Off)).unwrap();
    let order = shuffle_within_bodies(&shuffled, 0x9e37_79b9_7f4a_7c15);
    shuffled.permute_particles(&order);
    // (A small block: a random order of its 500 particles is only ~2× as spread as a lattice.)
    assert!(shuffled.index_spread() > 1.5 * plain.index_spread(), "{} vs {}", shuffled.index_spread(), plain.index_spread());
    run(&mut plain, 300, 25);
    run(&mut shuffled, 300, 25);
    assert_round_off("set-up order vs shuffled", &mut plain, &mut shuffled);

    let (before, set_up) = (shuffled.index_spread(), plain.index_spread());
    plain.resort();
    shuffled.resort();
    eprintln!(
        "index spread: shuffled {before:.1} → re-sorted {:.1}; set-up order {set_up:.1} → re-sorted {:.1}",
        shuffled.index_spread(),
        plain.index_spread()
    );
    assert_eq!(shuffled.resorts(), 1);
    assert!(shuffled.particles().id == plain.particles().id, "the re-sorted order depends on the order before");
    assert_eq!(shuffled.index_spread(), plain.index_spread());
    assert!(shuffled.index_spread() < 0.5 * before);
    // And the runs go on agreeing after it.
    run(&mut plain, 50, 25);
    run(&mut shuffled, 50, 25);
    assert_round_off("after the re-sort", &mut plain, &mut shuffled);
}

/// (a, b) with mirror ghosts (the quarter head-on collision: symmetry planes x, y: a shuffled
/// start re-sorted at every rebuild against the set-up order kept) and in 2D with penalty
/// contact (two blocks, per-particle contact energy: a shuffled order kept against re-sorts).
#[test]
fn ghosts_and_2d_agree_per_id_when_shuffled_and_resorted() {
    let load = |name: &str, reorder: Reorder| {
        let mut s = scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap();
        s.sph.reorder = reorder;
        s
    };
    let mut quarter = load("paper_headon_collision_quarter.toml", Reorder::Off);
    quarter.bodies[1].initial_velocity = scene::InitialVelocity::Uniform([0.0, 0.0, -20.0]);
    let mut off = Simulation::<3>::new(&quarter).unwrap();
    quarter.sph.reorder = Reorder::Always;
    let mut always = Simulation::<3>::new(&quarter).unwrap();
    always.permute_particles(&shuffle_within_bodies(&always, 99));
    assert!(always.particles().len() > always.n_real(), "no ghosts");
    run(&mut off, 200, 20);
    run(&mut always, 200, 20);
    assert!(always.resorts() >= 10);
    assert_round_off("quarter model with ghosts", &mut off, &mut always);

    // In 2D the blocks move rigidly until they meet (every sum is exactly zero), so the
    // shuffled order is kept throughout (`off`) against re-sorts at every rebuild.
    let mut off = Simulation::<2>::new(&load("two_blocks_2d.toml", Reorder::Off)).unwrap();
    off.permute_particles(&shuffle_within_bodies(&off, 7));
    let mut always = Simulation::<2>::new(&load("two_blocks_2d.toml", Reorder::Always)).unwrap();
    // To the scene's end: the blocks meet, touch and part.
    let mut touched = 0.0f64;
    while off.time() < 6.0e-5 {
        run(&mut off, 20, 20);
        run(&mut always, 20, 20);
        touched = touched.max(off.energy_report().contact_energy);
        always.energy_report(); // (the balance error is relative to the largest energy reported)
    }
    assert!(touched > 0.0, "the blocks never met");
    assert!(always.resorts() >= 10 && off.resorts() == 0);
    assert_round_off("2D blocks, penalty contact", &mut off, &mut always);
}

/// Under the total-Lagrangian formulation the reference neighbours are held by index: no
/// re-sort, whatever is asked.
#[test]
fn total_lagrangian_never_resorts() {
    let mut s = scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/oscillating_plate.toml")).unwrap();
    s.bodies[0].spacing = 0.004;
    let mut sim = Simulation::<2>::new(&s).unwrap();
    sim.resort();
    run(&mut sim, 20, 5);
    assert_eq!(sim.resorts(), 0);
    assert!(sim.particles().id.iter().enumerate().all(|(i, &id)| i == id as usize));
}

/// (c) Re-sorting at every rebuild, 1 and 2 threads give the same bits (the order is a
/// function of positions and ids only; the spread is an integer sum).
#[test]
fn resorting_runs_are_bit_identical_on_1_and_2_threads() {
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = Simulation::<3>::new(&collision(Reorder::Always)).unwrap();
            run(&mut sim, 200, 20);
            let e = sim.energy_report().balance_error;
            (
                sim.particles().id.clone(),
                sim.particles().position.clone(),
                sim.particles().velocity.clone(),
                sim.particles().stress.clone(),
                e.to_bits(),
                sim.resorts(),
                sim.index_spread().to_bits(),
            )
        })
    };
    let one = go(1);
    let two = go(2);
    assert!(one.5 >= 10, "{} re-sorts", one.5);
    assert!(one == two, "1 and 2 threads differ with re-sorts");
}

/// (d) A probe follows its particle: its id stays, `index_of_id` finds the particle wherever
/// the re-sorts put it (its initial position goes with it), and it moves as in a run without
/// re-sorts. Through the whole run loop, `probes.csv` reports the same particle id and the same
/// history as a run without re-sorts, and the snapshots carry `particle_id`.
#[test]
fn a_probe_follows_its_particle_across_resorts() {
    let sc = collision(Reorder::Always);
    let mut sim = Simulation::<3>::new(&sc).unwrap();
    let mut reference = Simulation::<3>::new(&collision(Reorder::Off)).unwrap();
    let point = sc.probes[0].point;
    let id = sim.particles().id[sim.nearest_particle(&point)];
    assert_eq!(id as usize, reference.nearest_particle(&point), "the probe picks another particle when re-sorted");
    let x0 = sim.particles().initial_position[sim.index_of_id(id)];
    let mut indices = std::collections::BTreeSet::new();
    for _ in 0..12 {
        run(&mut sim, 25, 25);
        run(&mut reference, 25, 25);
        let i = sim.index_of_id(id);
        indices.insert(i);
        assert_eq!(sim.particles().id[i], id);
        assert_eq!(sim.particles().initial_position[i], x0);
        let x = sim.particles().position[i];
        let d = (x - reference.particles().position[id as usize]).norm() / x.norm();
        assert!(d <= 1e-12, "probe position off by {d:e}");
    }
    assert!(indices.len() > 1 || sim.index_of_id(id) != id as usize, "the re-sorts never moved the probe's particle");

    // The run loop, with and without re-sorts: same particle column, same histories.
    let mut fast = collision(Reorder::Always);
    fast.run.end_time = 2.0e-5;
    fast.run.output_interval = 5.0e-6;
    let mut slow = fast.clone();
    slow.sph.reorder = Reorder::Off;
    let dir = std::env::temp_dir().join(format!("sphsolid-reorder-{}", std::process::id()));
    let go = |s: &Scene, name: &str| {
        let out = dir.join(name);
        sphsolid::run::run(s, &sphsolid::run::RunOptions { out_dir: out.clone(), quiet: true, ..Default::default() }).unwrap();
        out
    };
    let (a, b) = (go(&fast, "always"), go(&slow, "off"));
    let summary = std::fs::read_to_string(a.join("summary.json")).unwrap();
    let resorts: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert!(resorts["resorts"].as_u64().unwrap() >= 2, "{summary}");
    let rows = |d: &Path| -> Vec<Vec<String>> {
        let text = std::fs::read_to_string(d.join("probes.csv")).unwrap();
        text.lines().skip(1).map(|l| l.split(',').map(str::to_string).collect()).collect()
    };
    let (ra, rb) = (rows(&a), rows(&b));
    assert_eq!(ra.len(), rb.len());
    assert!(ra.len() >= 5);
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(x[2], id.to_string(), "probes.csv names another particle");
        assert_eq!(x[2], y[2]);
        // Positions (x, y, z): equal to the CSV's 10 significant digits.
        for c in 3..6 {
            let (u, v): (f64, f64) = (x[c].parse().unwrap(), y[c].parse().unwrap());
            assert!((u - v).abs() <= 1e-9 * u.abs().max(1e-3), "{x:?} vs {y:?}");
        }
    }
    let vtu = std::fs::read_to_string(a.join("snapshot_00004.vtu")).unwrap();
    assert!(vtu.contains(r#"<DataArray type="UInt32" Name="particle_id""#));
    std::fs::remove_dir_all(&dir).ok();
}

/// A 40³ elastic cube (64 000 particles: its set-up order has an index spread above
/// [`RESORT_MIN_SPREAD`], so the relative rule decides), moving and straining slowly.
fn cube(reorder: Reorder) -> Simulation<3> {
    let mut s = box_scene(3, [0.0; 3], [0.04; 3], 1e-3, elastic(2700.0, 68.6e9, 0.3));
    s.sph.reorder = reorder;
    let mut sim = Simulation::<3>::new(&s).unwrap();
    for i in 0..sim.n_real() {
        let x = sim.particles().position[i];
        // 5 m/s translation and a 20/s shear: strains of 1e-5 over the test.
        sim.state.particles.velocity[i] = sphsolid::math::Vector::<3>::new(5.0 + 20.0 * (x[1] - 0.02), 0.0, 0.0);
    }
    // The motion was set by hand: the energy balance starts from it.
    sim.restart_energy_account();
    sim
}

/// (e) `auto` never re-sorts an ordered lattice in a small-deformation run, while `always`
/// re-sorts at every rebuild of the same run.
#[test]
fn auto_never_resorts_an_ordered_lattice_under_small_deformation() {
    let mut sim = cube(Reorder::Auto);
    let start = sim.index_spread();
    assert!(start > RESORT_MIN_SPREAD, "spread {start} below the floor: the relative rule is not tested");
    for _ in 0..10 {
        sim.step(f64::INFINITY).unwrap();
        sim.force_neighbour_rebuild();
    }
    eprintln!("auto: index spread {start:.1} → {:.1} over {} rebuilds, {} re-sorts", sim.index_spread(), sim.rebuilds(), sim.resorts());
    assert!(sim.rebuilds() >= 11);
    assert_eq!(sim.resorts(), 0, "auto re-sorted an ordered lattice");
    assert!((sim.index_spread() / start - 1.0).abs() < 0.01);

    let mut always = cube(Reorder::Always);
    always.step(f64::INFINITY).unwrap();
    always.force_neighbour_rebuild();
    assert_eq!(always.resorts(), always.rebuilds());
}

/// `auto` restores a shuffled lattice at the next rebuild (the spread is far above twice its
/// reference), once: the order it sorts into stays.
#[test]
fn auto_resorts_a_shuffled_lattice_once() {
    let mut sim = cube(Reorder::Auto);
    let ordered = sim.index_spread();
    let order = shuffle_within_bodies(&sim, 12345);
    sim.permute_particles(&order);
    let shuffled = sim.index_spread();
    assert!(shuffled > RESORT_SPREAD_GROWTH * ordered);
    sim.step(f64::INFINITY).unwrap();
    sim.force_neighbour_rebuild();
    assert_eq!(sim.resorts(), 1, "auto did not restore the order");
    let sorted = sim.index_spread();
    eprintln!("index spread: set-up order {ordered:.1}, shuffled {shuffled:.1}, re-sorted {sorted:.1}");
    assert!(sorted < RESORT_SPREAD_GROWTH * ordered);
    for _ in 0..3 {
        sim.step(f64::INFINITY).unwrap();
        sim.force_neighbour_rebuild();
    }
    assert_eq!(sim.resorts(), 1, "auto keeps re-sorting a sorted lattice");
}
