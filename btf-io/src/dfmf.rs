//! DFMF, the decorrelated full matrix factorisation of UBO2014 (docs/formats.md §4): per channel of a
//! colour model, `d_c = U_c · SxV_cᵀ` with `U_c` indexed by direction pair and `SxV_c` by
//! texel.
//!
//! Reading a crop reads all of `U_c` and only the crop's rows of `SxV_c`, so the file is
//! never materialised. The writer encodes linear RGB to colour model 11, factorises each
//! channel with a truncated SVD and stores f16 planes (f32 if a value would overflow f16).

use std::io::{Read, Seek};
use std::path::Path;

use btf_color::ColorModel;

use crate::header::{
    CommonHeader, HeaderOut, Input, Signature, put_f32, put_i32, put_u8, put_u32, read_rotations,
};
use crate::planes::{self, Factors, Plane, Truncated};
use crate::selection::{Crop, Selection};
use crate::{Btf, ChannelFactors, DfmfFactors, Error, Limits, Progress, Result, write_atomic_with};

/// One channel's planes.
#[derive(Debug, Clone)]
pub(crate) struct ChannelPlanes {
    /// Scalar size in bytes.
    pub(crate) scalar: u8,
    /// Components stored `K_c` (the row stride).
    pub(crate) components: usize,
    /// `rows == W·H` (and `cols == nL·nV`): `U` holds texels (btflib accepts it).
    pub(crate) transposed: bool,
    /// The singular values, `1 × K_c`.
    pub(crate) s: Plane,
    pub(crate) u: Plane,
    pub(crate) sxv: Plane,
}

impl ChannelPlanes {
    pub(crate) fn factors(&self) -> Factors {
        let (dir, texel) = if self.transposed { (self.sxv, self.u) } else { (self.u, self.sxv) };
        Factors { dir, texel, dir_interleave: 1, texel_interleave: 1 }
    }
}

/// A parsed DFMF header with the located planes.
#[derive(Debug)]
pub(crate) struct DfmfHeader {
    pub(crate) common: CommonHeader,
    pub(crate) rotations: u32,
    /// The colour model number as stored.
    pub(crate) color_number: i32,
    /// The decoder, if this crate knows the model.
    pub(crate) color_model: Option<ColorModel>,
    pub(crate) channels: Vec<ChannelPlanes>,
}

/// Parses the DFMF body header (docs/formats.md §4) after the common header and locates every plane;
/// the file must end right after the last plane.
pub(crate) fn read_header<R: Read + Seek>(
    input: &mut Input<R>,
    common: CommonHeader,
) -> Result<DfmfHeader> {
    let rotations = if common.signature.has_rotations() { read_rotations(input)? } else { 0 };
    let k_max_at = input.pos();
    let k_max = input.u32("K_max")?;
    let model_at = input.pos();
    let color_number = input.i32("the colour model")?;
    let mut mean = [0f32; 3];
    for m in &mut mean {
        *m = input.f32("the colour mean")?;
    }
    let mut matrix = [[0f32; 3]; 3];
    for row in &mut matrix {
        for v in row.iter_mut() {
            *v = input.f32("the colour transform")?;
        }
    }
    let nc = common.channels.len();
    let color_model = match color_number {
        3 => Some(ColorModel::Pca { matrix, mean }),
        n if n >= 0 => ColorModel::from_number(n as u32).ok(),
        _ => {
            return Err(input.invalid(model_at, format!("colour model {color_number} is negative")));
        }
    };
    if let Some(model) = &color_model {
        model.check_channels(nc).map_err(|e| input.invalid(model_at, e.to_string()))?;
    }
    let n = common.lights.len() as u64 * common.views.len() as u64;
    let texels = common.width as u64 * common.height as u64;
    let mut channels = Vec::with_capacity(nc);
    for c in 0..nc {
        let at = input.pos();
        let scalar = input.u8("a scalar size")?;
        planes::check_scalar(input, at, scalar)?;
        let components = input.u32("a component count")?;
        let dims_at = input.pos();
        let rows = u64::from(input.u32("a row count")?);
        let cols = u64::from(input.u32("a column count")?);
        let transposed = if rows == n && cols == texels {
            false
        } else if rows == texels && cols == n {
            true
        } else {
            return Err(input.invalid(
                dims_at,
                format!(
                    "channel {c}: planes of {rows}×{cols} do not match {n} direction pairs × {texels} texels"
                ),
            ));
        };
        let k = u64::from(components);
        let s = planes::locate(input, 1, k, scalar, &format!("channel {c} singular values"))?;
        let u = planes::locate(input, rows, k, scalar, &format!("channel {c} U"))?;
        let sxv = planes::locate(input, cols, k, scalar, &format!("channel {c} SxV"))?;
        channels.push(ChannelPlanes {
            scalar,
            components: components as usize,
            transposed,
            s,
            u,
            sxv,
        });
    }
    if input.remaining() > 0 {
        return Err(input.invalid(
            input.pos(),
            format!(
                "{} bytes follow the last plane (a DFMF file ends right after it)",
                input.remaining()
            ),
        ));
    }
    let largest = channels.iter().map(|c| c.components).max().unwrap_or(0);
    if largest != k_max as usize {
        log::warn!(
            "{}: K_max {k_max} at byte {k_max_at} differs from the largest channel component count {largest}",
            input.path().display()
        );
    }
    Ok(DfmfHeader { common, rotations, color_number, color_model, channels })
}

