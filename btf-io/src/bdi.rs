//! BDI, the uncompressed "fully measured" Bonn format (docs/formats.md §7): f16 ABRDFs in chunks of
//! `nS` scan lines, channel fastest, then light, then view.
//!
//! Reading streams chunk by chunk and reads only the ABRDFs of the requested crop (one
//! seek and one read per run of consecutive stored texels), so a crop never loads the
//! file. Compression 0 (full) and 2 (sparse, with a mask) are read; 1 (bzip2, layout
//! undocumented) is [`Error::Unsupported`]. The writer writes compression 0 with an
//! all-ones mask, 4 scan lines per chunk and no rotations.

use std::io::{Read, Seek, Write};
use std::path::Path;

use half::f16;

use crate::header::{CommonHeader, HeaderOut, Input, Signature, put_u8, put_u32, read_rotations};
use crate::selection::{Crop, Selection};
use crate::{Btf, Error, Limits, Progress, Result, write_atomic_with};

/// Scan lines per chunk the writer uses (as btflib).
const SCAN_LINES: u32 = 4;

/// Most ABRDFs read with one `read` call (bounds the read buffer, ~140 MB at 151×151 RGB
/// would otherwise be possible for a 512-texel row).
const RUN_MAX: usize = 16;

/// A parsed BDI header with the located chunks.
#[derive(Debug)]
pub(crate) struct BdiHeader {
    pub(crate) common: CommonHeader,
    /// The file (for errors raised while decoding).
    path: std::path::PathBuf,
    pub(crate) compression: u8,
    /// `W·H` mask bytes (compression 2 only; full files store every texel).
    mask: Option<Vec<u8>>,
    pub(crate) rotations: u32,
    /// Values per ABRDF, `E = nC·nL·nV`.
    abrdf_len: usize,
    /// Stored ABRDFs `N`.
    stored: usize,
    /// ABRDFs per chunk `A = W·nS`.
    per_chunk: usize,
    /// File offset of each chunk's payload (after its length prefix).
    chunk_payload: Vec<u64>,
}

/// Parses the BDI fields after the common header (docs/formats.md §7) and walks the chunk length
/// prefixes, checking that every chunk holds the ABRDFs it must and that nothing follows
/// the last chunk.
pub(crate) fn read_header<R: Read + Seek>(
    input: &mut Input<R>,
    common: CommonHeader,
    limits: &Limits,
) -> Result<BdiHeader> {
    let at = input.pos();
    let scan_lines = input.u32("the scan lines per chunk")?;
    if scan_lines == 0 {
        return Err(input.invalid(at, "0 scan lines per chunk"));
    }
    let at = input.pos();
    let compression = input.u8("the compression byte")?;
    match compression {
        0 | 2 => {}
        1 => {
            return Err(Error::Unsupported {
                path: input.path().to_path_buf(),
                what: "BDI compression 1 (bzip2; its chunk layout is undocumented)".into(),
            });
        }
        other => {
            return Err(
                input.invalid(at, format!("unknown BDI compression {other} (known: 0, 1, 2)"))
            );
        }
    }
    let texels = common.width as u64 * common.height as u64;
    let mask_at = input.pos();
    let mask = if compression == 2 {
        Some(input.bytes(texels, "the texel mask", limits)?)
    } else {
        input.skip(texels, "the texel mask")?;
        None
    };
    let stored = match &mask {
        Some(m) => m.iter().filter(|&&b| b != 0).count(),
        None => texels as usize,
    };
    if stored == 0 {
        return Err(input.invalid(mask_at, "the mask marks no texel as stored"));
    }
    let rotations = read_rotations(input)?;

    let abrdf_len =
        common.channels.len() as u128 * common.lights.len() as u128 * common.views.len() as u128;
    if abrdf_len * 2 > u128::from(input.remaining()) {
        return Err(input.invalid(
            input.pos(),
            format!(
                "truncated: one ABRDF of {abrdf_len} values needs {} bytes, the file has {} left",
                abrdf_len * 2,
                input.remaining()
            ),
        ));
    }
    let abrdf_len = abrdf_len as usize;
    // A = W·nS, but never more than the stored count (the same chunking, no overflow).
    let per_chunk = (common.width as u128 * u128::from(scan_lines)).min(stored as u128) as usize;
    let chunks = stored.div_ceil(per_chunk);
    if chunks as u64 * 4 > input.remaining() {
        return Err(input.invalid(
            input.pos(),
            format!(
                "truncated: {chunks} chunks need at least {} bytes, the file has {} left",
                chunks * 4,
                input.remaining()
            ),
        ));
    }
    let mut chunk_payload =
        Vec::with_capacity(limits.check("the BDI chunk table", chunks as u128, 8)?);
    for i in 0..chunks {
        let at = input.pos();
        let bytes = u64::from(input.u32("a chunk length")?);
        let expect = per_chunk.min(stored - i * per_chunk) as u64 * abrdf_len as u64 * 2;
        if bytes < expect {
            return Err(input.invalid(
                at,
                format!("chunk {i} holds {bytes} bytes, its ABRDFs need {expect} bytes"),
            ));
        }
        chunk_payload.push(input.pos());
        input.skip(bytes, &format!("chunk {i}"))?;
    }
    if input.remaining() > 0 {
        return Err(input.invalid(
            input.pos(),
            format!("{} bytes follow the last of the {chunks} chunks", input.remaining()),
        ));
    }
    Ok(BdiHeader {
        path: input.path().to_path_buf(),
        common,
        compression,
        mask,
        rotations,
        abrdf_len,
        stored,
        per_chunk,
        chunk_payload,
    })
}

