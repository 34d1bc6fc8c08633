//! Stage 4 of a step, the stress update (docs/theory.md §8–§11): strain rate and spin from the
//! velocity gradient, the Jaumann rotation integrated as an exact rotation, the material's
//! increment (Hooke, or von Mises by the Dp matrix or radial return), the plane-stress σzz = 0
//! solve in 2D, the stress work, and the density by continuity. The loop also folds, per block of
//! the health pass, the stress-side measures of the detectors (`health/sweep.rs`): strain energy and
//! stress work (16.2)–(16.3), the ρ/ρ₀ extremes and the finiteness of σ, ρ and e, read while the
//! particle is in cache. A body under `[sph.nonlocal_plasticity]` takes the two passes of
//! `nonlocal_plasticity.rs` instead of the one-particle update.

use super::health::{StressBlock, StressMeasure, BLOCK};
use super::{nonlocal_plasticity, Simulation};
use crate::material::{Material, PlasticPoint};
use crate::math::{cayley_rotation, embed_matrix, Matrix, SymTensor};
use crate::particles::Particles;
use crate::scene::PlaneMode;
use rayon::prelude::*;

impl<const D: usize> Simulation<D> {
    /// Jaumann rotation, then the material's update with Δε = ε̇ Δt, per body (one branch on
    /// the material per body); accumulates strain and stress work; updates the density.
    pub(super) fn update_stress(&mut self, dt: f64) {
        let plane_stress = D == 2 && self.model.scene.plane == PlaneMode::Stress;
        let n_real = self.state.n_real;
        let Particles { stress, strain, density, internal_energy, mass, position, body: body_of, spacing, support, .. } =
            &mut self.state.particles;
        let blocks = &mut self.health.stress_blocks;
        blocks.clear();
        let (velocity_gradient, density_rate) = (&self.workspace.fields.velocity_gradient, &self.workspace.fields.density_rate);
        for (body, plastic) in self.model.bodies.iter().zip(self.state.plastic.iter_mut()) {
            if body.rigid {
                continue;
            }
            let material = &self.model.scene.materials[body.material];
            if let (Some(nl), Material::VonMises(vm)) = (self.model.scene.sph.nonlocal_plasticity, material) {
                // The non-local radial return (23.8)–(23.10), in its own two passes.
                let input = nonlocal_plasticity::Inputs {
                    range: body.range.clone(),
                    material: vm,
                    weight: nl.weight,
                    dt,
                    velocity_gradient,
                    density_rate,
                    position,
                    mass,
                    body: body_of,
                    neighbours: &self.workspace.sph_neighbours,
                    ghosts: &self.workspace.ghosts,
                    n_real,
                    kernel: crate::kernel::PairKernel::new(&self.model.kernel, spacing, support, self.model.variable_resolution),
                };
                let out = nonlocal_plasticity::Outputs { stress, strain, density, internal_energy, plastic };
                blocks.extend(nonlocal_plasticity::update_body(input, out, &mut self.workspace.nonlocal));
                continue;
            }
            let e_consts = material.elastic();
            // u(σ) of (9.4): p²/(2K) + s:s/(4G) (1/Pa), and 1/ρ₀ (m³/kg).
            let inv_rho0 = 1.0 / e_consts.density;
            let r = body.range.clone();
            let start = r.start;
            let update_one = |sigma: &mut SymTensor,
                              eps: &mut SymTensor,
                              l: &Matrix<D>,
                              rho: &mut f64,
                              rho_rate: f64,
                              e: &mut f64,
                              m: f64,
                              mut point: Option<&mut PlasticPoint>|
             -> StressMeasure {
                // A failed particle keeps its density (26.3): around it, ∇·v measures cracks.
                if !point.as_ref().is_some_and(|q| q.failed) {
                    *rho += dt * rho_rate;
                }
                let l3 = embed_matrix(l);
                // Strain rate and spin, docs/theory.md (4.3).
                let rate = SymTensor::sym_part(&l3);
                let spin = 0.5 * (l3 - l3.transpose());
                let before = *sigma;
                // Jaumann rate, integrated as an exact rotation (objective at any ωΔt), (8.2)–(8.5).
                *sigma = sigma.rotated(&cayley_rotation(&spin, dt));
                let mut de = rate * dt;
                if plane_stress {
                    de.0[2] = material.update_plane_stress(sigma, &de, point.as_deref_mut());
                } else {
                    material.update(sigma, &de, point.as_deref_mut());
                }

                *eps += de;
                // Stress power with the mid-step stress (trapezoidal in σ).
                *e += 0.5 * (before + *sigma).ddot(&de) / *rho;
                let sv = sigma.0;
                let probe = sv.iter().sum::<f64>() + *rho + *e;
                StressMeasure {
                    // The same density as the energy report's (energy.rs), so the two agree.
                    strain: m / *rho * e_consts.strain_energy_density(sigma),
                    work: m * *e,
                    ratio: *rho * inv_rho0,
                    finite: probe.is_finite(),
                }
            };
            let zipped = stress[r.clone()]
                .par_iter_mut()
                .zip(strain[r.clone()].par_iter_mut())
                .zip(velocity_gradient[r.clone()].par_iter())
                .zip(density[r.clone()].par_iter_mut())
                .zip(density_rate[r.clone()].par_iter())
                .zip(internal_energy[r.clone()].par_iter_mut())
                .zip(mass[r.clone()].par_iter());
            let fold = |mut acc: StressBlock, (k, m): (usize, StressMeasure)| {
                acc.add(start + k, &m);
                acc
            };
            let mut body_blocks: Vec<StressBlock> = if plastic.is_empty() {
                zipped
                    .map(|((((((s, eps), l), rho), rr), e), m)| update_one(s, eps, l, rho, *rr, e, *m, None))
                    .enumerate()
                    .fold_chunks(BLOCK, StressBlock::default, fold)
                    .collect()
            } else {
                zipped
                    .zip(plastic.par_iter_mut())
                    .map(|(((((((s, eps), l), rho), rr), e), m), p)| update_one(s, eps, l, rho, *rr, e, *m, Some(p)))
                    .enumerate()
                    .fold_chunks(BLOCK, StressBlock::default, fold)
                    .collect()
            };
            if plastic.is_empty() {
                // Elastic bodies store all their stress work: no plastic dissipation (16.3).
                for b in body_blocks.iter_mut() {
                    b.work = b.strain;
                }
            }
            blocks.extend(body_blocks);
        }
    }
}
