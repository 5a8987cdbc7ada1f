//! Fitting one material: its three channel eigenspaces, from checkpoints, the stored
//! factors or the dense data.

use std::time::Instant;

use btf_color::{ColorModel, ModelChannel};
use btf_core::{Btf, DfmfFactors, Flow, MaterialSource, Sampling};

use crate::tensors::file_error;
use crate::{
    EigenSpace, Error, Fitter, ModelKind, PatchLayout, Result, abrdf_matrix, abtf_matrix,
    eigenspace_of_abtf_factors, eigenspace_of_factors, patch_positions,
};

use super::*;

/// The per-material result: one eigenspace per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialFit {
    /// Index in the source.
    pub index: usize,
    /// The material's name.
    pub name: String,
    /// Its light sampling.
    pub lights: Sampling,
    /// Its view sampling.
    pub views: Sampling,
    /// Eigenspaces in `ModelChannel::ALL` order.
    pub channels: [EigenSpace; 3],
    /// Per channel `[min, max]` of the material's data (colour model 11); `None` for a
    /// channel loaded from a checkpoint that does not record it.
    pub value_ranges: [Option<[f32; 2]>; 3],
}

/// Fits one material (all three channels) — the independent job of a sharded fit. With a
/// checkpoint folder, channels whose checkpoint already exists (made with the same
/// parameters) are loaded instead of refitted, and new ones are written.
///
/// Factored path: when the source offers the material's model-11 channels as stored
/// factors `D_c = U_c·SxV_cᵀ` of rank `K_c` ([`MaterialSource::load_factors`]; a
/// `btf_io::FileSource` does for DFMF files, the UBO2014 format) and `params.mean` is
/// false, each channel's eigenspace is computed from the factors alone, exactly (f64 QR of
/// the factors and an SVD of a small core, [`eigenspace_of_factors`]; ABTF:
/// [`eigenspace_of_abtf_factors`] over the same non-overlapping patches as the dense path),
/// so no `n×m` matrix is formed and `params.fitter` and the seeds are not used. It keeps
/// `components[c]` vectors, at most `K_c` (the rank of the data). A centred fit
/// (`mean: true`) always takes the dense path: the centred data are not the stored product.
/// Checkpoints are the same either way. Which path was taken is logged (`log::info`).
///
/// # Errors
/// [`Error::Mismatch`] if the material is not three-channel RGB or colour model 11 or is
/// too small for one patch; [`Error::File`] if an existing checkpoint was made with other
/// parameters; errors of the source, the fitter and the file system.
pub fn fit_material(
    source: &dyn MaterialSource,
    index: usize,
    params: &ClusterFitParams,
) -> Result<MaterialFit> {
    params.check()?;
    Ok(fit_material_inner(source, index, params, &mut || Flow::Continue)?.expect("never stopped"))
}

/// `None` if `after_channel` asked to stop.
pub(super) fn fit_material_inner(
    source: &dyn MaterialSource,
    index: usize,
    params: &ClusterFitParams,
    after_channel: &mut dyn FnMut() -> Flow,
) -> Result<Option<MaterialFit>> {
    let total = source.len();
    if index >= total {
        return Err(Error::InvalidParameter {
            what: "fit_material",
            reason: format!("material index {index}, the source has {total}"),
        });
    }
    let name = source.name(index);
    if let Some(dir) = &params.checkpoint_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io(btf_core::Error::io(dir, e)))?;
    }
    // What the material is now; a checkpoint of anything else must not be reused.
    let input = if params.checkpoint_dir.is_some() {
        source.fingerprint(index)?
    } else {
        serde_json::Value::Null
    };
    // Existing checkpoints first.
    let mut done = existing_checkpoints(params, index, total, &name, &input)?;
    let mut data: Option<Loaded> = None;
    let mut samplings: Option<(Sampling, Sampling)> =
        done.iter().flatten().next().map(|c| (c.lights.clone(), c.views.clone()));
    let mut spaces: Vec<EigenSpace> = Vec::with_capacity(3);
    let mut value_ranges = [None; 3];
    for c in ModelChannel::ALL {
        if let Some(ck) = done[c.index()].take() {
            value_ranges[c.index()] = ck.value_range;
            spaces.push(ck.space);
            if after_channel() == Flow::Stop && c != ModelChannel::VOverY {
                return Ok(None);
            }
            continue;
        }
        if data.is_none() {
            let loaded = load(source, index, &name, params)?;
            let (l, v) = loaded.samplings();
            if let Some((sl, sv)) = &samplings
                && !(sl.same_directions(l, 1e-9) && sv.same_directions(v, 1e-9))
            {
                return Err(Error::mismatch(
                    "fit_material: samplings",
                    "the directions of the material's checkpoints",
                    format!("other directions in material {name}"),
                ));
            }
            samplings = Some((l.clone(), v.clone()));
            data = Some(loaded);
        }
        let t = Instant::now();
        let k = params.components[c.index()];
        let seed = params.seed_for(index, c);
        let (space, range) = fit_channel(data.as_ref().expect("loaded above"), c, k, seed, params)?;
        value_ranges[c.index()] = Some(range);
        log::info!(
            "{name}: {} → {} components of {}×{} in {:.1} s",
            c.name(),
            space.components(),
            space.dim(),
            space.samples,
            t.elapsed().as_secs_f64()
        );
        if let Some(dir) = &params.checkpoint_dir {
            let (lights, views) = samplings.clone().expect("set when loading");
            let ck = Checkpoint {
                index,
                total,
                material: name.clone(),
                channel: c,
                lights,
                views,
                params: params.clone(),
                space,
                value_range: Some(range),
                input: input.clone(),
            };
            ck.save(dir)?;
            spaces.push(ck.space);
        } else {
            spaces.push(space);
        }
        if after_channel() == Flow::Stop && c != ModelChannel::VOverY {
            return Ok(None);
        }
    }
    let (lights, views) = samplings.expect("at least one channel");
    Ok(Some(MaterialFit {
        index,
        name,
        lights,
        views,
        channels: spaces.try_into().expect("three channels"),
        value_ranges,
    }))
}

