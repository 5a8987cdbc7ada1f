//! Dome-aware product sampling (the paper's "can easily be modified", done).
//!
//! A camera dome lights one lamp per shot while all cameras fire, so what it measures
//! cheaply is a *product*: a light subset `L` × a camera subset `V`, `|L|·|V|` pairs for
//! `|L|` shots. This strategy chooses both subsets to minimise `κ` of the product pairs:
//!
//! 1. Start: the `pmapN` snapping when some grid `N` has exactly `|L|` (resp. `|V|`)
//!    centres (37 ↔ `pmap7`), else farthest-point sampling of the directions from the
//!    normal. So at `|L| = |V| = 37` the start *is* pmap7, and since no accepted move
//!    increases `κ`, the result is never worse than pmap7.
//! 2. Alternating swap search: odd steps swap a random chosen light for a random unused
//!    one (all `|V|` pairs of that light change), even steps the same for cameras; the
//!    swap is kept iff `κ` does not increase. `κ` comes from the eigenvalues of the
//!    updated `k×k` Gram matrix (f64), a rank-`2·|V|·p²` (or `2·|L|·p²`) update, too
//!    large for the secular update of [`crate::alg1`]: `O(k³)` per step.
//!
//! Stopping rule: `steps` proposals (default 400) or `patience` rejections in a row.

use btf_core::{Flow, Progress, Sampling, product_rows};
use btf_model::LinearModel;
use ndarray::Array2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::pmap::ParabolicMap;
use crate::{
    Budget, Error, MeasurementStrategy, PairRows, Result, SampleSet, StrategyParams, kappa_of_gram,
};

/// Default step limit of the product optimisation.
pub const DEFAULT_STEPS: usize = 400;

/// The dome-aware product strategy.
#[derive(Debug, Clone)]
pub struct Product {
    steps: usize,
    patience: Option<usize>,
}

impl Product {
    /// With the step limit and patience of `params` (defaults: 400 steps, no patience),
    /// as [`crate::strategy_by_name`] builds it.
    pub fn new(params: &StrategyParams) -> Self {
        Product { steps: params.steps.unwrap_or(DEFAULT_STEPS), patience: params.patience }
    }

    /// At most `swaps` light or camera swap proposals (default [`DEFAULT_STEPS`]).
    #[must_use]
    pub fn swaps(mut self, swaps: usize) -> Self {
        self.steps = swaps;
        self
    }

    /// Stops after `patience` swap proposals in a row are rejected (default: never).
    #[must_use]
    pub fn patience(mut self, patience: usize) -> Self {
        self.patience = Some(patience);
        self
    }
}

impl Default for Product {
    /// [`DEFAULT_STEPS`] swap proposals, no patience.
    fn default() -> Self {
        Product::new(&StrategyParams::default())
    }
}

/// `count` well-spread directions of `sampling`: a pmap grid with exactly `count`
/// centres if there is one, else farthest-point sampling from the direction nearest the
/// normal. Ascending index order.
pub fn spread_subset(sampling: &Sampling, count: usize) -> Vec<usize> {
    let count = count.min(sampling.len());
    for grid in 1..=64 {
        let pm = ParabolicMap::new(grid);
        if pm.centres().len() == count {
            return pm.snap(sampling);
        }
    }
    let dirs = sampling.directions();
    let Some((first, _)) = sampling.nearest(&btf_core::Direction::NORMAL) else {
        return Vec::new();
    };
    let mut chosen = vec![first];
    let mut dist: Vec<f64> = dirs.iter().map(|d| d.angle_to(&dirs[first])).collect();
    while chosen.len() < count {
        let (next, _) = dist
            .iter()
            .enumerate()
            .filter(|(i, _)| !chosen.contains(i))
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            .unwrap_or((0, &0.0));
        chosen.push(next);
        for (i, d) in dirs.iter().enumerate() {
            dist[i] = dist[i].min(d.angle_to(&dirs[next]));
        }
    }
    chosen.sort_unstable();
    chosen
}

/// The light and view counts of a product budget: explicit, or a near-square split of
/// `pairs` (`|L| = round(√pairs)`, `|V| = pairs / |L|`).
pub fn product_shape(budget: &Budget) -> (usize, usize) {
    match (budget.lights, budget.views) {
        (Some(l), Some(v)) => (l, v),
        (Some(l), None) => (l, budget.pairs / l.max(1)),
        (None, Some(v)) => (budget.pairs / v.max(1), v),
        (None, None) => {
            let l = (budget.pairs as f64).sqrt().round().max(1.0) as usize;
            (l, budget.pairs / l)
        }
    }
}

impl MeasurementStrategy for Product {
    fn name(&self) -> &str {
        "product"
    }

    fn select(
        &self,
        model: &dyn LinearModel,
        budget: &Budget,
        seed: u64,
        progress: &dyn Progress,
    ) -> Result<SampleSet> {
        let rows = PairRows::new(model);
        let (nl, nv) = (rows.light_count(), rows.view_count());
        let (lc, vc) = product_shape(budget);
        if lc == 0 || vc == 0 || lc > nl || vc > nv {
            return Err(Error::Infeasible(format!(
                "a product of {lc} lights × {vc} cameras does not fit the {nl}×{nv} sampling"
            )));
        }
        Budget::check_pairs(lc * vc, &rows)?;
        let mut sets = [spread_subset(model.lights(), lc), spread_subset(model.views(), vc)];
        let mut gram = rows.gram(&product_rows(&sets[0], &sets[1], nl));
        let mut kappa = kappa_of_gram(gram.view())?;
        log::info!("product: start {lc}×{vc}, κ = {kappa:.6}");
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let totals = [nl, nv];
        let mut rejected = 0usize;
        progress.begin("product sampling", self.steps as u64);
        for step in 0..self.steps {
            if self.patience.is_some_and(|p| rejected >= p) {
                break;
            }
            let side = step % 2;
            if sets[side].len() == totals[side] {
                rejected += 1;
                continue;
            }
            let slot = rng.random_range(0..sets[side].len());
            let unused: Vec<usize> =
                (0..totals[side]).filter(|i| !sets[side].contains(i)).collect();
            let incoming = unused[rng.random_range(0..unused.len())];
            let outgoing = sets[side][slot];
            let other = &sets[1 - side];
            let pairs = |x: usize| -> Vec<usize> {
                if side == 0 {
                    other.iter().map(|&v| v * nl + x).collect()
                } else {
                    other.iter().map(|&l| x * nl + l).collect()
                }
            };
            let (xin, xout) = (rows.gather(&pairs(incoming)), rows.gather(&pairs(outgoing)));
            let mut g: Array2<f64> = gram.clone();
            btf_linalg::matmul_into(1.0, xin.t(), xin.view(), 1.0, g.view_mut());
            btf_linalg::matmul_into(-1.0, xout.t(), xout.view(), 1.0, g.view_mut());
            let k2 = kappa_of_gram(g.view())?;
            if k2 <= kappa {
                sets[side][slot] = incoming;
                gram = g;
                kappa = k2;
                rejected = 0;
            } else {
                rejected += 1;
            }
            if progress.advance(1) == Flow::Stop {
                break;
            }
        }
        progress.finish();
        for s in &mut sets {
            s.sort_unstable();
        }
        let chosen = product_rows(&sets[0], &sets[1], nl);
        // The exact κ of the final set (the tracked one carries the updates' rounding).
        let kappa = rows.kappa_gram(&chosen)?;
        log::info!("product: {lc}×{vc}, κ = {kappa:.6}");
        Ok(SampleSet::from_rows(&chosen, model, "product", seed, kappa))
    }
}
