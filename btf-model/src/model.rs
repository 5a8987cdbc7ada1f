//! The fitted model type and the trait downstream crates use.

use btf_color::ModelChannel;
use btf_core::Sampling;
use ndarray::{Array1, Array2, ArrayView1, ArrayView2, ShapeBuilder};
use serde::{Deserialize, Serialize};

use crate::{EigenSpace, Error, Result};

/// What a model's columns are: single texels, or p×p patches of texels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ModelKind {
    /// Apparent BRDF of one texel: `n' = n`.
    Abrdf,
    /// Apparent BTF of a `patch×patch` block: `n' = patch²·n`, row `t·n + r` with
    /// `t = dy·patch + dx` the texel inside the patch and `r = v·nL + l` the direction pair.
    Abtf {
        /// Patch edge `p` (3 in the paper).
        patch: usize,
    },
}

impl ModelKind {
    /// Texels per column: 1 for ABRDF, p² for ABTF.
    pub fn texels_per_column(self) -> usize {
        match self {
            ModelKind::Abrdf => 1,
            ModelKind::Abtf { patch } => patch * patch,
        }
    }

    /// Patch edge: 1 for ABRDF.
    pub fn patch(self) -> usize {
        match self {
            ModelKind::Abrdf => 1,
            ModelKind::Abtf { patch } => patch,
        }
    }
}

/// A linear model of one colour channel, as the sampling and reconstruction crates see it.
/// Object-safe: a `Box<dyn LinearModel>` can be chosen at run time.
pub trait LinearModel: Send + Sync {
    /// ABRDF or ABTF (with its patch size).
    fn kind(&self) -> ModelKind;
    /// The light directions the model's rows are defined on.
    fn lights(&self) -> &Sampling;
    /// The view directions the model's rows are defined on.
    fn views(&self) -> &Sampling;
    /// The channel the model describes.
    fn channel(&self) -> ModelChannel;
    /// The basis `U`: `n'×k`, orthonormal columns, column-major.
    fn basis(&self) -> ArrayView2<'_, f32>;
    /// Singular values belonging to the basis vectors, descending (length `k`).
    fn singular_values(&self) -> ArrayView1<'_, f32>;

    /// The data mean `μ` (length `n'`) for a model fitted on centred data, `None` for the
    /// default, mean-free models (method.md §3). [`LinearModel::project`] and
    /// [`LinearModel::reconstruct`] act on centred data: subtract `μ` before projecting and
    /// add it after reconstructing.
    fn mean(&self) -> Option<ArrayView1<'_, f32>> {
        None
    }

    /// Number of basis vectors `k`.
    fn components(&self) -> usize {
        self.basis().ncols()
    }

    /// Number of (light, view) pairs `n`.
    fn pairs(&self) -> usize {
        self.lights().len() * self.views().len()
    }

    /// Coefficients `Uᵀ D` of data columns `D` (`n'×m`), a `k×m` matrix.
    fn project(&self, data: ArrayView2<'_, f32>) -> Result<Array2<f32>> {
        let u = self.basis();
        if data.nrows() != u.nrows() {
            return Err(Error::mismatch("project: data rows", u.nrows(), data.nrows()));
        }
        Ok(btf_linalg::matmul(u.t(), data))
    }

    /// Data `U C` from coefficients `C` (`k×m`), an `n'×m` matrix.
    fn reconstruct(&self, coefficients: ArrayView2<'_, f32>) -> Result<Array2<f32>> {
        let u = self.basis();
        if coefficients.nrows() != u.ncols() {
            return Err(Error::mismatch(
                "reconstruct: coefficient rows (one per basis vector)",
                u.ncols(),
                coefficients.nrows(),
            ));
        }
        Ok(btf_linalg::matmul(u, coefficients))
    }
}

/// A fitted basis of one channel: the concrete [`LinearModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelModel {
    kind: ModelKind,
    channel: ModelChannel,
    lights: Sampling,
    views: Sampling,
    basis: Array2<f32>,
    singular_values: Array1<f32>,
    mean: Option<Array1<f32>>,
}

