//! Dense matrix products.

use ndarray::{Array2, ArrayView2, ArrayViewMut2, ShapeBuilder};

use crate::Real;

/// `a · b` as a new column-major (`.f()`) array.
///
/// Accepts views with any strides, so `matmul(a.t(), y)` is a transposed GEMM with no
/// copy. Runs on the global rayon pool (faer `Par::rayon(0)`); with the `openblas`
/// feature it goes through ndarray's BLAS `.dot()` instead (system OpenBLAS).
///
/// # Panics
/// If `a.ncols() != b.nrows()`.
#[track_caller]
pub fn matmul<T: Real>(a: ArrayView2<'_, T>, b: ArrayView2<'_, T>) -> Array2<T> {
    let (m, k) = a.dim();
    let (k2, n) = b.dim();
    assert!(k == k2, "matmul: inner dimensions differ: a is {m}×{k}, b is {k2}×{n}");
    let mut c = Array2::<T>::zeros((m, n).f());
    gemm(T::one(), a, b, T::zero(), c.view_mut());
    c
}

/// `a · b` for a tall, narrow result (data · basis), in whichever layout faer's GEMM
/// writes faster: column-major below [`TALL_ROW_MAJOR_FROM`] rows, row-major (standard
/// layout) from there. Every function of this crate takes either.
///
/// The threshold comes from `examples/rsvd_steps.rs` (docs/measurements.md, "Linear
/// algebra kernels").
///
/// # Panics
/// If `a.ncols() != b.nrows()`.
#[track_caller]
pub fn matmul_tall<T: Real>(a: ArrayView2<'_, T>, b: ArrayView2<'_, T>) -> Array2<T> {
    if a.nrows() >= TALL_ROW_MAJOR_FROM {
        matmul(b.t(), a.t()).reversed_axes()
    } else {
        matmul(a, b)
    }
}

/// Rows from which [`matmul_tall`] writes its result row-major.
pub const TALL_ROW_MAJOR_FROM: usize = 20_000;

/// `a · b` for a product known to be symmetric (such as `Wᵀ·(F·W)` with `F` diagonal):
/// only the lower triangle is computed ([`matmul_lower_into`], half the flops), then
/// mirrored. Column-major.
///
/// # Panics
/// If the shapes do not agree or the product is not square.
#[track_caller]
pub fn matmul_symmetric<T: Real>(a: ArrayView2<'_, T>, b: ArrayView2<'_, T>) -> Array2<T> {
    let (m, n) = (a.nrows(), b.ncols());
    let mut c = Array2::<T>::zeros((m, n).f());
    matmul_lower_into(T::one(), a, b, T::zero(), c.view_mut());
    for j in 1..n {
        for i in 0..j {
            c[[i, j]] = c[[j, i]];
        }
    }
    c
}

/// The lower triangle (diagonal included) of `c ← alpha · a · b + beta · c`, in place;
/// the strict upper triangle of `c` is neither read nor written. For symmetric updates
/// (`G += X·D·Xᵀ`) whose consumers read only the lower triangle, such as
/// [`crate::symmetric_eigen`]: half the flops and memory traffic of [`matmul_into`].
/// faer's triangular-output GEMM on the global pool (also with the `openblas` feature).
///
/// # Panics
/// If the shapes do not agree or `c` is not square.
#[track_caller]
pub fn matmul_lower_into<T: Real>(
    alpha: T,
    a: ArrayView2<'_, T>,
    b: ArrayView2<'_, T>,
    beta: T,
    mut c: ArrayViewMut2<'_, T>,
) {
    use faer::linalg::matmul::triangular::{BlockStructure, matmul};

    use crate::view::{mat_mut, mat_ref};

    let (m, k) = a.dim();
    let (k2, n) = b.dim();
    let (m2, n2) = c.dim();
    assert!(
        k == k2 && m == n && m2 == m && n2 == n,
        "matmul_lower_into: a is {m}×{k}, b is {k2}×{n}, c is {m2}×{n2}; need a·b square and the shape of c"
    );
    let accum = if beta == T::zero() {
        faer::Accum::Replace
    } else {
        if beta != T::one() {
            for j in 0..n {
                for i in j..n {
                    c[[i, j]] *= beta;
                }
            }
        }
        faer::Accum::Add
    };
    matmul(
        mat_mut(c),
        BlockStructure::TriangularLower,
        accum,
        mat_ref(a),
        BlockStructure::Rectangular,
        mat_ref(b),
        BlockStructure::Rectangular,
        alpha,
        faer::Par::rayon(0),
    );
}

/// `c ← alpha · a · b + beta · c`, in place, any strides.
///
/// As in BLAS, when `beta == 0` the old contents of `c` are not read (a NaN there does
/// not propagate).
///
/// # Panics
/// If the shapes do not agree (`a` m×k, `b` k×n, `c` m×n).
#[track_caller]
pub fn matmul_into<T: Real>(
    alpha: T,
    a: ArrayView2<'_, T>,
    b: ArrayView2<'_, T>,
    beta: T,
    c: ArrayViewMut2<'_, T>,
) {
    let (m, k) = a.dim();
    let (k2, n) = b.dim();
    let (m2, n2) = c.dim();
    assert!(
        k == k2 && m == m2 && n == n2,
        "matmul_into: shapes do not agree: a is {m}×{k}, b is {k2}×{n}, c is {m2}×{n2}"
    );
    gemm(alpha, a, b, beta, c);
}

#[cfg(not(feature = "openblas"))]
fn gemm<T: Real>(
    alpha: T,
    a: ArrayView2<'_, T>,
    b: ArrayView2<'_, T>,
    beta: T,
    mut c: ArrayViewMut2<'_, T>,
) {
    use faer::{Accum, Par};

    use crate::view::{mat_mut, mat_ref};

    let accum = if beta == T::zero() {
        Accum::Replace
    } else {
        if beta != T::one() {
            c.mapv_inplace(|x| x * beta);
        }
        Accum::Add
    };
    faer::linalg::matmul::matmul(mat_mut(c), accum, mat_ref(a), mat_ref(b), alpha, Par::rayon(0));
}

#[cfg(feature = "openblas")]
fn gemm<T: Real>(
    alpha: T,
    a: ArrayView2<'_, T>,
    b: ArrayView2<'_, T>,
    beta: T,
    mut c: ArrayViewMut2<'_, T>,
) {
    if beta == T::zero() {
        // BLAS semantics: the old contents are not read. matrixmultiply (ndarray's
        // fallback for layouts BLAS cannot take) does the same, but make it explicit.
        c.fill(T::zero());
    }
    // ndarray dispatches f32/f64 to cblas ?gemm whenever each operand has one unit
    // stride, and falls back to matrixmultiply otherwise.
    ndarray::linalg::general_mat_mul(alpha, &a, &b, beta, &mut c);
}
