//! The colour map (value → colour) and the colour bar drawn beside each picture.
//!
//! The map runs blue → cyan → pale yellow → orange → red: brightness rises to the middle and
//! the hue alone tells low from high, and it holds no black, which `--plastic-black` reserves for
//! plastic particles.

use super::canvas::{Canvas, Rgb, TextSize, BLACK};
use super::field::Unit;

/// Colour stops at 0, ¼, ½, ¾, 1.
const STOPS: [Rgb; 5] = [[0.20, 0.32, 0.78], [0.27, 0.66, 0.86], [0.93, 0.92, 0.68], [0.96, 0.58, 0.24], [0.76, 0.09, 0.13]];

/// Colour of `value` on the range [lo, hi] (clamped; a NaN is grey).
pub fn colour(value: f64, lo: f64, hi: f64) -> Rgb {
    if value.is_nan() {
        return [0.6, 0.6, 0.6];
    }
    let t = if hi > lo { ((value - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.5 };
    let x = t * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = (x - k as f64) as f32;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])]
}

/// A number for a label: fixed-point for magnitudes in [0.01, 10⁴), else scientific.
pub fn format_number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let digits = if a >= 100.0 {
            1
        } else if a >= 1.0 {
            2
        } else {
            3
        };
        format!("{v:.digits$}")
    } else {
        format!("{v:.2e}")
    }
}

/// The colour bar's heading: `name [unit]`.
pub fn heading(name: &str, unit: &Unit) -> String {
    if unit.unit.is_empty() {
        name.to_owned()
    } else {
        format!("{name} [{}]", unit.unit)
    }
}

/// Draws a vertical colour bar in the box (x, y, width, height) with `name [unit]` above it,
/// `hi` at the top and `lo` at the bottom (both in SI; shown divided by `unit.scale`).
pub fn draw_bar(canvas: &mut Canvas, (x, y, w, h): (f64, f64, f64, f64), name: &str, unit: &Unit, lo: f64, hi: f64) {
    let label = heading(name, unit);
    // A long heading is moved left rather than cut off at the picture's edge.
    let lw = Canvas::text_width(&label, TextSize::Medium, true) as f64;
    canvas.text(x.min(canvas.width as f64 - 6.0 - lw).max(0.0), y, &label, TextSize::Medium, true, BLACK);
    let bar_top = y + TextSize::Medium.height() as f64 + 8.0;
    let bar_h = (h - (bar_top - y)).max(10.0);
    let bar_w = (0.3 * w).clamp(12.0, 28.0);
    let rows = bar_h.round() as usize;
    for r in 0..rows {
        let t = 1.0 - (r as f64 + 0.5) / rows as f64;
        canvas.fill_rect(x, bar_top + r as f64, x + bar_w, bar_top + r as f64 + 1.0, colour(lo + t * (hi - lo), lo, hi));
    }
    for (a, b) in [((x, bar_top), (x + bar_w, bar_top)), ((x, bar_top + bar_h), (x + bar_w, bar_top + bar_h))] {
        canvas.line(a.0, a.1, b.0, b.1, 1.0, BLACK);
    }
    canvas.line(x, bar_top, x, bar_top + bar_h, 1.0, BLACK);
    canvas.line(x + bar_w, bar_top, x + bar_w, bar_top + bar_h, 1.0, BLACK);
    // Five labelled ticks: the ends are the range's min and max.
    let th = TextSize::Small.height() as f64;
    for k in 0..=4 {
        let t = k as f64 / 4.0;
        let ty = bar_top + (1.0 - t) * bar_h;
        canvas.line(x + bar_w, ty, x + bar_w + 5.0, ty, 1.0, BLACK);
        let v = (lo + t * (hi - lo)) / unit.scale;
        canvas.text(x + bar_w + 8.0, ty - 0.5 * th, &format_number(v), TextSize::Small, k == 0 || k == 4, BLACK);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_of_the_map_and_labels() {
        assert_eq!(colour(-5.0, 0.0, 1.0), STOPS[0]);
        assert_eq!(colour(7.0, 0.0, 1.0), STOPS[4]);
        assert_eq!(colour(0.5, 0.0, 1.0), STOPS[2]);
        assert_eq!(format_number(123.456), "123.5");
        assert_eq!(format_number(0.25), "0.250");
        assert_eq!(format_number(1.5e-5), "1.50e-5");
    }
}
