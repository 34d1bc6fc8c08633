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

/// The plain simulation after [`advance`], and its neighbour rebuilds.
fn plain<const D: usize>(scene: &Scene, steps: usize) -> (Vec<u64>, u64) {
    let mut sim = Simulation::<D>::new(scene).unwrap();
    advance(&mut sim, steps);
    (fingerprint(&sim), sim.rebuilds())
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

fn check_scene<const D: usize>(scene: &Scene, steps: usize) {
    let (reference, rebuilds) = plain::<D>(scene, steps);
    // The comparison spans a neighbour rebuild after set-up (the pieces are rebuilt then).
    assert!(rebuilds >= 2, "{}: only {rebuilds} rebuilds in {steps} steps", scene.name);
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
    }
}

/// The 2D penalty-contact scene: two free blocks meeting (contact lists across the ranks).
#[test]
fn two_blocks_2d_is_bit_identical_on_1_2_3_ranks() {
    let scene = edited_shipped_scene("two_blocks_2d.toml", &[]);
    check_scene::<2>(&scene, 120);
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

/// What the distributed passes do not cover (the total-Lagrangian formulation, the
/// updated-Lagrangian hourglass force) is refused on every rank, before any step.
#[test]
fn total_lagrangian_is_refused_on_several_ranks() {
    let tmp = std::env::temp_dir().join(format!("sphsolid-distributed-refusal-{}", std::process::id()));
    let one = ThreadComm::group(1).pop().unwrap();
    let options = RunOptions { out_dir: tmp.clone(), quiet: true, ranks: Some(Ranks(Arc::new(one))), ..RunOptions::default() };
    let tl = edited_shipped_scene("punch_centred_quarter.toml", &[("[sph]\n", "[sph]\nformulation = \"total_lagrangian\"\n")]);
    let e = run(&tl, &options).unwrap_err().to_string();
    assert!(e.contains("sph.formulation") && e.contains("not supported on several MPI ranks"), "{e}");
    assert!(!tmp.exists(), "a refused run writes nothing");
    // The updated-Lagrangian hourglass force likewise (the pieces carry no F).
    let hg = edited_shipped_scene(
        "punch_centred_quarter.toml",
        &[("gradient_correction = true", "gradient_correction = true\n[sph.ul_hourglass]\nalpha = 1.0")],
    );
    let e = run(&hg, &options).unwrap_err().to_string();
    assert!(e.contains("sph.ul_hourglass") && e.contains("not supported on several MPI ranks"), "{e}");
    assert!(!tmp.exists(), "a refused run writes nothing");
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
    let tmp = std::env::temp_dir().join(format!("sphsolid-distributed-ckpt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    // 3D: there the vectorised pass 1 partitions the lists (the 2D scenes run the plain loops,
    // whose lists keep their rebuild order, and would not test the gathered order).
    let text = std::fs::read_to_string(common::shipped_scene_path("paper_offset_collision.toml"))
        .unwrap()
        .replace("end_time = 1.2e-4", "end_time = 2.0e-5");
    let file = tmp.join("paper_offset_collision.toml");
    std::fs::write(&file, &text).unwrap();
    let scene = sphsolid::scene::load(&file).unwrap();
    let base = |dir: &str| RunOptions { out_dir: tmp.join(dir), quiet: true, checkpoint_every: Some(1.0e-5), ..RunOptions::default() };
    let whole = run_on_ranks(0, &scene, base("whole"));
    let files = |dir: &std::path::Path| -> std::collections::BTreeMap<String, Vec<u8>> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n != "summary.json" && n != sphsolid::checkpoint::FILE_NAME && !n.starts_with('.') && !n.contains("manifest"))
            .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
            .collect()
    };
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
            assert!(&got[name] == bytes, "written on {written} ranks, resumed on {resumed}: {name} differs from the uninterrupted run's");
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
