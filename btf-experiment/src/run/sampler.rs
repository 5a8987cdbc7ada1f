//! Sampling and reconstructing a class's test material with each model, and the sweeps.

use btf_core::{Btf, Progress};
use btf_model::{ClusterModel, LinearModel};
use btf_sampling::{Budget, StrategyParams, strategy_by_name};

use super::{
    SamplingResult, SweepPoint, Truncated, reconstruct, sweep_budgets, sweep_point, truncated,
};
use crate::{Preset, Result, Stopwatch, figures};

/// What sampling and reconstructing a class's test material need.
pub(super) struct Sampler<'a> {
    pub(super) id: &'a str,
    pub(super) preset: &'a Preset,
    /// The pmap strategy's name.
    pub(super) pmap: String,
    pub(super) params: StrategyParams,
    /// The test material in colour model 11.
    pub(super) test11: &'a Btf,
    pub(super) progress: &'a dyn Progress,
}

/// One model of the sweeps: label, the model of table 2, the whole model, the basis sizes
/// of table 1, and the results of [`Sampler::run`] for it.
pub(super) type SweptModel<'a> =
    (&'a str, &'a Truncated, &'a ClusterModel, &'a Vec<usize>, &'a Vec<SamplingResult>);

impl Sampler<'_> {
    /// Samples with pmap and with Algorithm 1 at pmap's budget on `models` and reconstructs
    /// the test material from each set (figure 4, if made, renders each reconstruction).
    pub(super) fn run(
        &self,
        clock: &mut Stopwatch,
        figure: &mut Option<figures::Figure4>,
        label: &str,
        models: &Truncated,
        projection: [f64; 3],
    ) -> Result<Vec<SamplingResult>> {
        let Sampler { id, preset, progress, .. } = *self;
        let log_y: &dyn LinearModel = &models[0];
        let pmap_set = clock.stage(format!("{id}/sample-{label}-{}", self.pmap), || {
            strategy_by_name(&self.pmap, &self.params)?.select(
                log_y,
                &Budget::default(),
                preset.seed,
                progress,
            )
        })?;
        let budget = Budget::pairs(pmap_set.pairs.len());
        let opt_set = clock.stage(format!("{id}/sample-{label}-alg1"), || {
            strategy_by_name("alg1", &self.params)?.select(log_y, &budget, preset.seed, progress)
        })?;
        let mut results = Vec::new();
        for set in [pmap_set, opt_set] {
            let name = set.strategy.clone();
            let rec = clock.stage(format!("{id}/reconstruct-{label}-{name}"), || {
                reconstruct(models, self.test11, set, projection, progress)
            })?;
            if let Some(figure) = figure {
                clock.stage(format!("{id}/figure-{label}-{name}"), || {
                    figure.add(&format!("{label}-{name}"), &rec.btf, progress)
                })?;
            }
            results.push(rec.result);
        }
        Ok(results)
    }

    /// The sweeps: Algorithm 1 at budgets up to twice pmap's (`pmap_pairs`), then the
    /// Algorithm 1 set of [`Sampler::run`] with the model truncated to table 1's sizes.
    /// Returns the budget points and the basis-size points.
    pub(super) fn sweeps(
        &self,
        models: [SweptModel; 2],
        pmap_pairs: usize,
    ) -> Result<(Vec<SweepPoint>, Vec<SweepPoint>)> {
        let Sampler { preset, progress, test11, .. } = *self;
        let (mut sweep_samples, mut sweep_basis) = (Vec::new(), Vec::new());
        for (label, models, full, sizes, done) in models {
            let log_y: &dyn LinearModel = &models[0];
            let least = log_y.components().div_ceil(log_y.kind().texels_per_column());
            let most = (2 * pmap_pairs).min(log_y.pairs());
            for budget in sweep_budgets(least, most, preset.sweep_points) {
                let set = strategy_by_name("alg1", &self.params)?.select(
                    log_y,
                    &Budget::pairs(budget),
                    preset.seed,
                    progress,
                )?;
                sweep_samples.push(sweep_point(label, models, test11, set, true, progress)?);
            }
            let Some(set) = done.get(1).and_then(|r| r.set.clone()) else { continue };
            for &k in sizes.iter().filter(|&&k| k <= log_y.components()) {
                let point = sweep_point(
                    label,
                    &truncated(full, k, preset.guard),
                    test11,
                    set.clone(),
                    false,
                    progress,
                )?;
                sweep_basis.push(point);
            }
        }
        Ok((sweep_samples, sweep_basis))
    }
}
