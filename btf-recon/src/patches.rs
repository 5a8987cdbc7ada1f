//! Patch positions of a texture and the batched reconstruct-and-blend engine.
//!
//! An ABTF model reconstructs p×p patches. A whole texture is covered by **every** patch
//! position (overlapping, no wrap-around): top-left corners `(x0, y0)` with
//! `0 ≤ x0 ≤ W − p`, `0 ≤ y0 ≤ H − p`. Each texel's result is the mean over all patches
//! that contain it, all positions weighted equally (method.md §4). Interior texels lie in
//! p² patches; a texel within `p − 1` of a border lies in fewer (a corner texel in exactly
//! one), so the border needs no padding and no special case: the divisor is the
//! texel's own coverage count ([`PatchGrid::coverage`]). An ABRDF model is the case
//! `p = 1`: one "patch" per texel, each covered once.
//!
//! The engine processes patch positions in batches of preallocated buffers: gather the
//! batch's input values into one matrix, one GEMM for the coefficients, one for the
//! reconstruction, scatter-add into the output; nothing is allocated per patch.
//!
//! Batches follow the rows of patch positions ([`batch_shape`]): when a whole row fits in a
//! batch, a batch is `r` whole rows, the rows `[g·r, (g + 1)·r)` of the texture; otherwise
//! each row is cut into batches from its left end. The `basis · coefficients` product,
//! which reads the whole `p²n × k` basis once per batch, then has as many columns as the
//! memory allows rather than at most one row's. A band of texel rows reconstructed from a
//! crop of the texture whose first row of positions is a multiple of `r`
//! ([`crop_rows`]) meets exactly the batches, GEMM shapes and summation order of the whole
//! texture, so its values are bit-identical to the whole texture's
//! (`reconstruct_model11_rows`, tiled reconstruction).

use std::ops::Range;

use btf_core::{Flow, Progress};
use ndarray::{ArrayView2, ArrayViewMut2, ShapeBuilder};
use rayon::prelude::*;

use crate::{Error, Result};

/// The patch positions of a `width×height` texture for patches of edge `patch`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PatchGrid {
    width: usize,
    height: usize,
    patch: usize,
}

impl PatchGrid {
    /// The grid of all p×p patch positions; the texture must hold at least one patch.
    pub fn new(width: usize, height: usize, patch: usize) -> Result<Self> {
        if patch == 0 || width < patch || height < patch {
            return Err(Error::TextureTooSmall { width, height, patch });
        }
        Ok(PatchGrid { width, height, patch })
    }

    /// Texels per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Patch edge p.
    pub fn patch(&self) -> usize {
        self.patch
    }

    /// Texels `W·H`.
    pub fn texels(&self) -> usize {
        self.width * self.height
    }

    /// Patch positions along x: `W − p + 1`.
    pub fn columns(&self) -> usize {
        self.width + 1 - self.patch
    }

    /// Patch positions along y: `H − p + 1`.
    pub fn rows(&self) -> usize {
        self.height + 1 - self.patch
    }

    /// All patch positions `(W − p + 1)(H − p + 1)`, indexed `j = y0·(W − p + 1) + x0`.
    pub fn positions(&self) -> usize {
        self.columns() * self.rows()
    }

    /// Top-left corner `(x0, y0)` of position `j`.
    pub fn position(&self, j: usize) -> (usize, usize) {
        (j % self.columns(), j / self.columns())
    }

    /// Texel index `y·W + x` of texel `t = dy·p + dx` of the patch at position `j`.
    pub fn texel_of(&self, j: usize, t: usize) -> usize {
        let (x0, y0) = self.position(j);
        (y0 + t / self.patch) * self.width + x0 + t % self.patch
    }

    /// How many patch positions contain texel `(x, y)`: p² inside, fewer within `p − 1`
    /// of a border, 1 at a corner.
    pub fn coverage(&self, x: usize, y: usize) -> usize {
        axis_coverage(self.width, self.patch, x) * axis_coverage(self.height, self.patch, y)
    }
}

/// Positions `x0 ∈ [max(0, i + 1 − p), min(i, len − p)]` whose patch covers coordinate `i`.
fn axis_coverage(len: usize, p: usize, i: usize) -> usize {
    let lo = (i + 1).saturating_sub(p);
    let hi = i.min(len - p);
    hi + 1 - lo
}

