//! The strategy trait, its parameters and budgets.

use btf_core::Progress;
use btf_model::LinearModel;
use serde::{Deserialize, Serialize};

use crate::{Error, PairRows, Result, SampleSet};

/// How much a strategy may measure: [`Budget::pairs`] or [`Budget::product`], then the
/// setters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Budget {
    /// Number of direction pairs `ns` (ignored by `pmapN`, which has its own count; a
    /// product strategy uses it only when `lights`/`views` are not given).
    pub pairs: usize,
    /// Number of distinct lights for product samplings (dome shots).
    pub lights: Option<usize>,
    /// Number of distinct cameras for product samplings.
    pub views: Option<usize>,
}

impl Budget {
    /// A budget of `pairs` direction pairs.
    pub fn pairs(pairs: usize) -> Self {
        Budget { pairs, lights: None, views: None }
    }

    /// A product budget of `lights × views` pairs.
    pub fn product(lights: usize, views: usize) -> Self {
        Budget { pairs: lights * views, lights: Some(lights), views: Some(views) }
    }

    /// The number of distinct lights of a product sampling, if fixed.
    pub fn lights(mut self, lights: Option<usize>) -> Self {
        self.lights = lights;
        self
    }

    /// The number of distinct cameras of a product sampling, if fixed.
    pub fn views(mut self, views: Option<usize>) -> Self {
        self.views = views;
        self
    }

    /// Checks that `pairs` direction pairs can make `(I_{p²}⊗M)U` of full column rank
    /// (`pairs·p² ≥ k`) and that the sampling has that many pairs.
    ///
    /// # Errors
    /// [`Error::Infeasible`] naming the numbers.
    pub fn check_pairs(pairs: usize, rows: &PairRows) -> Result<()> {
        let (k, t, n) = (rows.components(), rows.texels(), rows.pairs());
        let needed = k.div_ceil(t);
        if pairs < needed {
            return Err(Error::Infeasible(format!(
                "{pairs} pairs give {} rows for a basis of k = {k} vectors ({t} texels per pair): at least {needed} pairs are needed",
                pairs * t
            )));
        }
        if pairs > n {
            return Err(Error::Infeasible(format!(
                "{pairs} pairs asked for, but the {}×{} sampling has only {n}",
                rows.light_count(),
                rows.view_count()
            )));
        }
        Ok(())
    }
}

/// A way of choosing which direction pairs to measure. Object-safe: the CLI holds a
/// `Box<dyn MeasurementStrategy>` chosen with [`strategy_by_name`](crate::strategy_by_name).
pub trait MeasurementStrategy: Send + Sync {
    /// The strategy's name as [`strategy_by_name`](crate::strategy_by_name) knows it
    /// (`alg1`, `pmap7`, …).
    fn name(&self) -> &str;

    /// Chooses a sample set for `model` within `budget`. The same seed gives the same set.
    /// Long strategies report to `progress` and stop early (with the best set so far)
    /// when it says so.
    ///
    /// # Errors
    /// [`Error::Infeasible`] when the budget cannot give `(I⊗M)U` full column rank or
    /// exceeds the sampling; numerical failures.
    fn select(
        &self,
        model: &dyn LinearModel,
        budget: &Budget,
        seed: u64,
        progress: &dyn Progress,
    ) -> Result<SampleSet>;
}

/// Tuning of the strategies, all optional; every default is listed here. Built from
/// [`StrategyParams::default`] with the setters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub struct StrategyParams {
    /// Step limit: Algorithm 1 proposals (default 2000), swap proposals of the product
    /// optimisation (default 400), refinement swaps of greedy (default 200).
    pub steps: Option<usize>,
    /// Stop after this many proposals in a row are rejected (default: no such rule for
    /// Algorithm 1 and the product optimisation; 50 for greedy's refinement).
    pub patience: Option<usize>,
}

impl StrategyParams {
    /// The step limit (`None`: each strategy's default).
    pub fn steps(mut self, steps: Option<usize>) -> Self {
        self.steps = steps;
        self
    }

    /// The rejections in a row that stop a run (`None`: each strategy's default).
    pub fn patience(mut self, patience: Option<usize>) -> Self {
        self.patience = patience;
        self
    }
}
