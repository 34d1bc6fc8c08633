//! SPH against the scikit-fem references of `reference/` (issue 4; docs/theory.md §19, flat
//! punch): the flat punch on the 10 × 10 × 5 mm aluminium block, the paper's collision of A onto
//! B with A as a prescribed-velocity (sticking) footprint. Run with
//! `cargo test --test integration long::verification:: -- --nocapture` to see every measured number.
//!
//! Targets (issue 4) and how they are measured here:
//! - force–depth: relative L2 error over the FEM depth samples ≤ 5 % (SPH force = minus the
//!   z reaction of the footprint boundary, sampled at the same depths);
//! - plastic zone: intersection-over-union of the plastic sets ≥ 0.8 at the reference's three
//!   zone depths; a particle is plastic when ε̄p > 0, the FEM point when its nearest quadrature
//!   point has ε̄p > 0 (`plastic_qp`), both at the particle's initial position;
//! - stress–strain at the probe points: relative L2 error of the σzz history ≤ 10 %, the SPH
//!   value at the point being the Shepard interpolation Σ V W σ / Σ V W (docs/theory.md (3.2)) —
//!   the probes sit between particles;
//! - centred punch: the quarter model with two symmetry planes reproduces the full model
//!   (force within 1 %, plastic sets IoU ≥ 0.95);
//! - convergence: the centred quarter model at dx = 1, 0.5, 0.25 mm; the errors fall
//!   monotonically and the least-squares order of the force–depth error is ≥ 0.8.
//!
//! Where SPH misses a target, the assertion is the measured value as a regression bound and
//! says so; the issue stays open on it.

use crate::common;
use common::reference::{interpolate, relative_l2, Reference};
use serde_json::json;
use sphsolid::math::Vector;
use sphsolid::scene::{BoundaryKind, Scene, Shape, SymmetryPlane};
use sphsolid::Simulation;
use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

fn load_scene(name: &str) -> Scene {
    sphsolid::scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{name}.toml"))).unwrap()
}

fn body_box(scene: &Scene) -> ([f64; 3], [f64; 3]) {
    let Shape::Box { min, max } = scene.bodies[0].shape else { panic!("punch block must be a box") };
    (min, max)
}

fn footprint(scene: &Scene) -> usize {
    scene.boundaries.iter().position(|b| matches!(b.kind, BoundaryKind::Velocity { .. })).expect("punch scene has a velocity boundary")
}

fn punch_geometry(scene: &Scene) -> Vec<(&'static str, serde_json::Value)> {
    let (min, max) = body_box(scene);
    let foot = &scene.boundaries[footprint(scene)];
    let BoundaryKind::Velocity { velocity, .. } = foot.kind else { unreachable!() };
    vec![
        ("body_min", json!(min)),
        ("body_max", json!(max)),
        ("footprint_min", json!([foot.region.min[0], foot.region.min[1]])),
        ("footprint_max", json!([foot.region.max[0], foot.region.max[1]])),
        ("punch_velocity", json!(velocity)),
        ("end_time", json!(scene.run.end_time)),
    ]
}

/// The three FEM files of one punch scene, checked against that scene's parameters.
struct PunchRefs {
    name: String,
    force: Reference,
    zone: Reference,
    probe: Reference,
}

impl PunchRefs {
    fn load(name: &str, scene: &Scene) -> PunchRefs {
        let load = |kind: &str| {
            let r = Reference::load(&format!("{name}_{kind}.csv"));
            r.assert_parameters(scene, 0, &punch_geometry(scene));
            r
        };
        PunchRefs { name: name.into(), force: load("force_depth"), zone: load("plastic_zone"), probe: load("probes") }
    }

    fn zone_depths(&self) -> Vec<f64> {
        self.zone.header_json("zone_depths_m").as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    }

    fn probe_points(&self) -> Vec<(String, [f64; 3])> {
        let pts = self.probe.header_json("probe points (m)");
        let mut v: Vec<(String, [f64; 3])> = pts
            .as_object()
            .unwrap()
            .iter()
            .map(|(k, v)| {
                let a: Vec<f64> = v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                (k.clone(), [a[0], a[1], a[2]])
            })
            .collect();
        v.sort_by(|a, b| a.0.cmp(&b.0));
        v
    }
}

