//! Cross-validation on held-out measured pairs: the ridge weight and the cluster choice.
//!
//! The measured pairs are split into K folds. For each fold the model is solved from the
//! other folds' pairs and predicts the held-out pairs' values (every texel of every patch
//! column); the score is the relative held-out residual
//! `sqrt(Σ_folds ‖A_te c_λ − b_te‖² / Σ_folds ‖b_te‖²)` (the denominator on the raw
//! measured values, also for a centred model). Nothing but the measurement is
//! used: this is what a lab can compute without ground truth.
//!
//! Cost: per fold one thin SVD of the training rows of `A = MUΣ` and a few GEMMs; the
//! whole λ grid then costs `O(r²)` per λ, because with `A_tr = Ũ diag(s) Vᵀ`,
//! `W = A_te V`, `Z = Ũᵀ B_tr` and filter factors `f = s/(s² + λ)` the residual is
//! `fᵀ (WᵀW ∘ ZZᵀ) f − 2 fᵀ rowsum(Z ∘ WᵀB_te) + ‖B_te‖²` (all in f64).

use btf_model::LinearModel;
use ndarray::{Array2, ShapeBuilder};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::Serialize;

use crate::measured::{measured_basis, measured_mean, pair_rows};
use crate::patches::PatchGrid;
use crate::{Error, Result};

/// Parameters of the K-fold cross-validation.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossValidation {
    /// Number of folds K ≥ 2; with fewer measured pairs than K, every pair is its own
    /// fold (leave-one-out). Default 5.
    pub folds: usize,
    /// Seed of the pair shuffle that assigns pairs to folds. Default 0.
    pub seed: u64,
    /// Candidate ridge weights relative to `‖MUΣ‖₂²`, each finite and `> 0`. Default
    /// `10^(−i/4)` for `i = 0..=48` (1 down to 1e-12, four per decade).
    pub lambdas: Vec<f64>,
    /// At most this many patch positions (evenly spread over the texture) enter the
    /// residual; the held-out error of a thousand patches is already a stable estimate,
    /// and the gathered columns (`p²ns × max_columns` f64) stay near 100 MB at the
    /// paper's ABTF size. Default 1024.
    pub max_columns: usize,
}

impl Default for CrossValidation {
    fn default() -> Self {
        CrossValidation {
            folds: 5,
            seed: 0,
            lambdas: (0..=48).map(|i| 10f64.powf(-(i as f64) / 4.0)).collect(),
            max_columns: 1024,
        }
    }
}

impl CrossValidation {
    /// Checks the parameters for a sample set of `pairs` pairs.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the offending field.
    pub fn check(&self, pairs: usize) -> Result<()> {
        if self.folds < 2 || pairs < 2 {
            return Err(Error::invalid_parameter(
                "cross-validation",
                format!(
                    "cross-validation needs at least 2 folds and 2 measured pairs, got {} folds and {pairs} pairs",
                    self.folds
                ),
            ));
        }
        if self.lambdas.is_empty() || self.lambdas.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(Error::invalid_parameter(
                "cross-validation",
                format!(
                    "cross-validation needs at least one ridge weight, each finite and > 0: {:?}",
                    self.lambdas
                ),
            ));
        }
        if self.max_columns == 0 {
            return Err(Error::invalid_parameter(
                "cross-validation",
                "cross-validation max_columns must be ≥ 1",
            ));
        }
        Ok(())
    }
}

/// The cross-validation curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CvReport {
    /// Candidate weights relative to `‖MUΣ‖₂²`, in the order given.
    pub relative_lambdas: Vec<f64>,
    /// Relative held-out residual for each candidate.
    pub errors: Vec<f64>,
    /// Index of the smallest error (the largest λ among ties).
    pub best: usize,
}

impl CvReport {
    /// The chosen relative λ.
    pub fn best_lambda(&self) -> f64 {
        self.relative_lambdas[self.best]
    }

    /// Its held-out error.
    pub fn best_error(&self) -> f64 {
        self.errors[self.best]
    }
}

