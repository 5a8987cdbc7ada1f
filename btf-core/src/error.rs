use std::path::PathBuf;

/// Errors of `btf-io`: each names the file and, for malformed data, the byte offset.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing failed at the operating-system level.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is not what its signature or header claims.
    #[error("{}: invalid file at byte {offset}: {what}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Byte offset of the offending field.
        offset: u64,
        /// What is wrong.
        what: String,
    },
    /// A valid file using a feature this crate does not implement.
    #[error("{}: unsupported: {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The feature.
        what: String,
    },
    /// The data would need more memory than the configured [`crate::Limits`] allow.
    #[error(
        "{context}: needs {needed} bytes, more than the {limit} bytes this machine allows (available memory and address space); read a part of it (a crop, fewer components: --crop, --components)"
    )]
    TooLarge {
        /// What was about to be allocated (file name or description).
        context: String,
        /// Bytes needed.
        needed: u64,
        /// The limit.
        limit: u64,
    },
    /// An output refused because writing it would destroy or corrupt something else (a
    /// folder holding files this tool did not write, an input of the same run).
    #[error("{}: refused: {what}", path.display())]
    Refused {
        /// The output.
        path: PathBuf,
        /// Why.
        what: String,
    },
    /// A parameter or argument that does not fit the data (a crop outside the texture, an
    /// index out of range): which one, and why (with the offending value).
    #[error("{what}: invalid parameter: {reason}")]
    InvalidParameter {
        /// The parameter, or the operation it belongs to.
        what: &'static str,
        /// What is wrong, with the offending value.
        reason: String,
    },
    /// A (light, view) pair outside the sampling it indexes.
    #[error("pair {index} = [{light}, {view}] is outside the {lights}×{views} light×view sampling")]
    PairOutOfRange {
        /// Its position in the list.
        index: usize,
        /// Light index.
        light: usize,
        /// View index.
        view: usize,
        /// Lights of the sampling.
        lights: usize,
        /// Views of the sampling.
        views: usize,
    },
    /// A (light, view) pair listed a second time.
    #[error("pair {index} = [{light}, {view}] appears twice")]
    DuplicatePair {
        /// The position of its second appearance.
        index: usize,
        /// Light index.
        light: usize,
        /// View index.
        view: usize,
    },
    /// A colour model problem.
    #[error(transparent)]
    Color(#[from] btf_color::Error),
}

/// Result type of `btf-io`.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::InvalidParameter`].
    pub fn invalid_parameter(what: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { what, reason: reason.into() }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    /// The error with `path` named in it, for errors that carry only a description
    /// ([`Error::TooLarge`] of a buffer sized by the file); others are returned as they are.
    #[must_use]
    pub fn naming(self, path: &std::path::Path) -> Self {
        match self {
            Error::TooLarge { context, needed, limit }
                if !context.contains(&path.display().to_string()) =>
            {
                Error::TooLarge { context: format!("{}: {context}", path.display()), needed, limit }
            }
            other => other,
        }
    }

    /// An [`Error::Invalid`] for `path` at `offset`.
    pub fn invalid(path: impl Into<PathBuf>, offset: u64, what: impl Into<String>) -> Self {
        Error::Invalid { path: path.into(), offset, what: what.into() }
    }
}
