/// Errors of `btf-synth`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter outside its valid range: which one, and why (with the offending value).
    #[error("{what}: invalid parameter: {reason}")]
    InvalidParameter {
        /// The parameter, or the operation it belongs to.
        what: &'static str,
        /// What is wrong, with the offending value.
        reason: String,
    },
    /// An unknown class id.
    #[error("unknown material class {given:?} (known: {known})")]
    UnknownClass {
        /// What was given.
        given: String,
        /// The valid ids, space-separated.
        known: String,
    },
    /// An embedded photograph could not be decoded.
    #[error("embedded texture {name}: {what}")]
    Photo {
        /// The texture's file name.
        name: &'static str,
        /// The decoder's message.
        what: String,
    },
    /// The caller's progress sink asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// Allocating or building the BTF failed (size limits).
    #[error(transparent)]
    Io(#[from] btf_core::Error),
}

impl Error {
    /// An [`Error::InvalidParameter`].
    pub fn invalid_parameter(what: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { what, reason: reason.into() }
    }
}

/// Result type of `btf-synth`.
pub type Result<T> = std::result::Result<T, Error>;
