//! The fast `κ` tracker of Algorithm 1: an exact eigen-update of the Gram matrix.
//!
//! State: the Gram matrix `G = XᵀX` of the selected rows `X = (I⊗M)U` (k×k, f64), the
//! eigendecomposition `G₀ = Q Λ Qᵀ` of the Gram matrix at the last *rebase*, and the
//! swaps accepted since then as `P = Qᵀ[rows]` with signs (+ added, − removed), so that
//! `QᵀGQ = Λ + P D_P Pᵀ`. A proposal removes the `p²` rows `B` of one pair and adds the
//! `p²` rows `A` of another: in the eigenbasis
//! `T = Λ + W D Wᵀ`, `W = [P, Qᵀ[Aᵀ Bᵀ]]` (one `k×k×2p²` GEMM), `D = diag(±1)`.
//!
//! The extreme eigenvalues of `T` are found exactly (to rounding) from the inertia count:
//! with `S(σ) = D + Wᵀ(Λ − σ)⁻¹W` (R×R, R = columns of W), Haynsworth's inertia
//! additivity applied to `[[Λ−σ, W], [Wᵀ, −D]]` gives
//!
//! ```text
//! #{eig(T) < σ} = #{λᵢ < σ} + #{eig S(σ) > 0} − #{dᵢ = +1},
//! ```
//!
//! so each evaluation costs `O(k·R²)`: the lower triangle of `S` (a symmetric product)
//! and its Bunch–Kaufman factorization (`R³/3`; the count is its inertia, and solves
//! with `T − σ` reuse it). Rayleigh quotient iteration starts from the lowest Ritz vector
//! of `T` on a subspace that holds the eigenvectors near the bottom of the spectrum: the
//! tracker keeps one across steps (`Side`: 32 tracked eigenvectors of the current matrix
//! plus `(T_cur − σc)⁻¹N` for the proposal's columns `N`, `O(k·R·p²)` per step); the
//! stand-alone [`smallest_eigenvalue`] builds one from the smallest `λᵢ`'s coordinates
//! plus `span((Λ − σ₀)⁻¹W)` (`subspace_start`; from the principal submatrix's vector
//! alone it converged to a neighbour of `λmin` in 37 of 100 steps when the smallest
//! eigenvalues were clustered). A Rayleigh quotient is never below `λmin(T)`, so its
//! value σ is an upper bound, and a count of 0 at `σ − δ` certifies `λmin ∈ [σ − δ, σ]`.
//! If the certificate fails (RQI found another eigenvalue, or stalled), a Newton step on
//! the eigenvalue of `S(σ)` that crosses zero (eigenvalues of `S` grow with σ:
//! `S′ = Wᵀ(Λ−σ)⁻²W ⪰ 0`), safeguarded by bisection, searches a bracket from Weyl's
//! bound and the start's Ritz value. Unlike Lanczos or LOBPCG this cannot settle on the wrong eigenvalue.
//! `λmax` is the same search on `−T`, run on the other core (`rayon::join`).
//!
//! An accepted swap appends its columns to `P` and updates `G` (one pass over its lower
//! triangle) and the two search starts (`Side::commit`, `O(k·p²·32 + R²·p²)`); when
//! `P` has more than `min(MAX_PENDING_RANK, k/5)` columns, `G` is re-diagonalised (the only
//! `O(k³)` step). A rejected swap costs the GEMM and four `O(k·R²)` evaluations.

use std::sync::Arc;

use ndarray::{Array2, ShapeBuilder, s};

use crate::kappa::KappaTracker;
use crate::rows::kappa_from_extremes;
use crate::{PairRows, Result};

mod inertia;
mod side;

use inertia::{ascending, search, smallest_eigenvalue};
use side::{Side, TRACKED};

/// Columns of accepted-but-not-rediagonalised updates kept before a rebase, at most; the
/// limit is `k/5` below that. A rebase is an `O(k³)` eigendecomposition (1 s at
/// k = 2048), while a step's evaluations grow with the pending rank `R` (`k·R²`
/// products); the step time is flat up to about this limit and rises after it
/// (`examples/alg1_scale.rs`, docs/measurements.md, "Algorithm 1").
pub const MAX_PENDING_RANK: usize = 288;

/// The fast tracker (see the module docs).
pub struct FastKappa {
    rows: Arc<PairRows>,
    selected: Vec<usize>,
    gram: Array2<f64>,
    q: Array2<f64>,
    lambda: Vec<f64>,
    neg_lambda: Vec<f64>,
    /// Indices of `lambda` ascending, and of `neg_lambda` ascending (the reverse).
    order: Vec<usize>,
    neg_order: Vec<usize>,
    kappa: f64,
    /// `[P, proposal]`: k × (pending + 2p²) columns, pending first.
    w: Array2<f64>,
    d: Vec<f64>,
    pending_cols: usize,
    pending_limit: usize,
    /// Columns: the proposed pair's p² rows, then the removed pair's (k × 2p²).
    x: Array2<f64>,
    proposal: Option<(usize, usize, f64)>,
    /// The search starts of `λmin` (on `T`) and `λmax` (on `−T`); `None` when `k` is too
    /// small for a tracked start (the search then starts from `T`'s principal submatrix).
    sides: Option<[Side; 2]>,
    /// Inertia evaluations made so far, over both extremes.
    evaluations: usize,
}