/// The scene at particle spacing `dx`, with the fixed bottom and the footprint each selecting
/// exactly one particle layer at every spacing, as the shipped scenes do at their own spacing.
/// The shipped regions' z bounds are the cell faces one spacing inside the body (fixed
/// z ≤ min + dx, footprint z ≥ max − dx, with dx = 0.5 mm); they are moved to the cell faces of
/// the new lattice. Bounds on cell faces are dx/2 from the nearest particle centres, so no
/// particle sits on a bound (at dx = 1 mm the shipped z ≤ 0.5 mm would). One layer, not a fixed
/// physical thickness: the held layer's centre is dx/2 inside the face the FEM holds, so the
/// SPH boundary conditions converge to the FEM's as dx → 0 (a fixed 0.5 mm layer would be a
/// different, thinner block at every spacing and cannot be represented at dx = 1 mm).
fn scene_at_spacing(mut scene: Scene, dx: f64) -> Scene {
    let (min, max) = body_box(&scene);
    let base = scene.bodies[0].spacing;
    for b in &mut scene.boundaries {
        match b.kind {
            BoundaryKind::Fixed => {
                assert!((b.region.max[2] - (min[2] + base)).abs() < 1e-9 * base, "fixed region is not the bottom layer");
                b.region.max[2] = min[2] + dx;
            }
            BoundaryKind::Velocity { .. } => {
                assert!((b.region.min[2] - (max[2] - base)).abs() < 1e-9 * base, "footprint region is not the top layer");
                b.region.min[2] = max[2] - dx;
            }
            BoundaryKind::Traction { .. } | BoundaryKind::Pressure { .. } => panic!("punch scenes have no tractions or pressures"),
        }
    }
    scene.bodies[0].spacing = dx;
    scene.name = format!("{}_dx{:.0}um", scene.name, dx * 1e6);
    scene
}

/// The half model y ≥ `y0` of a scene that is mirror symmetric about y = y0 (body and
/// footprint): exact for this rate-independent problem (the FEM reference is solved the same
/// way). Forces of the half are × 2 for the full body.
fn half_model_y(mut scene: Scene, y0: f64) -> Scene {
    let (min, max) = body_box(&scene);
    assert!((min[1] + max[1] - 2.0 * y0).abs() < 1e-12, "body is not symmetric about y = {y0}");
    let f = footprint(&scene);
    let r = scene.boundaries[f].region;
    assert!((r.min[1] + r.max[1] - 2.0 * y0).abs() < 1e-12, "footprint is not symmetric about y = {y0}");
    scene.bodies[0].shape = Shape::Box { min: [min[0], y0, min[2]], max };
    scene.boundaries[f].region.min[1] = y0;
    scene.symmetry.push(SymmetryPlane { axis: 1, position: y0 });
    scene.name = format!("{}_half", scene.name);
    scene
}

struct PunchRun {
    sim: Simulation<3>,
    /// Full-body footprint force (N) at the sample depths, from depth 0.
    depth: Vec<f64>,
    force: Vec<f64>,
    /// Per zone depth: the particles' plastic flags.
    zones: Vec<Vec<bool>>,
    /// Per probe (sorted by name): σzz at the probe depths.
    probe_stress: Vec<(String, Vec<f64>)>,
    wall_s: f64,
    steps: u64,
}

/// σzz at a point by Shepard interpolation over the real particles. At a point on a symmetry
/// plane this equals the sum over particles and mirror ghosts (σzz is even under the mirror).
fn shepard_szz(sim: &Simulation<3>, point: &[f64; 3]) -> f64 {
    let q = Vector::<3>::new(point[0], point[1], point[2]);
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..sim.n_real() {
        let r = (sim.particles().initial_position[i] - q).norm();
        // Each particle's own support (docs/theory.md §27; one lattice: the scene's kernel).
        let h = sim.scene().sph.support_ratio * sim.particles().spacing[i];
        let w = sphsolid::kernel::Kernel::<3>::new(sim.kernel().kind, h).w(r) * sim.particles().mass[i] / sim.particles().density[i];
        num += w * sim.particles().stress[i].0[2];
        den += w;
    }
    num / den
}

