//! Decompositions: thin SVD, singular values, thin QR, symmetric eigen.

use faer::Par;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::ComputeEigenvectors;
use faer::linalg::svd::ComputeSvdVectors;
use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, s};

use crate::real::check_finite;
use crate::view::{col_mut, mat_mut, mat_ref};
use crate::{Error, Real, Result};

/// A thin singular value decomposition `A = U · diag(s) · Vᵀ`.
///
/// For an m×n input with `r = min(m, n)` (or `k` for the truncated variants):
/// `u` is m×r with orthonormal columns, `s` holds the r singular values, non-negative
/// and in descending order, and `v` is n×r with orthonormal columns. Both matrices are
/// column-major. The sign of each singular-vector pair is arbitrary.
#[derive(Debug, Clone, PartialEq)]
pub struct ThinSvd<T> {
    /// Left singular vectors, m×r, column-major.
    pub u: Array2<T>,
    /// Singular values, descending, non-negative.
    pub s: Array1<T>,
    /// Right singular vectors, n×r, column-major (note: `V`, not `Vᵀ`).
    pub v: Array2<T>,
}

/// The parallelism used for decompositions: the whole global rayon pool.
#[inline]
pub(crate) fn par() -> Par {
    Par::rayon(0)
}

/// The thin SVD of `a` (m×n): `U` m×r, `s` (r), `V` n×r with `r = min(m, n)`.
///
/// Accepts any strides; the outputs are written by faer directly into column-major
/// ndarray buffers (no full-size `U` is ever formed).
///
/// # Errors
/// [`Error::NonFinite`] if `a` holds NaN/∞, [`Error::NoConvergence`] if the iteration
/// limit is reached.
pub fn thin_svd<T: Real>(a: ArrayView2<'_, T>) -> Result<ThinSvd<T>> {
    check_finite(&a, "thin_svd: a")?;
    if !is_f64::<T>() {
        return svd_through_f64(a, true).map(|(s, uv)| {
            let (u, v) = uv.expect("vectors requested");
            ThinSvd { u, s, v }
        });
    }
    faer_thin_svd(a)
}

/// `true` for f64. faer 0.24's f32 Householder QR (and with it its f32 SVD, which starts
/// with one) is wrong on tall matrices: on a 5000×100 f32 matrix with one dominant
/// component (σ₁ = 2·10⁴, the rest 13–40, far above ε·σ₁) it returns R with only the first
/// two diagonal entries nonzero, single- or multi-threaded, while 1000 rows and every f64
/// case are exact to rounding (`examples/qr_f32_probe.rs`; a 205209×100 ABTF log Y matrix
/// came back with 6 nonzero singular values of 100). So every f32 QR, orthonormalisation
/// and SVD here runs in f64 and rounds the results to f32 (twice the memory of the input
/// for the copy; GEMMs stay in f32, where faer is right).
fn is_f64<T: Real>() -> bool {
    std::any::TypeId::of::<T>() == std::any::TypeId::of::<f64>()
}

/// An f64 copy, in `a`'s memory order if it is contiguous (a straight pass), else
/// column-major.
fn to_f64_matrix<T: Real>(a: ArrayView2<'_, T>) -> Array2<f64> {
    if a.as_slice_memory_order().is_some() {
        return a.mapv(|v| v.to_f64());
    }
    let mut out = Array2::<f64>::zeros(a.dim().f());
    out.zip_mut_with(&a, |o, &v| *o = v.to_f64());
    out
}

/// A copy rounded to `T`, in `a`'s memory order (for results whose layout is free).
fn from_f64_same_order<T: Real>(a: &Array2<f64>) -> Array2<T> {
    a.mapv(T::from_f64)
}

/// A column-major copy rounded to `T`.
fn from_f64_matrix<T: Real>(a: &Array2<f64>) -> Array2<T> {
    let mut out = Array2::<T>::zeros(a.dim().f());
    out.zip_mut_with(a, |o, &v| *o = T::from_f64(v));
    out
}

/// `(U, V)` of an SVD.
type SingularVectors<T> = (Array2<T>, Array2<T>);

