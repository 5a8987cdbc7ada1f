//! Streams of materials: the fitting code takes materials one at a time from a source, so a
//! database never needs to sit on disk or in memory whole.

use crate::{Btf, Result};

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
}
