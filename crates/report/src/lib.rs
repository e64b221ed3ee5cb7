//! What a run leaves behind: the printed table, JSON/CSV files and plots. Writing a folder
//! and the files kept on disk are `fre_store`'s; this crate draws and words them.

pub mod bench_plot;
pub mod calibration_files;
pub mod calibration_plot;
pub mod claim_text;
pub mod decision_files;
pub mod decision_plots;
pub mod decision_text;
pub mod eval_products;
pub mod explorer;
pub mod fonts;
pub mod params_table;
pub mod products;
pub mod progress;
pub mod readme;
pub mod readme_results;
pub mod records_writer;
pub mod refine_files;
pub mod refine_plots;
pub mod refine_products;
pub mod reproduction;
pub mod run_files;
pub mod style;
pub mod sweep_files;
pub mod sweep_plots;
pub mod sweep_products;
pub mod sweep_text;
pub mod table;
pub mod trace_plot;

/// Errors while writing results.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// An output folder's error (`fre_store::output_dir`).
    #[error(transparent)]
    Store(#[from] fre_store::StoreError),
    #[error("cannot write {path}: {source}")]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} not drawn: {message}")]
    Undrawable {
        path: std::path::PathBuf,
        message: String,
    },
    #[error("cannot draw {path}: {message}")]
    Plot {
        path: std::path::PathBuf,
        message: String,
    },
    #[error("cannot encode {what} as JSON: {source}")]
    Json {
        what: &'static str,
        #[source]
        source: serde_json::Error,
    },
}
