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

/// Reads `path` (any form the tool reads), decoded as `btf render` decodes it, and
/// factorises each channel to the requested number of components.
pub fn prepare(
    path: &Path,
    request: &Request,
    progress: &dyn Progress,
) -> anyhow::Result<Prepared> {
    let info = btf_io::inspect(path)?;
    let nc = info.channels.len();
    let pairs = info.lights.len() * info.views.len();
    let crop = request.crop.map(|[x, y, width, height]| Crop { x, y, width, height });
    let crop = crop
        .unwrap_or_else(|| default_crop(info.width, info.height, pairs * nc * 4, DEFAULT_BUDGET));
    let options = ReadOptions { crop: Some(crop), ..ReadOptions::default() };
    let mut btf = crate::commands::read_btf(path, &options, progress)
        .with_context(|| format!("reading {}", path.display()))?;
    if btf.is_model11() {
        btf.decode_model11()?;
    }
    if info.metadata.cosine {
        // As `btf render`: the reader divided cos θ_l out, the renderer wants it in.
        btf_render::multiply_cosine(&mut btf);
    }
    // The renderer's own check of channels and samplings, before any work.
    btf_render::BtfSampler::new(&btf).with_context(|| format!("viewing {}", path.display()))?;
    let (nl, nv, nc) = (btf.lights().len(), btf.views().len(), btf.channel_count());
    let (w, h) = (btf.width(), btf.height());
    let rank = pairs.min(w * h);
    let k = request.components.unwrap_or(DEFAULT_COMPONENTS).clamp(1, rank);
    let quads = k.div_ceil(4);
    // Texture arrays of RGBA texels: layer c·quads + q holds components 4q…4q+3.
    let mut texel_f = vec![0f32; nc * quads * w * h * 4];
    let mut pair_f = vec![0f32; nc * quads * pairs * 4];
    let mut sigma = Vec::with_capacity(nc);
    progress.begin("factorise", nc as u64);
    for c in 0..nc {
        let svd = btf_linalg::truncated_svd_randomized(btf.channel_matrix(c), k, 10, 2, 0)
            .with_context(|| format!("factorising channel {c} of {}", path.display()))?;
        sigma.push(svd.s.to_vec());
        for j in 0..k {
            let root = svd.s[j].max(0.0).sqrt();
            let (layer, lane) = (c * quads + j / 4, j % 4);
            for p in 0..pairs {
                pair_f[(layer * pairs + p) * 4 + lane] = svd.u[[p, j]] * root;
            }
            for t in 0..w * h {
                texel_f[(layer * w * h + t) * 4 + lane] = svd.v[[t, j]] * root;
            }
        }
        if progress.advance(1) == btf_io::Flow::Stop {
            anyhow::bail!("cancelled");
        }
    }
    progress.finish();
    let mut blob = Vec::with_capacity((texel_f.len() + pair_f.len()) * 4);
    for v in texel_f.iter().chain(&pair_f) {
        if request.half {
            blob.extend_from_slice(&half::f16::from_f32(*v).to_le_bytes());
        } else {
            blob.extend_from_slice(&v.to_le_bytes());
        }
    }
    let lights = interpolator_json(btf.lights())?;
    let views = interpolator_json(btf.views())?;
    let cosines: Vec<f64> = btf.lights().directions().iter().map(|d| d.vector()[2]).collect();
    let meta = json!({
        "file": path.display().to_string(),
        "file_size": [info.width, info.height],
        "crop": [crop.x, crop.y, crop.width, crop.height],
        "width": w,
        "height": h,
        "channels": nc,
        "channel_names": btf.channel_names(),
        "lights": nl,
        "views": nv,
        "components": k,
        "rank": rank,
        "singular_values": sigma,
        "precision": if request.half { "f16" } else { "f32" },
        "quads": quads,
        "texel_values": texel_f.len(),
        "pair_values": pair_f.len(),
        "cosine": info.metadata.cosine,
        "light_cosines": cosines,
        "light_interp": lights,
        "view_interp": views,
        "light_directions": crate::commands::directions_json(btf.lights()),
        "view_directions": crate::commands::directions_json(btf.views()),
    });
    Ok(Prepared { meta, blob })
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
