//! The file-level API over the Bonn binary formats: [`Format`], [`detect`], [`inspect`],
//! [`read`] and [`write`], dispatching to the format modules.
//!
//! Reading decodes to linear RGB in the order of btflib (docs/formats.md §6.4): matrix product →
//! colour model → dynamic-range restoration → division by `cos θ_l` if the file's cosine
//! flag is set (the steps are in `decode.rs`); the returned BTF's `metadata.cosine` is then
//! false. `ReadOptions::raw` stops after the product (DFMF model 11 then comes out as
//! `log_y`, `u_over_y`, `v_over_y`, the space the models are fitted in).

use std::fs::File;
use std::io::{BufReader, Cursor, Read, Seek};
use std::path::{Path, PathBuf};

use btf_color::ModelChannel;

use crate::bdi::{self, BdiHeader};
use crate::decode::{apply_color_model, divide_by_cosine, restore_range};
use crate::dfmf::{self, DfmfHeader};
use crate::fmf::{self, FmfHeader};
use crate::header::{CommonHeader, Input, read_common};
use crate::selection::{Crop, Selection};
use crate::{Btf, Error, Limits, Metadata, NoProgress, Progress, Result, Sampling};

/// A BTF file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// Bonn bidirectional image file (`!BDIF06R2!`), f16 ABRDFs, docs/formats.md §7.
    Bdi,
    /// Decorrelated full matrix factorisation (`!DFMF08FCR`), UBO2014, docs/formats.md §4.
    Dfmf,
    /// Full matrix factorisation (`!FMF12FCER`, `!FMF06FCR`, `!FMF06FC`), docs/formats.md §5.
    Fmf,
    /// Per-view factorisation (`!PVF06FC[R]`); recognised, not implemented.
    Pvf,
}

impl Format {
    /// The stable lower-case name (`bdi`, `dfmf`, `fmf`, `pvf`) used by the CLI and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Format::Bdi => "bdi",
            Format::Dfmf => "dfmf",
            Format::Fmf => "fmf",
            Format::Pvf => "pvf",
        }
    }

    /// The format with a given [`Format::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        [Format::Bdi, Format::Dfmf, Format::Fmf, Format::Pvf].into_iter().find(|f| f.name() == name)
    }

    /// The format a file name's extension implies for writing: `.bdi` → BDI, `.btf` → DFMF,
    /// `.fmf` → FMF.
    pub fn from_extension(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "bdi" => Some(Format::Bdi),
            "btf" => Some(Format::Dfmf),
            "fmf" => Some(Format::Fmf),
            _ => None,
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The name btflib gives a DFMF colour model number (docs/formats.md §6.2), `"unknown"` otherwise.
pub fn color_model_name(number: i32) -> &'static str {
    match number {
        0 => "RGB",
        1 => "YUV",
        2 => "LAB",
        3 => "PCA",
        4 => "YCoCg",
        5 => "SPECTRAL",
        6 => "SPECTRAL_LINEAR",
        9 => "Ylog_UV",
        10 => "Ylog_Ulog_Vlog",
        11 => "Ylog_UdivY_VdivY",
        12 => "SIMPLE_LOG",
        _ => "unknown",
    }
}

/// How to read a file. Defaults: the whole texture, every component, decoded to linear
/// RGB, [`Limits::default`].
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// Only these texels (read without loading the rest).
    pub crop: Option<Crop>,
    /// Factorised formats: use only the first `K` components of each channel (btflib's
    /// `quality`); ignored for BDI.
    pub components: Option<usize>,
    /// Only these light indices, in this order (the result's light sampling); reads only
    /// what they need (one texture of a DFMF: one row of each `U`).
    pub lights: Option<Vec<usize>>,
    /// Only these view indices, in this order.
    pub views: Option<Vec<usize>>,
    /// Return the stored channel values: no colour model, dynamic-range restoration or
    /// cosine division (`metadata.cosine` keeps the file's flag).
    pub raw: bool,
    /// Memory limits, checked before every allocation sized by the file.
    pub limits: Limits,
}

/// How to write a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteOptions {
    /// The format.
    pub format: Format,
    /// Factorised formats: components per channel (truncated SVD rank); `None` keeps all
    /// (`min(n, W·H)`, lossless up to the f16 planes).
    pub components: Option<usize>,
}

impl WriteOptions {
    /// Options for `format` with every component.
    pub fn new(format: Format) -> Self {
        WriteOptions { format, components: None }
    }
}