impl ChannelModel {
    /// A model from its parts; checks `basis` has `patch²·lights·views` rows and as many
    /// columns as there are singular values. Orthonormality is the fitter's promise and
    /// is not re-checked here (see [`ChannelModel::orthonormality_error`]).
    pub fn new(
        kind: ModelKind,
        channel: ModelChannel,
        lights: Sampling,
        views: Sampling,
        basis: Array2<f32>,
        singular_values: Array1<f32>,
    ) -> Result<Self> {
        let rows = kind.texels_per_column() * lights.len() * views.len();
        if basis.nrows() != rows || basis.ncols() != singular_values.len() {
            return Err(Error::mismatch(
                "ChannelModel::new: basis shape and singular values",
                format!(
                    "{rows} rows ({kind:?} at {}×{} directions) and one value per column",
                    lights.len(),
                    views.len()
                ),
                format!("{}×{} and {} values", basis.nrows(), basis.ncols(), singular_values.len()),
            ));
        }
        let basis = if basis.t().is_standard_layout() {
            basis
        } else {
            crate::eigen::to_column_major(basis.view())
        };
        Ok(ChannelModel { kind, channel, lights, views, basis, singular_values, mean: None })
    }

    /// A model from a fitted or merged [`EigenSpace`] (its mean, if any, is kept).
    ///
    /// # Errors
    /// As [`ChannelModel::new`].
    pub fn from_eigenspace(
        kind: ModelKind,
        channel: ModelChannel,
        lights: Sampling,
        views: Sampling,
        space: EigenSpace,
    ) -> Result<Self> {
        let model =
            ChannelModel::new(kind, channel, lights, views, space.basis, space.singular_values)?;
        match space.mean {
            Some(mean) => model.with_mean(mean),
            None => Ok(model),
        }
    }

    /// The model as an [`EigenSpace`] of `samples` data columns, for merging.
    pub fn to_eigenspace(&self, samples: u64) -> EigenSpace {
        EigenSpace {
            basis: self.basis.clone(),
            singular_values: self.singular_values.clone(),
            samples,
            mean: self.mean.clone(),
        }
    }

    /// Attaches the data mean of a centred fit (length `n'`).
    ///
    /// # Errors
    /// [`Error::Mismatch`] for a wrong length.
    pub fn with_mean(mut self, mean: Array1<f32>) -> Result<Self> {
        if mean.len() != self.basis.nrows() {
            return Err(Error::mismatch(
                "with_mean: mean length (the basis's rows)",
                self.basis.nrows(),
                mean.len(),
            ));
        }
        self.mean = Some(mean);
        Ok(self)
    }

    /// `max |UᵀU − I|`, computed in f64: how far the basis is from orthonormal.
    pub fn orthonormality_error(&self) -> f64 {
        let u = self.basis.mapv(f64::from);
        let g = btf_linalg::matmul(u.t(), u.view());
        let mut worst = 0.0f64;
        for ((i, j), v) in g.indexed_iter() {
            let e = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((v - e).abs());
        }
        worst
    }

    /// Keeps only the first `k` basis vectors (the largest singular values).
    pub fn truncate(&mut self, k: usize) {
        let k = k.min(self.basis.ncols());
        let mut basis = Array2::zeros((self.basis.nrows(), k).f());
        basis.assign(&self.basis.slice(ndarray::s![.., ..k]));
        self.basis = basis;
        self.singular_values = self.singular_values.slice(ndarray::s![..k]).to_owned();
    }
}

impl LinearModel for ChannelModel {
    fn kind(&self) -> ModelKind {
        self.kind
    }
    fn lights(&self) -> &Sampling {
        &self.lights
    }
    fn views(&self) -> &Sampling {
        &self.views
    }
    fn channel(&self) -> ModelChannel {
        self.channel
    }
    fn basis(&self) -> ArrayView2<'_, f32> {
        self.basis.view()
    }
    fn singular_values(&self) -> ArrayView1<'_, f32> {
        self.singular_values.view()
    }
    fn mean(&self) -> Option<ArrayView1<'_, f32>> {
        self.mean.as_ref().map(|m| m.view())
    }
}
