//! What the page gets of a file: per channel the factors of `B ≈ P·Tᵀ` (pairs × K and
//! texels × K, each carrying √σ so both stay within f16 range), laid out as the shader's
//! texture arrays, and the light and view triangulations of btf-render, so the GPU
//! interpolates exactly as `btf render` does.

use std::collections::HashMap;
use std::path::Path;

use anyhow::Context;
use btf_io::{Crop, Progress, ReadOptions, Sampling};
use btf_render::DirectionInterpolator;
use serde_json::{Value, json};

/// Cells per side of the start-triangle grid the shader's walk begins from.
const GRID: usize = 32;
/// Components per channel when the page asks for none.
pub const DEFAULT_COMPONENTS: usize = 16;
/// Bytes of decoded values (f32) read for one view when the page names no crop: the
/// largest square crop from the top-left corner that fits.
pub const DEFAULT_BUDGET: usize = 1 << 30;

/// What the page asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Request {
    /// Texels to load (`None`: the whole file if it fits the budget).
    pub crop: Option<[usize; 4]>,
    /// Components per channel.
    pub components: Option<usize>,
    /// f16 (else f32) factors.
    pub half: bool,
}

/// A file prepared for the page: a JSON description and the binary factors.
#[derive(Debug)]
pub struct Prepared {
    /// Sizes, samplings, triangulations, offsets into `blob`.
    pub meta: Value,
    /// Texel factors, then pair factors, little-endian f16 or f32.
    pub blob: Vec<u8>,
}

/// The largest square crop from the top-left corner whose decoded values fit `budget`.
pub fn default_crop(width: usize, height: usize, per_texel: usize, budget: usize) -> Crop {
    let per_texel = per_texel.max(1);
    if width * height * per_texel <= budget {
        return Crop { x: 0, y: 0, width, height };
    }
    let side = ((budget / per_texel) as f64).sqrt().floor() as usize;
    let side = side.clamp(1, width.min(height));
    Crop { x: 0, y: 0, width: side, height: side }
}

/// Per channel `B_c ≈ P_c · T_cᵀ` (pairs × K_c, texels × K_c), and how the product becomes
/// linear RGB.
struct Factors {
    width: usize,
    height: usize,
    channel_names: Vec<String>,
    lights: Sampling,
    views: Sampling,
    planes: Vec<(Vec<f32>, ndarray::Array2<f32>, ndarray::Array2<f32>)>,
    /// The products are colour model 11 (decoded per sample, as the reader does).
    model11: bool,
}

/// Reads `path` and prepares its factors for the page: a DFMF file in RGB or colour model
/// 11 gives its own (no decoding on the CPU); any other file is read as `btf render`
/// reads it and factorised per channel to the requested number of components.
pub fn prepare(
    path: &Path,
    request: &Request,
    progress: &dyn Progress,
) -> anyhow::Result<Prepared> {
    let info = btf_io::inspect_any(path)?;
    let nc = info.channels.len();
    let pairs = info.lights.len() * info.views.len();
    let crop = request.crop.map(|[x, y, width, height]| Crop { x, y, width, height });
    let crop = crop
        .unwrap_or_else(|| default_crop(info.width, info.height, pairs * nc * 4, DEFAULT_BUDGET));
    let own = info
        .header
        .as_ref()
        .is_some_and(|h| h.format == btf_io::Format::Dfmf && matches!(h.color_model, Some(0 | 11)));
    let factors = if own {
        stored_factors(path, crop, request.components)?
    } else {
        factorised(path, crop, request.components, info.cosine(), progress)?
    };
    let Factors { width: w, height: h, lights, views, planes, .. } = &factors;
    let (nl, nv, nc) = (lights.len(), views.len(), planes.len());
    let k = planes.iter().map(|p| p.1.ncols()).max().unwrap_or(1);
    let quads = k.div_ceil(4);
    // Texture arrays of RGBA texels: layer c·quads + q holds components 4q…4q+3.
    let mut texel_f = vec![0f32; nc * quads * w * h * 4];
    let mut pair_f = vec![0f32; nc * quads * pairs * 4];
    for (c, (_, p, t)) in planes.iter().enumerate() {
        for j in 0..p.ncols() {
            let (layer, lane) = (c * quads + j / 4, j % 4);
            for (i, v) in p.column(j).iter().enumerate() {
                pair_f[(layer * pairs + i) * 4 + lane] = *v;
            }
            for (i, v) in t.column(j).iter().enumerate() {
                texel_f[(layer * w * h + i) * 4 + lane] = *v;
            }
        }
    }
    // f16 only where every value fits it (a DFMF's f32 planes may not).
    let half = request.half && texel_f.iter().chain(&pair_f).all(|v| v.abs() <= 65504.0);
    let mut blob = Vec::with_capacity((texel_f.len() + pair_f.len()) * 4);
    for v in texel_f.iter().chain(&pair_f) {
        if half {
            blob.extend_from_slice(&half::f16::from_f32(*v).to_le_bytes());
        } else {
            blob.extend_from_slice(&v.to_le_bytes());
        }
    }
    let cosines: Vec<f64> = lights.directions().iter().map(|d| d.vector()[2]).collect();
    let meta = json!({
        "file": path.display().to_string(),
        "file_size": [info.width, info.height],
        "crop": [crop.x, crop.y, crop.width, crop.height],
        "width": w,
        "height": h,
        "channels": nc,
        "channel_names": factors.channel_names,
        "lights": nl,
        "views": nv,
        "components": k,
        "rank": pairs.min(info.width * info.height),
        "source": if own { "the file's factors" } else { "factorised for viewing" },
        "model11": factors.model11,
        "yuv_to_rgb": btf_color::YUV_TO_RGB,
        "epsilon": btf_color::EPSILON,
        "singular_values": planes.iter().map(|p| p.0.clone()).collect::<Vec<_>>(),
        "precision": if half { "f16" } else { "f32" },
        "quads": quads,
        "texel_values": texel_f.len(),
        "pair_values": pair_f.len(),
        "cosine": info.cosine(),
        "light_cosines": cosines,
        "light_interp": interpolator_json(lights)?,
        "view_interp": interpolator_json(views)?,
        "light_directions": crate::values::directions_json(lights),
        "view_directions": crate::values::directions_json(views),
    });
    Ok(Prepared { meta, blob })
}

