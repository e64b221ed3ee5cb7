//! The figures of `fre sweep`, each a [`Figure`] written as PNG and SVG: the effort/accuracy
//! front (`pareto`), the regime map (`regimes`), the boundaries, the curves of a one-axis sweep,
//! and with condition axes the knee map, the operating envelope and the robust front.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::fonts::FAMILY;
use crate::figures::style::{axes, chart, legend, padded_range, swatch, Chart2d, Figure};
use fre_explore::analysis::pareto::FrontPoint;
use fre_explore::analysis::robust::Robust;
use fre_explore::axis::Role;
use fre_explore::boundaries::{Boundaries, Boundary};
use fre_explore::instances::Instances;
use fre_explore::outcome::CurvePoint;
use fre_explore::sweep::Sweep;
use fre_model::{Predicates, Regime};

use crate::figures::style::{LABEL_SIZE as LABEL, TICK_SIZE as TICK, TITLE_SIZE as TITLE};

/// One colour per regime, the same in every map and legend.
pub fn regime_color(r: Regime) -> RGBColor {
    match r {
        Regime::Steady => RGBColor(46, 160, 67),
        Regime::Oscillatory => RGBColor(240, 160, 30),
        Regime::Stall => RGBColor(200, 40, 40),
        Regime::ThermalCollapse => RGBColor(70, 90, 200),
        Regime::Overspeed => RGBColor(160, 70, 190),
        Regime::Underspeed => RGBColor(140, 200, 230),
        Regime::Transient => RGBColor(235, 225, 120),
        Regime::Invalid => RGBColor(60, 60, 60),
    }
}

/// The grey of runs that are not feasible, and of cells with no answer.
pub(super) const GREY: RGBColor = RGBColor(185, 185, 185);
const DARK_BLUE: RGBColor = RGBColor(20, 30, 120);

pub(super) fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    padded_range(values, 0.05, 1e-9)
}

/// Blue → red colour ramp for a value in [0, 1].
pub(super) fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    RGBColor(
        (40.0 + 200.0 * t) as u8,
        (80.0 + 60.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
        (230.0 - 190.0 * t) as u8,
    )
}

pub(super) fn frac(v: f64, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        (v - lo) / (hi - lo)
    } else {
        0.5
    }
}

pub(super) fn e<E: std::fmt::Display>(x: E) -> String {
    x.to_string()
}

/// A vertical colour bar for the ramp over [lo, hi].
pub(super) fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    lo: f64,
    hi: f64,
) -> Result<(), String> {
    crate::figures::style::check_range(label, &(lo..hi))?;
    let mut chart = ChartBuilder::on(area)
        .margin_top(80)
        .margin_bottom(80)
        .margin_right(20)
        .y_label_area_size(80)
        .caption(label, (FAMILY, LABEL))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .label_style((FAMILY, TICK))
        .draw()
        .map_err(e)?;
    let steps = 100;
    chart
        .draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], ramp(k as f64 / steps as f64).filled())
        }))
        .map_err(e)?;
    Ok(())
}

/// Every run as a point, feasible ones coloured by axis `color_axis` and the others grey; the
/// feasible front as a line, the front of every run dashed for comparison; the knee marked and
/// labelled with its axis values, or a note that there is none.
pub struct ParetoFigure<'a> {
    pub sweep: &'a Sweep,
    pub objectives: &'a [(f64, f64)],
    pub regimes: &'a [Regime],
    pub front: &'a [FrontPoint],
    pub front_unfiltered: &'a [FrontPoint],
    pub knee: Option<FrontPoint>,
    pub color_axis: usize,
    pub title: String,
}

