//! The fast `κ` tracker of Algorithm 1: an exact eigen-update of the Gram matrix.
//!
//! State: the Gram matrix `G = XᵀX` of the selected rows `X = (I⊗M)U` (k×k, f64) and its
//! eigendecomposition `G = Q Λ Qᵀ`. A swap removes the `p²` rows `B` of one pair and adds
//! the `p²` rows `A` of another: `G' = G + AᵀA − BᵀB`, so in the eigenbasis
//! `QᵀG'Q = T = Λ + W D Wᵀ` with `W = Qᵀ[Aᵀ Bᵀ]` (k×2p², one GEMM) and `D = diag(±1)`.
//!
//! The extreme eigenvalues of `T` are found exactly (to rounding) from the inertia count:
//! with `S(σ) = D + Wᵀ(Λ − σ)⁻¹W` (2p²×2p²), Haynsworth's inertia additivity applied to
//! `[[Λ−σ, W], [Wᵀ, −D]]` gives
//!
//! ```text
//! #{eig(T) < σ} = #{λᵢ < σ} + #{eig S(σ) > 0} − #{dᵢ = +1},
//! ```
//!
//! so each evaluation costs `O(k·p⁴)`, and a bracket `[lo, hi]` with count 0 at `lo` and
//! ≥ 1 at `hi` (from Weyl's and Cauchy's interlacing bounds, then checked) is shrunk by a
//! Newton step on the eigenvalue of `S(σ)` that crosses zero (eigenvalues of `S` grow with
//! σ: `S′ = Wᵀ(Λ−σ)⁻²W ⪰ 0`), safeguarded by bisection. Unlike Lanczos or LOBPCG this
//! cannot converge to the wrong eigenvalue. `λmax` is the same search on `−T`.
//!
//! On an accepted swap `G` is updated (two rank-p² GEMMs) and re-diagonalised; a
//! rejected swap costs one `k×k×2p²` GEMM and a few dozen `O(k·p⁴)` evaluations.

use std::sync::Arc;

use ndarray::{Array2, ArrayView2, ShapeBuilder};

use crate::alg1::KappaTracker;
use crate::rows::kappa_from_extremes;
use crate::{PairRows, Result};

pub(crate) struct FastKappa {
    rows: Arc<PairRows>,
    selected: Vec<usize>,
    gram: Array2<f64>,
    q: Array2<f64>,
    lambda: Vec<f64>,
    kappa: f64,
    /// Columns: the added pair's p² rows, then the removed pair's (k × 2p²).
    x: Array2<f64>,
    pending: Option<(usize, usize, f64)>,
}

impl FastKappa {
    pub(crate) fn new(rows: Arc<PairRows>, selected: &[usize]) -> Result<Self> {
        let gram = rows.gram(selected);
        let (lambda, q) = btf_linalg::symmetric_eigen(gram.view())?;
        let lambda = lambda.to_vec();
        let kappa = kappa_from_extremes(lambda[0], lambda[lambda.len() - 1]);
        let (k, t) = (rows.components(), rows.texels());
        Ok(FastKappa {
            rows,
            selected: selected.to_vec(),
            gram,
            q,
            lambda,
            kappa,
            x: Array2::zeros((k, 2 * t).f()),
            pending: None,
        })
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
        self.fill_x(added, self.selected[slot]);
        let w = btf_linalg::matmul(self.q.t(), self.x.view());
        let d: Vec<f64> = (0..2 * t).map(|i| if i < t { 1.0 } else { -1.0 }).collect();
        let lmin = smallest_eigenvalue(&self.lambda, w.view(), &d)?;
        let neg_lambda: Vec<f64> = self.lambda.iter().map(|&l| -l).collect();
        let neg_d: Vec<f64> = d.iter().map(|&x| -x).collect();
        let lmax = -smallest_eigenvalue(&neg_lambda, w.view(), &neg_d)?;
        let kappa = kappa_from_extremes(lmin, lmax);
        self.pending = Some((slot, added, kappa));
        Ok(kappa)
    }

    fn commit(&mut self) -> Result<()> {
        let Some((slot, added, _)) = self.pending.take() else { return Ok(()) };
        let t = self.rows.texels();
        self.fill_x(added, self.selected[slot]);
        let a = self.x.slice(ndarray::s![.., ..t]);
        let b = self.x.slice(ndarray::s![.., t..]);
        btf_linalg::matmul_into(1.0, a, a.t(), 1.0, self.gram.view_mut());
        btf_linalg::matmul_into(-1.0, b, b.t(), 1.0, self.gram.view_mut());
        let (lambda, q) = btf_linalg::symmetric_eigen(self.gram.view())?;
        self.lambda = lambda.to_vec();
        self.q = q;
        self.selected[slot] = added;
        // κ from the re-diagonalised Gram matrix (equal to the proposal's to rounding),
        // so that no error accumulates along accepted swaps.
        self.kappa = kappa_from_extremes(self.lambda[0], self.lambda[self.lambda.len() - 1]);
        Ok(())
    }
}

