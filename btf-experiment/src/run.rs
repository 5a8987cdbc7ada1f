//! One class at a time: database, models, samplings, reconstructions, errors.

use std::path::Path;

use btf_color::ModelChannel;
use btf_core::{Btf, Flow, MaterialSet, MaterialSource, Progress, Sampling};
use btf_model::{
    ChannelModel, ClusterFitParams, ClusterModel, FitOutcome, Fitter, LinearModel, ModelKind,
    fit_cluster,
};
use btf_recon::{
    ChannelErrors, ChannelModels, CrossValidation, Guard, ReconParams, Solver,
    evaluate_with_projection, projection_error,
};
use btf_sampling::{PairRows, SampleSet, StrategyParams};
use btf_synth::{Class, ClassSource, MaterialSpec, SynthOptions};
use serde::{Deserialize, Serialize};

use crate::{Error, Preset, Result, StageStat, Stopwatch, figures};

/// Every material of `source`, generated now and held in memory: both the ABRDF and the
/// ABTF fit use them.
fn generate(source: &dyn MaterialSource, progress: &dyn Progress) -> Result<MaterialSet> {
    progress.begin("synth", source.len() as u64);
    let mut set = MaterialSet::new();
    for i in 0..source.len() {
        set.push(source.name(i), source.load(i)?);
        if progress.advance(1) == Flow::Stop {
            progress.finish();
            return Err(Error::Cancelled);
        }
    }
    progress.finish();
    Ok(set)
}

/// Errors of one sampling of one model on the held-out material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SamplingResult {
    /// Strategy name (`pmap5`, `alg1`, …).
    pub strategy: String,
    /// Number of direction pairs measured.
    pub pairs: usize,
    /// Distinct lights and cameras (dome shots and cameras).
    pub lights: usize,
    /// Distinct cameras.
    pub views: usize,
    /// κ of the sample set for the log Y basis.
    pub kappa: f64,
    /// Relative reconstruction error per channel (log Y, U/Y, V/Y).
    pub reconstruction_error: [f64; 3],
    /// Relative error in linear RGB, over all values (what a renderer sees).
    pub rgb_error: f64,
    /// RGB PSNR in dB of the reconstruction as it is (peak: the truth's maximum).
    pub psnr_rgb: f64,
    /// RGB PSNR in dB with the reconstruction clamped to the truth's range (a clipping
    /// display's view; an extra figure).
    pub psnr_rgb_clamped: f64,
    /// Fraction of RGB values below 0 or above twice the truth's maximum.
    pub out_of_range: f64,
    /// Fraction of colour-model-11 values the reconstruction's guard clamped.
    pub guard_clamped: f64,
    /// The pairs, for figure 3b.
    pub set: Option<SampleSet>,
}

/// One point of a sweep: a reconstruction of the held-out material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// `abrdf` or `abtf`.
    pub model: String,
    /// Basis vectors used (log Y).
    pub k: usize,
    /// Direction pairs measured.
    pub pairs: usize,
    /// Strategy of the sample set; `+ridge` appended where `MU` was rank-deficient and the
    /// cross-validated ridge solution stands in for the pseudo-inverse.
    pub strategy: String,
    /// κ of the sample set for the log Y basis used.
    pub kappa: f64,
    /// Relative log Y reconstruction error; `None` if the reconstruction failed.
    pub log_y: Option<f64>,
}

/// Version of [`ClassResult`]'s fields: a stored result of another version was measured
/// differently (other metrics, other safeguards) and is recomputed rather than reused.
pub const CLASS_RESULT_VERSION: u32 = 2;

/// Everything measured for one class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassResult {
    /// Class id.
    pub class: String,
    /// Table 1: projection error (log Y) of the held-out material on its own rank-`own_rank`
    /// factorisation.
    pub own_projection: f64,
    /// Table 1: `(k, log Y projection error)` for the ABRDF bases.
    pub abrdf_projection: Vec<(usize, f64)>,
    /// Table 1: `(k, log Y projection error)` for the ABTF bases.
    pub abtf_projection: Vec<(usize, f64)>,
    /// Table 2: ABRDF model with `abrdf_table2` vectors: projection error per channel.
    pub abrdf_proj: [f64; 3],
    /// Table 2: ABRDF reconstructions (pmap, optimised).
    pub abrdf_samplings: Vec<SamplingResult>,
    /// Table 2: ABTF projection error per channel.
    pub abtf_proj: [f64; 3],
    /// Table 2: ABTF reconstructions (pmap, optimised).
    pub abtf_samplings: Vec<SamplingResult>,
    /// ABRDF and ABTF basis sizes actually used in Table 2 (clamped by the data).
    pub table2_k: [usize; 2],
    /// Sweep of the number of samples (empty unless [`Preset::sweeps`]).
    #[serde(default)]
    pub sweep_samples: Vec<SweepPoint>,
    /// Sweep of the basis size (empty unless [`Preset::sweeps`]).
    #[serde(default)]
    pub sweep_basis: Vec<SweepPoint>,
    /// Stages of this class.
    pub stages: Vec<StageStat>,
}

