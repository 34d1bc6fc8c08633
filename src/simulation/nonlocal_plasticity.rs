//! The non-local radial return (`[sph.nonlocal_plasticity]`, docs/theory.md (23.8)–(23.10)): the
//! stress update of a von Mises body in two passes. Pass 1 takes each particle's elastic trial
//! stress and its local radial-return multiplier Δγ (10.10)–(10.11); pass 2 blends Δγ with its
//! Shepard (kernel, volume-weighted) average over the body's neighbours and returns the trial
//! stress along its own deviator by the blended multiplier. A regularisation in the spirit of
//! non-local plasticity: the plastic flow of one particle is tied to its neighbourhood's, so one
//! sublattice of layers cannot take the flow while the other stays elastic (the odd–even mode,
//! §23). The stress work is booked from the stress path actually taken, so the energy balance
//! (16.8) closes as for the local return.
//!
//! Both passes are gathers over each particle's own list in a fixed order: the result does not
//! depend on the thread count.

use super::health::{StressBlock, StressMeasure, BLOCK};
use super::roughness::{shepard_average, ShepardFields};
use crate::boundary::Ghosts;
use crate::kernel::PairKernel;
use crate::material::{PlasticPoint, VonMises};
use crate::math::{cayley_rotation, embed_matrix, Matrix, SymTensor, Vector};
use crate::neighbours::NeighbourList;
use rayon::prelude::*;
use std::ops::Range;

/// Per-step arrays of the two passes (empty unless the key is set).
#[derive(Clone, Debug, Default)]
pub struct NonlocalScratch {
    /// Elastic trial stress σ_tr = R σ Rᵀ + De:Δε of each real particle of the body (Pa).
    trial: Vec<SymTensor>,
    /// σ at the start of the step (before the rotation, Pa), for the stress work.
    before: Vec<SymTensor>,
    /// Strain increment Δε (tensor components).
    increment: Vec<SymTensor>,
    /// Local multiplier Δγ of every particle (ghosts: their source's), indexed like the particles.
    multiplier: Vec<f64>,
    /// The blended multiplier (23.8) of each real particle of the body.
    blended: Vec<f64>,
}

/// What the non-local update of one body reads.
pub(super) struct Inputs<'a, const D: usize> {
    pub range: Range<usize>,
    pub material: &'a VonMises,
    /// θ of (23.8).
    pub weight: f64,
    pub dt: f64,
    pub velocity_gradient: &'a [Matrix<D>],
    pub density_rate: &'a [f64],
    pub position: &'a [Vector<D>],
    pub mass: &'a [f64],
    pub body: &'a [u32],
    pub neighbours: &'a NeighbourList,
    pub ghosts: &'a Ghosts<D>,
    pub n_real: usize,
    pub kernel: PairKernel<'a, D>,
}

/// What it writes (whole particle arrays; the body's range of the real particles changes).
pub(super) struct Outputs<'a> {
    pub stress: &'a mut [SymTensor],
    pub strain: &'a mut [SymTensor],
    pub density: &'a mut [f64],
    pub internal_energy: &'a mut [f64],
    /// The body's plastic points, in the order of `range`.
    pub plastic: &'a mut [PlasticPoint],
}

