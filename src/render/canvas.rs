//! A small RGB raster: shaded particle discs, rectangles, lines, text, and PNG output.
//!
//! Discs are drawn pixel by pixel rather than through a vector rasteriser because each pixel of a
//! particle gets its own shade: the disc is the silhouette of a sphere, and the sphere's normal
//! under that pixel sets a Lambert term, so packed particles read as balls and depth order shows.
//! Edges are anti-aliased by the pixel's coverage of the disc (distance to the rim, ±½ px).
//! Text uses the pre-rasterised Noto Sans Mono glyphs of `noto-sans-mono-bitmap` (no font file,
//! no rasteriser at run time); PNG encoding is the `png` crate's.

use crate::error::{Error, Result};
use noto_sans_mono_bitmap::{get_raster, get_raster_width, FontWeight, RasterHeight};
use std::path::Path;

/// RGB in [0, 1], written to the PNG as 8-bit sRGB values.
pub type Rgb = [f32; 3];

pub const WHITE: Rgb = [1.0, 1.0, 1.0];
pub const BLACK: Rgb = [0.0, 0.0, 0.0];

/// Direction of the light in screen space (x right, y up, z towards the viewer): up-left, front.
const LIGHT: [f32; 3] = [-0.40, 0.50, 0.768];
/// Share of a disc's colour lit regardless of its normal, so the far side of a ball is not lost.
const AMBIENT: f32 = 0.5;
/// Half-way vector between [`LIGHT`] and the view direction (0, 0, 1), for the highlight.
const HALF: [f32; 3] = [-0.2128, 0.2660, 0.9402];
/// Strength of the white highlight (Blinn–Phong, exponent 40): a small glint that marks a ball.
const GLOSS: f32 = 0.35;

/// Text sizes: the pixel height of a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextSize {
    Small,
    Medium,
    Large,
}

impl TextSize {
    fn raster(self) -> RasterHeight {
        match self {
            TextSize::Small => RasterHeight::Size16,
            TextSize::Medium => RasterHeight::Size20,
            TextSize::Large => RasterHeight::Size24,
        }
    }
    /// Line height (px).
    pub fn height(self) -> usize {
        self.raster().val()
    }
}

pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pixels: Vec<Rgb>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: Rgb) -> Canvas {
        Canvas { width, height, pixels: vec![background; width * height] }
    }

    /// The colour at pixel (x, y).
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        self.pixels[y * self.width + x]
    }

    /// Mixes `c` into pixel (x, y) with weight `a` ∈ [0, 1]; outside the canvas, nothing.
    fn blend(&mut self, x: i64, y: i64, c: Rgb, a: f32) {
        if a <= 0.0 || x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let p = &mut self.pixels[y as usize * self.width + x as usize];
        for k in 0..3 {
            p[k] += a.min(1.0) * (c[k] - p[k]);
        }
    }

    /// The pixel range [lo, hi] covering [a, b], clamped to `n` pixels.
    fn span(a: f64, b: f64, n: usize) -> (i64, i64) {
        ((a.floor() as i64).max(0), (b.ceil() as i64).min(n as i64 - 1))
    }

    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb) {
        let (xa, xb) = Self::span(x0, x1 - 1.0, self.width);
        let (ya, yb) = Self::span(y0, y1 - 1.0, self.height);
        for y in ya..=yb {
            for x in xa..=xb {
                self.blend(x, y, c, 1.0);
            }
        }
    }

    /// A particle at pixel centre (cx, cy), radius `r` (px): a lit sphere of colour `c`, or a flat
    /// disc if `shaded` is false.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb, shaded: bool) {
        let (xa, xb) = Self::span(cx - r - 1.0, cx + r + 1.0, self.width);
        let (ya, yb) = Self::span(cy - r - 1.0, cy + r + 1.0, self.height);
        for y in ya..=yb {
            for x in xa..=xb {
                // Pixel centres sit at integer + ½.
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                let d = (dx * dx + dy * dy).sqrt();
                let coverage = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
                if coverage <= 0.0 {
                    continue;
                }
                let (shade, gloss) = if shaded {
                    let (nx, ny) = ((dx / r) as f32, (-dy / r) as f32);
                    let nz = (1.0 - nx * nx - ny * ny).max(0.0).sqrt();
                    let lambert = (nx * LIGHT[0] + ny * LIGHT[1] + nz * LIGHT[2]).max(0.0);
                    let half = nx * HALF[0] + ny * HALF[1] + nz * HALF[2];
                    (AMBIENT + (1.0 - AMBIENT) * lambert, GLOSS * half.max(0.0).powi(40))
                } else {
                    (1.0, 0.0)
                };
                let lit = c.map(|v| v * shade + gloss * (1.0 - v * shade));
                self.blend(x, y, lit, coverage);
            }
        }
    }

    /// A straight line of the given width (px), anti-aliased.
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, width: f64, c: Rgb) {
        let half = 0.5 * width;
        let (xa, xb) = Self::span(x0.min(x1) - half - 1.0, x0.max(x1) + half + 1.0, self.width);
        let (ya, yb) = Self::span(y0.min(y1) - half - 1.0, y0.max(y1) + half + 1.0, self.height);
        let (ex, ey) = (x1 - x0, y1 - y0);
        let len2 = (ex * ex + ey * ey).max(1e-12);
        for y in ya..=yb {
            for x in xa..=xb {
                let (px, py) = (x as f64 + 0.5 - x0, y as f64 + 0.5 - y0);
                let t = ((px * ex + py * ey) / len2).clamp(0.0, 1.0);
                let d = ((px - t * ex).powi(2) + (py - t * ey).powi(2)).sqrt();
                self.blend(x, y, c, (half + 0.5 - d).clamp(0.0, 1.0) as f32);
            }
        }
    }

    /// Width (px) of `text` at `size`.
    pub fn text_width(text: &str, size: TextSize, bold: bool) -> usize {
        get_raster_width(weight(bold), size.raster()) * text.chars().count()
    }

    /// Writes `text` with its top-left corner at pixel (x, y). Characters outside basic Latin
    /// are drawn as `?`.
    pub fn text(&mut self, x: f64, y: f64, text: &str, size: TextSize, bold: bool, c: Rgb) {
        let (w, raster) = (weight(bold), size.raster());
        let mut left = x.round() as i64;
        let top = y.round() as i64;
        for ch in text.chars() {
            let glyph = get_raster(ch, w, raster).or_else(|| get_raster('?', w, raster)).expect("'?' is basic Latin");
            for (row, line) in glyph.rows().enumerate() {
                for (col, &v) in line.iter().enumerate() {
                    self.blend(left + col as i64, top + row as i64, c, f32::from(v) / 255.0);
                }
            }
            left += glyph.width() as i64;
        }
    }

    /// Writes the canvas as an 8-bit RGB PNG at `path`.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), self.width as u32, self.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let png_err = |e: png::EncodingError| Error::Output(format!("{}: PNG encoding: {e}", path.display()));
        let mut w = enc.write_header().map_err(png_err)?;
        let bytes: Vec<u8> = self.pixels.iter().flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)).collect();
        w.write_image_data(&bytes).map_err(png_err)?;
        w.finish().map_err(png_err)
    }
}

fn weight(bold: bool) -> FontWeight {
    if bold {
        FontWeight::Bold
    } else {
        FontWeight::Regular
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discs_cover_their_radius_and_are_lit_and_glint_from_the_upper_left() {
        let mut c = Canvas::new(40, 40, WHITE);
        c.disc(20.0, 20.0, 10.0, [1.0, 0.0, 0.0], true);
        assert_eq!(c.get(35, 20), WHITE, "outside the rim");
        let (upper_left, lower_right) = (c.get(16, 16), c.get(24, 24));
        // Lit side brighter, with the white glint there only.
        assert!(upper_left[0] > lower_right[0] && upper_left[1] > 0.05 && lower_right[1] < 0.01, "{upper_left:?} {lower_right:?}");
        c.text(0.0, 0.0, "Ab", TextSize::Small, false, BLACK);
        assert!((0..16).any(|y| (0..16).any(|x| c.get(x, y)[1] < 0.5)), "some ink from the glyphs");
    }
}