/// The checkpoints of material `index` already in the checkpoint folder, by channel.
///
/// # Errors
/// [`Error::File`] for a checkpoint made with other parameters or of another input.
fn existing_checkpoints(
    params: &ClusterFitParams,
    index: usize,
    total: usize,
    name: &str,
    input: &serde_json::Value,
) -> Result<[Option<Checkpoint>; 3]> {
    let mut done: [Option<Checkpoint>; 3] = [None, None, None];
    let Some(dir) = &params.checkpoint_dir else { return Ok(done) };
    for c in ModelChannel::ALL {
        let path = dir.join(Checkpoint::file_name(index, name, c));
        if path.exists() {
            let ck = Checkpoint::load(&path)?;
            if ck.params.fingerprint(c) != params.fingerprint(c)
                || ck.index != index
                || ck.total != total
            {
                return Err(file_error(
                    &path,
                    format!(
                        "checkpoint made with other parameters ({} of {} materials, {}); delete it or use another checkpoint folder",
                        ck.index,
                        ck.total,
                        ck.params.fingerprint(c)
                    ),
                ));
            }
            if ck.input != *input {
                return Err(file_error(
                    &path,
                    format!(
                        "checkpoint of another input: it was fitted on {}, material {index} is now {input}; delete it or use another checkpoint folder",
                        ck.input
                    ),
                ));
            }
            log::info!("{name}: {} loaded from checkpoint", c.name());
            done[c.index()] = Some(ck);
        }
    }
    Ok(done)
}

/// One channel's eigenspace and the `[min, max]` of its data, from the dense BTF or from
/// the stored factors (see [`fit_material`]).
fn fit_channel(
    data: &Loaded,
    c: ModelChannel,
    k: usize,
    seed: u64,
    params: &ClusterFitParams,
) -> Result<(EigenSpace, [f32; 2])> {
    let range = match data {
        Loaded::Dense(b) => dense_range(b, c.index()),
        Loaded::Factors(f) => {
            let p = &f.planes[c.index()];
            factor_range(p.u.view(), p.sxv.view())
        }
    };
    let space = match data {
        Loaded::Dense(b) => match params.kind {
            ModelKind::Abrdf => {
                fit_one(&params.fitter, abrdf_matrix(b, c.index())?, k, seed, params.mean)?
            }
            ModelKind::Abtf { patch } => {
                let d = abtf_matrix(b, c.index(), patch, PatchLayout::NonOverlapping)?;
                fit_one(&params.fitter, d.view(), k, seed, params.mean)?
            }
        },
        Loaded::Factors(f) => {
            let p = &f.planes[c.index()];
            match params.kind {
                ModelKind::Abrdf => eigenspace_of_factors(p.u.view(), p.sxv.t(), k)?,
                ModelKind::Abtf { patch } => {
                    let positions =
                        patch_positions(f.width, f.height, patch, PatchLayout::NonOverlapping);
                    if positions.is_empty() {
                        return Err(Error::mismatch(
                            "fit_material: texture size",
                            format!("at least {patch}×{patch} texels (one patch)"),
                            format!("{}×{}", f.width, f.height),
                        ));
                    }
                    eigenspace_of_abtf_factors(
                        p.u.view(),
                        p.sxv.t(),
                        f.width,
                        f.height,
                        patch,
                        &positions,
                        k,
                    )?
                }
            }
        }
    };
    Ok((space, range))
}

