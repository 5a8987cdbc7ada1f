//! What is rendered: a shape, a pinhole camera, a light, and the picture's size.
//!
//! World frame: right-handed, `+Z` up, every shape centred at the origin with a size of
//! about 2. Texture coordinates `(u, v)` run along the local frame's tangent `t` (texture
//! column, the BTF frame's `+x`) and bitangent `b = n × t` (texture row, `+y`), so
//! `(t, b, n)` is right-handed like the BTF's `(x, y, z)` (docs/formats.md §14: `+x` = column,
//! `+y` = row). Seen from the front, rows therefore run *upwards* on screen.

use std::f64::consts::PI;
use std::str::FromStr;

use nalgebra::Vector3;

use crate::{Error, Result};

/// A vector in the world frame.
pub type Vec3 = Vector3<f64>;

/// Rays closer than this to their origin do not count as hits (self-intersection).
const EPS_T: f64 = 1e-9;

/// Cylinder radius; its height runs from `z = −1` to `z = 1`.
const CYLINDER_RADIUS: f64 = 0.5;

/// World length of one texture tile on the curved shapes (sphere, cylinder): π, so the
/// cylinder's circumference (2π·0.5) holds one tile and the sphere's equator two, seamlessly.
const CURVED_TILE: f64 = PI;

/// The cloth height field `h(x, y) = A sin(K x + B sin(M y))` over `[-1, 1]²`: folds
/// running roughly along `y`, swaying sideways.
const CLOTH_A: f64 = 0.1;
const CLOTH_K: f64 = 2.5 * PI;
const CLOTH_B: f64 = 0.8;
const CLOTH_M: f64 = 1.5 * PI;

/// The surface that carries the BTF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Shape {
    /// The square `[-1, 1]²` in the plane `z = 0`, facing `+Z`; one tile, `u` along `+X`,
    /// `v` along `+Y`.
    Plane,
    /// The unit sphere; `u = φ/π` (two tiles around the equator), `v = 1 − θ/π` (one tile
    /// from the south to the north pole), `t` pointing east, `b` north.
    #[default]
    Sphere,
    /// A closed cylinder of radius 0.5 around `Z`, `z ∈ [-1, 1]`; the side has one tile
    /// around (`u = φ/2π`, `v = (z + 1)/π`, `b = +Z`), the caps are mapped flat with the
    /// same tile length π.
    Cylinder,
    /// A draped cloth: the height field `z = 0.1·sin(2.5πx + 0.8·sin(1.5πy))` over
    /// `[-1, 1]²`, one tile (`u = (x+1)/2`, `v = (y+1)/2`); its folds cast shadows.
    Cloth,
}

impl Shape {
    /// All shapes, in the order of their names.
    pub const ALL: [Shape; 4] = [Shape::Plane, Shape::Sphere, Shape::Cylinder, Shape::Cloth];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Plane => "plane",
            Shape::Sphere => "sphere",
            Shape::Cylinder => "cylinder",
            Shape::Cloth => "cloth",
        }
    }
}

impl std::fmt::Display for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Shape {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Shape::ALL.into_iter().find(|shape| shape.name() == s).ok_or_else(|| {
            Error::Scene(format!("unknown shape {s:?} (plane, sphere, cylinder or cloth)"))
        })
    }
}

/// A ray's first intersection with a shape, with the local frame there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray.
    pub distance: f64,
    /// The point hit.
    pub position: Vec3,
    /// Unit surface normal (outward; the BTF frame's `z`).
    pub normal: Vec3,
    /// Unit tangent along `u` (texture column, the BTF frame's `x`), orthogonal to `normal`.
    pub tangent: Vec3,
    /// `normal × tangent` (texture row, the BTF frame's `y`).
    pub bitangent: Vec3,
    /// Texture coordinates before tiling; one unit is one copy of the texture.
    pub uv: [f64; 2],
}

impl Hit {
    fn new(distance: f64, position: Vec3, normal: Vec3, tangent_hint: Vec3, uv: [f64; 2]) -> Hit {
        let mut t = tangent_hint - normal * tangent_hint.dot(&normal);
        if t.norm_squared() < 1e-24 {
            // A pole: any tangent will do; pick one orthogonal to the normal.
            let other = if normal.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
            t = other - normal * other.dot(&normal);
        }
        let tangent = t.normalize();
        Hit { distance, position, normal, tangent, bitangent: normal.cross(&tangent), uv }
    }

    /// A world direction in the local frame `(t, b, n)`: the BTF's `(x, y, z)`.
    pub fn to_local(&self, d: &Vec3) -> [f64; 3] {
        [d.dot(&self.tangent), d.dot(&self.bitangent), d.dot(&self.normal)]
    }
}