/// The cross-validation curve of ridge reconstruction for one model and one measured
/// channel (`measured`: `ns` values per texel, texel-major, in the sample set's order).
///
/// # Errors
/// Bad sample sets as [`crate::Reconstructor::pseudo_inverse`], bad parameters
/// ([`CrossValidation::check`]), [`Error::TextureTooSmall`], [`Error::Mismatch`].
pub fn cross_validate(
    model: &dyn LinearModel,
    pairs: &[(usize, usize)],
    measured: &[f32],
    width: usize,
    height: usize,
    params: &CrossValidation,
) -> Result<CvReport> {
    let rows = pair_rows(model, pairs)?;
    let grid = PatchGrid::new(width, height, model.kind().patch())?;
    if measured.len() != pairs.len() * grid.texels() {
        return Err(Error::mismatch(
            "cross-validation: measured values",
            format!(
                "{} ({} pairs × {} texels)",
                pairs.len() * grid.texels(),
                pairs.len(),
                grid.texels()
            ),
            measured.len(),
        ));
    }
    let sigma: Vec<f64> = model.singular_values().iter().map(|&v| f64::from(v).abs()).collect();
    let a = measured_basis(model, &rows, Some(&sigma));
    let smax = btf_linalg::singular_values(a.view())?.first().copied().unwrap_or(0.0);
    let mmu = measured_mean(model, &rows);
    residuals(
        &a,
        smax * smax,
        model.kind().texels_per_column(),
        pairs.len(),
        measured,
        mmu.as_deref(),
        grid,
        params,
    )
}

/// The core: `a` is `MUΣ` (`p²ns × k`), `scale` converts relative to absolute λ, `mean`
/// is `(I ⊗ M)μ` of a centred model (subtracted from every gathered column).
#[allow(clippy::too_many_arguments)]
pub(crate) fn residuals(
    a: &Array2<f64>,
    scale: f64,
    p2: usize,
    ns: usize,
    measured: &[f32],
    mean: Option<&[f64]>,
    grid: PatchGrid,
    params: &CrossValidation,
) -> Result<CvReport> {
    params.check(ns)?;
    if scale == 0.0 {
        return Err(Error::invalid_parameter(
            "cross-validation",
            "ridge: MUΣ is zero (the basis vanishes at every measured pair)",
        ));
    }
    let mut b = gather_columns(grid, measured, ns, params.max_columns);
    // The normaliser is the raw data's norm, whatever the model's mean, so that scores of
    // centred and mean-free models are comparable.
    let raw_sq: Vec<f64> = b.rows().into_iter().map(|r| r.iter().map(|v| v * v).sum()).collect();
    if let Some(mu) = mean {
        for mut col in b.columns_mut() {
            col.zip_mut_with(&ndarray::ArrayView1::from(mu), |v, m| *v -= m);
        }
    }
    let nl = params.lambdas.len();
    let mut res = vec![0.0f64; nl];
    let mut total = 0.0f64;

    let mut order: Vec<usize> = (0..ns).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(params.seed));
    let folds = params.folds.min(ns);
    let mut fold_of = vec![0usize; ns];
    for (pos, &i) in order.iter().enumerate() {
        fold_of[i] = pos % folds;
    }
    for fold in 0..folds {
        let (train, test): (Vec<usize>, Vec<usize>) = (0..ns).partition(|&i| fold_of[i] != fold);
        let tr_rows = stacked_rows(&train, ns, p2);
        let te_rows = stacked_rows(&test, ns, p2);
        let a_tr = a.select(ndarray::Axis(0), &tr_rows);
        let a_te = a.select(ndarray::Axis(0), &te_rows);
        let b_tr = b.select(ndarray::Axis(0), &tr_rows);
        let b_te = b.select(ndarray::Axis(0), &te_rows);
        let svd = btf_linalg::thin_svd(a_tr.view())?;
        let z = btf_linalg::matmul(svd.u.t(), b_tr.view()); // r × c
        let w = btf_linalg::matmul(a_te.view(), svd.v.view()); // nte × r
        let g = btf_linalg::matmul(w.t(), w.view()); // r × r
        let h = btf_linalg::matmul(z.view(), z.t()); // r × r
        let y = btf_linalg::matmul(w.t(), b_te.view()); // r × c
        let q: Vec<f64> = (0..z.nrows()).map(|j| z.row(j).dot(&y.row(j))).collect();
        let bb: f64 = b_te.iter().map(|v| v * v).sum();
        let gh = &g * &h;
        total += te_rows.iter().map(|&r| raw_sq[r]).sum::<f64>();
        for (li, &rel) in params.lambdas.iter().enumerate() {
            let lambda = rel * scale;
            let f: Vec<f64> = svd.s.iter().map(|&s| s / (s * s + lambda)).collect();
            let mut quad = 0.0;
            for (j, &fj) in f.iter().enumerate() {
                let col = gh.column(j);
                let inner: f64 = f.iter().zip(col.iter()).map(|(fi, v)| fi * v).sum();
                quad += fj * inner;
            }
            let lin: f64 = f.iter().zip(&q).map(|(fj, qj)| fj * qj).sum();
            // The expansion can dip below zero by rounding when the fit is near exact.
            res[li] += (quad - 2.0 * lin + bb).max(0.0);
        }
    }
    let errors: Vec<f64> =
        res.iter().map(|&r| if total > 0.0 { (r / total).sqrt() } else { 0.0 }).collect();
    let mut best = 0;
    for (i, e) in errors.iter().enumerate() {
        let better =
            *e < errors[best] || (*e == errors[best] && params.lambdas[i] > params.lambdas[best]);
        if better {
            best = i;
        }
    }
    log::debug!(
        "ridge CV ({folds} folds, {} columns): best relative λ {:.3e}, held-out error {:.4}",
        b.ncols(),
        params.lambdas[best],
        errors[best]
    );
    Ok(CvReport { relative_lambdas: params.lambdas.clone(), errors, best })
}

