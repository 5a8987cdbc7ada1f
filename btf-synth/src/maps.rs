//! The geometry and reflectance of a material sample: a periodic height field and per-point
//! reflectance maps, sampled on a grid `res` times finer than the texel grid.

use rayon::prelude::*;

use crate::{Error, Result};

/// A periodic height field over a tile of `period_x × period_y` texels, sampled at `res`
/// points per texel along each axis. Heights are in texel units (a height of 3 means three
/// texel widths above the reference plane, `z = 0`).
///
/// Grid point `(gx, gy)` sits at texel coordinates `((gx + ½)/res, (gy + ½)/res)`: texel `x`
/// is covered by grid columns `x·res .. (x+1)·res`, which are its footprint sub-samples.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    nx: usize,
    ny: usize,
    res: usize,
    data: Vec<f32>,
}

impl HeightField {
    /// A height field from grid values (row-major, `ny` rows of `nx`), in texel units.
    pub fn new(period_x: usize, period_y: usize, res: usize, data: Vec<f32>) -> Result<Self> {
        if period_x == 0 || period_y == 0 || res == 0 {
            return Err(Error::invalid_parameter(
                "material map",
                format!(
                    "a height field needs a non-empty tile (got {period_x}×{period_y} texels at {res} samples per texel)"
                ),
            ));
        }
        let (nx, ny) = (period_x * res, period_y * res);
        if data.len() != nx * ny {
            return Err(Error::invalid_parameter(
                "material map",
                format!("height field of {nx}×{ny} samples given {} values", data.len()),
            ));
        }
        if let Some(bad) = data.iter().position(|h| !h.is_finite()) {
            return Err(Error::invalid_parameter(
                "material map",
                format!("height field value {bad} is not finite"),
            ));
        }
        Ok(HeightField { nx, ny, res, data })
    }

    /// A height field from a function of texel coordinates `(x, y)` (evaluated in parallel).
    pub fn from_fn(
        period_x: usize,
        period_y: usize,
        res: usize,
        f: impl Fn(f32, f32) -> f32 + Sync,
    ) -> Result<Self> {
        let (nx, ny) = (period_x * res, period_y * res);
        let data: Vec<f32> = (0..nx * ny)
            .into_par_iter()
            .map(|i| {
                let (gx, gy) = (i % nx, i / nx);
                f((gx as f32 + 0.5) / res as f32, (gy as f32 + 0.5) / res as f32)
            })
            .collect();
        Self::new(period_x, period_y, res, data)
    }

    /// Grid samples per row.
    pub fn grid_width(&self) -> usize {
        self.nx
    }

    /// Grid rows.
    pub fn grid_height(&self) -> usize {
        self.ny
    }

    /// Grid samples per texel along each axis.
    pub fn res(&self) -> usize {
        self.res
    }

    /// Tile size in texels `(x, y)`.
    pub fn period(&self) -> (usize, usize) {
        (self.nx / self.res, self.ny / self.res)
    }

    /// Heights in texel units, row-major over the grid.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Height at a grid point, wrapping periodically.
    #[inline]
    pub fn at(&self, gx: i64, gy: i64) -> f32 {
        let x = gx.rem_euclid(self.nx as i64) as usize;
        let y = gy.rem_euclid(self.ny as i64) as usize;
        self.data[y * self.nx + x]
    }

    /// Bilinear height at grid coordinates (periodic).
    #[inline(always)]
    pub fn sample_grid(&self, gx: f32, gy: f32) -> f32 {
        let (ix, iy) = (crate::noise::floor_i(gx), crate::noise::floor_i(gy));
        let (tx, ty) = (gx - ix as f32, gy - iy as f32);
        let (x0, y0) = if self.nx.is_power_of_two() && self.ny.is_power_of_two() {
            // Two's complement: the mask wraps negative indices too.
            ((ix as usize) & (self.nx - 1), (iy as usize) & (self.ny - 1))
        } else {
            (ix.rem_euclid(self.nx as i64) as usize, iy.rem_euclid(self.ny as i64) as usize)
        };
        let x1 = if x0 + 1 == self.nx { 0 } else { x0 + 1 };
        let y1 = if y0 + 1 == self.ny { 0 } else { y0 + 1 };
        let (r0, r1) = (y0 * self.nx, y1 * self.nx);
        let a = self.data[r0 + x0] + (self.data[r0 + x1] - self.data[r0 + x0]) * tx;
        let b = self.data[r1 + x0] + (self.data[r1 + x1] - self.data[r1 + x0]) * tx;
        a + (b - a) * ty
    }