/// What a file's header says (see [`inspect`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FileInfo {
    /// The file.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// The signature, for the Bonn formats.
    pub signature: Option<String>,
    /// Texels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Channel names (of the decoded data).
    pub channels: Vec<String>,
    /// Light directions.
    pub lights: Sampling,
    /// View directions.
    pub views: Sampling,
    /// Components stored per channel (factorised formats; FMF repeats its one count).
    pub components: Option<Vec<usize>>,
    /// Scalar size of the planes or values in bytes, per channel (2 = f16).
    pub scalar_bytes: Option<Vec<u8>>,
    /// DFMF colour model number (docs/formats.md §6.2).
    pub color_model: Option<i32>,
    /// FMF: values are `exp(v) − ε` after the product (dynamic-range reduction).
    pub log_range: bool,
    /// Meta-data block version (1–4).
    pub meta_version: u32,
    /// The meta-data block.
    pub metadata: Metadata,
    /// Rotation matrices in the file (skipped).
    pub rotations: u32,
    /// BDI compression (0 full, 2 sparse).
    pub compression: Option<u8>,
    /// Texels with data (all but the masked-out ones of a sparse BDI).
    pub stored_texels: usize,
    /// File size in bytes.
    pub file_bytes: u64,
}

pub(crate) enum Parsed {
    Bdi(BdiHeader),
    Dfmf(DfmfHeader),
    Fmf(FmfHeader),
}

impl Parsed {
    pub(crate) fn common(&self) -> &CommonHeader {
        match self {
            Parsed::Bdi(h) => &h.common,
            Parsed::Dfmf(h) => &h.common,
            Parsed::Fmf(h) => &h.common,
        }
    }
}

pub(crate) fn open(path: &Path) -> Result<Input<BufReader<File>>> {
    let file = crate::open_input(path)?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    Ok(Input::new(BufReader::with_capacity(1 << 16, file), path, len))
}

pub(crate) fn parse<R: Read + Seek>(input: &mut Input<R>, limits: &Limits) -> Result<Parsed> {
    let common = read_common(input, limits)?;
    use crate::header::Signature as S;
    Ok(match common.signature {
        S::Bdif06R2 => Parsed::Bdi(bdi::read_header(input, common, limits)?),
        S::Dfmf08Fcr | S::Dfmf08Fc => Parsed::Dfmf(dfmf::read_header(input, common)?),
        S::Fmf12Fcer | S::Fmf06Fcr | S::Fmf06Fc => Parsed::Fmf(fmf::read_header(input, common)?),
        S::Pvf06Fcr | S::Pvf06Fc => unreachable!("read_common refuses PVF"),
    })
}

fn info(path: &Path, len: u64, parsed: &Parsed) -> FileInfo {
    let c = parsed.common();
    let texels = c.width * c.height;
    let mut info = FileInfo {
        path: path.to_path_buf(),
        format: Format::Bdi,
        signature: Some(c.signature.as_str().to_string()),
        width: c.width,
        height: c.height,
        channels: c.channels.clone(),
        lights: c.lights.clone(),
        views: c.views.clone(),
        components: None,
        scalar_bytes: None,
        color_model: None,
        log_range: false,
        meta_version: c.meta_version,
        metadata: c.metadata.clone(),
        rotations: 0,
        compression: None,
        stored_texels: texels,
        file_bytes: len,
    };
    match parsed {
        Parsed::Bdi(h) => {
            info.rotations = h.rotations;
            info.compression = Some(h.compression);
            info.stored_texels = h.stored();
            info.scalar_bytes = Some(vec![2; c.channels.len()]);
        }
        Parsed::Dfmf(h) => {
            info.format = Format::Dfmf;
            info.rotations = h.rotations;
            info.components = Some(h.channels.iter().map(|p| p.components).collect());
            info.scalar_bytes = Some(h.channels.iter().map(|p| p.scalar).collect());
            info.color_model = Some(h.color_number);
        }
        Parsed::Fmf(h) => {
            info.format = Format::Fmf;
            info.rotations = h.rotations;
            info.components = Some(vec![h.components; c.channels.len()]);
            info.scalar_bytes = Some(vec![h.scalar; c.channels.len()]);
            info.log_range = h.log_range;
        }
    }
    info
}

/// The format of a file, from its signature (docs/formats.md §1, longest prefix).
///
/// # Errors
/// [`Error::Io`] if it cannot be read, [`Error::Invalid`] for an unknown signature.
pub fn detect(path: &Path) -> Result<Format> {
    let mut input = open(path)?;
    use crate::header::{Signature as S, read_signature};
    Ok(match read_signature(&mut input)? {
        S::Bdif06R2 => Format::Bdi,
        S::Dfmf08Fcr | S::Dfmf08Fc => Format::Dfmf,
        S::Fmf12Fcer | S::Fmf06Fcr | S::Fmf06Fc => Format::Fmf,
        S::Pvf06Fcr | S::Pvf06Fc => Format::Pvf,
    })
}

/// Reads a file's header (and, for BDI, walks its chunk table) without decoding any data.
///
/// # Errors
/// [`Error::Invalid`] naming the byte offset of the first field that is wrong,
/// [`Error::Unsupported`] (PVF, BDI compression 1), [`Error::Io`], [`Error::TooLarge`].
pub fn inspect(path: &Path) -> Result<FileInfo> {
    let mut input = open(path)?;
    let parsed = parse(&mut input, &Limits::default())?;
    Ok(info(path, input.len(), &parsed))
}

