//! Every measurement strategy on one cluster model of the built-in database, at a sweep of
//! budgets: κ, device cost, the held-out material's log-Y reconstruction error and the
//! selection time, as one table (`cargo xtask strategies`).
//!
//! [`compare_strategies`] fits the model on members 1–11 of a class (as `btf fit` does),
//! synthesises member 12, and for pmap7 (once, at its own count) and every (strategy,
//! budget) selects a sample set on the log-Y basis, times the selection and evaluates the
//! held-out material as `btf eval` does. Given a store folder it keeps the model, the
//! held-out material and each finished row there, so a rerun reuses them.

mod run;
mod store;
#[cfg(test)]
mod tests;

use btf_core::Sampling;
use btf_model::ModelKind;
use btf_synth::Class;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

pub use run::compare_strategies;

/// The strategies [`StrategiesParams::strategies`] may name: every strategy of `btf sample`
/// that takes a budget (pmap7 runs once anyway, at its own count).
pub const STRATEGY_CHOICES: [&str; 5] = ["random", "product", "greedy", "alg1", "alg1-naive"];

/// The strategies compared by default, at every budget.
pub const DEFAULT_STRATEGIES: [&str; 4] = ["random", "product", "greedy", "alg1"];

/// The fixed strategy of every comparison, run once at its own pair count.
pub(crate) const PMAP: &str = "pmap7";

/// What a strategy comparison runs. Build it from [`Default`] with the builder methods.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct StrategiesParams {
    /// Class of the built-in database (default gravel).
    pub class: Class,
    /// Texels per side of each material (default 32).
    pub size: usize,
    /// Direction sampling of lights and views, by [`Sampling::by_name`] (default
    /// `dome151`).
    pub sampling: String,
    /// Model kind (default ABTF, 3×3 patches).
    pub kind: ModelKind,
    /// Components fitted per training material for log Y, U/Y, V/Y (default 100, 50, 50).
    pub components: [usize; 3],
    /// Components kept after merging (default 1024).
    pub keep: usize,
    /// Budgets in direction pairs (default 342, 685, 1369, 2738: a quarter to twice the
    /// paper's 1369). Those below `k/p²` or above the sampling's pairs are skipped and
    /// listed in [`StrategiesReport::skipped`].
    pub budgets: Vec<usize>,
    /// Strategies run at every budget (default [`DEFAULT_STRATEGIES`]; any of
    /// [`STRATEGY_CHOICES`]).
    pub strategies: Vec<String>,
    /// Step limit of Algorithm 1, the product swaps and greedy's refinement (default 2000).
    pub steps: usize,
    /// Stop a strategy after this many rejected proposals in a row (default: none).
    pub patience: Option<usize>,
    /// Seed of the strategies' random choices (default 0). The model and the held-out
    /// material are those of `btf fit` and `btf synth` with their default seed 0.
    pub seed: u64,
    /// Bound reconstructions by the model's training range, as `btf eval` does (default
    /// `true`); `false` evaluates the raw `U (MU)⁺ B̃` (`btf eval --raw`).
    pub guard: bool,
}

impl Default for StrategiesParams {
    fn default() -> Self {
        StrategiesParams {
            class: Class::Gravel,
            size: 32,
            sampling: "dome151".into(),
            kind: ModelKind::Abtf { patch: 3 },
            components: [100, 50, 50],
            keep: 1024,
            budgets: vec![342, 685, 1369, 2738],
            strategies: DEFAULT_STRATEGIES.iter().map(|s| s.to_string()).collect(),
            steps: 2000,
            patience: None,
            seed: 0,
            guard: true,
        }
    }
}

impl StrategiesParams {
    /// The class of the built-in database.
    #[must_use]
    pub fn class(mut self, class: Class) -> Self {
        self.class = class;
        self
    }

    /// Texels per side.
    #[must_use]
    pub fn size(mut self, size: usize) -> Self {
        self.size = size;
        self
    }

    /// The direction sampling's name (`dome151`, `ubo81`, `hemiRxO`).
    #[must_use]
    pub fn sampling(mut self, name: impl Into<String>) -> Self {
        self.sampling = name.into();
        self
    }

