//! The parts every Bonn binary file shares (docs/formats.md §1–§2): the signature, the meta-data block,
//! the bidirectional sampling block, the texture size and the rotation block; plus the
//! bounds-checked little-endian reader all the format modules parse with.
//!
//! Every header is hostile: each count is checked against the bytes left in the file and
//! against [`Limits`] before anything sized by it is allocated, and every failure names the
//! file and the byte offset of the offending field.

use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::{Direction, Error, Limits, Metadata, Result, Sampling};

/// The signatures of docs/formats.md §1, each naming one on-disk layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Signature {
    /// `!DFMF08FCR`: DFMF with rotation block (UBO2014).
    Dfmf08Fcr,
    /// `!DFMF08FC`: DFMF without rotation block (accepted by btf.hh only).
    Dfmf08Fc,
    /// `!FMF12FCER`: FMF with the extended FMF header (what btflib writes).
    Fmf12Fcer,
    /// `!FMF06FCR`: FMF, no extended header.
    Fmf06Fcr,
    /// `!FMF06FC`: FMF, no extended header, no rotation block.
    Fmf06Fc,
    /// `!PVF06FCR`: per-view factorisation.
    Pvf06Fcr,
    /// `!PVF06FC`: per-view factorisation, no rotation block.
    Pvf06Fc,
    /// `!BDIF06R2!`: bidirectional image file.
    Bdif06R2,
}

impl Signature {
    /// All known signatures.
    pub const ALL: [Signature; 8] = [
        Signature::Dfmf08Fcr,
        Signature::Dfmf08Fc,
        Signature::Fmf12Fcer,
        Signature::Fmf06Fcr,
        Signature::Fmf06Fc,
        Signature::Pvf06Fcr,
        Signature::Pvf06Fc,
        Signature::Bdif06R2,
    ];

    /// Longest signature length; reading this many bytes is enough to identify a file.
    pub const MAX_LEN: usize = 10;

    /// The signature bytes.
    pub fn bytes(self) -> &'static [u8] {
        match self {
            Signature::Dfmf08Fcr => b"!DFMF08FCR",
            Signature::Dfmf08Fc => b"!DFMF08FC",
            Signature::Fmf12Fcer => b"!FMF12FCER",
            Signature::Fmf06Fcr => b"!FMF06FCR",
            Signature::Fmf06Fc => b"!FMF06FC",
            Signature::Pvf06Fcr => b"!PVF06FCR",
            Signature::Pvf06Fc => b"!PVF06FC",
            Signature::Bdif06R2 => b"!BDIF06R2!",
        }
    }

    /// The signature as text.
    pub fn as_str(self) -> &'static str {
        std::str::from_utf8(self.bytes()).expect("signatures are ASCII")
    }

    /// Whether a rotation block follows the texture size (the `R` flag; always for BDI).
    pub fn has_rotations(self) -> bool {
        !matches!(self, Signature::Dfmf08Fc | Signature::Fmf06Fc | Signature::Pvf06Fc)
    }

    /// The longest known signature that is a prefix of `start` (docs/formats.md §1: `!FMF06FCR`
    /// wins over `!FMF06FC`).
    pub fn identify(start: &[u8]) -> Option<Signature> {
        Self::ALL
            .into_iter()
            .filter(|s| start.starts_with(s.bytes()))
            .max_by_key(|s| s.bytes().len())
    }
}

/// A bounds-checked little-endian reader over a seekable byte source of known length.
///
/// Every read names the field it reads so that a short file gives "truncated: <field>
/// needs N bytes at offset O, the file has M left" instead of a bare end-of-file error.
pub(crate) struct Input<R> {
    inner: R,
    path: PathBuf,
    pos: u64,
    len: u64,
}

