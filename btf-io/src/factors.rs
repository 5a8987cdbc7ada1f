//! The factored read of a DFMF or FMF file: its singular values and factor planes as
//! f32 matrices, without forming their product.

use std::io::{Read, Seek};
use std::path::Path;

use btf_color::ColorModel;

use crate::format::{Parsed, ReadOptions, color_model_name, open, parse};
use crate::header::Input;
use crate::planes;
use crate::selection::{Crop, Selection};
use crate::{ChannelFactors, DfmfFactors, Error, Result};

/// Reads the factors of a DFMF (or FMF) file without forming their product: the header,
/// and per channel the singular values, `U_c` (direction pairs × K) and `SxV_c`
/// (texels × K) as f32, in the standard orientation whatever the file stores (docs/formats.md §4).
/// What a linear model of the channel needs, at `O((n + m)·K)` memory instead of `n·m`.
///
/// [`ReadOptions`] apply as in [`read`]: a crop keeps only its rows of `SxV_c` (the result
/// is `crop.width × crop.height`, texel `y·crop.width + x`); a light/view selection keeps
/// only the rows of `U_c` of the selected pairs, in selection order (the result's
/// samplings); `components` keeps the first `K'` columns. `raw` changes nothing: factors
/// are always what the file stores, before the colour model and the cosine division
/// (`metadata.cosine` is the file's flag, `color_model` how the product becomes RGB).
/// Allocations are checked against `options.limits` first.
///
/// FMF (docs/formats.md §5) stores one matrix for all channels; channel `c` is returned as the rows
/// `c, c + nC, …` of its `U` (standard orientation) with the shared `SxV` and singular
/// values, so the product is the stored FMF value of that channel: linear RGB when the file
/// has no dynamic-range reduction (`color_model` [`ColorModel::Rgb`]), `ln(value + ε)`
/// when it has (`color_model` [`ColorModel::SimpleLog`], whose decode `exp(d) − ε` is the
/// FMF restoration). Neither is colour-model-11 data, so an FMF's factors must not be fitted
/// as model-11 channels; [`FileSource`](crate::FileSource)'s [`load_factors`] only offers
/// DFMF model-11 files.
///
/// Singular values that overflowed an f16 plane are clamped (they are informational).
///
/// # Errors
/// [`Error::Unsupported`] for a BDI file (not factorised) or a DFMF colour model this crate
/// does not know; [`Error::InvalidParameter`] for `components == Some(0)`, a crop outside the
/// texture or a bad selection; as [`read`] for malformed files ([`Error::Invalid`] with
/// the byte offset, non-finite plane values included), [`Error::TooLarge`], [`Error::Io`].
///
/// [`read`]: crate::read
/// [`load_factors`]: btf_core::MaterialSource::load_factors
pub fn read_dfmf_factors(path: &Path, options: &ReadOptions) -> Result<DfmfFactors> {
    let mut input = open(path)?;
    let parsed = parse(&mut input, &options.limits)?;
    factors_of(&mut input, &parsed, options)
}

pub(crate) fn factors_of<R: Read + Seek>(
    input: &mut Input<R>,
    parsed: &Parsed,
    options: &ReadOptions,
) -> Result<DfmfFactors> {
    if options.components == Some(0) {
        return Err(Error::invalid_parameter(
            "read options",
            format!("{}: at least one component must be read", input.path().display()),
        ));
    }
    let limits = &options.limits;
    let c = parsed.common();
    let crop = options.crop.unwrap_or(Crop::full(c.width, c.height));
    crop.check(c.width, c.height).map_err(|e| {
        Error::invalid_parameter("read options", format!("{}: {e}", input.path().display()))
    })?;
    let sel =
        Selection::new(&c.lights, &c.views, options.lights.as_deref(), options.views.as_deref())
            .map_err(|e| {
                Error::invalid_parameter("read options", format!("{}: {e}", input.path().display()))
            })?;
    let (color_model, planes) = match parsed {
        Parsed::Bdi(_) => {
            return Err(Error::Unsupported {
                path: input.path().to_path_buf(),
                what:
                    "factors of a BDI file (it stores the values, not factors; read it with read)"
                        .into(),
            });
        }
        Parsed::Dfmf(h) => {
            let model = h.color_model.clone().ok_or_else(|| Error::Unsupported {
                path: input.path().to_path_buf(),
                what: format!(
                    "DFMF colour model {} ({})",
                    h.color_number,
                    color_model_name(h.color_number)
                ),
            })?;
            let mut planes = Vec::with_capacity(h.channels.len());
            for (i, ch) in h.channels.iter().enumerate() {
                let k = options.components.map_or(ch.components, |k| k.min(ch.components));
                let what = format!("channel {i}");
                let s = planes::read_values(input, &ch.s, &format!("{what} singular values"), k)?;
                let (u, sxv) = planes::read_factors(
                    input,
                    &ch.factors(),
                    &what,
                    k,
                    c.width,
                    crop,
                    &sel,
                    limits,
                )?
                .pop()
                .expect("one group per DFMF channel");
                planes.push(ChannelFactors { s, u, sxv });
            }
            (model, planes)
        }
        Parsed::Fmf(h) => {
            let k = options.components.map_or(h.components, |k| k.min(h.components));
            let s = planes::read_values(input, &h.s, "the singular values", k)?;
            let groups =
                planes::read_factors(input, &h.factors(), "FMF", k, c.width, crop, &sel, limits)?;
            let model = if h.log_range { ColorModel::SimpleLog } else { ColorModel::Rgb };
            let planes = groups
                .into_iter()
                .map(|(u, sxv)| ChannelFactors { s: s.clone(), u, sxv })
                .collect();
            (model, planes)
        }
    };
    Ok(DfmfFactors {
        width: crop.width,
        height: crop.height,
        channels: c.channels.clone(),
        lights: sel.lights,
        views: sel.views,
        metadata: c.metadata.clone(),
        color_model,
        planes,
    })
}
