//! `front.png` of `fre calibrate`: every candidate's scores on two conflicting claims, with
//! their front: a claim pair that no candidate meets together has no point at the origin.

use std::path::Path;

use plotters::prelude::*;

use super::style::{axes, canvas, chart, legend, plot_err, swatch};
use super::ReportError;
use crate::explore::calibrate::evidence::ScoreFront;
use crate::explore::calibrate::loss::SCORE_CAP;

/// Draws `scores` (each candidate's capped scores on `front.claims`) and the front.
pub fn draw_score_front(
    path: &Path,
    scores: &[(f64, f64)],
    front: &ScoreFront,
    title: &str,
) -> Result<(), ReportError> {
    let err = plot_err(path);
    let area = canvas(path, (1200, 1000))?;
    let range = -0.1..SCORE_CAP + 0.2;
    let mut chart = chart(&area, Some(title), range.clone(), range).map_err(&err)?;
    axes(
        &mut chart,
        &format!("{} score (tolerances missed; 0 = met)", front.claims[0]),
        &format!("{} score (tolerances missed; 0 = met)", front.claims[1]),
    )
    .map_err(&err)?;
    chart
        .draw_series(
            scores
                .iter()
                .map(|&(a, b)| Circle::new((a, b), 3, RGBColor(40, 90, 200).mix(0.3).filled())),
        )
        .map_err(|e| err(e.to_string()))?
        .label(format!("{} candidates", scores.len()))
        .legend(swatch(RGBColor(40, 90, 200), 6));
    chart
        .draw_series(LineSeries::new(
            front.points.iter().map(|&(a, b, _)| (a, b)),
            BLACK.stroke_width(3),
        ))
        .map_err(|e| err(e.to_string()))?
        .label("front: no candidate does better on both")
        .legend(swatch(BLACK, 3));
    chart
        .draw_series(
            front
                .points
                .iter()
                .map(|&(a, b, _)| Circle::new((a, b), 7, BLACK.filled())),
        )
        .map_err(|e| err(e.to_string()))?;
    legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    area.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
