//! Distributed runs without MPI: ranks as threads (`ThreadComm`), each holding its own
//! simulation of the scene with the pair passes split (`DistributedPasses`). Every per-particle
//! field, the energy account and the reactions must be bit for bit those of the plain run, for
//! 1, 2 and 3 ranks (docs/theory.md (29.5)): each particle's sums are the serial sums, term by
//! term, and everything global runs on the full state with the serial code. The same holds
//! under MPI (`tests/mpi.rs`).

use crate::common;

use common::edited_shipped_scene;
use sphsolid::distributed::{Comm, DistributedPasses, RankLoad, SharedComm, ThreadComm};
use sphsolid::run::{run, Ranks, RunOptions};
use sphsolid::scene::Scene;
use sphsolid::simulation::Simulation;
use std::sync::{Arc, Mutex};

/// Every bit of the state a step leaves: per-particle fields of the real particles, plastic
/// points, time, step, energy account, reactions.
fn fingerprint<const D: usize>(sim: &Simulation<D>) -> Vec<u64> {
    let mut v = Vec::new();
    let p = sim.particles();
    let n = sim.n_real();
    for i in 0..n {
        v.push(p.id[i] as u64);
        for k in 0..D {
            v.extend([p.position[i][k], p.velocity[i][k], p.acceleration[i][k]].map(f64::to_bits));
        }
        v.extend(p.stress[i].0.map(f64::to_bits));
        v.extend(p.strain[i].0.map(f64::to_bits));
        v.extend([p.density[i], p.internal_energy[i]].map(f64::to_bits));
        let q = sim.plastic_point(i);
        v.extend([q.plastic_strain_eq.to_bits(), q.yielding as u64]);
        // F under the total-Lagrangian formulation (empty otherwise).
        if let Some(f) = sim.state.deformation_gradient.get(i) {
            v.extend(f.iter().map(|x| x.to_bits()));
        }
    }
    v.extend([sim.time(), sim.state.dt].map(f64::to_bits));
    v.push(sim.steps());
    let e = &sim.state.energy;
    v.extend([e.external_work, e.numerical_dissipation, e.damping_dissipation].map(f64::to_bits));
    for g in &sim.boundary_groups {
        v.extend(g.reaction.iter().map(|x| x.to_bits()));
    }
    v
}

/// `steps` steps, with a neighbour rebuild forced halfway (slow scenes would not rebuild in a
/// short run by themselves; the rebuild re-draws the ranks' pieces).
fn advance<const D: usize>(sim: &mut Simulation<D>, steps: usize) {
    for k in 0..steps {
        if k == steps / 2 {
            sim.force_neighbour_rebuild();
        }
        sim.step(f64::INFINITY).unwrap();
    }
}

/// The plain simulation after [`advance`].
fn plain<const D: usize>(scene: &Scene, steps: usize) -> Simulation<D> {
    let mut sim = Simulation::<D>::new(scene).unwrap();
    advance(&mut sim, steps);
    sim
}

/// The same on `ranks` threads; every rank's fingerprint, and rank 0's load record.
fn distributed<const D: usize>(scene: &Scene, steps: usize, ranks: usize) -> (Vec<Vec<u64>>, RankLoad) {
    let handles: Vec<_> = ThreadComm::group(ranks)
        .into_iter()
        .map(|c| {
            let scene = scene.clone();
            std::thread::spawn(move || {
                let comm: SharedComm = Arc::new(c);
                let load = Arc::new(Mutex::new(RankLoad::default()));
                let mut sim = Simulation::<D>::new(&scene).unwrap();
                let (cc, l) = (comm.clone(), load.clone());
                sim.wrap_formulation(|inner| Box::new(DistributedPasses::new(inner, cc, l)));
                advance(&mut sim, steps);
                let record = load.lock().unwrap().clone();
                (fingerprint(&sim), record)
            })
        })
        .collect();
    let mut prints = Vec::new();
    let mut load0 = None;
    for h in handles {
        let (f, l) = h.join().expect("a rank panicked");
        prints.push(f);
        load0.get_or_insert(l);
    }
    (prints, load0.unwrap())
}

