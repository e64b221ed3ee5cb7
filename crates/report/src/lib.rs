//! What a run leaves behind: the printed table, JSON/CSV files and plots.
//!
//! Output folders are written whole or not at all: files go to a staging folder beside the
//! target, which replaces the target only once every file is written.

pub mod bench_plot;
pub mod calibration_files;
pub mod calibration_plot;
pub mod claim_text;
pub mod debris;
pub mod decision_files;
pub mod decision_plots;
pub mod eval_products;
pub mod explorer;
pub mod fonts;
pub mod journal;
pub mod output_dir;
pub mod params_table;
pub mod points_files;
pub mod products;
pub mod progress;
pub mod provenance;
pub mod readme;
pub mod readme_results;
pub mod record_lines;
pub mod records_layout;
pub mod records_parquet;
pub mod records_writer;
pub mod refine_files;
pub mod refine_plots;
pub mod refine_products;
pub mod refine_shard_files;
pub mod reproduction;
pub mod run_files;
pub mod shard_files;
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
    #[error("cannot write {path}: {source}")]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not a folder: give --out a folder (new, empty, or one fre wrote)")]
    NotAFolder { path: std::path::PathBuf },
    #[error(
        "{path} exists and holds files fre did not write (such as `{example}`), and fre never \
         deletes those: give --out a new or empty folder, or one fre wrote (it lists its files \
         in .fre-files)"
    )]
    Foreign {
        path: std::path::PathBuf,
        example: String,
    },
    #[error(
        "{path} is not a folder fre may write: {reason}; fre never deletes a file it did not \
         write, and reads its {manifest} only as plain names of files in the folder",
        manifest = output_dir::MANIFEST
    )]
    ForeignManifest {
        path: std::path::PathBuf,
        reason: String,
    },
    #[error(
        "{path} holds the products of another study ({theirs}), which {ours} would replace: \
         fre replaces a folder's products only with the same study's; give --out another \
         folder (or move that one away yourself)"
    )]
    OtherStudy {
        path: std::path::PathBuf,
        theirs: String,
        ours: String,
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
