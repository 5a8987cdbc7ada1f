//! Fitting the model of a material cluster (method.md §3): per material and channel an
//! eigenspace, each written as a checkpoint, then one [`BlockMerge`](crate::BlockMerge) per
//! channel.
//!
//! Materials stream one at a time from a [`MaterialSource`]; only one material (and, per
//! channel, its one data matrix) is in memory, plus per channel the
//! merged basis so far (at most `2·keep` columns, or `keep` and the widest model).
//! Materials stored as factors (DFMF) are fitted from the factors without their product
//! (see [`fit_material`]).
//! Parallelism is one level only: materials are fitted one after the other and the big
//! matrix products inside each fit use the rayon pool (btf-linalg).
//!
//! Three ways to run it, with the same result:
//! - [`fit_cluster`]: everything in one process; with a checkpoint folder an interrupted
//!   run resumes where it stopped;
//! - [`fit_material`] per material as independent jobs (a batch scheduler's job array)
//!   writing into one checkpoint folder, then [`merge_checkpoints`].

mod assemble;
mod checkpoint;
mod material;
mod merge;
mod params;
mod run;

pub use checkpoint::{CHECKPOINT_FORMAT, Checkpoint, stale_checkpoints};
pub use material::{MaterialFit, fit_material};
pub use merge::merge_checkpoints;
pub use params::ClusterFitParams;
pub use run::{FitOutcome, fit_cluster};