/// Where a ray enters and leaves an axis-aligned box, clipped to `t ≥ 0`.
fn slab(o: &Vec3, d: &Vec3, lo: [f64; 3], hi: [f64; 3]) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if d[k].abs() < 1e-300 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
        } else {
            let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The cloth's height and gradient at `(x, y)`.
fn cloth(x: f64, y: f64) -> (f64, f64, f64) {
    let (sm, cm) = (CLOTH_M * y).sin_cos();
    let (s, c) = (CLOTH_K * x + CLOTH_B * sm).sin_cos();
    (CLOTH_A * s, CLOTH_A * CLOTH_K * c, CLOTH_A * c * CLOTH_B * CLOTH_M * cm)
}

/// First `t ∈ [t0, t1]` where the ray crosses the cloth, marching with steps no longer
/// than the distance to the surface allows and bisecting the crossing.
fn march_cloth(o: &Vec3, d: &Vec3, t0: f64, t1: f64) -> Option<f64> {
    // g(t) = z(t) − h(x(t), y(t)) changes at most at rate |d_z| + |∇h|·|d_xy| ≤ √(1 + |∇h|²),
    // with |∇h|² ≤ (AK)² + (ABM)²; a step of |g|/L never jumps over a zero.
    let lip = (1.0 + (CLOTH_A * CLOTH_K).powi(2) + (CLOTH_A * CLOTH_B * CLOTH_M).powi(2)).sqrt();
    let g = |t: f64| {
        let p = o + d * t;
        p.z - cloth(p.x, p.y).0
    };
    let (mut t, mut gt) = (t0, g(t0));
    let side = gt.signum();
    // Near-grazing rays would creep; a minimum step of 1e-3 (with bisection on a sign
    // change) bounds the work and can only miss folds thinner than 1e-3 along the ray.
    for _ in 0..10_000 {
        if gt.abs() < 1e-10 {
            return Some(t);
        }
        let next = t + (gt.abs() / lip).max(1e-3);
        if next > t1 {
            let g1 = g(t1);
            if g1.signum() == side {
                return None;
            }
            return Some(bisect(&g, t, t1, side));
        }
        let gn = g(next);
        if gn.signum() != side {
            return Some(bisect(&g, t, next, side));
        }
        (t, gt) = (next, gn);
    }
    None
}

fn bisect(g: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, side: f64) -> f64 {
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if g(m).signum() == side {
            a = m;
        } else {
            b = m;
        }
        if b - a < 1e-12 {
            break;
        }
    }
    0.5 * (a + b)
}

