//! The shapes that carry the BTF: ray intersection with the local frame and texture
//! coordinates at the hit, and shadow rays.

use std::f64::consts::PI;
use std::str::FromStr;

use super::Vec3;
use crate::{Error, Result};

/// Rays closer than this to their origin do not count as hits (self-intersection).
const EPS_T: f64 = 1e-9;

/// Cylinder radius; its height runs from `z = −1` to `z = 1`.
const CYLINDER_RADIUS: f64 = 0.5;

/// World length of one texture tile on the curved shapes (sphere, cylinder): π, so the
/// cylinder's circumference (2π·0.5) holds one tile and the sphere's equator two, seamlessly.
const CURVED_TILE: f64 = PI;

/// The cloth height field `h(x, y) = A sin(K x + B sin(M y))` over `[-1, 1]²`: folds
/// running roughly along `y`, swaying sideways.
pub(super) const CLOTH_A: f64 = 0.1;
pub(super) const CLOTH_K: f64 = 2.5 * PI;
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
            Error::invalid_parameter(
                "shape",
                format!("unknown shape {s:?} (plane, sphere, cylinder or cloth)"),
            )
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
pub(super) fn cloth(x: f64, y: f64) -> (f64, f64, f64) {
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
