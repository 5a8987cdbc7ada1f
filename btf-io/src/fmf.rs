//! FMF, the full matrix factorisation (docs/formats.md §5): one matrix for all channels, row
//! `(v·nL + l)·nC + c` of `U` (channel fastest), optionally log dynamic-range reduction.
//!
//! Reading decodes a crop with one GEMM per channel on strided views of `U`. The writer
//! writes `!FMF12FCER` with header version 2, no dynamic-range reduction, no height map
//! and `K0 == K`.

use std::io::{Read, Seek};
use std::path::Path;

use ndarray::{Array2, ShapeBuilder};

use crate::header::{CommonHeader, HeaderOut, Input, Signature, put_u8, put_u32, read_rotations};
use crate::planes::{self, Factors, Plane, Truncated};
use crate::selection::{Crop, Selection};
use crate::{Btf, Error, Limits, Progress, Result, write_atomic_with};

/// A parsed FMF header with the located planes.
#[derive(Debug)]
pub(crate) struct FmfHeader {
    pub(crate) common: CommonHeader,
    pub(crate) rotations: u32,
    /// Dynamic-range reduction: values are `exp(v) − ε` after the product.
    pub(crate) log_range: bool,
    /// Components used: `min(K0, K)`.
    pub(crate) components: usize,
    pub(crate) scalar: u8,
    pub(crate) transposed: bool,
    /// The singular values, `1 × K`.
    pub(crate) s: Plane,
    u: Plane,
    sxv: Plane,
}

impl FmfHeader {
    pub(crate) fn factors(&self) -> Factors {
        let nc = self.common.channels.len();
        if self.transposed {
            Factors { dir: self.sxv, texel: self.u, dir_interleave: 1, texel_interleave: nc }
        } else {
            Factors { dir: self.u, texel: self.sxv, dir_interleave: nc, texel_interleave: 1 }
        }
    }
}

/// Parses the FMF body header (docs/formats.md §5.1) after the common header and locates the planes.
pub(crate) fn read_header<R: Read + Seek>(
    input: &mut Input<R>,
    common: CommonHeader,
) -> Result<FmfHeader> {
    let rotations = if common.signature.has_rotations() { read_rotations(input)? } else { 0 };
    let mut log_range = false;
    if common.signature == Signature::Fmf12Fcer {
        let at = input.pos();
        let hv = input.u8("the FMF header version")?;
        if hv >= 3 {
            return Err(Error::Unsupported {
                path: input.path().to_path_buf(),
                what: format!("FMF header version {hv} at byte {at} (known: 0 to 2)"),
            });
        }
        if hv >= 1 {
            log_range = input.u32("the dynamic-range-reduction method")? != 0;
        }
        if hv >= 2 {
            let at = input.pos();
            let a = u64::from(input.u32("the height-map width")?);
            let b = u64::from(input.u32("the height-map height")?);
            if a * b * 2 > input.remaining() {
                return Err(input.invalid(
                    at,
                    format!(
                        "truncated: a {a}×{b} f16 height map does not fit in the {} bytes left",
                        input.remaining()
                    ),
                ));
            }
            input.skip(a * b * 2, "the height map")?;
        }
    }
    let k0 = input.u32("the component count K0")?;
    let at = input.pos();
    let scalar = input.u8("the scalar size")?;
    planes::check_scalar(input, at, scalar)?;
    let k = input.u32("the stored component count K")?;
    if k0 != k {
        log::warn!(
            "{}: component count K0 = {k0} differs from the row stride K = {k}; using min(K0, K) with stride K",
            input.path().display()
        );
    }
    let dims_at = input.pos();
    let rows = u64::from(input.u32("the row count")?);
    let cols = u64::from(input.u32("the column count")?);
    let nc = common.channels.len() as u64;
    let n = common.lights.len() as u64 * common.views.len() as u64;
    let texels = common.width as u64 * common.height as u64;
    let transposed = if rows == nc * n && cols == texels {
        false
    } else if rows == nc * texels && cols == n {
        true
    } else {
        return Err(input.invalid(
            dims_at,
            format!(
                "planes of {rows}×{cols} do not match {nc} channels × {n} direction pairs × {texels} texels"
            ),
        ));
    };
    let s = planes::locate(input, 1, u64::from(k), scalar, "the singular values")?;
    let u = planes::locate(input, rows, u64::from(k), scalar, "U")?;
    let sxv = planes::locate(input, cols, u64::from(k), scalar, "SxV")?;
    if input.remaining() > 0 {
        return Err(input.invalid(
            input.pos(),
            format!(
                "{} bytes follow the last plane (an FMF file ends right after it)",
                input.remaining()
            ),
        ));
    }
    Ok(FmfHeader {
        common,
        rotations,
        log_range,
        components: k0.min(k) as usize,
        scalar,
        transposed,
        s,
        u,
        sxv,
    })
}

