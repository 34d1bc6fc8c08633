//! Particles as flat `f64` records for the messages: the one list of the state's particle
//! fields ([`particle_fields`]; a new field in `crate::particles::Particles` is one line there)
//! and the short lists of what the halo passes read ([`kinematics`], [`stress_state`],
//! [`reference_state`]).
//! Every value travels bit for bit (`f64` as is; `u32` ids and bodies exactly, below 2^53).

use crate::math::SymTensor;
use crate::particles::Particles;
use crate::workspace::StepFields;

/// An element type of a per-particle field: how many `f64` it takes and how it is written
/// and read.
pub trait Field: Copy {
    const WIDTH: usize;
    fn put(&self, out: &mut Vec<f64>);
    fn get(buf: &[f64]) -> Self;
}

impl Field for f64 {
    const WIDTH: usize = 1;
    fn put(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
    fn get(buf: &[f64]) -> Self {
        buf[0]
    }
}

impl Field for u32 {
    const WIDTH: usize = 1;
    fn put(&self, out: &mut Vec<f64>) {
        out.push(*self as f64);
    }
    fn get(buf: &[f64]) -> Self {
        buf[0] as u32
    }
}

/// Vectors and matrices (nalgebra, column-major).
impl<const R: usize, const C: usize> Field for nalgebra::SMatrix<f64, R, C> {
    const WIDTH: usize = R * C;
    fn put(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(self.as_slice());
    }
    fn get(buf: &[f64]) -> Self {
        Self::from_column_slice(&buf[..R * C])
    }
}

impl Field for SymTensor {
    const WIDTH: usize = 6;
    fn put(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&self.0);
    }
    fn get(buf: &[f64]) -> Self {
        SymTensor(std::array::from_fn(|k| buf[k]))
    }
}

/// What is done with each field of a list: count, write or read one particle's entry.
pub trait Visit {
    fn field<T: Field>(&mut self, values: &mut Vec<T>);
}

/// Every field of [`Particles`], in record order: a migration moves exactly these.
pub fn particle_fields<const D: usize, V: Visit>(p: &mut Particles<D>, v: &mut V) {
    v.field(&mut p.position);
    v.field(&mut p.initial_position);
    v.field(&mut p.velocity);
    v.field(&mut p.acceleration);
    v.field(&mut p.mass);
    v.field(&mut p.density);
    v.field(&mut p.stress);
    v.field(&mut p.strain);
    v.field(&mut p.internal_energy);
    v.field(&mut p.spacing);
    v.field(&mut p.support);
    v.field(&mut p.body);
    v.field(&mut p.id);
}

/// What the velocity-gradient pass reads of a neighbour that changes during a step: x and v
/// (docs/theory.md (4.2)–(4.4)); m, dx, body travel once per rebuild with the whole record.
pub fn kinematics<const D: usize, V: Visit>(p: &mut Particles<D>, v: &mut V) {
    v.field(&mut p.position);
    v.field(&mut p.velocity);
}

/// What the force pass reads of a neighbour after the stress stage: ρ, σ (viscosity, contact),
/// and the momentum factor, pair weight and artificial stress of (5.5), (7.3) — the same list
/// the mirror ghosts copy (`crate::boundary::Ghosts::update_state`).
pub fn stress_state<const D: usize, V: Visit>(p: &mut Particles<D>, f: &mut StepFields<D>, v: &mut V) {
    v.field(&mut p.density);
    v.field(&mut p.stress);
    v.field(&mut f.momentum_factor);
    v.field(&mut f.pair_weight);
    if !f.artificial_stress.is_empty() {
        v.field(&mut f.artificial_stress);
    }
}

