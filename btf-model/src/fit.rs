//! Fitters: data matrix → [`EigenSpace`] of its `k` leading left singular vectors.
//!
//! Three methods behind one [`Fitter`] value (parameters and the fitted model are
//! separate types, as linfa's `Params → Model`):
//! - [`EmPcaParams`]: EM-PCA (Roweis 1998), the paper's per-material method;
//! - [`Fitter::ExactSvd`]: the exact thin SVD, ground truth for small problems;
//! - [`RandomizedSvdParams`]: the randomized SVD of Halko, Martinsson & Tropp (2011).
//!
//! Every fitter clamps `k` to `min(rows, columns)`. All three see the data only through
//! matrix products (EM-PCA, randomized) or one SVD (exact), never form `DDᵀ`.

use btf_linalg::{
    matmul, matmul_into, matmul_tall, orthonormalize, thin_svd, truncated_svd_randomized,
    well_conditioned_basis,
};
use ndarray::{Array1, Array2, ArrayView2, Axis, ShapeBuilder, Zip, s};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::eigen::to_column_major;
use crate::{EigenSpace, Error, Result};

/// EM-PCA (Roweis 1998, the zero-noise limit): starting from a seeded Gaussian `U`,
/// alternate
///
/// ```text
/// E-step  C = (UᵀU)⁻¹ Uᵀ D        (k×m)
/// M-step  U = D Cᵀ (CCᵀ)⁻¹        (n×k)
/// ```
///
/// then take the SVD of the small `UᵀD` for the basis and the singular values.
///
/// **Numerics** (a decision, ARCHITECTURE.md): the factors `(UᵀU)⁻¹` and `(CCᵀ)⁻¹` only
/// change the basis *within* the subspaces the iteration moves through, so they are
/// replaced by orthonormalisation (thin QR): `U` is kept orthonormal, so `C = UᵀD`, and the
/// M-step is `U = orth(D · orth(Cᵀ))`, which spans exactly Roweis' `D Cᵀ (CCᵀ)⁻¹`. Taken
/// literally in f32, `D Cᵀ (CCᵀ)⁻¹` multiplies by a matrix of condition `(σ₁/σ_k)²`
/// (10⁵–10⁸ for uncentred BTF data) and the small directions drown in rounding; measured:
/// the literal form stalls at +1.4 % above the optimal projection error where this one
/// reaches +0.2 % (1024×441 → 50, bench `fit`).
///
/// **Stopping rule**: after each E-step the squared relative projection error
/// `‖D_S − U UᵀD_S‖² / ‖D_S‖²` of a fixed subset `S` of columns (every `⌈m/128⌉`-th, so
/// 128–255 of them, or all) is computed in f64; the iteration stops when one M-step lowered
/// it by at most `tolerance` times its value, or after `max_iterations` M-steps. (The
/// captured energy `‖C‖²` would come for free, but for uncentred data it is `‖D‖²(1 − ε²)`
/// with `ε²` ~ 1e-5, and its f32 rounding swamps the changes the rule must see.)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmPcaParams {
    /// Most M-steps (default 50).
    pub max_iterations: usize,
    /// Relative decrease of the (subset's) squared projection error below which the
    /// iteration stops (default `1e-3`: it moved by less than 0.1 % in the last step).
    pub tolerance: f64,
}

impl Default for EmPcaParams {
    fn default() -> Self {
        EmPcaParams { max_iterations: 50, tolerance: 1e-3 }
    }
}

/// How an EM-PCA run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmPcaReport {
    /// M-steps done.
    pub iterations: usize,
    /// Whether the stopping rule fired (otherwise `max_iterations` was reached).
    pub converged: bool,
    /// The relative projection error of the final basis on the monitored column subset
    /// (all columns when `m ≤ 256`), computed in f64.
    pub projection_error: f64,
}