/// About `count` budgets from `lo` to `hi`, spaced geometrically, distinct, both ends in.
pub fn sweep_budgets(lo: usize, hi: usize, count: usize) -> Vec<usize> {
    if lo == 0 || hi < lo {
        return Vec::new();
    }
    let n = count.max(2) - 1;
    let ratio = (hi as f64 / lo as f64).powf(1.0 / n as f64);
    let mut out: Vec<usize> =
        (0..=n).map(|i| ((lo as f64) * ratio.powi(i as i32)).round() as usize).collect();
    out[0] = lo;
    out[n] = hi;
    out.dedup();
    out
}

/// A reconstruction for a sweep (a failed one is recorded as `None`).
fn sweep_point(
    label: &str,
    models: &Truncated,
    test: &Btf,
    set: SampleSet,
    chosen_for_this_basis: bool,
    progress: &dyn Progress,
) -> Result<SweepPoint> {
    let (k, pairs, strategy) = (models[0].components(), set.pairs.len(), set.strategy.clone());
    // A set chosen for this very basis carries its κ; only a truncated basis needs it anew
    // (PairRows copies the basis, 1.7 GB at the paper's ABTF size).
    let kappa = if set.kappa.is_finite() && chosen_for_this_basis {
        set.kappa
    } else {
        PairRows::new(&models[0]).kappa_svd(&set.rows()).unwrap_or(f64::INFINITY)
    };
    // A sweep reads only the reconstruction error: NaN stands for the projection errors,
    // which are not computed.
    let (log_y, strategy) = match reconstruct(models, test, set, [f64::NAN; 3], progress) {
        Ok(rec) => (Some(rec.result.reconstruction_error[0]), rec.result.strategy),
        Err(Error::Recon(e)) => {
            log::warn!("sweep {label} k={k} pairs={pairs}: {e}");
            (None, strategy)
        }
        Err(e) => return Err(e),
    };
    Ok(SweepPoint { model: label.into(), k, pairs, strategy, kappa, log_y })
}

/// Training materials larger than this (all of a class's together) are not held in memory.
const IN_MEMORY_TRAINING_BYTES: usize = 8 << 30;

fn fit(
    source: &dyn MaterialSource,
    kind: ModelKind,
    components: [usize; 3],
    keep: usize,
    seed: u64,
    progress: &dyn Progress,
) -> Result<ClusterModel> {
    let params = ClusterFitParams::new(kind).components(components).keep(keep).seed(seed);
    match fit_cluster(source, &params, progress)? {
        FitOutcome::Done(model) => Ok(model),
        FitOutcome::Stopped { .. } => Err(Error::Cancelled),
    }
}

/// A cluster model's three channels truncated to some size, with the guard its
/// reconstructions get: the training range the fit recorded.
struct Truncated {
    channels: [ChannelModel; 3],
    guard: Guard,
}

impl std::ops::Index<usize> for Truncated {
    type Output = ChannelModel;
    fn index(&self, c: usize) -> &ChannelModel {
        &self.channels[c]
    }
}

/// The guard of reconstructions with `model`: its recorded training range, unless off.
fn guard_of(model: &ClusterModel, on: bool) -> Guard {
    if on { Guard::for_model(model) } else { Guard::Off }
}

/// The model's three channels truncated to `k` vectors (each clamped to what it has).
fn truncated(model: &ClusterModel, k: usize, guard: bool) -> Truncated {
    Truncated {
        channels: ModelChannel::ALL.map(|c| {
            let mut m = model.channel(c).clone();
            m.truncate(k);
            m
        }),
        guard: guard_of(model, guard),
    }
}

/// [`truncated`] of a model no longer needed whole: its channels are moved, not copied
/// (an ABTF model at the paper's size is 5 GB).
fn into_truncated(model: ClusterModel, k: usize, guard: bool) -> Truncated {
    let guard = guard_of(&model, guard);
    let mut channels = model.into_channels();
    for m in &mut channels {
        m.truncate(k);
    }
    Truncated { channels, guard }
}