/// Rows `t·ns + i` of the stacked patch vector for the pairs `subset`.
fn stacked_rows(subset: &[usize], ns: usize, p2: usize) -> Vec<usize> {
    (0..p2).flat_map(|t| subset.iter().map(move |&i| t * ns + i)).collect()
}

/// At most `max` patch columns (`p²ns × c`, f64), positions evenly spread.
fn gather_columns(grid: PatchGrid, measured: &[f32], ns: usize, max: usize) -> Array2<f64> {
    let p2 = grid.patch() * grid.patch();
    let positions = grid.positions();
    let c = positions.min(max);
    let mut b = Array2::<f64>::zeros((p2 * ns, c).f());
    for (q, mut col) in b.columns_mut().into_iter().enumerate() {
        let j = q * positions / c;
        for t in 0..p2 {
            let texel = grid.texel_of(j, t);
            for i in 0..ns {
                col[t * ns + i] = f64::from(measured[texel * ns + i]);
            }
        }
    }
    b
}

/// The result of [`choose_model`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelChoice {
    /// Index of the chosen candidate.
    pub best: usize,
    /// Each candidate's score: its smallest cross-validated relative residual.
    pub scores: Vec<f64>,
    /// Each candidate's best relative λ.
    pub relative_lambdas: Vec<f64>,
}

/// Picks the model (e.g. the material cluster) that best explains a sparse measurement:
/// each candidate's ridge cross-validation curve on the same folds, scored by its minimum
/// held-out residual; the smallest score wins. `measured` is one channel (the paper's
/// errors are on `log_y`; use that channel's models), `ns` values per texel in the sample
/// set's order. Candidates may differ in kind (ABRDF/ABTF) and size.
///
/// # Errors
/// [`Error::InvalidParameter`] for no candidates; otherwise as [`cross_validate`].
pub fn choose_model(
    candidates: &[&dyn LinearModel],
    pairs: &[(usize, usize)],
    measured: &[f32],
    width: usize,
    height: usize,
    params: &CrossValidation,
) -> Result<ModelChoice> {
    if candidates.is_empty() {
        return Err(Error::invalid_parameter(
            "cross-validation",
            "no candidate models to choose from",
        ));
    }
    let mut scores = Vec::with_capacity(candidates.len());
    let mut lambdas = Vec::with_capacity(candidates.len());
    for (i, model) in candidates.iter().enumerate() {
        let report = cross_validate(*model, pairs, measured, width, height, params)?;
        log::info!(
            "candidate {i}: held-out error {:.4} at relative λ {:.2e}",
            report.best_error(),
            report.best_lambda()
        );
        scores.push(report.best_error());
        lambdas.push(report.best_lambda());
    }
    let best = scores
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .expect("non-empty");
    Ok(ModelChoice { best, scores, relative_lambdas: lambdas })
}
