//! The stress roughness norm of each body (docs/theory.md (23.1)): how far each particle's
//! stress stands from the kernel (Shepard) average of its neighbourhood, RMS over the body and
//! relative to the body's RMS stress. An odd–even (layer-alternating) stress mode reads large, a
//! smooth field small. Measured at output times only (`summary.json`, `stress_roughness`), from a
//! fresh neighbour search of the current positions, so neither formulation's step pays for it.
//! The Shepard average itself, [`shepard_stress`], is shared with the stress smoothing
//! (`smoothing.rs`).

use super::Simulation;
use crate::kernel::PairKernel;
use crate::math::{SymTensor, Vector};
use crate::neighbours::CellGrid;
use crate::particles::Particles;
use rayon::prelude::*;

/// ⟨σ⟩_I = Σ_J V_J σ_J W_IJ / Σ_J V_J W_IJ over I itself and the particles of `list` in I's
/// body (V = m/ρ; pairs beyond the support weigh nothing), docs/theory.md (23.1); W of each
/// pair's h_IJ under variable resolution (27.1).
#[inline]
pub(crate) fn shepard_stress<const D: usize>(i: usize, list: &[u32], p: &Particles<D>, kernel: PairKernel<'_, D>) -> SymTensor {
    let fields = ShepardFields { position: &p.position, mass: &p.mass, density: &p.density, body: &p.body };
    shepard_average(i, list, &fields, kernel, |j| p.stress[j])
}

/// The particle fields a Shepard average weighs by: V = m/ρ and W of the pair's distance, over
/// the particles of one body.
pub(crate) struct ShepardFields<'a, const D: usize> {
    pub position: &'a [Vector<D>],
    pub mass: &'a [f64],
    pub density: &'a [f64],
    pub body: &'a [u32],
}

/// The Shepard average ⟨f⟩_I of (23.1) of any field `value` (a stress, a scalar), over I itself
/// and the particles of `list` in I's body.
#[inline]
pub(crate) fn shepard_average<const D: usize, T>(
    i: usize,
    list: &[u32],
    p: &ShepardFields<'_, D>,
    kernel: PairKernel<'_, D>,
    value: impl Fn(usize) -> T,
) -> T
where
    T: Copy + std::ops::Mul<f64, Output = T> + std::ops::AddAssign,
{
    let self_weight = p.mass[i] / p.density[i] * kernel.w(i, i, 0.0);
    let mut sum = value(i) * self_weight;
    let mut weight = self_weight;
    let (xi, body) = (p.position[i], p.body[i]);
    for &j in list {
        let j = j as usize;
        if p.body[j] != body {
            continue;
        }
        let w = p.mass[j] / p.density[j] * kernel.w(i, j, (xi - p.position[j]).norm());
        sum += value(j) * w;
        weight += w;
    }
    sum * (1.0 / weight)
}

/// Roughness (23.1) of the real particles in `range`: sqrt(Σ |σ_I − ⟨σ⟩_I|²) / sqrt(Σ |σ_I|²)
/// (Frobenius norms; 0 for a stress-free body). `neighbours(i)` lists particle i's candidates.
pub fn roughness_of<'a, const D: usize>(
    p: &Particles<D>,
    range: std::ops::Range<usize>,
    kernel: PairKernel<'_, D>,
    neighbours: impl Fn(usize) -> &'a [u32] + Sync,
) -> f64 {
    let terms: Vec<(f64, f64)> = range
        .into_par_iter()
        .map(|i| {
            let d = p.stress[i] - shepard_stress(i, neighbours(i), p, kernel);
            (d.ddot(&d), p.stress[i].ddot(&p.stress[i]))
        })
        .collect();
    // Fixed-order sums: the same bits for any thread count.
    let (dev, size) = terms.iter().fold((0.0, 0.0), |(a, b), (d, s)| (a + d, b + s));
    if size > 0.0 {
        (dev / size).sqrt()
    } else {
        0.0
    }
}

