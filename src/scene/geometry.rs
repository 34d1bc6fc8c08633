//! TEMPORARY (replaced by the scene module's geometry): box fill only.
use super::{Region, Shape};
pub fn fill(shape: &Shape, spacing: f64, dim: usize) -> Vec<[f64; 3]> {
    let Shape::Box { min, max } = shape else { panic!("temporary geometry: box only") };
    let n: Vec<usize> = (0..3).map(|k| if k < dim { ((max[k] - min[k]) / spacing).round() as usize } else { 1 }).collect();
    let mut out = Vec::new();
    for k in 0..n[2] { for j in 0..n[1] { for i in 0..n[0] {
        let mut p = [min[0] + (i as f64 + 0.5) * spacing, min[1] + (j as f64 + 0.5) * spacing, 0.0];
        if dim == 3 { p[2] = min[2] + (k as f64 + 0.5) * spacing; }
        out.push(p);
    }}}
    out
}
pub fn select(points: &[[f64; 3]], region: &Region, dim: usize) -> Vec<usize> {
    (0..points.len()).filter(|&i| region.contains(&points[i], dim)).collect()
}
