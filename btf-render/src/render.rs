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
/// spec §6.4) into this renderer's convention. Lights at or below the horizon are left as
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

impl Pixel<'_, '_> {
    fn shade(&self, x: usize, y: usize) -> [f32; 3] {
        let [w, h] = self.scene.size;
        let d = self.frame.ray(x, y, w, h);
        let Some(hit) = self.scene.shape.intersect(&self.frame.eye, &d) else {
            return [0.0; 3];
        };
        let (to_light, irradiance, dist) = self.scene.light.at(&hit.position);
        let l = hit.to_local(&to_light);
        let v = hit.to_local(&-d);
        // Light or view at or below the local horizon: no light reflected towards the camera.
        if l[2] <= 0.0 || v[2] <= 0.0 || self.scene.shape.occluded(&hit, &to_light, dist) {
            return [0.0; 3];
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
/// light's irradiance and `2^exposure`. Background, and points whose light or view is
/// below the local horizon (or whose light is blocked, on the cloth), are black.
///
/// **Radiometric convention.** A BTF value is taken as reflected radiance per unit
/// irradiance *onto a surface facing the light*, i.e. with the factor `cos θ_l` already
/// inside (as in the photographs of a measurement, spec §6.4 with the cosine flag set):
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