/// Decodes the crop's stored values (before dynamic-range restoration and cosine).
pub(crate) fn read_data<R: Read + Seek>(
    input: &mut Input<R>,
    header: &FmfHeader,
    crop: Crop,
    sel: &Selection,
    k: Option<usize>,
    limits: &Limits,
    progress: &dyn Progress,
) -> Result<Btf> {
    let c = &header.common;
    let mut btf = Btf::zeros(
        crop.width,
        crop.height,
        c.channels.clone(),
        sel.lights.clone(),
        sel.views.clone(),
        limits,
    )?;
    btf.metadata = c.metadata.clone();
    let k = k.map_or(header.components, |k| k.min(header.components));
    progress.begin("decoding FMF", 1);
    planes::decode(input, &header.factors(), "FMF", k, c.width, crop, sel, &mut btf, 0, limits)?;
    let _ = progress.advance(1);
    progress.finish();
    Ok(btf)
}

/// Factorises all channels of `btf` as one `(n·nC) × W·H` matrix and writes an FMF file.
pub(crate) fn write(
    path: &Path,
    btf: &Btf,
    components: Option<usize>,
    progress: &dyn Progress,
) -> Result<()> {
    let header = HeaderOut::new(
        path,
        &btf.metadata,
        btf.channel_names(),
        btf.lights(),
        btf.views(),
        btf.width(),
        btf.height(),
    )?;
    let (nc, n, m) = (btf.channel_count(), btf.pairs(), btf.texels());
    let rows = n * nc;
    if u32::try_from(rows).is_err() {
        return Err(Error::invalid_parameter(
            "FMF",
            format!("{}: {rows} rows do not fit FMF's 32-bit field", path.display()),
        ));
    }
    let mut a = Array2::<f32>::zeros((rows, m).f());
    for t in 0..m {
        let (x, y) = (t % btf.width(), t / btf.width());
        let mut col = a.column_mut(t);
        for c in 0..nc {
            for (p, &v) in btf.abrdf(c, x, y).iter().enumerate() {
                col[p * nc + c] = v;
            }
        }
    }
    let k = components.unwrap_or(usize::MAX).clamp(1, rows.min(m));
    progress.begin("factorising", 1);
    let Truncated { s, u, sxv } = planes::truncated_svd(a.view(), k, &path.display().to_string())?;
    drop(a);
    let _ = progress.advance(1);
    progress.finish();
    let scalar = planes::scalar_for([u.view(), sxv.view()]);
    write_atomic_with(path, |w| {
        header.write(w, Signature::Fmf12Fcer)?;
        put_u32(w, 0)?; // no rotations
        put_u8(w, 2)?; // header version
        put_u32(w, 0)?; // no dynamic-range reduction
        put_u32(w, 0)?; // no height map
        put_u32(w, 0)?;
        put_u32(w, k as u32)?;
        put_u8(w, scalar)?;
        put_u32(w, k as u32)?;
        put_u32(w, rows as u32)?;
        put_u32(w, m as u32)?;
        planes::put_values(w, s.iter().copied(), scalar)?;
        planes::put_matrix(w, u.view(), scalar)?;
        planes::put_matrix(w, sxv.view(), scalar)
    })
}
