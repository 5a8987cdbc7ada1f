//! Tiled reconstruction: a texture reconstructed as bands of texel rows by separate
//! processes (cluster jobs, for instance), each band written as a tile file, and the
//! tiles joined into the BTF the one-process reconstruction gives, value for value.
//!
//! Tile `i` of `N` holds the rows `[i·H/N, (i+1)·H/N)` ([`tile_rows`]). A band's values are
//! bit-identical to the whole reconstruction's ([`crate::reconstruct_material_rows`]), so
//! [`assemble`] only has to copy them into place and add up the guard's counts.
//!
//! The file (`.tile`): the 8 bytes `BTFTILE1`, the header's length as a little-endian u64,
//! the header as JSON ([`TileHeader`]), then the band's values as little-endian f32 in the
//! [`Btf`] layout (channel, then texel row by row, then pair). The file's length must be
//! exactly that.

use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

use btf_core::{Btf, Limits, Progress, Sampling};
use serde::{Deserialize, Serialize};

use crate::{Error, GuardReport, Result};

/// The first bytes of a tile file.
pub const TILE_MAGIC: &[u8; 8] = b"BTFTILE1";

/// Largest header accepted when reading: samplings, channel names and the run's
/// description take kilobytes; anything near this is not a tile.
const MAX_HEADER_BYTES: u64 = 16 << 20;

/// Values converted per write or read call (bounds the byte buffer to 4 MiB).
const CHUNK_VALUES: usize = 1 << 20;

/// The texel rows of tile `index` of `count` on a texture of `height` rows:
/// `[index·height/count, (index+1)·height/count)`, so the tiles partition the rows and
/// differ in height by at most one.
///
/// # Errors
/// [`Error::InvalidParameter`] unless `1 ≤ count ≤ height` and `index < count`.
pub fn tile_rows(height: usize, index: usize, count: usize) -> Result<Range<usize>> {
    if count == 0 || count > height || index >= count {
        return Err(Error::invalid_parameter(
            "tile",
            format!(
                "tile {index} of {count} on a texture of {height} rows: the tile count must be \
             between 1 and the number of rows, and the index below the count"
            ),
        ));
    }
    let bound = |i: usize| (i as u128 * height as u128 / count as u128) as usize;
    Ok(bound(index)..bound(index + 1))
}

/// What a tile file says about itself and the reconstruction it belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TileHeader {
    /// The tile's index, `0 ≤ index < count`.
    pub index: usize,
    /// Tiles of the whole texture.
    pub count: usize,
    /// Texels per row of the whole texture (and of the band).
    pub width: usize,
    /// Rows of the whole texture.
    pub height: usize,
    /// The band's texel rows, `[start, end)` ([`tile_rows`]).
    pub rows: [usize; 2],
    /// Channel names of the band's values.
    pub channels: Vec<String>,
    /// Light sampling.
    pub lights: Sampling,
    /// View sampling.
    pub views: Sampling,
    /// What the guard did in this band (its counts are the band's).
    pub guard: GuardReport,
    /// What the reconstruction was made from (model, sample set, measurement, solver), as
    /// the caller describes it: the tiles of one reconstruction carry equal values, and
    /// [`assemble`] refuses tiles whose values differ.
    pub run: serde_json::Value,
}

impl TileHeader {
    /// The band's rows as a range.
    pub fn row_range(&self) -> Range<usize> {
        self.rows[0]..self.rows[1]
    }

    /// Values the file holds after its header.
    fn values(&self, path: &Path, limits: &Limits) -> Result<usize> {
        let band = self.rows[1].saturating_sub(self.rows[0]);
        Btf::checked_len(
            self.width,
            band,
            self.channels.len(),
            self.lights.len(),
            self.views.len(),
            limits,
        )
        .map_err(|e| tile_error(path, format!("its band cannot be held: {e}")))
    }

    /// Checks what a header must satisfy on its own.
    fn check(&self, path: &Path) -> Result<()> {
        let want = tile_rows(self.height, self.index, self.count)
            .map_err(|e| tile_error(path, e.to_string()))?;
        if self.row_range() != want {
            return Err(tile_error(
                path,
                format!(
                    "tile {} of {} holds rows {}..{}, expected {}..{}",
                    self.index, self.count, self.rows[0], self.rows[1], want.start, want.end
                ),
            ));
        }
        if self.width == 0
            || self.channels.is_empty()
            || self.lights.is_empty()
            || self.views.is_empty()
        {
            return Err(tile_error(path, "its texture has no texels, channels or directions"));
        }
        Ok(())
    }
}

/// One band of a reconstruction.
#[derive(Debug, Clone)]
pub struct ReconTile {
    header: TileHeader,
    band: Btf,
}