/// Runs a punch scene to its end, sampling the footprint force (× `force_scale`) at the FEM
/// depths, the plastic set at the zone depths and σzz at the probes.
fn run_punch(scene: &Scene, refs: Option<&PunchRefs>, force_scale: f64) -> PunchRun {
    let start = Instant::now();
    let foot = footprint(scene);
    let BoundaryKind::Velocity { velocity, .. } = scene.boundaries[foot].kind else { unreachable!() };
    let speed = velocity[2].abs();
    let zone_depths = refs.map(|r| r.zone_depths()).unwrap_or_else(|| vec![1e-5, 2e-5, 3e-5]);
    let probe_points = refs.map(|r| r.probe_points()).unwrap_or_default();
    let probe_depths = refs.map(|r| r.probe.f64s("depth_m")).unwrap_or_default();
    let mut sample_depths: Vec<f64> = refs.map(|r| r.force.f64s("depth_m")).unwrap_or_default();
    sample_depths.extend(zone_depths.iter().copied());
    sample_depths.extend(probe_depths.iter().copied());
    sample_depths.push(speed * scene.run.end_time);
    sample_depths.retain(|d| *d > 0.0);
    sample_depths.sort_by(|a, b| a.partial_cmp(b).unwrap());
    sample_depths.dedup_by(|a, b| (*a - *b).abs() < 1e-12);

    let mut sim = Simulation::<3>::new(scene).unwrap();
    let group = sim.boundary_groups.iter().position(|g| g.boundary == foot).unwrap();
    let mut depth = vec![0.0];
    let mut force = vec![0.0];
    let mut zones = Vec::new();
    let mut probe_stress: Vec<(String, Vec<f64>)> = probe_points.iter().map(|(n, _)| (n.clone(), Vec::new())).collect();
    let mut steps = 0;
    for d in sample_depths {
        let t_target = d / speed;
        while sim.time() < t_target * (1.0 - 1e-12) {
            sim.step(t_target - sim.time()).unwrap();
            steps += 1;
        }
        depth.push(d);
        force.push(-force_scale * sim.boundary_groups[group].reaction[2]);
        if zone_depths.iter().any(|z| (z - d).abs() < 1e-12) {
            zones.push((0..sim.n_real()).map(|i| sim.plastic_point(i).plastic_strain_eq > 0.0).collect());
        }
        if probe_depths.iter().any(|p| (p - d).abs() < 1e-12) {
            for ((_, pt), (_, hist)) in probe_points.iter().zip(probe_stress.iter_mut()) {
                hist.push(shepard_szz(&sim, pt));
            }
        }
    }
    PunchRun { sim, depth, force, zones, probe_stress, wall_s: start.elapsed().as_secs_f64(), steps }
}