impl<const D: usize> Simulation<D> {
    /// The stress roughness (23.1) of every deformable body, by name, at the current state.
    pub fn stress_roughness(&self) -> Vec<(String, f64)> {
        let p = &self.state.particles;
        // Real particles and the mirror ghosts (their stress is the mirrored source's); under
        // variable resolution each pair within its own support (27.1), not the largest one,
        // which would give a fine particle a coarse particle's neighbourhood of fine ones.
        let list = if self.model.variable_resolution {
            CellGrid::lists_by_support(&p.position, self.state.n_real, &p.support, 1.0, crate::simd::Backend::Auto)
        } else {
            let radius = self.model.kernel.support_radius;
            CellGrid::build(&p.position, radius).neighbour_list_of_first(&p.position, self.state.n_real, radius)
        };
        self.model
            .bodies
            .iter()
            .filter(|b| !b.rigid)
            .map(|b| (b.name.clone(), roughness_of(p, b.range.clone(), self.model.pair_kernel(p), |i| list.of(i))))
            .collect()
    }
}

/// A square (cubic) lattice of n per side, cell-centred (tests).
#[cfg(test)]
fn lattice<const D: usize>(n: usize, dx: f64) -> Vec<crate::math::Vector<D>> {
    let total = n.pow(D as u32);
    (0..total)
        .map(|k| {
            let mut rest = k;
            crate::math::Vector::<D>::from_fn(|_, _| {
                let c = rest % n;
                rest /= n;
                (c as f64 + 0.5) * dx
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, KernelKind};
    use crate::math::Vector;
    use crate::neighbours::brute_force;

    fn particles(n: usize, dx: f64, stress: impl Fn(&Vector<2>) -> SymTensor) -> Particles<2> {
        let x = lattice::<2>(n, dx);
        let mut p = Particles::<2>::default();
        for xi in &x {
            p.push(*xi, Vector::<2>::zeros(), 2700.0 * dx * dx, 2700.0, dx, 2.4 * dx, 0);
            *p.stress.last_mut().unwrap() = stress(xi);
        }
        p
    }

    fn measure(p: &Particles<2>, dx: f64) -> f64 {
        let kernel = Kernel::<2>::new(KernelKind::CubicSpline, 2.4 * dx);
        let list = brute_force::neighbour_list(&p.position, kernel.support_radius);
        roughness_of(p, 0..p.len(), PairKernel::uniform(&kernel), |i| list.of(i))
    }

    /// A uniform stress equals its Shepard average: roughness 0 to round-off.
    #[test]
    fn uniform_stress_is_smooth() {
        let p = particles(12, 1e-3, |_| SymTensor([-1e8, 2e7, 0.0, 0.0, 0.0, 3e7]));
        assert!(measure(&p, 1e-3) < 1e-14, "{}", measure(&p, 1e-3));
    }

    /// Layers alternating between −σ₀ and −σ₀/3 (an odd–even mode, as under the punch) read far
    /// rougher than a linear field of the same range: the Shepard average of the alternation is
    /// near its mean, so the deviation is near half the jump, σ₀/3 against an RMS of 0.75 σ₀ —
    /// at most 0.45, less where the kernel's weights do not balance the two sublattices
    /// (measured 0.361; the linear field 0.009, from the lattice's edges).
    #[test]
    fn alternating_layers_are_rough() {
        let dx = 1e-3;
        let alternating = particles(12, dx, |x| {
            let layer = (x[1] / dx).floor() as i64;
            SymTensor([0.0, if layer % 2 == 0 { -3e8 } else { -1e8 }, 0.0, 0.0, 0.0, 0.0])
        });
        let linear = particles(12, dx, |x| SymTensor([0.0, -1e8 - 2e8 * x[1] / (12.0 * dx), 0.0, 0.0, 0.0, 0.0]));
        let (r_alt, r_lin) = (measure(&alternating, dx), measure(&linear, dx));
        eprintln!("roughness: alternating layers {r_alt:.3}, linear field {r_lin:.3}");
        assert!(r_alt > 0.3 && r_alt < 0.6, "alternating {r_alt}");
        assert!(r_lin < 0.05, "linear {r_lin}");
    }
}