/// What the total-Lagrangian force pass reads of a neighbour beside [`stress_state`]: its
/// deformation gradient F (the hourglass term (12.7)) and, with tangent scaling, its α E_t
/// (12.9); each only where the run keeps it (a field left empty travels as nothing).
pub fn reference_state<const D: usize, V: Visit>(
    deformation_gradient: &mut Vec<nalgebra::SMatrix<f64, D, D>>,
    hourglass_modulus: &mut Vec<f64>,
    v: &mut V,
) {
    if !deformation_gradient.is_empty() {
        v.field(deformation_gradient);
    }
    if !hourglass_modulus.is_empty() {
        v.field(hourglass_modulus);
    }
}

/// Counts the values of one particle's record.
#[derive(Default)]
pub struct Width(pub usize);
impl Visit for Width {
    fn field<T: Field>(&mut self, _: &mut Vec<T>) {
        self.0 += T::WIDTH;
    }
}

/// Appends particle `index`'s entries to `out`.
pub struct Put<'a> {
    pub index: usize,
    pub out: &'a mut Vec<f64>,
}
impl Visit for Put<'_> {
    fn field<T: Field>(&mut self, values: &mut Vec<T>) {
        values[self.index].put(self.out);
    }
}

/// Reads one record from the front of `buf` into particle `index` (`push` appends instead:
/// the field must then hold exactly `index` entries), advancing `buf`.
pub struct Get<'a> {
    pub index: usize,
    pub buf: &'a [f64],
    pub push: bool,
}
impl Visit for Get<'_> {
    fn field<T: Field>(&mut self, values: &mut Vec<T>) {
        let x = T::get(self.buf);
        self.buf = &self.buf[T::WIDTH..];
        if self.push {
            debug_assert_eq!(values.len(), self.index, "records appended in order");
            values.push(x);
        } else {
            values[self.index] = x;
        }
    }
}

