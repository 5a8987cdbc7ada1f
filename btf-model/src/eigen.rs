//! Eigenspace models and their merging (Hall, Marshall & Martin 2000).
//!
//! An [`EigenSpace`] is what a fit leaves of a data matrix `D` (`d×m`): the left singular
//! vectors `U` (`d×k`), the singular values, the sample count `m` and, optionally, the
//! column mean (then `U`, `Σ` describe the centred data `D − μ1ᵀ`). Two of them merge into
//! the model of the concatenated data without touching the data again.

use btf_linalg::{matmul, matmul_into, orthonormalize, thin_qr, thin_svd};
use ndarray::{Array1, Array2, ArrayView1, ArrayView2, Axis, ShapeBuilder, s};

use crate::{Error, Result};

/// A truncated SVD of a data matrix without its right singular vectors: the model that
/// eigenspace merging combines (linfa's `FitWith` slot).
#[derive(Debug, Clone, PartialEq)]
pub struct EigenSpace {
    /// `U`: `d×k`, orthonormal columns, column-major.
    pub basis: Array2<f32>,
    /// `σ₁ ≥ … ≥ σ_k ≥ 0`.
    pub singular_values: Array1<f32>,
    /// Number of data columns the model summarises.
    pub samples: u64,
    /// The column mean `μ` (`d`) if the model was fitted on centred data; `None` by default
    /// (method.md §3: no mean subtraction).
    pub mean: Option<Array1<f32>>,
}

impl EigenSpace {
    /// Checks the parts for consistency (shapes only).
    ///
    /// # Errors
    /// [`Error::Mismatch`] if `singular_values` or `mean` do not fit `basis`.
    pub fn new(
        basis: Array2<f32>,
        singular_values: Array1<f32>,
        samples: u64,
        mean: Option<Array1<f32>>,
    ) -> Result<Self> {
        if basis.ncols() != singular_values.len()
            || mean.as_ref().is_some_and(|m| m.len() != basis.nrows())
        {
            return Err(Error::mismatch(
                "EigenSpace::new: singular values and mean",
                format!(
                    "{} singular values (the basis's columns) and a mean of {} (its rows) if any",
                    basis.ncols(),
                    basis.nrows()
                ),
                format!(
                    "{} singular values and {}",
                    singular_values.len(),
                    mean.as_ref()
                        .map_or("no mean".to_string(), |m| format!("a mean of {}", m.len()))
                ),
            ));
        }
        let basis =
            if basis.t().is_standard_layout() { basis } else { to_column_major(basis.view()) };
        Ok(EigenSpace { basis, singular_values, samples, mean })
    }

    /// Dimension `d` of the data columns.
    pub fn dim(&self) -> usize {
        self.basis.nrows()
    }

    /// Number of basis vectors `k`.
    pub fn components(&self) -> usize {
        self.basis.ncols()
    }

    /// Keeps the `k` leading components.
    pub fn truncate(&mut self, k: usize) {
        if k < self.components() {
            self.basis = to_column_major(self.basis.slice(s![.., ..k]));
            self.singular_values = self.singular_values.slice(s![..k]).to_owned();
        }
    }

    /// `Σ σ_i²`: the energy (squared Frobenius norm) of the (centred) data the model
    /// captures, in f64.
    pub fn energy(&self) -> f64 {
        self.singular_values.iter().map(|&s| f64::from(s).powi(2)).sum()
    }