impl Figure for ParetoFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1500, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let sweep = self.sweep;
        let finite = |o: &&(f64, f64)| o.0.is_finite() && o.1.is_finite();
        let (x0, x1) = span(self.objectives.iter().filter(finite).map(|o| o.0));
        let (y0, y1) = span(self.objectives.iter().filter(finite).map(|o| o.1));
        let axis = &sweep.axes[self.color_axis];
        let (c0, c1) = span(axis.values.iter().copied());
        let (chart_area, legend_area) = area.split_horizontally(1240);
        let mut chart = chart(&chart_area, Some(&self.title), x0..x1, y0..y1)?;
        let effort = sweep.effort();
        axes(
            &mut chart,
            &format!("control effort {} ({})", effort.definition(), effort.unit()),
            "tracking error ε_ω (rad/s)",
        )?;
        let feasible = |i: usize| sweep.is_feasible(self.regimes[i]);
        let points = || {
            self.objectives
                .iter()
                .enumerate()
                .filter(|(_, o)| o.0.is_finite() && o.1.is_finite())
        };
        chart
            .draw_series(
                points()
                    .filter(|&(i, _)| !feasible(i))
                    .map(|(_, o)| Circle::new(*o, 3, GREY.mix(0.6).filled())),
            )
            .map_err(e)?
            .label(format!(
                "infeasible run (regime not {})",
                sweep.feasible_names().join(" or ")
            ))
            .legend(|(x, y)| Circle::new((x + 12, y), 5, GREY.filled()));
        chart
            .draw_series(points().filter(|&(i, _)| feasible(i)).map(|(i, o)| {
                let v = axis.values[sweep.indices(i)[self.color_axis]];
                Circle::new(*o, 5, ramp(frac(v, c0, c1)).mix(0.85).filled())
            }))
            .map_err(e)?;
        chart
            .draw_series(DashedLineSeries::new(
                self.front_unfiltered
                    .iter()
                    .map(|p| (p.effort, p.eps_omega)),
                10,
                6,
                RGBColor(110, 110, 110).stroke_width(2),
            ))
            .map_err(e)?
            .label("front of every run, infeasible included")
            .legend(swatch(RGBColor(110, 110, 110), 2));
        chart
            .draw_series(LineSeries::new(
                self.front.iter().map(|p| (p.effort, p.eps_omega)),
                BLACK.stroke_width(3),
            ))
            .map_err(e)?
            .label("Pareto front of the feasible runs")
            .legend(swatch(BLACK, 3));
        if let Some(k) = self.knee {
            mark_knee(
                &mut chart,
                (k.effort, k.eps_omega),
                format!("knee: {}", sweep.describe(k.index)),
            )?;
        } else {
            chart
                .draw_series([Text::new(
                    "no feasible run: no knee".to_string(),
                    (x0 + 0.05 * (x1 - x0), y0 + 0.5 * (y1 - y0)),
                    (FAMILY, TITLE).into_font().color(&RED),
                )])
                .map_err(e)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        draw_colorbar(
            &legend_area,
            &format!("{} (feasible runs)", axis.label()),
            c0,
            c1,
        )
    }
}

/// A knee: a red ring at `at`, labelled beside it and in the legend.
fn mark_knee<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    at: (f64, f64),
    label: String,
) -> Result<(), String> {
    chart
        .draw_series([Circle::new(at, 11, RED.stroke_width(4))])
        .map_err(e)?
        .label(label.clone())
        .legend(|(x, y)| Circle::new((x + 12, y), 7, RED.stroke_width(3)));
    chart
        .draw_series([Text::new(
            label,
            at,
            (FAMILY, LABEL).into_font().color(&RED),
        )])
        .map_err(e)?;
    Ok(())
}

/// Cell edges for grid values (midpoints between neighbours, half a step beyond the ends).
pub(super) fn edges(axis: &str, values: &[f64]) -> Result<Vec<f64>, String> {
    // Cells sit between their neighbours' midpoints: values out of order (or repeated) would
    // give cells of negative width, so such a map is not drawn, saying why.
    crate::figures::style::check_increasing(axis, values)?;
    if values.len() == 1 {
        let w = values[0].abs().max(1.0) * 0.05;
        return Ok(vec![values[0] - w, values[0] + w]);
    }
    let mut e = Vec::with_capacity(values.len() + 1);
    e.push(values[0] - 0.5 * (values[1] - values[0]));
    for w in values.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    let n = values.len();
    e.push(values[n - 1] + 0.5 * (values[n - 1] - values[n - 2]));
    Ok(e)
}

/// The chart of a map of cells: its ranges the outer `edges` of the cells along x and y, no
/// mesh lines (the cells are the grid), both axes described. Every map figure draws on one.
pub(super) fn cell_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    (xe, ye): (&[f64], &[f64]),
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart2d<'a, DB>, String> {
    let mut chart = chart(
        area,
        Some(title),
        xe[0]..xe[xe.len() - 1],
        ye[0]..ye[ye.len() - 1],
    )?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FAMILY, LABEL))
        .label_style((FAMILY, TICK))
        .draw()
        .map_err(e)?;
    Ok(chart)
}