    /// Unit surface normal at a grid point from central differences (periodic).
    pub fn normal(&self, gx: usize, gy: usize) -> [f32; 3] {
        let (x, y) = (gx as i64, gy as i64);
        let r = self.res as f32 * 0.5;
        let dx = (self.at(x + 1, y) - self.at(x - 1, y)) * r;
        let dy = (self.at(x, y + 1) - self.at(x, y - 1)) * r;
        let n = (dx * dx + dy * dy + 1.0).sqrt();
        [-dx / n, -dy / n, 1.0 / n]
    }

    /// Mean, standard deviation, minimum and maximum of the heights (texel units).
    pub fn stats(&self) -> HeightStats {
        let n = self.data.len() as f64;
        let mean = self.data.iter().map(|&h| h as f64).sum::<f64>() / n;
        let var = self.data.iter().map(|&h| (h as f64 - mean).powi(2)).sum::<f64>() / n;
        let min = self.data.iter().copied().fold(f32::INFINITY, f32::min);
        let max = self.data.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let slope = (0..self.ny)
            .flat_map(|y| (0..self.nx).map(move |x| (x, y)))
            .map(|(x, y)| {
                let n = self.normal(x, y);
                (1.0 - n[2] as f64 * n[2] as f64).max(0.0).sqrt() / n[2] as f64
            })
            .sum::<f64>()
            / n;
        HeightStats { mean, std: var.sqrt(), min, max, mean_slope: slope }
    }

    /// Shifts the heights so that their mean is zero (the reference plane at mean height).
    pub fn center(&mut self) {
        let mean =
            (self.data.iter().map(|&h| h as f64).sum::<f64>() / self.data.len() as f64) as f32;
        self.data.iter_mut().for_each(|h| *h -= mean);
    }
}

/// Summary statistics of a height field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightStats {
    /// Mean height (texels).
    pub mean: f64,
    /// Standard deviation (texels).
    pub std: f64,
    /// Lowest point (texels).
    pub min: f32,
    /// Highest point (texels).
    pub max: f32,
    /// Mean of `tan` of the local slope angle.
    pub mean_slope: f64,
}

/// Reflectance at one surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Lambertian albedo, linear RGB in `[0, 1]`.
    pub albedo: [f32; 3],
    /// Specular reflectance at normal incidence (Schlick `F0`), linear RGB.
    pub specular: [f32; 3],
    /// GGX roughness `α` along the tangent and across it.
    pub roughness: [f32; 2],
    /// Tangent azimuth in the reference plane, radians from +x toward +y (the direction of
    /// threads, brushing or grain; it is projected onto the local tangent plane).
    pub tangent: f32,
    /// Clear coat: weight (0 = none) and isotropic GGX roughness; `F0 = 0.04`.
    pub coat: [f32; 2],
    /// Sheen colour: light scattered toward grazing views (fibres).
    pub sheen: [f32; 3],
}

impl Default for Surface {
    fn default() -> Self {
        Surface {
            albedo: [0.5; 3],
            specular: [0.04; 3],
            roughness: [0.5, 0.5],
            tangent: 0.0,
            coat: [0.0, 0.1],
            sheen: [0.0; 3],
        }
    }
}

/// A height field with reflectance per grid point: everything the renderer needs.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialMaps {
    /// The relief.
    pub height: HeightField,
    /// Reflectance per grid point, row-major like the height field.
    pub surface: Vec<Surface>,
}

