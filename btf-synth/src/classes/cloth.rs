//! Cloth: woven warp (along y) and weft (along x) threads; plain (1, 5, 9), twill (2, 6, 10,
//! 12), satin (3, 7, 11) and basket (4, 8) weaves. Thread-scale relief, twisted plies, and
//! anisotropic highlights along the thread tangents.

use std::f32::consts::{FRAC_PI_2, PI, TAU};

use super::{Member, srgb, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, hash2, unit_k};

#[derive(Debug, Clone, Copy)]
enum Weave {
    Plain,
    /// Twill with repeat `n`, warp over `k` of them.
    Twill(usize, usize),
    /// Five-harness satin, warp-faced.
    Satin,
    Basket,
}

impl Weave {
    fn repeat(self) -> usize {
        match self {
            Weave::Plain => 2,
            Weave::Twill(n, _) => n,
            Weave::Satin => 5,
            Weave::Basket => 4,
        }
    }

    /// Whether warp `i` lies over weft `j`.
    fn warp_up(self, i: i64, j: i64) -> bool {
        match self {
            Weave::Plain => (i + j).rem_euclid(2) == 0,
            Weave::Twill(n, k) => (i + j).rem_euclid(n as i64) < k as i64,
            Weave::Satin => (j - 2 * i).rem_euclid(5) != 0,
            Weave::Basket => (i.div_euclid(2) + j.div_euclid(2)).rem_euclid(2) == 0,
        }
    }
}

const PALETTE: [[u8; 3]; 14] = [
    [40, 60, 120],   // indigo
    [230, 225, 210], // off-white
    [150, 30, 40],   // red
    [40, 90, 60],    // green
    [200, 170, 110], // khaki
    [60, 60, 65],    // charcoal
    [120, 80, 150],  // lilac
    [210, 140, 40],  // mustard
    [30, 30, 40],    // black
    [170, 190, 210], // light blue
    [120, 70, 40],   // brown
    [220, 110, 120], // pink
    [20, 120, 130],  // teal
    [180, 40, 90],   // raspberry
];

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    let cloth = Cloth::new(m);
    m.maps(move |x, y| cloth.point(x, y))
}

/// A woven cloth's parameters.
struct Cloth {
    weave: Weave,
    /// Threads per tile, each way.
    n: i64,
    /// Thread spacing, texels.
    pitch: f32,
    /// Thread width as a fraction of the pitch.
    wf: f32,
    radius: f32,
    undulation: f32,
    /// Ply twist angle (signed) and ply length.
    twist: f32,
    ply: f32,
    /// GGX roughness along and across the thread.
    along: f32,
    across: f32,
    f0: f32,
    wool: bool,
    /// Colour scheme: solid, two-tone (denim-like), or stripes/checks of `band` threads.
    colours: [[f32; 3]; 3],
    scheme: usize,
    band: i64,
    seed: u64,
    period: f32,
}

impl Cloth {
    /// Draws the parameters (in the order the member's generator has always drawn them: the
    /// material depends on it).
    fn new(m: &mut Member) -> Self {
        let weave = match m.index {
            1 | 5 | 9 => Weave::Plain,
            2 | 6 | 10 | 12 => {
                if m.chance(0.5) {
                    Weave::Twill(3, 2)
                } else {
                    Weave::Twill(4, 2)
                }
            }
            3 | 7 | 11 => Weave::Satin,
            _ => Weave::Basket,
        };
        let cells = m.rcells(3.0, 5.5, weave.repeat(), weave.repeat());
        let pitch = m.period / cells as f32;
        let wf = m.range(0.72, 0.93);
        let radius = pitch * wf * 0.5 * m.range(0.5, 0.75);
        let undulation = radius * m.range(0.5, 0.8);
        let twist = m.range(10f32, 30.0).to_radians() * if m.chance(0.5) { 1.0 } else { -1.0 };
        let ply = m.range(1.2, 2.2);
        let satin_like = matches!(weave, Weave::Satin) || m.chance(0.2);
        let (along, across) = if satin_like {
            (m.range(0.08, 0.16), m.range(0.35, 0.5))
        } else {
            (m.range(0.2, 0.32), m.range(0.55, 0.75))
        };
        let f0 = if satin_like { 0.055 } else { 0.04 };
        let wool = !satin_like && m.chance(0.35);
        let pick = |m: &mut Member| {
            let c = m.pick(&PALETTE);
            srgb(c[0], c[1], c[2])
        };
        let colours = [pick(m), pick(m), pick(m)];
        let scheme = m.rng_index(3);
        let band = 2 + m.rng_index(6) as i64;
        let (seed, period) = (m.sub(5), m.period);
        Self {
            weave,
            n: cells as i64,
            pitch,
            wf,
            radius,
            undulation,
            twist,
            ply,
            along,
            across,
            f0,
            wool,
            colours,
            scheme,
            band,
            seed,
            period,
        }
    }

