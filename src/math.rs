//! Tensor helpers shared by every stage: the symmetric 3×3 tensor in Voigt storage
//! (used for stress and strain in 2D and 3D alike, because plane strain needs σzz),
//! and the embedding of D-dimensional vectors and matrices into 3D.
//!
//! Voigt order follows docs/theory.md §1: (xx, yy, zz, yz, zx, xy). Components are stored as
//! *tensor* components (not engineering shear); [`SymTensor::ddot`] is the full double contraction
//! σ:ε = Σ_ij σ_ij ε_ij.

use nalgebra::{Matrix3, SMatrix, SVector};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Position / velocity / acceleration vector in D dimensions (m, m/s, m/s²).
pub type Vector<const D: usize> = SVector<f64, D>;
/// D×D matrix (velocity gradients, correction matrices).
pub type Matrix<const D: usize> = SMatrix<f64, D, D>;

/// Symmetric 3×3 tensor, Voigt order (xx, yy, zz, yz, zx, xy), tensor (not engineering) shears.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SymTensor(pub [f64; 6]);

impl SymTensor {
    pub const ZERO: SymTensor = SymTensor([0.0; 6]);
    pub const IDENTITY: SymTensor = SymTensor([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);

    pub fn new(xx: f64, yy: f64, zz: f64, yz: f64, zx: f64, xy: f64) -> Self {
        SymTensor([xx, yy, zz, yz, zx, xy])
    }

    /// Symmetric part of a 3×3 matrix, ½(A + Aᵀ).
    pub fn sym_part(a: &Matrix3<f64>) -> Self {
        SymTensor([
            a[(0, 0)],
            a[(1, 1)],
            a[(2, 2)],
            0.5 * (a[(1, 2)] + a[(2, 1)]),
            0.5 * (a[(2, 0)] + a[(0, 2)]),
            0.5 * (a[(0, 1)] + a[(1, 0)]),
        ])
    }

    pub fn to_matrix3(&self) -> Matrix3<f64> {
        let [xx, yy, zz, yz, zx, xy] = self.0;
        Matrix3::new(xx, xy, zx, xy, yy, yz, zx, yz, zz)
    }

    /// Component (i, j) with i, j ∈ {0, 1, 2}.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        const IDX: [[usize; 3]; 3] = [[0, 5, 4], [5, 1, 3], [4, 3, 2]];
        self.0[IDX[i][j]]
    }

    #[inline]
    pub fn trace(&self) -> f64 {
        self.0[0] + self.0[1] + self.0[2]
    }

    /// Mean stress p = tr/3 (positive in tension).
    #[inline]
    pub fn mean(&self) -> f64 {
        self.trace() / 3.0
    }

    /// Deviatoric part s = σ − (tr σ / 3) I.
    #[inline]
    pub fn deviator(&self) -> Self {
        let m = self.mean();
        let s = self.0;
        SymTensor([s[0] - m, s[1] - m, s[2] - m, s[3], s[4], s[5]])
    }

    /// Full double contraction A:B = Σ_ij A_ij B_ij.
    #[inline]
    pub fn ddot(&self, other: &SymTensor) -> f64 {
        let a = self.0;
        let b = other.0;
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
    }

    /// Frobenius norm sqrt(A:A).
    #[inline]
    pub fn norm(&self) -> f64 {
        self.ddot(self).sqrt()
    }

    /// Von Mises equivalent σ̄ = sqrt(3/2 s:s) (docs/theory.md (10.2)).
    #[inline]
    pub fn von_mises(&self) -> f64 {
        let s = self.deviator();
        (1.5 * s.ddot(&s)).sqrt()
    }

    /// Jaumann co-rotational term ω·σ − σ·ω for a spin tensor ω (skew 3×3).
    #[inline]
    pub fn jaumann_spin_term(&self, spin: &Matrix3<f64>) -> Self {
        let s = self.to_matrix3();
        let w = spin * s - s * spin;
        SymTensor::sym_part(&w)
    }

