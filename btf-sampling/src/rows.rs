//! The model's basis regrouped by direction pair, and condition numbers of row subsets.

use btf_model::{LinearModel, ModelKind};
use ndarray::{Array2, ArrayView2, ShapeBuilder};

use crate::Result;

/// The basis `U` of a model regrouped by direction pair: for pair `r = v·nL + l`, the
/// `p²` rows `t·n + r` (`t` the texel in the patch) that `I_{p²}⊗M` selects together,
/// stored contiguously (row-major, f32 as in the model).
///
/// This is a copy of the basis (`n'·k` floats): strategies read a few rows per step, and
/// gathering them from the column-major basis would touch `k` cache lines per row.
#[derive(Debug, Clone)]
pub struct PairRows {
    kind: ModelKind,
    texels: usize,
    k: usize,
    n: usize,
    light_count: usize,
    view_count: usize,
    data: Vec<f32>,
}

impl PairRows {
    /// Regroups the basis of `model`.
    pub fn new(model: &dyn LinearModel) -> Self {
        let u = model.basis();
        let kind = model.kind();
        let texels = kind.texels_per_column();
        let (light_count, view_count) = (model.lights().len(), model.views().len());
        let n = light_count * view_count;
        let k = u.ncols();
        debug_assert_eq!(u.nrows(), texels * n);
        let mut data = vec![0.0f32; texels * n * k];
        // Column by column (the basis is column-major); row i = t·n + r goes to block r, row t.
        for (j, col) in u.columns().into_iter().enumerate() {
            for (i, &x) in col.iter().enumerate() {
                let (t, r) = (i / n, i % n);
                data[(r * texels + t) * k + j] = x;
            }
        }
        PairRows { kind, texels, k, n, light_count, view_count, data }
    }

    /// ABRDF or ABTF.
    pub fn kind(&self) -> ModelKind {
        self.kind
    }
    /// Rows per pair, `p²` (1 for ABRDF).
    pub fn texels(&self) -> usize {
        self.texels
    }
    /// Number of basis vectors `k`.
    pub fn components(&self) -> usize {
        self.k
    }
    /// Number of direction pairs `n = nL·nV`.
    pub fn pairs(&self) -> usize {
        self.n
    }
    /// `nL`.
    pub fn light_count(&self) -> usize {
        self.light_count
    }
    /// `nV`.
    pub fn view_count(&self) -> usize {
        self.view_count
    }

    /// The `p²×k` block of pair `r`, row-major.
    #[inline]
    pub fn block(&self, r: usize) -> &[f32] {
        let len = self.texels * self.k;
        &self.data[r * len..(r + 1) * len]
    }

    /// All rows as one row-major `(n·p²)×k` view, row `r·p² + t` = texel `t` of pair `r`.
    pub fn all_rows(&self) -> ArrayView2<'_, f32> {
        ArrayView2::from_shape((self.n * self.texels, self.k), &self.data[..])
            .unwrap_or_else(|_| unreachable!())
    }

    /// The block of pair `r` as a `p²×k` view.
    pub fn block_view(&self, r: usize) -> ArrayView2<'_, f32> {
        ArrayView2::from_shape((self.texels, self.k), self.block(r))
            .unwrap_or_else(|_| unreachable!())
    }

    /// `(I_{p²}⊗M) U` for the pairs `rows`, in f64: `|rows|·p² × k`, column-major, row
    /// `i·p² + t` holding texel `t` of pair `rows[i]`.
    pub fn gather(&self, rows: &[usize]) -> Array2<f64> {
        let mut x = Array2::<f64>::zeros((rows.len() * self.texels, self.k).f());
        for (i, &r) in rows.iter().enumerate() {
            let b = self.block(r);
            for t in 0..self.texels {
                let src = &b[t * self.k..(t + 1) * self.k];
                let mut dst = x.row_mut(i * self.texels + t);
                for (d, &s) in dst.iter_mut().zip(src) {
                    *d = f64::from(s);
                }
            }
        }
        x
    }

    /// The Gram matrix `((I⊗M)U)ᵀ((I⊗M)U)` of the pairs `rows`, `k×k` in f64.
    pub fn gram(&self, rows: &[usize]) -> Array2<f64> {
        let x = self.gather(rows);
        btf_linalg::matmul(x.t(), x.view())
    }

    /// `κ((I⊗M)U)` from the singular values of the gathered rows, in f64 (the naive
    /// reference: one SVD of a `|rows|·p² × k` matrix).
    ///
    /// # Errors
    /// A linear-algebra failure (no convergence).
    pub fn kappa_svd(&self, rows: &[usize]) -> Result<f64> {
        let x = self.gather(rows);
        if x.nrows() < self.k {
            return Ok(f64::INFINITY);
        }
        Ok(btf_linalg::condition_number(x.view())?)
    }

    /// `κ` from the eigenvalues of the Gram matrix of `rows`: `sqrt(λmax/λmin)`.
    ///
    /// # Errors
    /// A linear-algebra failure.
    pub fn kappa_gram(&self, rows: &[usize]) -> Result<f64> {
        kappa_of_gram(self.gram(rows).view())
    }
}

/// `sqrt(λmax/λmin)` of a symmetric positive semi-definite Gram matrix; `+∞` when
/// `λmin ≤ 0` (rank deficient to rounding).
///
/// # Errors
/// A linear-algebra failure.
pub fn kappa_of_gram(g: ArrayView2<'_, f64>) -> Result<f64> {
    let w = btf_linalg::symmetric_eigenvalues(g)?;
    Ok(kappa_from_extremes(w[0], w[w.len() - 1]))
}

/// `sqrt(λmax/λmin)`, `+∞` when `λmin ≤ 0`.
pub(crate) fn kappa_from_extremes(lmin: f64, lmax: f64) -> f64 {
    if lmin <= 0.0 { f64::INFINITY } else { (lmax / lmin).sqrt() }
}
