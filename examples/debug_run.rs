fn main() {
    let a: Vec<String> = std::env::args().collect();
    let scene = sphsolid::scene::load(std::path::Path::new(&a[1])).unwrap();
    let mut sim = sphsolid::Simulation::<2>::new(&scene).unwrap();
    for k in 0..400 {
        sim.step(f64::INFINITY).unwrap();
        if k % 20 == 0 {
            let vmax = (0..sim.n_real).map(|i| sim.particles.velocity[i].norm()).fold(0.0, f64::max);
            println!("step {} t {:.3e} dt {:.3e} vmax {:.3e} rebuilds {}", sim.steps, sim.time, sim.dt, vmax, sim.rebuilds);
        }
    }
}
