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
    /// Scene parameters out of range.
    #[error("invalid scene: {0}")]
    Scene(String),
    /// The caller's [`btf_core::Progress`] asked to stop.
    #[error("rendering was cancelled")]
    Cancelled,
}

/// Result type of `btf-render`.
pub type Result<T> = std::result::Result<T, Error>;
