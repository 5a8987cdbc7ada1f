//! Streams of materials: the fitting code takes materials one at a time from a source, so a
//! database never needs to sit on disk or in memory whole.

use crate::{Btf, DfmfFactors, Result};

/// An indexed collection of materials, loaded (or generated) one at a time on demand.
///
/// Indexed rather than a plain iterator so that a fit can resume at material `i` and a
/// batch job can take material `i` alone. Implemented by the procedural database
/// (`btf-synth`) and by lists of files.
pub trait MaterialSource: Send + Sync {
    /// Number of materials.
    fn len(&self) -> usize;

    /// Whether the source is empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A stable, file-name-safe name of material `index` (e.g. `gravel03`).
    fn name(&self, index: usize) -> String;

    /// Loads or generates material `index` as linear RGB.
    fn load(&self, index: usize) -> Result<Btf>;

    /// Material `index` as stored factors of its colour-model-11 channels, if the source
    /// has them: `Some(f)` promises that channel `c` of `load(index)` after
    /// `Btf::encode_model11` (or as loaded, if already model 11) is
    /// `f.planes[c].u · f.planes[c].sxvᵀ` up to rounding, at `f`'s samplings and size, so a
    /// fit can work on the factors without forming the `n×m` product. The default is
    /// `Ok(None)` (only the dense `load`); [`crate::FileSource`] offers DFMF model-11 files.
    fn load_factors(&self, index: usize) -> Result<Option<DfmfFactors>> {
        let _ = index;
        Ok(None)
    }
}
