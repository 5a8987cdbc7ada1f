//! API tests of btf-linalg against independent truth: naive f64 triple loops, closed
//! forms, matrices with a spectrum fixed by construction, and the identities each
//! decomposition must satisfy, as proptest properties over dimensions `1..=20` and
//! entries in `[-1, 1]`.
//!
//! Tolerances. Householder QR, bidiagonalisation and symmetric tridiagonalisation are
//! backward stable: the computed factors are exact for `A + E` with
//! `‖E‖ ≤ p(m, n)·ε·‖A‖`, and the factor `p` is a modest multiple of the dimension
//! (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., thms 19.4, 8.x;
//! Golub & Van Loan 8.6). We take `p = C·max(m, n)` with `C = 10` throughout ([`C`]),
//! measure errors entrywise (≤ the 2-norm) against `‖A‖_F` (≥ the 2-norm), and derive
//! each other bound from that one in a comment next to it. Products are checked against
//! the rigorous dot-product bound `|ĉ − c| ≤ γ_k·(|A|·|B|)`.

use btf_linalg::{
    Error, Inertia, Real, SymmetricFactor, ThinSvd, condition_number, matmul, matmul_into,
    matmul_lower_into, matmul_symmetric, orthonormalize, pseudo_inverse, singular_values,
    solve_least_squares, symmetric_eigen, symmetric_eigenvalues, thin_qr, thin_svd,
    truncated_svd_randomized,
};
use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, array, s};
use proptest::prelude::*;

/// The constant in the backward-error bound `C·max(m, n)·ε·‖A‖` (see the crate docs).
const C: f64 = 10.0;

// ---------------------------------------------------------------- helpers

fn to64<T: Real>(a: ArrayView2<'_, T>) -> Array2<f64> {
    a.mapv(|x| x.to_f64())
}

fn from64<T: Real>(a: &Array2<f64>) -> Array2<T> {
    let mut out = Array2::<T>::zeros(a.dim().f());
    out.zip_mut_with(a, |o, &x| *o = T::from_f64(x));
    out
}

/// The reference product, a plain triple loop in f64.
fn naive(a: ArrayView2<'_, f64>, b: ArrayView2<'_, f64>) -> Array2<f64> {
    let (m, k) = a.dim();
    let n = b.ncols();
    assert_eq!(b.nrows(), k);
    let mut c = Array2::zeros((m, n));
    for i in 0..m {
        for j in 0..n {
            let mut acc = 0.0;
            for p in 0..k {
                acc += a[(i, p)] * b[(p, j)];
            }
            c[(i, j)] = acc;
        }
    }
    c
}

