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
//!
//! The stages live in their own modules: `march` traces rays in the height field, `hits`
//! does 1–2, `bounce` the inter-reflection grid, `lights` 3–4 and `shade` 5.

mod bounce;
mod hits;
mod lights;
mod march;
mod shade;

use btf_core::{Btf, Limits, Progress, Sampling};

use crate::maps::MaterialMaps;
use crate::{Error, Result};

pub use march::{horizon_elevation, trace_view_ray};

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
    /// [`crate::generate`]; [`render_btf`] takes the resolution of the maps it is given.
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
    fn of(hit_data: &[HitData]) -> Lobes {
        Lobes {
            coat: hit_data.iter().any(|h| h.coat_w > 0.0),
            sheen: hit_data.iter().any(|h| h.sheen.iter().any(|&v| v > 0.0)),
        }
    }

    fn stride(self) -> usize {
        4 + self.coat as usize + self.sheen as usize
    }
}

/// Renders `width × height` texels of `maps` (the tile repeats if the crop is larger) at
/// every (light, view) pair. Values are linear RGB: reflected radiance per unit irradiance
/// of a beam from `ω_i` (measured perpendicular to the beam), so they include the cosine of
/// the light on the reference plane. `options.subsamples` is ignored here: the maps' grid
/// resolution sets the footprint sub-samples.
pub fn render_btf(
    maps: &MaterialMaps,
    width: usize,
    height: usize,
    lights: &Sampling,
    views: &Sampling,
    options: &SynthOptions,
    progress: &dyn Progress,
) -> Result<Btf> {
    check_inputs(maps, lights, views, options)?;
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
    let mut hits = hits::camera_hits(hf, width, texels, &view_dirs, hmin, hmax);
    lap("camera rays");
    let points = hits::compact_hits(&mut hits, nx * ny);
    log::debug!("{} distinct hit points of {} grid points", points.len(), nx * ny);

    let k_az = options.horizon_azimuths;
    let min_elev =
        light_dirs.iter().map(|l| l[2].clamp(-1.0, 1.0).asin()).fold(f32::INFINITY, f32::min);
    let pen = options.penumbra_deg.to_radians().max(1e-4);
    let floor_tan = (min_elev - pen).max(3f32.to_radians()).tan();
    let needed = options.shadows || options.interreflection;
    let horizons = hits::horizons(hf, &points, k_az, hmax, floor_tan, needed);
    let hit_data = hits::hit_data(maps, &points, &horizons, k_az, options.interreflection);
    lap("horizons");
    let lobes = Lobes::of(&hit_data);

    let bounce = options
        .interreflection
        .then(|| bounce::Bounce::new(maps, &light_dirs, hmax, floor_tan, pen, options.shadows));
    lap("bounce grid");
    let shadowing =
        lights::Shadowing { horizons: &horizons, k_az, penumbra: options.shadows.then_some(pen) };
    let table = lights::light_table(
        &hit_data,
        &points,
        nx,
        &light_dirs,
        &shadowing,
        bounce.as_ref(),
        lobes,
    );
    lap("light table");
    let halves = lights::half_vectors(&light_dirs, &view_dirs);

    let kernel = shade::Kernel {
        nl,
        nv,
        ns,
        stride: lobes.stride(),
        hits: &hits,
        hit_data: &hit_data,
        table: &table,
        halves: &halves,
        view_dirs: &view_dirs,
    };
    let finished = shade::shade(&mut btf, &kernel, lobes, options.noise, progress);
    lap("shading");
    if !finished {
        return Err(Error::Cancelled);
    }
    Ok(btf)
}

/// The errors `render_btf` reports before any work: too few horizon azimuths, or a light or
/// view on or below the horizon.
fn check_inputs(
    maps: &MaterialMaps,
    lights: &Sampling,
    views: &Sampling,
    options: &SynthOptions,
) -> Result<()> {
    maps.validate()?;
    if options.horizon_azimuths < 4 {
        return Err(Error::invalid_parameter(
            "synthesis options",
            format!("need at least 4 horizon azimuths, got {}", options.horizon_azimuths),
        ));
    }
    for (what, s) in [("light", lights), ("view", views)] {
        if let Some(i) = s.directions().iter().position(|d| d.vector()[2] <= 1e-4) {
            return Err(Error::invalid_parameter(
                "synthesis options",
                format!("{what} direction {i} of {} lies on or below the horizon", s.name()),
            ));
        }
    }
    Ok(())
}
