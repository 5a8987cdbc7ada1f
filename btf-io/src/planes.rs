//! Factor planes shared by DFMF and FMF (docs/formats.md §4, §5): locating them, decoding a crop as
//! one GEMM per channel on f32-converted planes, and writing truncated SVD factors.

use std::io::{self, Read, Seek, Write};

use half::f16;
use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder, s};

use crate::header::Input;
use crate::selection::{Crop, Selection};
use crate::{Btf, Error, Limits, Result};

/// One stored matrix: `rows × stride` scalars of `scalar` bytes, row-major, at `offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Plane {
    pub(crate) offset: u64,
    pub(crate) rows: u64,
    pub(crate) stride: u64,
    pub(crate) scalar: u8,
}

/// Checks a scalar-size byte (2 = f16, 4 = f32, 8 = f64).
pub(crate) fn check_scalar<R: Read + Seek>(input: &Input<R>, at: u64, s: u8) -> Result<u8> {
    match s {
        2 | 4 | 8 => Ok(s),
        other => {
            Err(input
                .invalid(at, format!("scalar size {other} (known: 2 = f16, 4 = f32, 8 = f64)")))
        }
    }
}

/// Locates a `rows × stride` plane at the current position and skips it, checking that
/// it lies inside the file.
pub(crate) fn locate<R: Read + Seek>(
    input: &mut Input<R>,
    rows: u64,
    stride: u64,
    scalar: u8,
    what: &str,
) -> Result<Plane> {
    let bytes = u128::from(rows) * u128::from(stride) * u128::from(scalar);
    if bytes > u128::from(input.remaining()) {
        return Err(input.invalid(
            input.pos(),
            format!(
                "truncated: {what} ({rows}×{stride} values of {scalar} bytes) needs {bytes} bytes, the file has {} left",
                input.remaining()
            ),
        ));
    }
    let plane = Plane { offset: input.pos(), rows, stride, scalar };
    input.skip(bytes as u64, what)?;
    Ok(plane)
}

/// Converts one little-endian scalar.
#[inline]
fn scalar_to_f32(bytes: &[u8]) -> f32 {
    match bytes.len() {
        2 => f16::from_le_bytes([bytes[0], bytes[1]]).to_f32(),
        4 => f32::from_le_bytes(bytes.try_into().expect("4 bytes")),
        _ => f64::from_le_bytes(bytes.try_into().expect("8 bytes")) as f32,
    }
}

/// Appends rows `first..first + count` of `plane`, their first `k` entries as f32, to `out`
/// (row-major `count × k`). Non-finite values are an [`Error::Invalid`] at their offset.
pub(crate) fn read_rows<R: Read + Seek>(
    input: &mut Input<R>,
    plane: &Plane,
    what: &str,
    first: u64,
    count: u64,
    k: usize,
    out: &mut Vec<f32>,
) -> Result<()> {
    debug_assert!(first + count <= plane.rows && k as u64 <= plane.stride);
    let s = plane.scalar as usize;
    let row_bytes = plane.stride as usize * s;
    if row_bytes == 0 || count == 0 {
        return Ok(());
    }
    // Read in blocks of whole rows, about 4 MB each.
    let rows_per_block = ((4 << 20) / row_bytes).max(1) as u64;
    let mut buf = Vec::new();
    let mut row = first;
    input.seek(plane.offset + first * row_bytes as u64)?;
    while row < first + count {
        let n = rows_per_block.min(first + count - row);
        buf.resize(n as usize * row_bytes, 0);
        let block_at = input.pos();
        input.read_exact(&mut buf, what)?;
        for (r, bytes) in buf.chunks_exact(row_bytes).enumerate() {
            for (j, v) in bytes[..k * s].chunks_exact(s).enumerate() {
                let x = scalar_to_f32(v);
                if !x.is_finite() {
                    let at = block_at + (r * row_bytes + j * s) as u64;
                    return Err(input.invalid(
                        at,
                        format!("{what}: value {x} at row {}, component {j} (the planes must be finite)", row + r as u64),
                    ));
                }
                out.push(x);
            }
        }
        row += n;
    }
    Ok(())
}

/// One factorisation `D = P · Tᵀ`: `P` indexed by direction pair, `T` by texel. One of the
/// two may interleave the channels (FMF: row `pair·nC + c` or `texel·nC + c`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Factors {
    pub(crate) dir: Plane,
    pub(crate) texel: Plane,
    /// Rows of `dir` per direction pair (1, or `nC` for standard FMF).
    pub(crate) dir_interleave: usize,
    /// Rows of `texel` per texel (1, or `nC` for transposed FMF).
    pub(crate) texel_interleave: usize,
}