/// Default memory for one batch's buffers (gathered input, coefficients, reconstructed
/// patches): 512 MiB. An ABTF patch column at dome size (p = 3, 151 × 151 directions)
/// takes 0.9 MB to reconstruct and 1.6 MB to project, so a batch holds 2–4 rows of
/// positions of a 128-texel texture and, for reconstruction, one of a 400-texel texture;
/// ABRDF columns are 9 times smaller. Small next to the output BTF (1.5 GB per channel at
/// 128 × 128 texels).
pub const DEFAULT_BATCH_BYTES: usize = 512 << 20;

/// Bytes one patch position takes in a batch: `p²s` gathered inputs, `k` coefficients and
/// `p²n` reconstructed values, f32.
fn column_bytes(patch: usize, s: usize, k: usize, n: usize) -> usize {
    4 * (patch * patch * (s + n) + k)
}

/// How [`blend_patches`] cuts a texture `width` texels wide into batches, for patches of
/// edge `patch`, `s` inputs and `n` outputs per texel and `k` coefficients: `(r, c)`, `r`
/// whole rows of positions (`c = r·(W − p + 1)` positions) when a row fits in
/// `batch_bytes`, else pieces of `c` positions of one row (`r = 1`). Depends on the width,
/// never on the height, so a crop of the texture's rows is cut the same way.
pub(crate) fn batch_shape(
    width: usize,
    patch: usize,
    s: usize,
    k: usize,
    n: usize,
    batch_bytes: usize,
) -> (usize, usize) {
    let nx = width + 1 - patch;
    let columns = (batch_bytes / column_bytes(patch, s, k, n)).max(1);
    if columns >= nx { (columns / nx, columns / nx * nx) } else { (1, columns) }
}

/// The texel rows `[y0, y1)` of the crop from which a band of texel rows `rows` of a
/// texture `height` rows high is reconstructed bit-identically: the band's covering patch
/// positions (its rows and `p − 1` either side), widened to whole batches of `r` rows of
/// positions ([`batch_shape`]) aligned as the whole texture's.
pub(crate) fn crop_rows(
    rows: &Range<usize>,
    height: usize,
    patch: usize,
    r: usize,
) -> Range<usize> {
    let positions = height + 1 - patch;
    let first = rows.start.saturating_sub(patch - 1) / r * r;
    let last = rows.end.min(positions).div_ceil(r).saturating_mul(r).min(positions);
    first..last + patch - 1
}

