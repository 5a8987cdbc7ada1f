//! Barycentric interpolation between the sampled directions of a [`Sampling`] (docs/formats.md §3).
//!
//! The directions are mapped to the parabolic disk (`(x, y)/(1 + z)`, the hemisphere onto
//! the unit disk). A ring of `n = max(10, count of the lowest ring)` virtual directions at
//! parabolic radius `1/cos(180°/n)` is added; that regular `n`-gon circumscribes the unit
//! circle, so every direction of the upper hemisphere lies inside the triangulated hull.
//! The points are triangulated with Bowyer–Watson (Delaunay). A query direction gets the
//! barycentric coordinates of its parabolic point in the triangle containing it.
//!
//! **Virtual vertices.** Their weights are dropped and the remaining weights renormalised
//! to sum to 1, so near the horizon (between the lowest sampled ring and the virtual ring)
//! the value is a convex combination of the sampled directions of that triangle: a
//! constant extrapolation along the direction towards the horizon, never a value made up
//! from nothing. Inside the hull of the sampled directions the weights are exactly the
//! barycentric coordinates, and linear functions of the parabolic coordinates are
//! reproduced exactly.

use btf_core::{Direction, Sampling};

use crate::{Error, Result};

/// No neighbour across an edge (a hull edge).
const NONE: u32 = u32::MAX;

/// Inclinations within this many radians of the lowest one count as the lowest ring
/// (sampling angles read from files carry float rounding; rings are degrees apart).
const RING_TOLERANCE: f64 = 1e-4;

/// Two sampled directions closer than this on the parabolic disk are duplicates.
const DUPLICATE_DISTANCE: f64 = 1e-9;

/// Cells per side of the point-location grid (start triangles for the walk).
const GRID: usize = 16;

/// Interpolation weights of one query direction: up to three sampling indices with weights
/// that are non-negative and sum to 1 (virtual vertices already dropped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Sampling indices; entries past [`Weights::len`] are 0.
    pub indices: [usize; 3],
    /// Weights; entries past [`Weights::len`] are 0.
    pub weights: [f64; 3],
    len: usize,
}

impl Weights {
    /// Number of directions with a weight (1 to 3).
    #[allow(clippy::len_without_is_empty)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// `(index, weight)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.indices[..self.len].iter().copied().zip(self.weights[..self.len].iter().copied())
    }

    /// The weight given to sampling index `i` (0 if it is not among the three).
    pub fn weight_of(&self, i: usize) -> f64 {
        self.iter().filter(|&(j, _)| j == i).map(|(_, w)| w).sum()
    }
}

/// A Delaunay triangulation of a sampling's parabolic coordinates plus the virtual ring,
/// with point location, giving barycentric [`Weights`] for any direction.
///
/// Vertices `0..sampling.len()` are the sampled directions in order; the virtual ring
/// follows. Triangles are counter-clockwise.
#[derive(Debug, Clone)]
pub struct DirectionInterpolator {
    points: Vec<[f64; 2]>,
    real: usize,
    virtual_radius: f64,
    triangles: Vec<[u32; 3]>,
    /// `neighbours[t][k]`: the triangle across the edge opposite vertex `k` of `t`.
    neighbours: Vec<[u32; 3]>,
    /// A start triangle per grid cell over `[-R, R]²`.
    grid_start: Vec<u32>,
}