    /// The model of the union of the data of `self` and `other`, truncated to at most
    /// `keep` components (Hall, Marshall & Martin 2000, without the data):
    ///
    /// 1. `X = [U₂Σ₂]`, plus with means the column `√(n₁n₂/n)·(μ₂ − μ₁)` (the mean-update
    ///    term of the scatter matrix);
    /// 2. the residual `R = X − U₁U₁ᵀX` (Gram–Schmidt twice, so `R ⊥ U₁` to rounding);
    /// 3. an orthonormal `Q` of `R`'s range: thin QR, the SVD of the small triangular
    ///    factor to order the directions, one more projection against `U₁`, and only the
    ///    directions that keep at least half their norm after it (this drops the
    ///    numerically-null directions of a rank-deficient `R` instead of normalising
    ///    rounding noise into a vector that is not orthogonal to `U₁`);
    /// 4. the small SVD of `[[Σ₁, U₁ᵀX], [0, QᵀX]]` (in f64), `U = [U₁ Q]·Ũ`, truncated.
    ///
    /// Exact (to rounding) when nothing is truncated: the result spans the data of both
    /// models and has their joint singular values. With truncation the projection error of
    /// the union's data is at most the optimum plus twice the root of the discarded energy
    /// (`√(δ₁² + δ₂² + δ_keep²)`, see the tests).
    ///
    /// # Errors
    /// [`Error::Mismatch`] if the dimensions differ or only one model has a mean,
    /// [`Error::InvalidParameter`] for `keep == 0`, [`Error::Linalg`] from the small SVD.
    pub fn merge(&self, other: &EigenSpace, keep: usize) -> Result<EigenSpace> {
        if keep == 0 {
            return Err(Error::InvalidParameter {
                what: "merge",
                reason: "keep must be at least 1".into(),
            });
        }
        if self.dim() != other.dim() || self.mean.is_some() != other.mean.is_some() {
            let describe = |e: &EigenSpace| {
                format!(
                    "dimension {}, {}",
                    e.dim(),
                    if e.mean.is_some() { "with a mean" } else { "no mean" }
                )
            };
            return Err(Error::mismatch(
                "EigenSpace::merge: dimension and mean",
                describe(self),
                describe(other),
            ));
        }
        let d = self.dim();
        let (n1, n2) = (self.samples, other.samples);
        let n = n1 + n2;
        let u1 = self.basis.view();
        let k1 = u1.ncols();

        // 1. The new columns X.
        let extra = usize::from(self.mean.is_some());
        let q = other.components() + extra;
        let mut r = Array2::<f32>::zeros((d, q).f());
        for (j, (col, &sigma)) in
            other.basis.columns().into_iter().zip(&other.singular_values).enumerate()
        {
            r.column_mut(j).assign(&col.mapv(|x| x * sigma));
        }
        let mean = match (&self.mean, &other.mean) {
            (Some(m1), Some(m2)) => {
                let w = if n == 0 { 0.0 } else { ((n1 as f64 * n2 as f64) / n as f64).sqrt() };
                let mut c = r.column_mut(q - 1);
                for ((c, &a), &b) in c.iter_mut().zip(m1).zip(m2) {
                    *c = (w * (f64::from(b) - f64::from(a))) as f32;
                }
                let (w1, w2) =
                    if n == 0 { (0.5, 0.5) } else { (n1 as f64 / n as f64, n2 as f64 / n as f64) };
                Some(
                    m1.iter()
                        .zip(m2)
                        .map(|(&a, &b)| (w1 * f64::from(a) + w2 * f64::from(b)) as f32)
                        .collect(),
                )
            }
            _ => None,
        };

        // 2. Residual against U₁, twice; g accumulates U₁ᵀX.
        let mut g = matmul(u1.t(), r.view());
        matmul_into(-1.0, u1, g.view(), 1.0, r.view_mut());
        let g2 = matmul(u1.t(), r.view());
        matmul_into(-1.0, u1, g2.view(), 1.0, r.view_mut());
        g += &g2;

        // 3. Orthonormal basis of the residual's range.
        let qmat = residual_basis(u1, r.view())?;
        let t = matmul(qmat.t(), r.view());
        let kq = qmat.ncols();

        // 4. Small SVD of [[Σ₁, G], [0, T]] in f64.
        let mut small = Array2::<f64>::zeros((k1 + kq, k1 + q).f());
        for (i, &s) in self.singular_values.iter().enumerate() {
            small[[i, i]] = f64::from(s);
        }
        small.slice_mut(s![..k1, k1..]).assign(&g.mapv(f64::from));
        small.slice_mut(s![k1.., k1..]).assign(&t.mapv(f64::from));
        let svd = thin_svd(small.view())?;
        let k = keep.min(svd.s.len()).min(d);
        let w = svd.u.slice(s![.., ..k]).mapv(|x| x as f32);
        let mut basis = matmul(u1, w.slice(s![..k1, ..]));
        if kq > 0 {
            matmul_into(1.0, qmat.view(), w.slice(s![k1.., ..]), 1.0, basis.view_mut());
        }
        let singular_values = svd.s.slice(s![..k]).mapv(|x| x as f32);
        Ok(EigenSpace { basis, singular_values, samples: n, mean })
    }

