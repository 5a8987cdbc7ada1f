//! The data matrices the models are fitted on (method.md §3).
//!
//! - ABRDF matrix: a column per texel, `n×m`; it *is* the BTF's channel matrix, so
//!   [`abrdf_matrix`] is a zero-copy view.
//! - ABTF matrix: a column per `p×p` patch, the `p²` ABRDFs of the patch stacked, `p²·n`
//!   rows with row index `t·n + r`, `t = dy·p + dx`, `r = v·nL + l` (as [`crate::ModelKind`]).
//!   Patches are addressed by their top-left texel `(x, y)`.

use btf_core::{Btf, Limits};
use ndarray::{Array2, ArrayView1, ArrayView2, ArrayViewMut2, ShapeBuilder};

use crate::{Error, Result};

/// Which patch positions an ABTF matrix holds: the layout of patches over a texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchLayout {
    /// Non-overlapping `p×p` tiles from the top-left texel: `⌊W/p⌋·⌊H/p⌋` patches, the
    /// right and bottom remainders unused (a 128² crop with p = 3 gives 42·42 = 1764).
    /// For fitting (method.md §3).
    NonOverlapping,
    /// Every position: `(W−p+1)·(H−p+1)` overlapping patches. For reconstruction, where
    /// every texel's value is blended from all patches containing it (method.md §4).
    Every,
}

/// Top-left texels `(x, y)` of the patches of a `width×height` texture, in column order
/// of the ABTF matrix: row-major over patch positions (`x` fastest).
///
/// Empty if the texture is smaller than one patch or `p == 0`.
pub fn patch_positions(
    width: usize,
    height: usize,
    p: usize,
    layout: PatchLayout,
) -> Vec<(usize, usize)> {
    if p == 0 || width < p || height < p {
        return Vec::new();
    }
    match layout {
        PatchLayout::NonOverlapping => {
            let (nx, ny) = (width / p, height / p);
            (0..ny).flat_map(|j| (0..nx).map(move |i| (i * p, j * p))).collect()
        }
        PatchLayout::Every => {
            let (nx, ny) = (width - p + 1, height - p + 1);
            (0..ny).flat_map(|y| (0..nx).map(move |x| (x, y))).collect()
        }
    }
}

/// The ABRDF matrix of one channel: `n×m`, a column per texel (`y·W + x`), column-major.
/// A view of the BTF's storage, no copy.
///
/// # Errors
/// [`Error::Mismatch`] if the channel does not exist.
pub fn abrdf_matrix(btf: &Btf, channel: usize) -> Result<ArrayView2<'_, f32>> {
    check_channel(btf, channel)?;
    Ok(btf.channel_matrix(channel))
}

/// The ABTF matrix of one channel: `p²·n × patches`, column-major, patches as listed by
/// [`patch_positions`]. The allocation is checked against [`Limits::default`] first (at
/// 128² texels and 151² directions the `Every` layout needs 13 GB: use
/// [`abtf_matrix_into`] in batches for that).
///
/// # Errors
/// [`Error::Mismatch`] for a missing channel or a texture smaller than one patch,
/// [`Error::InvalidParameter`] for `p == 0`; [`Error::Io`] (`TooLarge`) if the matrix exceeds the memory limit.
pub fn abtf_matrix(
    btf: &Btf,
    channel: usize,
    p: usize,
    layout: PatchLayout,
) -> Result<Array2<f32>> {
    check_channel(btf, channel)?;
    let positions = patch_positions(btf.width(), btf.height(), p, layout);
    if positions.is_empty() {
        return Err(Error::mismatch(
            "abtf_matrix: texture size",
            format!("at least {p}×{p} texels (one patch)"),
            format!("{}×{}", btf.width(), btf.height()),
        ));
    }
    let rows = p * p * btf.pairs();
    let count = Limits::default().check(
        &format!("ABTF matrix of {} {p}×{p} patches", positions.len()),
        rows as u128 * positions.len() as u128,
        4,
    )?;
    debug_assert_eq!(count, rows * positions.len());
    let mut out = Array2::<f32>::zeros((rows, positions.len()).f());
    abtf_matrix_into(btf, channel, p, &positions, out.view_mut())?;
    Ok(out)
}

