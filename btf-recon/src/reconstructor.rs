//! The reconstruction operator `(MU)⁺` of one (model, sample set), built once.

use btf_core::{NoProgress, Progress};
use btf_model::LinearModel;
use ndarray::{Array2, ArrayView2, ShapeBuilder};
use serde::Serialize;

use crate::cv::{self, CrossValidation, CvReport};
use crate::measured::{measured_basis, measured_mean, pair_rows};
use crate::patches::{self, DEFAULT_BATCH_BYTES, PatchGrid};
use crate::{Error, Result};

/// How the coefficients are solved from the measured values.
#[derive(Debug, Clone, PartialEq)]
pub enum Solver {
    /// Equation 3 of the paper: `c = (MU)⁺ b̃`, `MU` must have full column rank.
    /// `rcond` is the relative rank cutoff (see [`default_rcond`] for `None`).
    PseudoInverse {
        /// Singular values `σ ≤ rcond·σmax` of `MU` count as zero.
        rcond: Option<f64>,
    },
    /// Ridge (Tikhonov) with the model's singular values as prior scale:
    /// `min ‖MUc − b̃‖² + λ‖Σ⁻¹c‖²`, `λ = relative_lambda · ‖MUΣ‖₂²`.
    Ridge {
        /// λ relative to the squared spectral norm of `MUΣ` (scale-free), `> 0`.
        relative_lambda: f64,
    },
    /// Ridge with λ chosen by K-fold cross-validation on held-out measured pairs.
    RidgeCv(CrossValidation),
}

impl Default for Solver {
    /// The paper's plain pseudo-inverse with the default cutoff.
    fn default() -> Self {
        Solver::PseudoInverse { rcond: None }
    }
}

/// What the factorisation found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveInfo {
    /// Rows of `MU`: measured pairs × texels per pair.
    pub rows: usize,
    /// Basis vectors `k`.
    pub components: usize,
    /// Numerical rank of the factorised matrix (`MU`, or `MUΣ` for ridge).
    pub rank: usize,
    /// `σmax / σmin` of the factorised matrix over its `min(rows, k)` singular values
    /// (`∞` when one is zero).
    pub condition: f64,
    /// The relative rank cutoff used (pseudo-inverse), or `None` (ridge).
    pub rcond: Option<f64>,
    /// Ridge weight relative to `‖MUΣ‖₂²`, or `None` (pseudo-inverse).
    pub relative_lambda: Option<f64>,
    /// The absolute ridge weight λ, or `None`.
    pub lambda: Option<f64>,
}

/// The default rank cutoff of the pseudo-inverse for a `rows×k` matrix `MU`:
/// `rcond = max(rows, k) · ε_f32` (ε_f32 = 2⁻²³ ≈ 1.19e-7).
///
/// It is LAPACK's and numpy's "numerically zero" rule applied at the precision the basis
/// is *stored* in: `U` is f32, so every entry of `MU` carries a relative error up to
/// ε_f32, and singular values below about `max(rows, k)·ε_f32·σmax` cannot be told apart
/// from zero. The factorisation itself runs in f64, so it adds nothing comparable.
/// A matrix that passes may still be ill-conditioned (up to `κ ≈ 1/rcond`, e.g. ≈ 600 for
/// the paper's ABTF setting of 12321 rows): the condition number is reported in
/// [`SolveInfo::condition`].
pub fn default_rcond(rows: usize, components: usize) -> f64 {
    rows.max(components) as f64 * f32::EPSILON as f64
}