    /// `‖(I − UUᵀ)(D − μ1ᵀ)‖_F / ‖D − μ1ᵀ‖_F` for data columns `D` (`d×m`), accumulated in
    /// f64: the relative projection error (method.md §4); 0 for all-zero data.
    ///
    /// # Errors
    /// [`Error::Mismatch`] if `D` has the wrong row count.
    pub fn projection_error(&self, data: ArrayView2<'_, f32>) -> Result<f64> {
        projection_error(self.basis.view(), self.mean.as_ref().map(|m| m.view()), data)
    }
}

/// Relative projection error of `data` on the orthonormal `basis`, after subtracting
/// `mean` when given; f64 accumulation. See [`EigenSpace::projection_error`].
///
/// # Errors
/// [`Error::Mismatch`] if the row counts differ.
pub fn projection_error(
    basis: ArrayView2<'_, f32>,
    mean: Option<ArrayView1<'_, f32>>,
    data: ArrayView2<'_, f32>,
) -> Result<f64> {
    if data.nrows() != basis.nrows() || mean.is_some_and(|m| m.len() != basis.nrows()) {
        return Err(Error::mismatch(
            "projection_error: data rows and mean length (the basis's rows)",
            basis.nrows(),
            format!("{} rows, mean {:?}", data.nrows(), mean.map(|m| m.len())),
        ));
    }
    // Blocks of columns keep the temporary small.
    let block = 256;
    let (mut err2, mut tot2) = (0.0f64, 0.0f64);
    let mut start = 0;
    while start < data.ncols() {
        let end = (start + block).min(data.ncols());
        let mut chunk = to_column_major(data.slice(s![.., start..end]));
        if let Some(mu) = mean {
            for mut col in chunk.columns_mut() {
                col -= &mu;
            }
        }
        let c = matmul(basis.t(), chunk.view());
        tot2 += chunk.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>();
        matmul_into(-1.0, basis, c.view(), 1.0, chunk.view_mut());
        err2 += chunk.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>();
        start = end;
    }
    Ok(if tot2 == 0.0 { 0.0 } else { (err2 / tot2).sqrt() })
}

/// Orthonormal columns spanning the numerically non-null range of `r`, orthogonal to `u1`.
pub(crate) fn residual_basis(
    u1: ArrayView2<'_, f32>,
    r: ArrayView2<'_, f32>,
) -> Result<Array2<f32>> {
    let (d, q) = r.dim();
    let k1 = u1.ncols();
    if q == 0 || k1 >= d {
        return Ok(Array2::zeros((d, 0).f()));
    }
    let (qr_q, qr_r) = thin_qr(r)?;
    let small = thin_svd(qr_r.mapv(f64::from).view())?;
    let smax = small.s.first().copied().unwrap_or(0.0);
    if smax == 0.0 {
        return Ok(Array2::zeros((d, 0).f()));
    }
    // Directions with σ below the rounding level of R carry nothing. R is f32 and its QR
    // has a backward error of about √q·ε_f32·‖R‖ (Householder, in practice); a floor that
    // grew with the row count d (as a worst-case bound does) would cut real directions of
    // tall models: at d = 205209 rows, d·ε is 2.4 % of ‖R‖ and dropped most of a log Y
    // basis, whose spectrum is dominated by one component.
    let floor = smax * 4.0 * (q as f64).sqrt() * f64::from(f32::EPSILON);
    let live = small.s.iter().take_while(|&&s| s > floor).count();
    let w = small.u.slice(s![.., ..live]).mapv(|x| x as f32);
    let mut p = matmul(qr_q.view(), w.view());
    let h = matmul(u1.t(), p.view());
    matmul_into(-1.0, u1, h.view(), 1.0, p.view_mut());
    let norms: Vec<f64> = p
        .columns()
        .into_iter()
        .map(|c| c.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>().sqrt())
        .collect();
    let kept: Vec<usize> = (0..live).filter(|&j| norms[j] > 0.5).take(d - k1).collect();
    if kept.is_empty() {
        return Ok(Array2::zeros((d, 0).f()));
    }
    let sel = p.select(Axis(1), &kept);
    let sel = to_column_major(sel.view());
    Ok(orthonormalize(sel.view()))
}

