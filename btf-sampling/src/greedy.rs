//! A greedy selector from the later literature (in the spirit of Nielsen, Jensen and
//! Ramamoorthi 2015, who grow the sample set direction by direction on the
//! conditioning of the selected rows of a PCA basis), then local refinement.
//!
//! 1. Growth: starting from nothing, repeatedly add the unused pair with the largest
//!    leverage `ℓ(r) = Σ_t u_{r,t}ᵀ (G + εI)⁻¹ u_{r,t}`, `G` the Gram matrix of the rows
//!    chosen so far, `ε = 10⁻⁶·k/n'` (the mean squared row norm of an orthonormal basis
//!    is `k/n'`). While `G` is rank deficient this picks the rows with the most energy
//!    outside the span chosen so far (pivoted QR); once it has full rank, the pair that
//!    most increases `det G` (D-optimal). `(G+εI)⁻¹` and all leverages are updated by
//!    Woodbury after each pair (one `n'×k×p²` GEMM).
//! 2. Refinement: swaps proposed between one of the 32 highest-leverage unused pairs
//!    and one of the 32 lowest-leverage selected pairs (random among them, seeded; the
//!    leverages of the end of growth), kept iff `κ` does not increase (evaluated exactly
//!    as the fast Algorithm 1 does). Stops after `steps` proposals (default 200) or
//!    `patience` rejections in a row (default 50).

use std::sync::Arc;

