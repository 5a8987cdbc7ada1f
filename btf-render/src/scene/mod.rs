//! What is rendered: a shape, a pinhole camera, a light, and the picture's size.
//!
//! World frame: right-handed, `+Z` up, every shape centred at the origin with a size of
//! about 2. Texture coordinates `(u, v)` run along the local frame's tangent `t` (texture
//! column, the BTF frame's `+x`) and bitangent `b = n × t` (texture row, `+y`), so
//! `(t, b, n)` is right-handed like the BTF's `(x, y, z)` (docs/formats.md §14: `+x` = column,
//! `+y` = row). Seen from the front, rows therefore run *upwards* on screen.

mod shape;

use nalgebra::Vector3;

use crate::{Error, Result};

pub use shape::{Hit, Shape};

/// A vector in the world frame.
pub type Vec3 = Vector3<f64>;

/// A pinhole camera on a sphere around the origin, looking at the origin, `+Z` up on the
/// picture (for a camera straight above, `up` is the limit of that as θ → 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Inclination of the camera position from `+Z`, degrees. Default 35.
    pub theta_deg: f64,
    /// Azimuth of the camera position from `+X` towards `+Y`, degrees. Default −90 (the
    /// camera stands on the `−Y` side, so `+X` points right on the picture).
    pub phi_deg: f64,
    /// Distance from the origin. Default 4.
    pub distance: f64,
    /// Vertical field of view, degrees. Default 40 (a unit sphere fills about 70 %).
    pub fov_deg: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera { theta_deg: 35.0, phi_deg: -90.0, distance: 4.0, fov_deg: 40.0 }
    }
}

/// A camera's position and orthonormal viewing basis.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraFrame {
    pub eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half: f64,
}

impl Camera {
    pub(crate) fn frame(&self) -> CameraFrame {
        let (theta, phi) = (self.theta_deg.to_radians(), self.phi_deg.to_radians());
        let dir = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
        let eye = dir * self.distance;
        let forward = -dir;
        let mut up = Vec3::z() - forward * Vec3::z().dot(&forward);
        if up.norm_squared() < 1e-20 {
            // Straight above (or below): the θ → 0 limit of the projected +Z.
            up = Vec3::new(-phi.cos(), -phi.sin(), 0.0) * theta.cos().signum();
        }
        let up = up.normalize();
        let right = forward.cross(&up);
        CameraFrame { eye, forward, right, up, tan_half: (self.fov_deg.to_radians() / 2.0).tan() }
    }
}

impl CameraFrame {
    /// The unit ray through the centre of pixel `(x, y)` (row 0 at the top).
    #[cfg(test)]
    pub fn ray(&self, x: usize, y: usize, width: usize, height: usize) -> Vec3 {
        self.ray_at(x as f64 + 0.5, y as f64 + 0.5, width, height)
    }

    /// The unit ray through the picture point `(px, py)` in pixel units (`(0, 0)` the
    /// top-left corner of the picture, `(x + 0.5, y + 0.5)` the centre of pixel `(x, y)`).
    pub fn ray_at(&self, px: f64, py: f64, width: usize, height: usize) -> Vec3 {
        let aspect = width as f64 / height as f64;
        let sx = (2.0 * px / width as f64 - 1.0) * self.tan_half * aspect;
        let sy = (1.0 - 2.0 * py / height as f64) * self.tan_half;
        (self.forward + self.right * sx + self.up * sy).normalize()
    }
}

/// The light source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// Parallel light arriving from the direction (θ, φ) (degrees, θ from `+Z`), delivering
    /// `irradiance` onto a surface perpendicular to it.
    Directional {
        /// Inclination of the direction towards the light, degrees.
        theta_deg: f64,
        /// Azimuth of the direction towards the light, degrees.
        phi_deg: f64,
        /// Irradiance on a surface facing the light.
        irradiance: f64,
    },
    /// An isotropic point light; the irradiance on a surface facing it at distance `d` is
    /// `intensity / d²`.
    Point {
        /// Position in the world frame.
        position: [f64; 3],
        /// Radiant intensity.
        intensity: f64,
    },
}

impl Default for Light {
    fn default() -> Self {
        Light::Directional { theta_deg: 45.0, phi_deg: -45.0, irradiance: 1.0 }
    }
}

