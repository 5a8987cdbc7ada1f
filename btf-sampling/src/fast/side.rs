//! The search start of one extreme eigenvalue, kept across the steps of the fast tracker:
//! a subspace of tracked Ritz vectors updated by Woodbury solves at a fixed shift.

use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, s};

use super::inertia::{apply_to_columns, scale_rows};
use crate::Result;

/// Eigenvectors of the current `T` each side tracks for its search start.
pub(super) const TRACKED: usize = 32;

/// The search start of one extreme, kept across steps: `λmin` of `T = Λ + P D_P Pᵀ`
/// (the current selection in the eigenbasis of the last rebase) for the low side, the
/// same on `−T` for the high side.
///
/// A proposal adds `N D_N Nᵀ` (the `2p²` new columns of `W`). An eigenvector of
/// `T + N D_N Nᵀ` with eigenvalue θ lies in `(T − θ)⁻¹ span(N)`; near the bottom of the
/// spectrum that is, up to `O(|θ − σc| / gap)`, the span of `T`'s lowest eigenvectors
/// plus `(T − σc)⁻¹N` for a fixed shift `σc` just below the spectrum. So the side keeps
/// `Y` (k×32, orthonormal: the lowest Ritz vectors of `T`, starting as the unit vectors of
/// the 32 smallest `λᵢ` at a rebase) and `TY`, and solves with `T − σc` by Woodbury from
/// `Z_P = (Λ − σc)⁻¹P` and `S_P⁻¹`, `S_P = D_P + Pᵀ(Λ − σc)⁻¹P`, grown by a border per
/// accept.
/// The start of a proposal is the lowest Ritz vector of the new matrix on
/// `[Y, orth((T − σc)⁻¹N ⊥ Y)]` (32 + 2p² columns), and an accepted proposal's Ritz
/// vectors become the new `Y`. Every step costs `O(k·R·p²)` instead of a `k×R` QR and
/// three `k×R×R` products; the start need not be exact (the search certifies).
pub(super) struct Side {
    /// `1/(λᵢ − σc)`, all positive (σc is below every `λᵢ` of this side).
    inv: Vec<f64>,
    /// `Z_P = (Λ − σc)⁻¹P`, k × pending.
    zp: Array2<f64>,
    /// `S_P(σc)⁻¹`, pending × pending.
    sp_inv: Array2<f64>,
    /// The tracked basis `Y` and `T·Y`, k × TRACKED.
    y: Array2<f64>,
    ty: Array2<f64>,
    /// The last proposal's pieces, for `commit`.
    last: Option<SideProposal>,
}

struct SideProposal {
    /// `[Y, Q_N]` and the new matrix times it.
    basis: Array2<f64>,
    t_basis: Array2<f64>,
    /// The lowest `TRACKED` Ritz vectors, in `basis` coordinates.
    ritz: Array2<f64>,
    /// `(Λ − σc)⁻¹N` and `Z_Pᵀ N` (the border of `S_P`).
    f_n: Array2<f64>,
    zp_t_n: Array2<f64>,
}

impl Side {
    /// The side right after a rebase: `T = Λ` (this side's `λ`, indices ascending in
    /// `order`), `Y` the unit vectors of the smallest `λᵢ`.
    pub(super) fn new(lambda: &[f64], order: &[usize]) -> Self {
        let k = lambda.len();
        let (low, spread) = (lambda[order[0]], lambda[order[TRACKED - 1]] - lambda[order[0]]);
        let scale = lambda[order[0]].abs().max(lambda[order[k - 1]].abs());
        // Below the spectrum by a fraction of the tracked cluster's width: T − σc stays
        // positive definite while λmin rises, and (T − σc)⁻¹ resolves the cluster.
        let shift = low - 0.05 * spread - 64.0 * f64::EPSILON * scale.max(f64::MIN_POSITIVE);
        let inv = lambda.iter().map(|&l| 1.0 / (l - shift)).collect();
        let mut y = Array2::<f64>::zeros((k, TRACKED).f());
        let mut ty = Array2::<f64>::zeros((k, TRACKED).f());
        for (j, &i) in order[..TRACKED].iter().enumerate() {
            y[[i, j]] = 1.0;
            ty[[i, j]] = lambda[i];
        }
        Side {
            inv,
            zp: Array2::zeros((k, 0).f()),
            sp_inv: Array2::zeros((0, 0).f()),
            y,
            ty,
            last: None,
        }
    }

