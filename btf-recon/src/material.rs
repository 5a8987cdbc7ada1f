//! A whole material: colour model 11, one model per channel, back to linear RGB.

use std::borrow::Cow;
use std::ops::Range;
use std::time::Instant;

use btf_color::ModelChannel;
use btf_core::{Btf, Limits, NoProgress, Progress};
use btf_model::LinearModel;
use serde::Serialize;

use crate::channels::{ChannelModels, check_models};
use crate::cv::CvReport;
use crate::guard::{Guard, GuardReport, clamp_values, zero_negative_rgb};
use crate::measurement::{Measurement, Noise};
use crate::metrics::{self, ChannelErrors};
use crate::patches::{self, DEFAULT_BATCH_BYTES, PatchGrid};
use crate::reconstructor::{Reconstructor, SolveInfo, Solver, project_into};
use crate::{Error, Result};

/// Parameters of a material reconstruction: [`ReconParams::default`] or
/// [`ReconParams::for_model`], then the setters.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ReconParams {
    /// How coefficients are solved. Default: the paper's pseudo-inverse.
    pub solver: Solver,
    /// Memory of one batch of patch buffers. Default [`DEFAULT_BATCH_BYTES`] (64 MiB).
    pub batch_bytes: usize,
    /// Bounds on the result. Default [`Guard::Measured`]; a model file's training range
    /// ([`Guard::Training`]) where the caller has one, [`Guard::Off`] for the raw solution.
    pub guard: Guard,
}

impl Default for ReconParams {
    fn default() -> Self {
        ReconParams {
            solver: Solver::default(),
            batch_bytes: DEFAULT_BATCH_BYTES,
            guard: Guard::default(),
        }
    }
}

impl ReconParams {
    /// The defaults with `model`'s own guard ([`Guard::for_model`]: the range its training
    /// materials span, where the model file records it).
    pub fn for_model(model: &btf_model::ClusterModel) -> Self {
        ReconParams::default().guard(Guard::for_model(model))
    }

    /// How coefficients are solved.
    pub fn solver(mut self, solver: Solver) -> Self {
        self.solver = solver;
        self
    }

    /// The memory of one batch of patch buffers, in bytes.
    pub fn batch_bytes(mut self, batch_bytes: usize) -> Self {
        self.batch_bytes = batch_bytes;
        self
    }

    /// The bounds on the result.
    pub fn guard(mut self, guard: Guard) -> Self {
        self.guard = guard;
        self
    }
}

/// What a reconstruction did: per channel the factorisation, and what the guard changed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReconReport {
    /// Per colour-model-11 channel: rank, condition, λ (`solves` in JSON, where
    /// `channels` names channels).
    #[serde(rename = "solves")]
    pub channels: Vec<ChannelReport>,
    /// The bounds applied and how many values they changed.
    pub guard: GuardReport,
}

/// What was done for one channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelReport {
    /// `log_y`, `u_over_y` or `v_over_y`.
    pub channel: &'static str,
    /// The factorisation.
    pub solve: SolveInfo,
    /// The cross-validation curve, for [`Solver::RidgeCv`].
    pub cross_validation: Option<CvReport>,
}

impl ChannelReport {
    /// The report of channel `c` solved by `rec`.
    pub(crate) fn new(c: usize, rec: &Reconstructor<'_>, cv: Option<CvReport>) -> Self {
        ChannelReport {
            channel: ModelChannel::ALL[c].name(),
            solve: rec.info().clone(),
            cross_validation: cv,
        }
    }
}

/// `measurement` in colour model 11: itself, or an encoded copy.
pub(crate) fn in_model11(measurement: &Measurement) -> Result<Cow<'_, Measurement>> {
    if measurement.is_model11() {
        return Ok(Cow::Borrowed(measurement));
    }
    let mut m = measurement.clone();
    m.encode_model11()?;
    Ok(Cow::Owned(m))
}