fn fro(a: &Array2<f64>) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn max_abs_diff(a: &Array2<f64>, b: &Array2<f64>) -> f64 {
    assert_eq!(a.dim(), b.dim());
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// `max |QᵀQ − I|` for the columns of `q`.
fn orth_defect(q: &Array2<f64>) -> f64 {
    let g = naive(q.t(), q.view());
    let eye = Array2::eye(q.ncols());
    max_abs_diff(&g, &eye)
}

fn is_col_major<T>(a: &Array2<T>) -> bool {
    a.t().is_standard_layout()
}

/// An m×n matrix with entries in [-1, 1], column-major, dimensions in `1..=max`.
fn matrix(max: usize) -> impl Strategy<Value = Array2<f64>> {
    (1..=max, 1..=max).prop_flat_map(|(m, n)| entries(m, n))
}

fn entries(m: usize, n: usize) -> impl Strategy<Value = Array2<f64>> {
    proptest::collection::vec(-1.0f64..=1.0, m * n)
        .prop_map(move |v| Array2::from_shape_vec((m, n).f(), v).unwrap())
}

/// `U0 · diag(σ) · V0ᵀ` with orthonormal `U0` (m×r), `V0` (n×r) built by
/// `orthonormalize` (Householder Q is orthonormal whatever its input) and `σ` sorted
/// descending in `[1, 2]`: exact rank `r`, condition number ≤ 2.
#[derive(Debug, Clone)]
struct Known {
    a: Array2<f64>,
    sigma: Vec<f64>,
}

fn known_rank(max: usize, full_col_rank: bool) -> impl Strategy<Value = Known> {
    (1..=max, 1..=max)
        .prop_flat_map(move |(m, n)| {
            let (m, n) = if full_col_rank { (m.max(n), m.min(n)) } else { (m, n) };
            let rmax = m.min(n);
            (Just((m, n)), if full_col_rank { (rmax..=rmax).boxed() } else { (1..=rmax).boxed() })
        })
        .prop_flat_map(|((m, n), r)| {
            (entries(m, r), entries(n, r), proptest::collection::vec(1.0f64..=2.0, r))
        })
        .prop_map(|(g1, g2, mut sigma)| {
            sigma.sort_by(|a, b| b.partial_cmp(a).unwrap());
            let u0 = orthonormalize(g1.view());
            let v0 = orthonormalize(g2.view());
            let us = &u0 * &Array1::from(sigma.clone());
            Known { a: naive(us.view(), v0.t()), sigma }
        })
}

// ---------------------------------------------------------------- SVD

fn check_svd<T: Real>(a64: &Array2<f64>) -> Result<(), TestCaseError> {
    let a: Array2<T> = from64(a64);
    let a64 = to64(a.view()); // the matrix actually decomposed (rounded to T)
    let (m, n) = a.dim();
    let r = m.min(n);
    let eps = T::EPS;
    let dim = m.max(n) as f64;
    let norm = fro(&a64);
    let ThinSvd { u, s, v } = thin_svd(a.view()).unwrap();
    prop_assert_eq!(u.dim(), (m, r));
    prop_assert_eq!(s.len(), r);
    prop_assert_eq!(v.dim(), (n, r));
    prop_assert!(is_col_major(&u) && is_col_major(&v));
    let (u, s, v) = (to64(u.view()), s.mapv(|x| x.to_f64()), to64(v.view()));
    for w in s.windows(2) {
        prop_assert!(w[0] >= w[1], "not descending: {s}");
    }
    prop_assert!(s.iter().all(|&x| x >= 0.0), "negative singular value: {s}");
    // Backward stability: U Σ Vᵀ = A + E, ‖E‖ ≤ C·max(m,n)·ε·‖A‖.
    let rec = naive((&u * &s).view(), v.t());
    let err = max_abs_diff(&rec, &a64);
    prop_assert!(err <= C * dim * eps * norm, "‖UΣVᵀ − A‖ = {err:e}, ‖A‖ = {norm}");
    // Computed singular vectors are orthonormal to working precision (same constant).
    prop_assert!(orth_defect(&u) <= C * dim * eps, "UᵀU − I = {:e}", orth_defect(&u));
    prop_assert!(orth_defect(&v) <= C * dim * eps, "VᵀV − I = {:e}", orth_defect(&v));
    // Values-only path: both are singular values of matrices within ‖E‖ of A, so by
    // Weyl they differ by at most 2‖E‖.
    let s2 = singular_values(a.view()).unwrap().mapv(|x| x.to_f64());
    let d = (&s2 - &s).iter().fold(0.0f64, |acc, x| acc.max(x.abs()));
    prop_assert!(d <= 2.0 * C * dim * eps * norm, "singular_values vs thin_svd: {d:e}");
    Ok(())
}

proptest! {
    #[test]
    fn svd_f64(a in matrix(20)) { check_svd::<f64>(&a)?; }

    #[test]
    fn svd_f32(a in matrix(20)) { check_svd::<f32>(&a)?; }

    #[test]
    fn svd_of_known_spectrum(k in known_rank(20, false)) {
        // Weyl: |σ̂_i − σ_i| ≤ ‖E‖ ≤ C·max(m,n)·ε·‖A‖; the trailing ones are 0.
        let (m, n) = k.a.dim();
        let tol = C * m.max(n) as f64 * f64::EPSILON * fro(&k.a);
        let s = singular_values(k.a.view()).unwrap();
        for (i, &si) in s.iter().enumerate() {
            let want = k.sigma.get(i).copied().unwrap_or(0.0);
            prop_assert!((si - want).abs() <= tol, "σ_{i} = {si}, want {want}");
        }
    }
}

#[test]
fn svd_closed_form_2x2() {
    // [[3, 0], [4, 5]]: AᵀA = [[25, 20], [20, 25]], eigenvalues 45 and 5.
    let a = array![[3.0_f64, 0.0], [4.0, 5.0]];
    let s = singular_values(a.view()).unwrap();
    let want = [45f64.sqrt(), 5f64.sqrt()];
    // A few ulps of the largest value for a 2×2 problem.
    assert!((s[0] - want[0]).abs() <= 8.0 * f64::EPSILON * want[0], "{s}");
    assert!((s[1] - want[1]).abs() <= 8.0 * f64::EPSILON * want[0], "{s}");
}

#[test]
fn svd_wide_and_empty() {
    let a = array![[1.0_f32, 2.0, 3.0], [4.0, 5.0, 6.0]];
    let svd = thin_svd(a.view()).unwrap();
    assert_eq!((svd.u.dim(), svd.s.len(), svd.v.dim()), ((2, 2), 2, (3, 2)));
    let e = Array2::<f64>::zeros((0, 4));
    let svd = thin_svd(e.view()).unwrap();
    assert_eq!((svd.u.dim(), svd.s.len(), svd.v.dim()), ((0, 0), 0, (4, 0)));
    assert_eq!(singular_values(e.view()).unwrap().len(), 0);
}

#[test]
fn svd_of_row_major_and_transposed_views() {
    // The same matrix in three layouts gives the same singular values.
    let c = array![[1.0_f64, -2.0, 0.5], [0.25, 3.0, -1.0], [2.0, 0.0, 1.5], [1.0, 1.0, 1.0]];
    let f = {
        let mut f = Array2::zeros((4, 3).f());
        f.assign(&c);
        f
    };
    let t = c.t().to_owned(); // 3×4, then viewed transposed back to 4×3
    let s_c = singular_values(c.view()).unwrap();
    let s_f = singular_values(f.view()).unwrap();
    let s_t = singular_values(t.t()).unwrap();
    let tol = C * 4.0 * f64::EPSILON * fro(&c);
    for i in 0..3 {
        assert!((s_c[i] - s_f[i]).abs() <= tol && (s_c[i] - s_t[i]).abs() <= tol);
    }
}

#[test]
fn condition_number_of_diagonal() {
    // diag(d): singular values are |d_i| (a diagonal matrix is already its own SVD up to
    // signs), so κ = max|d| / min|d| to a few ulps.
    let d = [3.5_f64, -0.25, 1.0, 8.0, -2.0];
    let a = Array2::from_diag(&Array1::from(d.to_vec()));
    let kappa = condition_number(a.view()).unwrap();
    let want = 8.0 / 0.25;
    assert!((kappa - want).abs() <= 4.0 * 5.0 * f64::EPSILON * want, "{kappa}");
    // Tall: diag plus a zero row, same answer.
    let mut tall = Array2::<f64>::zeros((6, 5));
    tall.slice_mut(s![..5, ..]).assign(&a);
    let kappa = condition_number(tall.view()).unwrap();
    assert!((kappa - want).abs() <= 4.0 * 6.0 * f64::EPSILON * want, "{kappa}");
    // A zero on the diagonal: σmin = 0 exactly, κ = +∞; also for the zero matrix.
    let z = Array2::from_diag(&array![1.0_f32, 0.0, 2.0]);
    assert_eq!(condition_number(z.view()).unwrap(), f64::INFINITY);
    assert_eq!(condition_number(Array2::<f64>::zeros((3, 2)).view()).unwrap(), f64::INFINITY);
    assert!(matches!(
        condition_number(Array2::<f64>::zeros((0, 2)).view()),
        Err(Error::InvalidParameter { .. })
    ));
}

// ---------------------------------------------------------------- QR

fn check_qr<T: Real>(a64: &Array2<f64>) -> Result<(), TestCaseError> {
    let a: Array2<T> = from64(a64);
    let a64 = to64(a.view());
    let (m, n) = a.dim();
    let p = m.min(n);
    let eps = T::EPS;
    let dim = m.max(n) as f64;
    let (q, r) = thin_qr(a.view()).unwrap();
    prop_assert_eq!(q.dim(), (m, p));
    prop_assert_eq!(r.dim(), (p, n));
    prop_assert!(is_col_major(&q) && is_col_major(&r));
    let (q, r) = (to64(q.view()), to64(r.view()));
    for j in 0..n {
        for i in (j + 1)..p {
            prop_assert!(r[(i, j)] == 0.0, "R[{i},{j}] = {}", r[(i, j)]);
        }
    }
    let err = max_abs_diff(&naive(q.view(), r.view()), &a64);
    prop_assert!(err <= C * dim * eps * fro(&a64), "‖QR − A‖ = {err:e}");
    prop_assert!(orth_defect(&q) <= C * dim * eps, "QᵀQ − I = {:e}", orth_defect(&q));
    check_orthonormalize(&a64, to64(orthonormalize(a.view()).view()), eps)
}

/// `q` from `orthonormalize(a)`: orthonormal, and it spans `a`'s columns:
/// `‖A − QQᵀA‖ = ‖(I − QQᵀ)(A − QR)‖ ≤ ‖A − QR‖`, the backward error of Householder QR
/// and of CholeskyQR2 alike (Yamamoto et al. 2015), so the same `C·dim·ε·‖A‖_F` bound.
fn check_orthonormalize(a64: &Array2<f64>, q: Array2<f64>, eps: f64) -> Result<(), TestCaseError> {
    let (m, n) = a64.dim();
    let dim = m.max(n) as f64;
    prop_assert_eq!(q.dim(), (m, m.min(n)));
    prop_assert!(orth_defect(&q) <= C * dim * eps, "QᵀQ − I = {:e}", orth_defect(&q));
    let residual = a64 - &naive(q.view(), naive(q.t(), a64.view()).view());
    let err = max_abs_diff(&residual, &Array2::zeros((m, n)));
    prop_assert!(err <= C * dim * eps * fro(a64), "‖A − QQᵀA‖ = {err:e}");
    Ok(())
}

proptest! {
    #[test]
    fn qr_f64(a in matrix(20)) { check_qr::<f64>(&a)?; }

    #[test]
    fn qr_f32(a in matrix(20)) { check_qr::<f32>(&a)?; }

    /// Tall matrices (8 to 40 times taller than wide), where `orthonormalize` takes
    /// CholeskyQR2: same properties as Householder's Q.
    #[test]
    fn orthonormalize_tall_f64(a in (1usize..=5).prop_flat_map(|n| (8 * n..=40 * n, Just(n)))
        .prop_flat_map(|(m, n)| entries(m, n))) {
        check_orthonormalize(&a, orthonormalize(a.view()), f64::EPSILON)?;
    }

    #[test]
    fn orthonormalize_tall_f32(a in (1usize..=5).prop_flat_map(|n| (8 * n..=40 * n, Just(n)))
        .prop_flat_map(|(m, n)| entries(m, n))) {
        let a: Array2<f32> = from64(&a);
        let a64 = to64(a.view());
        check_orthonormalize(&a64, to64(orthonormalize(a.view()).view()), f64::from(f32::EPSILON))?;
    }

    #[test]
    fn orthonormalize_rank_deficient_is_still_orthonormal(k in known_rank(20, false)) {
        let (m, n) = k.a.dim();
        let q = orthonormalize(k.a.view());
        prop_assert!(orth_defect(&q) <= C * m.max(n) as f64 * f64::EPSILON);
    }
}

/// A tall matrix with graded columns, `κ ≈ 10^{2·(n−1)}` up to `10¹²`: CholeskyQR2's
/// first Gram matrix (κ² = 10²⁴) is beyond f64, so `orthonormalize` must reach the
/// Householder result by its fallback; and with exactly dependent or zero columns
/// (Cholesky breaks down) it must still return an orthonormal basis of the span.
#[test]
fn orthonormalize_tall_ill_conditioned_and_rank_deficient() {
    let (m, n) = (3000, 7);
    let g = Array2::<f64>::from_shape_fn((m, n).f(), |(i, j)| {
        let h = (i.wrapping_mul(2654435761) ^ j.wrapping_mul(40503)) % 1000;
        (h as f64 / 500.0 - 1.0) * 100f64.powi(-(j as i32))
    });
    let check = |a: &Array2<f64>, rank: usize| {
        let q = orthonormalize(a.view());
        assert!(orth_defect(&q) <= C * m as f64 * f64::EPSILON, "{:e}", orth_defect(&q));
        let residual = a - &naive(q.view(), naive(q.t(), a.view()).view());
        assert!(fro(&residual) <= C * m as f64 * f64::EPSILON * fro(a));
        // The first `rank` columns are nested like Householder's (up to sign).
        let (hq, _) = thin_qr(a.view()).unwrap();
        for j in 0..rank {
            let dot: f64 = q.column(j).dot(&hq.column(j));
            assert!((dot.abs() - 1.0).abs() < 1e-6, "column {j}: |q·q_householder| = {dot}");
        }
    };
    check(&g, 3);
    let mut deficient = g.clone();
    deficient.column_mut(3).fill(0.0);
    let c1 = deficient.column(1).to_owned();
    deficient.column_mut(5).assign(&c1);
    check(&deficient, 3);
}

// ---------------------------------------------------------------- symmetric eigen

fn check_eigen<T: Real>(b64: &Array2<f64>) -> Result<(), TestCaseError> {
    let n = b64.nrows();
    let sym64 = (b64 + &b64.t()) * 0.5;
    let a: Array2<T> = from64(&sym64);
    let a64 = to64(a.view());
    let eps = T::EPS;
    let norm = fro(&a64);
    let (w, v) = symmetric_eigen(a.view()).unwrap();
    prop_assert_eq!(w.len(), n);
    prop_assert_eq!(v.dim(), (n, n));
    prop_assert!(is_col_major(&v));
    let (w, v) = (w.mapv(|x| x.to_f64()), to64(v.view()));
    for p in w.windows(2) {
        prop_assert!(p[0] <= p[1], "not ascending: {w}");
    }
    // Backward stability: V Λ Vᵀ = A + E, so A v − λ v = −E v, ‖·‖ ≤ ‖E‖.
    let av = naive(a64.view(), v.view());
    let vl = &v * &w;
    let err = max_abs_diff(&av, &vl);
    prop_assert!(err <= C * n as f64 * eps * norm, "‖AV − VΛ‖ = {err:e}");
    prop_assert!(orth_defect(&v) <= C * n as f64 * eps);
    // Values-only path: Weyl, two perturbations of size ‖E‖.
    let w2 = symmetric_eigenvalues(a.view()).unwrap().mapv(|x| x.to_f64());
    let d = (&w2 - &w).iter().fold(0.0f64, |acc, x| acc.max(x.abs()));
    prop_assert!(d <= 2.0 * C * n as f64 * eps * norm);
    Ok(())
}

proptest! {
    #[test]
    fn eigen_f64(b in (1usize..=20).prop_flat_map(|n| entries(n, n))) { check_eigen::<f64>(&b)?; }

    #[test]
    fn eigen_f32(b in (1usize..=20).prop_flat_map(|n| entries(n, n))) { check_eigen::<f32>(&b)?; }
}

#[test]
fn eigen_reads_only_the_lower_triangle() {
    // [[2, 1], [1, 2]] has eigenvalues 1 and 3; garbage (even NaN) above the diagonal
    // must not matter.
    let a = array![[2.0_f64, f64::NAN], [1.0, 2.0]];
    let w = symmetric_eigenvalues(a.view()).unwrap();
    assert!((w[0] - 1.0).abs() <= 8.0 * f64::EPSILON && (w[1] - 3.0).abs() <= 8.0 * f64::EPSILON);
    let (w2, _) = symmetric_eigen(a.view()).unwrap();
    assert_eq!(w, w2);
    let e = symmetric_eigenvalues(Array2::<f32>::zeros((0, 0)).view()).unwrap();
    assert_eq!(e.len(), 0);
}

#[test]
#[should_panic(expected = "must be square")]
fn eigen_of_non_square_panics() {
    let _ = symmetric_eigen(Array2::<f64>::zeros((2, 3)).view());
}

// ---------------------------------------------------------------- symmetric indefinite

proptest! {
    /// `A = Q diag(μ) Qᵀ` with signs and magnitudes `|μ| ∈ [0.1, 2]` fixed by
    /// construction: the Bunch–Kaufman inertia is exact (a backward error of
    /// `ρ·C·n·ε·‖A‖`, growth `ρ` < 10 at these sizes, is far below 0.1), the solve
    /// residual is within that backward error times `‖x‖`, and the symmetric product
    /// `Qᵀ·(diag(μ)·Q)` equals the full one.
    #[test]
    fn symmetric_factor_inertia_and_solve(
        (n, signs, mags, q) in (1usize..=20).prop_flat_map(|n| (
            Just(n),
            proptest::collection::vec(proptest::bool::ANY, n),
            proptest::collection::vec(0.1f64..2.0, n),
            entries(n, n),
        )),
    ) {
        let q = orthonormalize(q.view());
        let mu: Vec<f64> = signs.iter().zip(&mags).map(|(&p, &m)| if p { m } else { -m }).collect();
        let mut qm = q.t().to_owned();
        for (mut row, &m) in qm.rows_mut().into_iter().zip(&mu) {
            row *= m;
        }
        let a = naive(q.view(), qm.view());
        let f = SymmetricFactor::new(a.view()).unwrap();
        let positive = signs.iter().filter(|&&p| p).count();
        prop_assert_eq!(f.inertia(), Inertia { positive, negative: n - positive, zero: 0 });
        let b = Array1::from_iter((0..n).map(|i| (i as f64 * 0.37).sin()));
        let x = f.solve(b.view());
        let r = a.dot(&x) - &b;
        let rn = r.dot(&r).sqrt();
        let bound = 10.0 * C * n as f64 * f64::EPSILON * fro(&a) * x.dot(&x).sqrt();
        prop_assert!(rn <= bound, "residual {rn:e} > {bound:e}");
        let sym = matmul_symmetric(q.view(), qm.view());
        let full = matmul(q.view(), qm.view());
        // The same dot products in both (lower triangle), mirrored above it.
        prop_assert!(max_abs_diff(&sym, &full) <= 2.0 * C * n as f64 * f64::EPSILON * fro(&a));
    }
}

#[test]
fn lower_update_touches_only_the_lower_triangle() {
    // G + X·D·Xᵀ on the lower triangle; NaN above the diagonal stays as it was, unread.
    let x = Array2::from_shape_fn((5, 3), |(i, j)| (i * 3 + j) as f64 * 0.25 - 1.0);
    let mut signed = x.clone();
    signed.column_mut(2).mapv_inplace(|v| -v);
    let mut g =
        Array2::from_shape_fn((5, 5), |(i, j)| if i >= j { (i + j) as f64 } else { f64::NAN });
    let expected =
        naive(x.view(), signed.t()) * 2.0 + g.mapv(|v| if v.is_nan() { 0.0 } else { v * 0.5 });
    matmul_lower_into(2.0, x.view(), signed.t(), 0.5, g.view_mut());
    for i in 0..5 {
        for j in 0..5 {
            if i >= j {
                // A 3-term dot product and one scaling: exact to a few ulps of the entries.
                assert!((g[[i, j]] - expected[[i, j]]).abs() <= 1e-14, "({i}, {j})");
            } else {
                assert!(g[[i, j]].is_nan(), "({i}, {j}) written");
            }
        }
    }
}

#[test]
fn symmetric_factor_counts_zeros_and_reads_only_the_lower_triangle() {
    let a = array![[1.0, f64::NAN, 0.0], [0.0, 0.0, f64::NAN], [0.0, 0.0, -2.0]];
    let f = SymmetricFactor::new(a.view()).unwrap();
    assert_eq!(f.inertia(), Inertia { positive: 1, negative: 1, zero: 1 });
    // [[0, 1], [1, 0]] needs a 2×2 pivot: eigenvalues ±1.
    let b = array![[0.0, 1.0], [1.0, 0.0]];
    let g = SymmetricFactor::new(b.view()).unwrap();
    assert_eq!(g.inertia(), Inertia { positive: 1, negative: 1, zero: 0 });
    assert_eq!(g.solve(array![2.0, 3.0].view()), array![3.0, 2.0]);
    let bad = array![[1.0, 0.0], [f64::INFINITY, 1.0]];
    assert!(matches!(SymmetricFactor::new(bad.view()), Err(Error::NonFinite { .. })));
}

// ---------------------------------------------------------------- pseudo-inverse

proptest! {
    #[test]
    fn pinv_penrose_conditions(a in matrix(20)) {
        let (m, n) = a.dim();
        let dim = m.max(n) as f64;
        let eps = f64::EPSILON;
        let (p, rank) = pseudo_inverse(a.view(), None).unwrap();
        prop_assert_eq!(p.dim(), (n, m));
        prop_assert!(is_col_major(&p));
        let s = singular_values(a.view()).unwrap();
        // The rank is the count above the documented default cutoff.
        let cutoff = dim * eps * s[0];
        prop_assert_eq!(rank, s.iter().filter(|&&x| x > cutoff).count());
        if rank == 0 {
            prop_assert!(p.iter().all(|&x| x == 0.0));
            return Ok(());
        }
        // A⁺ is the exact pseudo-inverse of a nearby Ã = A + E (‖E‖ ≤ C·dim·ε·‖A‖, plus
        // the products, same order). Then, with κ = σ1/σ_rank and ‖A⁺‖ = 1/σ_rank:
        //   ‖A A⁺ A − A‖ ≲ 4‖E‖                         (κ-free),
        //   ‖A⁺ A A⁺ − A⁺‖ ≲ ‖E‖·‖A⁺‖² = (‖E‖/‖A‖)·κ·‖A⁺‖,
        //   asymmetry of A A⁺ and A⁺ A ≲ 2‖E‖·‖A⁺‖ = 2(‖E‖/‖A‖)·κ.
        let norm = fro(&a);
        let rel = C * dim * eps;
        let kappa = s[0] / s[rank - 1];
        let norm_p = 1.0 / s[rank - 1];
        let ap = naive(a.view(), p.view());
        let pa = naive(p.view(), a.view());
        let apa = naive(ap.view(), a.view());
        let pap = naive(pa.view(), p.view());
        let e1 = max_abs_diff(&apa, &a);
        let e2 = max_abs_diff(&pap, &p);
        let e3 = max_abs_diff(&ap, &ap.t().to_owned());
        let e4 = max_abs_diff(&pa, &pa.t().to_owned());
        // The check's own products round too: A·A⁺ has terms up to ‖A‖‖A⁺‖ = κ, so forming
        // A A⁺ A in f64 adds up to rel·κ·‖A‖ (a 2×2 with κ ≈ 9000 showed 3·10⁻¹⁴ here).
        prop_assert!(e1 <= 4.0 * rel * norm * (1.0 + kappa), "A A⁺ A − A: {e1:e}, κ = {kappa}");
        prop_assert!(e2 <= 4.0 * rel * kappa * norm_p, "A⁺ A A⁺ − A⁺: {e2:e}, κ = {kappa}");
        prop_assert!(e3 <= 4.0 * rel * kappa, "(A A⁺)ᵀ ≠ A A⁺: {e3:e}, κ = {kappa}");
        prop_assert!(e4 <= 4.0 * rel * kappa, "(A⁺ A)ᵀ ≠ A⁺ A: {e4:e}, κ = {kappa}");
    }

    #[test]
    fn pinv_finds_the_rank_of_a_known_rank_matrix(k in known_rank(20, false)) {
        // σ_1..σ_r ∈ [1, 2]; the exact zeros beyond r come out of the SVD at most
        // ‖E‖ ≤ C·20·ε·‖A‖_F ≈ 2e-13 (Weyl), so any rcond between ~1e-12 and 0.5 must
        // give rank r. 1e-8 sits well inside that window.
        let (_, rank) = pseudo_inverse(k.a.view(), Some(1e-8)).unwrap();
        prop_assert_eq!(rank, k.sigma.len());
    }
}

#[test]
fn pinv_rejects_bad_rcond_and_handles_zero() {
    let a = array![[1.0_f64, 2.0], [3.0, 4.0]];
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(pseudo_inverse(a.view(), Some(bad)), Err(Error::InvalidParameter { .. })));
    }
    let (p, rank) = pseudo_inverse(Array2::<f32>::zeros((3, 2)).view(), None).unwrap();
    assert_eq!((p.dim(), rank), ((2, 3), 0));
    assert!(p.iter().all(|&x| x == 0.0));
    // diag(2, 1e-20): the tiny value is below the cutoff, so rank 1 and A⁺ = diag(½, 0).
    let d = Array2::from_diag(&array![2.0_f64, 1e-20]);
    let (p, rank) = pseudo_inverse(d.view(), None).unwrap();
    assert_eq!(rank, 1);
    assert!((p[(0, 0)] - 0.5).abs() <= 4.0 * f64::EPSILON && p[(1, 1)] == 0.0);
}

