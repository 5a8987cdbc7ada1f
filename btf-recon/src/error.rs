//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong while reconstructing or evaluating a BTF.
///
/// Shape mismatches inside the crate's own buffers are programmer errors (panics); this
/// enum covers what depends on the caller's data: a sample set the model cannot invert,
/// a measurement that does not fit the model, files that do not match.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// `MU` does not have full column rank, so `(MU)⁺ B̃` does not determine the
    /// coefficients. Every measured pair contributes `texels_per_pair` rows (p² for an
    /// ABTF), so at least `pairs_needed = ⌈k / p²⌉` well-placed pairs are needed.
    #[error(
        "the sample set cannot be inverted: MU is {rows}×{components} with numerical rank {rank} \
         (cutoff σ ≤ {rcond:e}·σmax); {pairs} pairs × {texels_per_pair} texel(s) per pair give {rows} rows \
         for {components} basis vectors, so at least {pairs_needed} pairs are needed{hint} \
         (or use ridge regularisation)"
    )]
    RankDeficient {
        /// Numerical rank of `MU`.
        rank: usize,
        /// Basis vectors `k`.
        components: usize,
        /// Rows of `MU` (`pairs · texels_per_pair`).
        rows: usize,
        /// Measured (light, view) pairs.
        pairs: usize,
        /// Rows each pair contributes: 1 (ABRDF) or p² (ABTF).
        texels_per_pair: usize,
        /// `⌈k / texels_per_pair⌉`.
        pairs_needed: usize,
        /// The relative cutoff used.
        rcond: f64,
        /// Either empty or ", and these are badly placed (enough rows, too little rank)".
        hint: &'static str,
    },
    /// A (light, view) index outside the model's samplings.
    #[error("pair ({light}, {view}) is outside the {lights}×{views} light×view sampling")]
    PairOutOfRange {
        /// Light index.
        light: usize,
        /// View index.
        view: usize,
        /// Lights of the sampling.
        lights: usize,
        /// Views of the sampling.
        views: usize,
    },
    /// The same (light, view) pair appears twice.
    #[error("pair ({light}, {view}) appears twice in the {what}")]
    DuplicatePair {
        /// Light index.
        light: usize,
        /// View index.
        view: usize,
        /// Where: "sample set" or "measurement".
        what: &'static str,
    },
    /// A pair of the sample set has no measured image.
    #[error("pair ({light}, {view}) of the sample set was not measured")]
    MissingPair {
        /// Light index.
        light: usize,
        /// View index.
        view: usize,
    },
    /// A measured image's direction is not within the tolerance of any direction of the
    /// model's sampling.
    #[error(
        "{}: its {which} direction (θ {theta_deg:.2}°, φ {phi_deg:.2}°) is {angle_deg:.2}° from the nearest \
         {which} direction of the model's sampling ({nearest}), more than the tolerance of {tolerance_deg:.2}°",
        image.display()
    )]
    UnmatchedDirection {
        /// The image (file name or label).
        image: PathBuf,
        /// "light" or "view".
        which: &'static str,
        /// Inclination of the image's direction, degrees.
        theta_deg: f64,
        /// Azimuth of the image's direction, degrees.
        phi_deg: f64,
        /// Index of the nearest sampling direction.
        nearest: usize,
        /// Angle to it, degrees.
        angle_deg: f64,
        /// The tolerance, degrees.
        tolerance_deg: f64,
    },
    /// Two images were matched to the same (light, view) pair.
    #[error("{} and {} both match pair ({light}, {view})", first.display(), second.display())]
    AmbiguousImages {
        /// The first image.
        first: PathBuf,
        /// The second image.
        second: PathBuf,
        /// Light index.
        light: usize,
        /// View index.
        view: usize,
    },
    /// The texture is smaller than one patch.
    #[error("a {width}×{height} texture holds no {patch}×{patch} patch")]
    TextureTooSmall {
        /// Texels per row.
        width: usize,
        /// Rows.
        height: usize,
        /// Patch edge.
        patch: usize,
    },
    /// A tile file that is malformed or does not belong with the others, with what is wrong.
    #[error("{}: {reason}", path.display())]
    Tile {
        /// The tile file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Data that do not fit together (samplings, channels, sizes): what was compared,
    /// what it should have been and what it was.
    #[error("{what}: expected {expected}, found {found}")]
    Mismatch {
        /// What was compared, e.g. `"reconstruct: measured values"`.
        what: &'static str,
        /// What fits.
        expected: String,
        /// What was given.
        found: String,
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
    /// From the model crate: what is not an I/O, linear-algebra, parameter or mismatch error
    /// (those arrive as this enum's own variants, whichever crate they passed through).
    #[error(transparent)]
    Model(btf_model::Error),
    /// From the sampling crate (sample-set files), flattened as [`Error::Model`] is.
    #[error(transparent)]
    Sampling(btf_sampling::Error),
    /// From the I/O crate.
    #[error(transparent)]
    Io(#[from] btf_core::Error),
    /// From the linear-algebra crate.
    #[error(transparent)]
    Linalg(#[from] btf_linalg::Error),
}

impl Error {
    /// An [`Error::Mismatch`].
    pub fn mismatch(what: &'static str, expected: impl ToString, found: impl ToString) -> Self {
        Error::Mismatch { what, expected: expected.to_string(), found: found.to_string() }
    }

    /// An [`Error::InvalidParameter`].
    pub fn invalid_parameter(what: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { what, reason: reason.into() }
    }
}

/// One failure, one variant: errors of the crates below are taken apart, so an I/O failure
/// is [`Error::Io`] whether it came through btf-model, btf-sampling or directly.
impl From<btf_model::Error> for Error {
    fn from(e: btf_model::Error) -> Self {
        match e {
            btf_model::Error::Io(e) => Error::Io(e),
            btf_model::Error::Linalg(e) => Error::Linalg(e),
            btf_model::Error::InvalidParameter { what, reason } => {
                Error::InvalidParameter { what, reason }
            }
            btf_model::Error::Mismatch { what, expected, found } => {
                Error::Mismatch { what, expected, found }
            }
            other => Error::Model(other),
        }
    }
}

impl From<btf_sampling::Error> for Error {
    fn from(e: btf_sampling::Error) -> Self {
        match e {
            btf_sampling::Error::Io(e) => Error::Io(e),
            btf_sampling::Error::Linalg(e) => Error::Linalg(e),
            btf_sampling::Error::InvalidParameter { what, reason } => {
                Error::InvalidParameter { what, reason }
            }
            btf_sampling::Error::Cancelled => Error::Cancelled,
            other => Error::Sampling(other),
        }
    }
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    /// An I/O failure, a bad parameter and a stop each arrive as one variant, whichever
    /// crate they passed through.
    #[test]
    fn errors_of_the_crates_below_are_flattened() {
        let io = || btf_core::Error::io("m.btf", std::io::Error::other("gone"));
        assert!(matches!(Error::from(btf_model::Error::Io(io())), Error::Io(_)));
        assert!(matches!(Error::from(btf_sampling::Error::Io(io())), Error::Io(_)));
        let bad = btf_model::Error::InvalidParameter { what: "fit", reason: "k = 0".into() };
        assert!(matches!(Error::from(bad), Error::InvalidParameter { what: "fit", .. }));
        let mismatch = btf_model::Error::mismatch("project: data rows", 4, 3);
        assert!(matches!(
            Error::from(mismatch),
            Error::Mismatch { what: "project: data rows", ref expected, ref found }
                if expected == "4" && found == "3"
        ));
        assert!(matches!(Error::from(btf_sampling::Error::Cancelled), Error::Cancelled));
        let other = btf_sampling::Error::Infeasible("no".into());
        assert!(matches!(Error::from(other), Error::Sampling(_)));
    }
}