/// Which two axes a map shows, and where it cuts the others.
pub struct MapView<'a> {
    pub x_axis: usize,
    pub y_axis: usize,
    /// The index of every axis (the shown axes' entries are ignored).
    pub slice: &'a [usize],
}

impl MapView<'_> {
    /// The grid indices of the cells shown, with their column and row.
    fn cells(&self, sweep: &Sweep) -> Vec<(usize, usize, usize)> {
        let (nx, ny) = (
            sweep.axes[self.x_axis].values.len(),
            sweep.axes[self.y_axis].values.len(),
        );
        let mut out = Vec::with_capacity(nx * ny);
        for i in 0..nx {
            for j in 0..ny {
                let mut idx = self.slice.to_vec();
                idx[self.x_axis] = i;
                idx[self.y_axis] = j;
                out.push((i, j, sweep.index_of(&idx)));
            }
        }
        out
    }
}

/// The label of the map cells that are stalled and collapsed at once.
const BOTH_LABEL: &str = "stalled and collapsed";

/// A categorical regime map over the view's two axes. A cell both stalled and collapsed is
/// split diagonally between the two colours. The refined boundaries (every crossing) and the
/// analytic conditions are drawn over it when they live on these axes; the legend lists only
/// the regimes present and gives the share of the shown cells that settled by the horizon.
pub struct RegimeMapFigure<'a> {
    pub sweep: &'a Sweep,
    pub regimes: &'a [Regime],
    pub predicates: &'a [Predicates],
    /// Whether each run settled (`model::settled`: speed and walls), for the legend's share.
    pub settled: &'a [bool],
    pub view: MapView<'a>,
    pub boundaries: Option<&'a Boundaries>,
    pub title: String,
}

impl Figure for RegimeMapFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1600, 1100)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let sweep = self.sweep;
        let (xs, ys) = (&sweep.axes[self.view.x_axis], &sweep.axes[self.view.y_axis]);
        let (xe, ye) = (edges(&xs.param, &xs.values)?, edges(&ys.param, &ys.values)?);
        let (chart_area, legend_area) = area.split_horizontally(1230);
        let mut chart = cell_chart(
            &chart_area,
            &self.title,
            (&xe, &ye),
            (&xs.label(), &ys.label()),
        )?;
        let mut present = std::collections::BTreeSet::new();
        let mut both = 0;
        let mut settled = 0;
        let cells = self.view.cells(sweep);
        let mut rects = Vec::new();
        let mut halves = Vec::new();
        for &(i, j, k) in &cells {
            let r = self.regimes[k];
            let p = &self.predicates[k];
            if self.settled[k] {
                settled += 1;
            }
            let (a, b) = ((xe[i], ye[j]), (xe[i + 1], ye[j + 1]));
            rects.push(Rectangle::new([a, b], regime_color(r).filled()));
            if p.stalled && p.collapsed {
                both += 1;
                present.insert(Regime::Stall);
                present.insert(Regime::ThermalCollapse);
                // Upper-left triangle in the stall colour over the collapse cell.
                halves.push(Polygon::new(
                    vec![(a.0, a.1), (a.0, b.1), (b.0, b.1)],
                    regime_color(Regime::Stall).filled(),
                ));
            } else {
                present.insert(r);
            }
        }
        chart.draw_series(rects).map_err(e)?;
        chart.draw_series(halves).map_err(e)?;
        if let Some(b) = self.boundaries {
            draw_boundary_lines(&mut chart, b, &xs.param, &ys.param, true, WHITE)?;
            // Mid-right: on a T_source × tau0 map the boundaries and the analytic lines run
            // along the top (stall), the left (collapse) and the bottom (underspeed onset).
            legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        }
        // Legend: one swatch per regime present, the split swatch, the settled share.
        let mut y = 110;
        for r in &present {
            legend_area
                .draw(&Rectangle::new(
                    [(20, y), (60, y + 34)],
                    regime_color(*r).filled(),
                ))
                .map_err(e)?;
            legend_area
                .draw(&Text::new(r.name(), (72, y + 6), (FAMILY, LABEL)))
                .map_err(e)?;
            y += 50;
        }
        if both > 0 {
            legend_area
                .draw(&Rectangle::new(
                    [(20, y), (60, y + 34)],
                    regime_color(Regime::ThermalCollapse).filled(),
                ))
                .map_err(e)?;
            legend_area
                .draw(&Polygon::new(
                    vec![(20, y), (20, y + 34), (60, y + 34)],
                    regime_color(Regime::Stall).filled(),
                ))
                .map_err(e)?;
            legend_area
                .draw(&Text::new(
                    format!("{BOTH_LABEL} ({both})"),
                    (72, y + 6),
                    (FAMILY, LABEL),
                ))
                .map_err(e)?;
            y += 50;
        }
        let share = settled as f64 / cells.len().max(1) as f64;
        legend_lines(
            &legend_area,
            y + 20,
            &[
                format!("settled by t = {} s:", sweep.base.t_end),
                format!(
                    "{:.1} % of cells ({settled} of {})",
                    100.0 * share,
                    cells.len()
                ),
            ],
        )
    }
}