// ---------------------------------------------------------------- least squares

/// `(AᵀA) x = Aᵀb` by Cholesky, written out here so the check does not use the crate.
fn normal_equations(a: &Array2<f64>, b: &Array2<f64>) -> Array2<f64> {
    let g = naive(a.t(), a.view());
    let mut x = naive(a.t(), b.view());
    let n = g.nrows();
    let mut l = Array2::<f64>::zeros((n, n));
    for j in 0..n {
        let d = g[(j, j)] - (0..j).map(|k| l[(j, k)] * l[(j, k)]).sum::<f64>();
        l[(j, j)] = d.sqrt();
        for i in (j + 1)..n {
            l[(i, j)] =
                (g[(i, j)] - (0..j).map(|k| l[(i, k)] * l[(j, k)]).sum::<f64>()) / l[(j, j)];
        }
    }
    for mut col in x.columns_mut() {
        for i in 0..n {
            col[i] = (col[i] - (0..i).map(|k| l[(i, k)] * col[k]).sum::<f64>()) / l[(i, i)];
        }
        for i in (0..n).rev() {
            col[i] = (col[i] - ((i + 1)..n).map(|k| l[(k, i)] * col[k]).sum::<f64>()) / l[(i, i)];
        }
    }
    x
}

proptest! {
    #[test]
    fn least_squares_matches_normal_equations(
        (k, b) in known_rank(20, true).prop_flat_map(|k| {
            let m = k.a.nrows();
            (Just(k), (1usize..=4).prop_flat_map(move |nrhs| entries(m, nrhs)))
        })
    ) {
        let (m, n) = k.a.dim();
        let x = solve_least_squares(k.a.view(), b.view()).unwrap();
        prop_assert_eq!(x.dim(), (n, b.ncols()));
        prop_assert!(is_col_major(&x));
        let x_ne = normal_equations(&k.a, &b);
        // κ ≤ 2 by construction and σmin ≥ 1. Both solvers are backward stable in their
        // own sense; their forward errors are ≲ C·dim·ε·κ²·‖b‖/σmin (the κ² term of the
        // normal equations dominates QR's κ + κ²‖r‖/(‖A‖‖x‖)).
        let kappa = k.sigma[0] / k.sigma[n - 1];
        let tol = C * m.max(n) as f64 * f64::EPSILON * kappa * kappa * fro(&b) / k.sigma[n - 1];
        let d = max_abs_diff(&x, &x_ne);
        prop_assert!(d <= tol, "‖x_qr − x_ne‖ = {d:e} > {tol:e}");
    }
}