use btf_core::{Flow, Progress};
use btf_model::LinearModel;
use ndarray::{Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::fast::FastKappa;
use crate::kappa::KappaTracker;
use crate::{Budget, MeasurementStrategy, PairRows, Result, SampleSet, StrategyParams};

/// Default refinement proposals.
pub const DEFAULT_STEPS: usize = 200;
/// Default refinement patience.
pub const DEFAULT_PATIENCE: usize = 50;
const SHORTLIST: usize = 32;

/// The greedy strategy.
#[derive(Debug, Clone)]
pub struct Greedy {
    steps: usize,
    patience: usize,
}

impl Greedy {
    /// With the refinement limits of `params` (defaults: 200 steps, patience 50), as
    /// [`crate::strategy_by_name`] builds it.
    pub fn new(params: &StrategyParams) -> Self {
        Greedy {
            steps: params.steps.unwrap_or(DEFAULT_STEPS),
            patience: params.patience.unwrap_or(DEFAULT_PATIENCE),
        }
    }

    /// At most `swaps` refinement swap proposals after the growth (default
    /// [`DEFAULT_STEPS`]; 0 keeps the grown set).
    #[must_use]
    pub fn refinement_swaps(mut self, swaps: usize) -> Self {
        self.steps = swaps;
        self
    }

    /// Stops refining after `patience` proposals in a row are rejected (default
    /// [`DEFAULT_PATIENCE`]).
    #[must_use]
    pub fn patience(mut self, patience: usize) -> Self {
        self.patience = patience;
        self
    }
}

impl Default for Greedy {
    /// [`DEFAULT_STEPS`] refinement proposals, patience [`DEFAULT_PATIENCE`].
    fn default() -> Self {
        Greedy::new(&StrategyParams::default())
    }
}

/// Greedy growth: `ns` pairs by leverage; returns them and the final leverages.
fn grow(rows: &PairRows, ns: usize, progress: &dyn Progress) -> Result<(Vec<usize>, Vec<f64>)> {
    let (k, t, n) = (rows.components(), rows.texels(), rows.pairs());
    let eps = 1e-6 * k as f64 / (n * t) as f64;
    let mut h = Array2::<f64>::zeros((k, k).f());
    h.diag_mut().fill(1.0 / eps);
    let all = rows.all_rows();
    let mut lev: Vec<f64> = (0..n)
        .map(|r| rows.block(r).iter().map(|&x| f64::from(x) * f64::from(x)).sum::<f64>() / eps)
        .collect();
    let mut chosen = vec![false; n];
    let mut selected = Vec::with_capacity(ns);
    progress.begin("greedy growth", ns as u64);
    for _ in 0..ns {
        let best = (0..n)
            .filter(|&r| !chosen[r])
            .max_by(|&a, &b| lev[a].total_cmp(&lev[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        chosen[best] = true;
        selected.push(best);
        let a = rows.block_view(best).mapv(f64::from); // p²×k
        let ha = btf_linalg::matmul(h.view(), a.t()); // k×p²
        let mut c = btf_linalg::matmul(a.view(), ha.view()); // p²×p²
        for i in 0..t {
            c[[i, i]] += 1.0;
        }
        // C is symmetric positive definite (I + A H Aᵀ with H ≻ 0): invert by its eigen.
        let (cw, cv) = btf_linalg::symmetric_eigen(c.view())?;
        let mut cinv_half = cv.clone();
        for (j, mut col) in cinv_half.columns_mut().into_iter().enumerate() {
            col.mapv_inplace(|x| x / cw[j].sqrt());
        }
        let hac = btf_linalg::matmul(ha.view(), cinv_half.view()); // k×p², H Aᵀ C^{-1/2}
        btf_linalg::matmul_into(-1.0, hac.view(), hac.t(), 1.0, h.view_mut());
        // ℓ(r) −= Σ_t ‖(H Aᵀ C^{-1/2})ᵀ u_{r,t}‖².
        let z = btf_linalg::matmul(all, hac.mapv(|x| x as f32).view()); // (n·p²)×p²
        for (r, l) in lev.iter_mut().enumerate() {
            let mut d = 0.0f64;
            for tt in 0..t {
                for x in z.row(r * t + tt) {
                    d += f64::from(*x) * f64::from(*x);
                }
            }
            *l -= d;
        }
        if progress.advance(1) == Flow::Stop {
            return Err(crate::Error::Cancelled);
        }
    }
    progress.finish();
    Ok((selected, lev))
}

impl MeasurementStrategy for Greedy {
    fn name(&self) -> &str {
        "greedy"
    }

    fn select(
        &self,
        model: &dyn LinearModel,
        budget: &Budget,
        seed: u64,
        progress: &dyn Progress,
    ) -> Result<SampleSet> {
        let rows = Arc::new(PairRows::new(model));
        Budget::check_pairs(budget.pairs, &rows)?;
        let n = rows.pairs();
        let (mut selected, lev) = grow(&rows, budget.pairs, progress)?;
        let mut tracker = FastKappa::new(rows.clone(), &selected)?;
        log::info!("greedy: grown {} pairs, κ = {:.6}", selected.len(), tracker.kappa());
        let mut is_selected = vec![false; n];
        for &r in &selected {
            is_selected[r] = true;
        }
        let mut unused: Vec<usize> = (0..n).filter(|&r| !is_selected[r]).collect();
        unused.sort_by(|&a, &b| lev[b].total_cmp(&lev[a]).then(a.cmp(&b)));
        unused.truncate(SHORTLIST);
        let mut slots: Vec<usize> = (0..selected.len()).collect();
        slots.sort_by(|&a, &b| lev[selected[a]].total_cmp(&lev[selected[b]]).then(a.cmp(&b)));
        slots.truncate(SHORTLIST);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut rejected = 0;
        progress.begin("greedy refinement", self.steps as u64);
        for _ in 0..self.steps {
            if rejected >= self.patience || unused.is_empty() {
                break;
            }
            let (i, j) = (rng.random_range(0..slots.len()), rng.random_range(0..unused.len()));
            let (slot, incoming) = (slots[i], unused[j]);
            let before = tracker.kappa();
            if tracker.propose(slot, incoming)? <= before {
                tracker.commit()?;
                unused[j] = selected[slot];
                selected[slot] = incoming;
                rejected = 0;
            } else {
                rejected += 1;
            }
            if progress.advance(1) == Flow::Stop {
                break;
            }
        }
        progress.finish();
        let kappa = rows.kappa_gram(&selected)?;
        log::info!("greedy: refined, κ = {kappa:.6}");
        Ok(SampleSet::from_rows(&selected, model, "greedy", seed, kappa))
    }
}
