//! The random baseline: `ns` distinct pairs drawn uniformly.

use btf_core::Progress;
use btf_model::LinearModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Budget, MeasurementStrategy, PairRows, Result, SampleSet};

/// `ns` distinct pairs, uniformly at random (partial Fisher–Yates, ChaCha8 seeded).
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomSampling;

/// `count` distinct indices of `0..n`, uniformly, from `rng`.
pub(crate) fn distinct(n: usize, count: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut perm: Vec<usize> = (0..n).collect();
    for i in 0..count.min(n) {
        let j = rng.random_range(i..n);
        perm.swap(i, j);
    }
    perm.truncate(count.min(n));
    perm
}

impl MeasurementStrategy for RandomSampling {
    fn name(&self) -> &str {
        "random"
    }

    fn select(
        &self,
        model: &dyn LinearModel,
        budget: &Budget,
        seed: u64,
        _progress: &dyn Progress,
    ) -> Result<SampleSet> {
        let rows = PairRows::new(model);
        Budget::check_pairs(budget.pairs, &rows)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let chosen = distinct(rows.pairs(), budget.pairs, &mut rng);
        let kappa = rows.kappa_gram(&chosen)?;
        Ok(SampleSet::from_rows(&chosen, model, "random", seed, kappa))
    }
}