#[test]
fn least_squares_exact_and_rank_deficient() {
    // Consistent overdetermined system: x = [1, -2] exactly recovered.
    let a = array![[1.0_f64, 0.0], [0.0, 1.0], [1.0, 1.0]];
    let b = array![[1.0], [-2.0], [-1.0]];
    let x = solve_least_squares(a.view(), b.view()).unwrap();
    assert!(
        (x[(0, 0)] - 1.0).abs() <= 8.0 * f64::EPSILON
            && (x[(1, 0)] + 2.0).abs() <= 8.0 * f64::EPSILON
    );
    // Duplicated column: rank 1 of 2.
    let dup = array![[1.0_f64, 1.0], [2.0, 2.0], [3.0, 3.0]];
    assert_eq!(
        solve_least_squares(dup.view(), b.view()),
        Err(Error::RankDeficient { what: "solve_least_squares", rank: 1, needed: 2 })
    );
    // Wide: rank ≤ m < n.
    let wide = Array2::<f32>::ones((2, 3));
    let b2 = Array2::<f32>::ones((2, 1));
    assert!(matches!(
        solve_least_squares(wide.view(), b2.view()),
        Err(Error::RankDeficient { rank: 2, needed: 3, .. })
    ));
    // No right-hand sides is fine.
    let x = solve_least_squares(a.view(), Array2::<f64>::zeros((3, 0)).view()).unwrap();
    assert_eq!(x.dim(), (2, 0));
}