/// The SVD of an f32 matrix through f64 (see [`is_f64`]): Householder QR (in f64, then
/// `Q` rounded), the SVD of the small triangular factor in f64, `U = Q·W` as an f32 GEMM.
/// A wide matrix goes through its transpose.
fn svd_through_f64<T: Real>(
    a: ArrayView2<'_, T>,
    vectors: bool,
) -> Result<(Array1<T>, Option<SingularVectors<T>>)> {
    let (m, n) = a.dim();
    if m.min(n) == 0 {
        let s = Array1::zeros(0);
        return Ok((s, vectors.then(|| (Array2::zeros((m, 0).f()), Array2::zeros((n, 0).f())))));
    }
    if m < n {
        let (s, uv) = svd_through_f64(a.t(), vectors)?;
        return Ok((s, uv.map(|(u, v)| (v, u))));
    }
    let (q, r) = qr_unchecked(a);
    let r64 = r.mapv(|x| x.to_f64());
    let small = faer_thin_svd(r64.view()).map_err(|e| match e {
        Error::NoConvergence { what, .. } => Error::NoConvergence { what, rows: m, cols: n },
        other => other,
    })?;
    let s = small.s.mapv(T::from_f64);
    if !vectors {
        return Ok((s, None));
    }
    let u = crate::gemm::matmul(q.view(), from_f64_matrix::<T>(&small.u).view());
    Ok((s, Some((u, from_f64_matrix(&small.v)))))
}

fn faer_thin_svd<T: Real>(a: ArrayView2<'_, T>) -> Result<ThinSvd<T>> {
    let (m, n) = a.dim();
    let r = m.min(n);
    let mut u = Array2::<T>::zeros((m, r).f());
    let mut v = Array2::<T>::zeros((n, r).f());
    let mut s = Array1::<T>::zeros(r);
    if r > 0 {
        let par = par();
        let req = faer::linalg::svd::svd_scratch::<T>(
            m,
            n,
            ComputeSvdVectors::Thin,
            ComputeSvdVectors::Thin,
            par,
            Default::default(),
        );
        let mut buf = MemBuffer::new(req);
        faer::linalg::svd::svd(
            mat_ref(a),
            col_mut(s.view_mut()).as_diagonal_mut(),
            Some(mat_mut(u.view_mut())),
            Some(mat_mut(v.view_mut())),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|_| Error::NoConvergence { what: "thin_svd", rows: m, cols: n })?;
    }
    Ok(ThinSvd { u, s, v })
}

/// The singular values of `a`, non-negative and descending (`min(m, n)` of them).
///
/// Cheaper than [`thin_svd`]: no singular vectors are formed.
///
/// # Errors
/// As [`thin_svd`].
pub fn singular_values<T: Real>(a: ArrayView2<'_, T>) -> Result<Array1<T>> {
    check_finite(&a, "singular_values: a")?;
    if !is_f64::<T>() {
        // See svd_through_f64: faer's f32 SVD is not accurate enough.
        return svd_through_f64(a, false).map(|(s, _)| s);
    }
    let (m, n) = a.dim();
    let r = m.min(n);
    let mut s = Array1::<T>::zeros(r);
    if r > 0 {
        let par = par();
        let req = faer::linalg::svd::svd_scratch::<T>(
            m,
            n,
            ComputeSvdVectors::No,
            ComputeSvdVectors::No,
            par,
            Default::default(),
        );
        let mut buf = MemBuffer::new(req);
        faer::linalg::svd::svd(
            mat_ref(a),
            col_mut(s.view_mut()).as_diagonal_mut(),
            None,
            None,
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|_| Error::NoConvergence { what: "singular_values", rows: m, cols: n })?;
    }
    Ok(s)
}

/// The 2-norm condition number `σmax / σmin` of `a`, in f64.
///
/// `σmin` is the smallest of the `min(m, n)` singular values, so for a wide or tall
/// matrix this is the condition number of the map restricted to its domain (tall) or
/// range (wide). Returns `+∞` if `σmin == 0` (also for the zero matrix).
///
/// # Errors
/// As [`thin_svd`], and [`Error::InvalidParameter`] for an empty matrix.
pub fn condition_number<T: Real>(a: ArrayView2<'_, T>) -> Result<f64> {
    let s = singular_values(a)?;
    let (Some(&max), Some(&min)) = (s.first(), s.last()) else {
        return Err(Error::InvalidParameter {
            what: "condition_number",
            reason: format!("empty {}×{} matrix", a.nrows(), a.ncols()),
        });
    };
    let (max, min) = (max.to_f64(), min.to_f64());
    Ok(if min == 0.0 { f64::INFINITY } else { max / min })
}

