//! `traces.png`: the time history of one run in four panels: speed with its target; the four
//! torques over the whole run; the same torques over the last pulses, where their shapes are
//! visible; every wall temperature and the core.

use std::path::Path;

use plotters::prelude::*;

use crate::figures::fonts::{ensure_registered, FAMILY};
use crate::figures::style::{axes, chart, legend, padded_range, plot_err, swatch, TITLE_SIZE};
use crate::ReportError;
use fre_model::trace::{Trace, TraceSample};

const WIDTH: u32 = 1600;
const HEIGHT: u32 = 1800;
/// How much of the end of the run the zoomed torque panel shows, s.
const ZOOM_SPAN: f64 = 0.25;

fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    padded_range(values, 0.06, 1e-6)
}

type Series<'a> = (&'a str, RGBColor, fn(&TraceSample) -> f64);

const TORQUES: [Series<'static>; 4] = [
    ("τ_th thermal", RGBColor(220, 80, 20), |s| s.tau_th),
    ("τ_EM electromagnetic", RGBColor(30, 90, 200), |s| s.tau_em),
    ("τ_fr friction", RGBColor(120, 120, 120), |s| s.tau_fr),
    ("τ_load load", RGBColor(20, 150, 60), |s| s.tau_load),
];

/// Draws `traces.png` for a run whose target speed is `omega_target`.
pub fn draw_traces(
    path: &Path,
    trace: &Trace,
    omega_target: f64,
    title: &str,
) -> Result<(), ReportError> {
    ensure_registered();
    let err = plot_err(path);
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    // A top margin first: `titled` puts the caption's top at the area's edge, where the
    // ascenders were cut off.
    let root = root
        .margin(16, 0, 0, 0)
        .titled(title, (FAMILY, TITLE_SIZE + 4))
        .map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((4, 1));
    let samples = &trace.samples;
    let t_end = samples.last().map(|s| s.t).unwrap_or(1.0).max(1e-9);

    // Speed.
    {
        let (lo, hi) = range_of(samples.iter().map(|s| s.omega).chain([omega_target, 0.0]));
        let mut chart = chart(&panels[0], Some("Rotor speed"), 0.0..t_end, lo..hi).map_err(&err)?;
        axes(&mut chart, "time t (s)", "ω (rad/s)").map_err(&err)?;
        let blue = RGBColor(30, 90, 200);
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|s| (s.t, s.omega)),
                blue.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?
            .label("ω rotor speed")
            .legend(swatch(blue, 3));
        chart
            .draw_series(LineSeries::new(
                [(0.0, omega_target), (t_end, omega_target)],
                BLACK.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?
            .label("ω_target")
            .legend(swatch(BLACK, 3));
        legend(&mut chart, SeriesLabelPosition::LowerRight).map_err(&err)?;
    }

    // Torques, whole run and zoomed on the end.
    let zoom_from = (t_end - ZOOM_SPAN).max(0.0);
    for (panel, (from, caption)) in panels[1..3].iter().zip([
        (0.0, "Torques, whole run".to_string()),
        (
            zoom_from,
            format!("Torques, last {ZOOM_SPAN} s (pulse shapes)"),
        ),
    ]) {
        let shown: Vec<&TraceSample> = samples.iter().filter(|s| s.t >= from).collect();
        let (lo, hi) = range_of(
            shown
                .iter()
                .flat_map(|s| TORQUES.iter().map(move |(_, _, f)| f(s))),
        );
        let mut chart = chart(panel, Some(&caption), from..t_end, lo..hi).map_err(&err)?;
        axes(&mut chart, "time t (s)", "torque (N m)").map_err(&err)?;
        for (name, color, f) in TORQUES {
            chart
                .draw_series(LineSeries::new(
                    shown.iter().map(|s| (s.t, f(s))),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(e.to_string()))?
                .label(name)
                .legend(swatch(color, 3));
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    }

    // Temperatures.
    {
        let (lo, hi) = range_of(
            samples
                .iter()
                .flat_map(|s| s.t_wall.iter().copied().chain([s.t_core])),
        );
        let mut chart = chart(
            &panels[3],
            Some("Wall and core temperatures"),
            0.0..t_end,
            lo..hi,
        )
        .map_err(&err)?;
        axes(&mut chart, "time t (s)", "temperature (°C)").map_err(&err)?;
        for i in 0..trace.n_chambers {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    samples.iter().map(|s| (s.t, s.t_wall[i])),
                    color.stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?
                .label(format!("T_{} wall", i + 1))
                .legend(swatch(color, 3));
        }
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|s| (s.t, s.t_core)),
                BLACK.stroke_width(3),
            ))
            .map_err(|e| err(e.to_string()))?
            .label("T_core")
            .legend(swatch(BLACK, 3));
        legend(&mut chart, SeriesLabelPosition::LowerRight).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
