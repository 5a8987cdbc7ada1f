//! Randomized truncated SVD (Halko, Martinsson & Tropp 2011, algorithms 4.4 + 5.1).

use ndarray::{Array2, ArrayView2, ShapeBuilder, s};

use crate::decomp::{ThinSvd, orthonormalize, thin_svd, well_conditioned_basis};
use crate::gemm::{matmul, matmul_tall};
use crate::real::check_finite;
use crate::{Error, Real, Result};

/// A rank-`k` approximation `A ≈ U · diag(s) · Vᵀ` by the randomized range finder.
///
/// Steps, with `l = min(k + oversample, min(m, n))`:
/// 1. `Ω` n×l standard Gaussian, drawn from a SplitMix64 stream seeded with `seed`
///    (same seed, same result on every machine, up to thread-dependent rounding of the
///    products);
/// 2. `Q = orth(A·Ω)`, then `power_iters` times `Q = orth(A · orth(Aᵀ·Q))` (each
///    product re-normalized, which keeps small singular values from being lost to
///    rounding: the tall `A·Z` by one CholeskyQR pass to a well-conditioned basis, the
///    last of them and every `Aᵀ·Q` to an orthonormal one);
/// 3. `B = Qᵀ·A` (l×n), thin SVD `B = Ũ Σ Vᵀ`, `U = Q·Ũ`, truncated to `k`.
///
/// If `A` has exact rank ≤ `k` the result is exact up to rounding. Otherwise the error
/// is near `σ_{k+1}` for a decaying spectrum; raise `power_iters` (1–3) for a flat one.
/// Typical values: `oversample = 10`, `power_iters = 2`.
///
/// When the sketch would span the whole smaller dimension (`l = min(m, n)`, e.g. an ABTF
/// matrix of a small crop: 59049 rows, 64 patches), the range finder can only reproduce
/// `A`'s own column space at `2·power_iters + 2` passes over it, so the exact thin SVD is
/// taken instead: cheaper, and exact (`seed` is then unused).
///
/// # Errors
/// [`Error::InvalidParameter`] unless `1 ≤ k ≤ min(m, n)`, [`Error::NonFinite`] for
/// NaN/∞ in `a`, [`Error::NoConvergence`] from the small SVD.
pub fn truncated_svd_randomized<T: Real>(
    a: ArrayView2<'_, T>,
    k: usize,
    oversample: usize,
    power_iters: usize,
    seed: u64,
) -> Result<ThinSvd<T>> {
    let (m, n) = a.dim();
    let r = m.min(n);
    if k == 0 || k > r {
        return Err(Error::InvalidParameter {
            what: "truncated_svd_randomized",
            reason: format!("k must be in 1..={r} for a {m}×{n} matrix, got {k}"),
        });
    }
    check_finite(&a, "truncated_svd_randomized: a")?;
    let l = k.saturating_add(oversample).min(r);
    if l == r {
        let full = thin_svd(a)?;
        let column_major = |x: ArrayView2<'_, T>| {
            let mut out = Array2::<T>::zeros(x.dim().f());
            out.assign(&x);
            out
        };
        return Ok(ThinSvd {
            u: column_major(full.u.slice(s![.., ..k])),
            s: full.s.slice(s![..k]).to_owned(),
            v: column_major(full.v.slice(s![.., ..k])),
        });
    }
    let mut rng = SplitMix64::new(seed);
    let omega = Array2::<T>::from_shape_simple_fn((n, l).f(), || T::from_f64(rng.gaussian()));
    // The tall m×l products A·Z in faer's faster layout for their shape.
    let tall = |z: ArrayView2<'_, T>| matmul_tall(a, z);
    // Between the power iterations a well-conditioned basis of A·Z is enough (the span is
    // what matters); the last one, which B = QᵀA uses, is orthonormal.
    let basis = |y: Array2<T>, last: bool| {
        if last { orthonormalize(y.view()) } else { well_conditioned_basis(y.view()) }
    };
    let mut q = basis(tall(omega.view()), power_iters == 0);
    for iteration in 0..power_iters {
        let z = orthonormalize(matmul(a.t(), q.view()).view());
        q = basis(tall(z.view()), iteration + 1 == power_iters);
    }
    let b = matmul(q.t(), a);
    let small = thin_svd(b.view()).map_err(|e| match e {
        Error::NoConvergence { .. } => {
            Error::NoConvergence { what: "truncated_svd_randomized", rows: m, cols: n }
        }
        other => other,
    })?;
    let u = matmul(q.view(), small.u.slice(s![.., ..k]));
    let sv = small.s.slice(s![..k]).to_owned();
    let mut v = Array2::<T>::zeros((n, k).f());
    v.assign(&small.v.slice(s![.., ..k]));
    Ok(ThinSvd { u, s: sv, v })
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny 64-bit generator, plenty for Gaussian
/// test matrices.
pub(crate) struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1]: 53 random bits, never zero (safe for `ln`).
    pub(crate) fn uniform_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal by Box–Muller (one of the pair is used; simplicity over speed).
    pub(crate) fn gaussian(&mut self) -> f64 {
        let u1 = self.uniform_open0();
        let u2 = self.uniform_open0();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::SplitMix64;

    #[test]
    fn splitmix_reference_values() {
        // First outputs for seed 0 from the reference C implementation (Vigna's
        // splitmix64.c), which the test must match bit for bit.
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn gaussian_moments() {
        // n = 200 000 draws: the sample mean has standard error 1/√n ≈ 0.0022 and the
        // sample variance ≈ √(2/n) ≈ 0.0032; 5 standard errors are allowed.
        let mut r = SplitMix64::new(12345);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.gaussian()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 5.0 * 0.0023, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 0.0032, "var {var}");
        assert!(xs.iter().all(|x| x.is_finite()));
    }
}
