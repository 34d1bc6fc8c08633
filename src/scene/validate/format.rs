//! How values are written in validation messages: numbers as a user writes them, computed
//! coordinates without round-off noise, lists of names.

/// A number as a user writes it: plain in [1e-3, 1e6), else in exponent form.
pub(crate) fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

pub(super) fn vec_str(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| num(x)).collect();
    format!("[{}]", parts.join(", "))
}

/// A computed number (a lattice coordinate, a distance) to 7 significant digits, so round-off
/// does not show (0.006500000000000001 → 0.0065).
pub(super) fn short(x: f64) -> String {
    if !x.is_finite() {
        return num(x);
    }
    num(format!("{x:.6e}").parse().unwrap_or(x))
}

pub(super) fn point_str(p: &[f64; 3], dim: usize) -> String {
    let parts: Vec<String> = p[..dim].iter().map(|&x| short(x)).collect();
    format!("[{}]", parts.join(", "))
}

/// Names listed in a message: the first [`LISTED_NAMES`] of them, then how many more.
pub(super) fn quoted_list(names: &[&str]) -> String {
    let mut out = names.iter().take(LISTED_NAMES).map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ");
    if names.len() > LISTED_NAMES {
        out.push_str(&format!(", … ({} more)", names.len() - LISTED_NAMES));
    }
    out
}

/// How many names a message lists (a scene may have 50 000 bodies).
const LISTED_NAMES: usize = 20;
