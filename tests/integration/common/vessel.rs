//! Thick-walled vessels under internal pressure (tests/integration/pressure.rs, tests/integration/long/lame.rs): the shipped
//! cylinder scene and its 3D twin, the hollow-sphere octant, at a chosen spacing, and the
//! through-the-wall profile of a run against Lamé (src/analytical/lame.rs).

use sphsolid::analytical::lame::{Lame, Vessel};
use sphsolid::scene::Scene;
use sphsolid::Simulation;
use std::path::Path;

/// Bore a = 10 mm, outside b = 20 mm, p = 100 MPa (the scene's).
pub const A: f64 = 0.01;
pub const B: f64 = 0.02;
pub const P: f64 = 1e8;
/// Settled by then (the bore's displacement moves < 0.05 % between 60 and 80 µs at 0.25 mm).
pub const END: f64 = 6e-5;

pub fn lame(vessel: Vessel) -> Lame {
    Lame { vessel, inner_radius: A, outer_radius: B, pressure: P }
}

/// The shipped quarter-ring scene at spacing `dx`.
pub fn cylinder(dx: f64) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/thick_cylinder_pressure_2d.toml");
    let mut s = sphsolid::scene::load(&path).unwrap();
    s.bodies[0].spacing = dx;
    s.run.end_time = END;
    s
}

/// The same vessel as a hollow sphere, an octant with three symmetry planes, at spacing `dx`.
/// `within` = 15 mm keeps the bore's band (h deep) and leaves the outside's: dx ≤ 2 mm.
pub fn sphere(dx: f64) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/thick_cylinder_pressure_2d.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("dimension = 2", "dimension = 3")
        .replace("plane = \"strain\"\n", "")
        .replace("type = \"tube\"", "type = \"shell\"")
        .replace("centre = [0.0, 0.0]\n", "centre = [0.0, 0.0, 0.0]\n")
        .replace("keep_positive = [\"x\", \"y\"]", "keep_positive = [\"x\", \"y\", \"z\"]")
        .replace("region = { min = [0.0, 0.0], max = [0.02, 0.02] }", "region = { min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }")
        .replace("within = { centre = [0.0, 0.0], radius = 0.014 }", "within = { centre = [0.0, 0.0, 0.0], radius = 0.015 }")
        .replace("point = [0.01025, 0.00025]", "point = [0.0105, 0.0005, 0.0005]")
        .replace("point = [0.01975, 0.00025]", "point = [0.0195, 0.0005, 0.0005]")
        + "[[symmetry]]\naxis = \"z\"\nposition = 0.0\n";
    let mut s = sphsolid::scene::parse(&text, Path::new("<sphere>")).unwrap();
    s.bodies[0].spacing = dx;
    s.run.end_time = END;
    s
}

pub fn run_to_end<const D: usize>(scene: &Scene) -> Simulation<D> {
    let mut sim = Simulation::<D>::new(scene).unwrap();
    while sim.time() < scene.run.end_time {
        sim.step(scene.run.end_time - sim.time()).unwrap();
    }
    sim
}

/// Ring (shell) averages of one particle layer: mean initial radius, σ_r, σ_θ (mean of the hoop
/// directions in 3D), u_r, and Lamé's values averaged over the same particles.
#[derive(Debug, Default, Clone, Copy)]
pub struct Layer {
    pub radius: f64,
    pub sr: f64,
    pub st: f64,
    pub ur: f64,
    pub lame_sr: f64,
    pub lame_st: f64,
    pub lame_ur: f64,
}

pub fn layers<const D: usize>(sim: &Simulation<D>, l: &Lame, dx: f64) -> Vec<Layer> {
    let e = *sim.material_of(0).elastic();
    let nb = ((l.outer_radius - l.inner_radius) / dx).round() as usize;
    let mut acc = vec![(0usize, Layer::default()); nb];
    let p = sim.particles();
    const VOIGT: [[usize; 3]; 3] = [[0, 5, 4], [5, 1, 3], [4, 3, 2]];
    for i in 0..sim.n_real() {
        let x0 = p.initial_position[i];
        let r = x0.norm();
        let k = (((r - l.inner_radius) / dx).floor().max(0.0) as usize).min(nb - 1);
        let n = x0 / r;
        let s = p.stress[i].0;
        let m = sphsolid::math::Matrix::<D>::from_fn(|a, b| s[VOIGT[a][b]]);
        let srr = (m * n).dot(&n);
        let trace: f64 = (0..D).map(|a| m[(a, a)]).sum();
        let stt = (trace - srr) / (D - 1) as f64;
        let (c, y) = &mut acc[k];
        *c += 1;
        y.radius += r;
        y.sr += srr;
        y.st += stt;
        y.ur += (p.position[i] - x0).dot(&n);
        y.lame_sr += l.radial_stress(r);
        y.lame_st += l.hoop_stress(r);
        y.lame_ur += l.radial_displacement(r, &e);
    }
    acc.into_iter()
        .filter(|(c, _)| *c > 0)
        .map(|(c, y)| {
            let n = c as f64;
            Layer {
                radius: y.radius / n,
                sr: y.sr / n,
                st: y.st / n,
                ur: y.ur / n,
                lame_sr: y.lame_sr / n,
                lame_st: y.lame_st / n,
                lame_ur: y.lame_ur / n,
            }
        })
        .collect()
}

/// The errors the tests judge: the largest |σ_r − Lamé| and |σ_θ − Lamé| over p in the layers
/// more than 2h from either surface (h = 2.4 dx: the band where the lists of a particle or of
/// its neighbours are cut by the surface), and the
/// relative error of the bore layer's mean radial displacement. Also the same stress errors in
/// the two outermost layers of each surface, for the record.
#[derive(Debug, Clone, Copy)]
pub struct WallErrors {
    pub radial: f64,
    pub hoop: f64,
    pub bore_displacement: f64,
    pub surface_hoop: f64,
}

pub fn wall_errors(layers: &[Layer], l: &Lame, dx: f64) -> WallErrors {
    let band = 2.0 * 2.4 * dx;
    let inner = layers.iter().filter(|y| y.radius > l.inner_radius + band && y.radius < l.outer_radius - band);
    let (mut radial, mut hoop) = (0.0f64, 0.0f64);
    for y in inner {
        radial = radial.max((y.sr - y.lame_sr).abs() / l.pressure);
        hoop = hoop.max((y.st - y.lame_st).abs() / l.pressure);
    }
    let n = layers.len();
    let surface_hoop = [0, 1, n - 2, n - 1].iter().map(|&k| (layers[k].st - layers[k].lame_st).abs() / l.pressure).fold(0.0, f64::max);
    let bore = &layers[0];
    WallErrors { radial, hoop, bore_displacement: (bore.ur - bore.lame_ur).abs() / bore.lame_ur, surface_hoop }
}