impl ReconTile {
    /// Tile `index` of `count` of a texture of `height` rows, from its band (as
    /// [`crate::reconstruct_material_rows`] returns it for [`tile_rows`]), the band's guard
    /// report and the description of the run ([`TileHeader::run`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a bad index or count; [`Error::Mismatch`] if the band
    /// does not have the tile's rows.
    pub fn new(
        index: usize,
        count: usize,
        height: usize,
        band: Btf,
        guard: GuardReport,
        run: serde_json::Value,
    ) -> Result<Self> {
        let rows = tile_rows(height, index, count)?;
        if band.height() != rows.len() {
            return Err(Error::mismatch(
                "tile band height",
                format!(
                    "{} rows (rows {}..{}, tile {index} of {count})",
                    rows.len(),
                    rows.start,
                    rows.end
                ),
                band.height(),
            ));
        }
        let header = TileHeader {
            index,
            count,
            width: band.width(),
            height,
            rows: [rows.start, rows.end],
            channels: band.channel_names().to_vec(),
            lights: band.lights().clone(),
            views: band.views().clone(),
            guard,
            run,
        };
        Ok(ReconTile { header, band })
    }

    /// The header.
    pub fn header(&self) -> &TileHeader {
        &self.header
    }

    /// The band's values.
    pub fn band(&self) -> &Btf {
        &self.band
    }

    /// Writes the tile to `path` atomically.
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn write(&self, path: &Path) -> Result<()> {
        let header = serde_json::to_vec(&self.header)
            .map_err(|e| tile_error(path, format!("its header: {e}")))?;
        btf_core::write_atomic_with(path, |w| {
            w.write_all(TILE_MAGIC)?;
            w.write_all(&(header.len() as u64).to_le_bytes())?;
            w.write_all(&header)?;
            let mut bytes = Vec::with_capacity(4 * CHUNK_VALUES.min(self.band.data().len()));
            for chunk in self.band.data().chunks(CHUNK_VALUES) {
                bytes.clear();
                bytes.extend(chunk.iter().flat_map(|v| v.to_le_bytes()));
                w.write_all(&bytes)?;
            }
            Ok(())
        })?;
        Ok(())
    }

    /// Reads a whole tile.
    ///
    /// # Errors
    /// [`Error::Tile`] for a file that is not a well-formed tile (naming the file and what
    /// is wrong); [`Error::Io`]; sizes beyond `limits`.
    pub fn read(path: &Path, limits: &Limits) -> Result<Self> {
        let (header, mut reader) = open(path, limits)?;
        let band = header.rows[1] - header.rows[0];
        let mut data = limits.try_filled(
            &format!("{}: its band", path.display()),
            header.values(path, limits)? as u128,
            0.0f32,
        )?;
        read_values(path, &mut reader, &mut data)?;
        let band = Btf::from_data(
            header.width,
            band,
            header.channels.clone(),
            header.lights.clone(),
            header.views.clone(),
            data,
        )
        .map_err(|e| tile_error(path, e.to_string()))?;
        Ok(ReconTile { header, band })
    }

    /// Reads a tile's header only (the values are not read).
    ///
    /// # Errors
    /// As [`ReconTile::read`].
    pub fn read_header(path: &Path, limits: &Limits) -> Result<TileHeader> {
        open(path, limits).map(|(header, _)| header)
    }
}

/// Tiles joined: the whole texture and its guard report.
#[derive(Debug, Clone)]
pub struct Assembled {
    /// The whole reconstruction.
    pub btf: Btf,
    /// The guard's report over all tiles (counts summed).
    pub guard: GuardReport,
    /// The run every tile belongs to ([`TileHeader::run`]).
    pub run: serde_json::Value,
}