/// Merges many eigenspaces along a balanced binary tree, truncating to `keep` after each
/// merge. The tree depends only on the count: adjacent pairs first, an odd last one carried
/// up (the same tree [`TreeMerge`] builds incrementally).
///
/// # Errors
/// [`Error::InvalidParameter`] for an empty list, [`Error::Mismatch`] for incompatible
/// models, and as [`EigenSpace::merge`].
pub fn merge_tree(spaces: Vec<EigenSpace>, keep: usize) -> Result<EigenSpace> {
    let mut tree = TreeMerge::new(keep);
    for space in spaces {
        tree.push(space)?;
    }
    tree.finish()
}

/// A balanced tree merge fed one eigenspace at a time, holding at most `log₂(count) + 1`
/// models: a binary counter whose carries are merges.
#[derive(Debug, Clone)]
pub struct TreeMerge {
    keep: usize,
    /// (leaf count, model), leaf counts strictly decreasing, powers of two.
    stack: Vec<(u64, EigenSpace)>,
}

impl TreeMerge {
    /// An empty merge that keeps at most `keep` components after every step.
    pub fn new(keep: usize) -> Self {
        TreeMerge { keep, stack: Vec::new() }
    }

    /// Adds the next model (in a fixed order, for reproducible results).
    ///
    /// # Errors
    /// As [`EigenSpace::merge`].
    pub fn push(&mut self, space: EigenSpace) -> Result<()> {
        let mut item = (1u64, space);
        while let Some((count, _)) = self.stack.last() {
            if *count != item.0 {
                break;
            }
            let (count, left) = self.stack.pop().expect("checked non-empty");
            item = (count * 2, left.merge(&item.1, self.keep)?);
        }
        self.stack.push(item);
        Ok(())
    }

    /// Number of models pushed so far.
    pub fn leaves(&self) -> u64 {
        self.stack.iter().map(|(c, _)| c).sum()
    }

    /// Merges what is left, right to left, and returns the model of everything pushed.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if nothing was pushed; as [`EigenSpace::merge`].
    pub fn finish(mut self) -> Result<EigenSpace> {
        let (_, mut acc) = self.stack.pop().ok_or_else(|| {
            Error::invalid_parameter("TreeMerge::finish", "no eigenspaces were pushed")
        })?;
        while let Some((_, left)) = self.stack.pop() {
            acc = left.merge(&acc, self.keep)?;
        }
        acc.truncate(self.keep);
        Ok(acc)
    }
}

/// The eigenspace of a matrix given as a product of factors, `D = F·G` with `F` (`d×K`)
/// and `G` (`K×m`) — a Bonn FMF/DFMF channel: `F = U_c`, `G = SxV_cᵀ` (the file stores
/// `SxV_c` as `m×K`, so pass `sxv.t()`, a free view). No `d×m` product is formed: thin QR
/// of `F` and of `Gᵀ`, the SVD of the `K×K` product `R_F·R_Gᵀ`, `U = Q_F·W`, all in f64.
/// Keeps at most `k` components (and at most `K`).
///
/// # Errors
/// [`Error::Mismatch`] if the inner dimensions differ, [`Error::InvalidParameter`] for
/// `k == 0`, [`Error::Linalg`] for non-finite factors.
pub fn eigenspace_of_factors(
    f: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    k: usize,
) -> Result<EigenSpace> {
    if f.ncols() != g.nrows() {
        return Err(Error::mismatch(
            "eigenspace_of_factors: rows of G (the columns of F)",
            f.ncols(),
            g.nrows(),
        ));
    }
    let (qf, rf) = thin_qr(f.mapv(f64::from).view())?;
    small_svd_of_product(qf, rf.view(), g.mapv(f64::from).view(), g.ncols() as u64, k)
}

