//! The plots of `fre sweep`: `pareto.png`, `regimes.png`, `boundaries.png`, `curves.png`.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::fonts::FAMILY;
use super::style::{axes, canvas, chart, legend, padded_range, plot_err, swatch, Chart2d};
use super::ReportError;
use crate::analysis::pareto::FrontPoint;
use crate::explore::boundaries::Boundaries;
use crate::explore::run::CurvePoint;
use crate::explore::sweep::Sweep;
use crate::model::Regime;

use super::style::{LABEL_SIZE as LABEL, TICK_SIZE as TICK, TITLE_SIZE as TITLE};

/// One colour per regime, the same in every map and legend.
pub fn regime_color(r: Regime) -> RGBColor {
    match r {
        Regime::Steady => RGBColor(46, 160, 67),
        Regime::Oscillatory => RGBColor(240, 160, 30),
        Regime::Stall => RGBColor(200, 40, 40),
        Regime::ThermalCollapse => RGBColor(70, 90, 200),
        Regime::Overspeed => RGBColor(160, 70, 190),
        Regime::Underspeed => RGBColor(140, 200, 230),
        Regime::Invalid => RGBColor(60, 60, 60),
    }
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    padded_range(values, 0.05, 1e-9)
}

/// Blue → red colour ramp for a value in [0, 1].
fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    RGBColor(
        (40.0 + 200.0 * t) as u8,
        (80.0 + 60.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
        (230.0 - 190.0 * t) as u8,
    )
}

/// Every run as a point coloured by axis `color_axis`, the front as a line, the knee marked
/// and labelled with its axis values.
pub fn draw_pareto(
    path: &Path,
    sweep: &Sweep,
    objectives: &[(f32, f32)],
    front: &[FrontPoint],
    knee: Option<FrontPoint>,
    color_axis: usize,
    title: &str,
) -> Result<(), ReportError> {
    let err = plot_err(path);
    let area = canvas(path, (1500, 1000))?;
    let (x0, x1) = span(objectives.iter().map(|o| o.0 as f64));
    let (y0, y1) = span(objectives.iter().map(|o| o.1 as f64));
    let axis = &sweep.axes[color_axis];
    let (c0, c1) = span(axis.values.iter().copied());
    let (chart_area, legend_area) = area.split_horizontally(1240);
    let mut chart = chart(&chart_area, Some(title), x0..x1, y0..y1).map_err(&err)?;
    axes(
        &mut chart,
        "control effort E_ctrl = E_EM (J)",
        "tracking error ε_ω (rad/s)",
    )
    .map_err(&err)?;
    chart
        .draw_series(
            objectives
                .iter()
                .enumerate()
                .filter(|(_, o)| o.0.is_finite() && o.1.is_finite())
                .map(|(i, o)| {
                    let v = axis.values[sweep.indices(i)[color_axis]];
                    let t = if c1 > c0 { (v - c0) / (c1 - c0) } else { 0.5 };
                    Circle::new((o.0 as f64, o.1 as f64), 4, ramp(t).mix(0.7).filled())
                }),
        )
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(LineSeries::new(
            front.iter().map(|p| (p.e_ctrl, p.eps_omega)),
            BLACK.stroke_width(3),
        ))
        .map_err(|e| err(e.to_string()))?
        .label("Pareto front")
        .legend(swatch(BLACK, 3));
    if let Some(k) = knee {
        let label = format!(
            "knee: {}",
            sweep
                .axes
                .iter()
                .zip(sweep.values(k.index))
                .map(|(a, v)| format!("{} = {v}", a.param))
                .collect::<Vec<_>>()
                .join(", ")
        );
        chart
            .draw_series([Circle::new(
                (k.e_ctrl, k.eps_omega),
                11,
                RED.stroke_width(4),
            )])
            .map_err(|e| err(e.to_string()))?
            .label(label.clone())
            .legend(|(x, y)| Circle::new((x + 12, y), 7, RED.stroke_width(3)));
        chart
            .draw_series([Text::new(
                label,
                (k.e_ctrl, k.eps_omega),
                (FAMILY, LABEL).into_font().color(&RED),
            )])
            .map_err(|e| err(e.to_string()))?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    draw_colorbar(&legend_area, &axis.label(), c0, c1).map_err(|e| err(e.to_string()))?;
    area.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

fn draw_colorbar(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    label: &str,
    lo: f64,
    hi: f64,
) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(80)
        .margin_bottom(80)
        .margin_right(20)
        .y_label_area_size(80)
        .caption(label, (FAMILY, LABEL))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .label_style((FAMILY, TICK))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 100;
    chart
        .draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], ramp(k as f64 / steps as f64).filled())
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// Cell edges for grid values (midpoints between neighbours, half a step beyond the ends).
fn edges(values: &[f64]) -> Vec<f64> {
    if values.len() == 1 {
        let w = values[0].abs().max(1.0) * 0.05;
        return vec![values[0] - w, values[0] + w];
    }
    let mut e = Vec::with_capacity(values.len() + 1);
    e.push(values[0] - 0.5 * (values[1] - values[0]));
    for w in values.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    let n = values.len();
    e.push(values[n - 1] + 0.5 * (values[n - 1] - values[n - 2]));
    e
}