/// The plain run and the runs on 1, 2 and 3 ranks after `steps` steps: every rank's
/// fingerprint equal to the plain one, the load record as (29.1) promises. Returns the plain
/// simulation (for what a test asserts of the run itself).
fn check_scene<const D: usize>(scene: &Scene, steps: usize) -> Simulation<D> {
    let sim = plain::<D>(scene, steps);
    let (reference, rebuilds) = (fingerprint(&sim), sim.rebuilds());
    let fixed = !sim.neighbours_follow_particles();
    if fixed {
        // Total-Lagrangian: the set-up's lists for the whole run, so one piece per rank.
        assert_eq!(rebuilds, 1, "{}: fixed lists are never rebuilt", scene.name);
    } else {
        // The comparison spans a neighbour rebuild after set-up (the pieces are rebuilt then).
        assert!(rebuilds >= 2, "{}: only {rebuilds} rebuilds in {steps} steps", scene.name);
    }
    for ranks in [1, 2, 3] {
        let (prints, load) = distributed::<D>(scene, steps, ranks);
        for (r, f) in prints.iter().enumerate() {
            assert!(f == &reference, "{}: rank {r} of {ranks} differs from the plain run", scene.name);
        }
        assert_eq!(load.ranks, ranks);
        assert_eq!(load.particles_per_rank.len(), ranks);
        assert!(load.particles_per_rank.iter().all(|&k| k > 0), "{}: an idle rank: {:?}", scene.name, load.particles_per_rank);
        // Split by neighbour work within one particle's work of the mean (29.1): at most
        // ~1 + 2·(max work)/(mean work per rank); these small scenes stay below 1.2.
        assert!(load.imbalance < 1.2, "{}: imbalance {} on {ranks} ranks", scene.name, load.imbalance);
        if ranks > 1 {
            assert!(load.halo_per_rank.iter().all(|&h| h > 0), "{}: ranks share a boundary, so each has a halo", scene.name);
        }
        assert_eq!(load.exchanges, 2 * steps as u64, "two gathers per step");
        if fixed {
            assert_eq!(load.repartitions, 1, "{}: the pieces of fixed lists are built once", scene.name);
        }
    }
    sim
}

/// The 2D penalty-contact scene: two free blocks meeting (contact lists across the ranks).
#[test]
fn two_blocks_2d_is_bit_identical_on_1_2_3_ranks() {
    let scene = edited_shipped_scene("two_blocks_2d.toml", &[]);
    check_scene::<2>(&scene, 120);
}

/// The same with a refined zone at the left block's contact face (0.5 mm in its 1 mm lattice,
/// docs/theory.md §27): per-pair h_IJ, and the pieces' one-lattice flags taken from the full
/// lists' (`simd::own_support_only`).
#[test]
fn refined_two_blocks_2d_is_bit_identical_on_1_2_3_ranks() {
    let zone = "[bodies.shape]\ntype = \"box\"\nmin = [0.0, 0.0]\nmax = [0.01, 0.006]\n";
    let scene = edited_shipped_scene(
        "two_blocks_2d.toml",
        &[(zone, &format!("{zone}[[bodies.refine]]\nregion = {{ min = [0.006, 0.0], max = [0.01, 0.006] }}\nspacing = 0.5e-3\n"))],
    );
    let sim = check_scene::<2>(&scene, 120);
    assert!(sim.workspace.simd.own_support_only.iter().any(|f| *f), "some particles take the one-lattice constants");
}

/// The paper's offset collision: a rigid driven block, SPH contact, a fixed base, plasticity.
#[test]
fn offset_collision_is_bit_identical_on_1_2_3_ranks() {
    let scene = edited_shipped_scene("paper_offset_collision.toml", &[("end_time = 1.2e-4", "end_time = 2.0e-5")]);
    check_scene::<3>(&scene, 60);
}

/// The punch on a quarter with two symmetry planes: mirror ghosts in the halo, a velocity
/// boundary's reaction summed over particles of both ranks.
#[test]
fn punch_with_symmetry_planes_is_bit_identical_on_1_2_3_ranks() {
    let scene = edited_shipped_scene("punch_centred_quarter.toml", &[("end_time = 1.0e-4", "end_time = 1.0e-5")]);
    check_scene::<3>(&scene, 60);
}

