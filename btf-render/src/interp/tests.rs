//! Tests of the interpolator: Delaunay triangulations of the standard samplings, the
//! virtual ring, refused samplings, and convex weights that reproduce linear functions.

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
            assert!(dist >= r - 1e-9, "point {i} inside the circumcircle of {t:?}: {dist} < {r}");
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
    for s in [Sampling::ubo_dome151(), Sampling::ubo2003_81(), Sampling::regular_hemisphere(3, 8)] {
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
            Direction::from_parabolic(polar(next().sqrt() * 0.99, next() * std::f64::consts::TAU))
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
                assert!((p[0] - c[0]).hypot(p[1] - c[1]) >= r * (1.0 - 1e-8), "point {i} in {t:?}");
            }
        }
    }
    assert_eq!(it.triangles().len(), 2 * (190 + 10) - 2 - 10);
}
