//! A model seen at the measured (light, view) pairs: the rows of a sample set, and the
//! basis and mean restricted to them, shared by the solver and its cross-validation.

use btf_core::PairSet;
use btf_model::LinearModel;
use ndarray::{Array2, ShapeBuilder};

use crate::{Error, Result};

/// `pairs` as a [`PairSet`] of an `nl × nv` sampling, not empty; `what` ("sample set",
/// "measurement") names the list in the error.
pub(crate) fn pair_set(
    pairs: &[(usize, usize)],
    nl: usize,
    nv: usize,
    what: &'static str,
) -> Result<PairSet> {
    let set = PairSet::new(pairs.iter().copied(), nl, nv).map_err(|e| match e {
        btf_core::Error::PairOutOfRange { light, view, lights, views, .. } => {
            Error::PairOutOfRange { light, view, lights, views }
        }
        btf_core::Error::DuplicatePair { light, view, .. } => {
            Error::DuplicatePair { light, view, what }
        }
        other => other.into(),
    })?;
    if set.is_empty() {
        return Err(Error::invalid_parameter("measured pairs", format!("the {what} is empty")));
    }
    Ok(set)
}

/// Row indices `r = v·nL + l` of a sample set, checked against the model's samplings.
pub(crate) fn pair_rows(model: &dyn LinearModel, pairs: &[(usize, usize)]) -> Result<Vec<usize>> {
    let (nl, nv) = (model.lights().len(), model.views().len());
    Ok(pair_set(pairs, nl, nv, "sample set")?.rows())
}

/// `(I ⊗ M) μ` of a centred model (`p²ns`, row `t·ns + i`), in f64.
pub(crate) fn measured_mean(model: &dyn LinearModel, rows: &[usize]) -> Option<Vec<f64>> {
    let mu = model.mean()?;
    let (p2, n) = (model.kind().texels_per_column(), model.pairs());
    Some((0..p2).flat_map(|t| rows.iter().map(move |&r| f64::from(mu[t * n + r]))).collect())
}

/// `(I_{p²} ⊗ M) U` in f64 (`p²ns × k`, row `t·ns + i` = basis row `t·n + r_i`), its
/// columns scaled by `scale` when given (`MUΣ` for ridge).
pub(crate) fn measured_basis(
    model: &dyn LinearModel,
    rows: &[usize],
    scale: Option<&[f64]>,
) -> Array2<f64> {
    let u = model.basis();
    let (p2, n, ns, k) = (model.kind().texels_per_column(), model.pairs(), rows.len(), u.ncols());
    let mut mu = Array2::<f64>::zeros((p2 * ns, k).f());
    for (j, mut col) in mu.columns_mut().into_iter().enumerate() {
        let s = scale.map_or(1.0, |s| s[j]);
        let src = u.column(j);
        for t in 0..p2 {
            for (i, &r) in rows.iter().enumerate() {
                col[t * ns + i] = f64::from(src[t * n + r]) * s;
            }
        }
    }
    mu
}