/// Joins the tile files of one reconstruction, in any order, into the whole texture.
/// Headers are read and checked first, so a missing, repeated or foreign tile is reported
/// before any values are read; then each tile's values are read straight into place (the
/// memory of the output only).
///
/// # Errors
/// [`Error::Tile`] naming the file for a malformed tile, one of another reconstruction
/// (its run, size, channels or samplings differ from the first tile's), a tile given
/// twice (both files named) or one missing (its index and rows named);
/// [`Error::Cancelled`]; [`Error::Io`].
pub fn assemble(paths: &[PathBuf], limits: &Limits, progress: &dyn Progress) -> Result<Assembled> {
    let Some(first_path) = paths.first() else {
        return Err(Error::invalid_parameter("tile", "no tiles to assemble"));
    };
    let headers: Vec<TileHeader> =
        paths.iter().map(|p| ReconTile::read_header(p, limits)).collect::<Result<_>>()?;
    let first = &headers[0];
    let mut owner: Vec<Option<&Path>> = vec![None; first.count];
    for (h, path) in headers.iter().zip(paths) {
        let differs = [
            (h.count != first.count, "tile count"),
            ((h.width, h.height) != (first.width, first.height), "texture size"),
            (h.channels != first.channels, "channels"),
            (h.lights != first.lights || h.views != first.views, "samplings"),
            (h.run != first.run, "model, sample set, measurement or solver"),
            (h.guard.mode != first.guard.mode || h.guard.bounds != first.guard.bounds, "guard"),
        ];
        if let Some((_, what)) = differs.iter().find(|d| d.0) {
            return Err(tile_error(
                path,
                format!(
                    "belongs to another reconstruction than {} (its {what} differs)",
                    first_path.display()
                ),
            ));
        }
        if let Some(other) = owner[h.index] {
            return Err(tile_error(
                path,
                format!("is tile {} of {}, as {} is", h.index, h.count, other.display()),
            ));
        }
        owner[h.index] = Some(path);
    }
    if let Some(missing) = owner.iter().position(Option::is_none) {
        let rows = tile_rows(first.height, missing, first.count)?;
        return Err(Error::Tile {
            path: first_path.clone(),
            reason: format!(
                "tile {missing} of {} (rows {}..{}) is missing from the {} tiles given",
                first.count,
                rows.start,
                rows.end,
                paths.len()
            ),
        });
    }

    let mut btf = Btf::zeros(
        first.width,
        first.height,
        first.channels.clone(),
        first.lights.clone(),
        first.views.clone(),
        limits,
    )?;
    let row_values = first.width * btf.pairs();
    let plane = first.height * row_values;
    let mut guard = GuardReport {
        clamped: [0; 3],
        negative_rgb: 0,
        values_per_channel: 0,
        ..first.guard.clone()
    };
    progress.begin("assemble", paths.len() as u64);
    for (h, path) in headers.iter().zip(paths) {
        let (again, mut reader) = open(path, limits)?;
        if again != *h {
            return Err(tile_error(path, "changed while the tiles were being joined"));
        }
        let rows = h.row_range();
        for c in 0..h.channels.len() {
            let start = c * plane + rows.start * row_values;
            let slot = &mut btf.data_mut()[start..start + rows.len() * row_values];
            read_values(path, &mut reader, slot)?;
        }
        for (sum, n) in guard.clamped.iter_mut().zip(h.guard.clamped) {
            *sum += n;
        }
        guard.negative_rgb += h.guard.negative_rgb;
        guard.values_per_channel += h.guard.values_per_channel;
        if progress.advance(1) == btf_core::Flow::Stop {
            return Err(Error::Cancelled);
        }
    }
    progress.finish();
    Ok(Assembled { btf, guard, run: first.run.clone() })
}

/// Opens a tile, reads and checks its header, and checks the file's length; the reader is
/// left at the first value.
fn open(path: &Path, limits: &Limits) -> Result<(TileHeader, BufReader<File>)> {
    let file = btf_core::open_input(path)?;
    let len = file.metadata().map_err(|e| btf_core::Error::io(path, e))?.len();
    let mut reader = BufReader::with_capacity(1 << 20, file);
    let mut start = [0u8; 16];
    if len < 16 {
        return Err(tile_error(
            path,
            format!("is {len} bytes long, shorter than a tile's first 16"),
        ));
    }
    reader.read_exact(&mut start).map_err(|e| btf_core::Error::io(path, e))?;
    if &start[..8] != TILE_MAGIC {
        return Err(tile_error(path, "is not a tile file (it does not start with BTFTILE1)"));
    }
    let header_len = u64::from_le_bytes(start[8..].try_into().expect("8 bytes"));
    if header_len > MAX_HEADER_BYTES || header_len > len - 16 {
        return Err(tile_error(
            path,
            format!("declares a header of {header_len} bytes in a file of {len} bytes"),
        ));
    }
    let mut text = vec![0u8; header_len as usize];
    reader.read_exact(&mut text).map_err(|e| btf_core::Error::io(path, e))?;
    let header: TileHeader = serde_json::from_slice(&text)
        .map_err(|e| tile_error(path, format!("its header is not a tile header: {e}")))?;
    header.check(path)?;
    let values = header.values(path, limits)? as u64;
    let want = 16 + header_len + 4 * values;
    if len != want {
        return Err(tile_error(
            path,
            format!(
                "is {len} bytes long; its header describes {values} values, {want} bytes in all"
            ),
        ));
    }
    Ok((header, reader))
}

/// Fills `out` with little-endian f32 values from `reader`.
fn read_values(path: &Path, reader: &mut impl Read, out: &mut [f32]) -> Result<()> {
    let mut bytes = vec![0u8; 4 * CHUNK_VALUES.min(out.len())];
    for chunk in out.chunks_mut(CHUNK_VALUES) {
        let buf = &mut bytes[..4 * chunk.len()];
        reader.read_exact(buf).map_err(|e| btf_core::Error::io(path, e))?;
        for (v, b) in chunk.iter_mut().zip(buf.chunks_exact(4)) {
            *v = f32::from_le_bytes(b.try_into().expect("4 bytes"));
        }
    }
    Ok(())
}

fn tile_error(path: &Path, reason: impl Into<String>) -> Error {
    Error::Tile { path: path.to_path_buf(), reason: reason.into() }
}
