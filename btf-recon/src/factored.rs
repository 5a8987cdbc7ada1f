//! A reconstruction kept as factors: with ABRDF models every texel's reconstruction is
//! `μ + U c`, so the whole texture is the product of the model's basis and one coefficient
//! row per texel, exactly the layout of a DFMF file. A 400×400 material at 151×151
//! directions is written from 3 × (22801 + 160000) × k values instead of the dense
//! 3 × 22801 × 160000 (44 GB).
//!
//! The guard must then keep that form. Clamping single values would leave the span of
//! the basis, so a texel whose reconstruction leaves the bounds is pulled instead towards
//! a reference texel that lies inside them, as little as its worst value needs:
//! `x' = ρ + α (x − ρ)` with the largest `α ∈ [0, 1]` that brings every value of the
//! texel inside. The reference `ρ` is the mean of the texels already inside, which is
//! inside too (the bounds are a box, and a box is convex), and lies in the span of the
//! basis, so `x'` keeps one coefficient row: `c' = c_ρ + α (c − c_ρ)`.

use btf_color::ColorModel;
use btf_core::{ChannelFactors, DfmfFactors, Flow, Metadata, Progress};
use btf_model::LinearModel;
use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder};

use crate::channels::{ChannelModels, check_models};
use crate::guard::GuardReport;
use crate::material::{ChannelReport, ReconParams, ReconReport, in_model11};
use crate::measurement::Measurement;
use crate::reconstructor::Reconstructor;
use crate::{Error, Result};

/// Reconstructs a material from a sparse measurement as DFMF factors in colour model 11,
/// never forming the dense result: per channel `U_c` is the model's basis (with its mean
/// as a first column for a centred model) and `SxV_c` one row of coefficients per texel.
/// Work is done in batches of texels of at most `params.batch_bytes` of reconstructed
/// values.
///
/// `params.guard` bounds each channel as [`crate::reconstruct_model11`] does, but per
/// texel (the module's documentation says how): in the report, `clamped` counts the
/// values that were outside the bounds and `shrunk_texels` the texels pulled towards the
/// reference. Negative RGB after decoding is not changed (it would need single values).
/// The factors' metadata is the default; a caller records how they were made.
///
/// # Errors
/// [`Error::InvalidParameter`] unless every model is an ABRDF model (an ABTF blends
/// overlapping patches, which share no basis of directions), or when the guard finds no
/// texel inside its bounds to serve as the reference; [`Error::Mismatch`] if models and
/// measurement disagree; the solver's errors; [`Error::Cancelled`].
pub fn reconstruct_factored(
    models: &ChannelModels<'_>,
    measurement: &Measurement,
    params: &ReconParams,
    progress: &dyn Progress,
) -> Result<(DfmfFactors, ReconReport)> {
    check_models(models, measurement.lights(), measurement.views())?;
    if let Some(m) = models.iter().find(|m| m.kind().patch() != 1) {
        return Err(Error::invalid_parameter(
            "factored reconstruction",
            format!(
                "a factored reconstruction needs ABRDF models; the {} model has {p}×{p} \
             patches, whose overlapping reconstructions share no basis of directions",
                m.channel().name(),
                p = m.kind().patch()
            ),
        ));
    }
    let meas = &*in_model11(measurement)?;
    let (w, h, m) = (meas.width(), meas.height(), meas.texels());
    let n = models[0].pairs();
    let batch = (params.batch_bytes / (4 * n).max(1)).clamp(1, m.max(1));
    let bounds = params.guard.bounds([0, 1, 2].map(|c| meas.channel_slice(c)));
    let passes = if bounds.is_some() { 2 } else { 1 };
    progress.begin("reconstruct", (3 * passes * m) as u64);
    let (mut planes, mut reports) = (Vec::with_capacity(3), Vec::with_capacity(3));
    let (mut clamped, mut shrunk) = ([0u64; 3], [0u64; 3]);
    for (c, model) in models.iter().enumerate() {
        let (rec, cv) = Reconstructor::with_solver(
            *model,
            meas.pairs(),
            &params.solver,
            Some((meas.channel(c), w, h)),
        )?;
        let mut coefficients = solve_texels(&rec, meas.channel_slice(c), batch, progress)?;
        if let Some(b) = &bounds {
            let report = guard_texels(*model, &mut coefficients, b[c], batch, progress)?;
            (clamped[c], shrunk[c]) = report;
        }
        planes.push(channel_factors(*model, coefficients));
        reports.push(ChannelReport::new(c, &rec, cv));
    }
    progress.finish();
    let guard = GuardReport {
        mode: params.guard.mode().to_string(),
        bounds,
        clamped,
        negative_rgb: 0,
        values_per_channel: (m * n) as u64,
        shrunk_texels: bounds.map(|_| shrunk),
    };
    if clamped.iter().any(|&v| v > 0) {
        log::info!(
            "guard ({}, per texel): {clamped:?} values outside the bounds in {shrunk:?} texels",
            guard.mode
        );
    }
    let factors = DfmfFactors {
        width: w,
        height: h,
        channels: ["R", "G", "B"].map(String::from).to_vec(),
        lights: meas.lights().clone(),
        views: meas.views().clone(),
        metadata: Metadata::default(),
        color_model: ColorModel::YlogUdivYVdivY,
        planes,
    };
    Ok((factors, ReconReport { channels: reports, guard }))
}

