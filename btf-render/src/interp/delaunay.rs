//! The triangulation under the interpolator: Delaunay triangles of points on the parabolic
//! disk (Bowyer–Watson) and their neighbour table, with the orientation predicates.

/// No neighbour across an edge (a hull edge).
pub(super) const NONE: u32 = u32::MAX;

/// Two sampled directions closer than this on the parabolic disk are duplicates.
const DUPLICATE_DISTANCE: f64 = 1e-9;

/// Twice the signed area of `(a, b, c)`: positive when counter-clockwise.
#[inline]
pub(super) fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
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

/// Bowyer–Watson on `points`; returns counter-clockwise triangles over the points only
/// (the super-triangle removed), or the indices of two coinciding points.
pub(super) fn bowyer_watson(
    points: &[[f64; 2]],
) -> std::result::Result<Vec<[u32; 3]>, (usize, usize)> {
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