/// [`inspect`] on bytes in memory (the fuzz target's entry point); errors name the file
/// `<bytes>`.
pub fn parse_header_bytes(bytes: &[u8]) -> Result<FileInfo> {
    let path = Path::new("<bytes>");
    let mut input = Input::new(Cursor::new(bytes), path, bytes.len() as u64);
    let parsed = parse(&mut input, &Limits::default())?;
    Ok(info(path, bytes.len() as u64, &parsed))
}

/// Reads a BTF file as linear RGB (see the module docs and [`ReadOptions`]).
pub fn read(path: &Path, options: &ReadOptions) -> Result<Btf> {
    read_with(path, options, &NoProgress)
}

/// [`read`] reporting progress.
pub fn read_with(path: &Path, options: &ReadOptions, progress: &dyn Progress) -> Result<Btf> {
    let mut input = open(path)?;
    read_input(&mut input, options, progress).map_err(|e| e.naming(path))
}

/// [`read`] from bytes in memory (errors name the file `<bytes>`).
pub fn read_bytes(bytes: &[u8], options: &ReadOptions) -> Result<Btf> {
    let mut input = Input::new(Cursor::new(bytes), Path::new("<bytes>"), bytes.len() as u64);
    read_input(&mut input, options, &NoProgress)
}

fn read_input<R: Read + Seek>(
    input: &mut Input<R>,
    options: &ReadOptions,
    progress: &dyn Progress,
) -> Result<Btf> {
    if options.components == Some(0) {
        return Err(Error::invalid_parameter(
            "read options",
            "at least one component must be read",
        ));
    }
    let limits = &options.limits;
    let parsed = parse(input, limits)?;
    let c = parsed.common();
    let crop = options.crop.unwrap_or(Crop::full(c.width, c.height));
    crop.check(c.width, c.height)?;
    let sel =
        Selection::new(&c.lights, &c.views, options.lights.as_deref(), options.views.as_deref())?;
    let mut btf = match &parsed {
        Parsed::Bdi(h) => bdi::read_data(input, h, crop, &sel, limits, progress)?,
        Parsed::Dfmf(h) => {
            if !options.raw && h.color_model.is_none() {
                return Err(Error::Unsupported {
                    path: input.path().to_path_buf(),
                    what: format!(
                        "DFMF colour model {} ({}); read it raw to get the stored channels",
                        h.color_number,
                        color_model_name(h.color_number)
                    ),
                });
            }
            dfmf::read_data(input, h, crop, &sel, options.components, limits, progress)?
        }
        Parsed::Fmf(h) => {
            fmf::read_data(input, h, crop, &sel, options.components, limits, progress)?
        }
    };
    match &parsed {
        Parsed::Dfmf(h) if options.raw => {
            let names = match h.color_number {
                11 => ModelChannel::names(),
                0 => c.channels.clone(),
                _ => (0..c.channels.len()).map(|i| format!("d{i}")).collect(),
            };
            btf.set_channel_names(names);
        }
        Parsed::Dfmf(h) => {
            apply_color_model(&mut btf, h.color_model.as_ref().expect("checked above"));
        }
        Parsed::Fmf(h) if h.log_range && !options.raw => restore_range(&mut btf),
        _ => {}
    }
    if btf.metadata.cosine && !options.raw {
        divide_by_cosine(&mut btf, input.path());
    }
    Ok(btf)
}

/// Writes `btf` in `options.format` atomically (temp file + rename).
///
/// BDI stores the channels as they are (f16, refusing values beyond its range). DFMF
/// encodes linear RGB to colour model 11 and stores a truncated SVD per channel (f16
/// planes); FMF factorises all channels as one matrix. Strings longer than 79 bytes are
/// cut, directions are stored as f32 angles, no rotations are written.
pub fn write(path: &Path, btf: &Btf, options: &WriteOptions) -> Result<()> {
    write_with(path, btf, options, &NoProgress)
}

/// [`write()`] reporting progress.
pub fn write_with(
    path: &Path,
    btf: &Btf,
    options: &WriteOptions,
    progress: &dyn Progress,
) -> Result<()> {
    if options.components == Some(0) {
        return Err(Error::invalid_parameter(
            "read options",
            "at least one component must be written",
        ));
    }
    match options.format {
        Format::Bdi => bdi::write(path, btf, progress),
        Format::Dfmf => dfmf::write(path, btf, options.components, progress),
        Format::Fmf => fmf::write(path, btf, options.components, progress),
        Format::Pvf => {
            Err(Error::Unsupported { path: path.to_path_buf(), what: "writing PVF files".into() })
        }
    }
}