    /// Q σ Qᵀ for a rotation (or reflection) Q.
    pub fn rotated(&self, q: &Matrix3<f64>) -> Self {
        SymTensor::sym_part(&(q * self.to_matrix3() * q.transpose()))
    }

    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

impl Add for SymTensor {
    type Output = SymTensor;
    #[inline]
    fn add(self, o: SymTensor) -> SymTensor {
        let mut r = self.0;
        for k in 0..6 {
            r[k] += o.0[k];
        }
        SymTensor(r)
    }
}
impl Sub for SymTensor {
    type Output = SymTensor;
    #[inline]
    fn sub(self, o: SymTensor) -> SymTensor {
        let mut r = self.0;
        for k in 0..6 {
            r[k] -= o.0[k];
        }
        SymTensor(r)
    }
}
impl AddAssign for SymTensor {
    #[inline]
    fn add_assign(&mut self, o: SymTensor) {
        for k in 0..6 {
            self.0[k] += o.0[k];
        }
    }
}
impl SubAssign for SymTensor {
    #[inline]
    fn sub_assign(&mut self, o: SymTensor) {
        for k in 0..6 {
            self.0[k] -= o.0[k];
        }
    }
}
impl Mul<f64> for SymTensor {
    type Output = SymTensor;
    #[inline]
    fn mul(self, a: f64) -> SymTensor {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v *= a;
        }
        SymTensor(r)
    }
}
impl Neg for SymTensor {
    type Output = SymTensor;
    #[inline]
    fn neg(self) -> SymTensor {
        self * -1.0
    }
}

/// The rotation of one step of spin ω (skew, 1/s) over Δt by the Cayley transform
/// Q = (I − ½ωΔt)⁻¹ (I + ½ωΔt) (Hughes & Winget 1980; docs/theory.md (8.3)): exactly orthogonal,
/// so the Jaumann update σ ← Q σ Qᵀ keeps the stress invariants to round-off at any step, and it
/// agrees with σ̇ = ωσ − σω to second order in ωΔt.
#[inline]
pub fn cayley_rotation(spin: &Matrix3<f64>, dt: f64) -> Matrix3<f64> {
    // In closed form: with W = ½ωΔt (skew, axial vector w, so W² = w wᵀ − |w|² I and W w = 0),
    // (I − W)⁻¹ = (I + W + w wᵀ)/(1 + |w|²) and Q = I + 2 (W + W²)/(1 + |w|²) — no inverse
    // (I − W is invertible for every real skew W: its eigenvalues are 1 ± i|w|).
    let half = spin * (0.5 * dt);
    let w = [half[(2, 1)], half[(0, 2)], half[(1, 0)]];
    let w2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let k = 2.0 / (1.0 + w2);
    Matrix3::from_fn(|i, j| {
        let sq = w[i] * w[j] - if i == j { w2 } else { 0.0 };
        let skew = if i == j { 0.0 } else { half[(i, j)] };
        let id = if i == j { 1.0 } else { 0.0 };
        id + k * (skew + sq)
    })
}

/// Embed a D×D matrix in the top-left block of a 3×3 matrix (zeros elsewhere).
#[inline]
pub fn embed_matrix<const D: usize>(m: &Matrix<D>) -> Matrix3<f64> {
    let mut r = Matrix3::zeros();
    for i in 0..D {
        for j in 0..D {
            r[(i, j)] = m[(i, j)];
        }
    }
    r
}

/// The D×D in-plane block σ_ij (i, j < D) of a symmetric tensor.
#[inline]
pub fn in_plane<const D: usize>(s: &SymTensor) -> Matrix<D> {
    let mut r = Matrix::<D>::zeros();
    for i in 0..D {
        for j in 0..D {
            r[(i, j)] = s.get(i, j);
        }
    }
    r
}

/// Inverse of a D×D matrix with its relative determinant det(M/max|M_ij|), through the 3×3
/// padded with the identity (nalgebra's generic inverse needs bounds a const generic can't
/// carry); `None` if singular.
#[inline]
pub fn inverse_with_relative_det<const D: usize>(m: &Matrix<D>) -> Option<(Matrix<D>, f64)> {
    let scale = m.abs().max();
    if !(scale > 0.0) {
        return None;
    }
    let mut m3 = Matrix3::identity();
    for i in 0..D {
        for j in 0..D {
            m3[(i, j)] = m[(i, j)] / scale;
        }
    }
    let det = m3.determinant();
    let inv = m3.try_inverse()?;
    Some((Matrix::<D>::from_fn(|i, j| inv[(i, j)] / scale), det))
}

