//! The certified extreme eigenvalue of `T = Λ + W D Wᵀ`: inertia counts of `S(σ)`,
//! Rayleigh quotient iteration from a start vector, and the safeguarded Newton/bisection
//! fallback (see the parent module for the method).

use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, s};

use crate::Result;

/// Multiplies row `i` of `a` by `f[i]`.
pub(super) fn scale_rows(a: &mut Array2<f64>, f: &[f64]) {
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
    evaluations: &mut usize,
) -> Result<Eval> {
    *evaluations += 1;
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
pub(super) fn apply_to_columns(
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
/// semi-definite (a Gram matrix), so `0` is a lower bound. `evaluations` counts the
/// inertia evaluations made.
///
/// The search ([`search`]) starts from the subspace start (`subspace_start`) on the
/// principal submatrix of the smallest `λᵢ`; the tracker uses its own start, kept
/// across steps (`Side`).
pub(super) fn smallest_eigenvalue(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    nonneg: bool,
    evaluations: &mut usize,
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
    search(lambda, &order, w, d, nonneg, x, theta[0], evaluations)
}

/// Indices of `lambda` in ascending order of value.
pub(super) fn ascending(lambda: &[f64]) -> Vec<usize> {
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
#[allow(clippy::too_many_arguments)]
pub(super) fn search(
    lambda: &[f64],
    order: &[usize],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    nonneg: bool,
    mut x: Array1<f64>,
    upper: f64,
    evaluations: &mut usize,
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
        return bracket_search(lambda, w, d, lo, hi, tol, margin, evaluations);
    }
    x /= nrm;
    // Any Rayleigh quotient is an upper bound on λmin(T).
    let mut sigma = x.dot(&apply(lambda, w, d, &x));
    for _ in 0..8 {
        let e = evaluate(lambda, w, d, sigma, Need::Solve, evaluations)?;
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
        if evaluate(lambda, w, d, sigma - delta, Need::Count, evaluations)?.count == 0 {
            return Ok(sigma);
        }
        hi = hi.min(sigma - delta);
        delta *= 16.0;
    }
    log::debug!("smallest_eigenvalue: Rayleigh quotient iteration not certified, bracketing");
    bracket_search(lambda, w, d, lo, hi, tol, margin, evaluations)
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
#[allow(clippy::too_many_arguments)]
fn bracket_search(
    lambda: &[f64],
    w: ArrayView2<'_, f64>,
    d: &[f64],
    mut lo: f64,
    mut hi: f64,
    tol: f64,
    margin: f64,
    evaluations: &mut usize,
) -> Result<f64> {
    let mut sigma = 0.5 * (lo + hi);
    let mut widths = [f64::INFINITY; 3];
    let mut evals = 0;
    while hi - lo > tol && evals < 300 {
        evals += 1;
        let e = evaluate(lambda, w, d, sigma, Need::Eigen, evaluations)?;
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
            let mut evaluations = 0;
            let eig = btf_linalg::symmetric_eigenvalues(t.view()).unwrap();
            let lmin = smallest_eigenvalue(&lambda, w.view(), &d, false, &mut evaluations).unwrap();
            let neg: Vec<f64> = lambda.iter().map(|x| -x).collect();
            let nd: Vec<f64> = d.iter().map(|x| -x).collect();
            let lmax = -smallest_eigenvalue(&neg, w.view(), &nd, false, &mut evaluations).unwrap();
            // Both are backward stable to ~k·ε·‖T‖ (‖T‖ ≤ 2 + r·0.09·k): allow 1e3·ε·‖T‖.
            let scale = eig[k - 1].abs().max(eig[0].abs()).max(1.0);
            let tol = 1e3 * f64::EPSILON * scale;
            prop_assert!((lmin - eig[0]).abs() <= tol, "min {lmin} vs {}", eig[0]);
            prop_assert!((lmax - eig[k - 1]).abs() <= tol, "max {lmax} vs {}", eig[k - 1]);
            // The fallback search alone, from the Weyl/Cauchy bracket.
            let minus: f64 = (r_half..r).map(|a| w.column(a).dot(&w.column(a))).sum();
            let plus: f64 = (0..r_half).map(|a| w.column(a).dot(&w.column(a))).sum();
            let l1 = lambda.iter().cloned().fold(f64::INFINITY, f64::min);
            let b = bracket_search(&lambda, w.view(), &d, l1 - minus - 1e-12, l1 + plus + 1e-12, 1e-15, 1e-14, &mut evaluations).unwrap();
            prop_assert!((b - eig[0]).abs() <= tol, "bracket {b} vs {}", eig[0]);
        }

    }
}
