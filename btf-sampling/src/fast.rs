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
//! so each evaluation costs `O(k·R²)`. The search starts from the Rayleigh–Ritz value of
//! the principal submatrix of `T` on the smallest `λᵢ` (an upper bound, by Cauchy
//! interlacing), inside a bracket from Weyl's and Cauchy's bounds, and shrinks it by a
//! Newton step on the eigenvalue of `S(σ)` that crosses zero (eigenvalues of `S` grow
//! with σ: `S′ = Wᵀ(Λ−σ)⁻²W ⪰ 0`), safeguarded by bisection. Unlike Lanczos or LOBPCG
//! this cannot settle on the wrong eigenvalue. `λmax` is the same search on `−T`.
//!
//! An accepted swap appends its columns to `P` and updates `G` (two rank-p² GEMMs); when
//! `P` has more than [`MAX_PENDING_RANK`] columns, `G` is re-diagonalised (the only
//! `O(k³)` step). A rejected swap costs the GEMM and a few `O(k·R²)` evaluations.

use std::sync::Arc;

use ndarray::{Array2, ArrayView2, ShapeBuilder, s};

use crate::alg1::KappaTracker;
use crate::rows::kappa_from_extremes;
use crate::{PairRows, Result};

/// Columns of accepted-but-not-rediagonalised updates kept before a rebase.
pub const MAX_PENDING_RANK: usize = 96;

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
    kappa: f64,
    /// `[P, proposal]`: k × (pending + 2p²) columns, pending first.
    w: Array2<f64>,
    d: Vec<f64>,
    pending_cols: usize,
    /// Columns: the proposed pair's p² rows, then the removed pair's (k × 2p²).
    x: Array2<f64>,
    proposal: Option<(usize, usize, f64)>,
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
            kappa: 0.0,
            w: Array2::zeros((k, 0).f()),
            d: Vec::new(),
            pending_cols: 0,
            x: Array2::zeros((k, 2 * t).f()),
            proposal: None,
        };
        me.rebase()?;
        me.kappa = kappa_from_extremes(me.lambda[0], me.lambda[k - 1]);
        Ok(me)
    }

    fn rebase(&mut self) -> Result<()> {
        let (lambda, q) = btf_linalg::symmetric_eigen(self.gram.view())?;
        self.lambda = lambda.to_vec();
        self.neg_lambda = self.lambda.iter().map(|&l| -l).collect();
        self.q = q;
        let (k, t) = (self.rows.components(), self.rows.texels());
        self.w = Array2::zeros((k, MAX_PENDING_RANK + 2 * t).f());
        self.d.clear();
        self.pending_cols = 0;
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
        let lmin = smallest_eigenvalue(&self.lambda, w, &self.d)?;
        let neg_d: Vec<f64> = self.d.iter().map(|&x| -x).collect();
        let lmax = -smallest_eigenvalue(&self.neg_lambda, w, &neg_d)?;
        let kappa = kappa_from_extremes(lmin, lmax);
        self.proposal = Some((slot, added, kappa));
        Ok(kappa)
    }

    fn commit(&mut self) -> Result<()> {
        let Some((slot, added, kappa)) = self.proposal.take() else { return Ok(()) };
        let t = self.rows.texels();
        // `x` still holds the proposal's rows (propose filled it).
        let a = self.x.slice(s![.., ..t]);
        let b = self.x.slice(s![.., t..]);
        btf_linalg::matmul_into(1.0, a, a.t(), 1.0, self.gram.view_mut());
        btf_linalg::matmul_into(-1.0, b, b.t(), 1.0, self.gram.view_mut());
        self.selected[slot] = added;
        // The proposal's κ, not the rebase's: equal to rounding, and keeping it makes the
        // tracked κ exactly monotone.
        self.kappa = kappa;
        self.pending_cols += 2 * t;
        if self.pending_cols > MAX_PENDING_RANK {
            self.rebase()?;
        }
        Ok(())
    }
}

/// One inertia evaluation at `sigma`.
struct Eval {
    /// `#{eig(T) < σ}`.
    count: usize,
    /// Eigenvalues of `S(σ)` and their derivatives `yᵀS′y`.
    s: Vec<(f64, f64)>,
}

