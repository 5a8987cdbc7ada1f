//! Barycentric interpolation between the sampled directions of a [`Sampling`] (docs/formats.md §3).
//!
//! The directions are mapped to the parabolic disk (`(x, y)/(1 + z)`, the hemisphere onto
//! the unit disk). A ring of `n = max(10, count of the lowest ring)` virtual directions at
//! parabolic radius `1/cos(180°/n)` is added; that regular `n`-gon circumscribes the unit
//! circle, so every direction of the upper hemisphere lies inside the triangulated hull.
//! The points are triangulated by Delaunay (spade). A query direction gets the
//! barycentric coordinates of its parabolic point in the triangle containing it.
//!
//! **Virtual vertices.** Their weights are dropped and the remaining weights renormalised
//! to sum to 1, so near the horizon (between the lowest sampled ring and the virtual ring)
//! the value is a convex combination of the sampled directions of that triangle: a
//! constant extrapolation along the direction towards the horizon, never a value made up
//! from nothing. Inside the hull of the sampled directions the weights are exactly the
//! barycentric coordinates, and linear functions of the parabolic coordinates are
//! reproduced exactly.

mod delaunay;

use btf_core::{Direction, Sampling};

use crate::{Error, Result};
use delaunay::{NONE, delaunay, neighbours, orient};

/// Inclinations within this many radians of the lowest one count as the lowest ring
/// (sampling angles read from files carry float rounding; rings are degrees apart).
const RING_TOLERANCE: f64 = 1e-4;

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
        let triangles = delaunay(&points).map_err(|(i, j)| Error::Sampling {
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

#[cfg(test)]
mod tests;