/// Decodes the crop's ABRDFs into a [`Btf`] (channel values as stored; the cosine flag is
/// applied by the caller): the storage index of every texel, then one read per run of
/// stored texels.
pub(crate) fn read_data<R: Read + Seek>(
    input: &mut Input<R>,
    header: &BdiHeader,
    crop: Crop,
    sel: &Selection,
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
    let (nc, n) = (c.channels.len(), btf.pairs());
    let crop_texels = crop.width * crop.height;
    let storage = storage_indices(header, crop, input.path());
    // Few pairs of many: read each pair's values alone (a texture costs one small read per
    // texel); otherwise whole ABRDFs.
    let per_pair = sel.pairs.as_deref().filter(|p| p.len() * 4 < header.abrdf_len / nc);
    let mut out = Decoded { btf, path: input_path(header), crop_texels, n };
    let mut buf: Vec<u8> = Vec::new();
    progress.begin("reading BDI", crop.height as u64);
    let mut t = 0;
    while t < crop_texels {
        let Some(s0) = storage[t] else {
            t += 1;
            if t % crop.width == 0 {
                let _ = progress.advance(1);
            }
            continue;
        };
        let run = Run { texel: t, storage: s0, len: run_len(&storage, t, crop.width, header) };
        read_run(input, header, sel, per_pair, &mut out, &mut buf, &run)?;
        t += run.len;
        if t % crop.width == 0 {
            let _ = progress.advance(1);
        }
    }
    progress.finish();
    Ok(out.btf)
}

/// Storage index of every crop texel (None: missing in a sparse file).
fn storage_indices(header: &BdiHeader, crop: Crop, path: &Path) -> Vec<Option<usize>> {
    let c = &header.common;
    let crop_texels = crop.width * crop.height;
    let Some(mask) = &header.mask else {
        return (0..crop_texels)
            .map(|t| Some((crop.y + t / crop.width) * c.width + crop.x + t % crop.width))
            .collect();
    };
    let mut out = vec![None; crop_texels];
    let mut count = 0usize;
    let end = (crop.y + crop.height - 1) * c.width + crop.x + crop.width;
    for (logical, &m) in mask[..end].iter().enumerate() {
        if m == 0 {
            continue;
        }
        let (x, y) = (logical % c.width, logical / c.width);
        if (crop.x..crop.x + crop.width).contains(&x) && y >= crop.y {
            out[(y - crop.y) * crop.width + x - crop.x] = Some(count);
        }
        count += 1;
    }
    let missing = out.iter().filter(|s| s.is_none()).count();
    if missing > 0 {
        log::info!(
            "{}: {missing} texels of the crop are not stored (mask 0); they read as zeros",
            path.display()
        );
    }
    out
}

