//! Running a comparison: the model and the held-out material, the plan of (strategy,
//! budget) runs, and one selection and evaluation per row.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use btf_color::ModelChannel;
use btf_core::{Btf, Flow, Progress, Sampling};
use btf_model::{ClusterModel, FitOutcome, LinearModel, fit_cluster};
use btf_recon::{
    ChannelErrors, CrossValidation, Evaluation, Guard, ReconParams, Solver,
    evaluate_with_projection, projection_errors,
};
use btf_sampling::pmap::ParabolicMap;
use btf_sampling::{Budget, SampleSet, StrategyParams, strategy_by_name};
use btf_synth::{ClassSource, MaterialSpec, SynthOptions};

use super::store::{Inputs, RowKey, Store};
use super::{PMAP, Skipped, StrategiesParams, StrategiesReport, StrategyRow, kind_name};
use crate::{Error, Result};

/// Passes progress on and remembers whether the caller asked to stop, so a strategy that
/// stopped early with its best set so far is not mistaken for a finished one.
struct Watch<'a> {
    inner: &'a dyn Progress,
    stopped: AtomicBool,
}

impl Progress for Watch<'_> {
    fn begin(&self, task: &str, total: u64) {
        self.inner.begin(task, total);
    }
    fn advance(&self, units: u64) -> Flow {
        let flow = self.inner.advance(units);
        if flow == Flow::Stop {
            self.stopped.store(true, Ordering::SeqCst);
        }
        flow
    }
    fn finish(&self) {
        self.inner.finish();
    }
}

impl Watch<'_> {
    fn stopped(&self) -> bool {
        self.stopped.load(Ordering::SeqCst)
    }

    /// `result`, or [`Error::Cancelled`] once the caller has asked to stop (whatever the
    /// work returned then: an error of the interruption, or a partial result).
    fn check<T, E: Into<Error>>(&self, result: std::result::Result<T, E>) -> Result<T> {
        if self.stopped() {
            return Err(Error::Cancelled);
        }
        result.map_err(Into::into)
    }
}

/// Runs the comparison of every strategy on one cluster model of the built-in database:
/// fits the model on members 1–11 of the class (as `btf fit` does), synthesises member 12,
/// and for pmap7 (once, at its own count) and every (strategy, budget) selects a sample set
/// on the log-Y basis, times the selection and evaluates the held-out material as `btf
/// eval` does. With `store`, the model, the held-out material and every finished row are
/// kept in that folder and reused by a rerun with the same parameters; rows of other
/// parameters are run anew.
///
/// # Errors
/// [`Error::InvalidParameter`] for invalid parameters (before any work); [`Error::Cancelled`]
/// when `progress` asks to stop (the rows finished by then are stored); the fit's,
/// synthesis', strategies' and reconstruction's errors; I/O errors of the store.
pub fn compare_strategies(
    params: &StrategiesParams,
    store: Option<&Path>,
    progress: &dyn Progress,
) -> Result<StrategiesReport> {
    let sampling = params.check()?;
    let watch = Watch { inner: progress, stopped: AtomicBool::new(false) };
    let store = store.map(Store::open).transpose()?;
    let inputs = Inputs::of(params);
    let (model, held_out) = model_and_held_out(params, &sampling, &inputs, store.as_ref(), &watch)?;
    let log_y = model.channel(ModelChannel::LogY);
    let k = log_y.components();
    let patch = model.info().kind.patch();
    let least = k.div_ceil(patch * patch);
    let pmap_pairs = ParabolicMap::new(7).snap(&sampling).len().pow(2);
    let (plans, mut skipped) = plan(params, least, log_y.pairs(), pmap_pairs);
    for s in &skipped {
        log::warn!("{} at {} pairs: skipped ({})", s.strategies.join(", "), s.budget, s.reason);
    }
    let mut evaluator = None;
    let mut rows = Vec::with_capacity(plans.len());
    for (strategy, budget) in plans {
        let key = RowKey {
            inputs: inputs.clone(),
            strategy,
            budget,
            steps: params.steps,
            patience: params.patience,
            seed: params.seed,
            guard: params.guard,
        };
        if let Some(row) = store.as_ref().and_then(|s| s.row(&key)) {
            rows.push(row);
            continue;
        }
        if evaluator.is_none() {
            evaluator = Some(Evaluator::new(&model, &held_out, params.guard, &watch)?);
        }
        let evaluator = evaluator.as_ref().expect("made above");
        let row = match measure(&key, params, log_y, evaluator, &watch) {
            // A budget the strategy cannot meet (a product square short of k/p², say) is
            // reported with the strategy's own words, as budgets out of range are.
            Err(Error::Sampling(btf_sampling::Error::Infeasible(reason))) => {
                log::warn!("{} at {} pairs: skipped ({reason})", key.strategy, key.budget);
                let strategies = vec![key.strategy];
                skipped.push(Skipped { budget: key.budget, strategies, reason });
                continue;
            }
            other => other?,
        };
        if let Some(store) = &store {
            store.save_row(&key, &row)?;
        }
        rows.push(row);
    }
    Ok(StrategiesReport {
        class: params.class.id().to_string(),
        kind: kind_name(params.kind).to_string(),
        size: params.size,
        sampling: params.sampling.clone(),
        k,
        patch,
        steps: params.steps,
        patience: params.patience,
        seed: params.seed,
        guard: params.guard,
        rows,
        skipped,
    })
}