impl<R: Read + Seek> Input<R> {
    /// Wraps `inner` (positioned at byte 0) holding `len` bytes.
    pub(crate) fn new(inner: R, path: &Path, len: u64) -> Self {
        Input { inner, path: path.to_path_buf(), pos: 0, len }
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    pub(crate) fn pos(&self) -> u64 {
        self.pos
    }

    pub(crate) fn len(&self) -> u64 {
        self.len
    }

    pub(crate) fn remaining(&self) -> u64 {
        self.len.saturating_sub(self.pos)
    }

    /// An [`Error::Invalid`] for this file at `offset`.
    pub(crate) fn invalid(&self, offset: u64, what: impl Into<String>) -> Error {
        Error::invalid(&self.path, offset, what)
    }

    fn io(&self, e: io::Error) -> Error {
        Error::io(&self.path, e)
    }

    /// Checks that `bytes` more bytes exist for `field`.
    pub(crate) fn need(&self, bytes: u64, field: &str) -> Result<()> {
        if bytes > self.remaining() {
            return Err(self.invalid(
                self.pos,
                format!(
                    "truncated: {field} needs {bytes} bytes, the file has {} left",
                    self.remaining()
                ),
            ));
        }
        Ok(())
    }

    /// Fills `buf` with the next bytes of `field`.
    pub(crate) fn read_exact(&mut self, buf: &mut [u8], field: &str) -> Result<()> {
        self.need(buf.len() as u64, field)?;
        self.inner.read_exact(buf).map_err(|e| {
            if e.kind() == io::ErrorKind::UnexpectedEof {
                self.invalid(self.pos, format!("truncated inside {field} (the file shrank?)"))
            } else {
                self.io(e)
            }
        })?;
        self.pos += buf.len() as u64;
        Ok(())
    }

    fn array<const N: usize>(&mut self, field: &str) -> Result<[u8; N]> {
        let mut b = [0u8; N];
        self.read_exact(&mut b, field)?;
        Ok(b)
    }

    pub(crate) fn u8(&mut self, field: &str) -> Result<u8> {
        Ok(self.array::<1>(field)?[0])
    }

    pub(crate) fn u32(&mut self, field: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn i32(&mut self, field: &str) -> Result<i32> {
        Ok(i32::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn f32(&mut self, field: &str) -> Result<f32> {
        Ok(f32::from_le_bytes(self.array(field)?))
    }

    /// Reads `count` bytes into a new buffer, after checking them against the file length
    /// and `limits`.
    pub(crate) fn bytes(&mut self, count: u64, field: &str, limits: &Limits) -> Result<Vec<u8>> {
        self.need(count, field)?;
        let n = limits.check(&format!("{}: {field}", self.path.display()), count as u128, 1)?;
        let mut buf = vec![0u8; n];
        self.read_exact(&mut buf, field)?;
        Ok(buf)
    }

    /// Skips `count` bytes of `field`, which must lie inside the file.
    pub(crate) fn skip(&mut self, count: u64, field: &str) -> Result<()> {
        self.need(count, field)?;
        self.seek(self.pos + count)
    }

    /// Moves to absolute offset `pos` (≤ the file length).
    pub(crate) fn seek(&mut self, pos: u64) -> Result<()> {
        if pos > self.len {
            return Err(self.invalid(pos, "offset lies past the end of the file"));
        }
        if pos != self.pos {
            let delta = pos as i128 - self.pos as i128;
            if let Ok(d) = i64::try_from(delta) {
                self.inner.seek(SeekFrom::Current(d)).map_err(|e| self.io(e))?;
            } else {
                self.inner.seek(SeekFrom::Start(pos)).map_err(|e| self.io(e))?;
            }
            self.pos = pos;
        }
        Ok(())
    }
}

/// A byte slice reader for fields inside an already-read block (the meta-data block).
struct Block<'a> {
    bytes: &'a [u8],
    at: usize,
    base: u64,
}

impl<'a> Block<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let s = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(s)
    }

    fn offset(&self) -> u64 {
        self.base + self.at as u64
    }
}

/// The common header of docs/formats.md §2 (everything up to and excluding the rotation block).
#[derive(Debug, Clone, PartialEq)]
pub struct CommonHeader {
    /// The file's signature.
    pub signature: Signature,
    /// Meta-data block version (1–4).
    pub meta_version: u32,
    /// The meta-data block.
    pub metadata: Metadata,
    /// Channel names (`R`,`G`,`B` for meta versions ≤ 3).
    pub channels: Vec<String>,
    /// Light directions (the first view's list, docs/formats.md §2.2).
    pub lights: Sampling,
    /// View directions.
    pub views: Sampling,
    /// Texels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

/// Reads the signature at offset 0.
pub(crate) fn read_signature<R: Read + Seek>(input: &mut Input<R>) -> Result<Signature> {
    let n = (Signature::MAX_LEN as u64).min(input.len()) as usize;
    let mut start = [0u8; Signature::MAX_LEN];
    input.read_exact(&mut start[..n], "the signature")?;
    let sig = Signature::identify(&start[..n]).ok_or_else(|| {
        let shown: String = start[..n].escape_ascii().to_string();
        input.invalid(
            0,
            format!(
                "unknown signature \"{shown}\" (expected one of {})",
                Signature::ALL.map(|s| s.as_str()).join(", ")
            ),
        )
    })?;
    input.seek(sig.bytes().len() as u64)?;
    Ok(sig)
}

/// The string of an 80-byte field: up to the first NUL, invalid UTF-8 replaced.
fn fixed_string(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

/// Reads the meta-data block (docs/formats.md §2.1) and checks that its fields fill exactly its
/// declared size. Returns (version, metadata, channel names).
pub(crate) fn read_meta<R: Read + Seek>(
    input: &mut Input<R>,
    limits: &Limits,
) -> Result<(u32, Metadata, Vec<String>)> {
    let start = input.pos();
    let size = input.u32("the meta-data block size")?;
    let version_at = input.pos();
    let version = input.u32("the meta-data version")?;
    if version == 0 {
        return Err(input.invalid(version_at, "meta-data version 0 (known: 1 to 4)"));
    }
    if version > 4 {
        return Err(Error::Unsupported {
            path: input.path().to_path_buf(),
            what: format!("meta-data version {version} at byte {version_at} (known: 1 to 4)"),
        });
    }
    let minimum: u32 = match version {
        1 => 264,
        2 => 268,
        3 => 272,
        _ => 276,
    };
    if size < minimum {
        return Err(input.invalid(
            start,
            format!(
                "meta-data size {size} is below the {minimum} bytes a version-{version} block needs"
            ),
        ));
    }
    if u64::from(size) - 8 > input.remaining() {
        return Err(input.invalid(
            start,
            format!(
                "truncated: the meta-data block claims {size} bytes, the file has {} left",
                input.remaining() + 8
            ),
        ));
    }
    let body = input.bytes(u64::from(size) - 8, "the meta-data block", limits)?;
    let mut b = Block { bytes: &body, at: 0, base: start + 8 };
    let past_end = |b: &Block<'_>, field: &str| {
        Error::invalid(
            input.path(),
            b.offset(),
            format!("meta-data field {field} runs past the block's declared size of {size} bytes"),
        )
    };
    let u32_at = |b: &mut Block<'_>, field: &str| -> Result<u32> {
        let s = b.take(4).ok_or_else(|| past_end(b, field))?;
        Ok(u32::from_le_bytes(s.try_into().expect("four bytes")))
    };
    let f32_at = |b: &mut Block<'_>| -> f32 {
        let s = b.take(4).expect("fixed fields fit: size ≥ minimum was checked");
        f32::from_le_bytes(s.try_into().expect("four bytes"))
    };
    let mut metadata = Metadata {
        measurement_setup: fixed_string(b.take(80).expect("size ≥ minimum")),
        image_sensor: fixed_string(b.take(80).expect("size ≥ minimum")),
        light_source: fixed_string(b.take(80).expect("size ≥ minimum")),
        ppmm: 0.0,
        rgb_scale: [0.0; 3],
        cosine: false,
        xml: String::new(),
    };
    metadata.ppmm = f32_at(&mut b);
    metadata.rgb_scale = [f32_at(&mut b), f32_at(&mut b), f32_at(&mut b)];
    if version > 1 {
        let at = b.offset();
        let flag = u32_at(&mut b, "cosine flag")?;
        if flag > 1 {
            log::debug!("{}: cosine flag {flag} at byte {at} taken as set", input.path().display());
        }
        metadata.cosine = flag != 0;
    }
    if version > 2 {
        let len = u32_at(&mut b, "XML length")? as usize;
        let xml = b.take(len).ok_or_else(|| past_end(&b, "XML string"))?;
        metadata.xml = String::from_utf8_lossy(xml).into_owned();
    }
    let mut channels = vec!["R".to_string(), "G".to_string(), "B".to_string()];
    if version > 3 {
        let at = b.offset();
        let count = u32_at(&mut b, "channel count")?;
        if count == 0 {
            return Err(input.invalid(at, "channel count 0"));
        }
        let left = (body.len() - b.at) as u64;
        if u64::from(count) * 4 > left {
            return Err(input.invalid(
                at,
                format!("{count} channel names cannot fit in the {left} bytes left of the meta-data block"),
            ));
        }
        channels.clear();
        for i in 0..count {
            let len = u32_at(&mut b, "channel name length")? as usize;
            let name = b.take(len).ok_or_else(|| past_end(&b, &format!("channel name {i}")))?;
            channels.push(String::from_utf8_lossy(name).into_owned());
        }
    }
    if b.at != body.len() {
        return Err(input.invalid(
            start,
            format!(
                "meta-data size {size} does not add up: a version-{version} block with these fields takes {} bytes",
                b.at + 8
            ),
        ));
    }
    Ok((version, metadata, channels))
}