impl EmPcaParams {
    /// Checks the parameters once.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a negative or non-finite tolerance.
    pub fn check(&self) -> Result<()> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::InvalidParameter {
                what: "EM-PCA",
                reason: format!("tolerance must be finite and >= 0, got {}", self.tolerance),
            });
        }
        Ok(())
    }

    /// Fits `k` components of `data` (`n×m`), starting from the Gaussian drawn with `seed`.
    ///
    /// # Errors
    /// As [`Fitter::fit`].
    pub fn fit(&self, data: ArrayView2<'_, f32>, k: usize, seed: u64) -> Result<EigenSpace> {
        Ok(self.fit_with_report(data, k, seed)?.0)
    }

    /// [`EmPcaParams::fit`] that also says how the iteration ended.
    ///
    /// # Errors
    /// As [`Fitter::fit`].
    pub fn fit_with_report(
        &self,
        data: ArrayView2<'_, f32>,
        k: usize,
        seed: u64,
    ) -> Result<(EigenSpace, EmPcaReport)> {
        self.check()?;
        let k = clamp_k("EM-PCA", data, k)?;
        let (n, m) = data.dim();
        if data.iter().any(|x| !x.is_finite()) {
            return Err(Error::InvalidParameter {
                what: "EM-PCA",
                reason: "data hold NaN or infinity".into(),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start = Array2::<f32>::from_shape_simple_fn((n, k).f(), || rng.sample(StandardNormal));
        let mut u = orthonormalize(start.view());
        // The monitored columns, in f64.
        let stride = m.div_ceil(128).max(1);
        let subset: Vec<usize> = (0..m).step_by(stride).collect();
        let ds = to_column_major(data.select(Axis(1), &subset).view()).mapv(f64::from);
        let ds_norm2: f64 = ds.iter().map(|x| x * x).sum();
        let mut previous: Option<f64> = None;
        let (mut iterations, mut converged) = (0, false);
        let mut last: f64;
        loop {
            // Stopping rule on the subset, in f64.
            let u64 = u.mapv(f64::from);
            let mut rs = ds.clone();
            let cs = matmul(u64.t(), ds.view());
            matmul_into(-1.0, u64.view(), cs.view(), 1.0, rs.view_mut());
            let err2 =
                if ds_norm2 > 0.0 { rs.iter().map(|x| x * x).sum::<f64>() / ds_norm2 } else { 0.0 };
            last = err2;
            if let Some(prev) = previous
                && prev - err2 <= self.tolerance * err2
            {
                converged = true;
                break;
            }
            if iterations == self.max_iterations {
                break;
            }
            previous = Some(err2);
            // E-step (U orthonormal: C = UᵀD), then the M-step's span.
            // orth(Cᵀ) only needs to be well conditioned (the span is what matters). U must
            // be orthonormal for the stopping rule and C = UᵀD, but to f32 rounding only:
            // one CholeskyQR pass in f64 leaves `UᵀU − I` at `ε₆₄·κ²(D·Q_C)`, below f32's ε
            // for κ up to 10⁴ (and falls back to Householder when the Cholesky breaks down).
            let c = matmul(u.t(), data);
            let qc = well_conditioned_basis(c.t());
            u = well_conditioned_basis(matmul_tall(data, qc.view()).view());
            iterations += 1;
        }
        log::debug!("EM-PCA {n}×{m} → {k}: {iterations} iterations, converged {converged}");
        let space = rayleigh_ritz(data, u.view(), m as u64)?;
        let projection_error = last.sqrt();
        Ok((space, EmPcaReport { iterations, converged, projection_error }))
    }
}

/// The randomized SVD (Halko, Martinsson & Tropp 2011, algorithms 4.4 + 5.1) from
/// `btf-linalg`: a Gaussian sketch of `k + oversample` columns, `power_iterations`
/// re-orthonormalised power steps, an SVD of the small projected matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RandomizedSvdParams {
    /// Extra sketch columns beyond `k` (default 20).
    pub oversample: usize,
    /// Power iterations `(AAᵀ)^q` (default 3; each costs two passes over the data).
    pub power_iterations: usize,
}

impl Default for RandomizedSvdParams {
    fn default() -> Self {
        RandomizedSvdParams { oversample: 20, power_iterations: 3 }
    }
}

impl RandomizedSvdParams {
    /// Fits `k` components of `data` with the sketch drawn from `seed`.
    ///
    /// # Errors
    /// As [`Fitter::fit`].
    pub fn fit(&self, data: ArrayView2<'_, f32>, k: usize, seed: u64) -> Result<EigenSpace> {
        let k = clamp_k("randomized SVD", data, k)?;
        let svd = truncated_svd_randomized(data, k, self.oversample, self.power_iterations, seed)?;
        EigenSpace::new(svd.u, svd.s, data.ncols() as u64, None)
    }
}

/// The fitting method and its parameters. Serialised (in model files) as
/// `{"method": "randomized_svd", "oversample": 20, "power_iterations": 3}` and so on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Fitter {
    /// EM-PCA (the paper's method).
    EmPca(EmPcaParams),
    /// The exact thin SVD, truncated; computed in f64 (a copy of the data, and an
    /// `n×min(n, m)` f64 buffer), because as ground truth it must resolve singular values
    /// far below the f32 rounding level of the largest (uncentred BTF data span 3–4
    /// decades).
    ExactSvd,
    /// The randomized SVD.
    RandomizedSvd(RandomizedSvdParams),
}

impl Default for Fitter {
    /// The randomized SVD with its defaults (3 power iterations, oversampling 20): on a
    /// BTF-like spectrum at 4096×1764 → 200 it came within 0.5 % of the optimal projection
    /// error with less than half of EM-PCA's matrix products (docs/measurements.md, "Fitters").
    fn default() -> Self {
        Fitter::RandomizedSvd(RandomizedSvdParams::default())
    }
}

