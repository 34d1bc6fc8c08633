//! The fused measuring passes of the detectors: the stress update's per-block measures
//! ([`StressBlock`]), the whole-state pass ([`Simulation::sweep`]) and the light pass of a
//! step's end ([`Simulation::sweep_after_step`]); fixed blocks folded in order, so the same
//! for any thread count (docs/theory.md §15, (15.4)–(15.9)).

use super::BLOCK;
use crate::monitor::EnergyState;
use crate::simulation::Simulation;
use rayon::prelude::*;

/// What the stress update measures of one particle for the detectors.
#[derive(Clone, Copy, Debug)]
pub(in crate::simulation) struct StressMeasure {
    /// V u(σ) (J) and m e (J).
    pub strain: f64,
    pub work: f64,
    /// ρ/ρ₀.
    pub ratio: f64,
    /// σ, ρ and e all finite.
    pub finite: bool,
}

/// The stress-side measures of one block.
#[derive(Clone, Copy, Debug)]
pub(in crate::simulation) struct StressBlock {
    pub strain: f64,
    /// Σ m e; for an elastic body, set to `strain` (no plastic dissipation).
    pub work: f64,
    pub non_finite: Option<usize>,
    pub densest: (f64, usize),
    pub thinnest: (f64, usize),
}

impl Default for StressBlock {
    fn default() -> Self {
        StressBlock { strain: 0.0, work: 0.0, non_finite: None, densest: (f64::NEG_INFINITY, 0), thinnest: (f64::INFINITY, 0) }
    }
}

impl StressBlock {
    /// Adds particle `i` (in index order within the block).
    #[inline(always)]
    pub fn add(&mut self, i: usize, m: &StressMeasure) {
        self.strain += m.strain;
        self.work += m.work;
        if !m.finite && self.non_finite.is_none() {
            self.non_finite = Some(i);
        }
        if m.ratio > self.densest.0 {
            self.densest = (m.ratio, i);
        }
        if m.ratio < self.thinnest.0 {
            self.thinnest = (m.ratio, i);
        }
    }
}

/// Sums and extremes of one fused pass: what the per-particle detectors judge.
#[derive(Clone, Copy, Debug)]
pub struct Sweep {
    pub energy: EnergyState,
    /// Lowest index of a particle with a non-finite field, if any.
    pub(super) non_finite: Option<usize>,
    /// Largest |v|² (m²/s²) and its particle.
    pub(super) fastest: (f64, usize),
    /// Smallest and largest ρ/ρ₀ of the deformable particles, and their particles.
    pub(super) densest: (f64, usize),
    pub(super) thinnest: (f64, usize),
}

impl Default for Sweep {
    fn default() -> Self {
        Sweep {
            energy: EnergyState::default(),
            non_finite: None,
            fastest: (0.0, 0),
            densest: (f64::NEG_INFINITY, 0),
            thinnest: (f64::INFINITY, 0),
        }
    }
}

impl Sweep {
    /// Folds the next block's sweep in (blocks in index order: ties keep the lower index).
    pub(super) fn merge(&mut self, o: &Sweep) {
        self.energy.kinetic += o.energy.kinetic;
        self.energy.strain += o.energy.strain;
        self.energy.plastic += o.energy.plastic;
        self.energy.contact += o.energy.contact;
        self.non_finite = self.non_finite.or(o.non_finite);
        if o.fastest.0 > self.fastest.0 {
            self.fastest = o.fastest;
        }
        if o.densest.0 > self.densest.0 {
            self.densest = o.densest;
        }
        if o.thinnest.0 < self.thinnest.0 {
            self.thinnest = o.thinnest;
        }
    }
}