fn refs(models: &Truncated) -> ChannelModels<'_> {
    let m = &models.channels;
    [&m[0] as &dyn LinearModel, &m[1], &m[2]]
}

/// Projection errors per channel; `log_y`, when given, is the log-Y error already known
/// for this very basis (from Table 1) and is not computed again.
fn projection(
    models: &Truncated,
    log_y: Option<f64>,
    test11: &Btf,
    progress: &dyn Progress,
) -> Result<[f64; 3]> {
    let batch = ReconParams::default().batch_bytes;
    let mut out = [0.0; 3];
    for (c, slot) in out.iter_mut().enumerate() {
        *slot = match (c, log_y) {
            (0, Some(e)) => e,
            _ => projection_error(&models[c], test11, c, batch, progress)?,
        };
    }
    Ok(out)
}

/// The log-Y projection error of a model truncated to `k` vectors (Table 1), copying only
/// the log-Y channel.
fn log_y_projection(
    model: &ClusterModel,
    k: usize,
    test11: &Btf,
    progress: &dyn Progress,
) -> Result<f64> {
    let mut log_y = model.channel(ModelChannel::LogY).clone();
    log_y.truncate(k);
    let batch = ReconParams::default().batch_bytes;
    Ok(projection_error(&log_y, test11, 0, batch, progress)?)
}

/// Projection error of the held-out log Y channel on its own rank-`k` SVD (Table 1 "FMF").
fn own_projection(test11: &Btf, k: usize, seed: u64) -> Result<f64> {
    let data = test11.channel_matrix(ModelChannel::LogY.index());
    let space = Fitter::default().fit(data, k, seed)?;
    Ok(space.projection_error(data)?)
}

struct Reconstructed {
    result: SamplingResult,
    btf: Btf,
}

/// `projection`: the models' projection errors on `test`, known to the caller (they do not
/// depend on the set, and recomputing them is a full projection per channel).
fn reconstruct(
    models: &Truncated,
    test: &Btf,
    set: SampleSet,
    projection: [f64; 3],
    progress: &dyn Progress,
) -> Result<Reconstructed> {
    let mut strategy = set.strategy.clone();
    let plain = ReconParams::default().guard(models.guard.clone());
    let (eval, btf) = match evaluate_with_projection(
        &refs(models),
        test,
        &set.pairs,
        None,
        &plain,
        Some(ChannelErrors::from_array(projection)),
        progress,
    ) {
        Err(btf_recon::Error::RankDeficient { .. }) => {
            // The paper's pseudo-inverse refuses a rank-deficient MU (it happens to a
            // fixed pmap set on some seeds); the table then shows the cross-validated
            // ridge solution instead, marked `+ridge`, rather than losing the class.
            log::warn!(
                "{strategy}: MU is rank-deficient; reconstructing with ridge (cross-validated λ)"
            );
            strategy.push_str("+ridge");
            let params = plain.clone().solver(Solver::RidgeCv(CrossValidation {
                seed: set.seed,
                ..CrossValidation::default()
            }));
            evaluate_with_projection(
                &refs(models),
                test,
                &set.pairs,
                None,
                &params,
                Some(ChannelErrors::from_array(projection)),
                progress,
            )?
        }
        other => other?,
    };
    let cost = set.cost();
    Ok(Reconstructed {
        result: SamplingResult {
            strategy,
            pairs: cost.pairs,
            lights: cost.lights,
            views: cost.cameras,
            kappa: set.kappa,
            reconstruction_error: eval.reconstruction_error.to_array(),
            rgb_error: eval.rgb_error,
            psnr_rgb: eval.psnr_rgb,
            psnr_rgb_clamped: eval.psnr_rgb_clamped,
            out_of_range: eval.out_of_range,
            guard_clamped: eval.guard.clamped_fraction(),
            set: Some(set),
        },
        btf,
    })
}