fn evaluate(lambda: &[f64], w: ArrayView2<'_, f64>, d: &[f64], sigma: f64) -> Result<Eval> {
    EVALS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut below = 0usize;
    let mut z = Array2::<f64>::zeros(w.raw_dim().f());
    let zi: Vec<f64> = lambda
        .iter()
        .map(|&l| {
            below += usize::from(l < sigma);
            1.0 / (l - sigma)
        })
        .collect();
    for (mut zc, wc) in z.columns_mut().into_iter().zip(w.columns()) {
        for ((o, &x), &f) in zc.iter_mut().zip(wc.iter()).zip(&zi) {
            *o = x * f;
        }
    }
    let mut s = btf_linalg::matmul(w.t(), z.view());
    for (a, &da) in d.iter().enumerate() {
        s[[a, a]] += da;
    }
    let sp = btf_linalg::matmul(z.t(), z.view());
    let (vals, vecs) = btf_linalg::symmetric_eigen(s.view())?;
    let positive = vals.iter().filter(|&&v| v > 0.0).count();
    let plus = d.iter().filter(|&&x| x > 0.0).count();
    let s = vals
        .iter()
        .enumerate()
        .map(|(j, &v)| {
            let y = vecs.column(j);
            (v, y.dot(&sp.dot(&y)))
        })
        .collect();
    Ok(Eval { count: (below + positive).saturating_sub(plus), s })
}

/// The smallest eigenvalue of `diag(λ) + W diag(d) Wᵀ` (`d = ±1`), exact to rounding
/// (absolute error a few `ε·max|λ|`).
pub fn smallest_eigenvalue(lambda: &[f64], w: ArrayView2<'_, f64>, d: &[f64]) -> Result<f64> {
    let k = lambda.len();
    let r = d.len();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| lambda[a].total_cmp(&lambda[b]));
    let (mut plus_norm, mut minus_norm) = (0.0f64, 0.0f64);
    for (a, &da) in d.iter().enumerate() {
        let nrm: f64 = w.column(a).iter().map(|x| x * x).sum();
        if da > 0.0 { plus_norm += nrm } else { minus_norm += nrm }
    }
    let plus = d.iter().filter(|&&x| x > 0.0).count();
    let scale = lambda[order[k - 1]].abs().max(lambda[order[0]].abs()) + plus_norm + minus_norm;
    let margin = 64.0 * f64::EPSILON * scale;
    let tol = 16.0 * f64::EPSILON * scale;
    // Weyl: T ⪰ Λ − W₋W₋ᵀ, so λmin(T) ≥ λ₁ − ‖W₋‖²_F.
    let mut lo = lambda[order[0]] - minus_norm - margin;
    // Cauchy: λmin(T) ≤ λmin of any principal submatrix; take the one on the m smallest λᵢ.
    let m = k.min(r + 8);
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
    let theta = btf_linalg::symmetric_eigenvalues(sub.view())?[0];
    let mut hi = theta + margin;
    if plus < k {
        hi = hi.min(lambda[order[plus]] + margin);
    }
    let mut sigma = hi;
    let mut widths = [f64::INFINITY; 3];
    let mut evals = 0;
    while hi - lo > tol && evals < 200 {
        evals += 1;
        let e = evaluate(lambda, w, d, sigma)?;
        if e.count == 0 {
            lo = sigma;
            if sigma >= hi {
                // Rounding put the upper bound at or below μ₁: widen and retry.
                hi = sigma + (hi - lo).max(margin) + margin;
            }
        } else {
            hi = sigma;
        }
        // Newton candidate: the nearest predicted zero crossing of an eigenvalue of S on
        // the side where μ₁ lies (right of σ when no eigenvalue is below σ, left of σ when
        // exactly one is).
        let mut step: Option<f64> = None;
        for &(v, dv) in &e.s {
            if dv > 0.0 {
                let s = -v / dv;
                let better = match (e.count, step) {
                    (0, None) => s > 0.0,
                    (1, None) => s < 0.0,
                    (0, Some(c)) => s > 0.0 && s < c,
                    (1, Some(c)) => s < 0.0 && s > c,
                    _ => false,
                };
                if better {
                    step = Some(s);
                }
            }
        }
        let width = hi - lo;
        let slow = width > 0.5 * widths[0];
        widths = [widths[1], widths[2], width];
        sigma = match step {
            Some(st) if !slow => {
                // Aim a little past the predicted root, so that the next evaluation tends
                // to land on the other side and close the bracket from both ends.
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