/// Whole runs through `run` on 2 ranks: rank 0's output files are byte for byte the plain
/// run's (snapshots, .pvd, CSVs); summary.json records the ranks and their particles.
#[test]
fn a_run_on_two_ranks_writes_the_plain_runs_files() {
    let scene = edited_shipped_scene("two_blocks_2d.toml", &[("end_time = 6.0e-5", "end_time = 2.0e-5")]);
    let tmp = std::env::temp_dir().join(format!("sphsolid-distributed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let plain_dir = tmp.join("plain");
    run(&scene, &RunOptions { out_dir: plain_dir.clone(), quiet: true, ..RunOptions::default() }).unwrap();
    let handles: Vec<_> = ThreadComm::group(2)
        .into_iter()
        .map(|c| {
            let (scene, dir) = (scene.clone(), tmp.join(format!("rank{}", c.rank())));
            std::thread::spawn(move || {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
                let options = RunOptions { out_dir: dir, quiet: true, ranks: Some(Ranks(Arc::new(c))), ..RunOptions::default() };
                pool.install(|| run(&scene, &options)).unwrap()
            })
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().expect("a rank panicked")).collect();
    let mut compared = 0;
    for entry in std::fs::read_dir(&plain_dir).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        // The summary has wall times (and the ranks); the manifest names the folder's files.
        if name == "summary.json" || name.starts_with('.') || name.contains("manifest") {
            continue;
        }
        let a = std::fs::read(plain_dir.join(&name)).unwrap();
        let b = std::fs::read(tmp.join("rank0").join(&name)).unwrap_or_else(|e| panic!("rank 0 did not write {name}: {e}"));
        assert!(a == b, "{name} differs between the plain run and rank 0 of two");
        compared += 1;
    }
    assert!(compared >= 5, "snapshots, .pvd and CSVs compared: only {compared} files");
    let d = results[0].summary.distributed.clone().expect("the distributed record");
    assert_eq!(d.ranks, 2);
    assert_eq!(d.particles_per_rank.iter().sum::<usize>(), results[0].summary.particles);
    let text = std::fs::read_to_string(tmp.join("rank0").join("summary.json")).unwrap();
    assert!(text.contains("\"particles_per_rank\""), "summary.json records the ranks' particles");
    std::fs::remove_dir_all(&tmp).unwrap();
}

/// The updated-Lagrangian hourglass force (docs/theory.md (23.4)–(23.7)): each owner advances
/// F of its particles, the full state makes the ghosts' F and X, and the pieces read F, α E_t
/// and X of their halo before the force pass, so the pair sums take the plain run's terms in
/// its order: bit-identical on 1, 2 and 3 ranks, per particle and in every output file.
#[test]
fn ul_hourglass_is_bit_identical_on_1_2_3_ranks() {
    let scene = edited_shipped_scene(
        "punch_centred_quarter.toml",
        &[
            ("end_time = 1.0e-4", "end_time = 1.0e-5"),
            ("gradient_correction = true", "gradient_correction = true\n[sph.ul_hourglass]\nalpha = 1.0"),
        ],
    );
    check_scene::<3>(&scene, 60);
    same_files_on_1_2_3_ranks("ul-hourglass", &scene);
}

/// The output files of a run's folder by name, with their bytes: all but summary.json (wall
/// times, the ranks), the manifest, the checkpoint and hidden files.
fn output_files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n != "summary.json" && n != sphsolid::checkpoint::FILE_NAME && !n.starts_with('.') && !n.contains("manifest"))
        .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
        .collect()
}