/// `U (MU)⁺` for one model and one sample set: the operator is computed once and applied
/// to any number of patches (or texels) as matrix products.
///
/// The measurement of one patch is the vector `b̃` of `p²·ns` values stacked texel by texel
/// (`t·ns + i`: texel `t = dy·p + dx` of the patch, `i`-th measured pair), i.e. the ABTF
/// measurement matrix is `I_{p²} ⊗ M` (method.md §4). The stored operator is
/// `P = (MU)⁺` (`k × p²ns`): reconstruction is the two products `U (P B̃)`, which for
/// `k < p²ns` is cheaper in time and memory than forming `U (MU)⁺` (`n' × p²ns`, 10 GB at
/// the paper's ABTF size); [`Reconstructor::full_operator`] forms it for small cases.
/// A centred model (with [`LinearModel::mean`] `μ`) reconstructs `μ + U P (b̃ − Mμ)`.
pub struct Reconstructor<'m> {
    model: &'m dyn LinearModel,
    pairs: Vec<(usize, usize)>,
    operator: Array2<f32>,
    /// For a centred model (mean `μ`): `(Mμ, μ − U P Mμ)`, so that
    /// `μ + U P (b̃ − Mμ) = U P b̃ + offset`.
    centering: Option<(Vec<f32>, Vec<f32>)>,
    info: SolveInfo,
}

impl std::fmt::Debug for Reconstructor<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Reconstructor")
            .field("kind", &self.model.kind())
            .field("channel", &self.model.channel())
            .field("pairs", &self.pairs.len())
            .field("info", &self.info)
            .finish()
    }
}

impl<'m> Reconstructor<'m> {
    /// The paper's reconstruction: `P = (MU)⁺` from the thin SVD of `MU` (computed in f64;
    /// never the normal equations). `rcond` as in [`default_rcond`] when `None`.
    ///
    /// # Errors
    /// [`Error::RankDeficient`] (with the number of pairs needed) when `MU` has numerical
    /// rank below `k`; [`Error::PairOutOfRange`]/[`Error::DuplicatePair`] for a bad sample
    /// set; [`Error::InvalidParameter`] for a negative or non-finite `rcond`.
    pub fn pseudo_inverse(
        model: &'m dyn LinearModel,
        pairs: &[(usize, usize)],
        rcond: Option<f64>,
    ) -> Result<Self> {
        let rows = pair_rows(model, pairs)?;
        let mu = measured_basis(model, &rows, None);
        let (nr, k) = mu.dim();
        let rcond = rcond.unwrap_or_else(|| default_rcond(nr, k));
        if !(rcond.is_finite() && rcond >= 0.0) {
            return Err(Error::invalid_parameter(
                "solver",
                format!("rcond must be finite and ≥ 0, got {rcond}"),
            ));
        }
        let svd = btf_linalg::thin_svd(mu.view())?;
        let smax = svd.s.first().copied().unwrap_or(0.0);
        let rank = svd.s.iter().filter(|&&s| s > rcond * smax).count();
        let p2 = model.kind().texels_per_column();
        if rank < k || smax == 0.0 {
            return Err(Error::RankDeficient {
                rank,
                components: k,
                rows: nr,
                pairs: pairs.len(),
                texels_per_pair: p2,
                pairs_needed: k.div_ceil(p2),
                rcond,
                hint: if nr >= k {
                    ", and these are badly placed (enough rows, too little rank)"
                } else {
                    ""
                },
            });
        }
        // P = V diag(1/σ) Uᵀ.
        let mut vs = svd.v.clone();
        for (mut col, &s) in vs.columns_mut().into_iter().zip(svd.s.iter()) {
            col.mapv_inplace(|x| x / s);
        }
        let op = btf_linalg::matmul(vs.view(), svd.u.t());
        let info = SolveInfo {
            rows: nr,
            components: k,
            rank,
            condition: condition(&svd.s),
            rcond: Some(rcond),
            relative_lambda: None,
            lambda: None,
        };
        log::debug!("pseudo-inverse of a {nr}×{k} MU: rank {rank}, κ {:.3e}", info.condition);
        let centering = centering(model, &rows, &op);
        Ok(Reconstructor { model, pairs: pairs.to_vec(), operator: to_f32(&op), centering, info })
    }