/// Reconstructs a material in colour model 11 from a sparse measurement (linear RGB, or
/// already colour model 11): per channel its model's [`Reconstructor`] (built with
/// `params.solver`) and the blended patch reconstruction. The result's channels are
/// `log_y`, `u_over_y`, `v_over_y`. Each channel is then bounded by `params.guard`
/// (counted in the report; negative RGB is left to [`reconstruct_material`]).
///
/// # Errors
/// [`Error::Mismatch`] if models and measurement disagree (channels, samplings); the
/// reconstructor's errors (rank, sample set, texture size); [`Error::Cancelled`].
pub fn reconstruct_model11(
    models: &ChannelModels<'_>,
    measurement: &Measurement,
    params: &ReconParams,
    progress: &dyn Progress,
) -> Result<(Btf, ReconReport)> {
    reconstruct_model11_rows(models, measurement, 0..measurement.height(), params, progress)
}

/// [`reconstruct_model11`] of the texel rows `rows` only: a `W × rows.len()` BTF whose
/// values are bit-identical to those rows of the whole reconstruction (on the same
/// machine and build). Everything that depends on the whole measurement (the solver's
/// cross-validation, the measured guard's bounds) is still computed from all of it; only
/// the patches that cover the band are reconstructed (the band and `p − 1` rows on either
/// side). The report's guard counts are the band's, so the counts of bands that partition
/// the texture add up to the whole reconstruction's.
///
/// # Errors
/// As [`reconstruct_model11`]; [`Error::InvalidParameter`] for an empty band or one past
/// the texture's last row.
pub fn reconstruct_model11_rows(
    models: &ChannelModels<'_>,
    measurement: &Measurement,
    rows: Range<usize>,
    params: &ReconParams,
    progress: &dyn Progress,
) -> Result<(Btf, ReconReport)> {
    check_models(models, measurement.lights(), measurement.views())?;
    let (w, h) = (measurement.width(), measurement.height());
    if rows.is_empty() || rows.end > h {
        return Err(Error::invalid_parameter(
            "reconstruction",
            format!(
                "texel rows {}..{} are not a band of a texture of {h} rows",
                rows.start, rows.end
            ),
        ));
    }
    let meas = &*in_model11(measurement)?;
    let band = rows.len();
    let mut out = Btf::zeros(
        w,
        band,
        ModelChannel::names(),
        meas.lights().clone(),
        meas.views().clone(),
        &Limits::default(),
    )?;
    let (n, ns) = (out.pairs(), meas.pairs().len());
    let plane = out.texels() * n;
    // The rows whose patches cover the band, in whole batches as the whole texture cuts
    // them, per channel model: [y0, y1).
    let mut crops = Vec::with_capacity(3);
    for model in models {
        let p = model.kind().patch();
        PatchGrid::new(w, h, p)?;
        let (r, _) =
            patches::batch_shape(w, p, ns, model.components(), model.pairs(), params.batch_bytes);
        let crop = patches::crop_rows(&rows, h, p, r);
        crops.push((crop.start, crop.end, PatchGrid::new(w, crop.len(), p)?));
    }
    progress.begin("reconstruct", crops.iter().map(|c| c.2.positions() as u64).sum());
    let mut reports = Vec::with_capacity(3);
    let bounds = params.guard.bounds([0, 1, 2].map(|c| meas.channel_slice(c)));
    let mut clamped = [0u64; 3];
    for (c, model) in models.iter().enumerate() {
        let (rec, cv) = Reconstructor::with_solver(
            *model,
            meas.pairs(),
            &params.solver,
            Some((meas.channel(c), w, h)),
        )?;
        let (y0, y1, grid) = crops[c];
        let src = &meas.channel_slice(c)[y0 * w * ns..y1 * w * ns];
        let slot = &mut out.data_mut()[c * plane..(c + 1) * plane];
        if (y0, y1) == (rows.start, rows.end) {
            rec.reconstruct_into(src, grid, slot, params.batch_bytes, progress)?;
        } else {
            let mut crop = Limits::default().try_filled(
                "the rows around a band",
                (grid.texels() * n) as u128,
                0.0f32,
            )?;
            rec.reconstruct_into(src, grid, &mut crop, params.batch_bytes, progress)?;
            let first = (rows.start - y0) * w * n;
            slot.copy_from_slice(&crop[first..first + plane]);
        }
        if let Some(b) = &bounds {
            clamped[c] = clamp_values(slot, b[c]);
        }
        reports.push(ChannelReport::new(c, &rec, cv));
    }
    progress.finish();
    let guard = GuardReport {
        mode: params.guard.mode().to_string(),
        bounds,
        clamped,
        negative_rgb: 0,
        values_per_channel: plane as u64,
        shrunk_texels: None,
    };
    if guard.clamped.iter().any(|&n| n > 0) {
        log::info!(
            "guard ({}): clamped {:?} values of {} per channel",
            guard.mode,
            guard.clamped,
            plane
        );
    }
    Ok((out, ReconReport { channels: reports, guard }))
}