/// The record width of [`particle_fields`] (values per particle).
pub fn record_width<const D: usize>() -> usize {
    let mut w = Width::default();
    particle_fields(&mut Particles::<D>::default(), &mut w);
    w.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Matrix, Vector};

    fn sample() -> Particles<3> {
        let mut p = Particles::<3>::default();
        for i in 0..5 {
            let x = i as f64 + 0.1;
            p.push(
                Vector::<3>::new(x, -x, 1.0 / x),
                Vector::<3>::repeat(std::f64::consts::PI * x),
                1.0 + x,
                2.7e3,
                1e-3,
                2.4e-3 * x,
                i as u32 % 2,
            );
            p.stress[i] = SymTensor::new(x, 1e8 / x, -3.3, 0.1, 1e-300, -x);
            p.strain[i] = SymTensor::new(1e-3 * x, 0.0, 0.0, 0.0, 0.0, 1e-17);
            p.internal_energy[i] = 0.3 / x;
            p.acceleration[i] = Vector::<3>::new(1e9, x, -f64::MIN_POSITIVE);
        }
        p.id = vec![40, 3, 17, 4_000_000_000, 0];
        p
    }

    /// A migration record round-trips every field of every particle bit for bit.
    #[test]
    fn records_carry_every_field_exactly() {
        let mut src = sample();
        let w = record_width::<3>();
        // x, X0, v, a (4 × 3), m, ρ (2), σ, strain (12), e, dx, h, body, id (5).
        assert_eq!(w, 31);
        let mut buf = Vec::new();
        for i in (0..5).rev() {
            particle_fields(&mut src, &mut Put { index: i, out: &mut buf });
        }
        assert_eq!(buf.len(), 5 * w);
        let mut dst = Particles::<3>::default();
        let mut get = Get { index: 0, buf: &buf, push: true };
        for k in 0..5 {
            get.index = k;
            particle_fields(&mut dst, &mut get);
        }
        assert!(get.buf.is_empty());
        for k in 0..5 {
            let i = 4 - k;
            assert_eq!(dst.id[k], src.id[i]);
            assert_eq!(dst.body[k], src.body[i]);
            assert_eq!(dst.position[k], src.position[i]);
            assert_eq!(dst.initial_position[k], src.initial_position[i]);
            assert_eq!(dst.velocity[k], src.velocity[i]);
            assert_eq!(dst.acceleration[k].map(f64::to_bits), src.acceleration[i].map(f64::to_bits));
            assert_eq!(dst.mass[k], src.mass[i]);
            assert_eq!(dst.density[k], src.density[i]);
            assert_eq!(dst.stress[k], src.stress[i]);
            assert_eq!(dst.strain[k], src.strain[i]);
            assert_eq!(dst.internal_energy[k], src.internal_energy[i]);
            assert_eq!(dst.spacing[k], src.spacing[i]);
            assert_eq!(dst.support[k], src.support[i]);
        }
    }

    /// The halo lists overwrite only their fields.
    #[test]
    fn halo_lists_move_only_what_the_passes_read() {
        let mut src = sample();
        let mut dst = sample();
        for i in 0..5 {
            dst.position[i] = Vector::<3>::zeros();
            dst.velocity[i] = Vector::<3>::zeros();
            dst.mass[i] = -1.0;
        }
        let mut buf = Vec::new();
        kinematics(&mut src, &mut Put { index: 2, out: &mut buf });
        assert_eq!(buf.len(), 6);
        kinematics(&mut dst, &mut Get { index: 2, buf: &buf, push: false });
        assert_eq!(dst.position[2], src.position[2]);
        assert_eq!(dst.velocity[2], src.velocity[2]);
        assert_eq!(dst.mass[2], -1.0);
        assert_eq!(dst.position[1], Vector::<3>::zeros());
        let mut f = StepFields::<3>::default();
        f.resize(&src.mass, true);
        f.momentum_factor[1] = Matrix::<3>::from_fn(|a, b| (a * 3 + b) as f64);
        let mut w = Width::default();
        stress_state(&mut src, &mut f, &mut w);
        // ρ, σ, X (9), w, R (9).
        assert_eq!(w.0, 1 + 6 + 9 + 1 + 9);
        let mut buf = Vec::new();
        stress_state(&mut src, &mut f, &mut Put { index: 1, out: &mut buf });
        let mut g = StepFields::<3>::default();
        g.resize(&dst.mass, true);
        stress_state(&mut dst, &mut g, &mut Get { index: 1, buf: &buf, push: false });
        assert_eq!(g.momentum_factor[1], f.momentum_factor[1]);
        assert_eq!(dst.stress[1], src.stress[1]);
    }

    /// The total-Lagrangian list: F (9 values in 3D) and α E_t where the run keeps them, nothing
    /// for an empty field; the values arrive bit for bit.
    #[test]
    fn the_reference_state_carries_only_the_kept_fields() {
        let width = |f: &mut Vec<Matrix<3>>, e: &mut Vec<f64>| {
            let mut w = Width::default();
            reference_state(f, e, &mut w);
            w.0
        };
        let mut f: Vec<Matrix<3>> = (0..3).map(|k| Matrix::<3>::from_fn(|a, b| 1.0 / (1.0 + (k * 9 + a * 3 + b) as f64))).collect();
        let mut e = vec![7.1e9, 6.86e10, 1e-300];
        assert_eq!(width(&mut Vec::new(), &mut Vec::new()), 0, "an updated-Lagrangian run sends nothing");
        assert_eq!(width(&mut f, &mut Vec::new()), 9);
        assert_eq!(width(&mut f, &mut e), 10);
        let mut buf = Vec::new();
        reference_state(&mut f, &mut e, &mut Put { index: 2, out: &mut buf });
        let (mut g, mut d) = (vec![Matrix::<3>::zeros(); 3], vec![0.0; 3]);
        let mut get = Get { index: 0, buf: &buf, push: false };
        reference_state(&mut g, &mut d, &mut get);
        assert!(get.buf.is_empty());
        assert_eq!(g[0].map(f64::to_bits), f[2].map(f64::to_bits));
        assert_eq!(d[0].to_bits(), e[2].to_bits());
        assert_eq!(g[1], Matrix::<3>::zeros(), "only the entry read into changes");
    }
}
