//! Algorithm 1 of the paper (after Matusik et al. 2003): random swaps kept only when the
//! condition number does not increase.
//!
//! The random sequence is fixed by the seed and independent of the method: a ChaCha8
//! stream draws the start (a partial Fisher–Yates shuffle of the `n` pairs, the first
//! `ns` selected, so the rows are distinct), then per step a slot `0..ns` of the current
//! selection and an unused pair (uniform over the `n − ns` unused ones). The proposal is
//! kept iff `κ_new ≤ κ_old` ("does not increase"). [`Alg1Method::Naive`] evaluates `κ`
//! with one f64 SVD of `(I⊗M)U` per step; [`Alg1Method::Fast`] with the eigen-update of
//! the Gram matrix (see the crate docs); both see the same proposals in the same order.
//!
//! Stopping rule: after `steps` proposals (default 2000), or earlier once `patience`
//! proposals in a row were rejected (off by default), or when the caller's progress
//! sink says stop.

use std::sync::Arc;

use btf_core::{Flow, Progress};
use btf_model::LinearModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::fast::FastKappa;
use crate::kappa::{KappaTracker, NaiveKappa};
use crate::{Budget, MeasurementStrategy, PairRows, Result, SampleSet, StrategyParams};

/// Default step limit of Algorithm 1.
pub const DEFAULT_STEPS: usize = 2000;

/// How Algorithm 1 evaluates the condition number of a proposal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Alg1Method {
    /// The reference: singular values of the `ns·p² × k` matrix, in f64, every step.
    Naive,
    /// Eigen-update of the `k×k` Gram matrix: same decisions, far cheaper steps.
    Fast,
}

/// What one step of Algorithm 1 did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The slot of the selection that was offered for replacement.
    pub slot: usize,
    /// The pair in that slot before the step.
    pub removed: usize,
    /// The unused pair offered in its place.
    pub added: usize,
    /// `κ` of the proposed selection.
    pub kappa_proposed: f64,
    /// Whether the proposal was kept (`κ_proposed ≤ κ_before`).
    pub accepted: bool,
}

/// What a run of Algorithm 1 has done so far ([`Alg1Run::stats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SelectionStats {
    /// Proposals made.
    pub steps: usize,
    /// Proposals kept.
    pub accepted: usize,
    /// Inertia evaluations of the fast tracker (`O(k·R²)` each, over both extremes); 0
    /// for [`Alg1Method::Naive`], which takes one SVD per proposal instead.
    pub evaluations: usize,
}

/// A running Algorithm 1: the random stream, the selection and the `κ` tracker.
pub struct Alg1Run {
    rows: Arc<PairRows>,
    /// Pair permutation: `perm[..ns]` selected (slot order), `perm[ns..]` unused.
    perm: Vec<usize>,
    ns: usize,
    rng: ChaCha8Rng,
    tracker: Box<dyn KappaTracker>,
    steps: usize,
    accepted: usize,
    rejected_in_a_row: usize,
}

impl Alg1Run {
    /// A random start of `ns` distinct pairs drawn with `seed`.
    ///
    /// # Errors
    /// [`crate::Error::Infeasible`] if `ns·p² < k` or `ns > n`; numerical failures.
    pub fn new(rows: Arc<PairRows>, ns: usize, seed: u64, method: Alg1Method) -> Result<Self> {
        Budget::check_pairs(ns, &rows)?;
        let n = rows.pairs();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut perm: Vec<usize> = (0..n).collect();
        for i in 0..ns {
            let j = rng.random_range(i..n);
            perm.swap(i, j);
        }
        let selected = &perm[..ns];
        let tracker: Box<dyn KappaTracker> = match method {
            Alg1Method::Naive => Box::new(NaiveKappa::new(rows.clone(), selected)?),
            Alg1Method::Fast => Box::new(FastKappa::new(rows.clone(), selected)?),
        };
        Ok(Alg1Run { rows, perm, ns, rng, tracker, steps: 0, accepted: 0, rejected_in_a_row: 0 })
    }

    /// `κ` of the current selection.
    pub fn kappa(&self) -> f64 {
        self.tracker.kappa()
    }

    /// Fast method only: how many columns of accepted updates to keep before
    /// re-diagonalising (default `min(288, k/5)`); for tuning and benches.
    ///
    /// # Errors
    /// A linear-algebra failure of the re-diagonalisation.
    #[doc(hidden)]
    pub fn set_pending_limit(&mut self, limit: usize) -> Result<()> {
        self.tracker.set_pending_limit(limit)
    }

    /// The selected pair rows `v·nL + l`, in slot order.
    pub fn selected(&self) -> &[usize] {
        &self.perm[..self.ns]
    }

    /// Proposals made so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Proposals kept so far.
    pub fn accepted(&self) -> usize {
        self.accepted
    }