/// The two passes for one body; returns the health measures in fixed blocks, as the local
/// update does.
pub(super) fn update_body<const D: usize>(input: Inputs<'_, D>, out: Outputs<'_>, scratch: &mut NonlocalScratch) -> Vec<StressBlock> {
    let Inputs { range, material, weight, dt, velocity_gradient, density_rate, position, mass, body, neighbours, ghosts, n_real, kernel } =
        input;
    let Outputs { stress, strain, density, internal_energy, plastic } = out;
    let g3 = 3.0 * material.elastic.shear_modulus();
    let inv_rho0 = 1.0 / material.elastic.density;
    let (start, len) = (range.start, range.len());
    let NonlocalScratch { trial, before, increment, multiplier, blended } = scratch;
    trial.resize(len, SymTensor::default());
    before.resize(len, SymTensor::default());
    increment.resize(len, SymTensor::default());
    multiplier.resize(position.len(), 0.0);

    // Pass 1: density (4.5), Jaumann rotation (8.2)–(8.5), trial stress and local Δγ (10.10)–(10.11).
    stress[range.clone()]
        .par_iter()
        .zip(density[range.clone()].par_iter_mut())
        .zip(plastic.par_iter())
        .zip(trial.par_iter_mut())
        .zip(before.par_iter_mut())
        .zip(increment.par_iter_mut())
        .zip(multiplier[range.clone()].par_iter_mut())
        .enumerate()
        .for_each(|(k, ((((((sigma, rho), point), tr), b), de), dgamma))| {
            let i = start + k;
            *rho += dt * density_rate[i];
            let l3 = embed_matrix(&velocity_gradient[i]);
            let spin = 0.5 * (l3 - l3.transpose());
            *b = *sigma;
            let rotated = sigma.rotated(&cayley_rotation(&spin, dt));
            *de = SymTensor::sym_part(&l3) * dt;
            *tr = rotated + material.elastic.stress_increment(de);
            let (mut s, mut q) = (rotated, *point);
            material.update_radial_return(&mut s, de, &mut q);
            *dgamma = q.plastic_strain_eq - point.plastic_strain_eq;
        });
    // Mirror ghosts carry their source's multiplier (a scalar: the mirror leaves it alone).
    for k in 0..ghosts.len() {
        multiplier[n_real + k] = multiplier[ghosts.source[k] as usize];
    }

    // Pass 2: the blended multiplier (23.8), the return along the trial deviator (23.9), the
    // stress work and strain (23.10).
    let multiplier = &multiplier[..];
    let density_all = &*density;
    let fields = ShepardFields { position, mass, density: density_all, body };
    blended.resize(len, 0.0);
    blended.par_iter_mut().enumerate().for_each(|(k, g)| {
        let i = start + k;
        let average = shepard_average(i, neighbours.of(i), &fields, kernel, |j| multiplier[j]);
        *g = (1.0 - weight) * multiplier[i] + weight * average;
    });
    let fold = |mut acc: StressBlock, (k, m): (usize, StressMeasure)| {
        acc.add(start + k, &m);
        acc
    };
    stress[range.clone()]
        .par_iter_mut()
        .zip(strain[range.clone()].par_iter_mut())
        .zip(internal_energy[range.clone()].par_iter_mut())
        .zip(plastic.par_iter_mut())
        .zip(blended.par_iter())
        .enumerate()
        .map(|(k, ((((sigma, eps), e), point), &g))| {
            let i = start + k;
            let tr = trial[k];
            let s_tr = tr.deviator();
            let q_tr = tr.von_mises();
            if g > 0.0 && q_tr > 0.0 {
                // (23.9): never past the hydrostatic axis (3GΔγ ≤ q_tr), so Δγ is what is booked.
                let f = (g3 * g / q_tr).min(1.0);
                *sigma = tr - s_tr * f;
                point.plastic_strain_eq += f * q_tr / g3;
                point.yielding = true;
            } else {
                *sigma = tr;
                point.yielding = false;
            }
            let de = increment[k];
            *eps += de;
            let rho = density_all[i];
            // Stress power with the mid-step stress, as the local update (stress.rs).
            *e += 0.5 * (before[k] + *sigma).ddot(&de) / rho;
            let probe = sigma.0.iter().sum::<f64>() + rho + *e;
            let m = StressMeasure {
                strain: mass[i] / rho * material.elastic.strain_energy_density(sigma),
                work: mass[i] * *e,
                ratio: rho * inv_rho0,
                finite: probe.is_finite(),
            };
            (k, m)
        })
        .fold_chunks(BLOCK, StressBlock::default, fold)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, KernelKind};
    use crate::material::{Elastic, Hardening, PlasticIntegrator};
    use crate::neighbours::brute_force;

    /// A homogeneous deformation (the same L at every particle of a 6³ lattice, free surfaces
    /// included): every local Δγ is the same, its Shepard average equals it to round-off, so the
    /// non-local update is the local radial return (10.10)–(10.11), step after step from the
    /// elastic range through yield to ε̄p ≈ 2.6e-3 (40 steps of 1e-4 strain).
    #[test]
    fn homogeneous_flow_equals_the_local_return() {
        let (n, dx) = (6usize, 1e-3);
        let position: Vec<Vector<3>> = (0..n * n * n)
            .map(|k| Vector::<3>::new((k % n) as f64 + 0.5, ((k / n) % n) as f64 + 0.5, (k / (n * n)) as f64 + 0.5) * dx)
            .collect();
        let count = position.len();
        let vm = VonMises {
            elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
            yield_stress: 100e6,
            hardening: Hardening::Power { c: 0.002, n: 10.0 },
            integrator: PlasticIntegrator::RadialReturn,
            failure_strain: f64::INFINITY,
        };
        // Uniaxial compression with a shear and a spin (1/s).
        let l = Matrix::<3>::new(-100.0, 20.0, 0.0, -10.0, 30.0, 0.0, 5.0, 0.0, 25.0);
        let dt = 1e-6;
        let kernel = Kernel::<3>::new(KernelKind::CubicSpline, 2.4 * dx);
        let list = brute_force::neighbour_list(&position, kernel.support_radius);
        let (mass, body) = (vec![2700.0 * dx * dx * dx; count], vec![0u32; count]);
        let (gradient, rate) = (vec![l; count], vec![0.0; count]);
        let mut stress = vec![SymTensor::default(); count];
        let mut strain = vec![SymTensor::default(); count];
        let mut density = vec![2700.0; count];
        let mut energy = vec![0.0; count];
        let mut plastic = vec![PlasticPoint::default(); count];
        let mut scratch = NonlocalScratch::default();
        let ghosts = Ghosts::<3>::default();
        let (mut reference, mut point) = (SymTensor::default(), PlasticPoint::default());
        for _ in 0..40 {
            let input = Inputs {
                range: 0..count,
                material: &vm,
                weight: 1.0,
                dt,
                velocity_gradient: &gradient,
                density_rate: &rate,
                position: &position,
                mass: &mass,
                body: &body,
                neighbours: &list,
                ghosts: &ghosts,
                n_real: count,
                kernel: PairKernel::uniform(&kernel),
            };
            let out = Outputs {
                stress: &mut stress,
                strain: &mut strain,
                density: &mut density,
                internal_energy: &mut energy,
                plastic: &mut plastic,
            };
            update_body(input, out, &mut scratch);
            let l3 = embed_matrix(&l);
            reference = reference.rotated(&cayley_rotation(&(0.5 * (l3 - l3.transpose())), dt));
            vm.update_radial_return(&mut reference, &(SymTensor::sym_part(&l3) * dt), &mut point);
        }
        assert!(point.plastic_strain_eq > 2e-3, "the path must yield: {}", point.plastic_strain_eq);
        for (s, p) in stress.iter().zip(&plastic) {
            assert!((*s - reference).norm() <= 1e-12 * reference.norm(), "{s:?} vs {reference:?}");
            assert!((p.plastic_strain_eq - point.plastic_strain_eq).abs() <= 1e-12 * point.plastic_strain_eq);
        }
    }
}
