//! The report's charts as SVG (plotters' SVG backend, as `sphsolid study` draws them): error
//! against wall time (the speed–accuracy chart) and against particles or dofs, SPH and FEM on
//! the same axes, one panel per problem or all four on one figure; stress against strain at
//! the probes, SPH over FEM.

use super::ProblemResult;
// The study page's level colours, so both pages colour levels alike.
use crate::study::report::COLOURS as PALETTE;
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

const SPH: RGBColor = RGBColor(31, 119, 180);
const FEM: RGBColor = RGBColor(40, 40, 40);
/// Variable-resolution runs (docs/theory.md §27).
const REFINED: RGBColor = RGBColor(214, 39, 40);
fn ce(e: impl std::fmt::Display) -> Error {
    Error::Output(format!("verification chart: {e}"))
}

/// The abscissa of an accuracy chart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cost {
    /// Wall seconds.
    Wall,
    /// SPH particles, FEM dofs.
    Size,
}

fn decades(lo: f64, hi: f64) -> (f64, f64) {
    (10f64.powf((lo / 1.2).log10().floor()) / 1.5, 10f64.powf((hi * 1.2).log10().ceil()) * 1.5)
}

/// One log-log panel: error against cost, SPH (circles) and FEM (squares; hollow where the
/// cost is the committed file's).
fn accuracy_panel(area: &DrawingArea<SVGBackend, Shift>, p: &ProblemResult, cost: Cost, font: u32) -> Result<()> {
    let sph: Vec<(f64, f64)> = p
        .sph
        .iter()
        .map(|l| (if cost == Cost::Wall { l.wall_s } else { l.particles as f64 }, l.error))
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .collect();
    let fem: Vec<(f64, f64, bool)> = p
        .fem
        .iter()
        .map(|l| (if cost == Cost::Wall { l.wall_s } else { l.dofs as f64 }, l.error, l.timed_here))
        .filter(|(x, y, _)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .collect();
    let refined: Vec<(f64, f64)> = p
        .refined
        .iter()
        .map(|l| (if cost == Cost::Wall { l.wall_s } else { l.particles as f64 }, l.error))
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .collect();
    let xs: Vec<f64> = sph.iter().chain(&refined).map(|p| p.0).chain(fem.iter().map(|p| p.0)).collect();
    let ys: Vec<f64> = sph.iter().chain(&refined).map(|p| p.1).chain(fem.iter().map(|p| p.1)).chain([0.01]).collect();
    let (x0, x1) = decades(xs.iter().copied().fold(f64::INFINITY, f64::min).min(1.0), xs.iter().copied().fold(0.0, f64::max).max(1.0));
    let (y0, y1) = decades(ys.iter().copied().fold(f64::INFINITY, f64::min), ys.iter().copied().fold(0.0, f64::max));
    let mut c = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", font + 2))
        .margin(8)
        .margin_right(24)
        .x_label_area_size(38)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(ce)?;
    c.configure_mesh()
        .x_desc(if cost == Cost::Wall { "wall time (s)" } else { "SPH particles / FEM dofs" })
        .y_desc("relative error")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", font - 2))
        .draw()
        .map_err(ce)?;
    if !sph.is_empty() {
        c.draw_series(LineSeries::new(sph.clone(), SPH.stroke_width(2)))
            .map_err(ce)?
            .label(p.sph_method.split(" (").next().unwrap_or("SPH").to_string())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], SPH.stroke_width(2)));
        c.draw_series(sph.iter().map(|&q| Circle::new(q, 4, SPH.filled()))).map_err(ce)?;
    }
    if !refined.is_empty() {
        c.draw_series(refined.iter().map(|&q| TriangleMarker::new(q, 6, REFINED.filled())))
            .map_err(ce)?
            .label("SPH variable resolution (punch_offset_refined)")
            .legend(|(x, y)| TriangleMarker::new((x + 9, y), 5, REFINED.filled()));
    }
    if !fem.is_empty() {
        let line: Vec<(f64, f64)> = fem.iter().map(|&(x, y, _)| (x, y)).collect();
        c.draw_series(LineSeries::new(line, FEM.stroke_width(1)))
            .map_err(ce)?
            .label("FEM; hollow: time from reference/")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], FEM.stroke_width(1)));
        c.draw_series(fem.iter().map(|&(x, y, here)| {
            let style = if here { FEM.filled() } else { FEM.stroke_width(1) };
            Rectangle::new([(x / 1.12, y / 1.12), (x * 1.12, y * 1.12)], style)
        }))
        .map_err(ce)?;
    }
    let grey = RGBColor(150, 150, 150);
    for tol in super::table::TOLERANCES {
        if tol > y0 && tol < y1 {
            c.draw_series(DashedLineSeries::new(vec![(x0, tol), (x1, tol)], 3, 4, grey.stroke_width(1))).map_err(ce)?;
        }
    }
    let all: Vec<(f64, f64)> = sph.iter().chain(&refined).copied().chain(fem.iter().map(|&(x, y, _)| (x, y))).collect();
    c.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .label_font(("sans-serif", font - 2))
        .position(emptiest_corner(&all, (x0, x1), (y0, y1)))
        .draw()
        .map_err(ce)?;
    Ok(())
}

