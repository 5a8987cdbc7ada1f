//! Wallpaper: printed damask (1, 5, 9), stripes (2, 6, 10), florals (3, 7, 11) and
//! geometric trellis (4, 8, 12) patterns; embossed relief following the print; matte to
//! satin paper, metallic ink on some.

use std::f32::consts::{PI, TAU};

use super::{Member, srgb, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, hash2, lerp3, ridged, smoothstep, unit_k};

const GROUNDS: [[u8; 3]; 8] = [
    [235, 225, 200],
    [200, 215, 200],
    [190, 200, 220],
    [120, 30, 40],
    [30, 50, 60],
    [225, 200, 190],
    [60, 70, 50],
    [210, 210, 205],
];
const INKS: [[u8; 3]; 10] = [
    [150, 120, 60],
    [60, 90, 70],
    [40, 50, 100],
    [170, 60, 60],
    [220, 200, 150],
    [90, 60, 90],
    [30, 30, 30],
    [200, 160, 80],
    [120, 150, 170],
    [230, 230, 225],
];

/// Soft inside test: 1 inside `d < 0`, 0 outside, linear over `w`.
fn inside(d: f32, w: f32) -> f32 {
    smoothstep(w, -w, d)
}

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    let kind = m.index % 4;
    let repeat = m.period / m.rcells(18.0, 44.0, 1, 1) as f32;
    let pick = |m: &mut Member, p: &[[u8; 3]]| {
        let c = m.pick(p);
        srgb(c[0], c[1], c[2])
    };
    let ground = pick(m, &GROUNDS);
    let ink = pick(m, &INKS);
    let ink2 = pick(m, &INKS);
    let emboss = m.range(0.3, 1.4);
    let vinyl = if m.chance(0.3) { m.range(0.15, 0.4) } else { 0.0 };
    let finish = m.range(0.3, 0.8);
    let metallic = m.chance(0.3);
    let metal_f0 = if m.chance(0.5) { [0.7, 0.55, 0.3] } else { [0.6, 0.6, 0.62] };
    let stripes: Vec<(f32, f32)> =
        (0..3).map(|_| (m.range(0.0, 1.0), m.range(0.03, 0.18))).collect();
    let (seed, period) = (m.sub(12), m.period);
    let ew = 0.5 / repeat;
    m.maps(move |x, y| {
        let (cu, cv) = (x / repeat, y / repeat);
        let (ci, cj) = (cu.floor(), cv.floor());
        let (a, b) = (cu - ci - 0.5, cv - cj - 0.5);
        let (r, th) = ((a * a + b * b).sqrt(), b.atan2(a));
        // (ink 1 coverage, ink 2 coverage)
        let (m1, m2) = match kind {
            1 => {
                let petals = inside(r - 0.27 * (0.6 + 0.4 * (3.0 * th).cos().abs()), ew);
                let ring = inside((r - 0.37).abs() - 0.025, ew);
                let (a2, b2) = (a.abs() - 0.5, b.abs() - 0.5);
                let corner = inside(a2.abs() + b2.abs() - 0.14, ew);
                let scroll =
                    inside(((TAU * 2.0 * a).sin() * 0.06 + b.abs() - 0.45).abs() - 0.015, ew)
                        * (1.0 - corner);
                ((petals + ring + corner + scroll).min(1.0), inside(r - 0.06, ew))
            }
            2 => {
                let mut s1: f32 = 0.0;
                for (k, &(c, w)) in stripes.iter().enumerate() {
                    let d = ((cu - ci) - c).abs();
                    let d = d.min(1.0 - d);
                    if k == 2 {
                        continue;
                    }
                    s1 = s1.max(inside(d - w * 0.5, ew));
                }
                let (c, w) = stripes[2];
                let d = ((cu - ci) - c).abs();
                let pin = inside(d.min(1.0 - d) - w * 0.15, ew);
                (s1, pin * (1.0 - s1))
            }
            3 => {
                // Half-drop rosettes with two leaves, rotated per cell.
                let drop = if (ci as i64).rem_euclid(2) == 1 { 0.5 } else { 0.0 };
                let bj = (cv + drop).floor();
                let b = cv + drop - bj - 0.5;
                let (r, th) = ((a * a + b * b).sqrt(), b.atan2(a));
                let id = hash2(
                    seed,
                    (ci as i64).rem_euclid((period / repeat) as i64),
                    (bj as i64).rem_euclid((period / repeat) as i64),
                );
                let rot = TAU * unit_k(id, 1);
                let petal = inside(
                    r - 0.2 * (0.35 + 0.65 * (0.5 + 0.5 * (5.0 * (th - rot)).cos()).sqrt()),
                    ew,
                );
                let leaf = |ang: f32| {
                    let (s, c) = ang.sin_cos();
                    let (u, v) = (a * c + b * s - 0.3, -a * s + b * c);
                    inside((u / 0.13).powi(2) + (v / 0.05).powi(2) - 1.0, ew * 8.0)
                };
                let leaves = leaf(rot + 0.6).max(leaf(rot + PI + 0.9));
                (petal * (1.0 - inside(r - 0.05, ew)), (leaves + inside(r - 0.05, ew)).min(1.0))
            }
            _ => {
                let d = (a.abs() + b.abs() - 0.5).abs();
                let trellis = inside(d - 0.04, ew);
                let (a2, b2) = (a.abs() - 0.5, b.abs() - 0.5);
                let knot = inside((a2 * a2 + b2 * b2).sqrt() - 0.09, ew);
                let centre = inside(r - 0.12, ew) * (1.0 - inside(r - 0.06, ew));
                ((trellis + centre).min(1.0) * (1.0 - knot), knot)
            }
        };
        let paper = fbm(seed ^ 1, x, y, period, 0.8, 2, 0.5);
        let blown =
            if vinyl > 0.0 { vinyl * ridged(seed ^ 2, x, y, period, 2.5, 2, 0.5) } else { 0.0 };
        let z = emboss * (m1 + 0.7 * m2) + 0.06 * paper + blown * (1.0 - m1);
        let albedo = lerp3(lerp3(vary(ground, 1.0 + 0.05 * paper, ground, 0.0), ink, m1), ink2, m2);
        let rough = lerp3([finish; 3], [finish * 0.6; 3], m1)[0];
        let (specular, albedo, rough) = if metallic && m1 > 0.0 {
            let s = lerp3([0.03; 3], metal_f0, m1);
            (
                s,
                lerp3(albedo, [albedo[0] * 0.2, albedo[1] * 0.2, albedo[2] * 0.2], m1),
                rough.min(0.3 + 0.5 * (1.0 - m1)),
            )
        } else {
            ([0.035; 3], albedo, rough)
        };
        (z, Surface { albedo, specular, roughness: [rough, rough], ..Surface::default() })
    })
}