#[test]
#[should_panic(expected = "b has 2 rows")]
fn least_squares_with_wrong_rhs_rows_panics() {
    let a = Array2::<f64>::eye(3);
    let _ = solve_least_squares(a.view(), Array2::<f64>::zeros((2, 1)).view());
}

// ---------------------------------------------------------------- matmul

/// Rigorous forward bound of `c = α·A·B + β·C₀` in precision `eps`: every entry is a
/// dot product of length k plus one more term, so `|ĉ − c| ≤ γ_{k+2}·(|α||A||B| + |β||C₀|)`
/// with `γ_j = j·ε/(1 − j·ε)`, whatever the summation order or use of FMA.
fn gemm_bound(
    a: &Array2<f64>,
    b: &Array2<f64>,
    c0: &Array2<f64>,
    alpha: f64,
    beta: f64,
    eps: f64,
) -> Array2<f64> {
    let k = a.ncols() as f64;
    let gamma = (k + 2.0) * eps / (1.0 - (k + 2.0) * eps);
    let abs_ab = naive(a.mapv(f64::abs).view(), b.mapv(f64::abs).view());
    (abs_ab * alpha.abs() + c0.mapv(f64::abs) * beta.abs()) * gamma
}

/// One of five layouts of the same logical matrix, all views into `store`.
fn layout_view<'a>(
    store: &'a mut Vec<Array2<f64>>,
    a: &Array2<f64>,
    how: u8,
) -> ArrayView2<'a, f64> {
    let (m, n) = a.dim();
    let owned = match how {
        // column-major
        0 => {
            let mut f = Array2::zeros((m, n).f());
            f.assign(a);
            f
        }
        // row-major
        1 => a.as_standard_layout().to_owned(),
        // the transpose of a stored n×m (so the view is `x.t()`)
        2 => a.t().as_standard_layout().to_owned(),
        // every other row and column of a 2m×2n matrix
        3 => {
            let mut big = Array2::from_elem((2 * m, 2 * n), f64::NAN);
            big.slice_mut(s![..;2, ..;2]).assign(a);
            big
        }
        // reversed rows and columns (negative strides)
        _ => a.slice(s![..;-1, ..;-1]).to_owned(),
    };
    store.push(owned);
    let x = store.last().unwrap();
    match how {
        2 => x.t(),
        3 => x.slice(s![..;2, ..;2]),
        4 => x.slice(s![..;-1, ..;-1]),
        _ => x.view(),
    }
}