/// Which two axes a regime map shows, and where it cuts the others.
pub struct MapView<'a> {
    pub x_axis: usize,
    pub y_axis: usize,
    /// The index of every axis (the shown axes' entries are ignored).
    pub slice: &'a [usize],
}

/// A categorical regime map over the view's two axes, with the refined boundaries drawn over
/// it when they live on these axes.
pub fn draw_regime_map(
    path: &Path,
    sweep: &Sweep,
    regimes: &[Regime],
    view: &MapView<'_>,
    boundaries: Option<&Boundaries>,
    title: &str,
) -> Result<(), ReportError> {
    let (x_axis, y_axis, slice) = (view.x_axis, view.y_axis, view.slice);
    let err = plot_err(path);
    let area = canvas(path, (1500, 1100))?;
    let (xs, ys) = (&sweep.axes[x_axis], &sweep.axes[y_axis]);
    let (xe, ye) = (edges(&xs.values), edges(&ys.values));
    let (chart_area, legend_area) = area.split_horizontally(1200);
    let mut chart = chart(
        &chart_area,
        Some(title),
        xe[0]..xe[xe.len() - 1],
        ye[0]..ye[ye.len() - 1],
    )
    .map_err(&err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xs.label())
        .y_desc(ys.label())
        .axis_desc_style((FAMILY, LABEL))
        .label_style((FAMILY, TICK))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let mut present = std::collections::BTreeSet::new();
    let mut cells = Vec::new();
    for i in 0..xs.values.len() {
        for j in 0..ys.values.len() {
            let mut idx = slice.to_vec();
            idx[x_axis] = i;
            idx[y_axis] = j;
            let r = regimes[sweep.index_of(&idx)];
            present.insert(r);
            cells.push(Rectangle::new(
                [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                regime_color(r).filled(),
            ));
        }
    }
    chart.draw_series(cells).map_err(|e| err(e.to_string()))?;
    if let Some(b) = boundaries {
        // White reads on every regime colour of the map.
        draw_boundary_lines(&mut chart, b, &xs.param, &ys.param, false, WHITE).map_err(&err)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    }
    // Legend: one swatch per regime present.
    for (k, r) in present.iter().enumerate() {
        let y = 120 + 50 * k as i32;
        legend_area
            .draw(&Rectangle::new(
                [(20, y), (60, y + 34)],
                regime_color(*r).filled(),
            ))
            .map_err(|e| err(e.to_string()))?;
        legend_area
            .draw(&Text::new(r.name(), (72, y + 6), (FAMILY, LABEL)))
            .map_err(|e| err(e.to_string()))?;
    }
    area.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// The stall boundary as τ0 over t_source and the collapse boundary as t_source over τ0, both
/// placed on (x, y) = (x_param, y_param) when those are t_source and tau0 in either order.
fn draw_boundary_lines(
    chart: &mut Chart2d<'_, '_>,
    b: &Boundaries,
    x_param: &str,
    y_param: &str,
    analytic: bool,
    collapse_color: RGBColor,
) -> Result<(), String> {
    let place = |t_source: f64, tau0: f64| -> Option<(f64, f64)> {
        match (x_param, y_param) {
            ("t_source", "tau0") => Some((t_source, tau0)),
            ("tau0", "t_source") => Some((tau0, t_source)),
            _ => None,
        }
    };
    let stall: Vec<(f64, f64)> = b
        .stall
        .iter()
        .filter_map(|p| place(p.across?, p.refined))
        .collect();
    let collapse: Vec<(f64, f64)> = b
        .collapse
        .iter()
        .filter_map(|p| place(p.refined, p.across?))
        .collect();
    let lines = [
        (stall, BLACK, "stall boundary (simulated, bisected)"),
        (
            collapse,
            collapse_color,
            "collapse boundary (simulated, bisected)",
        ),
    ];
    for (pts, color, name) in lines {
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(4)))
            .map_err(|e| e.to_string())?
            .label(name)
            .legend(swatch(color, 4));
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(|e| e.to_string())?;
    }
    if analytic {
        let stall_a: Vec<(f64, f64)> = b
            .stall
            .iter()
            .filter_map(|p| place(p.across?, p.analytic))
            .collect();
        let steady_a: Vec<(f64, f64)> = b
            .stall
            .iter()
            .filter_map(|p| place(p.across?, p.analytic_steady_state?))
            .collect();
        let collapse_a: Vec<(f64, f64)> = b
            .collapse
            .iter()
            .filter_map(|p| place(p.analytic, p.across?))
            .collect();
        for (pts, color, name) in [
            (
                stall_a,
                RGBColor(200, 40, 40),
                "stall, analytic condition (40)",
            ),
            (
                steady_a,
                RGBColor(240, 150, 30),
                "steady-state condition (9.1), analytic",
            ),
            (
                collapse_a,
                RGBColor(70, 90, 200),
                "collapse, analytic (walls at t_min)",
            ),
        ] {
            if pts.is_empty() {
                continue;
            }
            chart
                .draw_series(DashedLineSeries::new(pts, 12, 8, color.stroke_width(3)))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(swatch(color, 3));
        }
    }
    Ok(())
}