/// Reconstruct-and-blend: for every patch position, `basis · (op · gathered) + offset`,
/// blended into `out` as the mean over the patches containing each texel.
///
/// - `src`: per texel `s` input values, texel-major (`src[texel·s + i]`), `W·H` texels;
/// - `op`: `k × p²s`, applied to a patch's input stacked texel by texel (`t·s + i`);
/// - `basis`: `p²n × k`, a patch's output stacked texel by texel (`t·n + r`);
/// - `offset`: `p²n` values added to every reconstructed patch (a model's mean), or none;
/// - `out`: `W·H·n` values, texel-major, overwritten.
///
/// `progress.advance` is called once per batch with the number of patch positions done.
#[allow(clippy::too_many_arguments)]
pub(crate) fn blend_patches(
    grid: PatchGrid,
    src: &[f32],
    s: usize,
    op: ArrayView2<'_, f32>,
    basis: ArrayView2<'_, f32>,
    offset: Option<&[f32]>,
    out: &mut [f32],
    batch_bytes: usize,
    progress: &dyn Progress,
) -> Result<()> {
    let p2 = grid.patch * grid.patch;
    let m = grid.texels();
    let k = op.nrows();
    let n = basis.nrows() / p2;
    assert!(
        src.len() == m * s,
        "blend_patches: src holds {} values, {m} texels × {s} expected",
        src.len()
    );
    assert!(
        op.ncols() == p2 * s && basis.ncols() == k && basis.nrows() == p2 * n,
        "blend_patches: shapes"
    );
    assert!(out.len() == m * n, "blend_patches: out holds {} values, {m}×{n} expected", out.len());
    assert!(offset.is_none_or(|o| o.len() == p2 * n), "blend_patches: offset length");
    out.fill(0.0);

    let positions = grid.positions();
    let nx = grid.columns();
    let (_, batch) = batch_shape(grid.width, grid.patch, s, k, n, batch_bytes);
    let whole_rows = batch >= nx;
    // One batch at most: the buffers need not be larger than the texture.
    let batch = batch.min(positions);
    let mut gathered = vec![0.0f32; p2 * s * batch];
    let mut coefs = vec![0.0f32; k * batch];
    let mut patches = vec![0.0f32; p2 * n * batch];

    let mut j0 = 0;
    while j0 < positions {
        // `r` whole rows at a time from the first row; or up to `batch` positions, never
        // past the end of the current row.
        let bc = if whole_rows { batch.min(positions - j0) } else { batch.min(nx - j0 % nx) };
        gather(grid, src, s, j0, &mut gathered[..p2 * s * bc]);
        {
            let g = ArrayView2::from_shape((p2 * s, bc).f(), &gathered[..p2 * s * bc])
                .expect("gather layout");
            let c =
                ArrayViewMut2::from_shape((k, bc).f(), &mut coefs[..k * bc]).expect("coef layout");
            btf_linalg::matmul_into(1.0, op, g, 0.0, c);
        }
        {
            let c = ArrayView2::from_shape((k, bc).f(), &coefs[..k * bc]).expect("coef layout");
            let dst = &mut patches[..p2 * n * bc];
            // With an offset, start every column from it and accumulate (beta = 1).
            let beta = match offset {
                Some(off) => {
                    dst.par_chunks_mut(p2 * n).for_each(|col| col.copy_from_slice(off));
                    1.0
                }
                None => 0.0,
            };
            let o = ArrayViewMut2::from_shape((p2 * n, bc).f(), dst).expect("patch layout");
            btf_linalg::matmul_into(1.0, basis, c, beta, o);
        }
        scatter_add(grid, n, j0, bc, &patches[..p2 * n * bc], out);
        j0 += bc;
        if progress.advance(bc as u64) == Flow::Stop {
            return Err(Error::Cancelled);
        }
    }
    divide_by_coverage(grid, n, out);
    Ok(())
}

/// Copies the inputs of positions `j0..j0 + cols` into `dst` (`p²s × cols`, column-major).
pub(crate) fn gather(grid: PatchGrid, src: &[f32], s: usize, j0: usize, dst: &mut [f32]) {
    let p2 = grid.patch * grid.patch;
    if s == 0 {
        return;
    }
    dst.par_chunks_mut(p2 * s).enumerate().for_each(|(b, col)| {
        for (t, part) in col.chunks_exact_mut(s).enumerate() {
            let texel = grid.texel_of(j0 + b, t);
            part.copy_from_slice(&src[texel * s..(texel + 1) * s]);
        }
    });
}

/// Adds the reconstructed patches of positions `j0..j0 + cols` (`p²n × cols`,
/// column-major) into `out`. Parallel over the output texels the batch touches, each
/// texel summing its own (at most p²) contributions, so no two threads write one value.
fn scatter_add(
    grid: PatchGrid,
    n: usize,
    j0: usize,
    cols: usize,
    patches: &[f32],
    out: &mut [f32],
) {
    let (p, w) = (grid.patch, grid.width);
    let (nx, ny) = (grid.columns(), grid.rows());
    let j1 = j0 + cols;
    let y_first = j0 / nx;
    let y_last = (j1 - 1) / nx + p; // exclusive texel row
    let rows = &mut out[y_first * w * n..y_last * w * n];
    rows.par_chunks_mut(n).enumerate().for_each(|(idx, acc)| {
        let (x, y) = (idx % w, y_first + idx / w);
        for dy in 0..p.min(y + 1) {
            let y0 = y - dy;
            if y0 >= ny {
                continue;
            }
            for dx in 0..p.min(x + 1) {
                let x0 = x - dx;
                if x0 >= nx {
                    continue;
                }
                let j = y0 * nx + x0;
                if j < j0 || j >= j1 {
                    continue;
                }
                let t = dy * p + dx;
                let col = (j - j0) * p * p * n + t * n;
                for (a, v) in acc.iter_mut().zip(&patches[col..col + n]) {
                    *a += v;
                }
            }
        }
    });
}

