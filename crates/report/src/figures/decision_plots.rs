//! The decision's figures: the design plane coloured by score with the answer drawn on it
//! (`decision`), and the margins of the recommendation and its near-equivalents against the
//! envelope's edges (`margins`).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::fonts::FAMILY;
use crate::figures::style::TITLE_SIZE as TITLE;
use crate::figures::style::{axes, chart, legend, Figure};
use crate::figures::sweep_plots::{cell_chart, draw_colorbar, e, edges, frac, ramp, span, GREY};
use fre_explore::axis::Role;
use fre_explore::decision::margins::Requirement;
use fre_explore::decision::Decision;
use fre_explore::sweep::Sweep;

/// The first two design axes, each design's score as a colour (grey: it meets the requirements
/// nowhere), the near-equivalent set framed and the recommendation starred; other design axes
/// at the recommendation's values. A sweep with one design axis shows it against a single row.
pub struct DecisionMapFigure<'a> {
    pub sweep: &'a Sweep,
    pub decision: &'a Decision,
    pub title: String,
}

impl Figure for DecisionMapFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1500, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (sweep, d) = (self.sweep, self.decision);
        let design = sweep.design_axes();
        let (xa, ya) = (design[0], design.get(1).copied());
        let rec = d.recommended.first().map(|e| e.design);
        let rec_idx = sweep.indices(sweep.cell_index(rec.unwrap_or(0), 0));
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
        // The design index of cell (i, j) with the other design axes at the recommendation's.
        let design_at = |i: usize, j: usize| {
            let mut idx = rec_idx.clone();
            idx[xa] = i;
            if let Some(y) = ya {
                idx[y] = j;
            }
            // A design's index is the mixed radix of its design-axis indices.
            design
                .iter()
                .fold(0, |acc, &k| acc * sweep.axes[k].values.len() + idx[k])
        };
        let cells: Vec<(usize, usize, usize)> = (0..xs.values.len())
            .flat_map(|i| (0..ny).map(move |j| (i, j, 0)))
            .map(|(i, j, _)| (i, j, design_at(i, j)))
            .collect();
        let score = |dsg: usize| {
            let s = &d.scores[dsg];
            (s.meets > 0).then_some(s.score)
        };
        let (lo, hi) = span(cells.iter().filter_map(|c| score(c.2)));
        let (chart_area, legend_area) = area.split_horizontally(1240);
        let mut chart = cell_chart(&chart_area, &self.title, (&xe, &ye), (&xs.label(), &ylabel))?;
        chart
            .draw_series(cells.iter().map(|&(i, j, dsg)| {
                let color = score(dsg).map_or(GREY, |v| ramp(frac(v, lo, hi)));
                Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], color.filled())
            }))
            .map_err(e)?;
        let in_set = |dsg: usize| d.near_equivalent.iter().any(|e| e.design == dsg);
        chart
            .draw_series(cells.iter().filter(|c| in_set(c.2)).map(|&(i, j, _)| {
                Rectangle::new(
                    [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                    BLACK.stroke_width(4),
                )
            }))
            .map_err(e)?
            .label(format!(
                "near-equivalent set ({} designs)",
                d.near_equivalent.len()
            ))
            .legend(|(x, y)| Rectangle::new([(x, y - 7), (x + 20, y + 7)], BLACK.stroke_width(3)));
        let recommended: Vec<(f64, f64)> = cells
            .iter()
            .filter(|c| d.recommended.iter().any(|e| e.design == c.2))
            .map(|&(i, j, _)| (0.5 * (xe[i] + xe[i + 1]), 0.5 * (ye[j] + ye[j + 1])))
            .collect();
        chart
            .draw_series(
                recommended
                    .iter()
                    .map(|&at| Circle::new(at, 14, WHITE.stroke_width(5))),
            )
            .map_err(e)?
            .label("recommended")
            .legend(|(x, y)| Circle::new((x + 10, y), 8, BLACK.stroke_width(3)));
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        draw_colorbar(&legend_area, "score (lower is better)", lo, hi)
    }
}

/// The margins of the recommendation (bold) and of its near-equivalents (thin): the onset of
/// each requirement failing along the load at each source temperature, beside the envelope's
/// lightest and heaviest load there; and the onset of thermal collapse along the source at
/// each load, beside the envelope's coolest source.
pub struct MarginsFigure<'a> {
    pub sweep: &'a Sweep,
    pub decision: &'a Decision,
    pub title: String,
}