/// The (strategy, budget) runs, in order: pmap7 at its own `pmap_pairs`, then every
/// strategy at every budget; and the budgets not run, those below `least` pairs (`k/p²`:
/// fewer give `(I⊗M)U` fewer rows than columns) or above the sampling's `pairs`.
pub(super) fn plan(
    params: &StrategiesParams,
    least: usize,
    pairs: usize,
    pmap_pairs: usize,
) -> (Vec<(String, usize)>, Vec<Skipped>) {
    let (mut plans, mut skipped) = (Vec::new(), Vec::new());
    let runs = [(vec![PMAP.to_string()], pmap_pairs)]
        .into_iter()
        .chain(params.budgets.iter().map(|&b| (params.strategies.clone(), b)));
    for (strategies, budget) in runs {
        let reason = if budget < least {
            format!("below k/p² = {least} pairs")
        } else if budget > pairs {
            format!("above the sampling's {pairs} pairs")
        } else {
            plans.extend(strategies.into_iter().map(|s| (s, budget)));
            continue;
        };
        skipped.push(Skipped { budget, strategies, reason });
    }
    (plans, skipped)
}

/// The stored model and held-out material, or both made now (and stored, if there is a
/// store). The held-out material is returned in colour model 11.
fn model_and_held_out(
    params: &StrategiesParams,
    sampling: &Sampling,
    inputs: &Inputs,
    store: Option<&Store>,
    watch: &Watch,
) -> Result<(ClusterModel, Btf)> {
    let (model, mut held_out) = match store.and_then(|s| s.inputs(inputs)) {
        Some(stored) => stored,
        None => {
            let id = params.class.id();
            log::info!("fitting the {id} {} model …", kind_name(params.kind));
            let train = ClassSource::training(
                params.class,
                params.size,
                sampling.clone(),
                sampling.clone(),
            );
            let model = match watch.check(fit_cluster(&train, &params.fit_params(), watch))? {
                FitOutcome::Done(model) => model,
                FitOutcome::Stopped { .. } => return Err(Error::Cancelled),
            };
            log::info!("synthesising the held-out {id}12 …");
            let spec = MaterialSpec::new(params.class, 12, params.size);
            let options = SynthOptions::default();
            let held_out =
                watch.check(btf_synth::generate(&spec, sampling, sampling, &options, watch))?;
            match store {
                Some(store) => {
                    let stored = store.save_inputs(inputs, &model, &held_out)?;
                    (model, stored)
                }
                None => (model, held_out),
            }
        }
    };
    if !held_out.is_model11() {
        held_out.encode_model11()?;
    }
    Ok((model, held_out))
}