    /// Ridge reconstruction `min ‖MUc − b̃‖² + λ‖Σ⁻¹c‖²` with `Σ` the model's singular
    /// values and `λ = relative_lambda · ‖MUΣ‖₂²`. With `c = Σd` this is standard ridge on
    /// `A = MUΣ`: `P = Σ V diag(s/(s² + λ)) Uᵀ` from the thin SVD `A = U diag(s) Vᵀ`, so
    /// it needs no rank at all: fewer than `k/p²` pairs still give an answer, biased towards
    /// the model's strong components. As `λ → 0` it tends to the pseudo-inverse solution
    /// when `MU` has full column rank.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `relative_lambda` is finite and `> 0`, or if all
    /// of the model's singular values are zero; bad sample sets as
    /// [`Reconstructor::pseudo_inverse`].
    pub fn ridge(
        model: &'m dyn LinearModel,
        pairs: &[(usize, usize)],
        relative_lambda: f64,
    ) -> Result<Self> {
        check_lambda(relative_lambda)?;
        let rows = pair_rows(model, pairs)?;
        let sigma = prior_scale(model)?;
        let a = measured_basis(model, &rows, Some(&sigma));
        let svd = btf_linalg::thin_svd(a.view())?;
        Self::from_ridge_svd(model, pairs, &sigma, &svd, relative_lambda)
    }

    /// Ridge with `λ` chosen by K-fold cross-validation on the measured pairs themselves
    /// (see [`CrossValidation`]): `measured` holds the `ns` measured values of each texel of
    /// a `width×height` texture in the sample set's order, texel-major (`ns×m`,
    /// column-major). No ground truth is used.
    ///
    /// # Errors
    /// As [`Reconstructor::ridge`], [`CrossValidation::check`], and
    /// [`Error::TextureTooSmall`].
    pub fn ridge_cv(
        model: &'m dyn LinearModel,
        pairs: &[(usize, usize)],
        measured: ArrayView2<'_, f32>,
        width: usize,
        height: usize,
        params: &CrossValidation,
    ) -> Result<(Self, CvReport)> {
        let rows = pair_rows(model, pairs)?;
        let grid = PatchGrid::new(width, height, model.kind().patch())?;
        let data = texel_major(measured, pairs.len(), grid.texels())?;
        let sigma = prior_scale(model)?;
        let a = measured_basis(model, &rows, Some(&sigma));
        let svd = btf_linalg::thin_svd(a.view())?;
        let smax = svd.s.first().copied().unwrap_or(0.0);
        let mmu = measured_mean(model, &rows);
        let report = cv::residuals(
            &a,
            smax * smax,
            p2_of(model),
            pairs.len(),
            &data,
            mmu.as_deref(),
            grid,
            params,
        )?;
        let me = Self::from_ridge_svd(model, pairs, &sigma, &svd, report.best_lambda())?;
        Ok((me, report))
    }

    fn from_ridge_svd(
        model: &'m dyn LinearModel,
        pairs: &[(usize, usize)],
        sigma: &[f64],
        svd: &btf_linalg::ThinSvd<f64>,
        relative_lambda: f64,
    ) -> Result<Self> {
        let (nr, k) = (svd.u.nrows(), svd.v.nrows());
        let smax = svd.s.first().copied().unwrap_or(0.0);
        if smax == 0.0 {
            return Err(Error::invalid_parameter(
                "solver",
                "ridge: MUΣ is zero (the basis vanishes at every measured pair)",
            ));
        }
        let lambda = relative_lambda * smax * smax;
        // Σ V diag(s/(s²+λ)): scale V's columns by the filter factors, its rows by σ.
        let mut vs = svd.v.clone();
        for (mut col, &s) in vs.columns_mut().into_iter().zip(svd.s.iter()) {
            let f = s / (s * s + lambda);
            col.mapv_inplace(|x| x * f);
        }
        for (mut row, &sg) in vs.rows_mut().into_iter().zip(sigma) {
            row.mapv_inplace(|x| x * sg);
        }
        let op = btf_linalg::matmul(vs.view(), svd.u.t());
        let rows = pair_rows(model, pairs)?;
        let tiny = f64::EPSILON * smax * nr.max(k) as f64;
        let info = SolveInfo {
            rows: nr,
            components: k,
            rank: svd.s.iter().filter(|&&s| s > tiny).count(),
            condition: condition(&svd.s),
            rcond: None,
            relative_lambda: Some(relative_lambda),
            lambda: Some(lambda),
        };
        log::debug!(
            "ridge on a {nr}×{k} MUΣ: λ = {relative_lambda:.3e}·σmax² = {lambda:.3e}, κ {:.3e}",
            info.condition
        );
        let centering = centering(model, &rows, &op);
        Ok(Reconstructor { model, pairs: pairs.to_vec(), operator: to_f32(&op), centering, info })
    }