/// Lattice key of a particle position at spacing dx (cell index per axis).
fn key(x: &[f64; 3], min: &[f64; 3], dx: f64) -> (i64, i64, i64) {
    let k = |a: usize| ((x[a] - min[a]) / dx - 0.5).round() as i64;
    (k(0), k(1), k(2))
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let inter = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let union = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

/// SPH-vs-FEM errors of one run.
struct PunchErrors {
    force_l2: f64,
    /// IoU at the zone depths.
    ious: Vec<f64>,
    /// σzz history relative L2 per probe (sorted by name).
    probes: Vec<(String, f64)>,
}

/// Compares a run with the references. `scene` is the scene that was run (possibly a
/// symmetry-reduced part of the reference's body: the reference lattice points inside its body
/// box are matched to its particles; the IoU of a mirror-symmetric pair of sets equals that of
/// its halves).
fn compare(label: &str, scene: &Scene, run: &PunchRun, refs: &PunchRefs) -> PunchErrors {
    let sim = &run.sim;
    // Under variable resolution (docs/theory.md §27) the zones are compared on the finest
    // lattice: each of its reference points takes the flag of the particle whose cell holds it
    // (the cells of all lattices tile the body), i.e. a volume-weighted IoU; on one lattice
    // points and particles are one to one, as before.
    let spacing = &sim.particles().spacing[..sim.n_real()];
    let dx = spacing.iter().copied().fold(f64::INFINITY, f64::min);
    let mut lattices: Vec<f64> = spacing.to_vec();
    lattices.sort_by(f64::total_cmp);
    lattices.dedup();
    let (min, max) = body_box(scene);

    let (fd, ff) = (refs.force.f64s("depth_m"), refs.force.f64s("force_N"));
    let sph: Vec<f64> = fd.iter().map(|&d| interpolate(&run.depth, &run.force, d)).collect();
    let force_l2 = relative_l2(&sph, &ff);
    let richardson = refs.force.header_f64("richardson_force_at_final_depth_N");
    let force_final = (*sph.last().unwrap(), *ff.last().unwrap());
    eprintln!(
        "{label}: force–depth relative L2 {:.2} % (target ≤ 5 %); at {:.0} µm: SPH {:.1} N, FEM finest {:.1} N ({:+.2} %), FEM Richardson {:.1} N ({:+.2} %)",
        100.0 * force_l2,
        1e6 * fd.last().unwrap(),
        force_final.0,
        force_final.1,
        100.0 * (force_final.0 / force_final.1 - 1.0),
        richardson,
        100.0 * (force_final.0 / richardson - 1.0),
    );

    let depths = refs.zone_depths();
    let z = &refs.zone;
    let (zd, zs, zx, zy, zz, zp) = (z.f64s("depth_m"), z.f64s("spacing_m"), z.f64s("x"), z.f64s("y"), z.f64s("z"), z.f64s("plastic_qp"));
    let index: HashMap<(usize, (i64, i64, i64)), usize> = (0..sim.n_real())
        .map(|i| {
            let p = sim.particles().initial_position[i];
            let l = lattices.partition_point(|&s| s < spacing[i]);
            ((l, key(&[p[0], p[1], p[2]], &min, spacing[i])), i)
        })
        .collect();
    let owner = |p: &[f64; 3]| (0..lattices.len()).find_map(|l| index.get(&(l, key(p, &min, lattices[l]))).copied());
    // The fine points of the whole body: Σ (dx_I/dx)³ of the particles.
    let cells: f64 = spacing.iter().map(|s| (s / dx).powi(3)).sum();
    let inside = |p: &[f64; 3]| (0..3).all(|a| p[a] > min[a] && p[a] < max[a]);
    let mut ious = Vec::new();
    for (k, &d) in depths.iter().enumerate() {
        let (mut sph, mut fem) = (Vec::new(), Vec::new());
        for r in 0..zd.len() {
            let p = [zx[r], zy[r], zz[r]];
            if (zd[r] - d).abs() < 1e-12 && (zs[r] - dx).abs() < 1e-9 * dx && inside(&p) {
                let i = owner(&p).unwrap_or_else(|| panic!("{}: reference point {p:?} is in no particle's cell", refs.name));
                sph.push(run.zones[k][i]);
                fem.push(zp[r] > 0.5);
            }
        }
        assert_eq!(
            sph.len() as f64,
            cells.round(),
            "{}_plastic_zone.csv has {} points at dx = {dx} m for {cells} cells",
            refs.name,
            sph.len()
        );
        let v = iou(&sph, &fem);
        let (ns, nf) = (sph.iter().filter(|x| **x).count(), fem.iter().filter(|x| **x).count());
        eprintln!(
            "{label}: plastic zone at {:.0} µm: IoU {v:.3} (target ≥ 0.8); plastic cells of {dx} m SPH {ns}, FEM {nf} of {} ({} particles)",
            1e6 * d,
            sph.len(),
            sim.n_real()
        );
        ious.push(v);
    }

    let (pd, pn, ps) = (refs.probe.f64s("depth_m"), refs.probe.strings("probe"), refs.probe.f64s("stress_zz_Pa"));
    let mut probes = Vec::new();
    for (name, hist) in &run.probe_stress {
        let fem: Vec<f64> = (0..pd.len()).filter(|&r| &pn[r] == name).map(|r| ps[r]).collect();
        assert_eq!(fem.len(), hist.len());
        let e = relative_l2(hist, &fem);
        eprintln!(
            "{label}: probe {name}: σzz history relative L2 {:.2} % (target ≤ 10 %); final SPH {:.3e} Pa, FEM {:.3e} Pa",
            100.0 * e,
            hist.last().unwrap(),
            fem.last().unwrap()
        );
        probes.push((name.clone(), e));
    }
    eprintln!("{label}: {} particles, {} steps, {:.1} s wall", sim.n_real(), run.steps, run.wall_s);
    PunchErrors { force_l2, ious, probes }
}

/// Least-squares slope of log(err) against log(dx): the observed order of convergence.
fn fitted_order(dx: &[f64], err: &[f64]) -> f64 {
    let n = dx.len() as f64;
    let (x, y): (Vec<f64>, Vec<f64>) = dx.iter().zip(err).map(|(h, e)| (h.ln(), e.ln())).unzip();
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// The offset punch at the test resolution dx = 0.25 mm, as the half model y ≥ 5 mm (the body
/// and the footprint y ∈ [3, 7] mm are mirror symmetric about y = 5 mm; the FEM reference is
/// solved the same way). 16 000 particles × 7 800 steps.
#[test]
fn offset_punch_against_fem() {
    let scene = load_scene("punch_offset");
    let refs = PunchRefs::load("punch_offset", &scene);

    // The half model reproduces the full model (checked at dx = 1 mm, where it is cheap; at
    // 0.5 mm both give the same numbers to every printed digit, measured once).
    let coarse = scene_at_spacing(scene.clone(), 1e-3);
    let full = run_punch(&coarse, None, 1.0);
    let half = run_punch(&half_model_y(coarse, 5e-3), None, 2.0);
    let f_end = *full.force.last().unwrap();
    let dmax = full.force.iter().zip(&half.force).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / f_end;
    eprintln!("punch_offset dx = 1 mm: half model × 2 vs full model, max |ΔF| / F_end = {dmax:.2e} (target ≤ 1e-6)");
    assert!(dmax <= 1e-6, "half model differs from the full model by {dmax:.2e}");

    let fine = half_model_y(scene_at_spacing(scene, 0.25e-3), 5e-3);
    let run = run_punch(&fine, Some(&refs), 2.0);
    let e = compare("punch_offset dx = 0.25 mm (half model)", &fine, &run, &refs);

    // Targets of issue 4, all against the finest (level-4) FEM mesh. Measured: force–depth
    // 2.63 % (SPH +2.9 % at 0.1 mm; the FEM finest mesh is itself 1.95 % above its Richardson
    // estimate, SPH +4.9 % above that); IoU 0.846, 0.899, 0.910. (At dx = 0.5 mm, the earlier
    // test resolution: 5.82 %, IoU 0.827, 0.840, 0.851.)
    assert!(e.force_l2 <= 0.05, "force–depth L2 {:.4} > 5 %", e.force_l2);
    for v in &e.ious {
        assert!(*v >= 0.8, "plastic-zone IoU {v:.3} < 0.8");
    }
    // Probes: the issue asks for ≥ 2 probes within 10 %. Measured at dx = 0.25 mm: P1 (0.5 mm
    // below the footprint edge) 6.3 %, P2 (1 mm below it) 8.1 % — met. P3 (0.5 mm inside the
    // edge, 0.5 mm deep) 22.4 % (41.1 % at 0.5 mm): two spacings from the edge singularity,
    // where the FEM σzz has a steep gradient the kernel (support 0.6 mm) smooths. P3's bound
    // records its measured value + 10 % of it, so a regression fails.
    assert_eq!(e.probes.len(), 3);
    let within = e.probes.iter().filter(|(_, v)| *v <= 0.10).count();
    assert!(within >= 2, "fewer than 2 probes within 10 %: {:?}", e.probes);
    assert!(e.probes[2].1 <= MEASURED_P3_L2, "probe P3 σzz error {:.4} above its recorded value {MEASURED_P3_L2}", e.probes[2].1);
}

/// Issue 14, item 3: `scenes/punch_offset_refined.toml`, the same half model with the block at
/// 1 mm, 0.5 mm over the FEM's 30 µm plastic set (x ≤ 7 mm, every y and z) and 0.25 mm over its
/// 10 µm set with one kernel radius to spare (x ≤ 5.5, y ≤ 8, z ≥ 1 mm) (docs/theory.md §27;
/// the layout's reasoning is in the scene), against the same FEM references. 5171 particles.
/// The uniform 0.25 mm half model of [`offset_punch_against_fem`] (16 000 particles, 465.9 CPU s)
/// measured L2 2.63 % and IoU 0.846, 0.899, 0.910. Targets: L2 ≤ 3 %, IoU ≥ 0.85 at 10, 20,
/// 30 µm with ≤ 1/3 of the particles and ≤ 1/3 of the CPU time.
///
/// Measured (21 Dec, 1 thread): force–depth L2 1.94 % (met); IoU 0.811, 0.828, 0.847 at 10, 20,
/// 30 µm — the 0.85 target MISSED at all three depths (the SPH plastic set at 10 µm is 14 %
/// larger than the FEM's: 2023 against 1781 cells; the uniform 0.25 mm model itself reaches only
/// 0.846 there); 5171 particles, 32.3 % of 16 000 (met); 7820 steps, 174.7 CPU s against the
/// uniform test's 465.9 s (user + sys, `/usr/bin/time`, 1 thread, one A/B sitting on the AMD
/// machine, both on the plain pair loops), 37.5 % — the 1/3 CPU target MISSED (a refined
/// particle-step costs 1.16× a uniform one, and every particle steps at the 0.25 mm zone's Δt,
/// (27.6)). With the AVX2 loops, the default here since (refined zones take h_IJ per lane):
/// uniform 172.1 CPU s, refined 66.1 s, 38.4 % — still MISSED. Probes P1
/// 7.1 %, P2 7.0 %, P3 22.7 % (24 Dec rerun with h_I stored apart from dx: the same to the printed
/// digits, 68.6 CPU s). With `sph.graded_support = true` (docs/theory.md (27.8), not the default;
/// 24 Dec, this test with the grading switched on, the run before that rerun): L2 1.08 %, IoU
/// 0.827, 0.860, 0.824 (30 µm worse), P1 9.3 %, P2 6.1 %, P3 22.0 %, 147.6 CPU s (2.15×). The bounds: L2 the target; each IoU its measured value minus 0.01
/// (the run is deterministic, thread-independent; the margin is for other compilers' round-off
/// in a threshold quantity), so a regression fails while the miss stays recorded. The CPU time is
/// printed, not asserted (it depends on the machine).
#[test]
fn refined_offset_punch_against_fem() {
    let scene = load_scene("punch_offset_refined");
    let refs = PunchRefs::load("punch_offset", &load_scene("punch_offset"));
    let cpu0 = sphsolid::study::cpu_seconds();
    let run = run_punch(&scene, Some(&refs), 2.0);
    let cpu = cpu0.and_then(|c| sphsolid::study::cpu_seconds().map(|d| d - c));
    let e = compare("punch_offset_refined (half model)", &scene, &run, &refs);
    let n = run.sim.n_real();
    eprintln!(
        "punch_offset_refined: {n} particles ({:.1} % of 16 000), {} steps, {:.1} s wall, {} CPU (uniform 0.25 mm model on the AMD machine, 21 Dec: 465.9 CPU s plain, 172.1 s AVX2)",
        100.0 * n as f64 / 16000.0,
        run.steps,
        run.wall_s,
        cpu.map_or("(no CPU clock)".to_string(), |c| format!("{c:.1} s"))
    );
    assert!(n * 3 <= 16000, "{n} particles, more than a third of the uniform model's 16 000");
    assert!(e.force_l2 <= 0.03, "force–depth L2 {:.4} above the 3 % target", e.force_l2);
    for (v, bound) in e.ious.iter().zip(MEASURED_REFINED_IOU) {
        assert!(*v >= bound, "plastic-zone IoU {v:.3} below its recorded value {bound} (target 0.85, missed)");
    }
}

/// The refined punch's IoUs at 10, 20, 30 µm as measured (0.811, 0.828, 0.847) minus 0.01; the
/// target 0.85 is missed: see `refined_offset_punch_against_fem`.
const MEASURED_REFINED_IOU: [f64; 3] = [0.801, 0.818, 0.837];

/// σzz history error of the offset punch's P3 at dx = 0.25 mm as measured (22.4 %) plus 10 % of
/// it; replace by the 10 % target once SPH reaches it.
const MEASURED_P3_L2: f64 = 0.25;

#[test]
fn centred_punch_quarter_model_matches_full_model() {
    let full_scene = load_scene("punch_centred");
    let quarter_scene = load_scene("punch_centred_quarter");
    let full = run_punch(&full_scene, None, 1.0);
    let quarter = run_punch(&quarter_scene, None, 1.0);
    let f_full = *full.force.last().unwrap();
    let f_quarter = 4.0 * quarter.force.last().unwrap();
    let rel = (f_quarter - f_full).abs() / f_full;
    let dx = full_scene.bodies[0].spacing;
    let (fmin, _) = body_box(&full_scene);
    let index: HashMap<(i64, i64, i64), usize> = (0..full.sim.n_real())
        .map(|i| {
            let p = full.sim.particles().initial_position[i];
            (key(&[p[0], p[1], p[2]], &fmin, dx), i)
        })
        .collect();
    for k in 0..full.zones.len() {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for i in 0..quarter.sim.n_real() {
            let p = quarter.sim.particles().initial_position[i];
            let j = index[&key(&[p[0], p[1], p[2]], &fmin, dx)];
            a.push(quarter.zones[k][i]);
            b.push(full.zones[k][j]);
        }
        let v = iou(&a, &b);
        eprintln!("centred punch, zone {k}: quarter vs full IoU {v:.4} (target ≥ 0.95)");
        assert!(v >= 0.95);
    }
    eprintln!(
        "centred punch at {:.0} µm: full {f_full:.2} N, 4 × quarter {f_quarter:.2} N, difference {:.4} % (target ≤ 1 %)",
        1e6 * full.depth.last().unwrap(),
        100.0 * rel
    );
    assert!(rel <= 0.01);
}

/// Particle-count convergence (issue 4): the centred quarter model at dx = 1, 0.5, 0.25 mm
/// (125, 1000, 8000 particles). Its footprint edges x, y = 7 mm fall between particle rows at
/// all three spacings (particles at 5 mm + (i + ½) dx), so every lattice represents the 2 × 2 mm
/// quarter footprint exactly; the fixed bottom and the footprint are one particle layer at each
/// spacing (`scene_at_spacing`).
///
/// Reference for the force–depth error: the FEM Richardson curve (per depth, from levels 2–4,
/// `punch_centred_quarter_force_depth_levels.csv`), not the finest mesh: the finest mesh is
/// 2.1 % above its Richardson estimate at 0.1 mm, which is as large as the SPH error at
/// dx = 0.25 mm against that mesh (+2.0 %): at the fine end the SPH error against the finest
/// mesh is no larger than that mesh's own error, so it would not measure SPH, and the fitted
/// order is inflated by the stiff reference (measured 14.7, 5.5, 2.3 %, order 1.35; against the Richardson curve 16.7, 7.3, 4.0 %,
/// order 1.03, pairwise 1.19 and 0.87). Plastic sets and probe histories exist for the finest mesh
/// only; their errors are against it (the FEM's own error there is stated in
/// verification/README.md: plastic fraction within ~1–2 points, probe σzz a few %, P1 ~10 %).
#[test]
fn centred_punch_convergence() {
    let base = load_scene("punch_centred_quarter");
    let refs = PunchRefs::load("punch_centred_quarter", &base);
    let levels = Reference::load("punch_centred_quarter_force_depth_levels.csv");
    levels.assert_parameters(&base, 0, &punch_geometry(&base));
    let (rd, rf) = (levels.f64s("depth_m"), levels.f64s(RICHARDSON_COLUMN));
    let fd = refs.force.f64s("depth_m");
    assert_eq!(rd.len(), fd.len(), "{} and the force–depth file have different depth samples", levels.path.display());
    for k in 0..rd.len() {
        assert!(
            (rd[k] - fd[k]).abs() < 1e-15 && rf[k].is_finite(),
            "{}: row {k} depth or {RICHARDSON_COLUMN} unusable",
            levels.path.display()
        );
    }
    let rich_end = *rf.last().unwrap();
    assert!((rich_end / refs.force.header_f64("richardson_force_at_final_depth_N") - 1.0).abs() < 1e-6);

    let spacings = [1.0e-3, 0.5e-3, 0.25e-3];
    let mut errors = Vec::new();
    let mut force_rich = Vec::new();
    for &dx in &spacings {
        let scene = scene_at_spacing(base.clone(), dx);
        let run = run_punch(&scene, Some(&refs), 1.0);
        let label = format!("punch_centred_quarter dx = {} mm", dx * 1e3);
        let e = compare(&label, &scene, &run, &refs);
        let sph: Vec<f64> = rd.iter().map(|&d| interpolate(&run.depth, &run.force, d)).collect();
        let l2 = relative_l2(&sph, &rf);
        eprintln!(
            "{label}: force–depth relative L2 vs the FEM Richardson curve {:.2} %; at 100 µm SPH {:+.2} % vs Richardson",
            100.0 * l2,
            100.0 * (sph.last().unwrap() / rich_end - 1.0)
        );
        force_rich.push(l2);
        errors.push(e);
    }
    let force_fine: Vec<f64> = errors.iter().map(|e| e.force_l2).collect();
    let order = fitted_order(&spacings, &force_rich);
    let pct = |v: &[f64]| v.iter().map(|x| format!("{:.2} %", 100.0 * x)).collect::<Vec<_>>().join(", ");
    eprintln!("convergence (dx = 1, 0.5, 0.25 mm):");
    eprintln!("  force–depth L2 vs FEM Richardson: {}; fitted order {order:.2} (target: monotone, ≥ 0.8)", pct(&force_rich));
    eprintln!(
        "  force–depth L2 vs FEM finest:     {}; fitted order {:.2} (for information)",
        pct(&force_fine),
        fitted_order(&spacings, &force_fine)
    );
    let zone_depths = refs.zone_depths();
    let mut zone_err = Vec::new();
    for (k, d) in zone_depths.iter().enumerate() {
        let v: Vec<f64> = errors.iter().map(|e| 1.0 - e.ious[k]).collect();
        eprintln!("  1 − IoU at {:.0} µm: {}; fitted order {:.2}", 1e6 * d, pct(&v), fitted_order(&spacings, &v));
        zone_err.push(v);
    }
    let mut probe_err = Vec::new();
    for p in 0..errors[0].probes.len() {
        let v: Vec<f64> = errors.iter().map(|e| e.probes[p].1).collect();
        eprintln!("  probe {} σzz L2: {}; fitted order {:.2}", errors[0].probes[p].0, pct(&v), fitted_order(&spacings, &v));
        probe_err.push(v);
    }

    let monotone = |v: &[f64]| v.windows(2).all(|w| w[1] < w[0]);
    // Force–depth: the target, monotone and order ≥ 0.8 (measured 16.7, 7.3, 4.0 %,
    // order 1.03).
    assert!(monotone(&force_rich), "force–depth errors not monotone: {force_rich:?}");
    assert!(order >= 0.8, "force–depth fitted order {order:.2} < 0.8");
    // Probes: monotone (measured P1 36.0, 32.7, 22.0 %; P2 17.1, 8.9, 8.3 %; P3 43.2, 34.5,
    // 11.1 %).
    for (p, v) in probe_err.iter().enumerate() {
        assert!(monotone(v), "probe {} errors not monotone: {v:?}", errors[0].probes[p].0);
    }
    // Plastic sets: monotone at 20 and 30 µm (1 − IoU 41.9, 18.8, 8.9 % and 25.9, 20.1,
    // 10.7 %); at 10 µm NOT monotone: 50.0, 15.9, 16.9 % (IoU 0.500, 0.841, 0.831) — the
    // 10 µm set is 11 % of the volume, a thin shell under the footprint whose front crosses
    // particle layers unevenly; target missed, recorded: from 1 mm to 0.25 mm it falls, and
    // at 0.25 mm it stays within its measured value + 10 %. IoU ≥ 0.8 at the finest spacing
    // at every depth (the zone target).
    assert!(monotone(&zone_err[1]) && monotone(&zone_err[2]), "plastic-set errors at 20/30 µm not monotone: {zone_err:?}");
    assert!(zone_err[0][2] < zone_err[0][0] && zone_err[0][2] <= MEASURED_ZONE10_ERR, "1 − IoU at 10 µm: {:?}", zone_err[0]);
    for e in &errors[2].ious {
        assert!(*e >= 0.8, "IoU {e:.3} < 0.8 at dx = 0.25 mm");
    }
}

/// Column of `punch_centred_quarter_force_depth_levels.csv` used as the converged FEM curve.
const RICHARDSON_COLUMN: &str = "force_richardson_N";

/// 1 − IoU of the centred quarter model at 10 µm, dx = 0.25 mm, as measured (0.169) + 10 %.
const MEASURED_ZONE10_ERR: f64 = 0.186;