/// The thin QR decomposition `A = Q · R` of `a` (m×n), Householder-based.
///
/// Returns `(Q, R)` with `Q` m×p (orthonormal columns) and `R` p×n upper trapezoidal,
/// `p = min(m, n)`, both column-major. `Q` is orthonormal even when `a` is rank
/// deficient. No pivoting: use [`thin_svd`] when the rank is in doubt.
///
/// # Errors
/// [`Error::NonFinite`] if `a` holds NaN/∞.
pub fn thin_qr<T: Real>(a: ArrayView2<'_, T>) -> Result<(Array2<T>, Array2<T>)> {
    check_finite(&a, "thin_qr: a")?;
    Ok(qr_unchecked(a))
}

/// [`thin_qr`] without the finiteness check (NaN in, NaN out; Householder QR has no
/// iteration that could fail to stop).
pub(crate) fn qr_unchecked<T: Real>(a: ArrayView2<'_, T>) -> (Array2<T>, Array2<T>) {
    if !is_f64::<T>() {
        let (q, r) = qr_unchecked(to_f64_matrix(a).view());
        return (from_f64_matrix(&q), from_f64_matrix(&r));
    }
    let (m, n) = a.dim();
    let p = m.min(n);
    let mut r = Array2::<T>::zeros((p, n).f());
    if p == 0 {
        return (Array2::zeros((m, 0).f()), r);
    }
    let (work, coeff) = householder_qr(a);
    // R is the upper trapezoid of the first p rows.
    for j in 0..n {
        for i in 0..=j.min(p - 1) {
            r[(i, j)] = work[(i, j)];
        }
    }
    (thin_q(work, &coeff), r)
}

/// The orthonormal basis `Q` (m×min(m, n)) of the thin QR of `a`.
///
/// The columns span the range of `a` when `a` has full column rank; they are always
/// orthonormal (to rounding), whatever the rank. No finiteness check: NaN in, NaN out.
pub fn orthonormalize<T: Real>(a: ArrayView2<'_, T>) -> Array2<T> {
    let (m, n) = a.dim();
    if m.min(n) == 0 {
        return Array2::zeros((m, 0).f());
    }
    if m >= CHOLESKY_QR_MIN_ASPECT * n
        && let Some(q) = cholesky_qr(to_f64_matrix(a), Passes::UntilOrthonormal)
    {
        return from_f64_matrix(&q);
    }
    if !is_f64::<T>() {
        return from_f64_matrix(&householder_q(to_f64_matrix(a).view()));
    }
    householder_q(a)
}

/// A basis of the columns of `a` that is well conditioned rather than orthonormal.
///
/// For the intermediate steps of an iteration that only needs its basis to keep small
/// directions from being lost to rounding (power and subspace iterations; scikit-learn
/// uses LU there): on a matrix at least 8 times taller than wide, one CholeskyQR pass in
/// f64, `Q = a·R⁻¹` with `QᵀQ = I + O(ε·κ(a)²)` (ε of f64), half the cost of
/// [`orthonormalize`]; otherwise, or if the Cholesky factorization breaks down,
/// [`orthonormalize`] itself. The columns span those of `a` (full column rank) and keep
/// its nested spans. The result is column-major, or row-major if `a` is (the layout is
/// the caller's choice here). No finiteness check: NaN in, NaN out.
///
/// ```
/// let a = ndarray::Array2::from_shape_fn((80, 3), |(i, j)| ((i * (j + 2)) % 7) as f64 + 1.0);
/// let q = btf_linalg::well_conditioned_basis(a.view());
/// let g = btf_linalg::matmul(q.t(), q.view());
/// assert!((btf_linalg::condition_number(g.view()).unwrap() - 1.0).abs() < 1e-6);
/// ```
pub fn well_conditioned_basis<T: Real>(a: ArrayView2<'_, T>) -> Array2<T> {
    let (m, n) = a.dim();
    if n > 0
        && m >= CHOLESKY_QR_MIN_ASPECT * n
        && let Some(q) = cholesky_qr(to_f64_matrix(a), Passes::One)
    {
        return from_f64_same_order(&q);
    }
    orthonormalize(a)
}

