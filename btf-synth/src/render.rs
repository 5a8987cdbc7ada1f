//! The renderer: a height-field material sample as a camera dome measures it.
//!
//! Work is split by what each effect depends on, so that the loop over lights — the
//! innermost and by far the longest — only evaluates a microfacet lobe:
//!
//! 1. per (texel, view, sub-sample): the camera ray is traced into the periodic height
//!    field (parallax, masking); the grid point it hits first is what the sub-sample shows;
//! 2. per hit point: the horizon in `K` azimuths (cast shadows, ambient occlusion), the
//!    local frame and the reflectance;
//! 3. per (hit point, light): shadowing (horizon interpolated at the light's azimuth, with
//!    a smoothstep penumbra), the diffuse term including a one-bounce inter-reflection
//!    estimate, and the light's microfacet shadowing `G1(ω_i)`; none of it depends on the view;
//! 4. per (view, light): the half vector and the Fresnel weight, shared by all texels;
//! 5. per (texel, view): the lobes for all lights in one vectorisable loop.
//!
//! All parallel loops write disjoint outputs with per-element arithmetic that does not depend
//! on the work split, so the result is bit-identical on any number of threads.

use std::f32::consts::{PI, TAU};
use std::sync::atomic::{AtomicBool, Ordering};

use btf_core::{Btf, Flow, Limits, Progress, Sampling};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::maps::{HeightField, MaterialMaps};
use crate::noise::{floor_i, hash2, smoothstep};
use crate::{Error, Result};

/// Sensor noise: each value `v` becomes `v + √(shot·v + read²)·N(0, 1)` (shot noise with a
/// variance proportional to the signal, plus read noise), seeded per texel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Shot-noise variance per unit of signal (e.g. `1e-3`).
    pub shot: f32,
    /// Read-noise standard deviation (e.g. `1e-3`).
    pub read: f32,
    /// Seed; mixed with the texel index (and, in [`crate::generate`], the material).
    pub seed: u64,
}

/// How a material is rendered. Defaults: 2 sub-samples per axis, shadows and
/// inter-reflection on, 2.5° penumbra, 24 horizon azimuths, no sensor noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthOptions {
    /// Footprint sub-samples per texel along each axis; the height field is sampled this
    /// finely, so `2` means four camera rays per texel and view. Used by
    /// [`crate::generate`]; [`render`] takes the resolution of the maps it is given.
    pub subsamples: usize,
    /// Cast shadows from the height field (off only for tests and comparisons).
    pub shadows: bool,
    /// One-bounce diffuse inter-reflection.
    pub interreflection: bool,
    /// Half-width of the shadow penumbra in degrees of elevation (the lamp's size).
    pub penumbra_deg: f32,
    /// Azimuths of the horizon map per hit point (interpolated linearly between them).
    pub horizon_azimuths: usize,
    /// Optional sensor noise.
    pub noise: Option<SensorNoise>,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            subsamples: 2,
            shadows: true,
            interreflection: true,
            penumbra_deg: 2.5,
            horizon_azimuths: 24,
            noise: None,
        }
    }
}

/// Spacing of the inter-reflection grid in texels and the radius of its box filter in cells.
const BOUNCE_SPACING: f32 = 2.0;
const BOUNCE_RADIUS: usize = 2;
/// Azimuths of the coarse horizon used for the bounce grid.
const BOUNCE_AZIMUTHS: usize = 8;