impl<const D: usize> Simulation<D> {
    /// The fused pass over the real particles: energies (16.1)–(16.4) and the extremes the
    /// per-particle detectors judge, in fixed blocks folded in order. Branch-light: one sum
    /// per particle tells whether any of its fields is non-finite (a sum with a NaN or ±inf
    /// term is not finite), and the extremes are kept by comparison.
    pub fn sweep(&self) -> Sweep {
        let p = &self.state.particles;
        let h = &self.health;
        let contact = &self.workspace.force_work.contact_energy;
        let blocks: Vec<Sweep> = h
            .blocks
            .par_iter()
            .map(|(b, r)| {
                let c = h.bodies[*b];
                let mut out = Sweep::default();
                let (mut kinetic, mut strain, mut work, mut contact_e) = (0.0, 0.0, 0.0, 0.0);
                let inv_rho0 = 1.0 / c.reference_density;
                let rows = p.position[r.clone()]
                    .iter()
                    .zip(&p.velocity[r.clone()])
                    .zip(&p.acceleration[r.clone()])
                    .zip(&p.stress[r.clone()])
                    .zip(&p.density[r.clone()])
                    .zip(&p.mass[r.clone()])
                    .zip(&p.internal_energy[r.clone()]);
                for (k, ((((((x, v), a), s), &rho), &m), &e)) in rows.enumerate() {
                    let i = r.start + k;
                    let v2 = v.norm_squared();
                    kinetic += m * v2;
                    let sv = s.0;
                    let probe = x.sum() + v.sum() + a.sum() + sv.iter().sum::<f64>() + rho;
                    if !probe.is_finite() && out.non_finite.is_none() {
                        out.non_finite = Some(i);
                    }
                    if v2 > out.fastest.0 {
                        out.fastest = (v2, i);
                    }
                    if c.deformable {
                        let ratio = rho * inv_rho0;
                        if ratio > out.densest.0 {
                            out.densest = (ratio, i);
                        }
                        if ratio < out.thinnest.0 {
                            out.thinnest = (ratio, i);
                        }
                        // u(σ) of (9.4), as the energy report (energy.rs) forms it.
                        strain += m / rho * c.elastic.strain_energy_density(s);
                        work += m * e;
                    }
                }
                if let Some(cs) = contact.get(r.clone()) {
                    contact_e = cs.iter().sum();
                }
                let plastic = if c.plastic { work - strain } else { 0.0 };
                out.energy = EnergyState { kinetic: 0.5 * kinetic, strain, plastic, contact: contact_e };
                out
            })
            .collect();
        let mut total = Sweep::default();
        for s in &blocks {
            total.merge(s);
        }
        total
    }

    /// The light pass of a step's end: kinetic energy, contact energy, the fastest particle and
    /// the finiteness of v and a (x = x + Δt v stays finite while v is), folded with the stress
    /// update's blocks into the [`Sweep`] that [`Self::sweep`] would give (to round-off: the
    /// strain energy is summed in the same blocks, but as the stress update left it).
    pub fn sweep_after_step(&self) -> Sweep {
        let p = &self.state.particles;
        let n = self.state.n_real;
        let contact = &self.workspace.force_work.contact_energy;
        let motion: Vec<Sweep> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let r = b * BLOCK..((b + 1) * BLOCK).min(n);
                let mut out = Sweep::default();
                let mut kinetic = 0.0;
                for (k, ((v, a), &m)) in p.velocity[r.clone()].iter().zip(&p.acceleration[r.clone()]).zip(&p.mass[r.clone()]).enumerate() {
                    let v2 = v.norm_squared();
                    kinetic += m * v2;
                    let probe = v.sum() + a.sum();
                    if !probe.is_finite() && out.non_finite.is_none() {
                        out.non_finite = Some(r.start + k);
                    }
                    if v2 > out.fastest.0 {
                        out.fastest = (v2, r.start + k);
                    }
                }
                out.energy.kinetic = 0.5 * kinetic;
                if let Some(cs) = contact.get(r) {
                    out.energy.contact = cs.iter().sum();
                }
                out
            })
            .collect();
        let mut total = Sweep::default();
        for s in &motion {
            total.merge(s);
        }
        for b in &self.health.stress_blocks {
            total.energy.strain += b.strain;
            total.energy.plastic += b.work - b.strain;
            total.non_finite = match (total.non_finite, b.non_finite) {
                (Some(a), Some(c)) => Some(a.min(c)),
                (a, c) => a.or(c),
            };
            if b.densest.0 > total.densest.0 {
                total.densest = b.densest;
            }
            if b.thinnest.0 < total.thinnest.0 {
                total.thinnest = b.thinnest;
            }
        }
        total
    }
}
