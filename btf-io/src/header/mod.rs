//! The parts every Bonn binary file shares (docs/formats.md §1–§2): the signature, the meta-data block,
//! the bidirectional sampling block, the texture size and the rotation block; plus the
//! bounds-checked little-endian reader all the format modules parse with.
//!
//! Every header is hostile: each count is checked against the bytes left in the file and
//! against [`Limits`] before anything sized by it is allocated, and every failure names the
//! file and the byte offset of the offending field.
//!
//! `input` is the reader, `blocks` reads the blocks after the signature, `write` emits them.

mod blocks;
mod input;
mod write;

use std::io::{Read, Seek};

use crate::{Error, Limits, Metadata, Result, Sampling};
use blocks::{read_meta, read_sampling, read_size};

pub(crate) use blocks::read_rotations;
pub(crate) use input::Input;
pub(crate) use write::{HeaderOut, put_f32, put_i32, put_u8, put_u32};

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

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::write::truncated;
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