proptest! {
    #[test]
    fn matmul_any_layout_equals_triple_loop(
        (a, b) in (1usize..=20, 1usize..=20, 1usize..=20)
            .prop_flat_map(|(m, k, n)| (entries(m, k), entries(k, n))),
        la in 0u8..5,
        lb in 0u8..5,
    ) {
        let mut store_a = Vec::new();
        let mut store_b = Vec::new();
        let va = layout_view(&mut store_a, &a, la);
        let vb = layout_view(&mut store_b, &b, lb);
        prop_assert_eq!(va, a.view());
        let c = matmul(va, vb);
        prop_assert!(is_col_major(&c));
        let want = naive(a.view(), b.view());
        let zero = Array2::zeros(want.dim());
        let bound = gemm_bound(&a, &b, &zero, 1.0, 0.0, f64::EPSILON);
        for ((&x, &y), &t) in c.iter().zip(want.iter()).zip(bound.iter()) {
            prop_assert!((x - y).abs() <= t, "{x} vs {y}, bound {t:e}");
        }
        // f32 with the f32 bound (the reference stays f64 on the rounded inputs).
        let (a32, b32): (Array2<f32>, Array2<f32>) = (from64(&a), from64(&b));
        let (a32r, b32r) = (to64(a32.view()), to64(b32.view()));
        let c32 = matmul(a32.t().t(), b32.view());
        let want32 = naive(a32r.view(), b32r.view());
        let bound32 = gemm_bound(&a32r, &b32r, &zero, 1.0, 0.0, f64::from(f32::EPSILON));
        for ((&x, &y), &t) in c32.iter().zip(want32.iter()).zip(bound32.iter()) {
            prop_assert!((f64::from(x) - y).abs() <= t, "f32: {x} vs {y}, bound {t:e}");
        }
    }

    #[test]
    fn matmul_into_alpha_beta_strided_output(
        (a, b, c0) in (1usize..=20, 1usize..=20, 1usize..=20)
            .prop_flat_map(|(m, k, n)| (entries(m, k), entries(k, n), entries(m, n))),
        alpha in -2.0f64..=2.0,
        beta in prop_oneof![Just(0.0), Just(1.0), -2.0f64..=2.0],
        transposed_out in any::<bool>(),
    ) {
        let (m, n) = c0.dim();
        // Output: either every other column of a wider matrix, or a transposed view.
        let mut big = Array2::from_elem((m, 2 * n), 7.0);
        let mut bigt = Array2::from_elem((n, m), 7.0);
        let got = if transposed_out {
            bigt.view_mut().reversed_axes().assign(&c0);
            matmul_into(alpha, a.t().t(), b.view(), beta, bigt.view_mut().reversed_axes());
            bigt.t().to_owned()
        } else {
            big.slice_mut(s![.., ..;2]).assign(&c0);
            matmul_into(alpha, a.view(), b.t().t(), beta, big.slice_mut(s![.., ..;2]));
            // the untouched columns in between stay as they were
            prop_assert!(big.slice(s![.., 1..;2]).iter().all(|&x| x == 7.0));
            big.slice(s![.., ..;2]).to_owned()
        };
        let want = naive(a.view(), b.view()) * alpha + &c0 * beta;
        let bound = gemm_bound(&a, &b, &c0, alpha, beta, f64::EPSILON);
        for ((&x, &y), &t) in got.iter().zip(want.iter()).zip(bound.iter()) {
            prop_assert!((x - y).abs() <= t, "{x} vs {y}, bound {t:e}");
        }
    }
}