/// Lines of text in a legend area, one under the other from `y`.
pub(super) fn legend_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    y: i32,
    lines: &[String],
) -> Result<(), String> {
    for (k, line) in lines.iter().enumerate() {
        area.draw(&Text::new(
            line.clone(),
            (20, y + 30 * k as i32),
            (FAMILY, LABEL),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// Places a (t_source, tau0) point on a chart whose axes are those two, in either order.
fn placer<'p>(x_param: &'p str, y_param: &'p str) -> impl Fn(f64, f64) -> Option<(f64, f64)> + 'p {
    move |t_source, tau0| match (Role::of(x_param), Role::of(y_param)) {
        (Some(Role::Source), Some(Role::Load)) => Some((t_source, tau0)),
        (Some(Role::Load), Some(Role::Source)) => Some((tau0, t_source)),
        _ => None,
    }
}

/// The boundaries' crossings on (x, y) = (x_param, y_param) when those are t_source and tau0:
/// the first crossing of each column as a line, further crossings as open markers; with
/// `analytic`, the analytic conditions as dashed lines.
fn draw_boundary_lines<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    b: &Boundaries,
    x_param: &str,
    y_param: &str,
    analytic: bool,
    collapse_color: RGBColor,
) -> Result<(), String> {
    // Only points inside the axes: a line beyond them would be drawn along the edge.
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let inside = move |p: (f64, f64)| xr.contains(&p.0) && yr.contains(&p.1);
    let placed = placer(x_param, y_param);
    let place = move |t_source: f64, tau0: f64| placed(t_source, tau0).filter(|&p| inside(p));
    // (t_source, tau0) of a point of a boundary searched along tau0 or along t_source.
    let along_tau0 = |across: Option<f64>, v: f64| place(across?, v);
    let along_ts = |across: Option<f64>, v: f64| place(v, across?);
    type Locate<'f> = &'f dyn Fn(Option<f64>, f64) -> Option<(f64, f64)>;
    let sets: [(&Boundary, Locate<'_>, RGBColor, &str, RGBColor, &str); 3] = [
        (
            &b.stall,
            &along_tau0,
            BLACK,
            "stall boundary (stalled, bisected)",
            RGBColor(200, 40, 40),
            "stall, analytic condition (40)",
        ),
        (
            &b.underspeed,
            &along_tau0,
            DARK_BLUE,
            "underspeed onset (below band, bisected)",
            RGBColor(240, 150, 30),
            "steady-state condition (9.1), analytic",
        ),
        (
            &b.collapse,
            &along_ts,
            collapse_color,
            "collapse boundary (collapsed, bisected)",
            RGBColor(70, 90, 200),
            "collapse, analytic (walls at t_min)",
        ),
    ];
    for (boundary, locate, color, name, a_color, a_name) in sets {
        let first: Vec<(f64, f64)> = boundary
            .first_crossings()
            .filter_map(|p| locate(p.across, p.refined))
            .collect();
        let extra: Vec<(f64, f64)> = boundary
            .points
            .iter()
            .filter(|p| p.crossing > 0)
            .filter_map(|p| locate(p.across, p.refined))
            .collect();
        if !first.is_empty() {
            chart
                .draw_series(LineSeries::new(first.clone(), color.stroke_width(4)))
                .map_err(e)?
                .label(name)
                .legend(swatch(color, 4));
            chart
                .draw_series(first.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(e)?;
        }
        if !extra.is_empty() {
            chart
                .draw_series(
                    extra
                        .iter()
                        .map(|&p| Circle::new(p, 7, color.stroke_width(3))),
                )
                .map_err(e)?
                .label(format!("{name}: further crossings"))
                .legend(move |(x, y)| Circle::new((x + 12, y), 6, color.stroke_width(3)));
        }
        if analytic {
            let pts: Vec<(f64, f64)> = boundary
                .analytic
                .iter()
                .filter_map(|p| locate(p.across, p.value))
                .collect();
            if pts.len() > 1 {
                chart
                    .draw_series(DashedLineSeries::new(pts, 12, 8, a_color.stroke_width(3)))
                    .map_err(e)?
                    .label(a_name)
                    .legend(swatch(a_color, 3));
            }
        }
    }
    Ok(())
}

/// Simulated and analytic boundaries together in the (t_source, tau0) plane.
pub struct BoundariesFigure<'a> {
    pub boundaries: &'a Boundaries,
    pub title: String,
}

impl Figure for BoundariesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let b = self.boundaries;
        let along_tau0 = [&b.stall, &b.underspeed];
        let ts = along_tau0
            .iter()
            .flat_map(|x| x.points.iter().filter_map(|p| p.across))
            .chain(
                b.collapse
                    .points
                    .iter()
                    .flat_map(|p| [p.refined, p.analytic]),
            );
        let tau = along_tau0
            .iter()
            .flat_map(|x| x.points.iter().flat_map(|p| [p.refined, p.analytic]))
            .chain(b.collapse.points.iter().filter_map(|p| p.across));
        let (x0, x1) = span(ts);
        let (y0, y1) = span(tau);
        let mut chart = chart(area, Some(&self.title), x0..x1, y0..y1)?;
        let (x, y) = (Role::Source.param(), Role::Load.param());
        let label = |p: &str| format!("{p} ({})", fre_model::Params::unit_of(p));
        axes(&mut chart, &label(x), &label(y))?;
        draw_boundary_lines(&mut chart, b, x, y, true, DARK_BLUE)?;
        legend(&mut chart, SeriesLabelPosition::UpperLeft)
    }
}

/// f_EM, η_load, η_settled and the final speed error against a one-axis sweep's parameter,
/// with the paper's f_EM thresholds and, when known, the stall boundary.
pub struct CurvesFigure<'a> {
    pub axis_label: String,
    pub curve: &'a [CurvePoint],
    pub stall_at: Option<f64>,
    pub title: String,
}

impl Figure for CurvesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 1200)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let curve = self.curve;
        let axis_label = self.axis_label.as_str();
        let area = area
            .margin(16, 0, 0, 0)
            .titled(&self.title, (FAMILY, TITLE))
            .map_err(e)?;
        let panels = area.split_evenly((2, 1));
        let (x0, x1) = span(curve.iter().map(|c| c.value));
        // Fractions.
        {
            let hi = curve
                .iter()
                .map(|c| c.eta_load)
                .fold(1.0f64, f64::max)
                .min(2.0)
                + 0.05;
            let mut chart = chart(&panels[0], None, x0..x1, 0.0..hi)?;
            axes(&mut chart, axis_label, "fraction (–)")?;
            type Line<'s> = (&'s str, RGBColor, fn(&CurvePoint) -> f64);
            let lines: [Line<'_>; 3] = [
                ("f_EM", RGBColor(30, 90, 200), |c| c.f_em),
                ("η_load, eq. (37)", RGBColor(20, 150, 60), |c| c.eta_load),
                (
                    "η_settled (final quarter, net of ΔKE)",
                    RGBColor(150, 60, 20),
                    |c| c.eta_settled,
                ),
            ];
            for (name, color, f) in lines {
                chart
                    .draw_series(LineSeries::new(
                        curve.iter().map(|c| (c.value, f(c))),
                        color.stroke_width(3),
                    ))
                    .map_err(e)?
                    .label(name)
                    .legend(swatch(color, 3));
            }
            for (level, name, c) in [
                (
                    0.35,
                    "f_EM = 0.35 (paper: thermally dominant below)",
                    RGBColor(120, 120, 120),
                ),
                (
                    0.40,
                    "f_EM = 0.40 (paper: EM carries too much above)",
                    RGBColor(200, 40, 40),
                ),
            ] {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x0, level), (x1, level)],
                        10,
                        6,
                        c.stroke_width(2),
                    ))
                    .map_err(e)?
                    .label(name)
                    .legend(swatch(c, 2));
            }
            if let Some(s) = self.stall_at {
                chart
                    .draw_series(LineSeries::new([(s, 0.0), (s, hi)], BLACK.stroke_width(3)))
                    .map_err(e)?
                    .label(format!("stall boundary {s:.3}"))
                    .legend(swatch(BLACK, 3));
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        // Speed error, points coloured by regime.
        {
            let (y0, y1) = span(curve.iter().map(|c| c.speed_error).chain([0.0]));
            let mut chart = chart(&panels[1], None, x0..x1, y0..y1)?;
            axes(
                &mut chart,
                axis_label,
                "final-quarter mean ω − ω_target (rad/s)",
            )?;
            chart
                .draw_series(LineSeries::new(
                    curve.iter().map(|c| (c.value, c.speed_error)),
                    BLACK.stroke_width(2),
                ))
                .map_err(e)?;
            let mut seen = std::collections::BTreeSet::new();
            for c in curve {
                let first = seen.insert(c.regime);
                let color = regime_color(c.regime);
                let s = chart
                    .draw_series([Circle::new((c.value, c.speed_error), 7, color.filled())])
                    .map_err(e)?;
                if first {
                    s.label(c.regime.name())
                        .legend(move |(x, y)| Circle::new((x + 12, y), 7, color.filled()));
                }
            }
            if let Some(s) = self.stall_at {
                chart
                    .draw_series(LineSeries::new([(s, y0), (s, y1)], BLACK.stroke_width(3)))
                    .map_err(e)?;
            }
            legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        }
        Ok(())
    }
}

