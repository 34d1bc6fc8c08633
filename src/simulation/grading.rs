//! The graded support radii of set-up (docs/theory.md (27.8)): a particle of a refined zone
//! near a coarser lattice of its body takes h rising linearly from its own κ dx to the coarse
//! lattice's κ dx_c at the interface, over one coarse support radius, so that h has no jump
//! there (the jump is what makes a uniform stress push on the interface particles, (27.7)).
//! The lattice spacing dx, and with it the mass, contact distance and surface area, is
//! unchanged. Only the particles' own positions and spacings are read, so the result does not
//! depend on their order.

use crate::math::Vector;
use crate::particles::Particles;
use crate::scene::SymmetryPlane;
use std::collections::HashMap;
use std::ops::Range;

/// h_I = max(κ dx_I, max_J h_c,J − (h_c,J − κ dx_I) d_IJ / h_c,J) over the particles J of the
/// same body on a coarser lattice (dx_J > dx_I) and their images in the symmetry `planes`, with
/// h_c,J = κ dx_J and d_IJ = |x_I − x_J| − ½ dx_J the distance from I to the face of J's cell
/// (the interface, for the nearest J across it), taken while d_IJ < h_c,J. Writes
/// `particles.support[range]`, which must hold κ dx already.
pub(crate) fn grade<const D: usize>(particles: &mut Particles<D>, range: Range<usize>, ratio: f64, planes: &[SymmetryPlane]) {
    let finest = particles.spacing[range.clone()].iter().copied().fold(f64::INFINITY, f64::min);
    // The coarse particles (every spacing above the finest), mirrored images included.
    let mut coarse: Vec<(Vector<D>, f64)> = Vec::new();
    for i in range.clone() {
        let (x, dx) = (particles.position[i], particles.spacing[i]);
        if dx > finest {
            coarse.push((x, dx));
            for plane in planes {
                let mut image = x;
                image[plane.axis] = 2.0 * plane.position - x[plane.axis];
                coarse.push((image, dx));
            }
        }
    }
    if coarse.is_empty() {
        return;
    }
    // Cells of the largest reach h_c + ½ dx_c: every J that can raise h_I is in I's 3^D block.
    let cell = coarse.iter().map(|&(_, dx)| (ratio + 0.5) * dx).fold(0.0, f64::max);
    let key = |x: &Vector<D>| -> [i64; 3] { std::array::from_fn(|a| if a < D { (x[a] / cell).floor() as i64 } else { 0 }) };
    let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (k, (x, _)) in coarse.iter().enumerate() {
        cells.entry(key(x)).or_default().push(k);
    }
    for i in range {
        let (x, dx) = (particles.position[i], particles.spacing[i]);
        let own = ratio * dx;
        let mut h = particles.support[i];
        let c = key(&x);
        let reach = if D == 3 { 1 } else { 0 };
        for a in -1..=1i64 {
            for b in -1..=1i64 {
                for e in -reach..=reach {
                    let Some(list) = cells.get(&[c[0] + a, c[1] + b, c[2] + e]) else { continue };
                    for &k in list {
                        let (xj, dxj) = coarse[k];
                        if dxj <= dx {
                            continue;
                        }
                        let hc = ratio * dxj;
                        let d = ((x - xj).norm() - 0.5 * dxj).max(0.0);
                        if d < hc {
                            h = h.max(hc - (hc - own) * (d / hc));
                        }
                    }
                }
            }
        }
        particles.support[i] = h;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D row (in 2D) of coarse cells x < 0 at dx_c = 2 and fine cells x > 0 at dx_f = 1:
    /// h of a fine particle at x is κ dx_c − (κ dx_c − κ dx_f) x / (κ dx_c) while x < κ dx_c.
    #[test]
    fn a_2_to_1_interface_gives_a_linear_ramp_over_one_coarse_radius() {
        let q = 2.4;
        let mut p = Particles::<2>::default();
        for k in 0..10 {
            let x = -1.0 - 2.0 * k as f64;
            p.push(Vector::<2>::new(x, 0.0), Vector::<2>::zeros(), 4.0, 1.0, 2.0, q * 2.0, 0);
        }
        for k in 0..20 {
            let x = 0.5 + k as f64;
            p.push(Vector::<2>::new(x, 0.0), Vector::<2>::zeros(), 1.0, 1.0, 1.0, q, 0);
        }
        let n = p.len();
        grade(&mut p, 0..n, q, &[]);
        for i in 0..n {
            let x = p.position[i][0];
            let expect = if x < 0.0 { q * 2.0 } else { (q * 2.0 - (q * 2.0 - q) * x / (q * 2.0)).max(q) };
            assert!((p.support[i] - expect).abs() <= 1e-14 * expect, "x = {x}: h {} vs {expect}", p.support[i]);
        }
        // The first fine particle, ½ dx_f from the interface: h = 4.8 − 2.4·0.5/4.8 = 4.55.
        assert!((p.support[10] - 4.55).abs() < 1e-12);
    }
}