/// What every row's evaluation shares: the model's channels, the guard, the held-out
/// material in colour model 11 and its projection errors (they do not depend on the set).
struct Evaluator<'a> {
    model: &'a ClusterModel,
    held_out: &'a Btf,
    guard: Guard,
    projection: ChannelErrors,
}

impl<'a> Evaluator<'a> {
    fn new(model: &'a ClusterModel, held_out: &'a Btf, guard: bool, watch: &Watch) -> Result<Self> {
        let guard = if guard { Guard::for_model(model) } else { Guard::Off };
        let batch = ReconParams::default().batch_bytes;
        let projection =
            watch.check(projection_errors(&model.linear_models(), held_out, batch, watch))?;
        Ok(Evaluator { model, held_out, guard, projection })
    }

    /// Reconstructs the held-out material from `set` as `btf eval` does; where `MU` is
    /// rank-deficient (the paper's pseudo-inverse refuses it), with the cross-validated
    /// ridge solution instead, and says so (`true`).
    fn evaluate(&self, set: &SampleSet, watch: &Watch) -> Result<(Evaluation, bool)> {
        let plain = ReconParams::default().guard(self.guard.clone());
        let run = |params: &ReconParams| {
            let models = self.model.linear_models();
            let projection = Some(self.projection);
            evaluate_with_projection(
                &models,
                self.held_out,
                &set.pairs,
                None,
                params,
                projection,
                watch,
            )
            .map(|(evaluation, _)| evaluation)
        };
        match run(&plain) {
            Err(btf_recon::Error::RankDeficient { .. }) if !watch.stopped() => {
                log::warn!(
                    "{}: MU is rank-deficient; reconstructing with ridge (cross-validated λ)",
                    set.strategy
                );
                let cv = CrossValidation { seed: set.seed, ..CrossValidation::default() };
                let ridge = plain.solver(Solver::RidgeCv(cv));
                Ok((watch.check(run(&ridge))?, true))
            }
            other => Ok((watch.check(other)?, false)),
        }
    }
}

/// Selects the set of `key`'s strategy and budget on the log-Y basis, timing it, and
/// evaluates the held-out material with it.
fn measure(
    key: &RowKey,
    params: &StrategiesParams,
    log_y: &dyn LinearModel,
    evaluator: &Evaluator,
    watch: &Watch,
) -> Result<StrategyRow> {
    let tuning = StrategyParams::default().steps(Some(params.steps)).patience(params.patience);
    let strategy = strategy_by_name(&key.strategy, &tuning)?;
    // A dome's product is square here: as many lights as cameras.
    let budget = if key.strategy == "product" {
        let side = product_side(key.budget);
        Budget::product(side, side)
    } else {
        Budget::pairs(key.budget)
    };
    log::info!("{} at {} pairs …", key.strategy, key.budget);
    let start = Instant::now();
    let set = watch.check(strategy.select(log_y, &budget, params.seed, watch))?;
    let seconds = start.elapsed().as_secs_f64();
    let (evaluation, ridge) = evaluator.evaluate(&set, watch)?;
    let cost = set.cost();
    Ok(StrategyRow {
        strategy: if ridge { format!("{}+ridge", key.strategy) } else { key.strategy.clone() },
        budget: key.budget,
        pairs: cost.pairs,
        lights: cost.lights,
        cameras: cost.cameras,
        kappa: set.kappa,
        seconds,
        log_y_error: evaluation.reconstruction_error.log_y,
        log_y_projection: evaluation.projection_error.log_y,
    })
}

/// Lights (and cameras) of the square product sampling at `budget` pairs:
/// `round(√budget)`, at least 1.
pub(super) fn product_side(budget: usize) -> usize {
    ((budget as f64).sqrt().round() as usize).max(1)
}