/// The two condition axes a condition map shows (x, y), or one (x only).
fn condition_plane(sweep: &Sweep) -> (usize, Option<usize>) {
    let c = &sweep.conditions;
    let ts = sweep
        .axis_of(Role::Source.param())
        .filter(|k| c.contains(k));
    let tau = sweep.axis_of(Role::Load.param()).filter(|k| c.contains(k));
    match (ts, tau) {
        (Some(x), Some(y)) => (x, Some(y)),
        _ => (c[0], c.get(1).copied()),
    }
}

/// The condition index of the cell at condition-axis values `idx` (full axis indices).
fn condition_of(sweep: &Sweep, idx: &[usize]) -> usize {
    sweep
        .conditions
        .iter()
        .fold(0, |acc, &k| acc * sweep.axes[k].values.len() + idx[k])
}

/// Draws one heat map over the condition plane: `value(condition)` coloured on [lo, hi] with
/// its text in the cell, grey where it is `None`. Condition axes beyond the plane sit at 0.
fn condition_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    sweep: &Sweep,
    caption: &str,
    value: &dyn Fn(usize) -> Option<f64>,
    text: &dyn Fn(f64) -> String,
) -> Result<(), String> {
    let (xa, ya) = condition_plane(sweep);
    let xs = &sweep.axes[xa];
    let xe = edges(&xs.param, &xs.values)?;
    let (ye, ylabel, ny) = match ya {
        Some(y) => (
            edges(&sweep.axes[y].param, &sweep.axes[y].values)?,
            sweep.axes[y].label(),
            sweep.axes[y].values.len(),
        ),
        None => (vec![0.0, 1.0], String::new(), 1),
    };
    let mut idx = vec![0; sweep.axes.len()];
    let mut cells = Vec::new();
    for i in 0..xs.values.len() {
        for j in 0..ny {
            idx[xa] = i;
            if let Some(y) = ya {
                idx[y] = j;
            }
            cells.push((i, j, value(condition_of(sweep, &idx))));
        }
    }
    let (lo, hi) = span(cells.iter().filter_map(|c| c.2));
    let mut chart = cell_chart(area, caption, (&xe, &ye), (&xs.label(), &ylabel))?;
    chart
        .draw_series(cells.iter().map(|&(i, j, v)| {
            let color = v.map_or(GREY, |v| ramp(frac(v, lo, hi)));
            Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], color.filled())
        }))
        .map_err(e)?;
    // Values in the cells while they stay legible.
    if xs.values.len() * ny <= 700 {
        chart
            .draw_series(cells.iter().filter_map(|&(i, j, v)| {
                v.map(|v| {
                    Text::new(
                        text(v),
                        (xe[i], 0.5 * (ye[j] + ye[j + 1])),
                        (FAMILY, 18).into_font().color(&WHITE),
                    )
                })
            }))
            .map_err(e)?;
    }
    Ok(())
}

