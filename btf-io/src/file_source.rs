//! [`FileSource`]: btf-core's [`MaterialSource`] over a list of BTF files.

use std::path::PathBuf;

use crate::factors::factors_of;
use crate::format::{Parsed, ReadOptions, color_model_name, open, parse, read};
use crate::{Btf, DfmfFactors, MaterialSource, Result};

/// A [`MaterialSource`] over a list of BTF files, each read with the same options.
#[derive(Debug, Clone)]
pub struct FileSource {
    paths: Vec<PathBuf>,
    names: Vec<String>,
    options: ReadOptions,
}

impl FileSource {
    /// A source over `paths`; material names are the file stems (made file-name safe,
    /// numbered if two files share a stem).
    pub fn new(paths: Vec<PathBuf>, options: ReadOptions) -> Self {
        let stems: Vec<String> = paths
            .iter()
            .map(|p| {
                let stem =
                    p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                let safe: String = stem
                    .chars()
                    .map(
                        |c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' },
                    )
                    .collect();
                if safe.is_empty() { "material".to_string() } else { safe }
            })
            .collect();
        let names = stems
            .iter()
            .enumerate()
            .map(|(i, s)| {
                if stems.iter().filter(|t| *t == s).count() > 1 {
                    format!("{s}-{i}")
                } else {
                    s.clone()
                }
            })
            .collect();
        FileSource { paths, names, options }
    }

    /// The files.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }
}

impl MaterialSource for FileSource {
    fn len(&self) -> usize {
        self.paths.len()
    }

    fn name(&self, index: usize) -> String {
        self.names[index].clone()
    }

    fn load(&self, index: usize) -> Result<Btf> {
        read(&self.paths[index], &self.options)
    }

    /// [`crate::file_fingerprint`] of the file plus the read options that shape the data
    /// (crop, components, light and view selection, raw; not the memory limits).
    fn fingerprint(&self, index: usize) -> Result<serde_json::Value> {
        let o = &self.options;
        Ok(serde_json::json!({
            "file": crate::file_fingerprint(&self.paths[index])?,
            "read": format!(
                "crop {:?} components {:?} lights {:?} views {:?} raw {}",
                o.crop, o.components, o.lights, o.views, o.raw
            ),
            "reader": concat!("btf-io ", env!("CARGO_PKG_VERSION")),
        }))
    }

    /// The factors of a DFMF file whose stored channels are exactly the colour-model-11
    /// channels [`FileSource::load`] + `Btf::encode_model11` give: colour model 11, three
    /// channels, and no cosine factor to divide out (or `ReadOptions::raw`, where `load`
    /// does not divide either). Read with this source's options (crop, selection,
    /// components), see [`crate::read_dfmf_factors`]. `Ok(None)` for every other file
    /// (BDI, FMF, other colour models, cosine-weighted data), whose fitted channels are not
    /// a product of stored factors.
    ///
    /// The dense route decodes model 11 to RGB and encodes it again, so the two agree to
    /// f32 rounding, except where a stored `log Y` lies below `ln ε` (decoded `Y < 0`, which
    /// the encoder clamps to 0): never in what this crate writes, and only from truncation
    /// noise of near-black texels in other files.
    fn load_factors(&self, index: usize) -> Result<Option<DfmfFactors>> {
        let path = &self.paths[index];
        let mut input = open(path)?;
        let parsed = parse(&mut input, &self.options.limits)?;
        let why_not = match &parsed {
            Parsed::Dfmf(h) if h.color_number != 11 => Some(format!(
                "colour model {} ({}), not 11",
                h.color_number,
                color_model_name(h.color_number)
            )),
            Parsed::Dfmf(h) if h.common.metadata.cosine && !self.options.raw => {
                Some("its data include cos θ (cosine flag), divided out after decoding".into())
            }
            Parsed::Dfmf(_) => None,
            Parsed::Bdi(_) => Some("a BDI file".into()),
            Parsed::Fmf(_) => Some("an FMF file (not colour model 11)".into()),
        };
        if let Some(why) = why_not {
            log::debug!("{}: no usable factors: {why}", path.display());
            return Ok(None);
        }
        factors_of(&mut input, &parsed, &self.options).map(Some)
    }
}
