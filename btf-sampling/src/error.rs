//! The crate's error type.

use std::path::PathBuf;

/// Errors of `btf-sampling`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The budget cannot be met by this model and sampling.
    #[error("infeasible budget: {0}")]
    Infeasible(String),
    /// A parameter outside its valid range: which one, and why (with the offending value).
    #[error("{what}: invalid parameter: {reason}")]
    InvalidParameter {
        /// The parameter, or the operation it belongs to.
        what: &'static str,
        /// What is wrong, with the offending value.
        reason: String,
    },
    /// A sample-set file that does not parse or does not fit its model.
    #[error("{}: {what}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// The caller's progress sink asked to stop before a result existed.
    #[error("cancelled")]
    Cancelled,
    /// A file-level problem.
    #[error(transparent)]
    Io(#[from] btf_core::Error),
    /// A numerical failure from the linear-algebra layer.
    #[error(transparent)]
    Linalg(#[from] btf_linalg::Error),
}

impl Error {
    /// An [`Error::InvalidParameter`].
    pub fn invalid_parameter(what: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { what, reason: reason.into() }
    }
}

/// Result type of `btf-sampling`.
pub type Result<T> = std::result::Result<T, Error>;
