//! Sample sets: which (light, view) pairs to measure, what they cost, and their JSON file.

use std::collections::BTreeSet;
use std::path::Path;

use btf_core::{Direction, Pair, PairSet, Sampling};
use btf_model::{LinearModel, ModelKind};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// A set of distinct `(light index, view index)` pairs of a model's samplings, with the
/// strategy that chose it and its condition number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleSet {
    /// The pairs, `(light, view)`, indices into the model's light and view samplings.
    pub pairs: Vec<(usize, usize)>,
    /// Name of the strategy that chose the set (`alg1`, `pmap7`, …).
    pub strategy: String,
    /// The seed it was run with.
    pub seed: u64,
    /// `κ(MU)` (ABTF: `κ((I_{p²}⊗M)U)`) for the model the set was chosen for; `∞` for a
    /// rank-deficient set (JSON `null`).
    #[serde(with = "kappa_json")]
    pub kappa: f64,
    /// Number of light directions of the sampling the indices refer to (`nL`).
    pub light_count: usize,
    /// Number of view directions of the sampling the indices refer to (`nV`).
    pub view_count: usize,
}

/// What measuring a sample set costs a device.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Cost {
    /// Direction pairs (gonioreflectometer: one measurement each).
    pub pairs: usize,
    /// Distinct light directions: shots of a camera dome (one lamp per shot, all cameras fire).
    pub lights: usize,
    /// Distinct view directions: cameras that must be present.
    pub cameras: usize,
}

impl SampleSet {
    /// A set from pairs, for a sampling of `light_count × view_count` directions.
    pub fn new(
        pairs: Vec<(usize, usize)>,
        strategy: impl Into<String>,
        seed: u64,
        kappa: f64,
        light_count: usize,
        view_count: usize,
    ) -> Self {
        SampleSet { pairs, strategy: strategy.into(), seed, kappa, light_count, view_count }
    }

    /// A set from row indices `r = v·nL + l` of a model.
    pub fn from_rows(
        rows: &[usize],
        model: &dyn LinearModel,
        strategy: impl Into<String>,
        seed: u64,
        kappa: f64,
    ) -> Self {
        let nl = model.lights().len();
        let pairs = rows.iter().map(|&r| Pair::of_row(r, nl).into()).collect();
        Self::new(pairs, strategy, seed, kappa, nl, model.views().len())
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Pairs, distinct lights (dome shots) and distinct cameras.
    pub fn cost(&self) -> Cost {
        let lights: BTreeSet<usize> = self.pairs.iter().map(|p| p.0).collect();
        let cameras: BTreeSet<usize> = self.pairs.iter().map(|p| p.1).collect();
        Cost { pairs: self.pairs.len(), lights: lights.len(), cameras: cameras.len() }
    }

    /// The direction-pair rows `v·nL + l` of `M`, in the order of [`SampleSet::pairs`].
    pub fn rows(&self) -> Vec<usize> {
        self.pairs.iter().map(|&p| Pair::from(p).row(self.light_count)).collect()
    }

    /// The rows of the model's basis that `M` (ABRDF) or `I_{p²}⊗M` (ABTF) selects:
    /// `t·n + r` for every texel `t` of the patch (outer) and every row `r` of
    /// [`SampleSet::rows`] (inner), `n = nL·nV`.
    pub fn measurement_rows(&self, kind: ModelKind) -> Vec<usize> {
        let n = self.light_count * self.view_count;
        let rows = self.rows();
        (0..kind.texels_per_column()).flat_map(|t| rows.iter().map(move |&r| t * n + r)).collect()
    }

    /// Checks that every index is inside the sampling and no pair repeats.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first offending pair.
    pub fn validate(&self) -> Result<()> {
        self.pair_set().map(|_| ())
    }

    /// The pairs as a validated [`PairSet`] (see [`SampleSet::validate`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first offending pair.
    pub fn pair_set(&self) -> Result<PairSet> {
        PairSet::new(self.pairs.iter().copied(), self.light_count, self.view_count)
            .map_err(|e| Error::invalid_parameter("sample set", e.to_string()))
    }
}

/// Largest angle, in degrees, between a pair's stored direction and the direction at its
/// index for the set to count as chosen on that sampling. Stored directions are the
/// sampling's own, printed in shortest round-trip form, so they agree to about 1e-12°;
/// directions that went through f32 (Bonn headers) agree to about 1e-5°. Distinct
/// directions of any dome are degrees apart, so 0.01° separates the two cases widely.
pub const DIRECTION_TOLERANCE_DEG: f64 = 0.01;

/// What identifies the model a sample set was chosen for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelIdentity {
    /// The model's file or name as the caller knows it.
    pub name: String,
    /// ABRDF or ABTF (with its patch size).
    pub kind: ModelKind,
    /// The channel whose basis was used (`log_y` normally).
    pub channel: String,
    /// Number of basis vectors `k`.
    pub components: usize,
    /// Name of the light sampling.
    pub lights: String,
    /// Name of the view sampling.
    pub views: String,
    /// Number of light directions.
    pub light_count: usize,
    /// Number of view directions.
    pub view_count: usize,
}

