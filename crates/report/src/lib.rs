//! What a run leaves behind: the printed table, JSON/CSV files and plots. Writing a folder
//! and the files kept on disk are `fre_store`'s; this crate draws and words them.

pub mod explorer;
pub mod figures;
pub mod products;
pub mod text;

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
