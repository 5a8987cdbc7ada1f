//! The triangulation under the interpolator: Delaunay triangles of points on the parabolic
//! disk (from spade, whose predicates are exact) and their neighbour table, with the
//! orientation test the point location walks by.

use spade::{DelaunayTriangulation, Point2, Triangulation};

/// No neighbour across an edge (a hull edge).
pub(super) const NONE: u32 = u32::MAX;

/// Two sampled directions closer than this on the parabolic disk are duplicates.
const DUPLICATE_DISTANCE: f64 = 1e-9;

/// Twice the signed area of `(a, b, c)`: positive when counter-clockwise.
#[inline]
pub(super) fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// The Delaunay triangulation of `points` (spade, exact predicates): counter-clockwise
/// triangles in a fixed order, or the indices of two coinciding points. Co-circular points
/// (dome rings are full of them) admit several Delaunay triangulations; any one serves.
pub(super) fn delaunay(points: &[[f64; 2]]) -> std::result::Result<Vec<[u32; 3]>, (usize, usize)> {
    for (i, p) in points.iter().enumerate() {
        for (j, q) in points[..i].iter().enumerate() {
            if (q[0] - p[0]).hypot(q[1] - p[1]) < DUPLICATE_DISTANCE {
                return Err((j, i));
            }
        }
    }
    let mut triangulation: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
    // Vertex handle → point index (insertion never merges: duplicates were refused above).
    let mut index = vec![u32::MAX; points.len()];
    for (i, p) in points.iter().enumerate() {
        // Finite coordinates (directions on the parabolic disk) always insert.
        let handle = triangulation.insert(Point2::new(p[0], p[1])).map_err(|_| (i, i))?;
        index[handle.index()] = i as u32;
    }
    let mut tris: Vec<[u32; 3]> =
        triangulation.inner_faces().map(|f| f.vertices().map(|v| index[v.fix().index()])).collect();
    // A fixed order: each triangle starts at its smallest index, then sorted.
    for t in &mut tris {
        let m = (0..3).min_by_key(|&k| t[k]).expect("three vertices");
        t.rotate_left(m);
    }
    tris.sort_unstable();
    Ok(tris)
}

/// Neighbour table: across the edge opposite vertex `k`.
pub(super) fn neighbours(tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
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
