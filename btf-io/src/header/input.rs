//! The bounds-checked little-endian reader all the format modules parse with.

use std::io::{self, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use crate::{Error, Limits, Result};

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
