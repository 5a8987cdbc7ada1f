//! The crate's error type.

/// Everything that can go wrong in a decomposition or solve.
///
/// Shape mismatches (wrong inner dimension, a non-square matrix where a square one is
/// required, a right-hand side with the wrong number of rows) are programmer errors and
/// panic with `#[track_caller]` instead; this enum covers what depends on the *values*.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An iterative kernel (SVD, symmetric eigensolver) reached its iteration limit.
    #[error("{what}: no convergence on a {rows}×{cols} matrix")]
    NoConvergence {
        /// The operation that failed, e.g. `"thin_svd"`.
        what: &'static str,
        /// Rows of the input.
        rows: usize,
        /// Columns of the input.
        cols: usize,
    },
    /// The matrix does not have the rank the operation needs.
    #[error("{what}: numerical rank {rank}, but {needed} is needed")]
    RankDeficient {
        /// The operation that failed, e.g. `"solve_least_squares"`.
        what: &'static str,
        /// The numerical rank that was found (see the operation for the cutoff).
        rank: usize,
        /// The rank the operation needs (the number of columns for least squares).
        needed: usize,
    },
    /// The input holds a NaN or an infinity.
    #[error("{what}: non-finite value {value} at ({row}, {col})")]
    NonFinite {
        /// The operation and argument, e.g. `"thin_svd: a"`.
        what: &'static str,
        /// Row of the first non-finite entry found.
        row: usize,
        /// Column of the first non-finite entry found.
        col: usize,
        /// The offending value, widened to f64.
        value: f64,
    },
    /// A parameter is outside its valid range.
    #[error("{what}: invalid parameter: {reason}")]
    InvalidParameter {
        /// The operation, e.g. `"truncated_svd_randomized"`.
        what: &'static str,
        /// What was wrong, with the offending value.
        reason: String,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