impl ModelIdentity {
    /// The identity of `model`, under the caller's `name` for it.
    pub fn of(model: &dyn LinearModel, name: impl Into<String>) -> Self {
        ModelIdentity {
            name: name.into(),
            kind: model.kind(),
            channel: model.channel().name().to_string(),
            components: model.components(),
            lights: model.lights().name().to_string(),
            views: model.views().name().to_string(),
            light_count: model.lights().len(),
            view_count: model.views().len(),
        }
    }
}

/// One pair's directions, `[θ, φ]` in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairDirections {
    /// Light direction `[θ, φ]`, degrees.
    pub light: [f64; 2],
    /// View direction `[θ, φ]`, degrees.
    pub view: [f64; 2],
}

/// The on-disk form of a sample set (`btf sample -o SAMPLES.json`).
///
/// Field names are stable: `format`, `tool`, `strategy`, `seed`, `kappa`, `model`,
/// `cost`, `parameters`, `pairs` (`[light_index, view_index]`), `directions` (one
/// `{light: [θ, φ], view: [θ, φ]}` in degrees per pair, same order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleSetFile {
    /// Always [`SampleSetFile::FORMAT`].
    pub format: String,
    /// The crate and version that wrote the file.
    pub tool: String,
    /// Strategy name.
    pub strategy: String,
    /// Seed the strategy ran with.
    pub seed: u64,
    /// Condition number of the set for the model's basis; `∞` (JSON `null`) if the set is
    /// rank-deficient for it.
    #[serde(with = "kappa_json")]
    pub kappa: f64,
    /// The model the set was chosen for.
    pub model: ModelIdentity,
    /// What the set costs a device.
    pub cost: Cost,
    /// The strategy's parameters as the caller set them (free-form).
    #[serde(default)]
    pub parameters: serde_json::Value,
    /// `[light_index, view_index]` pairs.
    pub pairs: Vec<[usize; 2]>,
    /// The pairs' directions in degrees, same order as `pairs`.
    pub directions: Vec<PairDirections>,
}

impl SampleSetFile {
    /// The value of the `format` field.
    pub const FORMAT: &'static str = "btf-sampling/1";

    /// The file form of `set`, chosen for `model` (known to the caller as `model_name`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if the set does not fit the model's samplings.
    pub fn new(
        set: &SampleSet,
        model: &dyn LinearModel,
        model_name: &str,
        parameters: serde_json::Value,
    ) -> Result<Self> {
        set.validate()?;
        let (lights, views) = (model.lights(), model.views());
        if set.light_count != lights.len() || set.view_count != views.len() {
            return Err(Error::invalid_parameter(
                "sample set",
                format!(
                    "the set indexes a {}×{} sampling, the model has {}×{}",
                    set.light_count,
                    set.view_count,
                    lights.len(),
                    views.len()
                ),
            ));
        }
        Ok(SampleSetFile {
            format: Self::FORMAT.to_string(),
            tool: concat!("btf-sampling ", env!("CARGO_PKG_VERSION")).to_string(),
            strategy: set.strategy.clone(),
            seed: set.seed,
            kappa: set.kappa,
            model: ModelIdentity::of(model, model_name),
            cost: set.cost(),
            parameters,
            pairs: set.pairs.iter().map(|&(l, v)| [l, v]).collect(),
            directions: set
                .pairs
                .iter()
                .map(|&(l, v)| PairDirections {
                    light: lights.direction(l).degrees(),
                    view: views.direction(v).degrees(),
                })
                .collect(),
        })
    }