/// Whole runs of `scene` through `run` on 1, 2 and 3 ranks: rank 0's folder byte for byte
/// the plain run's; returns the plain run's result.
fn same_files_on_1_2_3_ranks(tag: &str, scene: &Scene) -> sphsolid::run::RunResult {
    let tmp = std::env::temp_dir().join(format!("sphsolid-distributed-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let options = |dir: &str| RunOptions { out_dir: tmp.join(dir), quiet: true, ..RunOptions::default() };
    let whole = run_on_ranks(0, scene, options("plain"));
    let reference = output_files(&tmp.join("plain"));
    assert!(reference.len() >= 5, "{tag}: snapshots, .pvd and CSVs: {:?}", reference.keys());
    for ranks in [1, 2, 3] {
        let dir = format!("ranks{ranks}");
        let got = run_on_ranks(ranks, scene, options(&dir));
        assert_eq!(got.summary.steps, whole.summary.steps);
        assert_eq!(got.summary.distributed.map(|d| d.ranks), Some(ranks));
        let files = output_files(&tmp.join(&dir));
        assert_eq!(files.keys().collect::<Vec<_>>(), reference.keys().collect::<Vec<_>>(), "{tag} on {ranks} ranks: the same files");
        for (name, bytes) in &reference {
            assert!(&files[name] == bytes, "{tag}: {name} differs between the plain run and rank 0 of {ranks}");
        }
    }
    // Clean-up only: a failure to remove the scratch folder is not the test's.
    let _ = std::fs::remove_dir_all(&tmp);
    whole
}

/// The plastic punch under the total-Lagrangian formulation (docs/theory.md §12) with its
/// hourglass control scaled by the tangent (12.9): 10 µs (about 400 steps), outputs every 2.5 µs.
const TL_PUNCH: [(&str, &str); 3] = [
    ("end_time = 1.0e-4", "end_time = 1.0e-5"),
    ("output_interval = 1.0e-5", "output_interval = 2.5e-6"),
    ("[sph]\n", "[sph]\nformulation = \"total_lagrangian\"\nhourglass_control = 1.0\nhourglass_scaling = \"tangent\"\n"),
];

/// Total-Lagrangian runs on ranks (docs/theory.md §29): the reference lists split by their
/// work, each piece built once with its pairs' ∇₀W and hourglass weights, F gathered with L.
/// The punch quarter has mirror ghosts in the halo (their F the images of their sources') and
/// yields under the punch, so the tangent hourglass moduli of the halo matter too.
#[test]
fn total_lagrangian_plastic_punch_is_bit_identical_on_1_2_3_ranks() {
    let scene = edited_shipped_scene("punch_centred_quarter.toml", &TL_PUNCH);
    let sim = check_scene::<3>(&scene, 300);
    let yielded = (0..sim.n_real()).filter(|&i| sim.plastic_point(i).plastic_strain_eq > 0.0).count();
    assert!(yielded >= 10, "the punch yields: {yielded} plastic particles after 300 steps");
    let whole = same_files_on_1_2_3_ranks("tl-punch", &scene);
    assert!(whole.summary.steps >= 300, "{} steps", whole.summary.steps);
}

/// An elastic total-Lagrangian scene with hourglass control (elastic modulus): the clamped
/// plate of Gray, Monaghan & Swift in its first 3 ms (about 330 steps), 2D plane strain.
#[test]
fn total_lagrangian_elastic_plate_is_bit_identical_on_1_2_3_ranks() {
    let edits = [("end_time = 0.6", "end_time = 3.0e-3"), ("output_interval = 0.01", "output_interval = 5.0e-4")];
    let scene = edited_shipped_scene("oscillating_plate.toml", &edits);
    assert!(scene.sph.hourglass_control > 0.0);
    check_scene::<2>(&scene, 300);
    same_files_on_1_2_3_ranks("tl-plate", &scene);
}

/// `run` on `ranks` ranks as threads (0: the plain run), one rayon thread each; rank 0 in
/// `options.out_dir`, the others in scratch folders taken afresh, as the CLI does. Rank 0's result.
fn run_on_ranks(ranks: usize, scene: &Scene, options: RunOptions) -> sphsolid::run::RunResult {
    let pool = || rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    if ranks == 0 {
        return pool().install(|| run(scene, &options)).unwrap();
    }
    let handles: Vec<_> = ThreadComm::group(ranks)
        .into_iter()
        .map(|c| {
            let (scene, mut options) = (scene.clone(), options.clone());
            std::thread::spawn(move || {
                if c.rank() > 0 {
                    options.out_dir = options.out_dir.with_extension(format!("rank{}", c.rank()));
                    options.mode = sphsolid::output::Mode::Force;
                }
                options.ranks = Some(Ranks(Arc::new(c)));
                pool().install(|| run(&scene, &options)).unwrap()
            })
        })
        .collect();
    handles.into_iter().map(|h| h.join().expect("a rank panicked")).next().unwrap()
}

/// Checkpoints of distributed runs (docs/theory.md §29): a run stopped after 37 steps on 2
/// ranks, its lists partitioned by pass 1 in the ranks' pieces since the last rebuild, resumes
/// on 1 rank (the plain run), on 2 and on 3; one stopped on the plain run resumes on 2. Each
/// folder ends byte for byte as the uninterrupted plain run's (summary.json, the manifest and
/// the checkpoint aside).
#[test]
fn a_checkpoint_resumes_on_another_rank_count() {
    // 3D: there the vectorised pass 1 partitions the lists (the 2D scenes run the plain loops,
    // whose lists keep their rebuild order, and would not test the gathered order).
    checkpoint_resumes_on_other_rank_counts("ckpt", "paper_offset_collision.toml", &[("end_time = 1.2e-4", "end_time = 2.0e-5")]);
}

/// The same under the total-Lagrangian formulation (fixed lists held by the formulation, F in
/// the state): the plastic punch with tangent hourglass control.
#[test]
fn a_total_lagrangian_checkpoint_resumes_on_another_rank_count() {
    checkpoint_resumes_on_other_rank_counts("ckpt-tl", "punch_centred_quarter.toml", &TL_PUNCH);
}

/// The scene `name` with `edits` written to a scratch folder, run whole on the plain run and
/// cut at step 37 and resumed on the pairs of rank counts of
/// [`a_checkpoint_resumes_on_another_rank_count`].
fn checkpoint_resumes_on_other_rank_counts(tag: &str, name: &str, edits: &[(&str, &str)]) {
    let tmp = std::env::temp_dir().join(format!("sphsolid-distributed-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let mut text = std::fs::read_to_string(common::shipped_scene_path(name)).unwrap();
    for (from, to) in edits {
        assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once in {name}");
        text = text.replacen(from, to, 1);
    }
    let file = tmp.join(name);
    std::fs::write(&file, &text).unwrap();
    let scene = sphsolid::scene::load(&file).unwrap();
    let base = |dir: &str| RunOptions { out_dir: tmp.join(dir), quiet: true, checkpoint_every: Some(1.0e-5), ..RunOptions::default() };
    let whole = run_on_ranks(0, &scene, base("whole"));
    let files = output_files;
    let reference = files(&tmp.join("whole"));
    assert!(reference.len() >= 5, "{:?}", reference.keys());
    for (written, resumed) in [(2, 0), (2, 2), (2, 3), (0, 2)] {
        let dir = format!("cut_{written}_{resumed}");
        let first = run_on_ranks(written, &scene, RunOptions { stop_at_step: Some(37), ..base(&dir) });
        assert_eq!(first.summary.status, sphsolid::output::RunStatus::Interrupted);
        assert!(first.summary.steps == 37 && 37 < whole.summary.steps / 2, "stopped midway at 37 of {} steps", whole.summary.steps);
        let last = run_on_ranks(resumed, &scene, RunOptions { mode: sphsolid::output::Mode::Resume, ..base(&dir) });
        assert_eq!(last.summary.status, sphsolid::output::RunStatus::Completed);
        assert_eq!(last.summary.steps, whole.summary.steps);
        assert_eq!(last.summary.distributed.map(|d| d.ranks), (resumed > 0).then_some(resumed));
        let got = files(&tmp.join(&dir));
        assert_eq!(got.keys().collect::<Vec<_>>(), reference.keys().collect::<Vec<_>>(), "{dir}: the same files");
        for (name, bytes) in &reference {
            assert!(
                &got[name] == bytes,
                "{tag}: written on {written} ranks, resumed on {resumed}: {name} differs from the uninterrupted run's"
            );
        }
    }
    std::fs::remove_dir_all(&tmp).unwrap();
}

/// The non-local radial return (docs/theory.md (23.8)–(23.10)) sums over each particle's own
/// list in a fixed order, so on ranks it gives the plain run's bits too.
#[test]
fn nonlocal_plasticity_is_bit_identical_on_1_2_3_ranks() {
    let scene = edited_shipped_scene(
        "punch_centred_quarter.toml",
        &[
            ("end_time = 1.0e-4", "end_time = 1.0e-5"),
            ("gradient_correction = true", "gradient_correction = true\n[sph.nonlocal_plasticity]\nweight = 1.0"),
        ],
    );
    check_scene::<3>(&scene, 60);
}