fn f3(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

#[inline]
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn normalize(a: [f32; 3]) -> [f32; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

#[inline]
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Maximum height per block of `B × B` grid cells (including the samples on the blocks'
/// far edges, which bilinear interpolation inside the block reads), for skipping empty space.
pub(crate) struct BlockMax {
    b: usize,
    bx: usize,
    by: usize,
    max: Vec<f32>,
}

impl BlockMax {
    const B: usize = 8;

    pub(crate) fn new(hf: &HeightField) -> Self {
        let b = Self::B;
        let (bx, by) = (hf.grid_width().div_ceil(b), hf.grid_height().div_ceil(b));
        let mut max = vec![f32::NEG_INFINITY; bx * by];
        for j in 0..by {
            for i in 0..bx {
                let mut m = f32::NEG_INFINITY;
                for y in j * b..=(j + 1) * b {
                    for x in i * b..=(i + 1) * b {
                        m = m.max(hf.at(x as i64, y as i64));
                    }
                }
                max[j * bx + i] = m;
            }
        }
        BlockMax { b, bx, by, max }
    }
}

/// Traces the camera ray through grid position `(x0, y0)` on the reference plane toward the
/// camera direction `o` (unit, `o_z > 0`) and returns the grid position of the first surface
/// point it meets coming from the camera. `zmin`, `zmax` bound the heights.
///
/// The ray is marched downward from the highest point of the relief in steps of one grid
/// cell horizontally; the crossing is refined with the Illinois variant of regula falsi.
pub fn trace_view_ray(
    hf: &HeightField,
    x0: f32,
    y0: f32,
    o: [f32; 3],
    zmin: f32,
    zmax: f32,
) -> (f32, f32) {
    trace(hf, None, x0, y0, o, zmin, zmax)
}

/// [`trace_view_ray`], skipping blocks whose highest point lies below the ray.
pub(crate) fn trace(
    hf: &HeightField,
    blocks: Option<&BlockMax>,
    x0: f32,
    y0: f32,
    o: [f32; 3],
    zmin: f32,
    zmax: f32,
) -> (f32, f32) {
    let res = hf.res() as f32;
    let (sx, sy) = (o[0] / o[2] * res, o[1] / o[2] * res);
    let horiz = (sx * sx + sy * sy).sqrt();
    if horiz < 1e-6 {
        return (x0, y0);
    }
    let f = |z: f32| z - hf.sample_grid(x0 + z * sx, y0 + z * sy);
    let step = (1.0 / horiz).min(zmax - zmin).max(1e-4);
    let (mut za, mut fa) = (zmax, f(zmax));
    loop {
        let mut zb = (za - step).max(zmin);
        if let Some(bm) = blocks {
            // Above the block's highest point: jump to where the ray leaves the block or
            // comes down to that height, whichever is first.
            let (x, y) = (x0 + za * sx, y0 + za * sy);
            let (fx, fy) = (floor_i(x), floor_i(y));
            let b = bm.b as i64;
            let (ix, iy) = (fx.div_euclid(b), fy.div_euclid(b));
            let m = bm.max[(iy.rem_euclid(bm.by as i64) as usize) * bm.bx
                + ix.rem_euclid(bm.bx as i64) as usize];
            if za > m {
                let exit = |p: f32, s: f32, i: i64| {
                    if s > 1e-9 {
                        (p - (i * b) as f32) / s
                    } else if s < -1e-9 {
                        (((i + 1) * b) as f32 - p) / -s
                    } else {
                        f32::INFINITY
                    }
                };
                let dz = exit(x, sx, ix).min(exit(y, sy, iy)) + 0.05 / horiz;
                zb = (za - dz.min(za - m).max(step.min(0.5 / horiz))).max(zmin);
            }
        }
        let fb = f(zb);
        if fb <= 0.0 || zb <= zmin {
            // Root between za (fa > 0) and zb (fb ≤ 0).
            let (mut a, mut b, mut fa, mut fb) = (za, zb, fa, fb);
            let mut side = 0;
            for _ in 0..6 {
                if (fa - fb).abs() < 1e-9 {
                    break;
                }
                let z = (a * fb - b * fa) / (fb - fa);
                let fz = f(z);
                if fz > 0.0 {
                    a = z;
                    fa = fz;
                    if side == 1 {
                        fb *= 0.5;
                    }
                    side = 1;
                } else {
                    b = z;
                    fb = fz;
                    if side == -1 {
                        fa *= 0.5;
                    }
                    side = -1;
                }
            }
            let z = if fb.abs() < fa.abs() { b } else { a };
            return (x0 + z * sx, y0 + z * sy);
        }
        za = zb;
        fa = fb;
    }
}

/// Elevation angle (radians) of the horizon seen from grid point `(gx, gy)` in azimuth
/// direction `(c, s)` (unit, grid axes). The march stops when no farther point can rise
/// above `max(horizon, floor_tan)`.
pub fn horizon_elevation(
    hf: &HeightField,
    gx: f32,
    gy: f32,
    c: f32,
    s: f32,
    hmax: f32,
    floor_tan: f32,
) -> f32 {
    let res = hf.res() as f32;
    let h0 = hf.sample_grid(gx, gy);
    let rise = (hmax - h0) * res;
    let limit = (hf.grid_width().max(hf.grid_height())) as f32;
    let mut best = -1.0f32;
    let mut t = 0.5f32;
    while t < limit {
        let h = hf.sample_grid(gx + t * c, gy + t * s);
        best = best.max((h - h0) * res / t);
        if rise / t <= best.max(floor_tan) {
            break;
        }
        t += (0.06 * t).max(0.5);
    }
    best.atan()
}

/// Per hit point: local frame and reflectance in the form the kernel uses.
#[derive(Debug, Clone, Copy)]
struct HitData {
    t: [f32; 3],
    b: [f32; 3],
    n: [f32; 3],
    /// `α_t²`, `α_b²`.
    a2: [f32; 2],
    /// `1/α_t²`, `1/α_b²`, `1/(π α_t α_b)`.
    ai2: [f32; 2],
    dnorm: f32,
    f0: [f32; 3],
    /// Reflectance at grazing incidence, `min(1, 50·F0)`: no Fresnel rise without a lobe.
    f90: [f32; 3],
    coat_w: f32,
    coat_a2: f32,
    coat_norm: f32,
    sheen: [f32; 3],
    albedo: [f32; 3],
    /// Occluded fraction of the cosine-weighted hemisphere.
    occlusion: f32,
}

/// Which optional lobes a material uses; chooses the kernel and the table stride.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Lobes {
    coat: bool,
    sheen: bool,
}

impl Lobes {
    fn stride(self) -> usize {
        4 + self.coat as usize + self.sheen as usize
    }
}

/// Renders `width × height` texels of `maps` (the tile repeats if the crop is larger) at
/// every (light, view) pair. Values are linear RGB: reflected radiance per unit irradiance
/// of a beam from `ω_i` (measured perpendicular to the beam), so they include the cosine of
/// the light on the reference plane. `options.subsamples` is ignored here: the maps' grid
/// resolution sets the footprint sub-samples.
pub fn render(
    maps: &MaterialMaps,
    width: usize,
    height: usize,
    lights: &Sampling,
    views: &Sampling,
    options: &SynthOptions,
    progress: &dyn Progress,
) -> Result<Btf> {
    maps.validate()?;
    if options.horizon_azimuths < 4 {
        return Err(Error::Spec(format!(
            "need at least 4 horizon azimuths, got {}",
            options.horizon_azimuths
        )));
    }
    for (what, s) in [("light", lights), ("view", views)] {
        if let Some(i) = s.directions().iter().position(|d| d.vector()[2] <= 1e-4) {
            return Err(Error::Spec(format!(
                "{what} direction {i} of {} lies on or below the horizon",
                s.name()
            )));
        }
    }
    let mut btf = Btf::zeros(
        width,
        height,
        Btf::rgb_names(),
        lights.clone(),
        views.clone(),
        &Limits::default(),
    )?;
    let hf = &maps.height;
    let (nx, ny, res) = (hf.grid_width(), hf.grid_height(), hf.res());
    let ns = res * res;
    let (nl, nv) = (lights.len(), views.len());
    let texels = width * height;
    let hmin = hf.data().iter().copied().fold(f32::INFINITY, f32::min) - 1e-3;
    let hmax = hf.data().iter().copied().fold(f32::NEG_INFINITY, f32::max) + 1e-3;
    let light_dirs: Vec<[f32; 3]> = lights.directions().iter().map(|d| f3(d.vector())).collect();
    let view_dirs: Vec<[f32; 3]> = views.directions().iter().map(|d| f3(d.vector())).collect();
    log::debug!(
        "rendering {width}×{height} texels at {nl}×{nv} directions, {ns} sub-samples, tile {nx}×{ny}"
    );

    let clock = std::time::Instant::now();
    let lap = |what: &str| log::debug!("{what}: {:.3} s", clock.elapsed().as_secs_f64());
    // 1. Camera rays: hit grid index per (texel, view, sub-sample).
    let blocks = BlockMax::new(hf);
    let mut hits = vec![0u32; texels * nv * ns];
    hits.par_chunks_mut(nv * ns).enumerate().for_each(|(texel, out)| {
        let (x, y) = (texel % width, texel / width);
        for (v, o) in view_dirs.iter().enumerate() {
            for j in 0..ns {
                let gx = (x * res + j % res) as f32;
                let gy = (y * res + j / res) as f32;
                let (hx, hy) = trace(hf, Some(&blocks), gx, gy, *o, hmin, hmax);
                let ix = (hx.round() as i64).rem_euclid(nx as i64) as usize;
                let iy = (hy.round() as i64).rem_euclid(ny as i64) as usize;
                out[v * ns + j] = (iy * nx + ix) as u32;
            }
        }
    });

    lap("camera rays");
    // 2. Compact the set of hit grid points (in grid order, so ids do not depend on threads).
    let mut compact = vec![u32::MAX; nx * ny];
    for &h in &hits {
        compact[h as usize] = 0;
    }
    let mut points = Vec::new();
    for (g, c) in compact.iter_mut().enumerate() {
        if *c == 0 {
            *c = points.len() as u32;
            points.push(g as u32);
        }
    }
    hits.par_iter_mut().for_each(|h| *h = compact[*h as usize]);
    let np = points.len();
    log::debug!("{np} distinct hit points of {} grid points", nx * ny);

    // 3. Horizons and per-hit data.
    let k_az = options.horizon_azimuths;
    let min_elev =
        light_dirs.iter().map(|l| l[2].clamp(-1.0, 1.0).asin()).fold(f32::INFINITY, f32::min);
    let pen = options.penumbra_deg.to_radians().max(1e-4);
    let floor_tan = (min_elev - pen).max(3f32.to_radians()).tan();
    let azimuths: Vec<(f32, f32)> =
        (0..k_az).map(|k| (TAU * k as f32 / k_az as f32).sin_cos()).map(|(s, c)| (c, s)).collect();
    let mut horizons = vec![0f32; np * k_az];
    if options.shadows || options.interreflection {
        horizons.par_chunks_mut(k_az).zip(points.par_iter()).for_each(|(out, &g)| {
            let (gx, gy) = ((g as usize % nx) as f32, (g as usize / nx) as f32);
            for (o, &(c, s)) in out.iter_mut().zip(&azimuths) {
                *o = horizon_elevation(hf, gx, gy, c, s, hmax, floor_tan);
            }
        });
    }
    let hit_data: Vec<HitData> = points
        .par_iter()
        .enumerate()
        .map(|(p, &g)| {
            let g = g as usize;
            let s = &maps.surface[g];
            let n = hf.normal(g % nx, g / nx);
            let tau = [s.tangent.cos(), s.tangent.sin(), 0.0];
            let tn = dot(tau, n);
            let mut t = [tau[0] - tn * n[0], tau[1] - tn * n[1], tau[2] - tn * n[2]];
            if dot(t, t) < 1e-8 {
                t = cross([0.0, 1.0, 0.0], n);
            }
            let t = normalize(t);
            let b = cross(n, t);
            let [at, ab] = s.roughness;
            let ca = s.coat[1];
            let occlusion = if options.interreflection {
                horizons[p * k_az..(p + 1) * k_az]
                    .iter()
                    .map(|e| e.max(0.0).sin().powi(2))
                    .sum::<f32>()
                    / k_az as f32
            } else {
                0.0
            };
            HitData {
                t,
                b,
                n,
                a2: [at * at, ab * ab],
                ai2: [1.0 / (at * at), 1.0 / (ab * ab)],
                dnorm: 1.0 / (PI * at * ab),
                f0: s.specular,
                f90: s.specular.map(|f| (50.0 * f).min(1.0)),
                coat_w: s.coat[0],
                coat_a2: ca * ca,
                coat_norm: 1.0 / (PI * ca * ca),
                sheen: s.sheen,
                albedo: s.albedo,
                occlusion,
            }
        })
        .collect();
    lap("horizons");
    let lobes = Lobes {
        coat: hit_data.iter().any(|h| h.coat_w > 0.0),
        sheen: hit_data.iter().any(|h| h.sheen.iter().any(|&v| v > 0.0)),
    };

    // 4. Inter-reflection: per light, the diffusely reflected direct light on a coarse grid,
    //    box-filtered: the radiance a concave point sees from its neighbourhood.
    let bounce = if options.interreflection {
        Some(Bounce::new(maps, &light_dirs, hmax, floor_tan, pen, options.shadows))
    } else {
        None
    };

    lap("bounce grid");
    // 5. Per (hit, light) table: [diffuse R, G, B, G1(l)·V, (coat G1·V), (E_direct)] × lights.
    let stride = lobes.stride();
    let light_az: Vec<(f32, f32)> = light_dirs
        .iter()
        .map(|l| {
            let az = l[1].atan2(l[0]).rem_euclid(TAU) / TAU * k_az as f32;
            (az, l[2].clamp(-1.0, 1.0).asin())
        })
        .collect();
    let mut table = vec![0f32; np * stride * nl];
    table.par_chunks_mut(stride * nl).enumerate().for_each(|(p, row)| {
        let hd = &hit_data[p];
        let g = points[p] as usize;
        let hor = &horizons[p * k_az..(p + 1) * k_az];
        let (gx, gy) = ((g % nx) as f32, (g / nx) as f32);
        for (l, ld) in light_dirs.iter().enumerate() {
            let vis = if options.shadows {
                let (az, elev) = light_az[l];
                let k0 = (floor_i(az) as usize) % k_az;
                let k1 = (k0 + 1) % k_az;
                let w = az - floor_i(az) as f32;
                let e = hor[k0] * (1.0 - w) + hor[k1] * w;
                smoothstep(e - pen, e + pen, elev)
            } else {
                1.0
            };
            let ln = dot(*ld, hd.n);
            let direct = ln.max(0.0) * vis;
            let mut diff = [0f32; 3];
            let indirect = bounce.as_ref().map(|b| b.sample(l, gx, gy));
            for c in 0..3 {
                let ind = indirect.map_or(0.0, |i| i[c] * hd.occlusion);
                diff[c] = hd.albedo[c] / PI * (direct + ind);
                row[c * nl + l] = diff[c];
            }
            let (gs, gc) = if ln > 1e-4 && vis > 0.0 {
                let lt = dot(*ld, hd.t);
                let lb = dot(*ld, hd.b);
                let ln2 = ln * ln;
                let lam =
                    ((1.0 + (lt * lt * hd.a2[0] + lb * lb * hd.a2[1]) / ln2).sqrt() - 1.0) * 0.5;
                let lamc = ((1.0 + (1.0 - ln2) * hd.coat_a2 / ln2).sqrt() - 1.0) * 0.5;
                (vis / (1.0 + lam), vis / (1.0 + lamc))
            } else {
                (0.0, 0.0)
            };
            row[3 * nl + l] = gs;
            let mut k = 4;
            if lobes.coat {
                row[k * nl + l] = gc;
                k += 1;
            }
            if lobes.sheen {
                row[k * nl + l] = direct;
            }
        }
    });

    lap("light table");
    // 6. Per (view, light): half vector and Schlick weight, SoA.
    let mut halves = vec![0f32; nv * 4 * nl];
    halves.par_chunks_mut(4 * nl).enumerate().for_each(|(v, out)| {
        let o = view_dirs[v];
        for (l, ld) in light_dirs.iter().enumerate() {
            let h = [ld[0] + o[0], ld[1] + o[1], ld[2] + o[2]];
            let len = dot(h, h).sqrt();
            let h = if len > 1e-6 { [h[0] / len, h[1] / len, h[2] / len] } else { [0.0, 0.0, 1.0] };
            let lh = dot(*ld, h).clamp(0.0, 1.0);
            out[l] = h[0];
            out[nl + l] = h[1];
            out[2 * nl + l] = h[2];
            out[3 * nl + l] = (1.0 - lh).powi(5);
        }
    });

    // 7. Shading, parallel over texels; each texel writes its three ABRDFs.
    let n_pairs = nl * nv;
    let plane = texels * n_pairs;
    let cancelled = AtomicBool::new(false);
    progress.begin("rendering texels", texels as u64);
    {
        let data = btf.data_mut();
        let (r, rest) = data.split_at_mut(plane);
        let (g, b) = rest.split_at_mut(plane);
        let ctx = Kernel {
            nl,
            nv,
            ns,
            stride,
            hits: &hits,
            hit_data: &hit_data,
            table: &table,
            halves: &halves,
            view_dirs: &view_dirs,
        };
        r.par_chunks_mut(n_pairs)
            .zip(g.par_chunks_mut(n_pairs))
            .zip(b.par_chunks_mut(n_pairs))
            .enumerate()
            .for_each_init(
                || vec![0f32; 3 * nl],
                |acc, (texel, ((or, og), ob))| {
                    if cancelled.load(Ordering::Relaxed) {
                        return;
                    }
                    match (lobes.coat, lobes.sheen) {
                        (false, false) => ctx.texel::<false, false>(texel, acc, [or, og, ob]),
                        (true, false) => ctx.texel::<true, false>(texel, acc, [or, og, ob]),
                        (false, true) => ctx.texel::<false, true>(texel, acc, [or, og, ob]),
                        (true, true) => ctx.texel::<true, true>(texel, acc, [or, og, ob]),
                    }
                    if let Some(noise) = options.noise {
                        add_noise(&noise, texel, [or, og, ob]);
                    }
                    if progress.advance(1) == Flow::Stop {
                        cancelled.store(true, Ordering::Relaxed);
                    }
                },
            );
    }
    progress.finish();
    lap("shading");
    if cancelled.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    Ok(btf)
}

/// Everything the shading loop reads.
struct Kernel<'a> {
    nl: usize,
    nv: usize,
    ns: usize,
    stride: usize,
    hits: &'a [u32],
    hit_data: &'a [HitData],
    table: &'a [f32],
    halves: &'a [f32],
    view_dirs: &'a [[f32; 3]],
}

impl Kernel<'_> {
    fn texel<const COAT: bool, const SHEEN: bool>(
        &self,
        texel: usize,
        acc: &mut [f32],
        out: [&mut [f32]; 3],
    ) {
        let nl = self.nl;
        let inv_ns = 1.0 / self.ns as f32;
        let [out_r, out_g, out_b] = out;
        for v in 0..self.nv {
            acc.fill(0.0);
            let (ar, rest) = acc.split_at_mut(nl);
            let (ag, ab) = rest.split_at_mut(nl);
            let ab = &mut ab[..nl];
            let hv = &self.halves[v * 4 * nl..(v + 1) * 4 * nl];
            let (hx, hy, hz, fw) =
                (&hv[..nl], &hv[nl..2 * nl], &hv[2 * nl..3 * nl], &hv[3 * nl..4 * nl]);
            let o = self.view_dirs[v];
            for j in 0..self.ns {
                let p = self.hits[(texel * self.nv + v) * self.ns + j] as usize;
                let hd = &self.hit_data[p];
                let row = &self.table[p * self.stride * nl..(p + 1) * self.stride * nl];
                let (dr, dg, db, gs) =
                    (&row[..nl], &row[nl..2 * nl], &row[2 * nl..3 * nl], &row[3 * nl..4 * nl]);
                let gc = if COAT { &row[4 * nl..5 * nl] } else { gs };
                let ed = if SHEEN {
                    let k = 4 + COAT as usize;
                    &row[k * nl..(k + 1) * nl]
                } else {
                    gs
                };
                let on = dot(o, hd.n);
                let (g1o, g1oc) = if on > 1e-3 {
                    let ot = dot(o, hd.t);
                    let ob = dot(o, hd.b);
                    let on2 = on * on;
                    let lam = ((1.0 + (ot * ot * hd.a2[0] + ob * ob * hd.a2[1]) / on2).sqrt()
                        - 1.0)
                        * 0.5;
                    let lamc = ((1.0 + (1.0 - on2) * hd.coat_a2 / on2).sqrt() - 1.0) * 0.5;
                    (1.0 / ((1.0 + lam) * 4.0 * on), hd.coat_w / ((1.0 + lamc) * 4.0 * on))
                } else {
                    (0.0, 0.0)
                };
                let sv = (1.0 - on.clamp(0.0, 1.0)).powi(3);
                let [t0, t1, t2] = hd.t;
                let [b0, b1, b2] = hd.b;
                let [n0, n1, n2] = hd.n;
                let [axi, ayi] = hd.ai2;
                let sdn = hd.dnorm * g1o;
                let [f0r, f0g, f0b] = hd.f0;
                let [f9r, f9g, f9b] = [hd.f90[0] - f0r, hd.f90[1] - f0g, hd.f90[2] - f0b];
                let cdn = hd.coat_norm * g1oc;
                let cai = 1.0 / hd.coat_a2;
                let [shr, shg, shb] = [hd.sheen[0] * sv, hd.sheen[1] * sv, hd.sheen[2] * sv];
                // Equal lengths let the compiler drop bounds checks and vectorise.
                assert!(
                    hx.len() == nl
                        && hy.len() == nl
                        && hz.len() == nl
                        && fw.len() == nl
                        && dr.len() == nl
                        && dg.len() == nl
                        && db.len() == nl
                        && gs.len() == nl
                        && gc.len() == nl
                        && ed.len() == nl
                        && ar.len() == nl
                        && ag.len() == nl
                        && ab.len() == nl
                );
                for l in 0..nl {
                    let (x, y, z) = (hx[l], hy[l], hz[l]);
                    let ht = x * t0 + y * t1 + z * t2;
                    let hb = x * b0 + y * b1 + z * b2;
                    let hn = x * n0 + y * n1 + z * n2;
                    let q = ht * ht * axi + hb * hb * ayi + hn * hn;
                    let d = if hn > 0.0 { sdn / (q * q) } else { 0.0 };
                    let s = d * gs[l];
                    let w = fw[l];
                    let mut vr = dr[l] + s * (f0r + f9r * w);
                    let mut vg = dg[l] + s * (f0g + f9g * w);
                    let mut vb = db[l] + s * (f0b + f9b * w);
                    if COAT {
                        let hn2 = hn * hn;
                        let qc = hn2 + (1.0 - hn2) * cai;
                        // A select on one division vectorises; a branch around the whole
                        // product did not.
                        let dc = if hn > 0.0 { cdn / (qc * qc) } else { 0.0 };
                        let c = dc * gc[l] * (0.04 + 0.96 * w);
                        vr += c;
                        vg += c;
                        vb += c;
                    }
                    if SHEEN {
                        let e = ed[l];
                        vr += shr * e;
                        vg += shg * e;
                        vb += shb * e;
                    }
                    ar[l] += vr;
                    ag[l] += vg;
                    ab[l] += vb;
                }
            }
            let range = v * nl..(v + 1) * nl;
            for (o, a) in out_r[range.clone()].iter_mut().zip(ar.iter()) {
                *o = a * inv_ns;
            }
            for (o, a) in out_g[range.clone()].iter_mut().zip(ag.iter()) {
                *o = a * inv_ns;
            }
            for (o, a) in out_b[range].iter_mut().zip(ab.iter()) {
                *o = a * inv_ns;
            }
        }
    }
}

