//! What loading promises about a channel's bases: finite values, ordered singular values
//! and orthonormal columns.

use std::path::Path;

use crate::tensors::file_error;
use crate::{ChannelModel, LinearModel, Result};

/// Random probes of the orthonormality check.
const ORTHONORMALITY_PROBES: usize = 2;

/// Tolerance of `‖UᵀU g − g‖ / ‖g‖` for a basis of `k` columns: storage in f32 rounds each
/// entry by at most `ε/2` relative, so `|(UᵀU − I)ᵢⱼ| ≤ ε` and `‖UᵀU − I‖₂ ≤ k·ε` for a
/// basis orthonormal before rounding; a factor 16 covers the f32 products of merging.
pub fn orthonormality_tolerance(k: usize) -> f64 {
    16.0 * k.max(1) as f64 * f64::from(f32::EPSILON)
}

/// What loading promises about a channel: finite values, singular values finite,
/// non-negative and descending, and orthonormal columns within
/// [`orthonormality_tolerance`] (checked on random vectors, `O(n'·k)` per probe).
pub(super) fn validate(path: &Path, model: &ChannelModel) -> Result<()> {
    let name = model.channel().name();
    let bad = |what: String| Err(file_error(path, format!("channel {name}: {what}")));
    if let Some(((r, c), v)) = model.basis().indexed_iter().find(|(_, v)| !v.is_finite()) {
        return bad(format!("basis value {v} at row {r}, column {c} is not finite"));
    }
    if let Some(mean) = model.mean()
        && let Some((i, v)) = mean.iter().enumerate().find(|(_, v)| !v.is_finite())
    {
        return bad(format!("mean value {v} at row {i} is not finite"));
    }
    let sv = model.singular_values();
    for (i, &s) in sv.iter().enumerate() {
        if !s.is_finite() || s < 0.0 {
            return bad(format!("singular value {i} is {s}; they must be finite and >= 0"));
        }
        if i > 0 && s > sv[i - 1] {
            return bad(format!(
                "singular values not descending: σ{} = {} < σ{i} = {s}",
                i - 1,
                sv[i - 1]
            ));
        }
    }
    let u = model.basis();
    let k = u.ncols();
    let tol = orthonormality_tolerance(k);
    // A fixed SplitMix64 stream: the check is reproducible, yet no basis is built to pass it.
    let mut state = 0x5eed_u64;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..ORTHONORMALITY_PROBES.min(k) {
        let g: Vec<f64> = (0..k).map(|_| next()).collect();
        let mut h = vec![0.0f64; u.nrows()];
        for (col, &gj) in u.columns().into_iter().zip(&g) {
            for (hi, &x) in h.iter_mut().zip(col) {
                *hi += gj * f64::from(x);
            }
        }
        let (mut err, mut norm) = (0.0f64, 0.0f64);
        for (col, &gj) in u.columns().into_iter().zip(&g) {
            let dot: f64 = col.iter().zip(&h).map(|(&x, &hi)| f64::from(x) * hi).sum();
            err += (dot - gj) * (dot - gj);
            norm += gj * gj;
        }
        let rel = (err / norm).sqrt();
        if rel.is_nan() || rel > tol {
            return bad(format!(
                "basis not orthonormal: ‖UᵀU g − g‖/‖g‖ = {rel:.3e} for a random g, tolerance {tol:.3e} (16·k·ε_f32, k = {k})"
            ));
        }
    }
    Ok(())
}