/// Fills `out` (`p²·n × positions.len()`, any layout; column-major is fastest) with the
/// ABTF columns of the patches whose top-left texels are `positions`. Allocates nothing:
/// the allocation-free inner step of a patch loop.
///
/// # Errors
/// [`Error::Mismatch`] for a missing channel, a wrong `out` shape, or a patch that does
/// not lie inside the texture.
pub fn abtf_matrix_into(
    btf: &Btf,
    channel: usize,
    p: usize,
    positions: &[(usize, usize)],
    mut out: ArrayViewMut2<'_, f32>,
) -> Result<()> {
    check_channel(btf, channel)?;
    let n = btf.pairs();
    let rows = p * p * n;
    if p == 0 {
        return Err(Error::invalid_parameter("abtf_matrix_into", "the patch edge p is 0"));
    }
    if out.dim() != (rows, positions.len()) {
        return Err(Error::mismatch(
            "abtf_matrix_into: buffer shape",
            format!(
                "{rows}×{} ({} {p}×{p} patches at {n} direction pairs)",
                positions.len(),
                positions.len()
            ),
            format!("{}×{}", out.nrows(), out.ncols()),
        ));
    }
    for (j, &(x0, y0)) in positions.iter().enumerate() {
        if x0 + p > btf.width() || y0 + p > btf.height() {
            return Err(Error::mismatch(
                "abtf_matrix_into: patch position",
                format!("a {p}×{p} patch inside the {}×{} texture", btf.width(), btf.height()),
                format!("a patch at ({x0}, {y0})"),
            ));
        }
        let mut column = out.column_mut(j);
        match column.as_slice_mut() {
            Some(dst) => {
                for dy in 0..p {
                    for dx in 0..p {
                        let t = dy * p + dx;
                        dst[t * n..(t + 1) * n].copy_from_slice(btf.abrdf(
                            channel,
                            x0 + dx,
                            y0 + dy,
                        ));
                    }
                }
            }
            None => {
                for dy in 0..p {
                    for dx in 0..p {
                        let t = dy * p + dx;
                        column
                            .slice_mut(ndarray::s![t * n..(t + 1) * n])
                            .assign(&ArrayView1::from(btf.abrdf(channel, x0 + dx, y0 + dy)));
                    }
                }
            }
        }
    }
    Ok(())
}

fn check_channel(btf: &Btf, channel: usize) -> Result<()> {
    if channel >= btf.channel_count() {
        return Err(Error::mismatch(
            "channel index",
            format!("below {} ({:?})", btf.channel_count(), btf.channel_names()),
            channel,
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use btf_core::Sampling;

    fn numbered(w: usize, h: usize) -> Btf {
        let s = Sampling::regular_hemisphere(1, 3);
        let mut btf = Btf::zeros(w, h, Btf::rgb_names(), s.clone(), s, &Limits::default()).unwrap();
        for (i, v) in btf.data_mut().iter_mut().enumerate() {
            *v = i as f32;
        }
        btf
    }

    #[test]
    fn positions_match_the_paper_counts() {
        assert_eq!(patch_positions(128, 128, 3, PatchLayout::NonOverlapping).len(), 42 * 42);
        assert_eq!(patch_positions(128, 128, 3, PatchLayout::Every).len(), 126 * 126);
        assert_eq!(patch_positions(7, 5, 3, PatchLayout::NonOverlapping), vec![(0, 0), (3, 0)]);
        assert_eq!(patch_positions(4, 3, 3, PatchLayout::Every), vec![(0, 0), (1, 0)]);
        assert!(patch_positions(2, 9, 3, PatchLayout::Every).is_empty());
    }

    #[test]
    fn abrdf_matrix_is_the_channel_view() {
        let btf = numbered(3, 2);
        let a = abrdf_matrix(&btf, 2).unwrap();
        assert_eq!(a.as_ptr(), btf.channel_matrix(2).as_ptr());
        assert!(abrdf_matrix(&btf, 3).is_err());
    }

    #[test]
    fn abtf_rows_follow_t_n_plus_r() {
        let btf = numbered(7, 5);
        let n = btf.pairs();
        let p = 2;
        let m = abtf_matrix(&btf, 1, p, PatchLayout::Every).unwrap();
        let pos = patch_positions(7, 5, p, PatchLayout::Every);
        assert_eq!(m.dim(), (p * p * n, 6 * 4));
        for (j, &(x0, y0)) in pos.iter().enumerate() {
            for dy in 0..p {
                for dx in 0..p {
                    for r in 0..n {
                        assert_eq!(
                            m[[(dy * p + dx) * n + r, j]],
                            btf.abrdf(1, x0 + dx, y0 + dy)[r]
                        );
                    }
                }
            }
        }
        // A row-major buffer gets the same values.
        let mut rm = Array2::<f32>::zeros((p * p * n, pos.len()));
        abtf_matrix_into(&btf, 1, p, &pos, rm.view_mut()).unwrap();
        assert_eq!(rm, m);
    }

    #[test]
    fn abtf_rejects_bad_requests() {
        let btf = numbered(4, 4);
        let n = btf.pairs();
        let mut buf = Array2::<f32>::zeros((9 * n, 1).f());
        assert!(abtf_matrix_into(&btf, 0, 3, &[(2, 0)], buf.view_mut()).is_err());
        assert!(abtf_matrix_into(&btf, 0, 3, &[(1, 1), (0, 0)], buf.view_mut()).is_err());
        abtf_matrix_into(&btf, 0, 3, &[(1, 1)], buf.view_mut()).unwrap();
        assert!(abtf_matrix(&btf, 0, 5, PatchLayout::NonOverlapping).is_err());
        assert!(abtf_matrix(&btf, 0, 0, PatchLayout::NonOverlapping).is_err());
    }
}
