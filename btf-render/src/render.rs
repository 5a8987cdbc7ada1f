//! Per-pixel shading: ray, hit, local frame, interpolated BTF value × irradiance.

use std::sync::atomic::{AtomicBool, Ordering};

use btf_core::{Btf, Direction, Flow, Progress};
use rayon::prelude::*;

use crate::scene::CameraFrame;
use crate::{DirectionInterpolator, Error, Image, Result, Scene, Weights};

/// A BTF with its light and view interpolators: values at any (light, view) direction pair
/// of the upper hemisphere, `Σ_i Σ_j w_l,i w_v,j B(l_i, v_j)` with the barycentric
/// [`Weights`] of light and view taken independently.
#[derive(Debug, Clone)]
pub struct BtfSampler<'a> {
    btf: &'a Btf,
    lights: DirectionInterpolator,
    /// `None` when the view sampling equals the light sampling (one triangulation serves).
    views: Option<DirectionInterpolator>,
    /// The BTF channel shown as R, G and B.
    channels: [usize; 3],
}

impl<'a> BtfSampler<'a> {
    /// Triangulates the BTF's samplings. The BTF must hold linear RGB (three channels, not
    /// colour model 11: decode it first) or one grey channel.
    pub fn new(btf: &'a Btf) -> Result<Self> {
        let channels = match btf.channel_count() {
            1 => [0; 3],
            3 if !btf.is_model11() => [0, 1, 2],
            _ => {
                return Err(Error::Unsupported {
                    what: format!(
                        "channels {:?}: the renderer needs linear RGB (decode colour model 11 first) or one grey channel",
                        btf.channel_names()
                    ),
                });
            }
        };
        let lights = DirectionInterpolator::new(btf.lights())?;
        let views = if btf.views().same_directions(btf.lights(), 1e-12) {
            None
        } else {
            Some(DirectionInterpolator::new(btf.views())?)
        };
        Ok(BtfSampler { btf, lights, views, channels })
    }

    /// The light interpolator.
    pub fn light_interpolator(&self) -> &DirectionInterpolator {
        &self.lights
    }

    /// The view interpolator.
    pub fn view_interpolator(&self) -> &DirectionInterpolator {
        self.views.as_ref().unwrap_or(&self.lights)
    }

    /// RGB of texel `(x, y)` at the given light and view direction weights.
    pub fn value_weighted(&self, x: usize, y: usize, light: &Weights, view: &Weights) -> [f32; 3] {
        let nl = self.btf.lights().len();
        let mut out = [0f32; 3];
        for (k, &c) in self.channels.iter().enumerate() {
            if k > 0 && c == self.channels[k - 1] {
                out[k] = out[k - 1];
                continue;
            }
            let abrdf = self.btf.abrdf(c, x, y);
            let mut acc = 0f64;
            for (v, wv) in view.iter() {
                let row = &abrdf[v * nl..(v + 1) * nl];
                let mut inner = 0f64;
                for (l, wl) in light.iter() {
                    inner += wl * row[l] as f64;
                }
                acc += wv * inner;
            }
            out[k] = acc as f32;
        }
        out
    }

    /// RGB of texel `(x, y)` for a light and a view direction in the BTF's frame.
    pub fn value(&self, x: usize, y: usize, light: &Direction, view: &Direction) -> [f32; 3] {
        self.value_weighted(
            x,
            y,
            &self.lights.weights(light),
            &self.view_interpolator().weights(view),
        )
    }
}

/// Multiplies every value by `cos θ_l` (the `z` of its light direction), turning a BTF
/// whose cosine was divided out (what `btf_io::read` does for files with the cosine flag,
/// docs/formats.md §6.4) into this renderer's convention. Lights at or below the horizon are left as
/// they are, as the division leaves them, so this is its exact inverse up to rounding.
pub fn multiply_cosine(btf: &mut Btf) {
    let nl = btf.lights().len();
    let z: Vec<f32> = btf
        .lights()
        .directions()
        .iter()
        .map(|d| d.vector()[2])
        .map(|z| if z > 0.0 { z as f32 } else { 1.0 })
        .collect();
    let n = btf.pairs();
    btf.data_mut().par_chunks_mut(n).for_each(|abrdf| {
        for (i, v) in abrdf.iter_mut().enumerate() {
            *v *= z[i % nl];
        }
    });
}

/// The parabolic coordinates of a unit vector of the upper hemisphere.
#[inline]
fn parabolic(d: [f64; 3]) -> [f64; 2] {
    [d[0] / (1.0 + d[2]), d[1] / (1.0 + d[2])]
}

struct Pixel<'s, 'a> {
    sampler: &'s BtfSampler<'a>,
    scene: &'s Scene,
    frame: CameraFrame,
    scale: f64,
}

/// How far above the horizon a view that arrives below it is put (`z` of the clamped
/// direction, about 0.06°).
const HORIZON_Z: f64 = 1e-3;

impl Pixel<'_, '_> {
    /// The mean of the pixel's `samples²` stratified rays (see [`Scene::samples`]),
    /// accumulated in `f64` in a fixed order.
    fn shade(&self, x: usize, y: usize) -> [f32; 3] {
        let [w, h] = self.scene.size;
        let n = self.scene.samples;
        let mut sum = [0f64; 3];
        for j in 0..n {
            for i in 0..n {
                let (px, py) = (
                    x as f64 + (i as f64 + 0.5) / n as f64,
                    y as f64 + (j as f64 + 0.5) / n as f64,
                );
                let c = self.shade_ray(&self.frame.ray_at(px, py, w, h));
                for k in 0..3 {
                    sum[k] += f64::from(c[k]);
                }
            }
        }
        sum.map(|s| (s / (n * n) as f64) as f32)
    }