#[test]
fn matmul_edge_cases() {
    // beta = 0 does not read C: a NaN there must not propagate.
    let a = array![[1.0_f64, 2.0], [3.0, 4.0]];
    let mut c = Array2::from_elem((2, 2), f64::NAN);
    matmul_into(1.0, a.view(), a.view(), 0.0, c.view_mut());
    assert_eq!(c, array![[7.0, 10.0], [15.0, 22.0]]);
    // Inner dimension 0: A·B = 0, so C ← β·C.
    let e1 = Array2::<f64>::zeros((2, 0));
    let e2 = Array2::<f64>::zeros((0, 3));
    assert_eq!(matmul(e1.view(), e2.view()), Array2::<f64>::zeros((2, 3)));
    let mut c = Array2::from_elem((2, 3), 2.0);
    matmul_into(5.0, e1.view(), e2.view(), 0.5, c.view_mut());
    assert_eq!(c, Array2::from_elem((2, 3), 1.0));
    // Empty output.
    assert_eq!(matmul(e2.t(), e2.view()).dim(), (3, 3));
    assert_eq!(matmul(e2.view(), Array2::<f64>::zeros((3, 0)).view()).dim(), (0, 0));
    // A broadcast (zero-stride) operand: every row of A is [1, 2].
    let row = array![1.0_f32, 2.0];
    let ab = row.broadcast((3, 2)).unwrap();
    let b = array![[1.0_f32, 0.0], [0.0, 1.0]];
    assert_eq!(matmul(ab, b.view()), array![[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]]);
}

#[test]
#[should_panic(expected = "inner dimensions differ")]
fn matmul_shape_mismatch_panics() {
    let _ = matmul(Array2::<f64>::zeros((2, 3)).view(), Array2::<f64>::zeros((2, 3)).view());
}

#[test]
#[should_panic(expected = "shapes do not agree")]
fn matmul_into_shape_mismatch_panics() {
    let a = Array2::<f32>::zeros((2, 3));
    let b = Array2::<f32>::zeros((3, 4));
    let mut c = Array2::<f32>::zeros((2, 3));
    matmul_into(1.0, a.view(), b.view(), 0.0, c.view_mut());
}

// ---------------------------------------------------------------- randomized SVD

fn check_rsvd<T: Real>(
    k: &Known,
    oversample: usize,
    power: usize,
    seed: u64,
) -> Result<(), TestCaseError> {
    let a: Array2<T> = from64(&k.a);
    let (m, n) = a.dim();
    let r = k.sigma.len();
    let svd = truncated_svd_randomized(a.view(), r, oversample, power, seed).unwrap();
    prop_assert_eq!(svd.u.dim(), (m, r));
    prop_assert_eq!(svd.s.len(), r);
    prop_assert_eq!(svd.v.dim(), (n, r));
    prop_assert!(is_col_major(&svd.u) && is_col_major(&svd.v));
    // With exact rank r and at least one power iteration the range is captured to
    // rounding (the components outside range(A) are damped to ~ε‖A‖ whatever Ω is), so
    // the result is a backward-stable SVD of A: Weyl gives |σ̂_i − σ_i| ≤ C·dim·ε·‖A‖,
    // and the reconstruction and orthonormality hold with the same bounds as thin_svd.
    let dim = m.max(n) as f64;
    let eps = T::EPS;
    let a64 = to64(a.view());
    let norm = fro(&a64);
    let s = svd.s.mapv(|x| x.to_f64());
    for (i, (&got, &want)) in s.iter().zip(k.sigma.iter()).enumerate() {
        prop_assert!((got - want).abs() <= C * dim * eps * norm, "σ_{i} = {got}, want {want}");
    }
    let (u, v) = (to64(svd.u.view()), to64(svd.v.view()));
    let rec = naive((&u * &s).view(), v.t());
    prop_assert!(max_abs_diff(&rec, &a64) <= C * dim * eps * norm);
    prop_assert!(orth_defect(&u) <= C * dim * eps && orth_defect(&v) <= C * dim * eps);
    Ok(())
}

proptest! {
    #[test]
    fn randomized_svd_recovers_exact_low_rank_f64(
        k in known_rank(20, false), oversample in 0usize..=5, power in 1usize..=2, seed in any::<u64>()
    ) {
        check_rsvd::<f64>(&k, oversample, power, seed)?;
    }

    #[test]
    fn randomized_svd_recovers_exact_low_rank_f32(
        k in known_rank(20, false), oversample in 0usize..=5, power in 1usize..=2, seed in any::<u64>()
    ) {
        check_rsvd::<f32>(&k, oversample, power, seed)?;
    }
}

