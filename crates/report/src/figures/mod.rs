//! The figures, each a `Figure` drawn once for PNG and SVG: `style` (what every plot shares,
//! the `Figure` trait), `fonts` (the shipped font), and one file per command's plots.

pub mod bench_plot;
pub mod calibration_plot;
pub mod decision_plots;
pub mod fonts;
pub mod refine_plots;
pub mod style;
pub mod sweep_plots;
pub mod trace_plot;