/// One inertia evaluation at `sigma`.
struct Eval {
    /// `#{eig(T) < σ}`.
    count: usize,
    /// Eigenvalues of `S(σ)` (ascending) and their derivatives `yᵀS′y`.
    s: Vec<(f64, f64)>,
}

fn evaluate(lambda: &[f64], w: ArrayView2<'_, f64>, d: &[f64], sigma: f64) -> Result<Eval> {
    let r = d.len();
    let mut below = 0usize;
    let mut z = Array2::<f64>::zeros(w.raw_dim().f());
    for (i, &l) in lambda.iter().enumerate() {
        if l < sigma {
            below += 1;
        }
        let zi = 1.0 / (l - sigma);
        for a in 0..r {
            z[[i, a]] = w[[i, a]] * zi;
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
            let spy = sp.dot(&y);
            (v, y.dot(&spy))
        })
        .collect();
    Ok(Eval { count: (below + positive).saturating_sub(plus), s })
}

/// The smallest eigenvalue of `diag(λ) + W diag(d) Wᵀ` (`d = ±1`), exact to rounding.
pub(crate) fn smallest_eigenvalue(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
) -> Result<f64> {
    let k = lambda.len();
    let mut sorted = lambda.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (mut plus_norm, mut minus_norm) = (0.0f64, 0.0f64);
    for (a, &da) in d.iter().enumerate() {
        let nrm: f64 = w.column(a).iter().map(|x| x * x).sum();
        if da > 0.0 { plus_norm += nrm } else { minus_norm += nrm }
    }
    let plus = d.iter().filter(|&&x| x > 0.0).count();
    let scale = sorted[k - 1].abs().max(sorted[0].abs()) + plus_norm + minus_norm;
    let margin = 64.0 * f64::EPSILON * scale;
    // Weyl: T ⪰ Λ − W₋W₋ᵀ, so λmin(T) ≥ λ₁ − ‖W₋‖²; T ⪯ Λ + W₊W₊ᵀ gives λmin(T) ≤ λ₁ + ‖W₊‖²
    // and (Cauchy interlacing, rank of W₊ ≤ #plus) λmin(T) ≤ λ_{1+#plus}.
    let mut lo = sorted[0] - minus_norm - margin;
    let mut hi = sorted[0] + plus_norm;
    if plus < k {
        hi = hi.min(sorted[plus]);
    }
    hi += margin;
    // Check the bracket (it holds in exact arithmetic; widen if rounding disagrees).
    let mut widen = (hi - lo).max(margin);
    for _ in 0..60 {
        if evaluate(lambda, w, d, lo)?.count == 0 {
            break;
        }
        lo -= widen;
        widen *= 2.0;
    }
    let mut widen = (hi - lo).max(margin);
    for _ in 0..60 {
        if evaluate(lambda, w, d, hi)?.count >= 1 {
            break;
        }
        hi += widen;
        widen *= 2.0;
    }
    // First-order perturbation estimate from the eigenvector of λ₁.
    let i0 = (0..k).min_by(|&a, &b| lambda[a].total_cmp(&lambda[b])).unwrap_or(0);
    let first_order: f64 =
        lambda[i0] + d.iter().enumerate().map(|(a, &da)| da * w[[i0, a]] * w[[i0, a]]).sum::<f64>();
    let mut sigma =
        if first_order > lo && first_order < hi { first_order } else { 0.5 * (lo + hi) };
    let mut widths = [f64::INFINITY; 3];
    for _ in 0..200 {
        let tol = 4.0 * f64::EPSILON * lo.abs().max(hi.abs());
        if hi - lo <= tol {
            break;
        }
        let e = evaluate(lambda, w, d, sigma)?;
        if e.count == 0 {
            lo = sigma;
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
                    (0, None) | (1, None) => (e.count == 0) == (s > 0.0),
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
            Some(s) if !slow => {
                // Aim a little past the predicted root, so that the next evaluation tends
                // to land on the other side and close the bracket from both ends.
                let push = 1e-3 * s.abs() + tol;
                sigma + s + if s > 0.0 { push } else { -push }
            }
            _ => 0.5 * (lo + hi),
        };
        if !(sigma > lo && sigma < hi) {
            sigma = 0.5 * (lo + hi);
        }
    }
    Ok(0.5 * (lo + hi))
}