    /// The model kind.
    #[must_use]
    pub fn kind(mut self, kind: ModelKind) -> Self {
        self.kind = kind;
        self
    }

    /// Components fitted per training material for log Y, U/Y, V/Y.
    #[must_use]
    pub fn components(mut self, components: [usize; 3]) -> Self {
        self.components = components;
        self
    }

    /// Components kept after merging.
    #[must_use]
    pub fn keep(mut self, keep: usize) -> Self {
        self.keep = keep;
        self
    }

    /// The budgets, in direction pairs.
    #[must_use]
    pub fn budgets(mut self, budgets: impl Into<Vec<usize>>) -> Self {
        self.budgets = budgets.into();
        self
    }

    /// The strategies run at every budget.
    #[must_use]
    pub fn strategies<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.strategies = names.into_iter().map(Into::into).collect();
        self
    }

    /// The strategies' step limit.
    #[must_use]
    pub fn steps(mut self, steps: usize) -> Self {
        self.steps = steps;
        self
    }

    /// The strategies' patience (rejections in a row before they stop).
    #[must_use]
    pub fn patience(mut self, patience: Option<usize>) -> Self {
        self.patience = patience;
        self
    }

    /// The strategies' seed.
    #[must_use]
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Whether reconstructions are bounded by the training range.
    #[must_use]
    pub fn guard(mut self, guard: bool) -> Self {
        self.guard = guard;
        self
    }

    /// Checks everything that can be checked before any work; returns the sampling.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an unknown sampling or strategy, a repeated strategy, a
    /// texture smaller than one patch, a zero step limit or budget, or invalid fit
    /// parameters.
    pub fn check(&self) -> Result<Sampling> {
        let bad = |what: String| Err(Error::invalid_parameter("strategy comparison", what));
        let Some(sampling) = Sampling::by_name(&self.sampling) else {
            return bad(format!(
                "unknown sampling `{}` (dome151, ubo81 or hemiRxO such as hemi3x12)",
                self.sampling
            ));
        };
        for (i, name) in self.strategies.iter().enumerate() {
            if !STRATEGY_CHOICES.contains(&name.as_str()) {
                return bad(format!(
                    "unknown strategy `{name}` (choose from {}; {PMAP} always runs once)",
                    STRATEGY_CHOICES.join(", ")
                ));
            }
            if self.strategies[..i].contains(name) {
                return bad(format!("strategy `{name}` is named twice"));
            }
        }
        if self.size < self.kind.patch() {
            return bad(format!(
                "a {size}×{size} texture holds no {p}×{p} patch",
                size = self.size,
                p = self.kind.patch()
            ));
        }
        if self.steps == 0 || self.budgets.contains(&0) {
            return bad("the step limit and every budget must be at least 1".into());
        }
        self.fit_params().check()?;
        Ok(sampling)
    }

    /// The cluster fit's parameters (`btf fit`'s defaults otherwise).
    pub(crate) fn fit_params(&self) -> btf_model::ClusterFitParams {
        btf_model::ClusterFitParams::new(self.kind).components(self.components).keep(self.keep)
    }
}

/// `abtf` or `abrdf`, as the command line and the output folder name it.
pub(crate) fn kind_name(kind: ModelKind) -> &'static str {
    match kind {
        ModelKind::Abrdf => "abrdf",
        ModelKind::Abtf { .. } => "abtf",
    }
}

/// One strategy at one budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrategyRow {
    /// Strategy name; `+ridge` appended where `MU` was rank-deficient and the
    /// cross-validated ridge solution stands in for the pseudo-inverse.
    pub strategy: String,
    /// The budget asked for, in pairs (pmap7: its own count on the sampling).
    pub budget: usize,
    /// Direction pairs measured (the product strategy measures a square
    /// `round(√budget)²`).
    pub pairs: usize,
    /// Distinct lights: shots of a camera dome.
    pub lights: usize,
    /// Distinct cameras.
    pub cameras: usize,
    /// κ of `(I⊗M)U` for the log-Y basis; `∞` (JSON `null`) for a rank-deficient set.
    #[serde(with = "kappa_json")]
    pub kappa: f64,
    /// Wall time of the selection, seconds.
    pub seconds: f64,
    /// Relative log-Y reconstruction error of the held-out material (`btf eval`'s
    /// `reconstruction_error.log_y`).
    pub log_y_error: f64,
    /// Relative log-Y projection error of the held-out material onto the basis, the
    /// same for every row (`btf eval`'s `projection_error.log_y`).
    pub log_y_projection: f64,
}