/// The legend's place: the corner whose legend box (about 45 % of the plot's width and 30 % of
/// its height, in log coordinates) covers the fewest points; lower left on a tie.
fn emptiest_corner(pts: &[(f64, f64)], (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let fx = |x: f64| (x / x0).ln() / (x1 / x0).ln();
    let fy = |y: f64| (y / y0).ln() / (y1 / y0).ln();
    let count = |left: bool, low: bool| {
        pts.iter()
            .filter(|&&(x, y)| (if left { fx(x) < 0.45 } else { fx(x) > 0.55 }) && (if low { fy(y) < 0.3 } else { fy(y) > 0.7 }))
            .count()
    };
    [
        (count(true, true), SeriesLabelPosition::LowerLeft),
        (count(false, true), SeriesLabelPosition::LowerRight),
        (count(true, false), SeriesLabelPosition::UpperLeft),
        (count(false, false), SeriesLabelPosition::UpperRight),
    ]
    .into_iter()
    .min_by_key(|(n, _)| *n)
    .map_or(SeriesLabelPosition::LowerLeft, |(_, p)| p)
}

/// One problem's accuracy chart.
pub fn accuracy(p: &ProblemResult, cost: Cost) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (620, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(ce)?;
        accuracy_panel(&root, p, cost, 14)?;
        root.present().map_err(ce)?;
    }
    Ok(svg)
}

/// The speed–accuracy chart of every problem on one figure (2 × 2 panels).
pub fn overview(problems: &[ProblemResult]) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 800)).into_drawing_area();
        root.fill(&WHITE).map_err(ce)?;
        let cols = 2;
        let rows = problems.len().div_ceil(cols).max(1);
        let panels = root.split_evenly((rows, cols));
        for (a, p) in panels.iter().zip(problems) {
            accuracy_panel(a, p, Cost::Wall, 13)?;
        }
        root.present().map_err(ce)?;
    }
    Ok(svg)
}

/// Stress against strain at the probes: SPH solid, FEM dashed, one colour per probe.
pub fn stress_strain(p: &ProblemResult) -> Result<Option<String>> {
    if p.stress_strain.is_empty() {
        return Ok(None);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (620, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(ce)?;
        let pts = p.stress_strain.iter().flat_map(|c| c.points.iter()).filter(|(x, y)| x.is_finite() && y.is_finite());
        let (xh, yl, yh) = pts.fold((0.0f64, 0.0f64, 0.0f64), |(a, b, c), &(x, y)| (a.max(x), b.min(y / 1e6), c.max(y / 1e6)));
        let mut c = ChartBuilder::on(&root)
            .caption(format!("{}: stress against strain", p.title), ("sans-serif", 16))
            .margin(10)
            .margin_right(24)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..xh.max(1e-9) * 1.05, yl * 1.05..yh.max(1e-9) * 1.05)
            .map_err(ce)?;
        c.configure_mesh()
            .x_desc(p.stress_strain_axes.0.clone())
            .y_desc(p.stress_strain_axes.1.clone())
            .x_label_formatter(&|v| format!("{v:.3}"))
            .draw()
            .map_err(ce)?;
        // Probe punches: SPH/FEM pairs share a colour; the cube: one colour per SPH level.
        let mut colour = 0;
        for curve in &p.stress_strain {
            let col = if curve.fem { FEM } else { PALETTE[colour % PALETTE.len()] };
            let pts: Vec<(f64, f64)> =
                curve.points.iter().filter(|(x, y)| x.is_finite() && y.is_finite()).map(|&(x, y)| (x, y / 1e6)).collect();
            if curve.fem {
                let pc = if p.stress_strain.iter().filter(|c| c.fem).count() > 1 {
                    PALETTE[(colour + PALETTE.len() - 1) % PALETTE.len()]
                } else {
                    FEM
                };
                c.draw_series(DashedLineSeries::new(pts, 6, 4, pc.stroke_width(2)))
                    .map_err(ce)?
                    .label(curve.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], pc.stroke_width(1)));
            } else {
                c.draw_series(LineSeries::new(pts, col.stroke_width(2)))
                    .map_err(ce)?
                    .label(curve.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
                colour += 1;
            }
        }
        c.configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(ce)?;
        root.present().map_err(ce)?;
    }
    Ok(Some(svg))
}