/// The length of the run starting at crop texel `t` (storage index `storage[t]`):
/// consecutive storage indices in one chunk, within one crop row, at most [`RUN_MAX`].
fn run_len(storage: &[Option<usize>], t: usize, width: usize, header: &BdiHeader) -> usize {
    let s0 = storage[t].expect("a run starts at a stored texel");
    let chunk = s0 / header.per_chunk;
    let mut len = 1;
    while len < RUN_MAX
        && t + len < storage.len()
        && !(t + len).is_multiple_of(width)
        && storage[t + len] == Some(s0 + len)
        && (s0 + len) / header.per_chunk == chunk
    {
        len += 1;
    }
    len
}

/// A run of crop texels stored one after another in one chunk.
struct Run {
    /// The first crop texel.
    texel: usize,
    /// Its storage index.
    storage: usize,
    len: usize,
}

impl Run {
    fn chunk(&self, header: &BdiHeader) -> usize {
        self.storage / header.per_chunk
    }

    /// The file offset of the run's first ABRDF.
    fn offset(&self, header: &BdiHeader) -> u64 {
        header.chunk_payload[self.chunk(header)]
            + ((self.storage % header.per_chunk) * header.abrdf_len * 2) as u64
    }
}

/// The BTF being decoded, with what storing a value needs.
struct Decoded<'a> {
    btf: Btf,
    /// The file, for errors.
    path: &'a Path,
    crop_texels: usize,
    /// Pairs per texel of the result.
    n: usize,
}

impl Decoded<'_> {
    /// Stores the f16 channel values of one pair (`values`, read at file offset `at`) as
    /// pair `q` of crop texel `texel`.
    fn store(&mut self, texel: usize, q: usize, values: &[u8], at: u64) -> Result<()> {
        for (ch, h) in values.chunks_exact(2).enumerate() {
            let v = f16::from_le_bytes([h[0], h[1]]).to_f32();
            if !v.is_finite() {
                return Err(input_invalid(self.path, at + 2 * ch as u64, v));
            }
            self.btf.data_mut()[(ch * self.crop_texels + texel) * self.n + q] = v;
        }
        Ok(())
    }
}

/// Reads a run: with `per_pair`, its selected pairs one pair at a time; otherwise its whole
/// ABRDFs in one read, storing the selected pairs (`sel.pairs`; `None`: all).
fn read_run<R: Read + Seek>(
    input: &mut Input<R>,
    header: &BdiHeader,
    sel: &Selection,
    per_pair: Option<&[usize]>,
    out: &mut Decoded,
    buf: &mut Vec<u8>,
    run: &Run,
) -> Result<()> {
    let abrdf_bytes = header.abrdf_len * 2;
    let value_bytes = 2 * header.common.channels.len(); // one pair, all channels
    let (offset, what) = (run.offset(header), format!("chunk {}", run.chunk(header)));
    if let Some(pairs) = per_pair {
        buf.resize(value_bytes, 0);
        for j in 0..run.len {
            for (q, &pair) in pairs.iter().enumerate() {
                let at = offset + (j * abrdf_bytes + pair * value_bytes) as u64;
                input.seek(at)?;
                input.read_exact(buf, &what)?;
                out.store(run.texel + j, q, buf, at)?;
            }
        }
        return Ok(());
    }
    input.seek(offset)?;
    buf.resize(run.len * abrdf_bytes, 0);
    input.read_exact(buf, &what)?;
    for (j, abrdf) in buf.chunks_exact(abrdf_bytes).enumerate() {
        let at = offset + (j * abrdf_bytes) as u64;
        let texel = run.texel + j;
        match &sel.pairs {
            None => {
                for (q, values) in abrdf.chunks_exact(value_bytes).enumerate() {
                    out.store(texel, q, values, at + (q * value_bytes) as u64)?;
                }
            }
            Some(pairs) => {
                for (q, &pair) in pairs.iter().enumerate() {
                    let values = &abrdf[pair * value_bytes..(pair + 1) * value_bytes];
                    out.store(texel, q, values, at + (pair * value_bytes) as u64)?;
                }
            }
        }
    }
    Ok(())
}

