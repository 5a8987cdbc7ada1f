//! The file-level API: [`detect`], [`inspect`], [`read`] and [`write`] over the Bonn binary
//! formats, and [`FileSource`], a [`MaterialSource`] over files.
//!
//! Reading decodes to linear RGB in the order of btflib (spec §6.4): matrix product →
//! colour model → dynamic-range restoration → division by `cos θ_l` if the file's cosine
//! flag is set; the returned BTF's `metadata.cosine` is then false. `ReadOptions::raw`
//! stops after the product (DFMF model 11 then comes out as `log_y`, `u_over_y`,
//! `v_over_y`, the space the models are fitted in).

use std::fs::File;
use std::io::{BufReader, Cursor, Read, Seek};
use std::path::{Path, PathBuf};

use btf_color::{ColorModel, EPSILON, ModelChannel};

use crate::bdi::{self, BdiHeader};
use crate::dfmf::{self, DfmfHeader};
use crate::fmf::{self, FmfHeader};
use crate::header::{CommonHeader, Input, read_common};
use crate::planes;
use crate::selection::{Crop, Selection};
use crate::{
    Btf, ChannelFactors, DfmfFactors, Error, Limits, MaterialSource, Metadata, NoProgress,
    Progress, Result, Sampling,
};

/// A BTF file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// Bonn bidirectional image file (`!BDIF06R2!`), f16 ABRDFs, spec §7.
    Bdi,
    /// Decorrelated full matrix factorisation (`!DFMF08FCR`), UBO2014, spec §4.
    Dfmf,
    /// Full matrix factorisation (`!FMF12FCER`, `!FMF06FCR`, `!FMF06FC`), spec §5.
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

/// The name btflib gives a DFMF colour model number (spec §6.2), `"unknown"` otherwise.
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
    /// DFMF colour model number (spec §6.2).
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

enum Parsed {
    Bdi(BdiHeader),
    Dfmf(DfmfHeader),
    Fmf(FmfHeader),
}

impl Parsed {
    fn common(&self) -> &CommonHeader {
        match self {
            Parsed::Bdi(h) => &h.common,
            Parsed::Dfmf(h) => &h.common,
            Parsed::Fmf(h) => &h.common,
        }
    }
}

fn open(path: &Path) -> Result<Input<BufReader<File>>> {
    let file = crate::open_input(path)?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    Ok(Input::new(BufReader::with_capacity(1 << 16, file), path, len))
}

fn parse<R: Read + Seek>(input: &mut Input<R>, limits: &Limits) -> Result<Parsed> {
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

/// The format of a file, from its signature (spec §1, longest prefix).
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
        return Err(Error::Argument("at least one component must be read".into()));
    }
    let limits = &options.limits;
    let parsed = parse(input, limits)?;
    let c = parsed.common();
    let crop = options.crop.unwrap_or(Crop::full(c.width, c.height));
    crop.check(c.width, c.height)?;
    let sel = Selection::new(c, options.lights.as_deref(), options.views.as_deref())?;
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
                11 => ModelChannel::ALL.iter().map(|c| c.name().to_string()).collect(),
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

/// Reads the factors of a DFMF (or FMF) file without forming their product: the header,
/// and per channel the singular values, `U_c` (direction pairs × K) and `SxV_c`
/// (texels × K) as f32, in the standard orientation whatever the file stores (spec §4).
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
/// FMF (spec §5) stores one matrix for all channels; channel `c` is returned as the rows
/// `c, c + nC, …` of its `U` (standard orientation) with the shared `SxV` and singular
/// values, so the product is the stored FMF value of that channel: linear RGB when the file
/// has no dynamic-range reduction (`color_model` [`ColorModel::Rgb`]), `ln(value + ε)`
/// when it has (`color_model` [`ColorModel::SimpleLog`], whose decode `exp(d) − ε` is the
/// FMF restoration). Neither is colour-model-11 data, so an FMF's factors must not be fitted
/// as model-11 channels; [`FileSource::load_factors`] only offers DFMF model-11 files.
///
/// Singular values that overflowed an f16 plane are clamped (they are informational).
///
/// # Errors
/// [`Error::Unsupported`] for a BDI file (not factorised) or a DFMF colour model this crate
/// does not know; [`Error::Argument`] for `components == Some(0)`, a crop outside the
/// texture or a bad selection; as [`read`] for malformed files ([`Error::Invalid`] with
/// the byte offset, non-finite plane values included), [`Error::TooLarge`], [`Error::Io`].
pub fn read_dfmf_factors(path: &Path, options: &ReadOptions) -> Result<DfmfFactors> {
    let mut input = open(path)?;
    let parsed = parse(&mut input, &options.limits)?;
    factors_of(&mut input, &parsed, options)
}