/// Names a sampling read from a file after the standard set it equals, if any.
fn sampling_named(dirs: Vec<Direction>, fallback: &str) -> Sampling {
    // f32 angles in the file: directions agree to ~1e-7 rad.
    let tol = 1e-5;
    for known in [Sampling::ubo_dome151(), Sampling::ubo2003_81()] {
        if known.len() == dirs.len()
            && known.directions().iter().zip(&dirs).all(|(a, b)| a.angle_to(b) <= tol)
        {
            return Sampling::new(known.name(), dirs);
        }
    }
    Sampling::new(fallback, dirs)
}

fn read_angle_pair<R: Read + Seek>(input: &mut Input<R>, what: &str) -> Result<Direction> {
    let at = input.pos();
    let theta = input.f32(what)?;
    let phi = input.f32(what)?;
    if !theta.is_finite() || !phi.is_finite() {
        return Err(input.invalid(at, format!("{what} ({theta}, {phi}) is not finite")));
    }
    Ok(Direction::from_spherical(f64::from(theta), f64::from(phi)))
}

/// Reads the bidirectional sampling block (docs/formats.md §2.2). Every view must record the same
/// number of lights; only the first view's list is used (a differing later list is logged).
pub(crate) fn read_sampling<R: Read + Seek>(
    input: &mut Input<R>,
    limits: &Limits,
) -> Result<(Sampling, Sampling)> {
    let at = input.pos();
    let nv = input.u32("the view count")?;
    // Each view takes at least 12 bytes (θ, φ, light count).
    if nv == 0 || u64::from(nv) * 12 > input.remaining() {
        return Err(input.invalid(
            at,
            format!(
                "view count {nv} is impossible with {} bytes left in the file",
                input.remaining()
            ),
        ));
    }
    let cap = limits.check("the view list", u128::from(nv), 24)?;
    let mut views = Vec::with_capacity(cap);
    let mut lights: Vec<Direction> = Vec::new();
    let mut first_raw: Vec<u8> = Vec::new();
    let mut warned = false;
    for v in 0..nv {
        views.push(read_angle_pair(input, &format!("view direction {v}"))?);
        let count_at = input.pos();
        let nl = input.u32("a light count")?;
        if v == 0 {
            if nl == 0 || u64::from(nl) * 8 > input.remaining() {
                return Err(input.invalid(
                    count_at,
                    format!(
                        "light count {nl} is impossible with {} bytes left in the file",
                        input.remaining()
                    ),
                ));
            }
            let raw = input.bytes(u64::from(nl) * 8, "the light directions", limits)?;
            let cap = limits.check("the light list", u128::from(nl), 24)?;
            lights.reserve_exact(cap);
            for (i, pair) in raw.chunks_exact(8).enumerate() {
                let theta = f32::from_le_bytes(pair[..4].try_into().expect("4 bytes"));
                let phi = f32::from_le_bytes(pair[4..].try_into().expect("4 bytes"));
                if !theta.is_finite() || !phi.is_finite() {
                    return Err(input.invalid(
                        count_at + 4 + 8 * i as u64,
                        format!("light direction {i} ({theta}, {phi}) is not finite"),
                    ));
                }
                lights.push(Direction::from_spherical(f64::from(theta), f64::from(phi)));
            }
            first_raw = raw;
        } else {
            if nl as usize != lights.len() {
                return Err(input.invalid(
                    count_at,
                    format!(
                        "view {v} records {nl} lights, view 0 records {}; the Bonn readers need the same light list for every view",
                        lights.len()
                    ),
                ));
            }
            let raw = input.bytes(u64::from(nl) * 8, "the light directions", limits)?;
            if raw != first_raw && !warned {
                log::warn!(
                    "{}: view {v}'s light list differs from view 0's; only view 0's is used (docs/formats.md §2.2)",
                    input.path().display()
                );
                warned = true;
            }
        }
    }
    Ok((sampling_named(lights, "file lights"), sampling_named(views, "file views")))
}