/// Twice the signed area of `(a, b, c)`: positive when counter-clockwise.
#[inline]
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Positive when `d` lies strictly inside the circumcircle of the counter-clockwise
/// triangle `(a, b, c)`, with the magnitude scale of the determinant for a tolerance.
fn incircle(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> (f64, f64) {
    let (adx, ady) = (a[0] - d[0], a[1] - d[1]);
    let (bdx, bdy) = (b[0] - d[0], b[1] - d[1]);
    let (cdx, cdy) = (c[0] - d[0], c[1] - d[1]);
    let (al, bl, cl) = (adx * adx + ady * ady, bdx * bdx + bdy * bdy, cdx * cdx + cdy * cdy);
    let det =
        al * (bdx * cdy - bdy * cdx) + bl * (cdx * ady - cdy * adx) + cl * (adx * bdy - ady * bdx);
    let scale = al * (bdx * cdy).abs().max((bdy * cdx).abs())
        + bl * (cdx * ady).abs().max((cdy * adx).abs())
        + cl * (adx * bdy).abs().max((ady * bdx).abs());
    (det, scale)
}

impl DirectionInterpolator {
    /// Triangulates `sampling` (directions must lie on the upper hemisphere, `z ≥ 0`, and be
    /// distinct).
    pub fn new(sampling: &Sampling) -> Result<Self> {
        let dirs = sampling.directions();
        if dirs.is_empty() {
            return Err(Error::Sampling {
                name: sampling.name().to_string(),
                what: "no directions".into(),
            });
        }
        let mut points = Vec::with_capacity(dirs.len() + 16);
        for (i, d) in dirs.iter().enumerate() {
            let z = d.vector()[2];
            if z.is_nan() || z < -1e-12 {
                return Err(Error::Sampling {
                    name: sampling.name().to_string(),
                    what: format!(
                        "direction {i} at θ = {:.3}° lies below the horizon",
                        d.degrees()[0]
                    ),
                });
            }
            points.push(d.to_parabolic());
        }
        let real = points.len();
        let n = Self::virtual_count(sampling);
        let virtual_radius = 1.0 / (std::f64::consts::PI / n as f64).cos();
        for k in 0..n {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            points.push([virtual_radius * phi.cos(), virtual_radius * phi.sin()]);
        }
        let triangles = bowyer_watson(&points).map_err(|(i, j)| Error::Sampling {
            name: sampling.name().to_string(),
            what: format!("directions {i} and {j} coincide"),
        })?;
        let neighbours = neighbours(&triangles);
        let mut interp = DirectionInterpolator {
            points,
            real,
            virtual_radius,
            triangles,
            neighbours,
            grid_start: Vec::new(),
        };
        interp.grid_start = interp.build_grid();
        log::debug!(
            "triangulated sampling {} ({} directions + {n} virtual) into {} triangles",
            sampling.name(),
            real,
            interp.triangles.len()
        );
        Ok(interp)
    }

    /// Size of the virtual ring for `sampling`: `max(10, count of the lowest ring)`, the
    /// lowest ring being the directions within 1e-4 rad of the largest inclination.
    pub fn virtual_count(sampling: &Sampling) -> usize {
        let max_theta = sampling.directions().iter().map(|d| d.theta()).fold(0.0, f64::max);
        let lowest = sampling
            .directions()
            .iter()
            .filter(|d| d.theta() >= max_theta - RING_TOLERANCE)
            .count();
        lowest.max(10)
    }

    /// Number of sampled (real) directions.
    pub fn real_count(&self) -> usize {
        self.real
    }

    /// Parabolic radius of the virtual ring, `1/cos(180°/n)`.
    pub fn virtual_radius(&self) -> f64 {
        self.virtual_radius
    }

    /// All vertices on the parabolic disk: the sampled directions, then the virtual ring.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The triangles (counter-clockwise vertex indices into [`DirectionInterpolator::points`]).
    pub fn triangles(&self) -> impl ExactSizeIterator<Item = [usize; 3]> + '_ {
        self.triangles.iter().map(|t| t.map(|v| v as usize))
    }

    fn build_grid(&self) -> Vec<u32> {
        let r = self.virtual_radius;
        let cell = 2.0 * r / GRID as f64;
        let mut start = Vec::with_capacity(GRID * GRID);
        // Walk from cell to cell: each cell centre's triangle (or, for the corner cells
        // outside the hull, the hull triangle where the walk stops) starts the next walk.
        let mut t = 0;
        for gy in 0..GRID {
            for gx in 0..GRID {
                let p = [-r + (gx as f64 + 0.5) * cell, -r + (gy as f64 + 0.5) * cell];
                t = self.walk(t, p);
                start.push(t as u32);
            }
        }
        start
    }

    /// Visibility walk from triangle `t` towards `p`: cross the first edge that has `p` on
    /// its outer side. It terminates on a Delaunay triangulation; the step cap only guards
    /// against NaN input. Stops at a hull edge for points outside the hull.
    fn walk(&self, mut t: usize, p: [f64; 2]) -> usize {
        let mut steps = 0;
        'walk: loop {
            let tri = self.triangles[t];
            for k in 0..3 {
                let a = self.points[tri[(k + 1) % 3] as usize];
                let b = self.points[tri[(k + 2) % 3] as usize];
                if orient(a, b, p) < 0.0 {
                    let next = self.neighbours[t][k];
                    if next != NONE && steps < 4 * self.triangles.len() {
                        t = next as usize;
                        steps += 1;
                        continue 'walk;
                    }
                }
            }
            return t;
        }
    }

    /// The triangle containing the parabolic point `p` and the barycentric coordinates of
    /// `p` in it, virtual vertices included (in the order of the triangle's vertices).
    /// Points outside the hull get the nearest hull triangle with clamped coordinates.
    pub fn locate(&self, p: [f64; 2]) -> (usize, [f64; 3]) {
        let r = self.virtual_radius;
        let cell = 2.0 * r / GRID as f64;
        let gx = (((p[0] + r) / cell).floor().max(0.0) as usize).min(GRID - 1);
        let gy = (((p[1] + r) / cell).floor().max(0.0) as usize).min(GRID - 1);
        let t = self.walk(self.grid_start[gy * GRID + gx] as usize, p);
        (t, self.barycentric(t, p))
    }

    /// Barycentric coordinates of `p` in triangle `t`, negative ones clamped to 0 (they are
    /// rounding-sized inside the hull) and renormalised.
    fn barycentric(&self, t: usize, p: [f64; 2]) -> [f64; 3] {
        let [a, b, c] = self.triangles[t].map(|v| self.points[v as usize]);
        let area = orient(a, b, c);
        let mut w = [orient(b, c, p) / area, orient(c, a, p) / area, orient(a, b, p) / area];
        if w.iter().any(|x| *x < 0.0 || !x.is_finite()) {
            for x in &mut w {
                *x = if x.is_finite() { x.max(0.0) } else { 0.0 };
            }
            let s: f64 = w.iter().sum();
            if s > 0.0 {
                w.iter_mut().for_each(|x| *x /= s);
            } else {
                w = [1.0 / 3.0; 3];
            }
        }
        w
    }

    /// Weights of a point on the parabolic disk (virtual vertices dropped, renormalised).
    pub fn weights_parabolic(&self, p: [f64; 2]) -> Weights {
        let (t, bary) = self.locate(p);
        let tri = self.triangles[t];
        let mut out = Weights { indices: [0; 3], weights: [0.0; 3], len: 0 };
        let mut sum = 0.0;
        for k in 0..3 {
            let v = tri[k] as usize;
            if v < self.real && bary[k] > 0.0 {
                out.indices[out.len] = v;
                out.weights[out.len] = bary[k];
                out.len += 1;
                sum += bary[k];
            }
        }
        if out.len == 0 {
            // Only virtual weight (not possible for points in the unit disk, whose triangle
            // has a sampled vertex with positive weight, but cheap to make total):
            // the sampled vertex of the triangle, else the nearest sampled direction.
            let v = tri
                .iter()
                .map(|&v| v as usize)
                .find(|&v| v < self.real)
                .unwrap_or_else(|| self.nearest_real(p));
            out.indices[0] = v;
            out.weights[0] = 1.0;
            out.len = 1;
        } else {
            for w in &mut out.weights[..out.len] {
                *w /= sum;
            }
        }
        out
    }

    fn nearest_real(&self, p: [f64; 2]) -> usize {
        (0..self.real)
            .min_by(|&a, &b| {
                let da = (self.points[a][0] - p[0]).hypot(self.points[a][1] - p[1]);
                let db = (self.points[b][0] - p[0]).hypot(self.points[b][1] - p[1]);
                da.total_cmp(&db)
            })
            .expect("at least one sampled direction")
    }

    /// Weights of a direction of the upper hemisphere (directions below it are mapped to
    /// the parabolic disk all the same; callers render them black before asking).
    pub fn weights(&self, d: &Direction) -> Weights {
        self.weights_parabolic(d.to_parabolic())
    }
}