impl MaterialMaps {
    /// Maps from a function of texel coordinates returning height and reflectance,
    /// evaluated in parallel at every grid point. The heights are not re-centred.
    pub fn from_fn(
        period_x: usize,
        period_y: usize,
        res: usize,
        f: impl Fn(f32, f32) -> (f32, Surface) + Sync,
    ) -> Result<Self> {
        let (nx, ny) = (period_x * res, period_y * res);
        let (heights, surface): (Vec<f32>, Vec<Surface>) = (0..nx * ny)
            .into_par_iter()
            .map(|i| {
                let (gx, gy) = (i % nx, i / nx);
                f((gx as f32 + 0.5) / res as f32, (gy as f32 + 0.5) / res as f32)
            })
            .unzip();
        Ok(MaterialMaps { height: HeightField::new(period_x, period_y, res, heights)?, surface })
    }

    /// A height field with the same reflectance everywhere.
    pub fn uniform(height: HeightField, surface: Surface) -> Self {
        let n = height.data().len();
        MaterialMaps { height, surface: vec![surface; n] }
    }

    /// Checks that the maps fit together and hold physical values.
    pub fn validate(&self) -> Result<()> {
        if self.surface.len() != self.height.data().len() {
            return Err(Error::invalid_parameter(
                "material map",
                format!(
                    "{} surface points for a height field of {} samples",
                    self.surface.len(),
                    self.height.data().len()
                ),
            ));
        }
        for (i, s) in self.surface.iter().enumerate() {
            let ok = s
                .albedo
                .iter()
                .chain(&s.specular)
                .chain(&s.sheen)
                .all(|v| v.is_finite() && *v >= 0.0)
                && s.roughness.iter().all(|a| a.is_finite() && *a >= 1e-3)
                && s.coat[0].is_finite()
                && s.coat[0] >= 0.0
                && s.coat[1] >= 1e-3
                && s.tangent.is_finite();
            if !ok {
                return Err(Error::invalid_parameter(
                    "material map",
                    format!("surface point {i} has unphysical reflectance {s:?}"),
                ));
            }
        }
        Ok(())
    }

    /// Statistics of the reflectance maps: albedo level and contrast, specular level,
    /// roughness and anisotropy.
    pub fn albedo_stats(&self) -> AlbedoStats {
        let n = self.surface.len() as f64;
        let mut mean = [0.0f64; 3];
        for s in &self.surface {
            for (m, a) in mean.iter_mut().zip(s.albedo) {
                *m += a as f64 / n;
            }
        }
        let grey = (mean[0] + mean[1] + mean[2]) / 3.0;
        let var = self
            .surface
            .iter()
            .map(|s| ((s.albedo[0] + s.albedo[1] + s.albedo[2]) as f64 / 3.0 - grey).powi(2))
            .sum::<f64>()
            / n;
        let spec = self
            .surface
            .iter()
            .map(|s| (s.specular[0] + s.specular[1] + s.specular[2]) as f64 / 3.0)
            .sum::<f64>()
            / n;
        let rough = self
            .surface
            .iter()
            .map(|s| ((s.roughness[0] * s.roughness[1]) as f64).sqrt())
            .sum::<f64>()
            / n;
        let aniso = self
            .surface
            .iter()
            .map(|s| (s.roughness[1] as f64 / s.roughness[0] as f64).ln().abs())
            .sum::<f64>()
            / n;
        AlbedoStats {
            mean,
            grey,
            std: var.sqrt(),
            specular: spec,
            roughness: rough,
            anisotropy: aniso,
        }
    }
}

/// Summary statistics of a material's reflectance maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlbedoStats {
    /// Mean albedo per channel.
    pub mean: [f64; 3],
    /// Mean of `(R+G+B)/3`.
    pub grey: f64,
    /// Standard deviation of `(R+G+B)/3` over the grid points.
    pub std: f64,
    /// Mean specular reflectance `F0` (channel average).
    pub specular: f64,
    /// Mean roughness `√(α_t α_b)`.
    pub roughness: f64,
    /// Mean `|ln(α_b / α_t)|`: 0 for isotropic lobes.
    pub anisotropy: f64,
}