/// Reads `u32 W, u32 H` (docs/formats.md §2.3); zero sizes are invalid.
pub(crate) fn read_size<R: Read + Seek>(input: &mut Input<R>) -> Result<(usize, usize)> {
    let at = input.pos();
    let w = input.u32("the texture width")?;
    let h = input.u32("the texture height")?;
    if w == 0 || h == 0 {
        return Err(input.invalid(at, format!("texture size {w}×{h} has no texels")));
    }
    Ok((w as usize, h as usize))
}

/// Reads the rotation block (docs/formats.md §2.4) and skips its matrices; returns `nRot`.
pub(crate) fn read_rotations<R: Read + Seek>(input: &mut Input<R>) -> Result<u32> {
    let at = input.pos();
    let n = input.u32("the rotation count")?;
    if u64::from(n) * 36 > input.remaining() {
        return Err(input.invalid(
            at,
            format!(
                "{n} rotation matrices (36 bytes each) do not fit in the {} bytes left",
                input.remaining()
            ),
        ));
    }
    if n > 0 {
        log::debug!(
            "{}: skipping {n} rotation matrices (unused by any decoder)",
            input.path().display()
        );
    }
    input.skip(u64::from(n) * 36, "the rotation matrices")?;
    Ok(n)
}

/// Reads the signature and the common header (docs/formats.md §2) up to, not including, the
/// rotation block or the BDI fields.
pub(crate) fn read_common<R: Read + Seek>(
    input: &mut Input<R>,
    limits: &Limits,
) -> Result<CommonHeader> {
    let signature = read_signature(input)?;
    if matches!(signature, Signature::Pvf06Fcr | Signature::Pvf06Fc) {
        return Err(Error::Unsupported {
            path: input.path().to_path_buf(),
            what: format!("PVF files ({}) are not implemented", signature.as_str()),
        });
    }
    let (meta_version, metadata, channels) = read_meta(input, limits)?;
    let (lights, views) = read_sampling(input, limits)?;
    let (width, height) = read_size(input)?;
    Ok(CommonHeader { signature, meta_version, metadata, channels, lights, views, width, height })
}