/// Decodes the crop of `f` into channels `first_channel..` of `out` (which is
/// `crop.width × crop.height`), using the first `k` components: one
/// `btf_linalg::matmul_into` per channel, `P_c (n×k) · T_cᵀ (k×texels)`, written straight
/// into the channel matrix.
#[allow(clippy::too_many_arguments)]
pub(crate) fn decode<R: Read + Seek>(
    input: &mut Input<R>,
    f: &Factors,
    what: &str,
    k: usize,
    width: usize,
    crop: Crop,
    sel: &Selection,
    out: &mut Btf,
    first_channel: usize,
    limits: &Limits,
) -> Result<()> {
    let groups = f.dir_interleave.max(f.texel_interleave);
    if k == 0 {
        for c in first_channel..first_channel + groups {
            out.channel_matrix_mut(c).fill(0.0);
        }
        return Ok(());
    }
    let (p, t) = read_planes(input, f, what, k, width, crop, sel, limits)?;
    let ti = f.texel_interleave;
    for g in 0..groups {
        let pg =
            if f.dir_interleave > 1 { p.slice(s![g..;f.dir_interleave, ..]) } else { p.view() };
        let tg = if ti > 1 { t.slice(s![g..;ti, ..]) } else { t.view() };
        btf_linalg::matmul_into(1.0f32, pg, tg.t(), 0.0, out.channel_matrix_mut(first_channel + g));
    }
    Ok(())
}

/// The first `k` components of the selected direction rows and of the crop's texel rows
/// of `f`, as f32, row-major: `P` (`pairs·dir_interleave × k`, pairs in selection order)
/// and `T` (`crop texels·texel_interleave × k`, texel `y·crop.width + x`). Both
/// allocations are checked against `limits` first.
#[allow(clippy::too_many_arguments)]
fn read_planes<R: Read + Seek>(
    input: &mut Input<R>,
    f: &Factors,
    what: &str,
    k: usize,
    width: usize,
    crop: Crop,
    sel: &Selection,
    limits: &Limits,
) -> Result<(Array2<f32>, Array2<f32>)> {
    let n = sel.lights.len() * sel.views.len();
    let dir_rows = n * f.dir_interleave;
    let cap =
        limits.check(&format!("{}: {what}", input.path().display()), (dir_rows * k) as u128, 4)?;
    let mut p = Vec::with_capacity(cap);
    let dir_what = format!("{what} direction factor");
    let di = f.dir_interleave as u64;
    match &sel.pairs {
        None => read_rows(input, &f.dir, &dir_what, 0, dir_rows as u64, k, &mut p)?,
        Some(pairs) => {
            for &pair in pairs {
                read_rows(input, &f.dir, &dir_what, pair as u64 * di, di, k, &mut p)?;
            }
        }
    }
    let p = Array2::from_shape_vec((dir_rows, k), p).expect("rows × k values were read");

    let ti = f.texel_interleave;
    let texel_rows = crop.width * crop.height * ti;
    let cap = limits.check(
        &format!("{}: {what}", input.path().display()),
        (texel_rows * k) as u128,
        4,
    )?;
    let mut t = Vec::with_capacity(cap);
    for y in crop.y..crop.y + crop.height {
        let first = ((y * width + crop.x) * ti) as u64;
        read_rows(
            input,
            &f.texel,
            &format!("{what} texel factor"),
            first,
            (crop.width * ti) as u64,
            k,
            &mut t,
        )?;
    }
    let t = Array2::from_shape_vec((texel_rows, k), t).expect("rows × k values were read");
    Ok((p, t))
}

/// The factors of `f` without their product: per channel group `g` (one, or `nC` for an
/// interleaved FMF plane) the direction factor (`pairs × k`, selection order) and the texel
/// factor (`crop texels × k`), column-major, first `k` components; see [`read_planes`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn read_factors<R: Read + Seek>(
    input: &mut Input<R>,
    f: &Factors,
    what: &str,
    k: usize,
    width: usize,
    crop: Crop,
    sel: &Selection,
    limits: &Limits,
) -> Result<Vec<(Array2<f32>, Array2<f32>)>> {
    let (p, t) = read_planes(input, f, what, k, width, crop, sel, limits)?;
    let groups = f.dir_interleave.max(f.texel_interleave);
    let column_major = |a: ArrayView2<'_, f32>| {
        let mut out = Array2::zeros(a.raw_dim().f());
        out.assign(&a);
        out
    };
    Ok((0..groups)
        .map(|g| {
            let pg =
                if f.dir_interleave > 1 { p.slice(s![g..;f.dir_interleave, ..]) } else { p.view() };
            let tg = if f.texel_interleave > 1 {
                t.slice(s![g..;f.texel_interleave, ..])
            } else {
                t.view()
            };
            (column_major(pg), column_major(tg))
        })
        .collect())
}

