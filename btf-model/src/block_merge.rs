//! Merging many eigenspaces at once: their orthonormal blocks stacked side by side, one
//! rotation at the end.
//!
//! A chain of pairwise merges ([`TreeMerge`](crate::TreeMerge)) rotates the whole basis
//! after every merge and projects each new block against a basis that the next merge
//! throws away again. [`BlockMerge`] keeps the basis as `B = [U₁ Q₂ … Q_L]` (each `Q_j`
//! the new directions of model `j`, orthogonal to everything before it) together with the
//! small coefficient matrix `C` that gives the pushed data in that basis (`X = B·C`), and
//! takes the SVD of `C` only when it must: once at the end, or when `B` would grow past
//! its width limit. Every pair of models is projected against each other once and the
//! `d`-row basis is rotated once: about half the arithmetic of the tree for the ABTF
//! fits of the paper's scale (11 models of 200 components, 2048 kept).

use btf_linalg::{matmul, thin_svd};
use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, s};

use crate::eigen::residual_basis;
use crate::{EigenSpace, Error, Result};

/// An eigenspace merge fed one model at a time that stacks the models' orthonormal
/// blocks and rotates once (see the module docs). Nothing is truncated until the stacked
/// basis would exceed its width (by default `2·keep` columns); then, and in
/// [`BlockMerge::finish`], the SVD of the coefficients keeps the `keep` leading
/// components.
///
/// Untruncated, the result is the model of all the pushed data to rounding, as with
/// [`TreeMerge`](crate::TreeMerge); the two differ in the rounding and, when something is
/// truncated, in where the truncations happen.
///
/// ```
/// use btf_model::{BlockMerge, Fitter};
/// use ndarray::Array2;
/// let d = Array2::from_shape_fn((8, 6), |(i, j)| ((i * 7 + j * 3) % 5) as f32 + (i == j) as u8 as f32);
/// let mut merge = BlockMerge::new(4);
/// for lo in [0, 2, 4] {
///     let block = d.slice(ndarray::s![.., lo..lo + 2]).to_owned();
///     merge.push(Fitter::ExactSvd.fit(block.view(), 2, 0).unwrap()).unwrap();
/// }
/// let model = merge.finish().unwrap();
/// assert_eq!((model.components(), model.samples), (4, 6));
/// ```
#[derive(Debug, Clone)]
pub struct BlockMerge {
    keep: usize,
    width: usize,
    state: Option<Stack>,
}

/// The merged models so far: `B` (`d×b`, column-major, orthonormal), `C` (`b×c`) with the
/// pushed columns `X = B·C`, the sample count, the running mean (f64) and the leaf count.
#[derive(Debug, Clone)]
struct Stack {
    dim: usize,
    basis: Vec<f32>,
    width: usize,
    coef: Array2<f64>,
    samples: u64,
    mean: Option<Array1<f64>>,
    leaves: u64,
}

impl Stack {
    fn basis(&self) -> ArrayView2<'_, f32> {
        ArrayView2::from_shape((self.dim, self.width).f(), &self.basis[..self.dim * self.width])
            .expect("the basis holds dim·width values")
    }

    /// Replaces `B`, `C` by the `keep` leading components of `B·C`: `B·W`, `diag(σ)`.
    fn compress(&mut self, keep: usize) -> Result<Array1<f64>> {
        let svd = thin_svd(self.coef.view())?;
        let k = keep.min(svd.s.len()).min(self.dim);
        let w = svd.u.slice(s![.., ..k]).mapv(|x| x as f32);
        let rotated = matmul(self.basis(), w.view());
        self.basis = column_major_vec(rotated.view());
        self.width = k;
        let sigma = svd.s.slice(s![..k]).to_owned();
        self.coef = Array2::from_diag(&sigma);
        Ok(sigma)
    }
}

impl BlockMerge {
    /// An empty merge that keeps at most `keep` components, compressing whenever the
    /// stacked basis would exceed `2·keep` columns.
    pub fn new(keep: usize) -> Self {
        BlockMerge::with_width(keep, keep.saturating_mul(2))
    }

    /// As [`BlockMerge::new`], compressing whenever the stacked basis would exceed `width`
    /// columns; so it holds at most `max(width, keep + q)` columns (`q` the widest model's
    /// components), `d` f32 values each. A `width` at or below `keep` compresses before
    /// every model but the first.
    pub fn with_width(keep: usize, width: usize) -> Self {
        BlockMerge { keep, width, state: None }
    }

    /// Number of models pushed so far.
    pub fn leaves(&self) -> u64 {
        self.state.as_ref().map_or(0, |s| s.leaves)
    }

    /// Adds the next model (in a fixed order, for reproducible results).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `keep == 0`, [`Error::Mismatch`] if the dimension
    /// differs from the first model's or only one of them has a mean, [`Error::Linalg`]
    /// from the small decompositions.
    pub fn push(&mut self, space: EigenSpace) -> Result<()> {
        if self.keep == 0 {
            return Err(Error::invalid_parameter("BlockMerge", "keep must be at least 1"));
        }
        let Some(stack) = self.state.as_mut() else {
            let k = space.components();
            self.state = Some(Stack {
                dim: space.dim(),
                basis: column_major_vec(space.basis.view()),
                width: k,
                coef: Array2::from_diag(&space.singular_values.mapv(f64::from)),
                samples: space.samples,
                mean: space.mean.map(|m| m.mapv(f64::from)),
                leaves: 1,
            });
            return Ok(());
        };
        if stack.dim != space.dim() || stack.mean.is_some() != space.mean.is_some() {
            let describe = |d: usize, mean: bool| {
                format!("dimension {d}, {}", if mean { "with a mean" } else { "no mean" })
            };
            return Err(Error::mismatch(
                "BlockMerge::push: dimension and mean (the first model's)",
                describe(stack.dim, stack.mean.is_some()),
                describe(space.dim(), space.mean.is_some()),
            ));
        }
        let x = new_columns(stack, &space);
        let q = x.ncols();
        if stack.width + q > self.width && stack.width > 0 {
            stack.compress(self.keep)?;
        }
        stack.append(x)?;
        stack.samples += space.samples;
        stack.leaves += 1;
        Ok(())
    }