// ---------------------------------------------------------------------------------------
// Writing.

pub(crate) fn put_u8(w: &mut impl Write, v: u8) -> io::Result<()> {
    w.write_all(&[v])
}

pub(crate) fn put_u32(w: &mut impl Write, v: u32) -> io::Result<()> {
    w.write_all(&v.to_le_bytes())
}

pub(crate) fn put_i32(w: &mut impl Write, v: i32) -> io::Result<()> {
    w.write_all(&v.to_le_bytes())
}

pub(crate) fn put_f32(w: &mut impl Write, v: f32) -> io::Result<()> {
    w.write_all(&v.to_le_bytes())
}

/// `s` cut to at most `max` bytes at a character boundary.
fn truncated(s: &str, max: usize) -> &str {
    let mut end = s.len().min(max);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    &s[..end]
}

/// What a writer needs of a BTF's header, validated once by [`HeaderOut::new`].
pub(crate) struct HeaderOut<'a> {
    pub(crate) metadata: &'a Metadata,
    pub(crate) channels: &'a [String],
    pub(crate) lights: &'a Sampling,
    pub(crate) views: &'a Sampling,
    pub(crate) width: u32,
    pub(crate) height: u32,
}

impl<'a> HeaderOut<'a> {
    /// Checks that the header fields fit the format's integer fields.
    pub(crate) fn new(
        path: &Path,
        metadata: &'a Metadata,
        channels: &'a [String],
        lights: &'a Sampling,
        views: &'a Sampling,
        width: usize,
        height: usize,
    ) -> Result<Self> {
        let fits = |v: usize, what: &str| {
            u32::try_from(v).map_err(|_| {
                Error::Argument(format!(
                    "{}: {what} {v} does not fit the format's 32-bit field",
                    path.display()
                ))
            })
        };
        let names: usize = channels.iter().map(|c| c.len() + 4).sum();
        fits(276 + metadata.xml.len() + names, "meta-data size")?;
        fits(lights.len() * views.len(), "direction pair count")?;
        fits(width * height, "texel count")?;
        Ok(HeaderOut {
            metadata,
            channels,
            lights,
            views,
            width: fits(width, "width")?,
            height: fits(height, "height")?,
        })
    }

