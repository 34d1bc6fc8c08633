//! Structure-of-arrays storage of the particles' physical fields (part of `crate::state`:
//! what a restart needs; the per-step by-products live in `crate::workspace`). Real particles come first, grouped by body (each body
//! a contiguous range, so per-body stages branch on the material once per body, not per
//! particle); mirror ghosts of the symmetry planes follow them and are rewritten from their
//! sources every step.
//!
//! The order of the real particles is free (within each body's range): the solver re-sorts
//! them into spatial order as they move (`Simulation`'s re-sort, [`Particles::permute`]) so that
//! a particle's neighbours sit near it in memory. [`Particles::id`] names a particle across
//! such re-sorts.

use crate::math::{SymTensor, Vector};
use std::ops::Range;

/// Fewest particles per rayon task in the cheap per-particle loops (packing, kicks, drifts,
/// the time-step limit): below this a loop runs on the calling worker alone, since splitting
/// it would cost more than it does (small scenes). Results do not depend on it.
pub const LIGHT_LOOP_MIN_LEN: usize = 8192;

#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    /// Current position x (m).
    pub position: Vec<Vector<D>>,
    /// Position at t = 0 (m), for displacements.
    pub initial_position: Vec<Vector<D>>,
    /// Velocity v (m/s).
    pub velocity: Vec<Vector<D>>,
    /// Acceleration dv/dt (m/s²).
    pub acceleration: Vec<Vector<D>>,
    /// Mass m (kg; per metre of thickness in 2D).
    pub mass: Vec<f64>,
    /// Density ρ (kg/m³).
    pub density: Vec<f64>,
    /// Cauchy stress σ (Pa), full 3×3 even in 2D.
    pub stress: Vec<SymTensor>,
    /// Accumulated strain ∫ε̇ dt (the rate-of-deformation integral; small-strain strain).
    pub strain: Vec<SymTensor>,
    /// Specific internal (stress-work) energy e, de/dt = σ:ε̇/ρ (J/kg).
    pub internal_energy: Vec<f64>,
    /// Lattice spacing dx of the particle's lattice (m): its mass, contact distance and
    /// surface area.
    pub spacing: Vec<f64>,
    /// Support radius h of the particle's kernel (m): κ dx, or graded near a coarser lattice
    /// (docs/theory.md (27.8)); pairs take h_IJ = ½(h_I + h_J) (27.1). Set once at set-up.
    pub support: Vec<f64>,
    /// Body index (into `Simulation::bodies`).
    pub body: Vec<u32>,
    /// The particle's index when it was created (set-up order): its name across re-sorts, as
    /// written to the outputs. Ghosts carry their own (meaningless) creation index.
    pub id: Vec<u32>,
}

impl<const D: usize> Particles<D> {
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends one particle at rest, stress free, with support radius h = `support` (m).
    #[allow(clippy::too_many_arguments)]
    pub fn push(&mut self, x: Vector<D>, v: Vector<D>, mass: f64, density: f64, spacing: f64, support: f64, body: u32) {
        self.position.push(x);
        self.initial_position.push(x);
        self.velocity.push(v);
        self.acceleration.push(Vector::<D>::zeros());
        self.mass.push(mass);
        self.density.push(density);
        self.stress.push(SymTensor::ZERO);
        self.strain.push(SymTensor::ZERO);
        self.internal_energy.push(0.0);
        self.spacing.push(spacing);
        self.support.push(support);
        self.body.push(body);
        self.id.push(u32::try_from(self.id.len()).expect("more than 2^32 particles"));
    }

    /// Drops every particle from index `n` on (the ghosts).
    pub fn truncate(&mut self, n: usize) {
        self.position.truncate(n);
        self.initial_position.truncate(n);
        self.velocity.truncate(n);
        self.acceleration.truncate(n);
        self.mass.truncate(n);
        self.density.truncate(n);
        self.stress.truncate(n);
        self.strain.truncate(n);
        self.internal_energy.truncate(n);
        self.spacing.truncate(n);
        self.support.truncate(n);
        self.body.truncate(n);
        self.id.truncate(n);
    }
}

impl<const D: usize> Particles<D> {
    /// Reorders every particle so that the new particle k is the old particle `order[k]`
    /// (`order` a permutation of `0..len()`), carrying all per-particle state, `id` included.
    /// Call it with the ghosts truncated (they are regenerated from their sources after it).
    ///
    /// Moves each field in place along the permutation's cycles (computed into `cycles`, a
    /// buffer the caller keeps, so a re-sort allocates nothing once it has run): no per-field
    /// copy, so the extra memory of a re-sort is at most 1.5 `u32` per particle.
    pub fn permute(&mut self, order: &[u32], cycles: &mut Vec<u32>) {
        let n = self.len();
        assert_eq!(order.len(), n, "a permutation of every particle (ghosts truncated)");
        permutation_cycles(order, cycles);
        let c = &cycles[..];
        apply_cycles(&mut self.position, c);
        apply_cycles(&mut self.initial_position, c);
        apply_cycles(&mut self.velocity, c);
        apply_cycles(&mut self.acceleration, c);
        apply_cycles(&mut self.mass, c);
        apply_cycles(&mut self.density, c);
        apply_cycles(&mut self.stress, c);
        apply_cycles(&mut self.strain, c);
        apply_cycles(&mut self.internal_energy, c);
        apply_cycles(&mut self.spacing, c);
        apply_cycles(&mut self.support, c);
        apply_cycles(&mut self.body, c);
        apply_cycles(&mut self.id, c);
    }
}