    /// Builds the reconstructor a [`Solver`] describes. `measured` is needed (and only
    /// read) by [`Solver::RidgeCv`]; see [`Reconstructor::ridge_cv`] for its layout.
    ///
    /// # Errors
    /// As the constructor the solver selects; [`Error::InvalidParameter`] for
    /// [`Solver::RidgeCv`] without data.
    pub fn with_solver(
        model: &'m dyn LinearModel,
        pairs: &[(usize, usize)],
        solver: &Solver,
        measured: Option<(ArrayView2<'_, f32>, usize, usize)>,
    ) -> Result<(Self, Option<CvReport>)> {
        match solver {
            Solver::PseudoInverse { rcond } => {
                Ok((Self::pseudo_inverse(model, pairs, *rcond)?, None))
            }
            Solver::Ridge { relative_lambda } => {
                Ok((Self::ridge(model, pairs, *relative_lambda)?, None))
            }
            Solver::RidgeCv(cv) => {
                let (data, w, h) = measured.ok_or_else(|| {
                    Error::invalid_parameter(
                        "solver",
                        "cross-validated ridge needs the measured values",
                    )
                })?;
                let (me, report) = Self::ridge_cv(model, pairs, data, w, h, cv)?;
                Ok((me, Some(report)))
            }
        }
    }

    /// The model.
    pub fn model(&self) -> &'m dyn LinearModel {
        self.model
    }

    /// The sample set, in the order measured values are expected.
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// What the factorisation found (rank, condition, λ).
    pub fn info(&self) -> &SolveInfo {
        &self.info
    }