/// Turns the sums into means. f32 sums of at most p² terms: relative rounding ≤ p²·ε.
fn divide_by_coverage(grid: PatchGrid, n: usize, out: &mut [f32]) {
    if grid.patch == 1 || n == 0 {
        return;
    }
    out.par_chunks_mut(n).enumerate().for_each(|(texel, acc)| {
        let c = grid.coverage(texel % grid.width, texel / grid.width) as f32;
        acc.iter_mut().for_each(|a| *a /= c);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use btf_core::NoProgress;
    use ndarray::Array2;

    #[test]
    fn coverage_counts_by_brute_force() {
        for (w, h, p) in [(5, 4, 3), (3, 3, 3), (7, 2, 2), (4, 4, 1), (6, 5, 4)] {
            let grid = PatchGrid::new(w, h, p).unwrap();
            let mut counts = vec![0usize; w * h];
            for j in 0..grid.positions() {
                for t in 0..p * p {
                    counts[grid.texel_of(j, t)] += 1;
                }
            }
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(
                        grid.coverage(x, y),
                        counts[y * w + x],
                        "{w}×{h} p={p} at ({x},{y})"
                    );
                }
            }
            // Corners lie in one patch; the total is p² per position.
            assert_eq!(grid.coverage(0, 0), 1);
            assert_eq!(counts.iter().sum::<usize>(), grid.positions() * p * p);
        }
        assert!(PatchGrid::new(2, 5, 3).is_err() && PatchGrid::new(4, 4, 0).is_err());
    }

    /// op sums a patch's inputs, basis copies the sum to every output value: each patch
    /// reconstructs the constant "sum of its inputs", so texel (x, y) must be the mean of
    /// those sums over the patches covering it, computed here by brute force; batches of
    /// 1, 2, 5 and all positions must agree (batch boundaries inside and across rows).
    #[test]
    fn blend_is_the_mean_over_covering_patches() {
        let (w, h, p, s, n) = (6, 5, 3, 2, 3);
        let grid = PatchGrid::new(w, h, p).unwrap();
        let src: Vec<f32> = (0..w * h * s).map(|i| ((i * 7) % 11) as f32).collect();
        let op = Array2::<f32>::ones((1, p * p * s).f());
        let basis = Array2::<f32>::ones((p * p * n, 1).f());
        let mut sums = vec![0.0f64; grid.positions()];
        for (j, sum) in sums.iter_mut().enumerate() {
            for t in 0..p * p {
                let texel = grid.texel_of(j, t);
                *sum += src[texel * s..(texel + 1) * s].iter().map(|&v| v as f64).sum::<f64>();
            }
        }
        for cols in [1, 2, 5, grid.positions()] {
            let per_column = 4 * (p * p * s + 1 + p * p * n);
            let mut out = vec![f32::NAN; w * h * n];
            blend_patches(
                grid,
                &src,
                s,
                op.view(),
                basis.view(),
                None,
                &mut out,
                cols * per_column,
                &NoProgress,
            )
            .unwrap();
            for y in 0..h {
                for x in 0..w {
                    let mut acc = 0.0;
                    let mut count = 0;
                    for (j, sum) in sums.iter().enumerate() {
                        let (x0, y0) = grid.position(j);
                        if (x0..x0 + p).contains(&x) && (y0..y0 + p).contains(&y) {
                            acc += sum;
                            count += 1;
                        }
                    }
                    let want = acc / count as f64;
                    for r in 0..n {
                        let got = out[(y * w + x) * n + r] as f64;
                        // Sums of ≤ 18 small integers are exact in f32; the mean divides once.
                        assert!(
                            (got - want).abs() <= 1e-5 * want.abs().max(1.0),
                            "batch {cols} ({x},{y}): {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    /// A crop holds every position whose patch covers a band texel, starts on a batch
    /// boundary of the whole texture and ends on one or at the texture's end.
    #[test]
    fn crops_cover_the_band_in_whole_batches() {
        for h in 3..12 {
            for p in 1..=3.min(h) {
                let positions = h + 1 - p;
                for r in 1..6 {
                    for start in 0..h {
                        for end in start + 1..=h {
                            let crop = crop_rows(&(start..end), h, p, r);
                            let pos = crop.start..crop.end + 1 - p;
                            assert!(
                                crop.end <= h && pos.start % r == 0,
                                "{h} {p} {r} {start}..{end}"
                            );
                            assert!(pos.end % r == 0 || pos.end == positions);
                            for y0 in 0..positions {
                                // Position row y0 covers texel rows y0..y0 + p.
                                if y0 < end && start < y0 + p {
                                    assert!(pos.contains(&y0), "{h} {p} {r} {start}..{end}: {y0}");
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// With random operators, every band blended from its crop holds the bits of those rows
    /// of the whole texture, for batches of one position, part of a row, one row and
    /// several rows.
    #[test]
    fn crops_blend_bit_identically_to_the_whole() {
        let (w, h, p, s, n, k) = (6, 9, 3, 2, 3, 4);
        let value = |i: usize| ((i * 2654435761) % 1000) as f32 / 997.0 - 0.5;
        let src: Vec<f32> = (0..w * h * s).map(value).collect();
        let op = Array2::from_shape_fn((k, p * p * s).f(), |(a, b)| value(a * 31 + b * 7 + 1));
        let basis = Array2::from_shape_fn((p * p * n, k).f(), |(a, b)| value(a * 13 + b * 17 + 2));
        let blend = |rows: &Range<usize>, bytes: usize| {
            let grid = PatchGrid::new(w, rows.len(), p).unwrap();
            let mut out = vec![0.0f32; grid.texels() * n];
            let src = &src[rows.start * w * s..rows.end * w * s];
            blend_patches(
                grid,
                src,
                s,
                op.view(),
                basis.view(),
                None,
                &mut out,
                bytes,
                &NoProgress,
            )
            .unwrap();
            out
        };
        for columns in [1, 3, 4, 8, 12, 20, 100] {
            let bytes = columns * column_bytes(p, s, k, n);
            let (r, _) = batch_shape(w, p, s, k, n, bytes);
            let whole = blend(&(0..h), bytes);
            for start in 0..h {
                for end in start + 1..=h {
                    let crop = crop_rows(&(start..end), h, p, r);
                    let out = blend(&crop, bytes);
                    let band = &out[(start - crop.start) * w * n..(end - crop.start) * w * n];
                    let want = &whole[start * w * n..end * w * n];
                    assert!(
                        band.iter().zip(want).all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{columns} columns (r = {r}): band {start}..{end} differs"
                    );
                }
            }
        }
    }

    /// A patch operator that returns each patch's own input (op = I, basis = I, s = n)
    /// reproduces any texture exactly, border texels included: every patch containing a
    /// texel returns that texel's own value.
    #[test]
    fn identity_patches_blend_to_the_input() {
        let (w, h, p, n) = (5, 4, 2, 3);
        let grid = PatchGrid::new(w, h, p).unwrap();
        let src: Vec<f32> = (0..w * h * n).map(|i| (i as f32 * 0.37).sin()).collect();
        let eye = Array2::<f32>::eye(p * p * n);
        let mut out = vec![0.0; w * h * n];
        blend_patches(grid, &src, n, eye.view(), eye.view(), None, &mut out, 1 << 10, &NoProgress)
            .unwrap();
        for (a, b) in out.iter().zip(&src) {
            // ≤ 4 equal f32 values summed and divided by 4: exact up to 2 ulps.
            assert!((a - b).abs() <= 4.0 * f32::EPSILON * b.abs().max(1.0), "{a} vs {b}");
        }
        // An offset is added to every reconstructed patch, so once to every texel.
        let offset = vec![0.25f32; p * p * n];
        blend_patches(
            grid,
            &src,
            n,
            eye.view(),
            eye.view(),
            Some(&offset),
            &mut out,
            1 << 10,
            &NoProgress,
        )
        .unwrap();
        for (a, b) in out.iter().zip(&src) {
            assert!((a - b - 0.25).abs() <= 8.0 * f32::EPSILON, "{a} vs {b} + 0.25");
        }
    }
}
