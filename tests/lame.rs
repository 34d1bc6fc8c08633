//! Pressure loads against Lamé (issue 15, item 5).

mod common;
use common::*;
use sphsolid::analytical::lame::{Lame, Vessel};
use sphsolid::scene::*;
use sphsolid::Simulation;
use std::path::Path;

/// Bin-averaged σ_r, σ_θ and u_r through the wall and the per-bin Lamé values.
struct Profile {
    radius: Vec<f64>,
    sr: Vec<f64>,
    st: Vec<f64>,
    ur: Vec<f64>,
    lame_sr: Vec<f64>,
    lame_st: Vec<f64>,
    lame_ur: Vec<f64>,
}

fn profile<const D: usize>(sim: &Simulation<D>, l: &Lame, dx: f64) -> Profile {
    let e = *sim.material_of(0).elastic();
    let nb = ((l.outer_radius - l.inner_radius) / dx).round() as usize;
    let mut acc = vec![[0.0f64; 8]; nb];
    let p = sim.particles();
    for i in 0..sim.n_real() {
        let x0 = p.initial_position[i];
        let r = x0.norm();
        let k = (((r - l.inner_radius) / dx).floor().max(0.0) as usize).min(nb - 1);
        let n = x0 / r;
        let s = p.stress[i].0;
        // σ·n·n and the hoop stress: in 3D the mean of the two hoop directions = (tr σ − σ_rr)/2.
        let m = sphsolid::math::Matrix::<D>::from_fn(|a, b| {
            let idx = [[0, 5, 4], [5, 1, 3], [4, 3, 2]];
            s[idx[a][b]]
        });
        let srr = (m * n).dot(&n);
        let trace: f64 = (0..D).map(|a| m[(a, a)]).sum();
        let stt = if D == 2 { trace - srr } else { 0.5 * (trace - srr) };
        let ur = (p.position[i] - x0).dot(&n);
        let c = &mut acc[k];
        c[0] += 1.0;
        c[1] += r;
        c[2] += srr;
        c[3] += stt;
        c[4] += ur;
        c[5] += l.radial_stress(r);
        c[6] += l.hoop_stress(r);
        c[7] += l.radial_displacement(r, &e);
    }
    let mut pr = Profile { radius: vec![], sr: vec![], st: vec![], ur: vec![], lame_sr: vec![], lame_st: vec![], lame_ur: vec![] };
    for c in acc.iter().filter(|c| c[0] > 0.0) {
        let n = c[0];
        pr.radius.push(c[1] / n);
        pr.sr.push(c[2] / n);
        pr.st.push(c[3] / n);
        pr.ur.push(c[4] / n);
        pr.lame_sr.push(c[5] / n);
        pr.lame_st.push(c[6] / n);
        pr.lame_ur.push(c[7] / n);
    }
    pr
}

fn run_to<const D: usize>(scene: &Scene, t: f64) -> Simulation<D> {
    let mut sim = Simulation::<D>::new(scene).unwrap();
    while sim.time() < t {
        sim.step(f64::INFINITY).unwrap();
    }
    sim
}

#[test]
#[ignore]
fn explore_cylinder() {
    let base = sphsolid::scene::load(Path::new("scenes/thick_cylinder_pressure_2d.toml")).unwrap();
    for dx in [5e-4, 2.5e-4, 1.25e-4] {
        let mut s = base.clone();
        s.bodies[0].spacing = dx;
        let sim = run_to::<2>(&s, 8e-5);
        let l = Lame { vessel: Vessel::Cylinder, inner_radius: 0.01, outer_radius: 0.02, pressure: 1e8 };
        let pr = profile(&sim, &l, dx);
        for k in 0..pr.radius.len() {
            println!(
                "dx {dx:e} r {:.3} mm: sr {:.2} ({:.2}) st {:.2} ({:.2}) MPa  ur {:.4e} ({:.4e})",
                pr.radius[k] * 1e3,
                pr.sr[k] / 1e6,
                pr.lame_sr[k] / 1e6,
                pr.st[k] / 1e6,
                pr.lame_st[k] / 1e6,
                pr.ur[k],
                pr.lame_ur[k]
            );
        }
    }
    let _ = relative_error(1.0, 1.0);
}