impl Fitter {
    /// The short names the CLI uses: `em-pca`, `exact`, `randomized`.
    pub const NAMES: [&'static str; 3] = ["em-pca", "exact", "randomized"];

    /// A fitter with default parameters by its short name.
    pub fn by_name(name: &str) -> Option<Fitter> {
        match name {
            "em-pca" | "empca" => Some(Fitter::EmPca(EmPcaParams::default())),
            "exact" => Some(Fitter::ExactSvd),
            "randomized" => Some(Fitter::RandomizedSvd(RandomizedSvdParams::default())),
            _ => None,
        }
    }

    /// The short name.
    pub fn name(&self) -> &'static str {
        match self {
            Fitter::EmPca(_) => "em-pca",
            Fitter::ExactSvd => "exact",
            Fitter::RandomizedSvd(_) => "randomized",
        }
    }

    /// Checks the parameters once.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid parameters.
    pub fn check(&self) -> Result<()> {
        match self {
            Fitter::EmPca(p) => p.check(),
            Fitter::ExactSvd | Fitter::RandomizedSvd(_) => Ok(()),
        }
    }

    /// The `k` (clamped to `min(n, m)`) leading left singular vectors and singular values
    /// of `data` (`n×m`, any layout; column-major is fastest), no mean subtracted. `seed`
    /// drives the random start (EM-PCA) or sketch (randomized); the exact SVD ignores it.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `k == 0`, empty data or invalid parameters,
    /// [`Error::Linalg`] for non-finite data or a decomposition that did not converge.
    pub fn fit(&self, data: ArrayView2<'_, f32>, k: usize, seed: u64) -> Result<EigenSpace> {
        match self {
            Fitter::EmPca(p) => p.fit(data, k, seed),
            Fitter::ExactSvd => {
                let k = clamp_k("exact SVD", data, k)?;
                let svd = thin_svd(data.mapv(f64::from).view())?;
                let basis = to_column_major(svd.u.slice(s![.., ..k])).mapv(|x| x as f32);
                EigenSpace::new(
                    basis,
                    svd.s.slice(s![..k]).mapv(|x| x as f32),
                    data.ncols() as u64,
                    None,
                )
            }
            Fitter::RandomizedSvd(p) => p.fit(data, k, seed),
        }
    }

    /// As [`Fitter::fit`], on the centred data `D − μ1ᵀ` (a centred copy is made); the
    /// result carries `μ` (Hall et al.'s mean handling; optional, method.md §3).
    ///
    /// # Errors
    /// As [`Fitter::fit`].
    pub fn fit_centered(
        &self,
        data: ArrayView2<'_, f32>,
        k: usize,
        seed: u64,
    ) -> Result<EigenSpace> {
        let m = data.ncols().max(1) as f64;
        let mut mean64 = Array1::<f64>::zeros(data.nrows());
        for col in data.columns() {
            Zip::from(&mut mean64).and(&col).for_each(|a, &x| *a += f64::from(x));
        }
        let mean = mean64.mapv(|x| (x / m) as f32);
        let mut centred = to_column_major(data);
        for mut col in centred.columns_mut() {
            col -= &mean;
        }
        let mut space = self.fit(centred.view(), k, seed)?;
        space.mean = Some(mean);
        Ok(space)
    }
}

fn clamp_k(what: &'static str, data: ArrayView2<'_, f32>, k: usize) -> Result<usize> {
    let r = data.nrows().min(data.ncols());
    if k == 0 || r == 0 {
        return Err(Error::InvalidParameter {
            what,
            reason: format!(
                "need k >= 1 and non-empty data, got k = {k} for {}×{}",
                data.nrows(),
                data.ncols()
            ),
        });
    }
    if k > r {
        log::debug!(
            "{what}: k = {k} clamped to {r} for a {}×{} matrix",
            data.nrows(),
            data.ncols()
        );
    }
    Ok(k.min(r))
}

/// Orthonormalises `u` and rotates it to the singular vectors of `QᵀD`: the basis and
/// singular values of `D` restricted to `span(u)`.
pub(crate) fn rayleigh_ritz(
    data: ArrayView2<'_, f32>,
    u: ArrayView2<'_, f32>,
    samples: u64,
) -> Result<EigenSpace> {
    let q = orthonormalize(u);
    let b = matmul(q.t(), data).mapv(f64::from);
    let svd = thin_svd(b.view())?;
    let k = q.ncols().min(svd.s.len());
    let w = svd.u.slice(s![.., ..k]).mapv(|x| x as f32);
    let basis = matmul(q.view(), w.view());
    EigenSpace::new(basis, svd.s.slice(s![..k]).mapv(|x| x as f32), samples, None)
}