/// Adds seeded shot and read noise to one texel's three ABRDFs.
fn add_noise(noise: &SensorNoise, texel: usize, out: [&mut [f32]; 3]) {
    let mut rng = ChaCha8Rng::seed_from_u64(hash2(noise.seed, texel as i64, 0x005E_450F));
    let mut spare: Option<f32> = None;
    let mut gauss = move || {
        if let Some(z) = spare.take() {
            return z;
        }
        let u1: f32 = rng.random::<f32>().max(1e-12);
        let u2: f32 = rng.random::<f32>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (TAU * u2).sin_cos();
        spare = Some(r * s);
        r * c
    };
    for ch in out {
        for v in ch.iter_mut() {
            let sigma = (noise.shot * v.max(0.0) + noise.read * noise.read).sqrt();
            *v += sigma * gauss();
        }
    }
}

/// Diffusely reflected direct light per light on a coarse periodic grid, box-filtered.
struct Bounce {
    cx: usize,
    cy: usize,
    /// Grid units per coarse cell.
    sx: f32,
    sy: f32,
    /// `[light][channel][cy][cx]`.
    maps: Vec<f32>,
}

impl Bounce {
    fn new(
        maps: &MaterialMaps,
        lights: &[[f32; 3]],
        hmax: f32,
        floor_tan: f32,
        pen: f32,
        shadows: bool,
    ) -> Bounce {
        let hf = &maps.height;
        let (nx, ny) = (hf.grid_width(), hf.grid_height());
        let (px, py) = hf.period();
        let cx = ((px as f32 / BOUNCE_SPACING).round() as usize).max(1);
        let cy = ((py as f32 / BOUNCE_SPACING).round() as usize).max(1);
        let (sx, sy) = (nx as f32 / cx as f32, ny as f32 / cy as f32);
        let cells = cx * cy;
        let az: Vec<(f32, f32)> = (0..BOUNCE_AZIMUTHS)
            .map(|k| (TAU * k as f32 / BOUNCE_AZIMUTHS as f32).sin_cos())
            .map(|(s, c)| (c, s))
            .collect();
        // Per coarse cell: nearest grid point's normal and albedo, coarse horizon.
        let cell_data: Vec<([f32; 3], [f32; 3], Vec<f32>)> = (0..cells)
            .into_par_iter()
            .map(|i| {
                let (gx, gy) = ((i % cx) as f32 * sx, (i / cx) as f32 * sy);
                let (ix, iy) = ((gx.round() as usize) % nx, (gy.round() as usize) % ny);
                let n = hf.normal(ix, iy);
                let alb = maps.surface[iy * nx + ix].albedo;
                let hor = if shadows {
                    az.iter()
                        .map(|&(c, s)| {
                            horizon_elevation(hf, ix as f32, iy as f32, c, s, hmax, floor_tan)
                        })
                        .collect()
                } else {
                    vec![-1.0; BOUNCE_AZIMUTHS]
                };
                (n, alb, hor)
            })
            .collect();
        let mut out = vec![0f32; lights.len() * 3 * cells];
        out.par_chunks_mut(3 * cells).zip(lights.par_iter()).for_each(|(map, l)| {
            let a = (l[1].atan2(l[0]).rem_euclid(TAU)) / TAU * BOUNCE_AZIMUTHS as f32;
            let elev = l[2].clamp(-1.0, 1.0).asin();
            let k0 = (a.floor() as usize) % BOUNCE_AZIMUTHS;
            let k1 = (k0 + 1) % BOUNCE_AZIMUTHS;
            let w = a - a.floor();
            for (i, (n, alb, hor)) in cell_data.iter().enumerate() {
                let e = hor[k0] * (1.0 - w) + hor[k1] * w;
                let vis = smoothstep(e - pen, e + pen, elev);
                let direct = dot(*l, *n).max(0.0) * vis;
                for c in 0..3 {
                    map[c * cells + i] = alb[c] * direct;
                }
            }
            let mut tmp = vec![0f32; cells];
            for c in 0..3 {
                box_blur(&mut map[c * cells..(c + 1) * cells], &mut tmp, cx, cy, BOUNCE_RADIUS);
            }
        });
        Bounce { cx, cy, sx, sy, maps: out }
    }