    /// The model of everything pushed, truncated to `keep` components.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if nothing was pushed or `keep == 0`; [`Error::Linalg`]
    /// from the small SVD.
    pub fn finish(self) -> Result<EigenSpace> {
        let Some(mut stack) = self.state else {
            return Err(Error::invalid_parameter("BlockMerge::finish", "no models were pushed"));
        };
        if self.keep == 0 {
            return Err(Error::invalid_parameter("BlockMerge", "keep must be at least 1"));
        }
        if stack.leaves == 1 {
            // One model: it is its own SVD (`C` is its diagonal), no rotation needed.
            let mut space = EigenSpace::new(
                Array2::from_shape_vec((stack.dim, stack.width).f(), stack.basis)
                    .expect("the basis holds dim·width values"),
                stack.coef.diag().mapv(|x| x as f32),
                stack.samples,
                stack.mean.map(|m| m.mapv(|x| x as f32)),
            )?;
            space.truncate(self.keep);
            return Ok(space);
        }
        let sigma = stack.compress(self.keep)?;
        let basis = Array2::from_shape_vec((stack.dim, stack.width).f(), stack.basis)
            .expect("the basis holds dim·width values");
        EigenSpace::new(
            basis,
            sigma.mapv(|x| x as f32),
            stack.samples,
            stack.mean.map(|m| m.mapv(|x| x as f32)),
        )
    }
}

impl Stack {
    /// Adds the columns `x` (`d×q`) to `X = B·C`: `G = Bᵀx`, the residual `R = x − B·G`,
    /// its new directions `Q ⊥ B` and `T = QᵀR`, then `B ← [B Q]`, `C ← [[C, G], [0, T]]`.
    ///
    /// One projection of `x` suffices here, where [`EigenSpace::merge`] projects twice:
    /// the directions `Q` are projected against `B` again inside `residual_basis`, so
    /// `B` stays orthonormal, and what the single pass leaves of `x` along `B`
    /// (`BᵀR`, rounding of order `ε‖x‖`) is below the f32 precision of the data.
    fn append(&mut self, mut x: Array2<f32>) -> Result<()> {
        let (b, c, q) = (self.width, self.coef.ncols(), x.ncols());
        let basis = self.basis();
        let g = matmul(basis.t(), x.view());
        btf_linalg::matmul_into(-1.0, basis, g.view(), 1.0, x.view_mut());
        let new = residual_basis(basis, x.view())?;
        let t = matmul(new.t(), x.view());
        let kq = new.ncols();
        let mut coef = Array2::<f64>::zeros((b + kq, c + q).f());
        coef.slice_mut(s![..b, ..c]).assign(&self.coef);
        coef.slice_mut(s![..b, c..]).assign(&g.mapv(f64::from));
        coef.slice_mut(s![b.., c..]).assign(&t.mapv(f64::from));
        self.coef = coef;
        self.basis.reserve_exact(self.dim * kq);
        for col in new.columns() {
            self.basis.extend(col.iter().copied());
        }
        self.width = b + kq;
        Ok(())
    }
}

/// The columns model `space` adds to the stack, `U₂Σ₂`, plus with means the column
/// `√(n₁n₂/n)·(μ₂ − μ₁)`; updates the stack's running mean to that of the union.
fn new_columns(stack: &mut Stack, space: &EigenSpace) -> Array2<f32> {
    let d = stack.dim;
    let extra = usize::from(space.mean.is_some());
    let k = space.components();
    let mut x = Array2::<f32>::zeros((d, k + extra).f());
    for (j, (col, &sigma)) in
        space.basis.columns().into_iter().zip(&space.singular_values).enumerate()
    {
        x.column_mut(j).assign(&col.mapv(|v| v * sigma));
    }
    if let (Some(m1), Some(m2)) = (stack.mean.as_mut(), space.mean.as_ref()) {
        let (n1, n2) = (stack.samples as f64, space.samples as f64);
        let n = n1 + n2;
        let w = if n == 0.0 { 0.0 } else { (n1 * n2 / n).sqrt() };
        let (w1, w2) = if n == 0.0 { (0.5, 0.5) } else { (n1 / n, n2 / n) };
        let mut col = x.column_mut(k);
        for ((c, a), &b) in col.iter_mut().zip(m1.iter_mut()).zip(m2) {
            let b = f64::from(b);
            *c = (w * (b - *a)) as f32;
            *a = w1 * *a + w2 * b;
        }
    }
    x
}

/// The values of `a` in column-major order.
fn column_major_vec(a: ArrayView2<'_, f32>) -> Vec<f32> {
    let mut v = Vec::with_capacity(a.len());
    for col in a.columns() {
        v.extend(col.iter().copied());
    }
    v
}