/// The eigenspace of the ABTF matrix (`p²·d × patches`) of a factored channel `D = F·G`
/// (see [`eigenspace_of_factors`]; `G` is `K × width·height`, texel `y·W + x`), for the
/// patches at `positions` (see [`crate::patch_positions`]). An ABTF column is
/// `(I_{p²} ⊗ F)·[g_{t₀}; …; g_{t_{p²−1}}]`, so the QR of `F` gives that of the big
/// factor, and only a `p²K × patches` matrix is formed.
///
/// # Errors
/// As [`eigenspace_of_factors`], and [`Error::Mismatch`] for a patch outside the texture.
pub fn eigenspace_of_abtf_factors(
    f: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    width: usize,
    height: usize,
    p: usize,
    positions: &[(usize, usize)],
    k: usize,
) -> Result<EigenSpace> {
    let kk = f.ncols();
    if p == 0 {
        return Err(Error::invalid_parameter(
            "eigenspace_of_abtf_factors",
            "the patch edge p is 0",
        ));
    }
    if g.nrows() != kk || g.ncols() != width * height {
        return Err(Error::mismatch(
            "eigenspace_of_abtf_factors: shape of G",
            format!("{kk}×{} (F's columns × the {width}×{height} texels)", width * height),
            format!("{}×{}", g.nrows(), g.ncols()),
        ));
    }
    let p2 = p * p;
    let mut stacked = Array2::<f64>::zeros((p2 * kk, positions.len()).f());
    for (j, &(x0, y0)) in positions.iter().enumerate() {
        if x0 + p > width || y0 + p > height {
            return Err(Error::mismatch(
                "eigenspace_of_abtf_factors: patch position",
                format!("a {p}×{p} patch inside the {width}×{height} texture"),
                format!("a patch at ({x0}, {y0})"),
            ));
        }
        for dy in 0..p {
            for dx in 0..p {
                let t = dy * p + dx;
                let texel = (y0 + dy) * width + x0 + dx;
                stacked
                    .slice_mut(s![t * kk..(t + 1) * kk, j])
                    .assign(&g.column(texel).mapv(f64::from));
            }
        }
    }
    let (qf, rf) = thin_qr(f.mapv(f64::from).view())?;
    // (I ⊗ R_F)·S, block by block.
    let mut rs = Array2::<f64>::zeros(stacked.raw_dim().f());
    for t in 0..p2 {
        let rows = s![t * kk..(t + 1) * kk, ..];
        matmul_into(1.0, rf.view(), stacked.slice(rows), 0.0, rs.slice_mut(rows));
    }
    // Its SVD; the left vectors are combined with I ⊗ Q_F.
    if k == 0 {
        return Err(Error::InvalidParameter {
            what: "eigenspace_of_abtf_factors",
            reason: "k must be at least 1".into(),
        });
    }
    let svd = thin_svd(rs.view())?;
    let kept = k.min(svd.s.len());
    let d = f.nrows();
    let mut basis = Array2::<f32>::zeros((p2 * d, kept).f());
    for t in 0..p2 {
        let block = matmul(qf.view(), svd.u.slice(s![t * kk..(t + 1) * kk, ..kept]));
        basis.slice_mut(s![t * d..(t + 1) * d, ..]).assign(&block.mapv(|x| x as f32));
    }
    let singular_values = svd.s.slice(s![..kept]).mapv(|x| x as f32);
    Ok(EigenSpace { basis, singular_values, samples: positions.len() as u64, mean: None })
}

/// `U` and `σ` of `Q·R·G` with `Q` orthonormal: thin QR of `Gᵀ`, SVD of `R·R_Gᵀ`.
fn small_svd_of_product(
    q: Array2<f64>,
    r: ArrayView2<'_, f64>,
    g: ArrayView2<'_, f64>,
    samples: u64,
    k: usize,
) -> Result<EigenSpace> {
    if k == 0 {
        return Err(Error::InvalidParameter {
            what: "eigenspace_of_factors",
            reason: "k must be at least 1".into(),
        });
    }
    let (_, rg) = thin_qr(g.t())?;
    let core = matmul(r, rg.t());
    let svd = thin_svd(core.view())?;
    let k = k.min(svd.s.len());
    let basis = matmul(q.view(), svd.u.slice(s![.., ..k])).mapv(|x| x as f32);
    let singular_values = svd.s.slice(s![..k]).mapv(|x| x as f32);
    Ok(EigenSpace { basis, singular_values, samples, mean: None })
}

/// A column-major copy of any view.
pub(crate) fn to_column_major<T: Copy>(a: ArrayView2<'_, T>) -> Array2<T> {
    let mut v = Vec::with_capacity(a.len());
    for col in a.columns() {
        v.extend(col.iter().copied());
    }
    Array2::from_shape_vec(a.raw_dim().f(), v).expect("length matches shape")
}