    /// Proposals, accepts and evaluations so far.
    pub fn stats(&self) -> SelectionStats {
        SelectionStats {
            steps: self.steps,
            accepted: self.accepted,
            evaluations: self.tracker.evaluations(),
        }
    }

    /// One proposal: draw a slot and an unused pair, evaluate, keep iff `κ` does not
    /// increase.
    ///
    /// # Errors
    /// Numerical failures of the evaluation.
    pub fn step(&mut self) -> Result<Step> {
        let n = self.rows.pairs();
        let slot = self.rng.random_range(0..self.ns);
        let j = if self.ns < n { self.rng.random_range(self.ns..n) } else { slot };
        let (removed, added) = (self.perm[slot], self.perm[j]);
        let before = self.tracker.kappa();
        let kappa_proposed = if j == slot { before } else { self.tracker.propose(slot, added)? };
        let accepted =
            kappa_proposed <= before || (kappa_proposed.is_infinite() && before.is_infinite());
        if accepted && j != slot {
            self.tracker.commit()?;
            self.perm.swap(slot, j);
        }
        self.steps += 1;
        if accepted {
            self.accepted += 1;
            self.rejected_in_a_row = 0;
        } else {
            self.rejected_in_a_row += 1;
        }
        Ok(Step { slot, removed, added, kappa_proposed, accepted })
    }

    /// Runs until the stopping rule (see the module docs) holds, reporting each step.
    ///
    /// # Errors
    /// As [`Alg1Run::step`].
    pub fn run(
        &mut self,
        steps: usize,
        patience: Option<usize>,
        progress: &dyn Progress,
    ) -> Result<()> {
        progress.begin("Algorithm 1", steps as u64);
        let start = self.steps;
        while self.steps - start < steps {
            if patience.is_some_and(|p| self.rejected_in_a_row >= p) {
                log::info!(
                    "alg1: no accepted change in {} steps, stopping",
                    self.rejected_in_a_row
                );
                break;
            }
            self.step()?;
            if progress.advance(1) == Flow::Stop {
                log::info!("alg1: stopped by the caller after {} steps", self.steps);
                break;
            }
        }
        progress.finish();
        log::info!(
            "alg1: {} steps, {} accepted, κ = {:.6}, {} inertia evaluations",
            self.steps,
            self.accepted,
            self.kappa(),
            self.tracker.evaluations()
        );
        Ok(())
    }

    /// The current selection as a sample set.
    pub fn sample_set(&self, strategy: &str, seed: u64) -> SampleSet {
        let nl = self.rows.light_count();
        SampleSet::new(
            self.selected().iter().map(|&r| (r % nl, r / nl)).collect(),
            strategy,
            seed,
            self.kappa(),
            nl,
            self.rows.view_count(),
        )
    }
}

/// Algorithm 1 as a [`MeasurementStrategy`] (`alg1` fast, `alg1-naive` reference).
#[derive(Debug, Clone)]
pub struct Alg1 {
    method: Alg1Method,
    steps: usize,
    patience: Option<usize>,
}

impl Alg1 {
    /// With the step limit and patience of `params` (defaults: 2000 steps, no patience).
    pub fn new(method: Alg1Method, params: &StrategyParams) -> Self {
        Alg1 { method, steps: params.steps.unwrap_or(DEFAULT_STEPS), patience: params.patience }
    }

    /// Algorithm 1 with the Gram-matrix update of κ ([`Alg1Method::Fast`], `alg1`):
    /// [`DEFAULT_STEPS`] proposals, no patience.
    pub fn fast() -> Self {
        Alg1::new(Alg1Method::Fast, &StrategyParams::default())
    }

    /// The reference Algorithm 1 ([`Alg1Method::Naive`], `alg1-naive`): the same
    /// decisions as [`Alg1::fast`], each step's κ from a full SVD.
    pub fn naive() -> Self {
        Alg1::new(Alg1Method::Naive, &StrategyParams::default())
    }

    /// At most `steps` proposals.
    pub fn steps(mut self, steps: usize) -> Self {
        self.steps = steps;
        self
    }

    /// Stops after `patience` proposals in a row are rejected.
    pub fn patience(mut self, patience: usize) -> Self {
        self.patience = Some(patience);
        self
    }
}

impl MeasurementStrategy for Alg1 {
    fn name(&self) -> &str {
        match self.method {
            Alg1Method::Naive => "alg1-naive",
            Alg1Method::Fast => "alg1",
        }
    }

    fn select(
        &self,
        model: &dyn LinearModel,
        budget: &Budget,
        seed: u64,
        progress: &dyn Progress,
    ) -> Result<SampleSet> {
        let rows = Arc::new(PairRows::new(model));
        let mut run = Alg1Run::new(rows, budget.pairs, seed, self.method)?;
        run.run(self.steps, self.patience, progress)?;
        Ok(run.sample_set(self.name(), seed))
    }
}