/// One colour per requirement.
fn color(r: Requirement) -> RGBColor {
    match r {
        Requirement::RequirementsUp => RGBColor(20, 20, 20),
        Requirement::RequirementsDown => RGBColor(110, 110, 110),
        Requirement::Underspeed => RGBColor(60, 150, 210),
        Requirement::Overspeed => RGBColor(160, 70, 190),
        Requirement::Stall => RGBColor(200, 40, 40),
        Requirement::Collapse => RGBColor(70, 90, 200),
    }
}

impl Figure for MarginsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1700, 900)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (sweep, d) = (self.sweep, self.decision);
        let Some(m) = &d.margins else {
            return Ok(());
        };
        let area = area
            .margin(16, 0, 0, 0)
            .titled(&self.title, (FAMILY, TITLE))
            .map_err(e)?;
        let panels = area.split_evenly((1, 2));
        let rec = d.recommended.first().map_or(usize::MAX, |e| e.design);
        for (panel, along, across_name) in [
            (&panels[0], Role::Load.param(), Role::Source.param()),
            (&panels[1], Role::Source.param(), Role::Load.param()),
        ] {
            let rows: Vec<_> = m
                .margins
                .iter()
                .filter(|x| x.along.param() == along && x.across.is_some())
                .collect();
            if rows.is_empty() {
                continue;
            }
            let xs = rows.iter().map(|x| x.across.unwrap_or(0.0));
            let ys = rows
                .iter()
                .flat_map(|x| [Some(x.edge), x.onset].into_iter().flatten());
            let (x0, x1) = span(xs);
            let (y0, y1) = span(ys);
            let mut chart = chart(panel, None, x0..x1, y0..y1)?;
            let unit = |p: &str| {
                sweep
                    .axis_of(p)
                    .map_or(String::from(p), |k| sweep.axes[k].label())
            };
            axes(
                &mut chart,
                &unit(across_name),
                &format!("{} where the requirement fails (onset)", unit(along)),
            )?;
            // The envelope's edges, once.
            let mut edge_lines: std::collections::BTreeMap<&str, Vec<(f64, f64)>> =
                Default::default();
            for x in rows.iter().filter(|x| x.design == rec) {
                let key = if x.requirement == Requirement::Collapse {
                    "envelope's coolest source"
                } else if matches!(
                    x.requirement,
                    Requirement::Overspeed | Requirement::RequirementsDown
                ) {
                    "envelope's lightest load"
                } else {
                    "envelope's heaviest load"
                };
                let line = edge_lines.entry(key).or_default();
                let p = (x.across.unwrap_or(0.0), x.edge);
                if !line.contains(&p) {
                    line.push(p);
                }
            }
            for (label, mut line) in edge_lines {
                line.sort_by(|a, b| a.0.total_cmp(&b.0));
                chart
                    .draw_series(LineSeries::new(line, GREY.stroke_width(6)))
                    .map_err(e)?
                    .label(label.to_string())
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], GREY.stroke_width(6))
                    });
            }
            let requirements: std::collections::BTreeSet<Requirement> =
                rows.iter().map(|x| x.requirement).collect();
            for r in requirements {
                let designs: std::collections::BTreeSet<usize> =
                    rows.iter().map(|x| x.design).collect();
                for dsg in designs {
                    let mut pts: Vec<(f64, f64)> = rows
                        .iter()
                        .filter(|x| x.requirement == r && x.design == dsg)
                        .filter_map(|x| x.onset.map(|o| (x.across.unwrap_or(0.0), o)))
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let width = if dsg == rec { 4 } else { 1 };
                    let series = chart
                        .draw_series(LineSeries::new(pts.clone(), color(r).stroke_width(width)))
                        .map_err(e)?;
                    if dsg == rec {
                        series.label(r.name()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 24, y)], color(r).stroke_width(4))
                        });
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 5, color(r).filled())))
                            .map_err(e)?;
                    }
                }
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    }
}

/// The structure question's picture: one panel per structure of the decision over the two
/// condition axes, each condition coloured by what the structure does there: its recommended
/// design meets the requirements (dark), only another of its designs does (light), none of its
/// designs does though some design of the grid does (grey), or no design does (white: outside
/// the envelope). Each panel's title gives the counts of the envelope and of the whole range.
pub struct StructuresFigure<'a> {
    pub sweep: &'a Sweep,
    pub decision: &'a Decision,
    pub title: String,
}

