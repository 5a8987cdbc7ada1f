//! Seeded test matrices with a prescribed spectrum.

use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, s};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// An `n×m` standard Gaussian matrix, column-major.
pub fn gaussian(n: usize, m: usize, seed: u64) -> Array2<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Array2::from_shape_simple_fn((n, m).f(), || rng.sample(StandardNormal))
}

/// `Q₁ diag(σ) Q₂ᵀ + noise·G` with random orthonormal `Q₁` (n×r), `Q₂` (m×r), built in f64
/// and rounded to f32.
pub fn spectrum_matrix(n: usize, m: usize, sigma: &[f64], noise: f64, seed: u64) -> Array2<f32> {
    let r = sigma.len().min(n).min(m);
    let sigma = &sigma[..r];
    let q1 = btf_linalg::orthonormalize(gaussian(n, r, seed).view());
    let q2 = btf_linalg::orthonormalize(gaussian(m, r, seed ^ 0x5151).view());
    let mut q1s = q1.clone();
    for (mut c, &s) in q1s.columns_mut().into_iter().zip(sigma) {
        c *= s;
    }
    let mut d = btf_linalg::matmul(q1s.view(), q2.t());
    if noise > 0.0 {
        d = d + gaussian(n, m, seed ^ 0xABCD) * noise;
    }
    d.mapv(|x| x as f32)
}

/// Exact SVD in f64 of an f32 matrix: (U, σ).
pub fn exact(d: ArrayView2<'_, f32>) -> (Array2<f64>, Array1<f64>) {
    let svd = btf_linalg::thin_svd(d.mapv(f64::from).view()).unwrap();
    (svd.u, svd.s)
}

/// Eckart–Young optimum: the relative error of the best rank-k approximation.
pub fn optimal_error(sigma: &Array1<f64>, k: usize) -> f64 {
    let total: f64 = sigma.iter().map(|s| s * s).sum();
    let tail: f64 = sigma.iter().skip(k).map(|s| s * s).sum();
    (tail / total).sqrt()
}

/// Relative projection error of `d` on the basis `u`, in f64.
pub fn projection_error(u: ArrayView2<'_, f32>, d: ArrayView2<'_, f32>) -> f64 {
    let u = u.mapv(f64::from);
    let d = d.mapv(f64::from);
    let c = btf_linalg::matmul(u.t(), d.view());
    let r = &d - &btf_linalg::matmul(u.view(), c.view());
    (r.iter().map(|x| x * x).sum::<f64>() / d.iter().map(|x| x * x).sum::<f64>()).sqrt()
}

/// `max |UᵀU − I|` in f64.
pub fn orthonormality_error(u: ArrayView2<'_, f32>) -> f64 {
    let u = u.mapv(f64::from);
    let g = btf_linalg::matmul(u.t(), u.view());
    g.indexed_iter()
        .map(|((i, j), v)| (v - if i == j { 1.0 } else { 0.0 }).abs())
        .fold(0.0, f64::max)
}

/// Columns `lo..hi` as a column-major copy.
pub fn cols(d: ArrayView2<'_, f32>, lo: usize, hi: usize) -> Array2<f32> {
    let mut out = Array2::zeros((d.nrows(), hi - lo).f());
    out.assign(&d.slice(s![.., lo..hi]));
    out
}

/// Rounding tolerance, relative to the largest singular value (or the data norm), for a
/// chain of f32 products, QR and small SVDs over matrices with up to `dim` rows/columns:
/// each stage adds about `ε·√dim` (rounding errors of a length-`dim` dot product grow like
/// a random walk), the f32 storage of the basis another `ε`; 64 covers the ~10 chained
/// stages with a safety factor of ~6.
pub fn f32_tol(dim: usize) -> f64 {
    64.0 * f64::from(f32::EPSILON) * (dim as f64).sqrt()
}

/// A merged model of all of `data` against its exact SVD: every singular value within
/// `tol·σ₁`, and the basis captures the data to `tol` (relative projection error).
/// Returns the exact σ₁.
pub fn check_exact_merge(
    sigma: ndarray::ArrayView1<'_, f32>,
    basis: ArrayView2<'_, f32>,
    data: ArrayView2<'_, f32>,
    tol: f64,
) -> Result<f64, proptest::test_runner::TestCaseError> {
    let (_, s) = exact(data);
    for (i, &si) in s.iter().enumerate() {
        let mi = sigma.get(i).map_or(0.0, |&x| f64::from(x));
        proptest::prop_assert!((mi - si).abs() < tol * s[0], "σ{i}: {mi} vs {si}");
    }
    proptest::prop_assert!(projection_error(basis, data) < tol);
    Ok(s[0])
}
