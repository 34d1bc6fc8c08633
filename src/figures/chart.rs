//! Line charts (Fig. 7's stress–strain, the perforation's force–displacement), drawn with the
//! render module's raster (lines and bitmap text): no plotting crate and no font files.

use super::StressStrainPoint;
use crate::error::Result;
use crate::render::canvas::{Canvas, Rgb, TextSize, BLACK, WHITE};
use crate::render::colour::format_number;
use crate::render::Size;
use std::path::Path;

const GRID: Rgb = [0.88, 0.88, 0.88];
pub(super) const RED: Rgb = [0.80, 0.15, 0.12];
pub(super) const GREY: Rgb = [0.45, 0.45, 0.45];
pub(super) const BLUE: Rgb = [0.15, 0.35, 0.75];
pub(super) const ORANGE: Rgb = [0.90, 0.50, 0.10];

/// A round tick step giving about `n` intervals over [0, hi].
fn tick_step(hi: f64, n: f64) -> f64 {
    let raw = hi / n;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).find(|&s| s >= raw).unwrap_or(10.0 * mag)
}

/// `text` broken at spaces into lines at most `max_width` px wide at `size` (a single word wider
/// than that stays whole on its own line).
fn wrap_words(text: &str, max_width: usize, size: TextSize, bold: bool) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split_whitespace() {
        let candidate = if current.is_empty() { word.to_string() } else { format!("{current} {word}") };
        if current.is_empty() || Canvas::text_width(&candidate, size, bold) <= max_width {
            current = candidate;
        } else {
            lines.push(std::mem::replace(&mut current, word.to_string()));
        }
    }
    if !current.is_empty() || lines.is_empty() {
        lines.push(current);
    }
    lines
}

/// One line of a [`LineChart`].
pub struct Line<'a> {
    pub label: &'a str,
    pub points: Vec<(f64, f64)>,
    pub colour: Rgb,
    pub dashed: bool,
    /// A disc at every point (the output times of a run).
    pub markers: bool,
}

/// A line chart with axes from zero, round ticks, a legend at the lower right.
pub struct LineChart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub lines: Vec<Line<'a>>,
}

/// Von Mises stress (MPa) against the equivalent strain, and the material law (dashed). (−σzz and
/// −εzz are in the CSV only: once B flows sideways under the punch they no longer follow a law.)
pub fn stress_strain_chart(path: &Path, points: &[StressStrainPoint], law: Option<&[(f64, f64)]>, title: &str, size: Size) -> Result<()> {
    let mut lines = Vec::new();
    if let Some(law) = law.filter(|l| !l.is_empty()) {
        let points = law.iter().map(|&(e, s)| (e, s / 1e6)).collect();
        lines.push(Line { label: "material law, proportional loading", points, colour: GREY, dashed: true, markers: false });
    }
    let eq = points.iter().map(|p| (p.strain_eq, p.von_mises / 1e6)).collect();
    lines.push(Line { label: "von Mises against equivalent strain", points: eq, colour: RED, dashed: false, markers: true });
    let chart =
        LineChart { title, x_label: "equivalent strain [-] (of the accumulated strain, integral of D dt)", y_label: "stress [MPa]", lines };
    line_chart(path, &chart, size)
}