    /// Writes the signature, a version-4 meta-data block, the sampling block (the light
    /// list repeated for every view) and `W, H` (docs/formats.md §2); not the rotation block.
    pub(crate) fn write(&self, w: &mut impl Write, signature: Signature) -> io::Result<()> {
        w.write_all(signature.bytes())?;
        let m = self.metadata;
        let names: usize = self.channels.iter().map(|c| c.len() + 4).sum();
        let size = 276 + m.xml.len() + names;
        put_u32(w, size as u32)?;
        put_u32(w, 4)?;
        for s in [&m.measurement_setup, &m.image_sensor, &m.light_source] {
            let mut field = [0u8; 80];
            let t = truncated(s, 79).as_bytes();
            field[..t.len()].copy_from_slice(t);
            w.write_all(&field)?;
        }
        put_f32(w, m.ppmm)?;
        for s in m.rgb_scale {
            put_f32(w, s)?;
        }
        put_u32(w, u32::from(m.cosine))?;
        put_u32(w, m.xml.len() as u32)?;
        w.write_all(m.xml.as_bytes())?;
        put_u32(w, self.channels.len() as u32)?;
        for c in self.channels {
            put_u32(w, c.len() as u32)?;
            w.write_all(c.as_bytes())?;
        }
        let mut light_list = Vec::with_capacity(self.lights.len() * 8);
        for d in self.lights.directions() {
            light_list.extend_from_slice(&(d.theta() as f32).to_le_bytes());
            light_list.extend_from_slice(&(d.phi() as f32).to_le_bytes());
        }
        put_u32(w, self.views.len() as u32)?;
        for d in self.views.directions() {
            put_f32(w, d.theta() as f32)?;
            put_f32(w, d.phi() as f32)?;
            put_u32(w, self.lights.len() as u32)?;
            w.write_all(&light_list)?;
        }
        put_u32(w, self.width)?;
        put_u32(w, self.height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longest_prefix_wins() {
        assert_eq!(Signature::identify(b"!FMF06FCR\x01"), Some(Signature::Fmf06Fcr));
        assert_eq!(Signature::identify(b"!FMF06FC\x52\x01"), Some(Signature::Fmf06Fcr));
        assert_eq!(Signature::identify(b"!FMF06FC\x13\x01"), Some(Signature::Fmf06Fc));
        assert_eq!(Signature::identify(b"!DFMF08FCR"), Some(Signature::Dfmf08Fcr));
        assert_eq!(Signature::identify(b"!DFMF08FC\0"), Some(Signature::Dfmf08Fc));
        assert_eq!(Signature::identify(b"!BDIF06R2!"), Some(Signature::Bdif06R2));
        assert_eq!(Signature::identify(b"!BDIF06R2"), None);
        assert_eq!(Signature::identify(b""), None);
        assert!(Signature::Bdif06R2.has_rotations() && !Signature::Fmf06Fc.has_rotations());
    }

    #[test]
    fn strings_are_cut_at_char_boundaries() {
        let s = "é".repeat(50); // 100 bytes
        let t = truncated(&s, 79);
        assert_eq!(t.len(), 78);
        assert_eq!(truncated("abc", 79), "abc");
    }

    /// Meta-data sizes of docs/formats.md §2.1 for the version-4 block this module writes.
    #[test]
    fn written_meta_size_matches_spec_formula() {
        let meta = Metadata { xml: "<m>12 bytes<".into(), ..Metadata::default() };
        let names = vec!["R".to_string(), "G".to_string(), "B".to_string()];
        let s = Sampling::regular_hemisphere(1, 3);
        let h = HeaderOut::new(Path::new("x"), &meta, &names, &s, &s, 8, 6).unwrap();
        let mut out = Vec::new();
        h.write(&mut out, Signature::Dfmf08Fcr).unwrap();
        let size = u32::from_le_bytes(out[10..14].try_into().unwrap());
        assert_eq!(size, 291 + 12);
        let mut input = Input::new(std::io::Cursor::new(&out), Path::new("x"), out.len() as u64);
        let common = read_common(&mut input, &Limits::default()).unwrap();
        assert_eq!(common.meta_version, 4);
        assert_eq!(common.metadata, meta);
        assert_eq!(common.channels, names);
        assert_eq!((common.width, common.height), (8, 6));
        assert!(common.lights.same_directions(&s, 1e-6));
        assert_eq!(input.remaining(), 0);
    }
}
