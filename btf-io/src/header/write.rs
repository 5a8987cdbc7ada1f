//! Writing: the little-endian fields, and the common header of a BTF as the writers emit it.

use std::io::{self, Write};
use std::path::Path;

use super::Signature;
use crate::{Error, Metadata, Result, Sampling};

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
pub(super) fn truncated(s: &str, max: usize) -> &str {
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
                Error::invalid_parameter(
                    "header",
                    format!(
                        "{}: {what} {v} does not fit the format's 32-bit field",
                        path.display()
                    ),
                )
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
