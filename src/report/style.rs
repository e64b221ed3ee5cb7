//! The look every plot shares: one way to build a chart, draw its axes and place its legend, so
//! that the figures read alike and the plotting files hold only what each figure shows.

use std::ops::Range;
use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::fonts::{ensure_registered, FAMILY};
use super::ReportError;

/// Font sizes, px, at the plots' 1400–1600 px widths: legible without a magnifier.
pub const TITLE_SIZE: u32 = 30;
pub const LABEL_SIZE: u32 = 22;
pub const TICK_SIZE: u32 = 20;

/// Turns a plotting library message into the error that names the file being drawn.
pub fn plot_err(path: &Path) -> impl Fn(String) -> ReportError + '_ {
    move |message| ReportError::Plot {
        path: path.to_path_buf(),
        message,
    }
}

/// A figure that can be drawn on any plotters backend, so that one drawing gives both the PNG
/// (for the README) and the SVG (for a user's report).
pub trait Figure {
    /// Size in px (the SVG's user units).
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Writes `fig` to `png` and, beside it, to the same name with `.svg`.
pub fn save(fig: &impl Figure, png: &Path) -> Result<(), ReportError> {
    ensure_registered();
    let err = plot_err(png);
    {
        let area = BitMapBackend::new(png, fig.size()).into_drawing_area();
        area.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        fig.draw(&area).map_err(&err)?;
        area.present().map_err(|e| err(e.to_string()))?;
    }
    let svg = png.with_extension("svg");
    let area = SVGBackend::new(&svg, fig.size()).into_drawing_area();
    area.fill(&WHITE)
        .map_err(|e| plot_err(&svg)(e.to_string()))?;
    fig.draw(&area).map_err(plot_err(&svg))?;
    area.present().map_err(|e| plot_err(&svg)(e.to_string()))?;
    Ok(())
}

/// A chart with f64 axes on backend `DB`.
pub type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart on `area` with our margins and label areas, and an optional caption.
pub fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: Option<&str>,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart2d<'a, DB>, String> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(96);
    if let Some(c) = caption {
        builder.caption(c, (FAMILY, TITLE_SIZE));
    }
    builder.build_cartesian_2d(x, y).map_err(|e| e.to_string())
}

/// Axes with their descriptions (units in brackets) and the grid.
pub fn axes<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    x_desc: &str,
    y_desc: &str,
) -> Result<(), String> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FAMILY, LABEL_SIZE))
        .label_style((FAMILY, TICK_SIZE))
        .draw()
        .map_err(|e| e.to_string())
}

/// The legend of the labelled series, boxed, at `position`.
pub fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart2d<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.88))
        .border_style(BLACK)
        .label_font((FAMILY, LABEL_SIZE))
        .draw()
        .map_err(|e| e.to_string())
}

/// The range of the finite `values`, widened by `pad_fraction` of its span on each side (at
/// least `min_pad_rel`·max(|hi|, 1), so that a constant series still gets an axis); (0, 1)
/// when there is nothing finite.
pub fn padded_range(
    values: impl Iterator<Item = f64>,
    pad_fraction: f64,
    min_pad_rel: f64,
) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * pad_fraction).max(min_pad_rel * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// A legend swatch: a short thick line in `color`.
pub fn swatch<C: Color + Copy>(
    color: C,
    width: u32,
) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width))
}
