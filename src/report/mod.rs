//! Reports: `results.json` (versioned, deterministic apart from its timing section),
//! `report.md` against the published figures, and PNG plots.
pub mod plots;
use std::path::PathBuf;

/// What went wrong writing or reading a report artefact, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{path}: cannot create the output directory: {source}")]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: cannot draw or write the plot: {message}")]
    Plot { path: PathBuf, message: String },
    #[error("{path}: nothing to plot: {what}")]
    NothingToPlot { path: PathBuf, what: String },
    #[error("the embedded plot font (assets/fonts/DejaVuSans.ttf) is not a valid font file")]
    Font,
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a truckbench results file: {source}")]
    Parse { path: PathBuf, source: serde_json::Error },
    #[error("{path}: results schema version {found}, this build reads {expected}")]
    Schema { path: PathBuf, found: u32, expected: u32 },
    #[error("cannot serialise results: {0}")]
    Serialize(serde_json::Error),
    #[error("merge: {0}")]
    Merge(String),
    #[error("report formatting: {0}")]
    Format(String),
}
