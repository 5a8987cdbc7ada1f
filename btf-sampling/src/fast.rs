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

use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, s};

use crate::kappa::KappaTracker;
use crate::rows::kappa_from_extremes;
use crate::{PairRows, Result};

/// Columns of accepted-but-not-rediagonalised updates kept before a rebase, at most; the
/// limit is `k/5` below that. A rebase is an `O(k³)` eigendecomposition (1 s at
/// k = 2048), while a step's evaluations grow with the pending rank `R` (`k·R²`
/// products): measured per step over 300 steps from a random start
/// (`examples/alg1_scale.rs`, 2 cores, 56 accepted), k = 2048: 26.6 ms at 192 columns,
/// 25.5 ms at 288, 27.5 ms at 384, 41 ms at 480; k = 512 (600 steps): 4.2 ms at 36,
/// 3.0 ms at 72, 2.8 ms at 108, 3.0 ms at 144.
pub const MAX_PENDING_RANK: usize = 288;

#[doc(hidden)]
pub static EVALS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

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
        let (lmin, lmax) = match &mut self.sides {
            Some([low, high]) => {
                // The two extremes are independent searches: one per core.
                let (lambda, neg_lambda, d) = (&self.lambda, &self.neg_lambda, &self.d);
                let (order, neg_order) = (&self.order, &self.neg_order);
                let (lmin, lmax) = rayon::join(
                    || -> Result<f64> {
                        let (x, ritz) = low.start(lambda, w, d, p)?;
                        search(lambda, order, w, d, true, x, ritz)
                    },
                    || -> Result<f64> {
                        let (x, ritz) = high.start(neg_lambda, w, &neg_d, p)?;
                        Ok(-search(neg_lambda, neg_order, w, &neg_d, false, x, ritz)?)
                    },
                );
                (lmin?, lmax?)
            }
            None => (
                smallest_eigenvalue(&self.lambda, w, &self.d, true)?,
                -smallest_eigenvalue(&self.neg_lambda, w, &neg_d, false)?,
            ),
        };
        let kappa = kappa_from_extremes(lmin, lmax);
        self.proposal = Some((slot, added, kappa));
        Ok(kappa)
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