    /// The colour of warp (`warp`) or weft thread `thread`.
    fn colour(&self, warp: bool, thread: i64) -> [f32; 3] {
        let [c1, c2, c3] = self.colours;
        match self.scheme {
            0 => c1,
            1 => {
                if warp {
                    c1
                } else {
                    c2
                }
            }
            _ => {
                if (thread.div_euclid(self.band)).rem_euclid(2) == 0 {
                    if warp { c1 } else { c3 }
                } else {
                    c2
                }
            }
        }
    }

    /// Whether the warp is up at cell `(i, j)`, as ±1.
    fn state(&self, i: i64, j: i64) -> f32 {
        if self.weave.warp_up(i.rem_euclid(self.n), j.rem_euclid(self.n)) { 1.0f32 } else { -1.0 }
    }

    /// The height and the scaled across coordinate `s` of a thread at `across` (a fraction
    /// of the pitch) and `along` (texels), centre-line height `zc`, width factor `slub`;
    /// `None` beside it.
    fn thread(&self, across: f32, along: f32, zc: f32, slub: f32) -> Option<(f32, f32)> {
        let s = (across - 0.5) / (self.wf * 0.5 * slub);
        if s.abs() >= 1.0 {
            return None;
        }
        let prof = (1.0 - s * s).sqrt();
        let plies =
            0.12 * (TAU * (along * self.pitch / self.ply + s * self.twist.signum() * 0.5)).cos();
        Some((self.undulation * zc + self.radius * slub * (prof + plies * prof), s))
    }

    /// The top thread at `(x, y)`: its height, whether it is a warp, its `s` (±1 and beyond:
    /// in a gap), and its cell `(i, j)`.
    fn top(&self, x: f32, y: f32) -> (f32, bool, f32, i64, i64) {
        let (seed, period, n) = (self.seed, self.period, self.n);
        let (u, v) = (x / self.pitch, y / self.pitch);
        let (i, j) = (u.floor() as i64, v.floor() as i64);
        let (fu, fv) = (u - i as f32, v - j as f32);
        // Centre-line height of a thread crossing cells with states s0 → s1, at t ∈ [0, 1].
        let interp = |s0: f32, s1: f32, t: f32| s0 + (s1 - s0) * (0.5 - 0.5 * (PI * t).cos());
        // Warp i: across coordinate fu, along v.
        let warp_zc = if fv < 0.5 {
            interp(self.state(i, j - 1), self.state(i, j), fv + 0.5)
        } else {
            interp(self.state(i, j), self.state(i, j + 1), fv - 0.5)
        };
        let weft_zc = -if fu < 0.5 {
            interp(self.state(i - 1, j), self.state(i, j), fu + 0.5)
        } else {
            interp(self.state(i, j), self.state(i + 1, j), fu - 0.5)
        };
        let slub_w = 1.0 + 0.12 * fbm(seed ^ (i.rem_euclid(n) as u64), 0.0, y, period, 6.0, 2, 0.5);
        let slub_f =
            1.0 + 0.12 * fbm(seed ^ 0xF00 ^ (j.rem_euclid(n) as u64), x, 0.0, period, 6.0, 2, 0.5);
        let wa = self.thread(fu, y, warp_zc, slub_w);
        let we = self.thread(fv, x, weft_zc, slub_f);
        let (z, warp, s) = match (wa, we) {
            (Some((za, sa)), Some((ze, se))) => {
                if za >= ze {
                    (za, true, sa)
                } else {
                    (ze, false, se)
                }
            }
            (Some((za, sa)), None) => (za, true, sa),
            (None, Some((ze, se))) => (ze, false, se),
            (None, None) => (-self.undulation - self.radius * 0.8, true, 1.0),
        };
        (z, warp, s, i, j)
    }

    /// Height and surface at `(x, y)`.
    fn point(&self, x: f32, y: f32) -> (f32, Surface) {
        let (seed, period) = (self.seed, self.period);
        let (z, warp, s, i, j) = self.top(x, y);
        let tid = if warp { i } else { j };
        let id = hash2(seed, tid.rem_euclid(self.n), warp as i64);
        let fuzz = fbm(seed ^ 0xAB, x, y, period, 0.8, 2, 0.5);
        let mut albedo =
            vary(self.colour(warp, tid), 0.9 + 0.2 * unit_k(id, 1) + 0.08 * fuzz, [0.5; 3], 0.0);
        if s.abs() >= 1.0 {
            albedo = vary(albedo, 0.4, albedo, 0.0);
        }
        let tangent = if warp { FRAC_PI_2 } else { 0.0 } + self.twist;
        let sheen = if self.wool {
            [albedo[0].sqrt() * 0.12, albedo[1].sqrt() * 0.12, albedo[2].sqrt() * 0.12]
        } else {
            [0.0; 3]
        };
        (
            z,
            Surface {
                albedo,
                specular: [self.f0; 3],
                roughness: [self.along, self.across],
                tangent,
                coat: [0.0, 0.1],
                sheen,
            },
        )
    }
}
