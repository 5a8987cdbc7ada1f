//! Pseudo-inverse and least squares.

use faer::Conj;
use faer::linalg::solvers::{Qr, SolveLstsqCore};
use ndarray::{Array2, ArrayView2, ShapeBuilder, s};

use crate::decomp::thin_svd;
use crate::gemm::matmul;
use crate::real::check_finite;
use crate::view::{mat_mut, mat_ref};
use crate::{Error, Real, Result};

/// The Moore–Penrose pseudo-inverse `A⁺` (n×m) of `a` (m×n), and the numerical rank
/// used to build it.
///
/// Computed from the thin SVD as `A⁺ = V_r · diag(1/σ_i) · U_rᵀ` over the singular
/// values **strictly above** the cutoff `τ = rcond · σmax`. With `rcond = None` the
/// default is `rcond = max(m, n) · ε` (ε the machine epsilon of `T`), the usual
/// "numerically zero" threshold of LAPACK/numpy. Singular values at or below `τ` are
/// treated as zero; the count kept is the returned rank.
///
/// # Errors
/// [`Error::NonFinite`] for NaN/∞ in `a`, [`Error::InvalidParameter`] if `rcond` is
/// negative or not finite, [`Error::NoConvergence`] from the SVD.
pub fn pseudo_inverse<T: Real>(
    a: ArrayView2<'_, T>,
    rcond: Option<f64>,
) -> Result<(Array2<T>, usize)> {
    let (m, n) = a.dim();
    let rcond = match rcond {
        None => m.max(n) as f64 * T::EPS,
        Some(r) if r.is_finite() && r >= 0.0 => r,
        Some(r) => {
            return Err(Error::InvalidParameter {
                what: "pseudo_inverse",
                reason: format!("rcond must be finite and >= 0, got {r}"),
            });
        }
    };
    let svd = thin_svd(a)?;
    let smax = svd.s.first().map_or(0.0, |s| s.to_f64());
    let cutoff = rcond * smax;
    let rank = svd.s.iter().take_while(|&&s| s.to_f64() > cutoff).count();
    if rank == 0 {
        return Ok((Array2::zeros((n, m).f()), 0));
    }
    // V_r · diag(1/σ): scale the first `rank` columns of V.
    let mut vs = Array2::<T>::zeros((n, rank).f());
    vs.assign(&svd.v.slice(s![.., ..rank]));
    for (mut col, &sigma) in vs.columns_mut().into_iter().zip(svd.s.iter()) {
        let inv = T::one() / sigma;
        col.mapv_inplace(|x| x * inv);
    }
    let pinv = matmul(vs.view(), svd.u.slice(s![.., ..rank]).t());
    Ok((pinv, rank))
}

/// The least-squares solution `X` (n×k) of `min ‖A·X − B‖_F` for `a` m×n with full
/// column rank and `b` m×k, through Householder QR (no normal equations).
///
/// Rank test: `a` is rejected when some `|R_ii| ≤ max(m, n) · ε · ‖A‖_F`. For an exactly
/// rank-deficient `A`, `R = QᵀA` is singular, so one diagonal entry is zero up to
/// rounding of that size; the reported rank is the number of diagonal entries above the
/// cutoff, an estimate (QR without pivoting does not reveal rank reliably: use
/// [`pseudo_inverse`] for rank-deficient problems). A full-rank but ill-conditioned `A`
/// passes and gets the (ill-conditioned) least-squares answer.
///
/// # Panics
/// If `b.nrows() != a.nrows()`.
///
/// # Errors
/// [`Error::NonFinite`] for NaN/∞ in `a` or `b`, [`Error::RankDeficient`] if `m < n` or
/// the rank test fails.
#[track_caller]
pub fn solve_least_squares<T: Real>(
    a: ArrayView2<'_, T>,
    b: ArrayView2<'_, T>,
) -> Result<Array2<T>> {
    let (m, n) = a.dim();
    let (mb, k) = b.dim();
    assert!(mb == m, "solve_least_squares: a is {m}×{n} but b has {mb} rows");
    let norm_a = check_finite(&a, "solve_least_squares: a")?;
    check_finite(&b, "solve_least_squares: b")?;
    if m < n {
        return Err(Error::RankDeficient { what: "solve_least_squares", rank: m, needed: n });
    }
    if n == 0 {
        return Ok(Array2::zeros((0, k).f()));
    }
    let qr = Qr::new(mat_ref(a));
    let cutoff = m.max(n) as f64 * T::EPS * norm_a;
    let r = qr.thin_R();
    let rank = (0..n).filter(|&i| r[(i, i)].to_f64().abs() > cutoff).count();
    if rank < n {
        return Err(Error::RankDeficient { what: "solve_least_squares", rank, needed: n });
    }
    let mut x = Array2::<T>::zeros((m, k).f());
    x.assign(&b);
    if k > 0 {
        qr.solve_lstsq_in_place_with_conj(Conj::No, mat_mut(x.view_mut()));
    }
    let mut out = Array2::<T>::zeros((n, k).f());
    out.assign(&x.slice(s![..n, ..]));
    Ok(out)
}