impl Shape {
    /// The first intersection of the ray `o + t·d` (`d` a unit vector, `t > 0`).
    pub fn intersect(self, o: &Vec3, d: &Vec3) -> Option<Hit> {
        match self {
            Shape::Plane => {
                if d.z.abs() < 1e-300 {
                    return None;
                }
                let t = -o.z / d.z;
                let p = o + d * t;
                (t > EPS_T && p.x.abs() <= 1.0 && p.y.abs() <= 1.0).then(|| {
                    Hit::new(t, p, Vec3::z(), Vec3::x(), [(p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0])
                })
            }
            Shape::Sphere => {
                let b = o.dot(d);
                let c = o.norm_squared() - 1.0;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t = if -b - s > EPS_T { -b - s } else { -b + s };
                if t <= EPS_T {
                    return None;
                }
                let p = o + d * t;
                let n = p.normalize();
                let (theta, phi) = (n.z.clamp(-1.0, 1.0).acos(), n.y.atan2(n.x));
                let uv = [phi / PI, 1.0 - theta / PI];
                Some(Hit::new(t, p, n, Vec3::new(-n.y, n.x, 0.0), uv))
            }
            Shape::Cylinder => {
                let r = CYLINDER_RADIUS;
                let mut best: Option<Hit> = None;
                let mut consider = |h: Hit| {
                    if best.is_none_or(|b| h.distance < b.distance) {
                        best = Some(h);
                    }
                };
                let a = d.x * d.x + d.y * d.y;
                if a > 1e-300 {
                    let b = o.x * d.x + o.y * d.y;
                    let c = o.x * o.x + o.y * o.y - r * r;
                    let disc = b * b - a * c;
                    if disc >= 0.0 {
                        for t in [(-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a] {
                            let p = o + d * t;
                            if t > EPS_T && p.z.abs() <= 1.0 {
                                let n = Vec3::new(p.x / r, p.y / r, 0.0).normalize();
                                let uv = [p.y.atan2(p.x) / (2.0 * PI), (p.z + 1.0) / CURVED_TILE];
                                consider(Hit::new(t, p, n, Vec3::new(-n.y, n.x, 0.0), uv));
                            }
                        }
                    }
                }
                if d.z.abs() > 1e-300 {
                    for cap in [1.0f64, -1.0] {
                        let t = (cap - o.z) / d.z;
                        let p = o + d * t;
                        if t > EPS_T && p.x * p.x + p.y * p.y <= r * r {
                            // Top: b = +Y; bottom (n = −Z): b = n × X = −Y.
                            let uv = [p.x / CURVED_TILE, cap * p.y / CURVED_TILE];
                            consider(Hit::new(t, p, Vec3::z() * cap, Vec3::x(), uv));
                        }
                    }
                }
                best
            }
            Shape::Cloth => {
                let (t0, t1) = slab(o, d, [-1.0, -1.0, -CLOTH_A], [1.0, 1.0, CLOTH_A])?;
                let t = march_cloth(o, d, t0, t1)?;
                if t <= EPS_T {
                    return None;
                }
                let p = o + d * t;
                let (_, hx, hy) = cloth(p.x, p.y);
                let n = Vec3::new(-hx, -hy, 1.0).normalize();
                Some(Hit::new(
                    t,
                    p,
                    n,
                    Vec3::new(1.0, 0.0, hx),
                    [(p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0],
                ))
            }
        }
    }

    /// Whether the shape blocks the way from `hit` towards `dir` (unit) within `max`.
    /// Only the cloth can shadow itself; on the convex shapes every self-shadowed point has
    /// its light below the horizon already.
    pub fn occluded(self, hit: &Hit, dir: &Vec3, max: f64) -> bool {
        match self {
            Shape::Cloth => {
                let o = hit.position + hit.normal * 1e-6;
                let Some((t0, t1)) = slab(&o, dir, [-1.0, -1.0, -CLOTH_A], [1.0, 1.0, CLOTH_A])
                else {
                    return false;
                };
                march_cloth(&o, dir, t0, t1.min(max)).is_some()
            }
            _ => false,
        }
    }
}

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
            return Err(Error::Scene(format!("picture size {w}×{h} outside 1…{MAX_SIZE}")));
        }
        if !(self.tiling.is_finite() && self.tiling > 0.0) {
            return Err(Error::Scene(format!("tiling {} must be positive", self.tiling)));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(Error::Scene(format!(
                "{} samples per pixel axis outside 1…{MAX_SAMPLES}",
                self.samples
            )));
        }
        if !self.exposure.is_finite() {
            return Err(Error::Scene(format!("exposure {} must be finite", self.exposure)));
        }
        let c = &self.camera;
        if !(c.theta_deg.is_finite() && c.phi_deg.is_finite()) {
            return Err(Error::Scene("camera angles must be finite".into()));
        }
        if !(c.distance.is_finite() && c.distance > 0.0) {
            return Err(Error::Scene(format!("camera distance {} must be positive", c.distance)));
        }
        if !(c.fov_deg > 0.0 && c.fov_deg < 180.0) {
            return Err(Error::Scene(format!("field of view {}° outside (0°, 180°)", c.fov_deg)));
        }
        match self.light {
            Light::Directional { theta_deg, phi_deg, irradiance } => {
                if !(theta_deg.is_finite()
                    && phi_deg.is_finite()
                    && irradiance.is_finite()
                    && irradiance >= 0.0)
                {
                    return Err(Error::Scene("light angles must be finite, irradiance ≥ 0".into()));
                }
            }
            Light::Point { position, intensity } => {
                if !(position.iter().all(|x| x.is_finite())
                    && intensity.is_finite()
                    && intensity >= 0.0)
                {
                    return Err(Error::Scene(
                        "light position must be finite, intensity ≥ 0".into(),
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_frame(h: &Hit) {
        // Orthonormal and right-handed to rounding.
        assert!((h.normal.norm() - 1.0).abs() < 1e-12 && (h.tangent.norm() - 1.0).abs() < 1e-12);
        assert!(h.normal.dot(&h.tangent).abs() < 1e-12);
        assert!((h.tangent.cross(&h.bitangent) - h.normal).norm() < 1e-12);
    }

    #[test]
    fn every_shape_is_hit_from_the_default_camera_through_the_centre() {
        let frame = Camera::default().frame();
        let d = frame.ray(255, 255, 512, 512);
        for shape in Shape::ALL {
            let h = shape.intersect(&frame.eye, &d).unwrap_or_else(|| panic!("{shape} missed"));
            assert_frame(&h);
            assert!(h.normal.dot(&d) < 0.0, "{shape}: front face");
            assert_eq!(shape.name().parse::<Shape>().unwrap(), shape);
        }
    }

    #[test]
    fn sphere_and_plane_closed_forms() {
        // A ray down the −Z axis hits the sphere's north pole at distance 4 − 1.
        let o = Vec3::new(0.3, 0.0, 4.0);
        let h = Shape::Sphere.intersect(&o, &-Vec3::z()).unwrap();
        assert!(
            (h.position.norm() - 1.0).abs() < 1e-12
                && (h.distance - (4.0 - (1.0f64 - 0.09).sqrt())).abs() < 1e-12
        );
        // Equator at φ = 0: t east (+Y), b north (+Z), u = 0, v = ½.
        let h = Shape::Sphere.intersect(&Vec3::new(5.0, 0.0, 0.0), &-Vec3::x()).unwrap();
        assert!((h.tangent - Vec3::y()).norm() < 1e-12 && (h.bitangent - Vec3::z()).norm() < 1e-12);
        assert!(h.uv[0].abs() < 1e-12 && (h.uv[1] - 0.5).abs() < 1e-12);
        let h = Shape::Plane.intersect(&Vec3::new(0.5, -0.5, 2.0), &-Vec3::z()).unwrap();
        assert_eq!(h.uv, [0.75, 0.25]);
        assert!(Shape::Plane.intersect(&Vec3::new(1.5, 0.0, 2.0), &-Vec3::z()).is_none());
    }

    #[test]
    fn cylinder_side_and_caps() {
        let h = Shape::Cylinder.intersect(&Vec3::new(3.0, 0.0, 0.25), &-Vec3::x()).unwrap();
        assert!((h.position.x - 0.5).abs() < 1e-12 && (h.bitangent - Vec3::z()).norm() < 1e-12);
        let top = Shape::Cylinder.intersect(&Vec3::new(0.1, 0.2, 3.0), &-Vec3::z()).unwrap();
        assert!((top.position.z - 1.0).abs() < 1e-12 && (top.normal - Vec3::z()).norm() < 1e-12);
        let bottom = Shape::Cylinder.intersect(&Vec3::new(0.1, 0.2, -3.0), &Vec3::z()).unwrap();
        assert_frame(&bottom);
        assert!((bottom.normal + Vec3::z()).norm() < 1e-12);
        assert!(Shape::Cylinder.intersect(&Vec3::new(0.6, 0.0, 3.0), &-Vec3::z()).is_none());
    }

    #[test]
    fn cloth_hits_lie_on_the_height_field_and_shadow_themselves() {
        let frame = Camera { theta_deg: 60.0, ..Camera::default() }.frame();
        let mut hits = 0;
        for y in (0..64).step_by(3) {
            for x in (0..64).step_by(3) {
                let d = frame.ray(x, y, 64, 64);
                if let Some(h) = Shape::Cloth.intersect(&frame.eye, &d) {
                    hits += 1;
                    let (z, hx, hy) = cloth(h.position.x, h.position.y);
                    // Bisection to 1e-12 in t, slope ≤ 1.33: height error ≲ 1e-11.
                    assert!((h.position.z - z).abs() < 1e-9);
                    assert!((h.normal - Vec3::new(-hx, -hy, 1.0).normalize()).norm() < 1e-12);
                    assert_frame(&h);
                }
            }
        }
        assert!(hits > 100, "{hits}");
        // A trough's floor, lit from a grazing angle across the folds, is in shadow; lit
        // from straight above it is not.
        // At y = 0 the phase is K·x: a trough (h = −A, flat) at K·x = −π/2, the next crest
        // (h = +A) 0.4 further along +X, so light below atan(2A/0.4) ≈ 27° is blocked.
        let x = -PI / 2.0 / CLOTH_K;
        assert!((cloth(x, 0.0).0 + CLOTH_A).abs() < 1e-15);
        let h = Shape::Cloth.intersect(&Vec3::new(x, 0.0, 1.0), &-Vec3::z()).unwrap();
        let grazing = Vec3::new(1.0, 0.0, 0.05).normalize();
        assert!(Shape::Cloth.occluded(&h, &grazing, f64::INFINITY));
        assert!(!Shape::Cloth.occluded(&h, &Vec3::z(), f64::INFINITY));
    }

    #[test]
    fn camera_basis_and_validation() {
        let f = Camera { theta_deg: 0.0, phi_deg: -90.0, ..Camera::default() }.frame();
        // Straight above with φ = −90°: up on the picture is +Y, right is +X.
        assert!((f.up - Vec3::y()).norm() < 1e-12 && (f.right - Vec3::x()).norm() < 1e-12);
        let f = Camera::default().frame();
        assert!(f.up.z > 0.0 && f.right.x > 0.99);
        assert!(Scene::default().validate().is_ok());
        assert!(Scene { tiling: 0.0, ..Scene::default() }.validate().is_err());
        assert!(Scene { size: [0, 3], ..Scene::default() }.validate().is_err());
        let far = Light::Point { position: [0.0, 0.0, 2.0], intensity: 8.0 };
        let (d, e, dist) = far.at(&Vec3::zeros());
        assert!(
            (d - Vec3::z()).norm() < 1e-15 && (e - 2.0).abs() < 1e-15 && (dist - 2.0).abs() < 1e-15
        );
    }
}