/// Eigenvectors of the current `T` each side tracks for its search start.
const TRACKED: usize = 32;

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
struct Side {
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
    fn new(lambda: &[f64], order: &[usize]) -> Self {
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
    fn start(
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
    fn commit(&mut self, n: ArrayView2<'_, f64>, sign: f64) -> Result<()> {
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

/// Multiplies row `i` of `a` by `f[i]`.
fn scale_rows(a: &mut Array2<f64>, f: &[f64]) {
    for (mut row, &fi) in a.rows_mut().into_iter().zip(f) {
        row *= fi;
    }
}

/// What an evaluation must provide beyond the count.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Need {
    /// The count alone (a Bunch–Kaufman inertia of `S(σ)`).
    Count,
    /// Also solves with `T − σ` (Woodbury, from the same factorization).
    Solve,
    /// Also the eigenpairs of `S(σ)` (the Newton steps of `bracket_search`).
    Eigen,
}

/// One inertia evaluation at `sigma`.
struct Eval {
    /// `#{eig(T) < σ}`.
    count: usize,
    /// Eigenvalues of `S(σ)`, ascending (`Need::Eigen`).
    s_vals: Vec<f64>,
    /// Their eigenvectors (columns) (`Need::Eigen`).
    s_vecs: Option<Array2<f64>>,
    /// The factorization of `S(σ)` (`Need::Count`, `Need::Solve`).
    factor: Option<btf_linalg::SymmetricFactor>,
    /// `Z = (Λ − σ)⁻¹ W` (`Need::Solve`, `Need::Eigen`).
    z: Option<Array2<f64>>,
    /// `(Λ − σ)⁻¹` diagonal (`Need::Solve`, `Need::Eigen`).
    inv: Vec<f64>,
}

fn evaluate(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    sigma: f64,
    need: Need,
) -> Result<Eval> {
    EVALS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    // σ exactly on a pole λᵢ: move it up one ulp (the count is of eigenvalues < σ, and
    // a deflated λᵢ, wᵢ = 0, would give 0·∞).
    let mut sigma = sigma;
    while lambda.contains(&sigma) {
        sigma = sigma.next_up();
    }
    let mut below = 0usize;
    let mut z = Array2::<f64>::zeros(w.raw_dim().f());
    let inv: Vec<f64> = lambda
        .iter()
        .map(|&l| {
            below += usize::from(l < sigma);
            1.0 / (l - sigma)
        })
        .collect();
    for (mut zc, wc) in z.columns_mut().into_iter().zip(w.columns()) {
        for ((o, &x), &f) in zc.iter_mut().zip(wc.iter()).zip(&inv) {
            *o = x * f;
        }
    }
    // S is symmetric: its lower triangle only (half the flops of the full product).
    let mut s = btf_linalg::matmul_symmetric(w.t(), z.view());
    for (a, &da) in d.iter().enumerate() {
        s[[a, a]] += da;
    }
    let (positive, s_vals, s_vecs, factor) = if need == Need::Eigen {
        let (v, q) = btf_linalg::symmetric_eigen(s.view())?;
        (v.iter().filter(|&&x| x > 0.0).count(), v.to_vec(), Some(q), None)
    } else {
        let f = btf_linalg::SymmetricFactor::new(s.view())?;
        (f.inertia().positive, Vec::new(), None, Some(f))
    };
    let plus = d.iter().filter(|&&x| x > 0.0).count();
    let keep = need != Need::Count;
    Ok(Eval {
        count: (below + positive).saturating_sub(plus),
        s_vals,
        s_vecs,
        factor,
        z: keep.then_some(z),
        inv: if keep { inv } else { Vec::new() },
    })
}

/// `T x` for `T = diag(λ) + W diag(d) Wᵀ`.
fn apply(lambda: &[f64], w: ArrayView2<'_, f64>, d: &[f64], x: &Array1<f64>) -> Array1<f64> {
    let mut c = w.t().dot(x);
    for (ci, &di) in c.iter_mut().zip(d) {
        *ci *= di;
    }
    let mut y = w.dot(&c);
    for ((yi, &li), &xi) in y.iter_mut().zip(lambda).zip(x) {
        *yi += li * xi;
    }
    y
}

/// `T·Q = ΛQ + W·(D·(WᵀQ))` for a block of columns `Q`.
fn apply_to_columns(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    q: ArrayView2<'_, f64>,
) -> Array2<f64> {
    let mut wtq = btf_linalg::matmul(w.t(), q);
    scale_rows(&mut wtq, d);
    let mut tq = btf_linalg::matmul(w, wtq.view());
    for (mut col, qc) in tq.columns_mut().into_iter().zip(q.columns()) {
        for ((v, &qi), &l) in col.iter_mut().zip(qc.iter()).zip(lambda) {
            *v += l * qi;
        }
    }
    tq
}

/// `(T − σ)⁻¹ x` by Woodbury from an evaluation at σ:
/// `(Λ−σ)⁻¹x − Z S(σ)⁻¹ Zᵀ x`, `Z = (Λ−σ)⁻¹W` (`D⁻¹ = D` for `d = ±1`).
fn solve(e: &Eval, x: &Array1<f64>) -> Option<Array1<f64>> {
    let z = e.z.as_ref()?;
    let u: Array1<f64> = x.iter().zip(&e.inv).map(|(a, b)| a * b).collect();
    let zx = z.t().dot(x);
    let g = match (&e.factor, &e.s_vecs) {
        (Some(f), _) => f.solve(zx.view()),
        (None, Some(v)) => {
            let mut c = v.t().dot(&zx);
            for (ci, &s) in c.iter_mut().zip(&e.s_vals) {
                if s == 0.0 {
                    return None;
                }
                *ci /= s;
            }
            v.dot(&c)
        }
        (None, None) => return None,
    };
    g.iter().all(|v| v.is_finite()).then(|| u - z.dot(&g))
}

/// How many of the smallest `λᵢ`'s coordinates the search starts from (the principal
/// submatrix for `σ₀` and Cauchy's bound, and the first block of `subspace_start`): enough
/// to hold the cluster nearest `σ₀` exactly; the rest of the eigenvector lies in
/// `span((Λ − σ₀)⁻¹W)`. Independent of `R`, so a step's dense eigenproblems stay small
/// when many updates are pending.
const PRINCIPAL_COORDINATES: usize = 32;

/// The smallest eigenvalue of `T = diag(λ) + W diag(d) Wᵀ` (`d = ±1`), certified by the
/// inertia count, absolute error a few `ε·‖T‖`. `nonneg`: `T` is known to be positive
/// semi-definite (a Gram matrix), so `0` is a lower bound.
///
/// The search ([`search`]) starts from the subspace start (`subspace_start`) on the
/// principal submatrix of the smallest `λᵢ`; the tracker uses its own start, kept
/// across steps (`Side`).
pub fn smallest_eigenvalue(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    nonneg: bool,
) -> Result<f64> {
    let k = lambda.len();
    let order = ascending(lambda);
    // Cauchy: λmin(T) ≤ λmin of any principal submatrix; take the one on the m smallest λᵢ.
    let m = k.min(PRINCIPAL_COORDINATES);
    let idx = &order[..m];
    let mut sub = Array2::<f64>::zeros((m, m).f());
    for (a, &da) in d.iter().enumerate() {
        for (jj, &j) in idx.iter().enumerate() {
            let wj = da * w[[j, a]];
            for (ii, &i) in idx.iter().enumerate().skip(jj) {
                sub[[ii, jj]] += w[[i, a]] * wj;
            }
        }
    }
    for (ii, &i) in idx.iter().enumerate() {
        sub[[ii, ii]] += lambda[i];
    }
    let (theta, y) = btf_linalg::symmetric_eigen(sub.view())?;
    if m == k {
        // The "submatrix" is T itself.
        return Ok(theta[0]);
    }
    let mut x = subspace_start(lambda, w, d, idx, &sub, theta[0]);
    if !(x.iter().all(|v| v.is_finite()) && x.dot(&x) > 0.0) {
        x = Array1::<f64>::zeros(k);
        for (ii, &i) in idx.iter().enumerate() {
            x[i] = y[[ii, 0]];
        }
    }
    search(lambda, &order, w, d, nonneg, x, theta[0])
}

/// Indices of `lambda` in ascending order of value.
fn ascending(lambda: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..lambda.len()).collect();
    order.sort_by(|&a, &b| lambda[a].total_cmp(&lambda[b]));
    order
}

/// The certified search for `λmin(T)` from a start vector `x` (any scaling) and a known
/// upper bound `upper` (a Ritz value or a principal submatrix's eigenvalue); `order`
/// holds the indices of `lambda` ascending.
///
/// Rayleigh quotient iteration (solves by Woodbury, `O(k·R)` after each `O(k·R²)`
/// evaluation) usually converges in one step from a good start; the result σ (an upper
/// bound on `λmin`, as every Rayleigh quotient) is accepted only if the count is 0 just
/// below it. Otherwise (RQI found another eigenvalue, or stalled) a safeguarded
/// Newton/bisection search on the count brackets it.
fn search(
    lambda: &[f64],
    order: &[usize],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    nonneg: bool,
    mut x: Array1<f64>,
    upper: f64,
) -> Result<f64> {
    let k = lambda.len();
    let (mut plus_norm, mut minus_norm) = (0.0f64, 0.0f64);
    for (a, &da) in d.iter().enumerate() {
        let nrm: f64 = w.column(a).iter().map(|x| x * x).sum();
        if da > 0.0 { plus_norm += nrm } else { minus_norm += nrm }
    }
    let plus = d.iter().filter(|&&x| x > 0.0).count();
    let scale = lambda[order[k - 1]].abs().max(lambda[order[0]].abs()) + plus_norm + minus_norm;
    let margin = 64.0 * f64::EPSILON * scale;
    let tol = 16.0 * f64::EPSILON * scale;
    // Weyl: T ⪰ Λ − W₋W₋ᵀ, so λmin(T) ≥ λ₁ − ‖W₋‖²_F; and ≥ 0 for a Gram matrix.
    let mut lo = lambda[order[0]] - minus_norm - margin;
    if nonneg {
        lo = lo.max(-margin);
    }
    // Interlacing: `plus` positive rank-one terms (and any negative ones) leave
    // λmin(T) ≤ λ₍plus+1₎; and the caller's bound.
    let mut hi = upper + margin;
    if plus < k {
        hi = hi.min(lambda[order[plus]] + margin);
    }
    let nrm = x.dot(&x).sqrt();
    if !(nrm.is_finite() && nrm > 0.0) {
        return bracket_search(lambda, w, d, lo, hi, tol, margin);
    }
    x /= nrm;
    // Any Rayleigh quotient is an upper bound on λmin(T).
    let mut sigma = x.dot(&apply(lambda, w, d, &x));
    for _ in 0..8 {
        let e = evaluate(lambda, w, d, sigma, Need::Solve)?;
        if e.count == 0 {
            lo = lo.max(sigma);
        } else {
            hi = hi.min(sigma);
        }
        let Some(next) = solve(&e, &x) else { break };
        let nrm = next.dot(&next).sqrt();
        if !(nrm.is_finite() && nrm > 0.0) {
            break;
        }
        x = next / nrm;
        let rq = x.dot(&apply(lambda, w, d, &x));
        // RQI converges cubically: once a step moves σ by less than ~√ε·‖T‖, the new
        // Rayleigh quotient is accurate to rounding (the certificate below checks it).
        let done = (rq - sigma).abs() <= 1e-7 * scale;
        sigma = rq;
        if done {
            break;
        }
    }
    // Certificate: a Rayleigh quotient is never below λmin(T), so σ (computed to a few
    // ε·‖T‖) is an upper bound; the count must be 0 just below it.
    let mut delta = tol;
    for _ in 0..3 {
        if !(sigma - delta > lo - margin && sigma <= hi + margin) {
            break;
        }
        if evaluate(lambda, w, d, sigma - delta, Need::Count)?.count == 0 {
            return Ok(sigma);
        }
        hi = hi.min(sigma - delta);
        delta *= 16.0;
    }
    log::debug!("smallest_eigenvalue: Rayleigh quotient iteration not certified, bracketing");
    bracket_search(lambda, w, d, lo, hi, tol, margin)
}

/// The start vector of the Rayleigh quotient iteration: the lowest Ritz vector of `T` on
/// `span{eᵢ : i ∈ idx} ⊕ span((Λ − σ₀)⁻¹W)` (rows `idx` of the second block zeroed),
/// `σ₀` the lowest eigenvalue of the principal submatrix `sub` on `idx`.
///
/// Why: an eigenvector of `T = Λ + WDWᵀ` with eigenvalue `θ ∉ {λᵢ}` is
/// `−(Λ − θ)⁻¹W·c` (`c = DWᵀx`), so for `θ` near `σ₀` this `(|idx| + R)`-dimensional
/// subspace holds it up to `O(|θ − σ₀| / minᵢ∉idx |λᵢ − σ₀|)`. When the smallest
/// eigenvalues are clustered (a random basis: spacing 10⁻³ relative), the submatrix's own
/// vector often leads the iteration to a neighbour of `λmin`, and the certificate then
/// fails; from this vector it converges to `λmin` itself. Cost `O(k·R²)`: a thin QR,
/// three GEMMs and an `(|idx| + R)`² eigenproblem. The result need not be exact (the iteration
/// and the inertia certificate decide); it is not normalised.
fn subspace_start(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    idx: &[usize],
    sub: &Array2<f64>,
    sigma0: f64,
) -> Array1<f64> {
    let (k, r) = w.dim();
    let m = idx.len();
    let mut z = Array2::<f64>::zeros((k, r).f());
    for (mut zc, wc) in z.columns_mut().into_iter().zip(w.columns()) {
        for ((o, &x), &l) in zc.iter_mut().zip(wc.iter()).zip(lambda) {
            let gap = l - sigma0;
            *o = if gap != 0.0 { x / gap } else { 0.0 };
        }
    }
    for &i in idx {
        z.row_mut(i).fill(0.0);
    }
    let q = btf_linalg::orthonormalize(z.view());
    let tq = apply_to_columns(lambda, w, d, q.view());
    let hqq = btf_linalg::matmul(q.t(), tq.view());
    let n = m + q.ncols();
    let mut h = Array2::<f64>::zeros((n, n).f());
    // Lower triangle: [[sub, ·], [(TQ)[idx]ᵀ, QᵀTQ]] (symmetric_eigen reads only it).
    for jj in 0..m {
        for ii in jj..m {
            h[[ii, jj]] = sub[[ii, jj]];
        }
    }
    for (ii, &i) in idx.iter().enumerate() {
        for a in 0..q.ncols() {
            h[[m + a, ii]] = tq[[i, a]];
        }
    }
    for b in 0..q.ncols() {
        for a in b..q.ncols() {
            h[[m + a, m + b]] = hqq[[a, b]];
        }
    }
    let Ok((_, y)) = btf_linalg::symmetric_eigen(h.view()) else {
        return Array1::zeros(k);
    };
    let mut x: Array1<f64> = q.dot(&y.slice(s![m.., 0]));
    for (ii, &i) in idx.iter().enumerate() {
        x[i] += y[[ii, 0]];
    }
    x
}

/// Safeguarded Newton/bisection on the inertia count in `[lo, hi]` (count 0 at `lo`,
/// ≥ 1 at `hi`, widened if rounding disagrees).
fn bracket_search(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    mut lo: f64,
    mut hi: f64,
    tol: f64,
    margin: f64,
) -> Result<f64> {
    let mut sigma = 0.5 * (lo + hi);
    let mut widths = [f64::INFINITY; 3];
    let mut evals = 0;
    while hi - lo > tol && evals < 300 {
        evals += 1;
        let e = evaluate(lambda, w, d, sigma, Need::Eigen)?;
        if e.count == 0 {
            lo = sigma;
            if sigma >= hi {
                hi = sigma + (hi - lo).max(margin) + margin;
            }
        } else {
            hi = sigma;
            if sigma <= lo {
                lo = sigma - (hi - lo).max(margin) - margin;
            }
        }
        // Newton candidate: the nearest predicted zero crossing of an eigenvalue of S
        // (eigenvalues of S grow with σ: S′ = Zᵀ Z) on the side where μ₁ lies.
        let (Some(v), Some(z)) = (e.s_vecs.as_ref(), e.z.as_ref()) else { break };
        let sp = z.t().dot(z);
        let mut step: Option<f64> = None;
        for (j, &sv) in e.s_vals.iter().enumerate() {
            let yj = v.column(j);
            let dv = yj.dot(&sp.dot(&yj));
            if dv > 0.0 {
                let st = -sv / dv;
                let better = match (e.count, step) {
                    (0, None) => st > 0.0,
                    (1, None) => st < 0.0,
                    (0, Some(c)) => st > 0.0 && st < c,
                    (1, Some(c)) => st < 0.0 && st > c,
                    _ => false,
                };
                if better {
                    step = Some(st);
                }
            }
        }
        let width = hi - lo;
        let slow = width > 0.5 * widths[0];
        widths = [widths[1], widths[2], width];
        sigma = match step {
            Some(st) if !slow => {
                let push = 1e-3 * st.abs() + tol;
                sigma + st + if st > 0.0 { push } else { -push }
            }
            _ => 0.5 * (lo + hi),
        };
        if !(sigma > lo && sigma < hi) {
            sigma = 0.5 * (lo + hi);
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn dense(lambda: &[f64], w: &Array2<f64>, d: &[f64]) -> Array2<f64> {
        let mut t = Array2::<f64>::from_diag(&ndarray::Array1::from(lambda.to_vec()));
        for (a, &da) in d.iter().enumerate() {
            let c = w.column(a);
            for i in 0..lambda.len() {
                for j in 0..lambda.len() {
                    t[[i, j]] += da * c[i] * c[j];
                }
            }
        }
        t
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The inertia search finds the dense matrix's extreme eigenvalues, also with
        /// clustered λ (repeated values) and rows of W that are zero (deflated λᵢ).
        #[test]
        fn extremes_match_dense_eigenvalues(
            k in 2usize..40,
            r_half in 1usize..6,
            seed in 0u64..10_000,
            cluster in proptest::bool::ANY,
        ) {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut lambda: Vec<f64> = (0..k).map(|_| rng.random_range(0.5..2.0)).collect();
            if cluster {
                for l in lambda.iter_mut().take(k / 2) { *l = 0.7; }
            }
            let r = 2 * r_half;
            let mut w = Array2::<f64>::zeros((k, r).f());
            w.mapv_inplace(|_| rng.random_range(-0.3..0.3));
            if k > 3 { w.row_mut(1).fill(0.0); }
            let d: Vec<f64> = (0..r).map(|i| if i < r_half { 1.0 } else { -1.0 }).collect();
            let t = dense(&lambda, &w, &d);
            let eig = btf_linalg::symmetric_eigenvalues(t.view()).unwrap();
            let lmin = smallest_eigenvalue(&lambda, w.view(), &d, false).unwrap();
            let neg: Vec<f64> = lambda.iter().map(|x| -x).collect();
            let nd: Vec<f64> = d.iter().map(|x| -x).collect();
            let lmax = -smallest_eigenvalue(&neg, w.view(), &nd, false).unwrap();
            // Both are backward stable to ~k·ε·‖T‖ (‖T‖ ≤ 2 + r·0.09·k): allow 1e3·ε·‖T‖.
            let scale = eig[k - 1].abs().max(eig[0].abs()).max(1.0);
            let tol = 1e3 * f64::EPSILON * scale;
            prop_assert!((lmin - eig[0]).abs() <= tol, "min {lmin} vs {}", eig[0]);
            prop_assert!((lmax - eig[k - 1]).abs() <= tol, "max {lmax} vs {}", eig[k - 1]);
            // The fallback search alone, from the Weyl/Cauchy bracket.
            let minus: f64 = (r_half..r).map(|a| w.column(a).dot(&w.column(a))).sum();
            let plus: f64 = (0..r_half).map(|a| w.column(a).dot(&w.column(a))).sum();
            let l1 = lambda.iter().cloned().fold(f64::INFINITY, f64::min);
            let b = bracket_search(&lambda, w.view(), &d, l1 - minus - 1e-12, l1 + plus + 1e-12, 1e-15, 1e-14).unwrap();
            prop_assert!((b - eig[0]).abs() <= tol, "bracket {b} vs {}", eig[0]);
        }

    }
}