fn input_path(header: &BdiHeader) -> &Path {
    &header.path
}

fn input_invalid(path: &Path, at: u64, v: f32) -> Error {
    Error::invalid(path, at, format!("value {v} in the ABRDF data (the data must be finite)"))
}

/// Writes `btf` as a compression-0 BDI (values as stored channels, f16).
pub(crate) fn write(path: &Path, btf: &Btf, progress: &dyn Progress) -> Result<()> {
    let header = HeaderOut::new(
        path,
        &btf.metadata,
        btf.channel_names(),
        btf.lights(),
        btf.views(),
        btf.width(),
        btf.height(),
    )?;
    let (nc, n, texels) = (btf.channel_count(), btf.pairs(), btf.texels());
    // f16 holds |v| ≤ 65504; refuse rather than write ∞ (or NaN) into a file.
    if let Some(i) = btf.data().iter().position(|&v| !f16::from_f32(v).is_finite()) {
        let (c, t) = (i / (texels * n), (i / n) % texels);
        return Err(Error::invalid_parameter(
            "BDI",
            format!(
                "{}: value {} of channel {c} at texel ({}, {}) cannot be stored as f16 in a BDI (finite, |v| ≤ 65504)",
                path.display(),
                btf.data()[i],
                t % btf.width(),
                t / btf.width()
            ),
        ));
    }
    let per_chunk = btf.width() * SCAN_LINES as usize;
    let chunk_bytes = u64::from(SCAN_LINES) * btf.width() as u64 * (nc * n) as u64 * 2;
    if chunk_bytes > u64::from(u32::MAX) {
        return Err(Error::invalid_parameter(
            "BDI",
            format!(
                "{}: a chunk of {SCAN_LINES} scan lines would hold {chunk_bytes} bytes, more than the 32-bit length field",
                path.display()
            ),
        ));
    }
    let chunks = texels.div_ceil(per_chunk);
    progress.begin("writing BDI", chunks as u64);
    let result = write_atomic_with(path, |w| {
        header.write(w, Signature::Bdif06R2)?;
        put_u32(w, SCAN_LINES)?;
        put_u8(w, 0)?;
        w.write_all(&vec![1u8; texels])?;
        put_u32(w, 0)?; // no rotations
        let mut bytes = Vec::with_capacity(nc * n * 2);
        for i in 0..chunks {
            let (first, last) = (i * per_chunk, ((i + 1) * per_chunk).min(texels));
            put_u32(w, ((last - first) * nc * n * 2) as u32)?;
            for t in first..last {
                bytes.clear();
                let (x, y) = (t % btf.width(), t / btf.width());
                let planes: Vec<&[f32]> = (0..nc).map(|c| btf.abrdf(c, x, y)).collect();
                for p in 0..n {
                    for plane in &planes {
                        bytes.extend_from_slice(&f16::from_f32(plane[p]).to_le_bytes());
                    }
                }
                w.write_all(&bytes)?;
            }
            let _ = progress.advance(1);
        }
        Ok(())
    });
    progress.finish();
    result
}

impl BdiHeader {
    /// Stored ABRDF count (all texels for compression 0).
    pub(crate) fn stored(&self) -> usize {
        self.stored
    }
}