fn fit_one(
    fitter: &Fitter,
    data: ndarray::ArrayView2<'_, f32>,
    k: usize,
    seed: u64,
    mean: bool,
) -> Result<EigenSpace> {
    if mean { fitter.fit_centered(data, k, seed) } else { fitter.fit(data, k, seed) }
}

/// `[min, max]` of one channel of a dense BTF (finite values only).
fn dense_range(b: &Btf, channel: usize) -> [f32; 2] {
    let plane = b.texels() * b.pairs();
    finite_range(&b.data()[channel * plane..(channel + 1) * plane])
}

fn finite_range(values: &[f32]) -> [f32; 2] {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if lo > hi { [0.0, 0.0] } else { [lo, hi] }
}

/// `[min, max]` of a stored product `U·SxVᵀ` (pairs × texels), formed a block of texels at
/// a time (64 MiB of f32 per block), never whole.
fn factor_range(u: ndarray::ArrayView2<'_, f32>, sxv: ndarray::ArrayView2<'_, f32>) -> [f32; 2] {
    let block = ((16usize << 20) / u.nrows().max(1)).clamp(1, sxv.nrows().max(1));
    let mut acc = [f32::INFINITY, f32::NEG_INFINITY];
    for start in (0..sxv.nrows()).step_by(block) {
        let rows = sxv.slice(ndarray::s![start..(start + block).min(sxv.nrows()), ..]);
        let product = btf_linalg::matmul(u, rows.t());
        let [lo, hi] = finite_range(product.as_slice_memory_order().expect("owned product"));
        acc = [acc[0].min(lo), acc[1].max(hi)];
    }
    if acc[0] > acc[1] { [0.0, 0.0] } else { acc }
}

/// One material's data as the fit sees it: the dense model-11 BTF, or the stored factors
/// of its model-11 channels ([`MaterialSource::load_factors`]).
#[allow(clippy::large_enum_variant)]
enum Loaded {
    Dense(Btf),
    Factors(DfmfFactors),
}

impl Loaded {
    fn samplings(&self) -> (&Sampling, &Sampling) {
        match self {
            Loaded::Dense(b) => (b.lights(), b.views()),
            Loaded::Factors(f) => (&f.lights, &f.views),
        }
    }
}

/// Loads material `index`: its factors if the source has them and the fit has no mean
/// (a centred fit needs the data minus their mean, no longer a product of the stored
/// factors), else the dense BTF, encoded to colour model 11.
fn load(
    source: &dyn MaterialSource,
    index: usize,
    name: &str,
    params: &ClusterFitParams,
) -> Result<Loaded> {
    let t = Instant::now();
    if !params.mean
        && let Some(f) = source.load_factors(index)?
    {
        let (n, m) = (f.lights.len() * f.views.len(), f.width * f.height);
        let ok = f.color_model == ColorModel::YlogUdivYVdivY
            && f.planes.len() == 3
            && f.planes
                .iter()
                .all(|p| p.u.nrows() == n && p.sxv.nrows() == m && p.u.ncols() == p.sxv.ncols());
        if !ok {
            let planes: Vec<String> = f
                .planes
                .iter()
                .map(|p| {
                    format!(
                        "{}×{} and {}×{}",
                        p.u.nrows(),
                        p.u.ncols(),
                        p.sxv.nrows(),
                        p.sxv.ncols()
                    )
                })
                .collect();
            return Err(Error::mismatch(
                "fit_material: the source's factors",
                format!(
                    "three colour-model-11 channels of U n×k and SxV m×k, n = {n} direction pairs, m = {m} texels"
                ),
                format!(
                    "{} in {:?}, U and SxV {} in material {name}",
                    f.planes.len(),
                    f.color_model,
                    planes.join("; ")
                ),
            ));
        }
        log::info!(
            "{name}: factored path, {}×{} texels, K = {:?}, loaded in {:.1} s",
            f.width,
            f.height,
            f.planes.iter().map(|p| p.u.ncols()).collect::<Vec<_>>(),
            t.elapsed().as_secs_f64()
        );
        return Ok(Loaded::Factors(f));
    }
    let mut b = source.load(index)?;
    if !b.is_model11() {
        if b.channel_count() != 3 {
            return Err(Error::mismatch(
                "fit_material: channels",
                "linear RGB or colour model 11",
                format!("{:?} in material {name}", b.channel_names()),
            ));
        }
        b.encode_model11()?;
    }
    log::info!(
        "{name}: dense path{}, loaded {}×{} texels in {:.1} s",
        if params.mean { " (centred fit)" } else { "" },
        b.width(),
        b.height(),
        t.elapsed().as_secs_f64()
    );
    Ok(Loaded::Dense(b))
}