/// Runs the experiment for one class. With `figures_dir`, writes the class's figure-4
/// renderings and difference images there.
pub fn run_class(
    class: Class,
    preset: &Preset,
    figures_dir: Option<&Path>,
    progress: &dyn Progress,
) -> Result<ClassResult> {
    let sampling = Sampling::by_name(&preset.sampling).ok_or_else(|| {
        Error::invalid_parameter("preset", format!("unknown sampling {:?}", preset.sampling))
    })?;
    let id = class.id();
    let mut clock = Stopwatch::new();
    let options = SynthOptions::default();

    let class_source =
        ClassSource::training(class, preset.size, sampling.clone(), sampling.clone())
            .with_seed(preset.seed);
    let in_memory = training_in_memory(&class_source, &sampling, preset, &mut clock, id, progress)?;
    let train: &dyn MaterialSource = match &in_memory {
        Some(m) => m,
        None => &class_source,
    };
    let spec = MaterialSpec { class, index: 12, size: preset.size, seed: preset.seed };
    let test = clock.stage(format!("{id}/synth-test"), || {
        btf_synth::generate(&spec, &sampling, &sampling, &options, progress)
    })?;
    // Figure 4 renders the truth now; the reconstructions are rendered as they are made,
    // so only the colour-model-11 truth is kept from here on.
    let mut figure = match figures_dir {
        Some(dir) if preset.render_size > 0 => {
            Some(clock.stage(format!("{id}/figure-truth"), || {
                figures::Figure4::new(dir, id, &test, preset.render_size, progress)
            })?)
        }
        _ => None,
    };
    let mut test11 = test;
    test11.encode_model11()?;

    let (abrdf, abtf) = fit_both(train, preset, &mut clock, id, progress)?;
    drop(in_memory);

    // Table 1.
    let (own_projection, abrdf_projection, abtf_projection) =
        clock.stage(format!("{id}/table1"), || table1(&abrdf, &abtf, &test11, preset, progress))?;

    // Table 2.
    let abrdf2 = truncated(&abrdf, preset.abrdf_table2, preset.guard);
    // The whole ABTF model is needed again only by the sweeps.
    let (abtf2, abtf) = if preset.sweeps {
        (truncated(&abtf, preset.abtf_keep, preset.guard), Some(abtf))
    } else {
        (into_truncated(abtf, preset.abtf_keep, preset.guard), None)
    };
    let table2_k = [abrdf2[0].components(), abtf2[0].components()];
    // Table 1 has the log-Y projection of these sizes already when it lists them.
    let known = |table1: &[(usize, f64)], k: usize| table1.iter().find(|e| e.0 == k).map(|e| e.1);
    let abrdf_proj = clock.stage(format!("{id}/projection-abrdf"), || {
        projection(&abrdf2, known(&abrdf_projection, table2_k[0]), &test11, progress)
    })?;
    let abtf_proj = clock.stage(format!("{id}/projection-abtf"), || {
        projection(&abtf2, known(&abtf_projection, table2_k[1]), &test11, progress)
    })?;
    let sampler = Sampler {
        id,
        preset,
        pmap: format!("pmap{}", preset.pmap_grid),
        params: StrategyParams::default().steps(Some(preset.alg1_steps)),
        test11: &test11,
        progress,
    };
    let abrdf_samplings = sampler.run(&mut clock, &mut figure, "abrdf", &abrdf2, abrdf_proj)?;
    let abtf_samplings = sampler.run(&mut clock, &mut figure, "abtf", &abtf2, abtf_proj)?;

    let (sweep_samples, sweep_basis) = match &abtf {
        Some(abtf) => {
            let pmap_pairs = abtf_samplings.first().map_or(0, |r| r.pairs);
            clock.stage(format!("{id}/sweeps"), || {
                sampler.sweeps(
                    [
                        ("abrdf", &abrdf2, &abrdf, &preset.abrdf_table1, &abrdf_samplings),
                        ("abtf", &abtf2, abtf, &preset.abtf_table1, &abtf_samplings),
                    ],
                    pmap_pairs,
                )
            })?
        }
        None => (Vec::new(), Vec::new()),
    };

    if let Some(figure) = figure {
        clock.stage(format!("{id}/figures"), || figure.finish())?;
    }

    Ok(ClassResult {
        class: id.to_string(),
        own_projection,
        abrdf_projection,
        abtf_projection,
        abrdf_proj,
        abrdf_samplings,
        abtf_proj,
        abtf_samplings,
        table2_k,
        sweep_samples,
        sweep_basis,
        stages: clock.into_stats(),
    })
}

