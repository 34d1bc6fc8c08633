//! Constitutive update cost per particle: `Material::update` on a batch of 10 000 material points
//! with varied strain increments (a realistic mix of elastic, elastic-plastic-split,
//! plastic-loading and unloading points), for Elastic, VonMises/DpMatrix and VonMises/RadialReturn
//! (power law, the aluminium of docs/theory.md §18; radial return also with linear hardening, whose
//! return is closed form). Throughput is reported in elements (particles), so criterion's time per
//! iteration / 10 000 is the cost per particle.
//!
//! Run: `cargo bench --bench constitutive`.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sphsolid::material::{Elastic, Hardening, Material, PlasticIntegrator, PlasticPoint, VonMises};
use sphsolid::math::SymTensor;
use std::time::Duration;

const N: usize = 10_000;

/// Small deterministic generator (xorshift64*): the batch is the same on every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> SymTensor {
        let mut t = SymTensor::ZERO;
        for v in t.0.iter_mut() {
            *v = 2.0 * self.next() - 1.0;
        }
        t
    }
}

fn aluminium(hardening: Hardening, integrator: PlasticIntegrator) -> VonMises {
    VonMises {
        elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
        yield_stress: 100e6,
        hardening,
        integrator,
        failure_strain: f64::INFINITY,
    }
}

/// Points: 40 % inside the surface (σ̄ between 0.3 and 0.99 σ_Y), 60 % on it (ε̄p up to 5 %);
/// increments of random direction and size 0.001–0.3 ε_y (an explicit SPH step is small),
/// so about half the on-surface points load plastically and some inside points cross yield.
fn batch(m: &VonMises) -> (Vec<SymTensor>, Vec<PlasticPoint>, Vec<SymTensor>) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let ey = m.yield_stress / m.elastic.youngs_modulus;
    let (mut st, mut pt, mut de) = (Vec::with_capacity(N), Vec::with_capacity(N), Vec::with_capacity(N));
    for i in 0..N {
        let p = if i % 5 < 3 { 0.05 * rng.next() } else { 0.0 };
        let sy = m.flow_stress(p);
        let dev = rng.sym().deviator();
        let level = if i % 5 < 3 { 1.0 } else { 0.3 + 0.69 * rng.next() };
        let pressure = (2.0 * rng.next() - 1.0) * sy;
        st.push(dev * (level * sy / dev.von_mises()) + SymTensor::IDENTITY * pressure);
        pt.push(PlasticPoint { plastic_strain_eq: p, ..Default::default() });
        let d = rng.sym();
        let size = ey * 10f64.powf(-3.0 + 2.5 * rng.next());
        de.push(d * (size / d.norm()));
    }
    (st, pt, de)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("constitutive_update");
    group.throughput(Throughput::Elements(N as u64));
    group.warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2)).sample_size(20);
    let power = Hardening::Power { c: 0.002, n: 10.0 };
    let cases = [
        ("Elastic", Material::Elastic(aluminium(power, PlasticIntegrator::DpMatrix).elastic)),
        ("VonMises-DpMatrix-power", Material::VonMises(aluminium(power, PlasticIntegrator::DpMatrix))),
        ("VonMises-RadialReturn-power", Material::VonMises(aluminium(power, PlasticIntegrator::RadialReturn))),
        (
            "VonMises-RadialReturn-linear",
            Material::VonMises(aluminium(Hardening::Linear { modulus: 6.86e9 }, PlasticIntegrator::RadialReturn)),
        ),
    ];
    for (name, material) in cases {
        let vm = match &material {
            Material::VonMises(v) => *v,
            Material::Elastic(_) => aluminium(power, PlasticIntegrator::RadialReturn),
        };
        let (stress, points, de) = batch(&vm);
        if material.is_plastic() {
            let plastic = (0..N)
                .filter(|&i| {
                    let (mut s, mut p) = (stress[i], points[i]);
                    material.update(&mut s, &de[i], Some(&mut p));
                    p.yielding
                })
                .count();
            eprintln!("{name}: {:.1} % of the batch loads plastically", 100.0 * plastic as f64 / N as f64);
        }
        group.bench_with_input(BenchmarkId::from_parameter(name), &material, |b, m| {
            b.iter(|| {
                let mut acc = 0.0;
                for i in 0..N {
                    // Each iteration starts from the same state: copy, update, consume.
                    let mut s = stress[i];
                    let mut p = points[i];
                    m.update(&mut s, black_box(&de[i]), Some(&mut p));
                    acc += s.0[0] + p.plastic_strain_eq;
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
