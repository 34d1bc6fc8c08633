use sphsolid::kernel::KernelKind;
use sphsolid::material::{Elastic, Material};
use sphsolid::scene::*;
use sphsolid::Simulation;
use std::path::PathBuf;
fn main() {
    let corr = std::env::args().nth(1).map(|s| s == "1").unwrap_or(true);
    let scene = Scene {
        file: PathBuf::from("x"), name: "x".into(), dimension: 2, plane: PlaneMode::Strain,
        run: RunControl { end_time: 1.0, output_interval: 1.0, cfl: 0.3, dt: None, allow_unstable_dt: false, damping: 0.0, max_steps: u64::MAX },
        sph: SphSettings { kernel: KernelKind::CubicSpline, support_ratio: 2.4, gradient_correction: corr, skin: 0.1, artificial_viscosity: None, artificial_stress: None },
        contact: Contact { model: ContactModel::None, stiffness: 1.0 },
        material_names: vec!["m".into()],
        materials: vec![Material::Elastic(Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 })],
        bodies: vec![Body { name: "b".into(), material: 0, spacing: 1e-3, shape: Shape::Box { min: [0.0; 3], max: [0.01, 0.006, 0.0] }, rigid: false, initial_velocity: InitialVelocity::Uniform([0.0; 3]) }],
        boundaries: vec![], symmetry: vec![], probes: vec![],
    };
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    for i in 0..sim.n_real { let x = sim.particles.position[i]; sim.particles.velocity[i][0] = 2000.0 * (x[0] - 0.005); }
    sim.energy.start(&sim.energy_state());
    while sim.time < 20e-6 {
        sim.step(f64::INFINITY).unwrap();
        if sim.steps % 20 == 0 { let r = sim.energy_report(); println!("{:.2e} K {:.4e} U {:.4e} err {:.4}", r.time, r.kinetic, r.strain_energy, r.balance_error); }
    }
}