/// [`reconstruct_model11`] followed by the exact colour-model-11 inverse: the
/// reconstructed material in linear RGB. Unless the guard is off, negative RGB values
/// (chromaticities inside the bounds of each channel but outside the colour gamut) are
/// set to 0 and counted.
///
/// # Errors
/// As [`reconstruct_model11`].
pub fn reconstruct_material(
    models: &ChannelModels<'_>,
    measurement: &Measurement,
    params: &ReconParams,
    progress: &dyn Progress,
) -> Result<(Btf, ReconReport)> {
    reconstruct_material_rows(models, measurement, 0..measurement.height(), params, progress)
}

/// [`reconstruct_material`] of the texel rows `rows` only, bit-identical to those rows of
/// the whole result (see [`reconstruct_model11_rows`]): the unit of a tiled
/// reconstruction ([`crate::ReconTile`]).
///
/// # Errors
/// As [`reconstruct_model11_rows`].
pub fn reconstruct_material_rows(
    models: &ChannelModels<'_>,
    measurement: &Measurement,
    rows: Range<usize>,
    params: &ReconParams,
    progress: &dyn Progress,
) -> Result<(Btf, ReconReport)> {
    let (mut btf, mut report) =
        reconstruct_model11_rows(models, measurement, rows, params, progress)?;
    btf.decode_model11()?;
    if params.guard != Guard::Off {
        report.guard.negative_rgb = zero_negative_rgb(&mut btf);
    }
    Ok((btf, report))
}

/// The projection `U(UᵀB)` of a fully measured material (colour model 11) onto the
/// models, on the same patch layout and blending as reconstruction: the error lower
/// bound. The result is in colour model 11.
///
/// # Errors
/// [`Error::Mismatch`] unless `full` is colour model 11 on the models' samplings.
pub fn project_model11(
    models: &ChannelModels<'_>,
    full: &Btf,
    batch_bytes: usize,
    progress: &dyn Progress,
) -> Result<Btf> {
    if !full.is_model11() {
        return Err(Error::mismatch(
            "project_model11: channels",
            "colour model 11",
            format!("{:?}", full.channel_names()),
        ));
    }
    check_models(models, full.lights(), full.views())?;
    let mut out = full.clone();
    let plane = full.texels() * full.pairs();
    for (c, model) in models.iter().enumerate() {
        let grid = PatchGrid::new(full.width(), full.height(), model.kind().patch())?;
        let src = &full.data()[c * plane..(c + 1) * plane];
        project_into(
            *model,
            src,
            grid,
            &mut out.data_mut()[c * plane..(c + 1) * plane],
            batch_bytes,
            progress,
        )?;
    }
    Ok(out)
}

/// The result of [`evaluate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Relative Frobenius error of the projection `U(UᵀB)` per channel (lower bound).
    pub projection_error: ChannelErrors,
    /// Relative Frobenius error of the reconstruction from the sparse measurement.
    pub reconstruction_error: ChannelErrors,
    /// Relative Frobenius error of the reconstruction in linear RGB, over all values: the
    /// error a renderer sees.
    pub rgb_error: f64,
    /// PSNR (dB) of the reconstruction in linear RGB, peak = the reference's maximum, the
    /// estimate as it is ([`metrics::psnr`]).
    pub psnr_rgb: f64,
    /// The same PSNR with the estimate clamped to the reference's range
    /// ([`metrics::psnr_clamped`]): what a clipping display shows.
    pub psnr_rgb_clamped: f64,
    /// Fraction of RGB values below 0, above twice the reference's maximum, or not finite.
    pub out_of_range: f64,
    /// What the guard did.
    pub guard: GuardReport,
    /// Wall time of the reconstruction (colour transform, factorisations, patch
    /// products, inverse colour transform), without simulation, projection and errors.
    pub seconds: f64,
    /// Per channel: rank, condition, λ (`solves` in JSON, where `channels` names channels).
    #[serde(rename = "solves")]
    pub channels: Vec<ChannelReport>,
}