/// Inverse and determinant of a D×D matrix by cofactors (one division); `None` if singular
/// (determinant zero or not finite).
#[inline]
pub fn inverse_and_det<const D: usize>(m: &Matrix<D>) -> Option<(Matrix<D>, f64)> {
    match D {
        2 => {
            let (a, b, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
            let det = a * d - b * c;
            if det == 0.0 || !det.is_finite() {
                return None;
            }
            let k = 1.0 / det;
            let v = [[d * k, -b * k], [-c * k, a * k]];
            Some((Matrix::<D>::from_fn(|i, j| v[i][j]), det))
        }
        3 => {
            let e = |i: usize, j: usize| m[(i, j)];
            // Cofactors C_ij; the inverse is Cᵀ / det.
            let c00 = e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1);
            let c01 = e(1, 2) * e(2, 0) - e(1, 0) * e(2, 2);
            let c02 = e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0);
            let det = e(0, 0) * c00 + e(0, 1) * c01 + e(0, 2) * c02;
            if det == 0.0 || !det.is_finite() {
                return None;
            }
            let k = 1.0 / det;
            let c10 = e(0, 2) * e(2, 1) - e(0, 1) * e(2, 2);
            let c11 = e(0, 0) * e(2, 2) - e(0, 2) * e(2, 0);
            let c12 = e(0, 1) * e(2, 0) - e(0, 0) * e(2, 1);
            let c20 = e(0, 1) * e(1, 2) - e(0, 2) * e(1, 1);
            let c21 = e(0, 2) * e(1, 0) - e(0, 0) * e(1, 2);
            let c22 = e(0, 0) * e(1, 1) - e(0, 1) * e(1, 0);
            let v = [[c00 * k, c10 * k, c20 * k], [c01 * k, c11 * k, c21 * k], [c02 * k, c12 * k, c22 * k]];
            Some((Matrix::<D>::from_fn(|i, j| v[i][j]), det))
        }
        _ => inverse_and_det_padded(m),
    }
}

/// [`inverse_and_det`] through the 3×3 padded with the identity (D = 1).
fn inverse_and_det_padded<const D: usize>(m: &Matrix<D>) -> Option<(Matrix<D>, f64)> {
    let mut m3 = Matrix3::identity();
    for i in 0..D {
        for j in 0..D {
            m3[(i, j)] = m[(i, j)];
        }
    }
    let det = m3.determinant();
    let inv = m3.try_inverse()?;
    Some((Matrix::<D>::from_fn(|i, j| inv[(i, j)]), det))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cofactor_inverse_is_the_inverse() {
        let m3: Matrix<3> = Matrix::<3>::new(1.3, -0.2, 0.4, 0.1, 0.9, -0.3, -0.5, 0.25, 1.1);
        let (inv, det) = inverse_and_det(&m3).unwrap();
        assert!((inv * m3 - Matrix::<3>::identity()).abs().max() < 1e-15);
        assert!((det - m3.determinant()).abs() < 1e-15);
        let m2: Matrix<2> = Matrix::<2>::new(0.7, 0.2, -0.4, 1.5);
        let (inv, det) = inverse_and_det(&m2).unwrap();
        assert!((inv * m2 - Matrix::<2>::identity()).abs().max() < 1e-15);
        assert!((det - m2.determinant()).abs() < 1e-15);
        assert!(inverse_and_det(&Matrix::<3>::zeros()).is_none());
        assert!(inverse_and_det(&Matrix::<2>::repeat(f64::NAN)).is_none());
    }

    #[test]
    fn cayley_closed_form_equals_the_inverse_form() {
        let l: Matrix3<f64> = Matrix3::new(0.3, -1.7, 2.2, 0.9, -0.4, 1.1, -2.5, 0.6, 0.8);
        let spin: Matrix3<f64> = (l - l.transpose()) * 0.5;
        for dt in [1e-3, 0.1, 1.0] {
            let half: Matrix3<f64> = spin * (0.5 * dt);
            let i = Matrix3::<f64>::identity();
            let reference: Matrix3<f64> = (i - half).try_inverse().unwrap() * (i + half);
            let q = cayley_rotation(&spin, dt);
            assert!((q - reference).abs().max() < 1e-15, "dt = {dt}");
            assert!((q * q.transpose() - i).abs().max() < 1e-15);
        }
    }

    #[test]
    fn von_mises_uniaxial_equals_axial_stress() {
        let s = SymTensor::new(-3.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert!((s.von_mises() - 3.0).abs() < 1e-14);
    }

    #[test]
    fn von_mises_pure_shear_is_sqrt3_tau() {
        let s = SymTensor::new(0.0, 0.0, 0.0, 0.0, 0.0, 2.0);
        assert!((s.von_mises() - 2.0 * 3f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn matrix_roundtrip_and_get() {
        let s = SymTensor::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        let m = s.to_matrix3();
        assert_eq!(SymTensor::sym_part(&m), s);
        assert_eq!(s.get(0, 1), 6.0);
        assert_eq!(s.get(2, 0), 5.0);
        assert_eq!(s.get(1, 2), 4.0);
        assert!((s.ddot(&s) - m.component_mul(&m).sum()).abs() < 1e-12);
    }
}