/// How many CholeskyQR passes [`cholesky_qr`] makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Passes {
    /// One: a well-conditioned basis.
    One,
    /// Until orthonormal to rounding (two, at most three).
    UntilOrthonormal,
}

/// Q of the Householder QR of `a` (`min(m, n) > 0`).
fn householder_q<T: Real>(a: ArrayView2<'_, T>) -> Array2<T> {
    let (work, coeff) = householder_qr(a);
    thin_q(work, &coeff)
}

/// [`orthonormalize`] tries [`cholesky_qr`] first on matrices at least this many times
/// taller than wide: there its two Gram products and two triangular solves run at GEMM
/// speed, 3–5× faster than Householder QR (docs/measurements.md, "Linear algebra
/// kernels"); on squarer matrices the Householder cost is small.
const CHOLESKY_QR_MIN_ASPECT: usize = 8;

/// CholeskyQR2 (Fukaya, Nakatsukasa, Yanagisawa & Yamamoto 2014) in f64: `G = YᵀY`,
/// `G = LLᵀ`, `Y ← Y·L⁻ᵀ`, repeated until the Gram matrix of the current `Y` is within
/// 0.5 of the identity, after which one more pass leaves it orthonormal to
/// `O(ε·κ(Y)²) = O(ε)` — two passes in all when `κ(Y) ≲ ε^{-1/2} ≈ 10⁸`, three at most.
///
/// Like Householder QR it keeps the nested column spans (`L` is triangular, with a
/// positive diagonal), so the columns of the result span those of `Y`. Returns `None`
/// when a Cholesky factorization breaks down (numerically rank-deficient `Y`, NaN) or
/// three passes do not reach the identity; the caller then uses Householder QR.
/// [`Passes::One`] stops after the first pass.
fn cholesky_qr(mut y: Array2<f64>, passes: Passes) -> Option<Array2<f64>> {
    use faer::linalg::cholesky::llt::factor::{
        LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
    };
    use faer::linalg::matmul::triangular::{BlockStructure, matmul};
    use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
    const MAX_PASSES: usize = 3;
    let n = y.ncols();
    let par = par();
    let mut gram = faer::Mat::<f64>::zeros(n, n);
    let req = cholesky_in_place_scratch::<f64>(n, par, Default::default());
    let mut buf = MemBuffer::new(req);
    for pass in 0..MAX_PASSES {
        let yr = mat_ref(y.view());
        matmul(
            gram.as_mut(),
            BlockStructure::TriangularLower,
            faer::Accum::Replace,
            yr.transpose(),
            BlockStructure::Rectangular,
            yr,
            BlockStructure::Rectangular,
            1.0,
            par,
        );
        let deviation = (0..n)
            .flat_map(|j| (j..n).map(move |i| (i, j)))
            .map(|(i, j)| (gram[(i, j)] - f64::from(u8::from(i == j))).abs())
            .fold(0.0, f64::max);
        let last = passes == Passes::One || (pass > 0 && deviation < 0.5);
        cholesky_in_place(
            gram.as_mut(),
            LltRegularization::default(),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .ok()?;
        // Y·L⁻ᵀ, solved as L·(Yᵀ)_new = Yᵀ on the transposed view.
        solve_lower_triangular_in_place(gram.as_ref(), mat_mut(y.view_mut()).transpose_mut(), par);
        if last {
            return Some(y);
        }
    }
    None
}

/// Blocked Householder QR of a column-major copy of `a` (faer's `qr_in_place`): returns
/// the factored matrix (R in the upper trapezoid, the Householder vectors below the
/// diagonal) and the block coefficients. `min(m, n) > 0`.
fn householder_qr<T: Real>(a: ArrayView2<'_, T>) -> (Array2<T>, faer::Mat<T>) {
    use faer::linalg::qr::no_pivoting::factor;
    let (m, n) = a.dim();
    let p = m.min(n);
    let par = par();
    let mut work = Array2::<T>::zeros((m, n).f());
    work.assign(&a);
    let block = factor::recommended_block_size::<T>(m, n);
    let mut coeff = faer::Mat::<T>::zeros(block, p);
    let req = factor::qr_in_place_scratch::<T>(m, n, block, par, Default::default());
    let mut buf = MemBuffer::new(req);
    factor::qr_in_place(
        mat_mut(work.view_mut()),
        coeff.as_mut(),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    (work, coeff)
}

/// Forms the first `min(m, n)` columns of Q from the output of [`householder_qr`],
/// reusing its buffer for the unit-lower-trapezoidal Householder basis (the layout
/// faer's own `Qr` keeps).
fn thin_q<T: Real>(mut work: Array2<T>, coeff: &faer::Mat<T>) -> Array2<T> {
    use faer::linalg::householder;
    let (m, n) = work.dim();
    let p = m.min(n);
    let mut basis = work.slice_mut(s![.., ..p]);
    for j in 0..p {
        for i in 0..j {
            basis[(i, j)] = T::zero();
        }
        basis[(j, j)] = T::one();
    }
    let mut q = Array2::<T>::zeros((m, p).f());
    for j in 0..p {
        q[(j, j)] = T::one();
    }
    let par = par();
    let req = householder::apply_block_householder_sequence_on_the_left_in_place_scratch::<T>(
        m,
        coeff.nrows(),
        p,
    );
    let mut buf = MemBuffer::new(req);
    householder::apply_block_householder_sequence_on_the_left_in_place_with_conj(
        mat_ref(work.slice(s![.., ..p])),
        coeff.as_ref(),
        faer::Conj::No,
        mat_mut(q.view_mut()),
        par,
        MemStack::new(&mut buf),
    );
    q
}

/// Eigenvalues (ascending) and eigenvectors (columns, orthonormal, column-major) of the
/// symmetric matrix `a`.
///
/// Only the **lower triangle** of `a` is read; the strict upper triangle is ignored.
///
/// # Panics
/// If `a` is not square.
///
/// # Errors
/// [`Error::NonFinite`] if the lower triangle holds NaN/∞, [`Error::NoConvergence`] if
/// the iteration limit is reached.
#[track_caller]
pub fn symmetric_eigen<T: Real>(a: ArrayView2<'_, T>) -> Result<(Array1<T>, Array2<T>)> {
    let n = square(&a, "symmetric_eigen");
    check_lower_finite(&a, "symmetric_eigen: a")?;
    let mut w = Array1::<T>::zeros(n);
    let mut vecs = Array2::<T>::zeros((n, n).f());
    if n > 0 {
        evd(a, &mut w, Some(&mut vecs), "symmetric_eigen")?;
    }
    Ok((w, vecs))
}

/// Eigenvalues (ascending) of the symmetric matrix `a`; only the lower triangle is read.
///
/// # Panics
/// If `a` is not square.
///
/// # Errors
/// As [`symmetric_eigen`].
#[track_caller]
pub fn symmetric_eigenvalues<T: Real>(a: ArrayView2<'_, T>) -> Result<Array1<T>> {
    let n = square(&a, "symmetric_eigenvalues");
    check_lower_finite(&a, "symmetric_eigenvalues: a")?;
    let mut w = Array1::<T>::zeros(n);
    if n > 0 {
        evd(a, &mut w, None, "symmetric_eigenvalues")?;
    }
    Ok(w)
}

#[track_caller]
fn square<T>(a: &ArrayView2<'_, T>, what: &str) -> usize {
    let (m, n) = a.dim();
    assert!(m == n, "{what}: matrix must be square, got {m}×{n}");
    n
}

pub(crate) fn check_lower_finite<T: Real>(a: &ArrayView2<'_, T>, what: &'static str) -> Result<()> {
    for (col, column) in a.columns().into_iter().enumerate() {
        for (row, &x) in column.iter().enumerate().skip(col) {
            if !x.finite() {
                return Err(Error::NonFinite { what, row, col, value: x.to_f64() });
            }
        }
    }
    Ok(())
}

fn evd<T: Real>(
    a: ArrayView2<'_, T>,
    w: &mut Array1<T>,
    vecs: Option<&mut Array2<T>>,
    what: &'static str,
) -> Result<()> {
    let n = a.nrows();
    let par = par();
    let compute = if vecs.is_some() { ComputeEigenvectors::Yes } else { ComputeEigenvectors::No };
    let req = faer::linalg::evd::self_adjoint_evd_scratch::<T>(n, compute, par, Default::default());
    let mut buf = MemBuffer::new(req);
    faer::linalg::evd::self_adjoint_evd(
        mat_ref(a),
        col_mut(w.view_mut()).as_diagonal_mut(),
        vecs.map(|v| mat_mut(v.view_mut())),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|_| Error::NoConvergence { what, rows: n, cols: n })
}
