//! The look every plot shares: one way to build a chart, draw its axes and place its legend, so
//! that the figures read alike and the plotting files hold only what each figure shows.

use std::ops::Range;
use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::fonts::{ensure_registered, FAMILY};
use crate::ReportError;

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

/// How the message of a chart whose axis range cannot be drawn begins ([`chart`]), so that
/// [`save`] tells it apart from a failure to write.
const UNDRAWABLE: &str = "undrawable axis: ";

/// Whether an axis over `r` can be drawn: finite ends, in order, and a span that is finite and
/// large enough against the ends' magnitude for its ticks to differ (a plotting library asked
/// for ticks over 1e308 or over 1 ± 1e-16 loops or draws nothing).
fn drawable(r: &Range<f64>) -> Result<(), String> {
    let span = r.end - r.start;
    let scale = r.start.abs().max(r.end.abs());
    let show = |x: f64| {
        if x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
            format!("{x:e}")
        } else {
            format!("{x}")
        }
    };
    let range = format!("{}..{}", show(r.start), show(r.end));
    if !(r.start.is_finite() && r.end.is_finite()) {
        return Err(format!("{range} has an end that is not finite"));
    }
    if !span.is_finite() {
        return Err(format!("{range} spans more than a 64-bit float holds"));
    }
    let wide_enough = span > 1e-12 * scale;
    if !wide_enough {
        return Err(format!("{range} is empty or too narrow for its magnitude"));
    }
    Ok(())
}

/// Checks that the values of the axis named `axis` increase, each once, before a map of cells
/// is drawn over them; the error is the one [`save`] turns into [`ReportError::Undrawable`].
pub fn check_increasing(axis: &str, values: &[f64]) -> Result<(), String> {
    if values.windows(2).all(|w| w[0] < w[1]) {
        return Ok(());
    }
    let list: Vec<String> = values
        .iter()
        .map(|&v| fre_model::number::shown(v))
        .collect();
    Err(format!(
        "{UNDRAWABLE}the {axis} axis's values are not in increasing order ({}): list them \
         sorted to draw this map",
        list.join(", ")
    ))
}

/// Checks the range of the axis named `axis` before a chart is built over it (`drawable`);
/// the error is the one [`save`] turns into [`ReportError::Undrawable`].
pub fn check_range(axis: &str, r: &Range<f64>) -> Result<(), String> {
    drawable(r).map_err(|why| format!("{UNDRAWABLE}the {axis} axis's range {why}"))
}

/// Writes `fig` to `png` and, beside it, to the same name with `.svg`. A figure whose axis range
/// cannot be drawn is [`ReportError::Undrawable`], and nothing of it is left.
pub fn save(fig: &impl Figure, png: &Path) -> Result<(), ReportError> {
    let result = save_both(fig, png);
    if let Err(ReportError::Plot { path, message }) = &result {
        if let Some(why) = message.strip_prefix(UNDRAWABLE) {
            let _ = std::fs::remove_file(png);
            let _ = std::fs::remove_file(png.with_extension("svg"));
            return Err(ReportError::Undrawable {
                path: path.clone(),
                message: why.to_string(),
            });
        }
    }
    result
}

fn save_both(fig: &impl Figure, png: &Path) -> Result<(), ReportError> {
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

/// A chart on `area` with our margins and label areas, and an optional caption. Every chart of
/// fre is built here, so that every axis range is checked (`drawable`) before the plotting
/// library sees it.
pub fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: Option<&str>,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart2d<'a, DB>, String> {
    check_range("x", &x)?;
    check_range("y", &y)?;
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