/// Budgets that were not run, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Skipped {
    /// The budget in pairs.
    pub budget: usize,
    /// The strategies that would have run at it.
    pub strategies: Vec<String>,
    /// Why not.
    pub reason: String,
}

/// The result of [`compare_strategies`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrategiesReport {
    /// Class id.
    pub class: String,
    /// `abtf` or `abrdf`.
    pub kind: String,
    /// Texels per side.
    pub size: usize,
    /// Sampling name.
    pub sampling: String,
    /// Log-Y basis vectors `k`.
    pub k: usize,
    /// Patch edge `p` (1 for ABRDF).
    pub patch: usize,
    /// The strategies' step limit.
    pub steps: usize,
    /// The strategies' patience.
    pub patience: Option<usize>,
    /// The strategies' seed.
    pub seed: u64,
    /// Whether reconstructions were bounded by the training range.
    pub guard: bool,
    /// pmap7, then every strategy at every budget run, in the order asked.
    pub rows: Vec<StrategyRow>,
    /// The budgets not run.
    pub skipped: Vec<Skipped>,
}

impl StrategiesReport {
    /// The result table in markdown: a title, a paragraph on what was measured, one table
    /// line per row, and a line per skipped budget.
    pub fn markdown(&self) -> String {
        let projection = self.rows.first().map_or(f64::NAN, |r| r.log_y_projection);
        let patience = self.patience.map_or(String::new(), |p| format!(", patience {p}"));
        let guard = if self.guard {
            "bounded by the training range, as `btf eval` bounds them"
        } else {
            "raw (no guard)"
        };
        let mut md = format!(
            "# Measurement strategies: {} {} model (k = {}, p = {}), {}×{} texels, `{}`\n\n\
             κ of `(I⊗M)U` for the log Y basis, device cost, and the log Y reconstruction error of\n\
             the held-out `{}12` (projection: {:.2} %). Algorithm 1, greedy and product with {}\n\
             steps{patience}, seed {}; reconstructions {guard}.\n\n\
             | strategy | budget | pairs | lights | cameras | κ | log Y error % | selection s |\n\
             |---|---|---|---|---|---|---|---|\n",
            self.class,
            self.kind,
            self.k,
            self.patch,
            self.size,
            self.size,
            self.sampling,
            self.class,
            100.0 * projection,
            self.steps,
            self.seed
        );
        for r in &self.rows {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {:.3e} | {:.2} | {:.1} |\n",
                r.strategy,
                r.budget,
                r.pairs,
                r.lights,
                r.cameras,
                r.kappa,
                100.0 * r.log_y_error,
                r.seconds
            ));
        }
        if !self.skipped.is_empty() {
            md.push('\n');
        }
        for s in &self.skipped {
            md.push_str(&format!(
                "Skipped: {} at {} pairs ({}).\n",
                s.strategies.join(", "),
                s.budget,
                s.reason
            ));
        }
        md
    }

    /// The report as pretty-printed JSON (the fields of this type; κ of a rank-deficient
    /// set is `null`).
    ///
    /// # Errors
    /// Never for this type's values; typed for the serialiser's signature.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| Error::invalid_parameter("strategy comparison", format!("JSON: {e}")))
    }
}

/// κ as JSON: a number, or `null` for `∞` (JSON has no infinity).
mod kappa_json {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(kappa: &f64, s: S) -> Result<S::Ok, S::Error> {
        if kappa.is_finite() { s.serialize_f64(*kappa) } else { s.serialize_none() }
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}
