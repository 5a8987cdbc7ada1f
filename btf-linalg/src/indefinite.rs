//! Symmetric indefinite matrices: the Bunch–Kaufman factorization `P A Pᵀ = L B Lᵀ`
//! (faer's `lblt`), for inertia counts and solves without an eigendecomposition.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::lblt as bunch_kaufman;
use faer::{Col, Mat, Par};
use ndarray::{Array1, ArrayView1, ArrayView2};

use crate::Result;
use crate::view::mat_ref;

/// The signs of a symmetric matrix's eigenvalues (Sylvester's law of inertia).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Inertia {
    /// Eigenvalues > 0.
    pub positive: usize,
    /// Eigenvalues < 0.
    pub negative: usize,
    /// Eigenvalues = 0 (an exactly zero pivot).
    pub zero: usize,
}

/// The Bunch–Kaufman factorization of a symmetric (indefinite) f64 matrix: the inertia
/// from the block-diagonal factor (`1×1` and `2×2` pivots), and solves.
///
/// A factorization costs `n³/3` flops against `~4n³/3` for eigenvalues alone; the count
/// is that of a matrix within a small multiple of `ε·‖A‖` of `A` (backward stable, with
/// Bunch–Kaufman's bounded growth), as an eigensolver's count would be. Sequential: meant
/// for the small `R×R` matrices of inertia searches.
///
/// ```
/// use ndarray::array;
/// let a = array![[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, -3.0]]; // eigenvalues 3, −1, −3
/// let f = btf_linalg::SymmetricFactor::new(a.view()).unwrap();
/// assert_eq!((f.inertia().positive, f.inertia().negative), (1, 2));
/// let x = f.solve(array![3.0, 3.0, -3.0].view());
/// assert!((&x - &array![1.0, 1.0, 1.0]).iter().all(|e| e.abs() < 1e-12));
/// ```
pub struct SymmetricFactor {
    factors: Mat<f64>,
    subdiag: Col<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
}

impl SymmetricFactor {
    /// Factors `a` (square; only its lower triangle is read).
    ///
    /// # Panics
    /// If `a` is not square.
    ///
    /// # Errors
    /// [`crate::Error::NonFinite`] if the lower triangle holds NaN/∞.
    #[track_caller]
    pub fn new(a: ArrayView2<'_, f64>) -> Result<Self> {
        let n = a.nrows();
        assert!(a.ncols() == n, "SymmetricFactor: matrix must be square, got {n}×{}", a.ncols());
        crate::decomp::check_lower_finite(&a, "SymmetricFactor: a")?;
        let mut factors = Mat::<f64>::zeros(n, n);
        factors.as_mut().copy_from_triangular_lower(mat_ref(a));
        let mut subdiag = Col::<f64>::zeros(n);
        let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
        let par = Par::Seq;
        let req = bunch_kaufman::factor::cholesky_in_place_scratch::<usize, f64>(
            n,
            par,
            Default::default(),
        );
        let mut buf = MemBuffer::new(req);
        bunch_kaufman::factor::cholesky_in_place(
            factors.as_mut(),
            subdiag.as_diagonal_mut(),
            &mut perm,
            &mut perm_inv,
            par,
            MemStack::new(&mut buf),
            Default::default(),
        );
        Ok(SymmetricFactor { factors, subdiag, perm, perm_inv })
    }

    /// The inertia of `a`: the signs of the block-diagonal factor's eigenvalues (a `2×2`
    /// pivot with negative determinant holds one of each sign).
    pub fn inertia(&self) -> Inertia {
        let n = self.factors.nrows();
        let mut out = Inertia { positive: 0, negative: 0, zero: 0 };
        let mut count = |v: f64| match v.partial_cmp(&0.0) {
            Some(std::cmp::Ordering::Greater) => out.positive += 1,
            Some(std::cmp::Ordering::Less) => out.negative += 1,
            _ => out.zero += 1,
        };
        let mut i = 0;
        while i < n {
            let a = self.factors[(i, i)];
            let s = self.subdiag[i];
            if s != 0.0 && i + 1 < n {
                let b = self.factors[(i + 1, i + 1)];
                let det = a * b - s * s;
                if det < 0.0 {
                    count(1.0);
                    count(-1.0);
                } else {
                    // Both eigenvalues share the sign of the trace (or one is zero).
                    count(a + b);
                    count(if det > 0.0 { a + b } else { 0.0 });
                }
                i += 2;
            } else {
                count(a);
                i += 1;
            }
        }
        out
    }

    /// `a⁻¹ b`. A singular `a` (a zero pivot) gives non-finite entries.
    ///
    /// # Panics
    /// If `b` has the wrong length.
    #[track_caller]
    pub fn solve(&self, b: ArrayView1<'_, f64>) -> Array1<f64> {
        let n = self.factors.nrows();
        assert!(b.len() == n, "SymmetricFactor::solve: rhs has {} rows, matrix {n}", b.len());
        let mut rhs = Mat::<f64>::from_fn(n, 1, |i, _| b[i]);
        let par = Par::Seq;
        let req = bunch_kaufman::solve::solve_in_place_scratch::<usize, f64>(n, 1, par);
        let mut buf = MemBuffer::new(req);
        let perm = faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, n);
        bunch_kaufman::solve::solve_in_place(
            self.factors.as_ref(),
            self.factors.diagonal(),
            self.subdiag.as_diagonal(),
            perm,
            rhs.as_mut(),
            par,
            MemStack::new(&mut buf),
        );
        Array1::from_iter((0..n).map(|i| rhs[(i, 0)]))
    }
}