fn factors_of<R: Read + Seek>(
    input: &mut Input<R>,
    parsed: &Parsed,
    options: &ReadOptions,
) -> Result<DfmfFactors> {
    if options.components == Some(0) {
        return Err(Error::Argument(format!(
            "{}: at least one component must be read",
            input.path().display()
        )));
    }
    let limits = &options.limits;
    let c = parsed.common();
    let crop = options.crop.unwrap_or(Crop::full(c.width, c.height));
    crop.check(c.width, c.height)
        .map_err(|e| Error::Argument(format!("{}: {e}", input.path().display())))?;
    let sel = Selection::new(c, options.lights.as_deref(), options.views.as_deref())
        .map_err(|e| Error::Argument(format!("{}: {e}", input.path().display())))?;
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

/// Runs `f` on about equal parts of `data` on fresh scoped threads, one per rayon thread.
///
/// Not on the rayon pool: after a faer GEMM its workers run libm's `exp` about 15–100×
/// slower (measured on this machine's AVX-512 Xeon: 70 M `exp` in 30 s instead of 0.4 s;
/// plain arithmetic is unaffected), consistent with upper vector-register state left dirty
/// by the AVX-512 kernels, which penalises the SSE code in libm. New threads start clean.
/// Below [`PARALLEL_MIN_VALUES`] the work runs on the calling thread: a thread costs more
/// than the values take.
fn per_part<T: Send>(data: &mut [T], f: impl Fn(&mut [T]) + Sync) {
    let parts = parts_for(data.len());
    if parts == 1 {
        f(data);
        return;
    }
    let len = data.len().div_ceil(parts).max(1);
    std::thread::scope(|scope| {
        for part in data.chunks_mut(len) {
            let f = &f;
            scope.spawn(move || f(part));
        }
    });
}

/// Values below which a decode step is not split across threads.
const PARALLEL_MIN_VALUES: usize = 1 << 16;

/// Parts to split `len` values into: one per thread of the pool, or 1 for small data.
fn parts_for(len: usize) -> usize {
    if len < PARALLEL_MIN_VALUES { 1 } else { rayon::current_num_threads().max(1) }
}

fn apply_color_model(btf: &mut Btf, model: &ColorModel) {
    match model {
        ColorModel::Rgb => {}
        ColorModel::SimpleLog => restore_range(btf),
        model => {
            let plane = btf.texels() * btf.pairs();
            let (a, rest) = btf.data_mut().split_at_mut(plane);
            let (b, c) = rest.split_at_mut(plane);
            let decode = |a: &mut [f32], b: &mut [f32], c: &mut [f32]| {
                let mut out = [0f32; 3];
                for ((x, y), z) in a.iter_mut().zip(b.iter_mut()).zip(c.iter_mut()) {
                    model.decode(&[*x, *y, *z], &mut out);
                    (*x, *y, *z) = (out[0], out[1], out[2]);
                }
            };
            // One part per thread of the three planes, zipped (see per_part).
            let parts = parts_for(plane);
            if parts == 1 {
                decode(a, b, c);
                return;
            }
            let len = plane.div_ceil(parts).max(1);
            std::thread::scope(|scope| {
                for ((a, b), c) in a.chunks_mut(len).zip(b.chunks_mut(len)).zip(c.chunks_mut(len)) {
                    let decode = &decode;
                    scope.spawn(move || decode(a, b, c));
                }
            });
        }
    }
}

/// `v ← exp(v) − ε` (FMF dynamic-range reduction, spec §6.3).
fn restore_range(btf: &mut Btf) {
    per_part(btf.data_mut(), |part| {
        for v in part {
            *v = ((*v as f64).exp() - EPSILON) as f32;
        }
    });
}

/// Divides every value by the `z` of its light direction (spec §6.4). Lights at or below
/// the horizon (`z ≤ 0`) are left undivided, with a warning.
fn divide_by_cosine(btf: &mut Btf, path: &Path) {
    let nl = btf.lights().len();
    let z: Vec<f64> = btf.lights().directions().iter().map(|d| d.vector()[2]).collect();
    if z.iter().any(|&z| z <= 0.0) {
        log::warn!("{}: lights at or below the horizon are not divided by cos θ", path.display());
    }
    let factor: Vec<f32> = (0..btf.pairs())
        .map(|p| {
            let z = z[p % nl];
            if z > 0.0 { (1.0 / z) as f32 } else { 1.0 }
        })
        .collect();
    let n = btf.pairs();
    for abrdf in btf.data_mut().chunks_mut(n) {
        for (v, f) in abrdf.iter_mut().zip(&factor) {
            *v *= f;
        }
    }
    btf.metadata.cosine = false;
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

/// [`write`] reporting progress.
pub fn write_with(
    path: &Path,
    btf: &Btf,
    options: &WriteOptions,
    progress: &dyn Progress,
) -> Result<()> {
    if options.components == Some(0) {
        return Err(Error::Argument("at least one component must be written".into()));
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
    /// components), see [`read_dfmf_factors`]. `Ok(None)` for every other file (BDI, FMF,
    /// other colour models, cosine-weighted data), whose fitted channels are not a product
    /// of stored factors.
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