    /// One camera ray.
    ///
    /// Below the horizon: a light at or below the local horizon reflects nothing (the
    /// point faces away from it; the BTF's values, `cos θ_l` included, go to 0 there, so
    /// the picture stays continuous). A *view* at or below the horizon is clamped to just
    /// above it ([`HORIZON_Z`]) instead of drawn black: the camera does see the point (it
    /// is the ray's first hit), and on the cloth's folds the smooth normal can lean a
    /// little past the ray at the silhouettes, where black pixels read as holes in the
    /// surface; the BTF's grazing-view value is the closest thing it has to what is seen.
    fn shade_ray(&self, d: &crate::Vec3) -> [f32; 3] {
        let Some(hit) = self.scene.shape.intersect(&self.frame.eye, d) else {
            return [0.0; 3];
        };
        let (to_light, irradiance, dist) = self.scene.light.at(&hit.position);
        let l = hit.to_local(&to_light);
        let mut v = hit.to_local(&-d);
        if l[2] <= 0.0 || self.scene.shape.occluded(&hit, &to_light, dist) {
            return [0.0; 3];
        }
        if v[2] < HORIZON_Z {
            let r = (v[0] * v[0] + v[1] * v[1]).sqrt();
            let s = (1.0 - HORIZON_Z * HORIZON_Z).sqrt();
            v = if r > 0.0 { [v[0] / r * s, v[1] / r * s, HORIZON_Z] } else { [s, 0.0, HORIZON_Z] };
        }
        let wl = self.sampler.lights.weights_parabolic(parabolic(l));
        let wv = self.sampler.view_interpolator().weights_parabolic(parabolic(v));
        let btf = self.sampler.btf;
        let texel = |t: f64, n: usize| {
            (((t * self.scene.tiling).rem_euclid(1.0) * n as f64) as usize).min(n - 1)
        };
        let (tx, ty) = (texel(hit.uv[0], btf.width()), texel(hit.uv[1], btf.height()));
        let f = (irradiance * self.scale) as f32;
        self.sampler.value_weighted(tx, ty, &wl, &wv).map(|c| c * f)
    }
}

/// Renders `btf` on `scene`.
///
/// Per pixel: the camera ray, its first hit on the shape, the local frame there
/// (`t`, `b = n × t`, `n` = the BTF's `x`, `y`, `z`), light and view directions in that
/// frame, the BTF interpolated between its sampled directions ([`BtfSampler`]) at the
/// texel `(⌊frac(u·tiling)·W⌋, ⌊frac(v·tiling)·H⌋)` (nearest texel, wrapping), times the
/// light's irradiance and `2^exposure`, averaged over [`Scene::samples`]² stratified rays
/// per pixel. Background, points whose light is below the local horizon and points whose
/// light is blocked (on the cloth) are black; a view below the local horizon is clamped to
/// it (see the shading of one ray, `Pixel::shade_ray`, for why).
///
/// **Radiometric convention.** A BTF value is taken as reflected radiance per unit
/// irradiance *onto a surface facing the light*, i.e. with the factor `cos θ_l` already
/// inside (as in the photographs of a measurement, docs/formats.md §6.4 with the cosine flag set):
/// the renderer multiplies by the irradiance `E⊥` and never by `cos θ_l`. A Lambertian
/// surface of albedo ρ thus has the values `ρ·cos θ_l/π` (btf-synth's database uses the
/// same convention). `Metadata::cosine` is not consulted; a BTF whose cosine was divided
/// out (`btf_io::read` of a file with the cosine flag) needs [`multiply_cosine`] first.
///
/// Rows are rendered in parallel with rayon; each pixel depends only on its coordinates,
/// so the picture is the same bit for bit for any thread count. `progress` gets one unit
/// per row; [`Flow::Stop`] cancels with [`Error::Cancelled`].
pub fn render(btf: &Btf, scene: &Scene, progress: &dyn Progress) -> Result<Image> {
    scene.validate()?;
    let sampler = BtfSampler::new(btf)?;
    let [w, h] = scene.size;
    let pixel = Pixel {
        sampler: &sampler,
        scene,
        frame: scene.camera.frame(),
        scale: 2f64.powf(scene.exposure),
    };
    let stop = AtomicBool::new(false);
    progress.begin("render", h as u64);
    let rows: Vec<Option<Vec<[f32; 3]>>> = (0..h)
        .into_par_iter()
        .map(|y| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let row: Vec<[f32; 3]> = (0..w).map(|x| pixel.shade(x, y)).collect();
            if progress.advance(1) == Flow::Stop {
                stop.store(true, Ordering::Relaxed);
            }
            Some(row)
        })
        .collect();
    progress.finish();
    if stop.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    let mut rgb = Vec::with_capacity(w * h);
    for row in rows {
        rgb.extend(row.ok_or(Error::Cancelled)?);
    }
    log::debug!(
        "rendered {w}×{h} pixels of a {}×{} BTF on a {}",
        btf.width(),
        btf.height(),
        scene.shape
    );
    Ok(Image { width: w, height: h, rgb })
}