impl FastKappa {
    pub(crate) fn new(rows: Arc<PairRows>, selected: &[usize]) -> Result<Self> {
        let gram = rows.gram(selected);
        let (k, t) = (rows.components(), rows.texels());
        let mut me = FastKappa {
            rows,
            selected: selected.to_vec(),
            gram,
            q: Array2::zeros((0, 0)),
            lambda: Vec::new(),
            neg_lambda: Vec::new(),
            order: Vec::new(),
            neg_order: Vec::new(),
            kappa: 0.0,
            w: Array2::zeros((k, 0).f()),
            d: Vec::new(),
            pending_cols: 0,
            pending_limit: MAX_PENDING_RANK.min(k / 5),
            x: Array2::zeros((k, 2 * t).f()),
            proposal: None,
            sides: None,
            evaluations: 0,
        };
        me.rebase()?;
        me.kappa = kappa_from_extremes(me.lambda[0], me.lambda[k - 1]);
        Ok(me)
    }

    fn rebase(&mut self) -> Result<()> {
        let (lambda, q) = btf_linalg::symmetric_eigen(self.gram.view())?;
        self.lambda = lambda.to_vec();
        self.neg_lambda = self.lambda.iter().map(|&l| -l).collect();
        self.order = ascending(&self.lambda);
        self.neg_order = self.order.iter().rev().copied().collect();
        self.q = q;
        let (k, t) = (self.rows.components(), self.rows.texels());
        self.w = Array2::zeros((k, self.pending_limit + 4 * t).f());
        self.d.clear();
        self.pending_cols = 0;
        self.sides = (k >= TRACKED + 4 * t).then(|| {
            [Side::new(&self.lambda, &self.order), Side::new(&self.neg_lambda, &self.neg_order)]
        });
        Ok(())
    }

    fn fill_x(&mut self, added: usize, removed: usize) {
        let (k, t) = (self.rows.components(), self.rows.texels());
        let (a, b) = (self.rows.block(added), self.rows.block(removed));
        for i in 0..t {
            for (dst, &src) in self.x.column_mut(i).iter_mut().zip(&a[i * k..(i + 1) * k]) {
                *dst = f64::from(src);
            }
            for (dst, &src) in self.x.column_mut(t + i).iter_mut().zip(&b[i * k..(i + 1) * k]) {
                *dst = f64::from(src);
            }
        }
    }
}

impl KappaTracker for FastKappa {
    fn kappa(&self) -> f64 {
        self.kappa
    }

    fn propose(&mut self, slot: usize, added: usize) -> Result<f64> {
        let t = self.rows.texels();
        let p = self.pending_cols;
        self.fill_x(added, self.selected[slot]);
        btf_linalg::matmul_into(
            1.0,
            self.q.t(),
            self.x.view(),
            0.0,
            self.w.slice_mut(s![.., p..p + 2 * t]),
        );
        self.d.truncate(p);
        self.d.extend((0..2 * t).map(|i| if i < t { 1.0 } else { -1.0 }));
        let w = self.w.slice(s![.., ..p + 2 * t]);
        let neg_d: Vec<f64> = self.d.iter().map(|&x| -x).collect();
        let (mut low_evals, mut high_evals) = (0, 0);
        let (lmin, lmax) = match &mut self.sides {
            Some([low, high]) => {
                // The two extremes are independent searches: one per core.
                let (lambda, neg_lambda, d) = (&self.lambda, &self.neg_lambda, &self.d);
                let (order, neg_order) = (&self.order, &self.neg_order);
                let (lmin, lmax) = rayon::join(
                    || -> Result<f64> {
                        let (x, ritz) = low.start(lambda, w, d, p)?;
                        search(lambda, order, w, d, true, x, ritz, &mut low_evals)
                    },
                    || -> Result<f64> {
                        let (x, ritz) = high.start(neg_lambda, w, &neg_d, p)?;
                        let neg_max = search(
                            neg_lambda,
                            neg_order,
                            w,
                            &neg_d,
                            false,
                            x,
                            ritz,
                            &mut high_evals,
                        )?;
                        Ok(-neg_max)
                    },
                );
                (lmin?, lmax?)
            }
            None => (
                smallest_eigenvalue(&self.lambda, w, &self.d, true, &mut low_evals)?,
                -smallest_eigenvalue(&self.neg_lambda, w, &neg_d, false, &mut high_evals)?,
            ),
        };
        self.evaluations += low_evals + high_evals;
        let kappa = kappa_from_extremes(lmin, lmax);
        self.proposal = Some((slot, added, kappa));
        Ok(kappa)
    }

    fn evaluations(&self) -> usize {
        self.evaluations
    }

    fn set_pending_limit(&mut self, limit: usize) -> Result<()> {
        self.pending_limit = limit;
        self.rebase()
    }

    fn commit(&mut self) -> Result<()> {
        let Some((slot, added, kappa)) = self.proposal.take() else { return Ok(()) };
        let t = self.rows.texels();
        // `x` still holds the proposal's rows (propose filled it): G += A·Aᵀ − B·Bᵀ in one
        // pass over the lower triangle, the only part the rebase reads.
        let mut signed = self.x.clone();
        signed.slice_mut(s![.., t..]).mapv_inplace(|v| -v);
        btf_linalg::matmul_lower_into(1.0, self.x.view(), signed.t(), 1.0, self.gram.view_mut());
        self.selected[slot] = added;
        if let Some([low, high]) = &mut self.sides {
            let p = self.pending_cols;
            let w_new = self.w.slice(s![.., p..p + 2 * t]);
            let (a, b) = rayon::join(|| low.commit(w_new, 1.0), || high.commit(w_new, -1.0));
            a?;
            b?;
        }
        // The proposal's κ, not the rebase's: equal to rounding, and keeping it makes the
        // tracked κ exactly monotone.
        self.kappa = kappa;
        self.pending_cols += 2 * t;
        if self.pending_cols + 2 * t > self.pending_limit {
            self.rebase()?;
        }
        Ok(())
    }
}
