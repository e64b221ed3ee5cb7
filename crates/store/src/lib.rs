//! fre-store: what fre keeps on disk and reads back, apart from what it draws or says: the
//! records table's columns and its CSV/Parquet forms, one record as a JSON line, a sweep's
//! journal, a shard's parts and manifest (a grid's and a refined map's), points files, the
//! provenance every product carries, and the output folders fre writes whole or not at all.
//!
//! It sits on the explorer (a run's chunks, a study's identity, a shard's slice) and below the
//! report: it knows no plot and no claim of the paper.
//!
//! Output folders are written whole or not at all: files go to a staging folder beside the
//! target, which replaces the target only once every file is written (`output_dir`).

pub mod debris;
pub mod journal;
pub mod output_dir;
pub mod points_files;
pub mod provenance;
pub mod record_lines;
pub mod records_layout;
pub mod records_parquet;
pub mod refine_shard_files;
pub mod shard_files;

/// Errors of an output folder: one fre may not write, or a file it cannot write.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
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
}