/// The knee's value on each design axis over the condition grid (grey: no feasible design).
pub struct KneeMapFigure<'a> {
    pub sweep: &'a Sweep,
    pub robust: &'a Robust,
    pub title: String,
}

impl Figure for KneeMapFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.sweep.design_axes().len() as u32;
        (1100 * n.min(3), 1000)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let sweep = self.sweep;
        let area = area
            .margin(16, 0, 0, 0)
            .titled(&self.title, (FAMILY, TITLE))
            .map_err(e)?;
        let design = sweep.design_axes();
        let panels = area.split_evenly((1, design.len().min(3)));
        for (panel, &k) in panels.iter().zip(&design) {
            let value = |c: usize| {
                self.robust.per_condition[c]
                    .knee
                    .map(|p| sweep.values(p.index)[k])
            };
            condition_heatmap(
                panel,
                sweep,
                &format!("knee {} (grey: no feasible design)", sweep.axes[k].param),
                &value,
                &|v| format!("{v}"),
            )?;
        }
        Ok(())
    }
}

/// How many designs are feasible at each condition (grey: none, outside the envelope).
pub struct EnvelopeFigure<'a> {
    pub sweep: &'a Sweep,
    pub robust: &'a Robust,
    pub title: String,
}

impl Figure for EnvelopeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1300, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let r = self.robust;
        let value = |c: usize| {
            let n = r.per_condition[c].feasible_designs;
            (n > 0).then_some(n as f64)
        };
        condition_heatmap(area, self.sweep, &self.title, &value, &|v| {
            format!("{v:.0}")
        })
    }
}