/// The class's training materials, generated once and held in memory if they fit in
/// [`IN_MEMORY_TRAINING_BYTES`]; `None`: each fit generates them again.
fn training_in_memory(
    class_source: &ClassSource,
    sampling: &Sampling,
    preset: &Preset,
    clock: &mut Stopwatch,
    id: &str,
    progress: &dyn Progress,
) -> Result<Option<MaterialSet>> {
    // Both fits read every training material. Held in memory they are generated once; past
    // IN_MEMORY_TRAINING_BYTES (the paper preset's 11 materials are 49 GB) each fit
    // generates them again, one at a time (generation is deterministic: the same data).
    let pairs = sampling.len() * sampling.len();
    let train_bytes = class_source.len() * preset.size * preset.size * pairs * 3 * 4;
    if train_bytes <= IN_MEMORY_TRAINING_BYTES {
        return Ok(Some(clock.stage(format!("{id}/synth"), || generate(class_source, progress))?));
    }
    log::info!(
        "{id}: training materials ({:.1} GB) generated on demand by each fit",
        train_bytes as f64 / 1e9
    );
    Ok(None)
}

/// The class's ABRDF and ABTF models, fitted to `train`.
fn fit_both(
    train: &dyn MaterialSource,
    preset: &Preset,
    clock: &mut Stopwatch,
    id: &str,
    progress: &dyn Progress,
) -> Result<(ClusterModel, ClusterModel)> {
    let abrdf = clock.stage(format!("{id}/fit-abrdf"), || {
        fit(
            train,
            ModelKind::Abrdf,
            preset.abrdf_components,
            preset.abrdf_keep,
            preset.seed,
            progress,
        )
    })?;
    let abtf = clock.stage(format!("{id}/fit-abtf"), || {
        fit(
            train,
            ModelKind::Abtf { patch: preset.patch },
            preset.abtf_components,
            preset.abtf_keep,
            preset.seed,
            progress,
        )
    })?;
    Ok((abrdf, abtf))
}

/// Table 1: the log-Y projection error of the test material's own basis and of the
/// models' bases at the listed sizes.
type Table1 = (f64, Vec<(usize, f64)>, Vec<(usize, f64)>);

fn table1(
    abrdf: &ClusterModel,
    abtf: &ClusterModel,
    test11: &Btf,
    preset: &Preset,
    progress: &dyn Progress,
) -> Result<Table1> {
    let own = own_projection(test11, preset.own_rank, preset.seed)?;
    let mut a = Vec::new();
    for &k in &preset.abrdf_table1 {
        a.push((k, log_y_projection(abrdf, k, test11, progress)?));
    }
    let mut b = Vec::new();
    for &k in &preset.abtf_table1 {
        b.push((k, log_y_projection(abtf, k, test11, progress)?));
    }
    Ok((own, a, b))
}

/// Runs every class of the preset, in order.
pub fn run_experiment(
    preset: &Preset,
    figures_dir: Option<&Path>,
    progress: &dyn Progress,
) -> Result<Vec<ClassResult>> {
    preset.classes.iter().map(|&c| run_class(c, preset, figures_dir, progress)).collect()
}

mod sampler;
use sampler::Sampler;
#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};

    #[test]
    fn sweep_budgets_are_geometric_distinct_and_keep_both_ends() {
        // Ratio exactly 2: every point is exact.
        assert_eq!(sweep_budgets(100, 1600, 5), [100, 200, 400, 800, 1600]);
        // Rounding collides at the low end: duplicates go, the ends stay.
        let b = sweep_budgets(2, 10, 8);
        assert_eq!((b[0], *b.last().unwrap()), (2, 10));
        assert!(b.windows(2).all(|w| w[0] < w[1]), "{b:?}");
        assert_eq!(sweep_budgets(7, 7, 4), [7]);
        assert_eq!(sweep_budgets(5, 9, 1), [5, 9]);
        assert!(sweep_budgets(0, 9, 3).is_empty() && sweep_budgets(9, 5, 3).is_empty());
    }

    /// Stops once `limit` materials are done.
    struct StopAfter(u64, AtomicU64);

    impl Progress for StopAfter {
        fn begin(&self, _task: &str, _total: u64) {}
        fn finish(&self) {}
        fn advance(&self, n: u64) -> Flow {
            if self.1.fetch_add(n, Ordering::SeqCst) + n >= self.0 {
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
    }

    #[test]
    fn generated_materials_are_the_sources_and_generation_stops_when_asked() {
        let s = Sampling::regular_hemisphere(1, 4);
        let source = ClassSource::new(Class::Wood, vec![1, 2], 4, s.clone(), s);
        let set = generate(&source, &btf_core::NoProgress).unwrap();
        assert_eq!((set.len(), set.name(1)), (2, source.name(1)));
        assert_eq!(set.get(1).data(), source.load(1).unwrap().data());
        let stop = StopAfter(1, AtomicU64::new(0));
        assert!(matches!(generate(&source, &stop), Err(Error::Cancelled)));
    }
}