/// Decodes the stored (decorrelated) channel values of the crop with at most `k` components
/// per channel. Colour model and cosine are the caller's (see `format.rs` and `decode.rs`).
pub(crate) fn read_data<R: Read + Seek>(
    input: &mut Input<R>,
    header: &DfmfHeader,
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
    progress.begin("decoding DFMF", header.channels.len() as u64);
    for (i, ch) in header.channels.iter().enumerate() {
        let k = k.map_or(ch.components, |k| k.min(ch.components));
        planes::decode(
            input,
            &ch.factors(),
            &format!("channel {i}"),
            k,
            c.width,
            crop,
            sel,
            &mut btf,
            i,
            limits,
        )?;
        let _ = progress.advance(1);
    }
    progress.finish();
    Ok(btf)
}

/// Writes a DFMF file from its factors: standard orientation, f16 planes unless a value of
/// some `U` or `SxV` exceeds the f16 range (then every channel is f32, since btf.hh needs
/// one scalar size for all channels).
///
/// # Errors
/// [`Error::InvalidParameter`] if the shapes disagree or values are not finite; [`Error::Io`].
pub fn write_dfmf_factors(path: &Path, f: &DfmfFactors) -> Result<()> {
    let header =
        HeaderOut::new(path, &f.metadata, &f.channels, &f.lights, &f.views, f.width, f.height)?;
    let (n, m) = (f.lights.len() * f.views.len(), f.width * f.height);
    if f.planes.len() != f.channels.len() {
        return Err(Error::invalid_parameter(
            "DFMF factors",
            format!(
                "{}: {} factor planes for {} channels",
                path.display(),
                f.planes.len(),
                f.channels.len()
            ),
        ));
    }
    f.color_model.check_channels(f.channels.len())?;
    for (c, p) in f.planes.iter().enumerate() {
        let k = p.s.len();
        if p.u.dim() != (n, k) || p.sxv.dim() != (m, k) {
            return Err(Error::invalid_parameter(
                "DFMF factors",
                format!(
                    "{}: channel {c}: U is {:?}, SxV {:?}, S {k}; expected {n}×{k} and {m}×{k}",
                    path.display(),
                    p.u.dim(),
                    p.sxv.dim()
                ),
            ));
        }
        if p.u.iter().chain(p.sxv.iter()).chain(p.s.iter()).any(|v| !v.is_finite()) {
            return Err(Error::invalid_parameter(
                "DFMF factors",
                format!("{}: channel {c}: factors hold NaN or ∞", path.display()),
            ));
        }
    }
    let scalar = planes::scalar_for(f.planes.iter().flat_map(|p| [p.u.view(), p.sxv.view()]));
    if scalar != 2 {
        log::warn!("{}: factor values exceed the f16 range; writing f32 planes", path.display());
    }
    let k_max = f.planes.iter().map(|p| p.s.len()).max().unwrap_or(0);
    let (matrix, mean) = match &f.color_model {
        ColorModel::Pca { matrix, mean } => (*matrix, *mean),
        _ => ([[0.0; 3]; 3], [0.0; 3]),
    };
    write_atomic_with(path, |w| {
        header.write(w, Signature::Dfmf08Fcr)?;
        put_u32(w, 0)?; // no rotations
        put_u32(w, k_max as u32)?;
        put_i32(w, f.color_model.number() as i32)?;
        for v in mean {
            put_f32(w, v)?;
        }
        for v in matrix.iter().flatten() {
            put_f32(w, *v)?;
        }
        for p in &f.planes {
            put_u8(w, scalar)?;
            put_u32(w, p.s.len() as u32)?;
            put_u32(w, n as u32)?;
            put_u32(w, m as u32)?;
            planes::put_values(w, p.s.iter().copied(), scalar)?;
            planes::put_matrix(w, p.u.view(), scalar)?;
            planes::put_matrix(w, p.sxv.view(), scalar)?;
        }
        Ok(())
    })
}

/// Factorises `btf` and writes it as DFMF: linear RGB is encoded to colour model 11
/// (a BTF already in model 11 is taken as it is); other channel sets are stored with
/// colour model 0 (identity). `components` caps `K_c` (default: all, `min(n, W·H)`).
pub(crate) fn write(
    path: &Path,
    btf: &Btf,
    components: Option<usize>,
    progress: &dyn Progress,
) -> Result<()> {
    let (encoded, names, model);
    let data: &Btf = if btf.is_model11() {
        names = Btf::rgb_names();
        model = ColorModel::YlogUdivYVdivY;
        btf
    } else if btf.channel_count() == 3 {
        let mut e = btf.clone();
        e.encode_model11()?;
        encoded = e;
        names = btf.channel_names().to_vec();
        model = ColorModel::YlogUdivYVdivY;
        &encoded
    } else {
        names = btf.channel_names().to_vec();
        model = ColorModel::Rgb;
        btf
    };
    let (n, m) = (data.pairs(), data.texels());
    let k = components.unwrap_or(usize::MAX).clamp(1, n.min(m));
    progress.begin("factorising channels", data.channel_count() as u64);
    let mut planes_out = Vec::with_capacity(data.channel_count());
    for c in 0..data.channel_count() {
        let Truncated { s, u, sxv } = planes::truncated_svd(
            data.channel_matrix(c),
            k,
            &format!("{}: channel {c}", path.display()),
        )?;
        planes_out.push(ChannelFactors { s, u, sxv });
        let _ = progress.advance(1);
    }
    progress.finish();
    write_dfmf_factors(
        path,
        &DfmfFactors {
            width: btf.width(),
            height: btf.height(),
            channels: names,
            lights: btf.lights().clone(),
            views: btf.views().clone(),
            metadata: btf.metadata.clone(),
            color_model: model,
            planes: planes_out,
        },
    )
}