/// Simulated and analytic boundaries together in the (t_source, tau0) plane.
pub fn draw_boundaries(path: &Path, b: &Boundaries, title: &str) -> Result<(), ReportError> {
    let err = plot_err(path);
    let area = canvas(path, (1400, 1000))?;
    let ts = b
        .stall
        .iter()
        .filter_map(|p| p.across)
        .chain(b.collapse.iter().flat_map(|p| [p.refined, p.analytic]));
    let tau = b
        .stall
        .iter()
        .flat_map(|p| {
            [p.refined, p.analytic]
                .into_iter()
                .chain(p.analytic_steady_state)
        })
        .chain(b.collapse.iter().filter_map(|p| p.across));
    let (x0, x1) = span(ts);
    let (y0, y1) = span(tau);
    let mut chart = chart(&area, Some(title), x0..x1, y0..y1).map_err(&err)?;
    axes(&mut chart, "t_source (°C)", "tau0 (N m)").map_err(&err)?;
    draw_boundary_lines(
        &mut chart,
        b,
        "t_source",
        "tau0",
        true,
        RGBColor(20, 30, 120),
    )
    .map_err(&err)?;
    legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(&err)?;
    area.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// f_EM, η_load and the final speed error against a one-axis sweep's parameter, with the
/// paper's f_EM thresholds and, when known, the stall boundary.
pub fn draw_curves(
    path: &Path,
    axis_label: &str,
    curve: &[CurvePoint],
    stall_at: Option<f64>,
    title: &str,
) -> Result<(), ReportError> {
    let err = plot_err(path);
    let area = canvas(path, (1400, 1200))?;
    let area = area
        .titled(title, (FAMILY, TITLE))
        .map_err(|e| err(e.to_string()))?;
    let panels = area.split_evenly((2, 1));
    let (x0, x1) = span(curve.iter().map(|c| c.value));
    // Fractions.
    {
        let mut chart = chart(&panels[0], None, x0..x1, 0.0..1.05).map_err(&err)?;
        axes(&mut chart, axis_label, "fraction (–)").map_err(&err)?;
        let f_em_color = RGBColor(30, 90, 200);
        let eta_color = RGBColor(20, 150, 60);
        chart
            .draw_series(LineSeries::new(
                curve.iter().map(|c| (c.value, c.f_em)),
                f_em_color.stroke_width(3),
            ))
            .map_err(|e| err(e.to_string()))?
            .label("f_EM")
            .legend(swatch(f_em_color, 3));
        chart
            .draw_series(LineSeries::new(
                curve.iter().map(|c| (c.value, c.eta_load)),
                eta_color.stroke_width(3),
            ))
            .map_err(|e| err(e.to_string()))?
            .label("η_load")
            .legend(swatch(eta_color, 3));
        for (level, name) in [
            (0.35, "f_EM = 0.35 (paper: thermally dominant below)"),
            (0.40, "f_EM = 0.40 (paper: EM carries too much above)"),
        ] {
            let c = if level < 0.38 {
                RGBColor(120, 120, 120)
            } else {
                RGBColor(200, 40, 40)
            };
            chart
                .draw_series(DashedLineSeries::new(
                    [(x0, level), (x1, level)],
                    10,
                    6,
                    c.stroke_width(2),
                ))
                .map_err(|e| err(e.to_string()))?
                .label(name)
                .legend(swatch(c, 2));
        }
        if let Some(s) = stall_at {
            chart
                .draw_series(LineSeries::new(
                    [(s, 0.0), (s, 1.05)],
                    BLACK.stroke_width(3),
                ))
                .map_err(|e| err(e.to_string()))?
                .label(format!("stall boundary {s:.3}"))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(3))
                });
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(&err)?;
    }
    // Speed error, points coloured by regime.
    {
        let (y0, y1) = span(curve.iter().map(|c| c.speed_error).chain([0.0]));
        let mut chart = chart(&panels[1], None, x0..x1, y0..y1).map_err(&err)?;
        axes(
            &mut chart,
            axis_label,
            "final-quarter mean ω − ω_target (rad/s)",
        )
        .map_err(&err)?;
        chart
            .draw_series(LineSeries::new(
                curve.iter().map(|c| (c.value, c.speed_error)),
                BLACK.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
        let mut seen = std::collections::BTreeSet::new();
        for c in curve {
            let first = seen.insert(c.regime);
            let s = chart
                .draw_series([Circle::new(
                    (c.value, c.speed_error),
                    7,
                    regime_color(c.regime).filled(),
                )])
                .map_err(|e| err(e.to_string()))?;
            if first {
                let color = regime_color(c.regime);
                s.label(c.regime.name())
                    .legend(move |(x, y)| Circle::new((x + 12, y), 7, color.filled()));
            }
        }
        if let Some(s) = stall_at {
            chart
                .draw_series(LineSeries::new([(s, y0), (s, y1)], BLACK.stroke_width(3)))
                .map_err(|e| err(e.to_string()))?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft).map_err(&err)?;
    }
    area.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
