fn main() {
    let scene = sphsolid::scene::load(std::path::Path::new("scenes/paper_offset_collision.toml")).unwrap();
    println!("contact {:?} rigid {:?} vel {:?}", scene.contact, scene.bodies[1].rigid, scene.bodies[1].initial_velocity);
    let mut sim = sphsolid::Simulation::<3>::new(&scene).unwrap();
    for _ in 0..500 { sim.step(f64::INFINITY).unwrap(); }
    let i = sim.nearest_particle(&[0.0045, 0.0065, 0.0045]);
    println!("t {} B top particle {} acc {:?} pos {:?} stress {:?}", sim.time, i, sim.particles.acceleration[i], sim.particles.position[i], sim.particles.stress[i]);
    let a0 = sim.bodies[1].range.start;
    println!("A first {:?} v {:?}", sim.particles.position[a0], sim.particles.velocity[a0]);
}