/// Draws `chart` as a PNG of `size`.
pub fn line_chart(path: &Path, chart: &LineChart<'_>, size: Size) -> Result<()> {
    let mut c = Canvas::new(size.width, size.height, WHITE);
    let (w, h) = (size.width as f64, size.height as f64);
    // The title, broken at spaces into lines that fit the image (a long title must not run off
    // its right edge); the plot starts below its last line.
    let title_lines = wrap_words(chart.title, (w - 20.0).max(1.0) as usize, TextSize::Large, true);
    let title_step = TextSize::Large.height() as f64 + 4.0;
    let extra = title_step * (title_lines.len().max(1) - 1) as f64;
    let (left, right, top, bottom) = (90.0, w - 30.0, 70.0 + extra, h - 70.0);
    let all = chart.lines.iter().flat_map(|l| l.points.iter());
    let x_hi = all.clone().map(|p| p.0).filter(|v| v.is_finite()).fold(0.0, f64::max).max(1e-9);
    let y_hi = all.map(|p| p.1).filter(|v| v.is_finite()).fold(0.0, f64::max).max(1e-9);
    let (xs, ys) = (tick_step(x_hi, 6.0), tick_step(y_hi, 6.0));
    let (x_max, y_max) = ((x_hi / xs).ceil() * xs, (y_hi / ys).ceil() * ys);
    let px = |x: f64| left + (x / x_max) * (right - left);
    let py = |y: f64| bottom - (y / y_max) * (bottom - top);
    let th = TextSize::Small.height() as f64;
    let mut k = 0.0;
    while k * xs <= x_max * (1.0 + 1e-9) {
        let x = px(k * xs);
        c.line(x, top, x, bottom, 1.0, GRID);
        let label = format_number(k * xs);
        c.text(x - 0.5 * Canvas::text_width(&label, TextSize::Small, false) as f64, bottom + 6.0, &label, TextSize::Small, false, BLACK);
        k += 1.0;
    }
    k = 0.0;
    while k * ys <= y_max * (1.0 + 1e-9) {
        let y = py(k * ys);
        c.line(left, y, right, y, 1.0, GRID);
        let label = format_number(k * ys);
        c.text(left - 8.0 - Canvas::text_width(&label, TextSize::Small, false) as f64, y - 0.5 * th, &label, TextSize::Small, false, BLACK);
        k += 1.0;
    }
    c.line(left, bottom, right, bottom, 1.5, BLACK);
    c.line(left, top, left, bottom, 1.5, BLACK);
    for (i, line) in title_lines.iter().enumerate() {
        // One line starts above the y axis as before; wrapped lines are centred on the image.
        let x = if title_lines.len() == 1 && left + Canvas::text_width(line, TextSize::Large, true) as f64 <= w - 10.0 {
            left
        } else {
            0.5 * (w - Canvas::text_width(line, TextSize::Large, true) as f64)
        };
        c.text(x.max(0.0), 18.0 + title_step * i as f64, line, TextSize::Large, true, BLACK);
    }
    c.text(left - 60.0, top - 28.0, chart.y_label, TextSize::Medium, false, BLACK);
    c.text(
        0.5 * (left + right) - 0.5 * Canvas::text_width(chart.x_label, TextSize::Medium, false) as f64,
        bottom + 30.0,
        chart.x_label,
        TextSize::Medium,
        false,
        BLACK,
    );

    // A dashed line draws every other 6-px piece along its length.
    let polyline = |c: &mut Canvas, pts: &[(f64, f64)], colour: Rgb, dashed: bool| {
        let mut along = 0.0;
        for s in pts.windows(2) {
            let (x0, y0, x1, y1) = (px(s[0].0), py(s[0].1), px(s[1].0), py(s[1].1));
            if !dashed {
                c.line(x0, y0, x1, y1, 2.0, colour);
                continue;
            }
            let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
            let pieces = (len / 2.0).ceil().max(1.0) as usize;
            for k in 0..pieces {
                let (a, b) = (k as f64 / pieces as f64, (k + 1) as f64 / pieces as f64);
                if (((along + a * len) / 6.0) as u64).is_multiple_of(2) {
                    c.line(x0 + a * (x1 - x0), y0 + a * (y1 - y0), x0 + b * (x1 - x0), y0 + b * (y1 - y0), 2.0, colour);
                }
            }
            along += len;
        }
    };
    for line in &chart.lines {
        polyline(&mut c, &line.points, line.colour, line.dashed);
        if line.markers {
            for &(x, y) in &line.points {
                c.disc(px(x), py(y), 2.5, line.colour, false);
            }
        }
    }
    // Legend, most important line first.
    let (lx, mut ly) = (right - 370.0, bottom - 20.0 - 24.0 * chart.lines.len() as f64);
    c.fill_rect(lx - 10.0, ly - 8.0, right - 5.0, ly + 24.0 * chart.lines.len() as f64, WHITE);
    for line in chart.lines.iter().rev() {
        c.line(lx, ly + 0.5 * th, lx + 30.0, ly + 0.5 * th, 2.5, line.colour);
        c.text(lx + 40.0, ly, line.label, TextSize::Small, false, BLACK);
        ly += 24.0;
    }
    c.save_png(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_title_is_wrapped_into_lines_that_fit() {
        let title = "Perforation of the pipe, pipe_perforation: force against beam displacement";
        assert!(Canvas::text_width(title, TextSize::Large, true) > 780, "the example must be too wide for one line");
        let lines = wrap_words(title, 780, TextSize::Large, true);
        assert!(lines.len() >= 2);
        assert!(lines.iter().all(|l| Canvas::text_width(l, TextSize::Large, true) <= 780));
        assert_eq!(lines.join(" "), title);
        assert_eq!(wrap_words("short", 780, TextSize::Large, true), vec!["short".to_string()]);
    }
}
