//! The ill-conditioned ABRDF case the guard tests share: two measured pairs (rows 0 and 1)
//! where the two basis vectors nearly coincide, so `(MU)⁻¹` amplifies by about 2/δ.

use btf_core::Sampling;
use ndarray::{Array2, ShapeBuilder};

/// Rows 0 and 1 of the two basis vectors, before orthonormalisation, are (1, 1) and
/// (1, 1 + δ): measured there, the vectors are almost the same.
pub const DELTA: f64 = 1e-3;

/// 4 directions, n = 16 pairs.
pub fn sampling() -> Sampling {
    Sampling::regular_hemisphere(1, 3)
}

/// A 16×2 orthonormal basis (Gram–Schmidt in f64 of fixed columns, stored f32).
pub fn basis() -> Array2<f32> {
    let n = 16;
    let a: Vec<f64> = (0..n).map(|r| if r < 2 { 1.0 } else { 0.3 + 0.05 * r as f64 }).collect();
    let b: Vec<f64> = (0..n)
        .map(|r| match r {
            0 => 1.0,
            1 => 1.0 + DELTA,
            _ => 0.9 - 0.04 * r as f64,
        })
        .collect();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let q1: Vec<f64> = a.iter().map(|x| x / norm(&a)).collect();
    let dot: f64 = q1.iter().zip(&b).map(|(x, y)| x * y).sum();
    let r: Vec<f64> = b.iter().zip(&q1).map(|(y, x)| y - dot * x).collect();
    let q2: Vec<f64> = r.iter().map(|x| x / norm(&r)).collect();
    Array2::from_shape_fn((n, 2).f(), |(i, j)| if j == 0 { q1[i] as f32 } else { q2[i] as f32 })
}