/// What a structure does at one condition, as [`StructuresFigure`] colours it.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Held {
    ByItsRecommendation,
    ByAnotherOfItsDesigns,
    NotByIt,
    OutsideTheEnvelope,
}

impl Held {
    const ALL: [Held; 4] = [
        Held::ByItsRecommendation,
        Held::ByAnotherOfItsDesigns,
        Held::NotByIt,
        Held::OutsideTheEnvelope,
    ];

    fn color(self) -> RGBColor {
        match self {
            Held::ByItsRecommendation => RGBColor(27, 120, 55),
            Held::ByAnotherOfItsDesigns => RGBColor(166, 219, 160),
            Held::NotByIt => RGBColor(200, 200, 200),
            Held::OutsideTheEnvelope => WHITE,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Held::ByItsRecommendation => "its recommended design meets the requirements",
            Held::ByAnotherOfItsDesigns => "only another of its designs does",
            Held::NotByIt => "none of its designs does (another structure's does)",
            Held::OutsideTheEnvelope => "no design does (outside the envelope)",
        }
    }
}

impl Figure for StructuresFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1600, 1400)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (sweep, d) = (self.sweep, self.decision);
        let [xa, ya] = sweep.conditions[..] else {
            return Err("the structures' picture needs two condition axes".into());
        };
        let (xs, ys) = (&sweep.axes[xa], &sweep.axes[ya]);
        let (xe, ye) = (edges(&xs.param, &xs.values)?, edges(&ys.param, &ys.values)?);
        // Every design of the decision, the grid's and the structures' own.
        let designs = d.design_set.len();
        let conditions = sweep.count_over(&sweep.conditions);
        let meets = |dsg: usize, c: usize| d.cells[d.design_set.cell(sweep, dsg, c)].cell.meets;
        // The condition index of (i, j): mixed radix over the condition axes as listed, the
        // second fastest (`Sweep::cell_index`).
        let condition_at = |i: usize, j: usize| i * ys.values.len() + j;
        let in_envelope: Vec<bool> = (0..conditions)
            .map(|c| (0..designs).any(|dsg| meets(dsg, c)))
            .collect();
        let (title_area, body) = area.split_vertically(60);
        title_area.titled(&self.title, (FAMILY, TITLE)).map_err(e)?;
        let (panels, legend_area) = body.split_vertically(1220);
        let n = d.structures.len().max(1);
        let rows = n.div_ceil(2);
        for (st, panel) in d.structures.iter().zip(panels.split_evenly((rows, 2))) {
            let members = &st.members;
            let rec = st.recommended.first().map(|e| e.design);
            let held = |c: usize| {
                if rec.is_some_and(|r| meets(r, c)) {
                    Held::ByItsRecommendation
                } else if members.iter().any(|&m| meets(m, c)) {
                    Held::ByAnotherOfItsDesigns
                } else if in_envelope[c] {
                    Held::NotByIt
                } else {
                    Held::OutsideTheEnvelope
                }
            };
            let by_rec = rec.map_or(0, |r| (0..conditions).filter(|&c| meets(r, c)).count());
            let title = format!(
                "{}: {by_rec} conditions ({:.0} % of the envelope, {:.0} % of the range)",
                st.name,
                100.0 * by_rec as f64 / d.envelope.max(1) as f64,
                100.0 * by_rec as f64 / conditions.max(1) as f64
            );
            let panel = panel.titled(&title, (FAMILY, 19)).map_err(e)?;
            let mut chart = cell_chart(&panel, "", (&xe, &ye), (&xs.label(), &ys.label()))?;
            chart
                .draw_series(
                    (0..xs.values.len())
                        .flat_map(|i| (0..ys.values.len()).map(move |j| (i, j)))
                        .map(|(i, j)| {
                            Rectangle::new(
                                [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                                held(condition_at(i, j)).color().filled(),
                            )
                        }),
                )
                .map_err(e)?;
        }
        // The legend: one swatch per state, two by two under the panels.
        let swatches = legend_area.split_evenly((2, 2));
        for (h, a) in Held::ALL.iter().zip(swatches) {
            a.draw(&Rectangle::new([(10, 15), (40, 45)], h.color().filled()))
                .map_err(e)?;
            a.draw(&Rectangle::new([(10, 15), (40, 45)], BLACK.stroke_width(1)))
                .map_err(e)?;
            a.draw(&Text::new(h.label(), (48, 22), (FAMILY, 17)))
                .map_err(e)?;
        }
        Ok(())
    }
}
