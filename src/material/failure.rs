//! Ductile failure by a critical equivalent plastic strain (docs/theory.md §26).
//!
//! A von Mises particle whose ε̄p reaches the material's failure strain ε̄f fails for good: it
//! keeps its mass and position in the SPH sums, but from then on it carries only a pressure, in
//! compression only. At failure the deviator and any tension are dropped (26.1); afterwards the
//! pressure moves with the volumetric strain, Δp = −K tr Δε, cut at zero (26.2), and the
//! particle keeps the density it had when it failed (26.3). It transmits no shear and no
//! tension, so material around it can separate (perforation, cracks), while a failed zone that is
//! squeezed still pushes back instead of letting bodies pass through each other.

use super::Elastic;
use crate::math::SymTensor;

/// The compression-only part of a stress, σ = −max(p, 0) I with p = −tr σ / 3 (26.1) (Pa).
#[inline]
pub fn compression_only(stress: &SymTensor) -> SymTensor {
    let pressure = -stress.trace() / 3.0;
    SymTensor::IDENTITY * (-pressure).min(0.0)
}

/// The update of a failed particle's stress by the strain increment `de` (tensor components):
/// the pressure of (26.2), Δp = −K tr Δε, cut at zero in tension as in (26.1).
#[inline]
pub fn failed_update(elastic: &Elastic, stress: &mut SymTensor, de: &SymTensor) {
    let pressure = -stress.trace() / 3.0 - elastic.bulk_modulus() * de.trace();
    *stress = SymTensor::IDENTITY * (-pressure).min(0.0);
}

#[cfg(test)]
mod tests {
    use crate::material::{Elastic, Hardening, PlasticIntegrator, PlasticPoint, VonMises};
    use crate::math::SymTensor;

    fn aluminium(integrator: PlasticIntegrator) -> VonMises {
        VonMises {
            elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
            yield_stress: 100e6,
            hardening: Hardening::Perfect,
            integrator,
            failure_strain: 0.01,
        }
    }

    /// A point sheared past ε̄f under a superposed pressure keeps exactly that pressure and no
    /// shear (26.1); then it follows Δp = −K tr Δε in compression (26.2), carries nothing in
    /// tension, restarts from zero when squeezed again, and never yields again.
    #[test]
    fn failed_point_carries_compression_only() {
        for integrator in [PlasticIntegrator::DpMatrix, PlasticIntegrator::RadialReturn] {
            let m = aluminium(integrator);
            let k = m.elastic.bulk_modulus();
            let mut stress = SymTensor::IDENTITY * -50e6; // p = 50 MPa
            let mut point = PlasticPoint::default();
            let shear = SymTensor::new(0.0, 0.0, 0.0, 0.0, 0.0, 1e-4);
            let mut steps = 0;
            while !point.failed {
                m.update(&mut stress, &shear, &mut point);
                steps += 1;
                assert!(steps < 1000, "{integrator:?}: never failed, ε̄p = {}", point.plastic_strain_eq);
            }
            assert!(point.plastic_strain_eq >= 0.01 && point.plastic_strain_eq < 0.01 + 2e-4);
            // Pure shear changes no pressure: σ = −50 MPa I, to round-off.
            let expected = SymTensor::IDENTITY * -50e6;
            assert!((stress - expected).norm() < 1e-6 * 50e6, "{integrator:?}: {stress:?}");
            let before = point.plastic_strain_eq;
            m.update(&mut stress, &(shear * 100.0), &mut point);
            assert!((stress - expected).norm() < 1e-6 * 50e6 && !point.yielding);
            assert_eq!(point.plastic_strain_eq, before);
            // Volumetric compression tr Δε = −3e-4: Δp = 3e-4 K.
            m.update(&mut stress, &(SymTensor::IDENTITY * -1e-4), &mut point);
            let p = 50e6 + 3e-4 * k;
            assert!((stress - SymTensor::IDENTITY * -p).norm() < 1e-9 * p);
            // Tension beyond p = 0: no stress at all; squeezed again, the pressure starts from 0.
            m.update(&mut stress, &(SymTensor::IDENTITY * 1e-2), &mut point);
            assert_eq!(stress, SymTensor::IDENTITY * 0.0);
            m.update(&mut stress, &(SymTensor::IDENTITY * -1e-5), &mut point);
            assert!((stress - SymTensor::IDENTITY * (-3e-5 * k)).norm() < 1e-9 * k);
            assert_eq!(point.plastic_strain_eq, before);
        }
    }

    /// Tension at failure is dropped, compression kept: the two halves of (26.1).
    #[test]
    fn compression_only_drops_tension_and_shear() {
        let s = SymTensor::new(-30e6, -60e6, -90e6, 5e6, -7e6, 11e6);
        assert!((super::compression_only(&s) - SymTensor::IDENTITY * -60e6).norm() < 1e-6);
        let t = SymTensor::new(30e6, 60e6, -60e6, 5e6, -7e6, 11e6);
        assert_eq!(super::compression_only(&t), SymTensor::IDENTITY * 0.0);
    }
}
