//! `front.png` and `front.svg` of `fre calibrate`: every candidate's scores on two conflicting
//! claims, with their front: a claim pair that no candidate meets together has no point at the
//! origin.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::style::{axes, chart, legend, save, swatch, Figure};
use crate::ReportError;
use fre_paper::calibrate::evidence::ScoreFront;
use fre_paper::calibrate::loss::SCORE_CAP;

struct ScoreFrontFigure<'a> {
    scores: &'a [(f64, f64)],
    front: &'a ScoreFront,
    title: &'a str,
}

impl Figure for ScoreFrontFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        let range = -0.1..SCORE_CAP + 0.2;
        let mut chart = chart(area, Some(self.title), range.clone(), range)?;
        axes(
            &mut chart,
            &format!(
                "{} score (tolerances missed; 0 = met)",
                self.front.claims[0]
            ),
            &format!(
                "{} score (tolerances missed; 0 = met)",
                self.front.claims[1]
            ),
        )?;
        chart
            .draw_series(
                self.scores
                    .iter()
                    .map(|&(a, b)| Circle::new((a, b), 3, RGBColor(40, 90, 200).mix(0.3).filled())),
            )
            .map_err(e)?
            .label(format!("{} candidates", self.scores.len()))
            .legend(swatch(RGBColor(40, 90, 200), 6));
        chart
            .draw_series(LineSeries::new(
                self.front.points.iter().map(|&(a, b, _)| (a, b)),
                BLACK.stroke_width(3),
            ))
            .map_err(e)?
            .label("front: no candidate does better on both")
            .legend(swatch(BLACK, 3));
        chart
            .draw_series(
                self.front
                    .points
                    .iter()
                    .map(|&(a, b, _)| Circle::new((a, b), 7, BLACK.filled())),
            )
            .map_err(e)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// Draws `scores` (each candidate's capped scores on `front.claims`) and the front to `path`
/// (PNG) and beside it as SVG.
pub fn draw_score_front(
    path: &Path,
    scores: &[(f64, f64)],
    front: &ScoreFront,
    title: &str,
) -> Result<(), ReportError> {
    save(
        &ScoreFrontFigure {
            scores,
            front,
            title,
        },
        path,
    )
}