#[test]
fn randomized_svd_is_seeded_and_validates_k() {
    let a = Array2::from_shape_fn((30, 12), |(i, j)| ((i * 7 + j * 3) % 11) as f64 - 5.0);
    let x = truncated_svd_randomized(a.view(), 3, 4, 1, 42).unwrap();
    let y = truncated_svd_randomized(a.view(), 3, 4, 1, 42).unwrap();
    assert_eq!(x, y);
    // Interlacing: the result holds the singular values of QᵀA with ‖Q‖ = 1, so each is
    // at most the true one (up to the backward error of the small SVD and products).
    let s = singular_values(a.view()).unwrap();
    let tol = C * 30.0 * f64::EPSILON * fro(&a);
    for i in 0..3 {
        assert!(x.s[i] <= s[i] + tol, "σ̂_{i} = {} > σ_{i} = {}", x.s[i], s[i]);
    }
    let z = truncated_svd_randomized(a.view(), 3, 4, 1, 43).unwrap();
    assert_ne!(x.u, z.u, "a different seed draws a different Ω");
    for k in [0, 13] {
        assert!(matches!(
            truncated_svd_randomized(a.view(), k, 4, 1, 0),
            Err(Error::InvalidParameter { .. })
        ));
    }
}

#[test]
fn randomized_svd_with_a_full_sketch_is_the_exact_truncated_svd() {
    // k + oversample ≥ min(m, n): the sketch would span all 12 columns, so the exact thin
    // SVD is returned (truncated), bit for bit what thin_svd gives, and column-major.
    let a = Array2::from_shape_fn((40, 12).f(), |(i, j)| ((i * 5 + j * j) % 13) as f32 - 6.0);
    let exact = thin_svd(a.view()).unwrap();
    let x = truncated_svd_randomized(a.view(), 5, 7, 3, 1).unwrap();
    assert_eq!(x.s, exact.s.slice(ndarray::s![..5]));
    assert_eq!(x.u, exact.u.slice(ndarray::s![.., ..5]));
    assert_eq!(x.v, exact.v.slice(ndarray::s![.., ..5]));
    assert!(is_col_major(&x.u) && is_col_major(&x.v));
}

// ---------------------------------------------------------------- non-finite input

#[test]
fn non_finite_input_is_an_error() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut a = Array2::<f64>::eye(4);
        a[(2, 1)] = bad;
        let is_nf = |e: Error| matches!(e, Error::NonFinite { row: 2, col: 1, .. });
        assert!(is_nf(thin_svd(a.view()).unwrap_err()));
        assert!(is_nf(singular_values(a.view()).unwrap_err()));
        assert!(is_nf(condition_number(a.view()).unwrap_err()));
        assert!(is_nf(thin_qr(a.view()).unwrap_err()));
        assert!(is_nf(symmetric_eigen(a.view()).unwrap_err()));
        assert!(is_nf(symmetric_eigenvalues(a.view()).unwrap_err()));
        assert!(is_nf(pseudo_inverse(a.view(), None).unwrap_err()));
        assert!(is_nf(solve_least_squares(a.view(), Array2::eye(4).view()).unwrap_err()));
        assert!(is_nf(solve_least_squares(Array2::eye(4).view(), a.view()).unwrap_err()));
        assert!(is_nf(truncated_svd_randomized(a.view(), 2, 1, 1, 0).unwrap_err()));
    }
    let mut a = Array2::<f32>::ones((3, 5));
    a[(0, 4)] = f32::NAN;
    let e = thin_svd(a.view()).unwrap_err();
    assert!(matches!(e, Error::NonFinite { row: 0, col: 4, .. }), "{e}");
    assert!(e.to_string().contains("thin_svd"), "{e}");
}

// ---------------------------------------------------------------- tall f32 (faer 0.24 QR)

/// A tall f32 matrix with one dominant component: faer's own f32 QR loses everything
/// after the second column here (examples/qr_f32_probe.rs); ours runs it in f64. The
/// results must agree with the f64 decompositions of the same values to f32 rounding of
/// the outputs (relative to σ₁ = ‖A‖₂, times a small constant for the products).
#[test]
fn tall_f32_decompositions_match_f64() {
    let (m, n) = (6000, 40);
    let a = Array2::<f32>::from_shape_fn((m, n).f(), |(i, j)| {
        let h = (i.wrapping_mul(2654435761) ^ j.wrapping_mul(40503)) % 1000;
        -5.0 + 0.01 * (i % 7) as f32 + 1e-4 * h as f32 * (1.0 + j as f32 / 20.0)
    });
    let a64 = a.mapv(f64::from);
    let s64 = singular_values(a64.view()).unwrap();
    let tol = 16.0 * f64::from(f32::EPSILON) * s64[0];
    assert!(s64[n - 1] > 100.0 * tol, "the test matrix has full rank well above rounding");
    let s32 = singular_values(a.view()).unwrap();
    let svd = thin_svd(a.view()).unwrap();
    for i in 0..n {
        assert!((f64::from(s32[i]) - s64[i]).abs() <= tol, "σ{i}: {} vs {}", s32[i], s64[i]);
        assert!(
            (f64::from(svd.s[i]) - s64[i]).abs() <= tol,
            "thin σ{i}: {} vs {}",
            svd.s[i],
            s64[i]
        );
    }
    let (q, r) = thin_qr(a.view()).unwrap();
    let (_, r64) = thin_qr(a64.view()).unwrap();
    for i in 0..n {
        assert!((f64::from(r[[i, i]]).abs() - r64[[i, i]].abs()).abs() <= tol, "R{i}{i}");
    }
    // Q·R reproduces A, and orthonormalize spans A's columns.
    let qr = naive(to64(q.view()).view(), to64(r.view()).view());
    assert!(max_abs_diff(&qr, &a64) <= tol);
    let o = to64(orthonormalize(a.view()).view());
    let residual = &a64 - &naive(o.view(), naive(o.t(), a64.view()).view());
    assert!(fro(&residual) <= tol * (n as f64).sqrt());
}