    /// The start vector for `T + N D_N Nᵀ` (`w = [P, N]`, `d` this side's signs, `p`
    /// pending columns) and its Ritz value, an upper bound on `λmin`.
    pub(super) fn start(
        &mut self,
        lambda: &[f64],
        w: ArrayView2<'_, f64>,
        d: &[f64],
        p: usize,
    ) -> Result<(Array1<f64>, f64)> {
        let n = w.slice(s![.., p..]);
        let mut f_n = n.to_owned();
        scale_rows(&mut f_n, &self.inv);
        // (T − σc)⁻¹N = F·N − Z_P S_P⁻¹ Z_Pᵀ N.
        let zp_t_n = btf_linalg::matmul(self.zp.t(), n);
        let mut z = f_n.clone();
        if p > 0 {
            let g = self.sp_inv.dot(&zp_t_n);
            btf_linalg::matmul_into(-1.0, self.zp.view(), g.view(), 1.0, z.view_mut());
        }
        let q = self.orthonormal_complement(z);
        // T_new·Y = T·Y + N D_N (NᵀY).
        let mut nty = btf_linalg::matmul(n.t(), self.y.view());
        scale_rows(&mut nty, &d[p..]);
        let mut ty = self.ty.clone();
        btf_linalg::matmul_into(1.0, n, nty.view(), 1.0, ty.view_mut());
        let tq = apply_to_columns(lambda, w, d, q.view());
        let basis = side_by_side(self.y.view(), q.view());
        let t_basis = side_by_side(ty.view(), tq.view());
        let h = btf_linalg::matmul(basis.t(), t_basis.view());
        let (theta, v) = btf_linalg::symmetric_eigen(h.view())?;
        let x = basis.dot(&v.column(0));
        let ritz = v.slice(s![.., ..TRACKED]).to_owned();
        self.last = Some(SideProposal { basis, t_basis, ritz, f_n, zp_t_n });
        Ok((x, theta[0]))
    }

    /// `orth(z ⊥ Y)`: projected out twice and orthonormalised, twice over (the second
    /// round removes what rounding in the first left of `Y`).
    fn orthonormal_complement(&self, mut z: Array2<f64>) -> Array2<f64> {
        for _ in 0..2 {
            for _ in 0..2 {
                let c = btf_linalg::matmul(self.y.t(), z.view());
                btf_linalg::matmul_into(-1.0, self.y.view(), c.view(), 1.0, z.view_mut());
            }
            z = btf_linalg::orthonormalize(z.view());
        }
        z
    }

    /// The last proposal was accepted: its columns `n` (signs `sign·D_N`) join `P`.
    pub(super) fn commit(&mut self, n: ArrayView2<'_, f64>, sign: f64) -> Result<()> {
        let Some(last) = self.last.take() else { return Ok(()) };
        self.y = btf_linalg::matmul(last.basis.view(), last.ritz.view());
        self.ty = btf_linalg::matmul(last.t_basis.view(), last.ritz.view());
        let (p, c) = (self.zp.ncols(), n.ncols());
        let half = c / 2;
        // S_P grows by the border [Z_PᵀN; C], C = D_N + Nᵀ(Λ − σc)⁻¹N; its inverse by
        // the Schur complement X = C − (Z_PᵀN)ᵀ S_P⁻¹ (Z_PᵀN), O(p²·c) instead of O(p³).
        let mut schur = n.t().dot(&last.f_n);
        for a in 0..c {
            // Added rows first (+1), removed second (−1), times this side's sign.
            schur[[a, a]] += sign * if a < half { 1.0 } else { -1.0 };
        }
        let e = self.sp_inv.dot(&last.zp_t_n);
        schur -= &last.zp_t_n.t().dot(&e);
        // X is symmetric, indefinite, and singular only if σc is an eigenvalue of the new
        // T (it is kept below the spectrum): a pseudo-inverse by eigen-decomposition.
        let (mu, vecs) = btf_linalg::symmetric_eigen(schur.view())?;
        let cut = 1e-13 * mu.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let mut scaled = vecs.clone();
        for (mut col, &m) in scaled.columns_mut().into_iter().zip(&mu) {
            col *= if m.abs() > cut { 1.0 / m } else { 0.0 };
        }
        let x_inv = scaled.dot(&vecs.t());
        let e_x = e.dot(&x_inv);
        let mut inv = Array2::<f64>::zeros((p + c, p + c).f());
        let mut top = self.sp_inv.clone();
        btf_linalg::matmul_into(1.0, e_x.view(), e.t(), 1.0, top.view_mut());
        inv.slice_mut(s![..p, ..p]).assign(&top);
        inv.slice_mut(s![..p, p..]).assign(&(-&e_x));
        inv.slice_mut(s![p.., ..p]).assign(&(-&e_x.t()));
        inv.slice_mut(s![p.., p..]).assign(&x_inv);
        self.sp_inv = inv;
        self.zp = side_by_side(self.zp.view(), last.f_n.view());
        Ok(())
    }
}

/// `[a, b]` (same row count), column-major.
fn side_by_side(a: ArrayView2<'_, f64>, b: ArrayView2<'_, f64>) -> Array2<f64> {
    let mut out = Array2::<f64>::zeros((a.nrows(), a.ncols() + b.ncols()).f());
    out.slice_mut(s![.., ..a.ncols()]).assign(&a);
    out.slice_mut(s![.., a.ncols()..]).assign(&b);
    out
}
