//! `bench.png`: instance-steps per second against instance count, one line per backend.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::prelude::*;

use crate::figures::fonts::{ensure_registered, FAMILY};
use crate::figures::style::swatch;
use crate::ReportError;
use fre_explore::bench::BenchPoint;

pub fn draw_bench(path: &Path, points: &[BenchPoint], title: &str) -> Result<(), ReportError> {
    ensure_registered();
    let err = |e: String| ReportError::Plot {
        path: path.to_path_buf(),
        message: e,
    };
    let root = BitMapBackend::new(path, (1400, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (n_lo, n_hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.instances as f64), hi.max(p.instances as f64))
    });
    let (r_lo, r_hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (
            lo.min(p.instance_steps_per_second),
            hi.max(p.instance_steps_per_second),
        )
    });
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 30))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(110)
        .build_cartesian_2d(
            (n_lo / 1.5..n_hi * 1.5).log_scale(),
            (r_lo / 2.0..r_hi * 2.0).log_scale(),
        )
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("instances")
        .y_desc("instance-steps per second")
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .axis_desc_style((FAMILY, 24))
        .label_style((FAMILY, 20))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let mut by_backend: BTreeMap<&str, Vec<&BenchPoint>> = BTreeMap::new();
    for p in points {
        by_backend.entry(&p.backend).or_default().push(p);
    }
    for (i, (name, pts)) in by_backend.into_iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let series: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| (p.instances as f64, p.instance_steps_per_second))
            .collect();
        chart
            .draw_series(LineSeries::new(series.clone(), color.stroke_width(3)))
            .map_err(|e| err(e.to_string()))?
            .label(name.to_string())
            .legend(swatch(color, 3));
        chart
            .draw_series(
                series
                    .into_iter()
                    .map(|xy| Circle::new(xy, 6, color.filled())),
            )
            .map_err(|e| err(e.to_string()))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 22))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