    /// `P`: `k × p²ns`, mapping a patch's measured values to its coefficients.
    pub fn operator(&self) -> ArrayView2<'_, f32> {
        self.operator.view()
    }

    /// `U P = U (MU)⁺` (`n' × p²ns`) as one matrix; memory `n'·p²ns·4` bytes, so only for
    /// small models (the reconstruction itself never forms it). For a centred model the
    /// reconstruction is `μ + U P (b̃ − Mμ)`; this is the linear part only.
    pub fn full_operator(&self) -> Array2<f32> {
        btf_linalg::matmul(self.model.basis(), self.operator.view())
    }

    /// Coefficients `P B̃` (`k × cols`) of measured patch columns `B̃` (`p²ns × cols`);
    /// `P (B̃ − Mμ)` for a centred model with mean `μ`.
    ///
    /// # Panics
    /// If `measured` does not have `p²ns` rows.
    #[track_caller]
    pub fn coefficients(&self, measured: ArrayView2<'_, f32>) -> Array2<f32> {
        assert_eq!(measured.nrows(), self.operator.ncols(), "measured columns need p²·ns rows");
        match &self.centering {
            None => btf_linalg::matmul(self.operator.view(), measured),
            Some((mmu, _)) => {
                let mut centred = measured.to_owned();
                for mut col in centred.columns_mut() {
                    col.zip_mut_with(&ndarray::ArrayView1::from(mmu.as_slice()), |v, m| *v -= m);
                }
                btf_linalg::matmul(self.operator.view(), centred.view())
            }
        }
    }

    /// Reconstructed columns `U (P B̃)` (`n' × cols`), one per measured patch column
    /// (`μ + U P (B̃ − Mμ)` for a centred model).
    ///
    /// # Panics
    /// As [`Reconstructor::coefficients`].
    #[track_caller]
    pub fn reconstruct_columns(&self, measured: ArrayView2<'_, f32>) -> Array2<f32> {
        let c = self.coefficients(measured);
        let mut out = btf_linalg::matmul(self.model.basis(), c.view());
        if let Some(mu) = self.model.mean() {
            for mut col in out.columns_mut() {
                col += &mu;
            }
        }
        out
    }

    /// A whole channel: `measured` (`ns×m`, texel `y·W + x` in column `y·W + x`, values in
    /// the sample set's order) → the `n×m` channel matrix (column-major), every patch
    /// position reconstructed and blended (see [`PatchGrid`]).
    ///
    /// # Errors
    /// [`Error::TextureTooSmall`], [`Error::Mismatch`] for a wrong shape.
    pub fn reconstruct_channel(
        &self,
        measured: ArrayView2<'_, f32>,
        width: usize,
        height: usize,
    ) -> Result<Array2<f32>> {
        let grid = PatchGrid::new(width, height, self.model.kind().patch())?;
        let data = texel_major(measured, self.pairs.len(), grid.texels())?;
        let n = self.model.pairs();
        let mut out = vec![0.0f32; grid.texels() * n];
        self.reconstruct_into(&data, grid, &mut out, DEFAULT_BATCH_BYTES, &NoProgress)?;
        Ok(Array2::from_shape_vec((n, grid.texels()).f(), out).expect("n×m"))
    }

    /// The allocation-free core of [`Reconstructor::reconstruct_channel`]: `measured` holds
    /// `ns` values per texel (texel-major), `out` receives `n` values per texel
    /// (texel-major, the layout of one [`btf_core::Btf`] channel). Buffers of at most
    /// `batch_bytes` are allocated once; `progress.advance` is called per batch of patch
    /// positions.
    ///
    /// # Errors
    /// [`Error::Mismatch`] for wrong lengths, [`Error::Cancelled`] if progress says stop.
    pub fn reconstruct_into(
        &self,
        measured: &[f32],
        grid: PatchGrid,
        out: &mut [f32],
        batch_bytes: usize,
        progress: &dyn Progress,
    ) -> Result<()> {
        check_grid(self.model, grid)?;
        let (ns, m, n) = (self.pairs.len(), grid.texels(), self.model.pairs());
        if measured.len() != ns * m || out.len() != n * m {
            return Err(Error::mismatch(
                "reconstruct: measured and output values",
                format!(
                    "{} and {} ({m} texels, {ns} pairs measured, {n} pairs out)",
                    ns * m,
                    n * m
                ),
                format!("{} and {}", measured.len(), out.len()),
            ));
        }
        patches::blend_patches(
            grid,
            measured,
            ns,
            self.operator.view(),
            self.model.basis(),
            self.centering.as_ref().map(|(_, offset)| offset.as_slice()),
            out,
            batch_bytes,
            progress,
        )
    }
}

/// The projection `U (Uᵀ B)` of a fully measured channel (`n` values per texel,
/// texel-major) on the same patch layout as reconstruction, blended the same way: the
/// lower bound of the reconstruction error (method.md §4). For a centred model,
/// `μ + U Uᵀ (B − μ)`.
///
/// # Errors
/// [`Error::Mismatch`] for wrong lengths, [`Error::TextureTooSmall`], [`Error::Cancelled`].
pub fn project_into(
    model: &dyn LinearModel,
    full: &[f32],
    grid: PatchGrid,
    out: &mut [f32],
    batch_bytes: usize,
    progress: &dyn Progress,
) -> Result<()> {
    check_grid(model, grid)?;
    let (n, m) = (model.pairs(), grid.texels());
    if full.len() != n * m || out.len() != n * m {
        return Err(Error::mismatch(
            "project: values in and out",
            format!("{} each ({m} texels at {n} pairs)", n * m),
            format!("{} and {}", full.len(), out.len()),
        ));
    }
    let u = model.basis();
    // μ + UUᵀ(b − μ) = UUᵀb + (μ − UUᵀμ).
    let offset: Option<Vec<f32>> = model.mean().map(|mu| {
        let mu64: Vec<f64> = mu.iter().map(|&v| f64::from(v)).collect();
        let c: Vec<f64> = (0..u.ncols()).map(|j| dot64(u.column(j), &mu64)).collect();
        mean_offset(model, &mu64, &c)
    });
    patches::blend_patches(grid, full, n, u.t(), u, offset.as_deref(), out, batch_bytes, progress)
}