/// Coefficients of every texel, `k × m` (column `t` is texel `t`), solved in batches.
fn solve_texels(
    rec: &Reconstructor<'_>,
    measured: &[f32],
    batch: usize,
    progress: &dyn Progress,
) -> Result<Array2<f32>> {
    let ns = rec.pairs().len();
    let m = measured.len() / ns.max(1);
    let k = rec.model().basis().ncols();
    let data = btf_core::Limits::default().try_filled("the coefficients", (k * m) as u128, 0.0)?;
    let mut out = Array2::from_shape_vec((k, m).f(), data).expect("k×m");
    for t0 in (0..m).step_by(batch) {
        let t1 = (t0 + batch).min(m);
        let view = ArrayView2::from_shape((ns, t1 - t0).f(), &measured[t0 * ns..t1 * ns])
            .expect("ns values per texel");
        out.slice_mut(ndarray::s![.., t0..t1]).assign(&rec.coefficients(view));
        if progress.advance((t1 - t0) as u64) == Flow::Stop {
            return Err(Error::Cancelled);
        }
    }
    Ok(out)
}

/// `μ + U C` for the coefficient columns `C`.
fn evaluate(model: &dyn LinearModel, coefficients: ArrayView2<'_, f32>) -> Array2<f32> {
    let mut x = btf_linalg::matmul(model.basis(), coefficients);
    if let Some(mu) = model.mean() {
        for mut col in x.columns_mut() {
            col += &mu;
        }
    }
    x
}

/// The per-texel guard on one channel's coefficients (`k × m`): returns the values that
/// were outside `[lo, hi]` and the texels pulled towards the reference.
fn guard_texels(
    model: &dyn LinearModel,
    coefficients: &mut Array2<f32>,
    [lo, hi]: [f32; 2],
    batch: usize,
    progress: &dyn Progress,
) -> Result<(u64, u64)> {
    let (k, m) = coefficients.dim();
    let inside = |v: f32| v >= lo && v <= hi;
    let (mut outside_values, mut flagged) = (0u64, Vec::new());
    let mut sum = vec![0.0f64; k];
    for t0 in (0..m).step_by(batch) {
        let t1 = (t0 + batch).min(m);
        let x = evaluate(model, coefficients.slice(ndarray::s![.., t0..t1]));
        for (j, col) in x.columns().into_iter().enumerate() {
            let outside = col.iter().filter(|&&v| !inside(v)).count() as u64;
            if outside > 0 {
                outside_values += outside;
                flagged.push(t0 + j);
            } else {
                for (s, &c) in sum.iter_mut().zip(coefficients.column(t0 + j)) {
                    *s += f64::from(c);
                }
            }
        }
        if progress.advance((t1 - t0) as u64) == Flow::Stop {
            return Err(Error::Cancelled);
        }
    }
    if flagged.is_empty() {
        return Ok((0, 0));
    }
    let kept = m - flagged.len();
    if kept == 0 {
        return Err(Error::invalid_parameter(
            "factored reconstruction",
            format!(
                "the guard's {} bounds [{lo}, {hi}] hold no texel of the reconstruction, so there \
             is no reference to pull the others towards; reconstruct with the guard off",
                model.channel().name()
            ),
        ));
    }
    let reference: Array1<f32> = sum.iter().map(|s| (s / kept as f64) as f32).collect();
    let rho = evaluate(model, reference.view().insert_axis(ndarray::Axis(1)));
    let rho = rho.column(0);
    for chunk in flagged.chunks(batch) {
        let mut cols = Array2::<f32>::zeros((k, chunk.len()).f());
        for (j, &t) in chunk.iter().enumerate() {
            cols.column_mut(j).assign(&coefficients.column(t));
        }
        let x = evaluate(model, cols.view());
        for (j, &t) in chunk.iter().enumerate() {
            let alpha = shrink_factor(x.column(j).as_slice().expect("contiguous"), rho, [lo, hi]);
            let mut c = coefficients.column_mut(t);
            for (ci, &r) in c.iter_mut().zip(&reference) {
                *ci = r + alpha * (*ci - r);
            }
        }
    }
    Ok((outside_values, flagged.len() as u64))
}

/// The largest `α ∈ [0, 1]` with `ρ + α (x − ρ)` inside `[lo, hi]` at every value, for a
/// reference `ρ` inside the bounds. A non-finite value gives 0 (the reference itself).
fn shrink_factor(x: &[f32], rho: ndarray::ArrayView1<'_, f32>, [lo, hi]: [f32; 2]) -> f32 {
    let mut alpha = 1.0f64;
    for (&v, &r) in x.iter().zip(rho) {
        let (v, r) = (f64::from(v), f64::from(r));
        let limit = if !v.is_finite() {
            0.0
        } else if v > f64::from(hi) {
            (f64::from(hi) - r) / (v - r)
        } else if v < f64::from(lo) {
            (f64::from(lo) - r) / (v - r)
        } else {
            continue;
        };
        alpha = alpha.min(limit.max(0.0));
    }
    alpha as f32
}

/// One channel's DFMF planes: `U` the basis (after the mean for a centred model), `SxV`
/// the coefficients (after a column of ones), `S` the norms of `SxV`'s columns.
fn channel_factors(model: &dyn LinearModel, coefficients: Array2<f32>) -> ChannelFactors {
    let basis = model.basis();
    let (n, k) = basis.dim();
    let m = coefficients.ncols();
    let offset = usize::from(model.mean().is_some());
    let mut u = Array2::<f32>::zeros((n, k + offset));
    let mut sxv = Array2::<f32>::zeros((m, k + offset));
    if let Some(mu) = model.mean() {
        u.column_mut(0).assign(&mu);
        sxv.column_mut(0).fill(1.0);
    }
    u.slice_mut(ndarray::s![.., offset..]).assign(&basis);
    sxv.slice_mut(ndarray::s![.., offset..]).assign(&coefficients.t());
    let s = sxv
        .columns()
        .into_iter()
        .map(|c| c.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt() as f32)
        .collect();
    ChannelFactors { s, u, sxv }
}
