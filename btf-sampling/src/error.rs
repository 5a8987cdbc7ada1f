//! The crate's error type.

use std::path::PathBuf;

/// Errors of `btf-sampling`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The budget cannot be met by this model and sampling.
    #[error("infeasible budget: {0}")]
    Infeasible(String),
    /// A strategy name or parameter that is not known or out of range.
    #[error("invalid parameter: {0}")]
    Parameter(String),
    /// A sample-set file that does not parse or does not fit its model.
    #[error("{}: {what}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// The caller's progress sink asked to stop before a result existed.
    #[error("stopped by the caller before {0} had a result")]
    Stopped(String),
    /// A file-level problem.
    #[error(transparent)]
    Io(#[from] btf_core::Error),
    /// A numerical failure from the linear-algebra layer.
    #[error(transparent)]
    Linalg(#[from] btf_linalg::Error),
}

/// Result type of `btf-sampling`.
pub type Result<T> = std::result::Result<T, Error>;
