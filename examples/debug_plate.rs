use sphsolid::kernel::KernelKind;
use sphsolid::material::{Elastic, Material};
use sphsolid::scene::*;
use sphsolid::Simulation;
use std::path::PathBuf;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dx: f64 = a[1].parse().unwrap();
    let art = a[2] == "1";
    let corr = a[3] == "1";
    let alpha: f64 = a[4].parse().unwrap();
    let scene = Scene {
        file: PathBuf::from("x"), name: "x".into(), dimension: 2, plane: PlaneMode::Strain,
        run: RunControl { end_time: 1.0, output_interval: 1.0, cfl: 0.3, dt: None, allow_unstable_dt: false, damping: 0.0, max_steps: u64::MAX },
        sph: SphSettings { kernel: KernelKind::CubicSpline, support_ratio: a[5].parse().unwrap(), gradient_correction: corr, skin: 0.1, artificial_viscosity: if alpha > 0.0 { Some(ArtificialViscosity { alpha, beta: 0.0 }) } else { None },
            artificial_stress: if art { Some(ArtificialStress { epsilon: 0.3, exponent: 4.0 }) } else { None } },
        contact: Contact { model: ContactModel::None, stiffness: 1.0 },
        material_names: vec!["m".into()],
        materials: vec![Material::Elastic(Elastic { density: 1000.0, youngs_modulus: 2e6, poisson_ratio: 0.3975 })],
        bodies: vec![Body { name: "b".into(), material: 0, spacing: dx, shape: Shape::Box { min: [-0.04, -0.01, 0.0], max: [0.2, 0.01, 0.0] }, rigid: false,
            initial_velocity: InitialVelocity::CantileverMode { amplitude: 0.001, clamp_x: 0.0, length: 0.2 } }],
        boundaries: vec![Boundary { kind: BoundaryKind::Fixed, body: 0, region: Region { min: [-1.0, -1.0, 0.0], max: [0.0, 1.0, 0.0] }, ramp: Ramp::None }],
        symmetry: vec![], probes: vec![],
    };
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let tip = sim.nearest_particle(&[0.2, 0.0, 0.0]);
    let mut next = 0.0;
    while sim.time < 0.3 && sim.particles.position[tip][1] - sim.particles.initial_position[tip][1] > -1e9 {
        sim.step(f64::INFINITY).unwrap();
        if sim.time >= next { next += 0.01;
            let vmax = (0..sim.n_real).map(|i| sim.particles.velocity[i].norm()).fold(0.0, f64::max);
            let r = sim.energy_report();
            println!("t {:.3} tip uy {:.3e} vy {:.3e} vmax {:.3e} K {:.3e} U {:.3e} err {:.3}", sim.time, sim.particles.position[tip][1]-sim.particles.initial_position[tip][1], sim.particles.velocity[tip][1], vmax, r.kinetic, r.strain_energy, r.balance_error);
        }
    }
}
