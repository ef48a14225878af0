//! The reproduction report: PNG plots of runs and suites, and (later) results.json / report.md.

pub mod plots;

use std::path::PathBuf;

/// What went wrong writing a report artefact, naming the file.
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
}
