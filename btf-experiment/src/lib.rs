//! The paper's experiment (den Brok et al., Tables 1 and 2, figures 3b and 4) on a material
//! database: per class, fit an ABRDF and an ABTF cluster model on the training materials,
//! choose the parabolic-map and the optimised (Algorithm 1) samplings, simulate the sparse
//! measurement of the held-out material, reconstruct it, and report projection and
//! reconstruction errors, times and peak memory.
//!
//! Key design decision: a [`Preset`] fixes every size of the experiment (crop, angular
//! sampling, basis sizes, budgets), so a run is reproducible from its name and seed; the
//! scales are chosen so that `quick` runs in minutes on a laptop and `paper` is the
//! paper's own scale. This crate only orchestrates: the numerics live in `btf-model`,
//! `btf-sampling` and `btf-recon`, and it never prints (results are returned and written
//! as files).

mod figures;
mod font;
mod plot;
mod png_text;
mod preset;
mod report;
mod run;
mod sheet;
mod stage;
mod strategies;

pub use figures::{
    DIFFERENCE_SCALE, FIGURE4_ORDER, Figure4, plot_difference, plot_errors, plot_lines,
    plot_samples,
};
pub use font::FONT_FAMILY;
pub use plot::{log_ticks, nice_ticks, tick_label};
pub use preset::{PAPER_TABLE1, PAPER_TABLE2, Preset};
pub use report::{ClassOrigin, ExperimentReport, write_report};
pub use run::{
    CLASS_RESULT_VERSION, ClassResult, SamplingResult, SweepPoint, run_class, run_experiment,
    sweep_budgets,
};
pub use sheet::write_contact_sheet;
pub use stage::{StageStat, Stopwatch};
pub use strategies::{
    DEFAULT_STRATEGIES, STRATEGY_CHOICES, Skipped, StrategiesParams, StrategiesReport, StrategyRow,
    compare_strategies,
};

/// Errors of an experiment run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// File or data problem, whichever crate it passed through.
    #[error(transparent)]
    Io(#[from] btf_core::Error),
    /// A numerical failure, whichever crate it passed through.
    #[error(transparent)]
    Linalg(#[from] btf_linalg::Error),
    /// Database generation failed.
    #[error(transparent)]
    Synth(btf_synth::Error),
    /// Fitting failed.
    #[error(transparent)]
    Model(btf_model::Error),
    /// Sampling failed.
    #[error(transparent)]
    Sampling(btf_sampling::Error),
    /// Reconstruction failed.
    #[error(transparent)]
    Recon(btf_recon::Error),
    /// Rendering failed.
    #[error(transparent)]
    Render(btf_render::Error),
    /// A figure could not be drawn.
    #[error("figure {path}: {what}")]
    Figure {
        /// The figure file.
        path: String,
        /// What went wrong.
        what: String,
    },
    /// The caller's progress sink asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// A parameter outside its valid range: which one, and why (with the offending value).
    #[error("{what}: invalid parameter: {reason}")]
    InvalidParameter {
        /// The parameter, or the operation it belongs to.
        what: &'static str,
        /// What is wrong, with the offending value.
        reason: String,
    },
    /// Data that do not fit together, from the model or reconstruction crate: what was
    /// compared, what it should have been and what it was.
    #[error("{what}: expected {expected}, found {found}")]
    Mismatch {
        /// What was compared.
        what: &'static str,
        /// What fits.
        expected: String,
        /// What was given.
        found: String,
    },
}

// One failure, one variant: an I/O failure is `Io`, a stop `Cancelled` and a bad parameter
// `InvalidParameter`, whichever crate below they came through.
impl From<btf_synth::Error> for Error {
    fn from(e: btf_synth::Error) -> Self {
        match e {
            btf_synth::Error::Io(e) => Error::Io(e),
            btf_synth::Error::Cancelled => Error::Cancelled,
            btf_synth::Error::InvalidParameter { what, reason } => {
                Error::InvalidParameter { what, reason }
            }
            other => Error::Synth(other),
        }
    }
}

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
            btf_sampling::Error::Cancelled => Error::Cancelled,
            btf_sampling::Error::InvalidParameter { what, reason } => {
                Error::InvalidParameter { what, reason }
            }
            other => Error::Sampling(other),
        }
    }
}

impl From<btf_recon::Error> for Error {
    fn from(e: btf_recon::Error) -> Self {
        match e {
            btf_recon::Error::Io(e) => Error::Io(e),
            btf_recon::Error::Linalg(e) => Error::Linalg(e),
            btf_recon::Error::Cancelled => Error::Cancelled,
            btf_recon::Error::InvalidParameter { what, reason } => {
                Error::InvalidParameter { what, reason }
            }
            btf_recon::Error::Mismatch { what, expected, found } => {
                Error::Mismatch { what, expected, found }
            }
            btf_recon::Error::Model(e) => e.into(),
            btf_recon::Error::Sampling(e) => e.into(),
            other => Error::Recon(other),
        }
    }
}

impl From<btf_render::Error> for Error {
    fn from(e: btf_render::Error) -> Self {
        match e {
            btf_render::Error::Cancelled => Error::Cancelled,
            btf_render::Error::InvalidParameter { what, reason } => {
                Error::InvalidParameter { what, reason }
            }
            other => Error::Render(other),
        }
    }
}

impl Error {
    /// An [`Error::InvalidParameter`].
    pub fn invalid_parameter(what: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { what, reason: reason.into() }
    }
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    /// A mismatch or a numerical failure arrives as one variant, whether it came straight
    /// from the model crate or through the reconstruction crate.
    #[test]
    fn errors_of_the_crates_below_are_flattened() {
        let mismatch = || btf_model::Error::mismatch("project: data rows", 4, 3);
        assert!(matches!(
            Error::from(mismatch()),
            Error::Mismatch { what: "project: data rows", .. }
        ));
        let through = btf_recon::Error::from(mismatch());
        assert!(matches!(Error::from(through), Error::Mismatch { what: "project: data rows", .. }));
        let linalg = || btf_linalg::Error::NoConvergence { what: "thin_svd", rows: 2, cols: 2 };
        assert!(matches!(Error::from(btf_model::Error::Linalg(linalg())), Error::Linalg(_)));
        assert!(matches!(Error::from(btf_recon::Error::Linalg(linalg())), Error::Linalg(_)));
        let cancelled = btf_recon::Error::from(btf_sampling::Error::Cancelled);
        assert!(matches!(Error::from(cancelled), Error::Cancelled));
    }
}
