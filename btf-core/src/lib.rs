//! The data model of a measured material and the contracts the sparse-btf crates share.
//!
//! A [`Btf`] holds `W×H` texels, a light and a view [`Sampling`] and per channel the
//! matrix `B ∈ R^{n×m}`: `n = views·lights` direction pairs (row `v·nL + l`, light
//! fastest, as the Bonn files), `m = W·H` texels (`y·W + x`). Design decision: one texel's
//! ABRDF is contiguous, so a channel is a column-major `n×m` matrix that linear-model code
//! can view without a copy.
//!
//! A [`Pair`] is one (light, view) pair with its row, a [`PairSet`] a validated set of them.
//! Beside the data: [`Progress`] (how long work reports and is stopped: [`Flow::Stop`] is
//! the one cancellation signal), [`Limits`] (every allocation sized by input is checked
//! first), [`MaterialSource`] (materials loaded one at a time, for fits that never hold a
//! database), [`write_atomic`] and [`TempFolder`] (outputs appear complete or not at all)
//! and one [`Error`]. The file formats are btf-io's; this crate reads and writes no format.
//!
//! ```
//! use btf_core::{Btf, Limits, Sampling};
//! let dome = Sampling::regular_hemisphere(3, 6);
//! let mut btf = Btf::zeros(4, 2, vec!["R".into(), "G".into(), "B".into()],
//!     dome.clone(), dome, &Limits::default()).unwrap();
//! btf.abrdf_mut(0, 1, 1).fill(0.5);
//! assert_eq!(btf.abrdf(0, 1, 1).len(), btf.pairs());
//! assert_eq!(btf.channel_matrix(0).dim(), (btf.pairs(), 8));
//! ```

mod atomic;
mod btf;
mod direction;
mod error;
mod factors;
mod input;
mod pair;
mod progress;
mod sampling;
mod source;

pub use atomic::{
    TempFolder, is_temporary, list_files, remove_temporaries, write_atomic, write_atomic_with,
};
pub use btf::{Btf, Limits, Metadata};
pub use direction::Direction;
pub use error::{Error, Result};
pub use factors::{ChannelFactors, DfmfFactors};
pub use input::{is_input, note_input, open_input, protect_inputs};
pub use pair::{Pair, PairSet, product_rows};
pub use progress::{Flow, NoProgress, Progress};
pub use sampling::Sampling;
pub use source::{MaterialSet, MaterialSource, file_fingerprint};