/// Writes the non-trivial cycles of the permutation `order` (new k = old `order[k]`) into
/// `cycles`, each as its indices k, order[k], order[order[k]], … followed by `u32::MAX`.
/// Panics if `order` is not a permutation.
pub fn permutation_cycles(order: &[u32], cycles: &mut Vec<u32>) {
    let n = order.len();
    assert!(n < u32::MAX as usize, "too many particles for u32 indices");
    cycles.clear();
    // Visited marks in the cycle buffer's own tail would cost a second pass; a bit set is
    // n/8 bytes, freed at once (a re-sort is rare).
    let mut seen = vec![0u64; n.div_ceil(64)];
    for start in 0..n {
        if seen[start / 64] >> (start % 64) & 1 == 1 {
            continue;
        }
        let first = order[start] as usize;
        if first == start {
            seen[start / 64] |= 1 << (start % 64);
            continue;
        }
        let mut k = start;
        loop {
            assert!(k < n && seen[k / 64] >> (k % 64) & 1 == 0, "not a permutation: index {k} repeats or is out of range");
            seen[k / 64] |= 1 << (k % 64);
            cycles.push(k as u32);
            let next = order[k] as usize;
            if next == start {
                break;
            }
            k = next;
        }
        cycles.push(u32::MAX);
    }
}

/// Applies cycles from [`permutation_cycles`] to one field: along each cycle k₀, k₁, …, kₘ
/// (k_{t+1} = order[k_t]), v[k_t] ← v[k_{t+1}] and v[kₘ] ← the old v[k₀].
pub fn apply_cycles<T: Copy>(v: &mut [T], cycles: &[u32]) {
    let mut rest = cycles;
    while !rest.is_empty() {
        let end = rest.iter().position(|&k| k == u32::MAX).unwrap_or(rest.len());
        let cycle = &rest[..end];
        let first = v[cycle[0] as usize];
        for w in cycle.windows(2) {
            v[w[0] as usize] = v[w[1] as usize];
        }
        v[cycle[end - 1] as usize] = first;
        rest = &rest[(end + 1).min(rest.len())..];
    }
}

/// A fixed pseudo-random permutation of `0..n` from `seed` (xorshift64 Fisher–Yates): the
/// poor order of the re-sort tests and benchmarks, the same on every machine.
pub fn pseudo_random_permutation(n: usize, seed: u64) -> Vec<u32> {
    let mut state = seed.max(1);
    let mut order: Vec<u32> = (0..n as u32).collect();
    for k in (1..n).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        order.swap(k, (state % (k as u64 + 1)) as usize);
    }
    order
}

/// Index range of each body's particles.
pub type BodyRange = Range<usize>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_moves_every_field_with_its_particle() {
        let mut p = Particles::<3>::default();
        for i in 0..100 {
            let x = i as f64;
            p.push(Vector::<3>::new(x, 2.0 * x, 3.0 * x), Vector::<3>::repeat(-x), 1.0 + x, 2.0 + x, 0.1 * x, 0.24 * x, (i / 50) as u32);
            p.stress[i] = SymTensor::new(x, 0.0, 0.0, 0.0, 0.0, -x);
        }
        let mut cycles = Vec::new();
        for seed in [1u64, 7, 12345] {
            let before = p.clone();
            let order = pseudo_random_permutation(100, seed);
            p.permute(&order, &mut cycles);
            for (k, &o) in order.iter().enumerate() {
                let o = o as usize;
                assert_eq!(p.id[k], before.id[o]);
                assert_eq!(p.position[k], before.position[o]);
                assert_eq!(p.velocity[k], before.velocity[o]);
                assert_eq!(p.mass[k], before.mass[o]);
                assert_eq!(p.density[k], before.density[o]);
                assert_eq!(p.spacing[k], before.spacing[o]);
                assert_eq!(p.support[k], before.support[o]);
                assert_eq!(p.body[k], before.body[o]);
                assert_eq!(p.stress[k], before.stress[o]);
                // The id still names the particle's creation data.
                assert_eq!(p.initial_position[k][0], p.id[k] as f64);
            }
        }
        // Identity and a single swap.
        let before = p.clone();
        p.permute(&(0..100).collect::<Vec<u32>>(), &mut cycles);
        assert_eq!(p.id, before.id);
        let mut swap: Vec<u32> = (0..100).collect();
        swap.swap(3, 97);
        p.permute(&swap, &mut cycles);
        assert_eq!((p.id[3], p.id[97]), (before.id[97], before.id[3]));
    }

    #[test]
    #[should_panic(expected = "not a permutation")]
    fn a_repeated_index_is_refused() {
        let mut c = Vec::new();
        permutation_cycles(&[1, 1, 0], &mut c);
    }
}