/// Bowyer–Watson on `points`; returns counter-clockwise triangles over the points only
/// (the super-triangle removed), or the indices of two coinciding points.
fn bowyer_watson(points: &[[f64; 2]]) -> std::result::Result<Vec<[u32; 3]>, (usize, usize)> {
    let n = points.len();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    // Far enough that the super-vertices' circumcircles bulge across a hull edge by only
    // ~edge²/(4·D) ≈ 1e-4·edge², far below the hull's corner sagitta (0.07 for n = 24).
    let d = 100.0 * extent;
    let mut all = points.to_vec();
    all.push([centre[0] - 2.0 * d, centre[1] - d]);
    all.push([centre[0] + 2.0 * d, centre[1] - d]);
    all.push([centre[0], centre[1] + 2.0 * d]);
    let mut tris: Vec<[u32; 3]> = vec![[n as u32, n as u32 + 1, n as u32 + 2]];
    let mut bad = Vec::new();
    let mut edges: Vec<[u32; 2]> = Vec::new();
    for (i, &p) in points.iter().enumerate() {
        for (j, q) in points[..i].iter().enumerate() {
            if (q[0] - p[0]).hypot(q[1] - p[1]) < DUPLICATE_DISTANCE {
                return Err((j, i));
            }
        }
        bad.clear();
        let mut containing = None;
        for (t, tri) in tris.iter().enumerate() {
            let [a, b, c] = tri.map(|v| all[v as usize]);
            let (det, scale) = incircle(a, b, c, p);
            // Strictly inside beyond rounding (≈ 8 ε of the terms); co-circular points
            // (dome rings are full of them) count as outside, any Delaunay choice is fine.
            if det > 1e-13 * scale {
                bad.push(t);
            }
            if containing.is_none()
                && orient(a, b, p) >= 0.0
                && orient(b, c, p) >= 0.0
                && orient(c, a, p) >= 0.0
            {
                containing = Some(t);
            }
        }
        if let Some(t) = containing
            && !bad.contains(&t)
        {
            bad.push(t);
        }
        // The cavity's boundary: edges of bad triangles not shared by two bad triangles.
        edges.clear();
        for &t in &bad {
            let tri = tris[t];
            for k in 0..3 {
                let e = [tri[k], tri[(k + 1) % 3]];
                if let Some(pos) = edges.iter().position(|f| f[0] == e[1] && f[1] == e[0]) {
                    edges.swap_remove(pos);
                } else {
                    edges.push(e);
                }
            }
        }
        bad.sort_unstable();
        for &t in bad.iter().rev() {
            tris.swap_remove(t);
        }
        for e in &edges {
            // The cavity is star-shaped around p, so (e0, e1, p) is counter-clockwise.
            tris.push([e[0], e[1], i as u32]);
        }
    }
    tris.retain(|t| t.iter().all(|&v| (v as usize) < n));
    // A fixed order (the insertion order above is deterministic too; sorting makes the
    // triangle list independent of swap_remove details).
    for t in &mut tris {
        let m = (0..3).min_by_key(|&k| t[k]).expect("three vertices");
        t.rotate_left(m);
    }
    tris.sort_unstable();
    Ok(tris)
}

