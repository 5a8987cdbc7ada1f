//! How Algorithm 1 follows `κ` of its selection as it swaps pairs: the tracker contract and
//! the reference tracker (the fast one is `fast.rs`).

use std::sync::Arc;

use crate::{PairRows, Result};

/// Evaluates `κ` of the current selection with one slot replaced.
pub(crate) trait KappaTracker: Send {
    /// `κ` of the current selection.
    fn kappa(&self) -> f64;
    /// `κ` of the selection with `slot` replaced by pair `added` (remembered for commit).
    fn propose(&mut self, slot: usize, added: usize) -> Result<f64>;
    /// Makes the last proposal the current selection.
    fn commit(&mut self) -> Result<()>;
    /// Inertia evaluations made so far (the fast tracker's unit of work; none for the
    /// reference).
    fn evaluations(&self) -> usize {
        0
    }
    /// Tuning of the fast tracker (columns of pending updates before a rebase).
    fn set_pending_limit(&mut self, _limit: usize) -> Result<()> {
        Ok(())
    }
}

/// The reference tracker: singular values of the measured basis at every proposal.
pub(crate) struct NaiveKappa {
    rows: Arc<PairRows>,
    selected: Vec<usize>,
    kappa: f64,
    pending: Option<(usize, usize, f64)>,
}

impl NaiveKappa {
    pub(crate) fn new(rows: Arc<PairRows>, selected: &[usize]) -> Result<Self> {
        let kappa = rows.kappa_svd(selected)?;
        Ok(NaiveKappa { rows, selected: selected.to_vec(), kappa, pending: None })
    }
}

impl KappaTracker for NaiveKappa {
    fn kappa(&self) -> f64 {
        self.kappa
    }
    fn propose(&mut self, slot: usize, added: usize) -> Result<f64> {
        let old = std::mem::replace(&mut self.selected[slot], added);
        let k = self.rows.kappa_svd(&self.selected);
        self.selected[slot] = old;
        let k = k?;
        self.pending = Some((slot, added, k));
        Ok(k)
    }
    fn commit(&mut self) -> Result<()> {
        if let Some((slot, added, k)) = self.pending.take() {
            self.selected[slot] = added;
            self.kappa = k;
        }
        Ok(())
    }
}
