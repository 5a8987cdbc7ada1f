/// Errors of `btf-synth`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A material specification, map or option that cannot be rendered (what is wrong).
    #[error("invalid material: {0}")]
    Spec(String),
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

/// Result type of `btf-synth`.
pub type Result<T> = std::result::Result<T, Error>;