/// Simulates a sparse measurement of a fully measured material at `pairs` (optionally
/// noisy), reconstructs it, and compares against the full data: projection and
/// reconstruction errors per channel (colour model 11), and in linear RGB the relative
/// error, PSNR (plain and clamped) and the out-of-range fraction. Returns the
/// reconstruction (linear RGB, guarded as [`reconstruct_material`] guards it) too. `full` may be linear RGB or colour model 11.
///
/// # Errors
/// As [`reconstruct_model11`], [`project_model11`], [`Measurement::simulate`].
pub fn evaluate(
    models: &ChannelModels<'_>,
    full: &Btf,
    pairs: &[(usize, usize)],
    noise: Option<&Noise>,
    params: &ReconParams,
    progress: &dyn Progress,
) -> Result<(Evaluation, Btf)> {
    evaluate_with_projection(models, full, pairs, noise, params, None, progress)
}

/// [`evaluate`], given the projection errors of `models` on `full` if the caller has them
/// already ([`metrics::projection_errors`]): they do not depend on the pairs, and each is a
/// full projection of the material, the most expensive part of an evaluation at large `k`,
/// so an experiment that evaluates several samplings with one model computes them once.
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_with_projection(
    models: &ChannelModels<'_>,
    full: &Btf,
    pairs: &[(usize, usize)],
    noise: Option<&Noise>,
    params: &ReconParams,
    projection_error: Option<metrics::ChannelErrors>,
    progress: &dyn Progress,
) -> Result<(Evaluation, Btf)> {
    // Only one copy of the truth is held besides the caller's: the model-11 form the errors
    // are taken in (the caller's own if it is model 11); RGB values are decoded as needed.
    let encoded;
    let model11 = if full.is_model11() {
        full
    } else {
        let mut m = full.clone();
        m.encode_model11()?;
        encoded = m;
        &encoded
    };
    let measurement = Measurement::simulate_rgb(full, pairs, noise)?;
    let start = Instant::now();
    let (mut rec, report) = reconstruct_model11(models, &measurement, params, progress)?;
    drop(measurement);
    let mut seconds = start.elapsed().as_secs_f64();
    let rec_error = metrics::channel_errors(model11, &rec)?;
    let start = Instant::now();
    rec.decode_model11()?;
    let mut guard = report.guard;
    if params.guard != Guard::Off {
        guard.negative_rgb = zero_negative_rgb(&mut rec);
    }
    seconds += start.elapsed().as_secs_f64();
    let rgb = metrics::compare_rgb(full, &rec)?;
    let projection_error = match projection_error {
        Some(known) => known,
        None => metrics::projection_errors(models, model11, params.batch_bytes, &NoProgress)?,
    };
    Ok((
        Evaluation {
            projection_error,
            reconstruction_error: rec_error,
            rgb_error: rgb.relative_error,
            psnr_rgb: rgb.psnr,
            psnr_rgb_clamped: rgb.psnr_clamped,
            out_of_range: rgb.out_of_range,
            guard,
            seconds,
            channels: report.channels,
        },
        rec,
    ))
}

/// The pairs of a sample set, checked against a model's samplings (the set's light and
/// view counts must be the model's).
///
/// # Errors
/// [`Error::Mismatch`] for a set chosen on other samplings; [`Error::Sampling`] for
/// out-of-range or repeated pairs.
pub fn sample_pairs<'s>(
    set: &'s btf_sampling::SampleSet,
    model: &dyn LinearModel,
) -> Result<&'s [(usize, usize)]> {
    set.validate()?;
    let (nl, nv) = (model.lights().len(), model.views().len());
    if (set.light_count, set.view_count) != (nl, nv) {
        return Err(Error::mismatch(
            "sample set: light×view directions (the model's)",
            format!("{nl}×{nv}"),
            format!("{}×{}", set.light_count, set.view_count),
        ));
    }
    Ok(&set.pairs)
}