    /// Neighbourhood radiance × π (i.e. the irradiance a fully enclosed point would get)
    /// for light `l` at grid position `(gx, gy)`, bilinear on the coarse grid.
    fn sample(&self, l: usize, gx: f32, gy: f32) -> [f32; 3] {
        let cells = self.cx * self.cy;
        let (u, v) = (gx / self.sx, gy / self.sy);
        let (fu, fv) = (floor_i(u) as f32, floor_i(v) as f32);
        let (tu, tv) = (u - fu, v - fv);
        let x0 = (fu as i64).rem_euclid(self.cx as i64) as usize;
        let y0 = (fv as i64).rem_euclid(self.cy as i64) as usize;
        let (x1, y1) = ((x0 + 1) % self.cx, (y0 + 1) % self.cy);
        let base = l * 3 * cells;
        let mut out = [0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let m = &self.maps[base + c * cells..base + (c + 1) * cells];
            let a = m[y0 * self.cx + x0] * (1.0 - tu) + m[y0 * self.cx + x1] * tu;
            let b = m[y1 * self.cx + x0] * (1.0 - tu) + m[y1 * self.cx + x1] * tu;
            *o = a * (1.0 - tv) + b * tv;
        }
        out
    }
}

/// Periodic separable box filter of radius `r` cells, in place.
fn box_blur(map: &mut [f32], tmp: &mut [f32], w: usize, h: usize, r: usize) {
    let norm = 1.0 / (2 * r + 1) as f32;
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for d in 0..=2 * r {
                let xx = (x + w * (r + 1) + d - r) % w;
                s += map[y * w + xx];
            }
            tmp[y * w + x] = s * norm;
        }
    }
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for d in 0..=2 * r {
                let yy = (y + h * (r + 1) + d - r) % h;
                s += tmp[yy * w + x];
            }
            map[y * w + x] = s * norm;
        }
    }
}