/// Each design feasible somewhere at (mean effort, worst ε_ω), coloured by its share of the
/// envelope; the robust front ringed and the robust knee marked.
pub struct RobustParetoFigure<'a> {
    pub sweep: &'a Sweep,
    pub robust: &'a Robust,
    pub title: String,
}

impl Figure for RobustParetoFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1500, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let r = self.robust;
        let (x0, x1) = span(r.scores.iter().map(|s| s.mean_effort));
        let (y0, y1) = span(r.scores.iter().map(|s| s.worst_eps_omega));
        let (chart_area, legend_area) = area.split_horizontally(1240);
        let mut chart = chart(&chart_area, Some(&self.title), x0..x1, y0..y1)?;
        let effort = self.sweep.effort();
        axes(
            &mut chart,
            &format!(
                "mean {} over the conditions where feasible ({})",
                effort.symbol(),
                effort.unit()
            ),
            "worst ε_ω over the conditions where feasible (rad/s)",
        )?;
        chart
            .draw_series(r.scores.iter().map(|s| {
                Circle::new(
                    (s.mean_effort, s.worst_eps_omega),
                    6,
                    ramp(s.share).mix(0.85).filled(),
                )
            }))
            .map_err(e)?;
        chart
            .draw_series(r.front.iter().map(|&k| {
                let s = &r.scores[k];
                Circle::new((s.mean_effort, s.worst_eps_omega), 9, BLACK.stroke_width(2))
            }))
            .map_err(e)?
            .label(format!(
                "robust front (share, worst ε_ω, mean {})",
                effort.symbol()
            ))
            .legend(|(x, y)| Circle::new((x + 12, y), 7, BLACK.stroke_width(2)));
        if let Some(s) = r.knee_score() {
            let design_axes = self.sweep.design_axes();
            let label = format!(
                "robust knee: {} (share {:.0} %)",
                self.sweep
                    .describe_axes(self.sweep.cell_index(s.design, 0), &design_axes),
                100.0 * s.share
            );
            mark_knee(&mut chart, (s.mean_effort, s.worst_eps_omega), label)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        draw_colorbar(&legend_area, "share of the envelope", 0.0, 1.0)
    }
}