    /// The sample set this file holds (validated).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for out-of-range or repeated pairs.
    pub fn sample_set(&self) -> Result<SampleSet> {
        let set = SampleSet::new(
            self.pairs.iter().map(|p| (p[0], p[1])).collect(),
            self.strategy.clone(),
            self.seed,
            self.kappa,
            self.model.light_count,
            self.model.view_count,
        );
        set.validate()?;
        Ok(set)
    }

    /// The sample set, checked against the samplings it is about to be used with (a
    /// model's, a full BTF's or a measurement's, named by `against`): the same numbers of
    /// lights and views, and each pair's stored directions within
    /// [`DIRECTION_TOLERANCE_DEG`] of the directions at its indices. Indices alone would let
    /// a set chosen on one dome pass on another of the same size and measure the wrong
    /// pairs; `path` names the file in errors.
    ///
    /// # Errors
    /// [`Error::File`] naming `path`, the first offending pair and both directions.
    pub fn sample_set_on(
        &self,
        path: &Path,
        lights: &Sampling,
        views: &Sampling,
        against: &str,
    ) -> Result<SampleSet> {
        let bad = |what: String| Error::File { path: path.to_path_buf(), what };
        let set = self.sample_set().map_err(|e| bad(e.to_string()))?;
        if (set.light_count, set.view_count) != (lights.len(), views.len()) {
            return Err(bad(format!(
                "indexes {}×{} light×view directions, {against} has {}×{}",
                set.light_count,
                set.view_count,
                lights.len(),
                views.len()
            )));
        }
        for (pair, dirs) in self.pairs.iter().zip(&self.directions) {
            let (l, v) = (lights.direction(pair[0]), views.direction(pair[1]));
            let stored_l = Direction::from_degrees(dirs.light[0], dirs.light[1]);
            let stored_v = Direction::from_degrees(dirs.view[0], dirs.view[1]);
            let off = l.angle_to(&stored_l).max(v.angle_to(&stored_v)).to_degrees();
            if off.is_nan() || off > DIRECTION_TOLERANCE_DEG {
                return Err(bad(format!(
                    "pair [{}, {}] was chosen at light {:?} / view {:?} (θ, φ in degrees), but {against} has {:?} / {:?} there: the set belongs to other directions",
                    pair[0],
                    pair[1],
                    dirs.light,
                    dirs.view,
                    l.degrees(),
                    v.degrees()
                )));
            }
        }
        Ok(set)
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        // Serialising plain structs of numbers and strings cannot fail; non-finite κ
        // becomes `null` in serde_json.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses and checks a file's text (`path` only names it in errors).
    ///
    /// # Errors
    /// [`Error::File`] if the JSON does not parse, has another `format`, or its pairs
    /// are out of range, repeated, or disagree with `directions` or `cost`.
    pub fn from_json(text: &str, path: &Path) -> Result<Self> {
        let bad = |what: String| Error::File { path: path.to_path_buf(), what };
        let file: SampleSetFile =
            serde_json::from_str(text).map_err(|e| bad(format!("not a sample-set file: {e}")))?;
        if file.format != Self::FORMAT {
            return Err(bad(format!("format {:?}, expected {:?}", file.format, Self::FORMAT)));
        }
        if file.directions.len() != file.pairs.len() {
            return Err(bad(format!(
                "{} pairs but {} directions",
                file.pairs.len(),
                file.directions.len()
            )));
        }
        let set = file.sample_set().map_err(|e| bad(e.to_string()))?;
        if set.cost() != file.cost {
            return Err(bad(format!(
                "cost {:?} does not match the pairs ({:?})",
                file.cost,
                set.cost()
            )));
        }
        Ok(file)
    }

    /// Reads and checks a file.
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be read, else as [`SampleSetFile::from_json`].
    pub fn read(path: &Path) -> Result<Self> {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut btf_core::open_input(path)?, &mut text)
            .map_err(|e| btf_core::Error::io(path, e))?;
        Self::from_json(&text, path)
    }

    /// Writes the file atomically.
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be written.
    pub fn write(&self, path: &Path) -> Result<()> {
        btf_core::write_atomic(path, self.to_json().as_bytes())?;
        Ok(())
    }
}

/// κ in JSON: a number, or `null` for `∞` (a rank-deficient set; JSON has no infinity).
mod kappa_json {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(kappa: &f64, s: S) -> Result<S::Ok, S::Error> {
        if kappa.is_finite() { s.serialize_f64(*kappa) } else { s.serialize_none() }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}