/// Reads the first `k` of a `1 × stride` plane's values (singular values) as f32. They
/// are informational (decoders ignore them) and an f16 plane overflows for large data, so
/// a value that is not finite becomes the largest finite f16 (sign kept; NaN becomes 0),
/// with a warning, instead of failing the read.
pub(crate) fn read_values<R: Read + Seek>(
    input: &mut Input<R>,
    plane: &Plane,
    what: &str,
    k: usize,
) -> Result<Array1<f32>> {
    debug_assert!(k as u64 <= plane.stride && plane.rows == 1);
    let s = plane.scalar as usize;
    let mut buf = vec![0u8; k * s];
    input.seek(plane.offset)?;
    input.read_exact(&mut buf, what)?;
    let mut clamped = 0usize;
    let v: Vec<f32> = buf
        .chunks_exact(s)
        .map(|b| {
            let x = scalar_to_f32(b);
            if x.is_finite() {
                x
            } else {
                clamped += 1;
                if x.is_nan() { 0.0 } else { 65504f32.copysign(x) }
            }
        })
        .collect();
    if clamped > 0 {
        log::warn!(
            "{}: {what}: {clamped} values are not finite (f16 overflow?); clamped to ±65504",
            input.path().display()
        );
    }
    Ok(Array1::from_vec(v))
}

/// Truncated SVD factors of one matrix `A ≈ U · SxVᵀ` (`U` n×k, `SxV` m×k, column-major).
pub(crate) struct Truncated {
    pub(crate) s: Array1<f32>,
    pub(crate) u: Array2<f32>,
    pub(crate) sxv: Array2<f32>,
}

/// Below this size of `min(n, m)`, or when `k` is a large share of it, the exact thin SVD
/// is used; otherwise the randomized range finder with 10 extra columns and 2 power
/// iterations (exact for matrices of rank ≤ k, see `btf_linalg::truncated_svd_randomized`).
const EXACT_SVD_BELOW: usize = 256;

/// Fixed seed of the randomized SVD: the same BTF gives the same file.
const SVD_SEED: u64 = 0x5EED_B7F0;

/// The rank-`k` truncated SVD of `a` (n×m), `k` already clamped to `1..=min(n, m)`.
pub(crate) fn truncated_svd(a: ArrayView2<'_, f32>, k: usize, what: &str) -> Result<Truncated> {
    let (n, m) = a.dim();
    let r = n.min(m);
    let map = |e: btf_linalg::Error| {
        Error::invalid_parameter("factorisation", format!("{what}: cannot factorise: {e}"))
    };
    let svd = if r <= EXACT_SVD_BELOW || 4 * k >= r {
        log::debug!("{what}: exact thin SVD of {n}×{m}, keeping {k}");
        btf_linalg::thin_svd(a).map_err(map)?
    } else {
        log::debug!("{what}: randomized SVD of {n}×{m}, rank {k}");
        btf_linalg::truncated_svd_randomized(a, k, 10, 2, SVD_SEED).map_err(map)?
    };
    let s = svd.s.slice(s![..k]).to_owned();
    let mut u = Array2::zeros((n, k).f());
    u.assign(&svd.u.slice(s![.., ..k]));
    let mut sxv = Array2::zeros((m, k).f());
    sxv.assign(&svd.v.slice(s![.., ..k]));
    for (mut col, &sv) in sxv.columns_mut().into_iter().zip(s.iter()) {
        col *= sv;
    }
    Ok(Truncated { s, u, sxv })
}

/// The scalar size to store planes with: f16 (2) unless a value lies outside its finite
/// range (then f32, 4). Singular values are informational and are clamped instead.
pub(crate) fn scalar_for<'a>(planes: impl IntoIterator<Item = ArrayView2<'a, f32>>) -> u8 {
    let max =
        planes.into_iter().flat_map(|p| p.into_iter().copied()).fold(0f32, |m, v| m.max(v.abs()));
    if f16::from_f32(max).is_finite() { 2 } else { 4 }
}

/// Writes `values` as `scalar`-byte floats (f16 rounding to nearest even; f16 values
/// outside the range are clamped, which only the informational singular values can be).
pub(crate) fn put_values(
    w: &mut impl Write,
    values: impl Iterator<Item = f32>,
    scalar: u8,
) -> io::Result<()> {
    let mut buf = Vec::with_capacity(1 << 16);
    for v in values {
        match scalar {
            2 => buf.extend_from_slice(&f16::from_f32(v.clamp(-65504.0, 65504.0)).to_le_bytes()),
            _ => buf.extend_from_slice(&v.to_le_bytes()),
        }
        if buf.len() >= 1 << 16 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

/// Writes a matrix row-major (`rows × cols`, component index fastest).
pub(crate) fn put_matrix(w: &mut impl Write, a: ArrayView2<'_, f32>, scalar: u8) -> io::Result<()> {
    put_values(
        w,
        a.rows().into_iter().flat_map(|r| r.into_iter().copied().collect::<Vec<_>>()),
        scalar,
    )
}
