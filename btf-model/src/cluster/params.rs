//! The parameters of a cluster fit, their check, and what of them a checkpoint records.

use std::path::PathBuf;

use btf_color::ModelChannel;
use serde::{Deserialize, Serialize};

use crate::{Error, Fitter, ModelKind, Result};

/// Parameters of a cluster fit. Defaults (`ClusterFitParams::default()`), from the paper:
/// - `kind`: ABTF with 3×3 patches;
/// - `components`: 200 for log Y, 100 each for U/Y and V/Y per material (ABRDF the same);
/// - `keep`: 2048 components after the merge;
/// - `fitter`: [`Fitter::default`] (the randomized SVD, see ARCHITECTURE.md);
/// - `seed`: 0 (each material and channel gets its own seed derived from it);
/// - `mean`: `false` (no mean subtraction, method.md §3);
/// - `checkpoint_dir`: `None` (no checkpoints, no resume).
///
/// Built with [`ClusterFitParams::new`] and the setters (each takes and returns the
/// parameters), then [`fit`](ClusterFitParams::fit) (or the stoppable [`fit_cluster`](crate::fit_cluster)); the fields stay public for reading
/// and for changing one of an existing set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ClusterFitParams {
    /// ABRDF or ABTF (with patch size); ABTF fits use non-overlapping patches.
    pub kind: ModelKind,
    /// Components fitted per material, per channel (`ModelChannel::ALL` order).
    pub components: [usize; 3],
    /// Components kept after merging.
    pub keep: usize,
    /// The per-material fitting method.
    pub fitter: Fitter,
    /// Seed of all random starts and sketches.
    pub seed: u64,
    /// Fit centred data and merge with Hall et al.'s mean update.
    pub mean: bool,
    /// Where per-(material, channel) checkpoints go; not part of the recorded parameters.
    #[serde(skip)]
    pub checkpoint_dir: Option<PathBuf>,
}

impl Default for ClusterFitParams {
    fn default() -> Self {
        ClusterFitParams {
            kind: ModelKind::Abtf { patch: 3 },
            components: [200, 100, 100],
            keep: 2048,
            fitter: Fitter::default(),
            seed: 0,
            mean: false,
            checkpoint_dir: None,
        }
    }
}

impl ClusterFitParams {
    /// The defaults (listed on the type) for a model of `kind`.
    pub fn new(kind: ModelKind) -> Self {
        ClusterFitParams { kind, ..ClusterFitParams::default() }
    }

    /// Components fitted per material for log Y, U/Y and V/Y.
    pub fn components(mut self, components: [usize; 3]) -> Self {
        self.components = components;
        self
    }

    /// Components kept after merging.
    pub fn keep(mut self, keep: usize) -> Self {
        self.keep = keep;
        self
    }

    /// The per-material fitting method.
    pub fn fitter(mut self, fitter: Fitter) -> Self {
        self.fitter = fitter;
        self
    }

    /// Seed of all random starts and sketches.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Whether to fit centred data (Hall et al.'s mean update when merging).
    pub fn mean(mut self, mean: bool) -> Self {
        self.mean = mean;
        self
    }

    /// Where per-(material, channel) checkpoints go: a rerun resumes from them.
    pub fn checkpoint_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.checkpoint_dir = Some(dir.into());
        self
    }

    /// Checks the parameters once.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for zero components, `keep == 0`, patch size 0, or
    /// invalid fitter parameters.
    pub fn check(&self) -> Result<()> {
        let bad = |reason: String| Err(Error::InvalidParameter { what: "cluster fit", reason });
        if self.components.contains(&0) {
            return bad(format!("components must be >= 1 per channel, got {:?}", self.components));
        }
        if self.keep == 0 {
            return bad("keep must be >= 1".into());
        }
        if self.kind.patch() == 0 {
            return bad("patch size must be >= 1".into());
        }
        self.fitter.check()
    }

    /// What must agree between a checkpoint and a run that reuses it.
    pub(super) fn fingerprint(&self, channel: ModelChannel) -> serde_json::Value {
        serde_json::json!({
            "kind": self.kind,
            "components": self.components[channel.index()],
            "fitter": self.fitter,
            "seed": self.seed,
            "mean": self.mean,
        })
    }

    /// The seed of one material's channel: a SplitMix64 mix of the run's seed, the
    /// material index and the channel, so shards reproduce the single-process run.
    pub(super) fn seed_for(&self, index: usize, channel: ModelChannel) -> u64 {
        let mut z = self
            .seed
            .wrapping_add((index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .wrapping_add(channel.index() as u64 + 1);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}