impl Light {
    /// The unit direction towards the light from `p`, the irradiance it delivers onto a
    /// surface facing it there, and the distance to it (∞ for a directional light).
    pub fn at(&self, p: &Vec3) -> (Vec3, f64, f64) {
        match *self {
            Light::Directional { theta_deg, phi_deg, irradiance } => {
                let (t, f) = (theta_deg.to_radians(), phi_deg.to_radians());
                (
                    Vec3::new(t.sin() * f.cos(), t.sin() * f.sin(), t.cos()),
                    irradiance,
                    f64::INFINITY,
                )
            }
            Light::Point { position, intensity } => {
                let to = Vec3::from(position) - p;
                let d2 = to.norm_squared();
                let d = d2.sqrt();
                (to / d, intensity / d2, d)
            }
        }
    }
}

/// Everything [`crate::render`] needs besides the BTF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    /// The surface. Default: sphere.
    pub shape: Shape,
    /// The camera. Default: [`Camera::default`].
    pub camera: Camera,
    /// The light. Default: directional from θ = 45°, φ = −45°, irradiance 1.
    pub light: Light,
    /// Picture width and height in pixels. Default 512×512.
    pub size: [usize; 2],
    /// Copies of the texture per unit of texture coordinate (each shape maps one or two
    /// tiles, see [`Shape`]). Default 1.
    pub tiling: f64,
    /// Exposure in stops: every pixel (EXR included) is multiplied by `2^exposure`.
    /// Default 0.
    pub exposure: f64,
    /// Samples per pixel axis, 1 to [`MAX_SAMPLES`]: a pixel averages `samples²` rays
    /// through the centres of an even `samples × samples` grid of sub-pixels (a fixed
    /// stratified pattern, so a picture is deterministic). Default 1: one ray through the
    /// pixel centre, as the viewer's fragment shader shades.
    pub samples: usize,
}

/// Largest [`Scene::samples`] accepted (256 rays per pixel).
pub const MAX_SAMPLES: usize = 16;

impl Default for Scene {
    fn default() -> Self {
        Scene {
            shape: Shape::default(),
            camera: Camera::default(),
            light: Light::default(),
            size: [512, 512],
            tiling: 1.0,
            exposure: 0.0,
            samples: 1,
        }
    }
}

/// Largest picture side accepted.
pub const MAX_SIZE: usize = 16384;

impl Scene {
    /// Checks the parameters once, before rendering.
    pub fn validate(&self) -> Result<()> {
        let [w, h] = self.size;
        if w == 0 || h == 0 || w > MAX_SIZE || h > MAX_SIZE {
            return Err(Error::invalid_parameter(
                "scene",
                format!("picture size {w}×{h} outside 1…{MAX_SIZE}"),
            ));
        }
        if !(self.tiling.is_finite() && self.tiling > 0.0) {
            return Err(Error::invalid_parameter(
                "scene",
                format!("tiling {} must be positive", self.tiling),
            ));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(Error::invalid_parameter(
                "scene",
                format!("{} samples per pixel axis outside 1…{MAX_SAMPLES}", self.samples),
            ));
        }
        if !self.exposure.is_finite() {
            return Err(Error::invalid_parameter(
                "scene",
                format!("exposure {} must be finite", self.exposure),
            ));
        }
        let c = &self.camera;
        if !(c.theta_deg.is_finite() && c.phi_deg.is_finite()) {
            return Err(Error::invalid_parameter("scene", "camera angles must be finite"));
        }
        if !(c.distance.is_finite() && c.distance > 0.0) {
            return Err(Error::invalid_parameter(
                "scene",
                format!("camera distance {} must be positive", c.distance),
            ));
        }
        if !(c.fov_deg > 0.0 && c.fov_deg < 180.0) {
            return Err(Error::invalid_parameter(
                "scene",
                format!("field of view {}° outside (0°, 180°)", c.fov_deg),
            ));
        }
        match self.light {
            Light::Directional { theta_deg, phi_deg, irradiance } => {
                if !(theta_deg.is_finite()
                    && phi_deg.is_finite()
                    && irradiance.is_finite()
                    && irradiance >= 0.0)
                {
                    return Err(Error::invalid_parameter(
                        "scene",
                        "light angles must be finite, irradiance ≥ 0",
                    ));
                }
            }
            Light::Point { position, intensity } => {
                if !(position.iter().all(|x| x.is_finite())
                    && intensity.is_finite()
                    && intensity >= 0.0)
                {
                    return Err(Error::invalid_parameter(
                        "scene",
                        "light position must be finite, intensity ≥ 0",
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
