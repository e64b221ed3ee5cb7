//! The figure of a refined map (`explore::refine`): the regime of every point of the finest
//! grid, with the finest cells each boundary crosses outlined, and in the legend what the
//! refinement ran beside the full finest grid.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::fonts::FAMILY;
use crate::figures::style::{Figure, LABEL_SIZE as LABEL};
use crate::figures::sweep_plots::{cell_chart, e, edges, legend_lines, regime_color};
use fre_explore::boundaries::BoundaryKind;
use fre_explore::refine::RefinedStudy;
use fre_model::Regime;

/// The outline colour of each boundary's cells, in [`BoundaryKind::ALL`]'s order.
const BOUNDARY_COLORS: [RGBColor; 3] = [
    RGBColor(0, 0, 0),
    RGBColor(20, 40, 140),
    RGBColor(120, 40, 0),
];

/// One map of a refinement: the regimes of its finest grid and its boundary cells.
pub struct RefinedMapFigure<'a> {
    pub study: &'a RefinedStudy,
    pub map: usize,
    pub title: String,
}

impl Figure for RefinedMapFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1600, 1100)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let s = self.study;
        let (x, y) = s.axes;
        let (xs, ys) = (&s.fine.axes[x], &s.fine.axes[y]);
        let (xe, ye) = (edges(&xs.param, &xs.values)?, edges(&ys.param, &ys.values)?);
        let (chart_area, legend_area) = area.split_horizontally(1230);
        let mut chart = cell_chart(
            &chart_area,
            &self.title,
            (&xe, &ye),
            (&xs.label(), &ys.label()),
        )?;
        let (nx, ny) = (s.grid.fine_nx(), s.grid.fine_ny());
        let regime = |i: usize, j: usize| {
            s.regimes[s.fine_index(fre_explore::analysis::quadtree::FinePoint {
                map: self.map,
                i,
                j,
            })]
        };
        // One rectangle per run of equal regimes along each column: a few thousand shapes
        // rather than one per point of the finest grid.
        let mut rects = Vec::new();
        let mut present = std::collections::BTreeSet::new();
        for i in 0..nx {
            let mut j0 = 0;
            for j in 1..=ny {
                if j == ny || regime(i, j) != regime(i, j0) {
                    let r = regime(i, j0);
                    present.insert(r);
                    rects.push(Rectangle::new(
                        [(xe[i], ye[j0]), (xe[i + 1], ye[j])],
                        regime_color(r).filled(),
                    ));
                    j0 = j;
                }
            }
        }
        chart.draw_series(rects).map_err(e)?;
        // The boundary cells: finest cells between four points run, outlined.
        for (k, kind) in BoundaryKind::ALL.iter().enumerate() {
            let name = kind.name();
            let color = BOUNDARY_COLORS[k];
            let cells: Vec<_> = s
                .boundary_cells
                .iter()
                .filter(|c| c.boundary == name && c.map == self.map)
                .map(|c| {
                    Rectangle::new(
                        [
                            (xs.values[c.i], ys.values[c.j]),
                            (xs.values[c.i + 1], ys.values[c.j + 1]),
                        ],
                        color.stroke_width(1),
                    )
                })
                .collect();
            chart.draw_series(cells).map_err(e)?;
        }
        let mut y0 = 110;
        for r in Regime::ALL.iter().filter(|r| present.contains(r)) {
            legend_area
                .draw(&Rectangle::new(
                    [(20, y0), (60, y0 + 34)],
                    regime_color(*r).filled(),
                ))
                .map_err(e)?;
            legend_area
                .draw(&Text::new(r.name(), (72, y0 + 6), (FAMILY, LABEL)))
                .map_err(e)?;
            y0 += 50;
        }
        for (k, kind) in BoundaryKind::ALL.iter().enumerate() {
            let name = kind.name();
            let n = s
                .boundary_cells
                .iter()
                .filter(|c| c.boundary == name && c.map == self.map)
                .count();
            if n == 0 {
                continue;
            }
            legend_area
                .draw(&Rectangle::new(
                    [(20, y0 + 4), (60, y0 + 30)],
                    BOUNDARY_COLORS[k].stroke_width(3),
                ))
                .map_err(e)?;
            legend_area
                .draw(&Text::new(
                    format!("{name} ({n} cells)"),
                    (72, y0 + 6),
                    (FAMILY, LABEL),
                ))
                .map_err(e)?;
            y0 += 50;
        }
        let full = s.fine.len();
        legend_lines(
            &legend_area,
            y0 + 20,
            &[
                format!("{} × {} finest grid,", nx, ny),
                format!("{} levels: {} runs,", s.grid.levels, s.runs.len()),
                format!(
                    "{:.1} % of the {full}",
                    100.0 * s.runs.len() as f64 / full.max(1) as f64
                ),
            ],
        )
    }
}