fn dot64(a: ndarray::ArrayView1<'_, f32>, b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(&x, y)| f64::from(x) * y).sum()
}

/// `μ − U c` in f64, stored f32.
fn mean_offset(model: &dyn LinearModel, mu: &[f64], c: &[f64]) -> Vec<f32> {
    let u = model.basis();
    (0..u.nrows()).map(|i| (mu[i] - dot64(u.row(i), c)) as f32).collect()
}

/// For a centred model: `Mμ` (`p²ns`) and the offset `μ − U P Mμ` (`p²n`), from the f64
/// operator `P`.
fn centering(
    model: &dyn LinearModel,
    rows: &[usize],
    op: &Array2<f64>,
) -> Option<(Vec<f32>, Vec<f32>)> {
    let mu = model.mean()?;
    let mu64: Vec<f64> = mu.iter().map(|&v| f64::from(v)).collect();
    let mmu = measured_mean(model, rows)?;
    let c = op.dot(&ndarray::Array1::from(mmu.clone()));
    let offset = mean_offset(model, &mu64, c.as_slice().expect("contiguous"));
    Some((mmu.iter().map(|&v| v as f32).collect(), offset))
}

fn check_grid(model: &dyn LinearModel, grid: PatchGrid) -> Result<()> {
    if grid.patch() != model.kind().patch() {
        return Err(Error::mismatch(
            "patch grid edge",
            format!("{} (a {:?} model)", model.kind().patch(), model.kind()),
            grid.patch(),
        ));
    }
    Ok(())
}

fn p2_of(model: &dyn LinearModel) -> usize {
    model.kind().texels_per_column()
}

fn check_lambda(l: f64) -> Result<()> {
    if l.is_finite() && l > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid_parameter(
            "solver",
            format!("the relative ridge weight must be finite and > 0, got {l}"),
        ))
    }
}

/// The model's singular values as f64, the ridge prior's scale.
fn prior_scale(model: &dyn LinearModel) -> Result<Vec<f64>> {
    let s: Vec<f64> = model.singular_values().iter().map(|&v| f64::from(v).abs()).collect();
    if s.len() != model.components() {
        return Err(Error::mismatch(
            "ridge: singular values (one per basis vector)",
            model.components(),
            s.len(),
        ));
    }
    if s.iter().all(|&v| v == 0.0 || !v.is_finite()) {
        return Err(Error::invalid_parameter(
            "solver",
            "ridge needs the model's singular values; they are all zero",
        ));
    }
    Ok(s)
}

/// `measured` (`ns × m`) copied into a texel-major vector.
pub(crate) fn texel_major(measured: ArrayView2<'_, f32>, ns: usize, m: usize) -> Result<Vec<f32>> {
    if measured.dim() != (ns, m) {
        return Err(Error::mismatch(
            "measured values (pairs × texels)",
            format!("{ns}×{m}"),
            format!("{}×{}", measured.nrows(), measured.ncols()),
        ));
    }
    Ok(measured.t().iter().copied().collect())
}

fn condition(s: &ndarray::Array1<f64>) -> f64 {
    match (s.first(), s.last()) {
        (Some(&a), Some(&b)) if b > 0.0 => a / b,
        _ => f64::INFINITY,
    }
}

fn to_f32(a: &Array2<f64>) -> Array2<f32> {
    let mut out = Array2::<f32>::zeros(a.raw_dim().f());
    out.zip_mut_with(a, |o, &v| *o = v as f32);
    out
}