/// A DFMF file's own factors, cropped and truncated by the reader. The reader's cosine
/// division and `btf render`'s multiplication cancel, so they are used as stored.
fn stored_factors(path: &Path, crop: Crop, components: Option<usize>) -> anyhow::Result<Factors> {
    let options = ReadOptions { crop: Some(crop), components, ..ReadOptions::default() };
    let f = btf_io::read_dfmf_factors(path, &options)
        .with_context(|| format!("reading {}", path.display()))?;
    let model11 = f.color_model.number() == 11;
    let channel_names =
        if model11 { vec!["R".into(), "G".into(), "B".into()] } else { f.channels.clone() };
    if !(model11 || f.channels.len() == 1 || f.channels.len() == 3) {
        anyhow::bail!(
            "{}: {} channels; the viewer shows linear RGB or one grey channel",
            path.display(),
            f.channels.len()
        );
    }
    let planes = f.planes.into_iter().map(|p| (p.s.to_vec(), p.u, p.sxv)).collect();
    Ok(Factors {
        width: f.width,
        height: f.height,
        channel_names,
        lights: f.lights,
        views: f.views,
        planes,
        model11,
    })
}

/// Any file, decoded as `btf render` decodes it, then a randomized SVD per channel; both
/// factors carry √σ so that each stays within the f16 range.
fn factorised(
    path: &Path,
    crop: Crop,
    components: Option<usize>,
    cosine: bool,
    progress: &dyn Progress,
) -> anyhow::Result<Factors> {
    let options = ReadOptions { crop: Some(crop), ..ReadOptions::default() };
    let mut btf = btf_io::read_any(path, &options, progress)
        .with_context(|| format!("reading {}", path.display()))?;
    if btf.is_model11() {
        btf.decode_model11()?;
    }
    if cosine {
        // As `btf render`: the reader divided cos θ_l out, the renderer wants it in.
        btf_render::multiply_cosine(&mut btf);
    }
    // The renderer's own check of channels and samplings, before any work.
    btf_render::BtfSampler::new(&btf).with_context(|| format!("viewing {}", path.display()))?;
    let rank = btf.pairs().min(btf.texels());
    let k = components.unwrap_or(DEFAULT_COMPONENTS).clamp(1, rank);
    let nc = btf.channel_count();
    let mut planes = Vec::with_capacity(nc);
    progress.begin("factorise", nc as u64);
    for c in 0..nc {
        let svd = btf_linalg::truncated_svd_randomized(btf.channel_matrix(c), k, 10, 2, 0)
            .with_context(|| format!("factorising channel {c} of {}", path.display()))?;
        let root = svd.s.mapv(|s| s.max(0.0).sqrt());
        let p = &svd.u * &root;
        let t = &svd.v * &root;
        planes.push((svd.s.to_vec(), p, t));
        if progress.advance(1) == btf_io::Flow::Stop {
            anyhow::bail!("cancelled");
        }
    }
    progress.finish();
    Ok(Factors {
        width: btf.width(),
        height: btf.height(),
        channel_names: btf.channel_names().to_vec(),
        lights: btf.lights().clone(),
        views: btf.views().clone(),
        planes,
        model11: false,
    })
}

/// btf-render's triangulation of a sampling as the shader walks it: points, triangles,
/// the neighbour across each edge (−1 on the hull) and a start triangle per grid cell.
fn interpolator_json(sampling: &Sampling) -> anyhow::Result<Value> {
    let interp = DirectionInterpolator::new(sampling)?;
    let triangles: Vec<[usize; 3]> = interp.triangles().collect();
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            edges.insert((tri[(k + 1) % 3], tri[(k + 2) % 3]), t);
        }
    }
    let neighbours: Vec<i64> = triangles
        .iter()
        .flat_map(|tri| {
            let edges = &edges;
            // The triangle across an edge holds it the other way round.
            (0..3).map(move |k| {
                edges.get(&(tri[(k + 2) % 3], tri[(k + 1) % 3])).map_or(-1, |&t| t as i64)
            })
        })
        .collect();
    let r = interp.virtual_radius();
    let cell = 2.0 * r / GRID as f64;
    let mut grid = Vec::with_capacity(GRID * GRID);
    for gy in 0..GRID {
        for gx in 0..GRID {
            let p = [-r + (gx as f64 + 0.5) * cell, -r + (gy as f64 + 0.5) * cell];
            grid.push(interp.locate(p).0);
        }
    }
    Ok(json!({
        "real": interp.real_count(),
        "radius": r,
        "grid": GRID,
        "points": interp.points().iter().flatten().collect::<Vec<_>>(),
        "triangles": triangles.iter().flatten().collect::<Vec<_>>(),
        "neighbours": neighbours,
        "start": grid,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_crop_keeps_small_files_whole_and_squares_large_ones() {
        assert_eq!(default_crop(64, 32, 100, 1 << 20), Crop { x: 0, y: 0, width: 64, height: 32 });
        // 400 bytes a texel, 40 000 bytes: at most 10×10 texels.
        assert_eq!(default_crop(64, 32, 400, 40_000), Crop { x: 0, y: 0, width: 10, height: 10 });
    }
}