/// Neighbour table: across the edge opposite vertex `k`.
fn neighbours(tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut map = std::collections::HashMap::with_capacity(3 * tris.len());
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            map.insert((tri[(k + 1) % 3], tri[(k + 2) % 3]), (t, k));
        }
    }
    let mut out = vec![[NONE; 3]; tris.len()];
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            if let Some(&(u, _)) = map.get(&(tri[(k + 2) % 3], tri[(k + 1) % 3])) {
                out[t][k] = u as u32;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn circumcircle(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> ([f64; 2], f64) {
        let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
        let (a2, b2, c2) =
            (a[0] * a[0] + a[1] * a[1], b[0] * b[0] + b[1] * b[1], c[0] * c[0] + c[1] * c[1]);
        let ux = (a2 * (b[1] - c[1]) + b2 * (c[1] - a[1]) + c2 * (a[1] - b[1])) / d;
        let uy = (a2 * (c[0] - b[0]) + b2 * (a[0] - c[0]) + c2 * (b[0] - a[0])) / d;
        ([ux, uy], (a[0] - ux).hypot(a[1] - uy))
    }

    #[test]
    fn dome151_triangulation_is_delaunay_and_covers_the_hull() {
        let dome = Sampling::ubo_dome151();
        let it = DirectionInterpolator::new(&dome).unwrap();
        assert_eq!(DirectionInterpolator::virtual_count(&dome), 24, "the 75° ring holds 24");
        let pts = it.points();
        assert_eq!(pts.len(), 151 + 24);
        // Empty circumcircles. Points are ≥ 0.03 apart with coordinates ≤ 1.01, so the
        // circumcentre is computed to ~1e-14; co-circular points (the rings) sit on the
        // circle to that accuracy and must not be counted as inside: margin 1e-9.
        for t in it.triangles() {
            let (c, r) = circumcircle(pts[t[0]], pts[t[1]], pts[t[2]]);
            for (i, p) in pts.iter().enumerate() {
                if t.contains(&i) {
                    continue;
                }
                let dist = (p[0] - c[0]).hypot(p[1] - c[1]);
                assert!(
                    dist >= r - 1e-9,
                    "point {i} inside the circumcircle of {t:?}: {dist} < {r}"
                );
            }
        }
        // Euler: a triangulation of N points with h on the hull has 2N − 2 − h triangles;
        // the hull is the virtual 24-gon.
        assert_eq!(it.triangles().len(), 2 * 175 - 2 - 24);
        // The triangles tile the hull: their areas sum to the 24-gon's, (n/2)·R²·sin(2π/n).
        let area: f64 = it.triangles().map(|t| orient(pts[t[0]], pts[t[1]], pts[t[2]]) / 2.0).sum();
        let r = it.virtual_radius();
        let polygon = 12.0 * r * r * (2.0 * std::f64::consts::PI / 24.0).sin();
        assert!((area - polygon).abs() < 1e-12, "{area} vs {polygon}");
        assert!(
            it.triangles().all(|t| orient(pts[t[0]], pts[t[1]], pts[t[2]]) > 0.0),
            "all counter-clockwise"
        );
    }

    /// Empty circumcircles (to `margin`) and exact tiling of the virtual polygon.
    fn assert_delaunay(it: &DirectionInterpolator, margin: f64) {
        let pts = it.points();
        for t in it.triangles() {
            let (c, r) = circumcircle(pts[t[0]], pts[t[1]], pts[t[2]]);
            for (i, p) in pts.iter().enumerate() {
                if !t.contains(&i) {
                    let dist = (p[0] - c[0]).hypot(p[1] - c[1]);
                    assert!(dist >= r - margin, "point {i} inside the circumcircle of {t:?}");
                }
            }
        }
        let n = pts.len() - it.real_count();
        let area: f64 = it.triangles().map(|t| orient(pts[t[0]], pts[t[1]], pts[t[2]]) / 2.0).sum();
        let r = it.virtual_radius();
        let polygon = n as f64 / 2.0 * r * r * (2.0 * std::f64::consts::PI / n as f64).sin();
        assert!((area - polygon).abs() < 1e-11, "{area} vs {polygon}");
        assert_eq!(it.triangles().len(), 2 * pts.len() - 2 - n);
    }

    #[test]
    fn ring_samplings_of_every_shape_triangulate() {
        // Rings are full of co-circular points (and of isosceles trapezoids between rings of
        // equal count); every regular hemisphere up to 8 rings × 48 must still tile the hull.
        for rings in 1..=8 {
            for outer in [3, 6, 7, 12, 24, 48] {
                let s = Sampling::regular_hemisphere(rings, outer);
                let it = DirectionInterpolator::new(&s).unwrap();
                assert_delaunay(&it, 1e-9);
            }
        }
        assert_delaunay(&DirectionInterpolator::new(&Sampling::ubo2003_81()).unwrap(), 1e-9);
    }

    #[test]
    fn small_samplings_get_at_least_ten_virtual_directions() {
        let hemi = Sampling::regular_hemisphere(2, 6);
        assert_eq!(DirectionInterpolator::virtual_count(&hemi), 10);
        let one = Sampling::new("one", vec![Direction::NORMAL]);
        let it = DirectionInterpolator::new(&one).unwrap();
        assert_eq!(it.triangles().len(), 10);
        let w = it.weights(&Direction::from_degrees(80.0, 33.0));
        assert_eq!((w.len(), w.indices[0], w.weights[0]), (1, 0, 1.0));
    }

    #[test]
    fn bad_samplings_are_refused() {
        let dup = Sampling::new(
            "dup",
            vec![Direction::NORMAL, Direction::from_degrees(30.0, 0.0), Direction::NORMAL],
        );
        assert!(
            matches!(DirectionInterpolator::new(&dup), Err(Error::Sampling { what, .. }) if what.contains("0 and 2"))
        );
        let below = Sampling::new("below", vec![Direction::from_degrees(100.0, 0.0)]);
        assert!(DirectionInterpolator::new(&below).is_err());
        assert!(DirectionInterpolator::new(&Sampling::new("empty", vec![])).is_err());
    }

    #[test]
    fn sampled_directions_get_weight_one_on_themselves() {
        for s in
            [Sampling::ubo_dome151(), Sampling::ubo2003_81(), Sampling::regular_hemisphere(3, 8)]
        {
            let it = DirectionInterpolator::new(&s).unwrap();
            for (i, d) in s.directions().iter().enumerate() {
                let w = it.weights(d);
                // A vertex's barycentric coordinate is 1 up to rounding of orient() (~ε).
                assert!((w.weight_of(i) - 1.0).abs() < 1e-12, "{} dir {i}: {w:?}", s.name());
            }
        }
    }

    /// The parabolic point at (r, angle) for strategies.
    fn polar(r: f64, a: f64) -> [f64; 2] {
        [r * a.cos(), r * a.sin()]
    }

    proptest! {
        #[test]
        fn weights_are_convex_and_linear_in_the_hull(r in 0.0f64..1.0, a in -3.2f64..3.2, c0 in -2.0f64..2.0,
                                                     c1 in -2.0f64..2.0, c2 in -2.0f64..2.0) {
            let dome = Sampling::ubo_dome151();
            let it = DirectionInterpolator::new(&dome).unwrap();
            let p = polar(r, a);
            let w = it.weights_parabolic(p);
            let sum: f64 = w.iter().map(|(_, x)| x).sum();
            prop_assert!((sum - 1.0).abs() < 1e-14);
            prop_assert!(w.iter().all(|(_, x)| x >= 0.0));
            // Raw barycentric coordinates (virtual vertices included) reproduce any linear
            // function of the parabolic coordinates everywhere inside the hull.
            let f = |q: [f64; 2]| c0 + c1 * q[0] + c2 * q[1];
            let (t, bary) = it.locate(p);
            let tri: Vec<usize> = it.triangles().nth(t).unwrap().to_vec();
            let raw: f64 = (0..3).map(|k| bary[k] * f(it.points()[tri[k]])).sum();
            // Terms ≤ ~6 in size, a handful of roundings: 1e-13.
            prop_assert!((raw - f(p)).abs() < 1e-13, "{raw} vs {}", f(p));
            // Where the triangle has only sampled vertices, the dropped-virtual weights are
            // the same barycentric coordinates, so the linear function is still exact.
            if tri.iter().all(|&v| v < it.real_count()) {
                let val: f64 = w.iter().map(|(i, x)| x * f(it.points()[i])).sum();
                prop_assert!((val - f(p)).abs() < 1e-13);
            }
        }

        #[test]
        fn walk_agrees_with_brute_force(r in 0.0f64..1.0, a in -3.2f64..3.2) {
            let s = Sampling::ubo2003_81();
            let it = DirectionInterpolator::new(&s).unwrap();
            let p = polar(r, a);
            let (t, _) = it.locate(p);
            // Inside (allowing rounding-sized negative orientation on an edge).
            let tri: Vec<[f64; 2]> = it.triangles().nth(t).unwrap().iter().map(|&v| it.points()[v]).collect();
            for k in 0..3 {
                prop_assert!(orient(tri[k], tri[(k + 1) % 3], p) >= -1e-15);
            }
        }
    }

    #[test]
    fn dense_random_sampling_is_delaunay() {
        // 190 pseudo-random directions (a fixed LCG, no co-circularity by construction).
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let dirs: Vec<Direction> = (0..190)
            .map(|_| {
                Direction::from_parabolic(polar(
                    next().sqrt() * 0.99,
                    next() * std::f64::consts::TAU,
                ))
            })
            .collect();
        let it = DirectionInterpolator::new(&Sampling::new("random", dirs)).unwrap();
        let pts = it.points();
        for t in it.triangles() {
            let (c, r) = circumcircle(pts[t[0]], pts[t[1]], pts[t[2]]);
            for (i, p) in pts.iter().enumerate() {
                if !t.contains(&i) {
                    // Random points: nearly degenerate triangles may have large circumcircles,
                    // whose centre carries a relative error ~1e-12; margin 1e-8·r.
                    assert!(
                        (p[0] - c[0]).hypot(p[1] - c[1]) >= r * (1.0 - 1e-8),
                        "point {i} in {t:?}"
                    );
                }
            }
        }
        assert_eq!(it.triangles().len(), 2 * (190 + 10) - 2 - 10);
    }
}
