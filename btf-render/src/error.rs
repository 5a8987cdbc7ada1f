/// Errors of `btf-render`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A sampling that cannot be triangulated.
    #[error("sampling {name}: {what}")]
    Sampling {
        /// The sampling's name.
        name: String,
        /// What is wrong (coinciding or below-horizon directions).
        what: String,
    },
    /// A BTF this renderer cannot shade (channels other than linear RGB or one grey channel).
    #[error("cannot render this BTF: {what}")]
    Unsupported {
        /// What is wrong.
        what: String,
    },
    /// A parameter outside its valid range: which one, and why (with the offending value).
    #[error("{what}: invalid parameter: {reason}")]
    InvalidParameter {
        /// The parameter, or the operation it belongs to.
        what: &'static str,
        /// What is wrong, with the offending value.
        reason: String,
    },
    /// The caller's progress sink asked to stop.
    #[error("cancelled")]
    Cancelled,
}

impl Error {
    /// An [`Error::InvalidParameter`].
    pub fn invalid_parameter(what: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { what, reason: reason.into() }
    }
}

/// Result type of `btf-render`.
pub type Result<T> = std::result::Result<T, Error>;
