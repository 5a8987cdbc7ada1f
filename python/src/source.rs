//! The training materials of `fit` as a `btf_io::MaterialSource`: `Btf` objects (kept in
//! memory by Python) and files (read one at a time, with the file source's fast path for
//! DFMF factors), in the caller's order.

use std::path::PathBuf;

use btf_io::{Btf, DfmfFactors, FileSource, MaterialSource, ReadOptions};
use pyo3::prelude::*;

use crate::btf::PyBtf;

/// One training material.
pub enum Material {
    /// A `Btf` object.
    Memory(Py<PyBtf>),
    /// A file `btf_io::read` reads.
    File(PathBuf),
}

/// Where a material of [`Materials`] is.
enum Entry {
    /// The `Btf` object.
    Object(Py<PyBtf>),
    /// Its index in the file source.
    File(usize),
}

/// Materials in the caller's order; files go through one [`FileSource`].
pub struct Materials {
    entries: Vec<Entry>,
    files: FileSource,
}

impl Materials {
    pub fn new(materials: Vec<Material>) -> Self {
        let mut paths = Vec::new();
        let entries = materials
            .into_iter()
            .map(|m| match m {
                Material::Memory(btf) => Entry::Object(btf),
                Material::File(path) => {
                    paths.push(path);
                    Entry::File(paths.len() - 1)
                }
            })
            .collect();
        Materials { entries, files: FileSource::new(paths, ReadOptions::default()) }
    }
}

impl MaterialSource for Materials {
    fn len(&self) -> usize {
        self.entries.len()
    }

    fn name(&self, index: usize) -> String {
        match &self.entries[index] {
            Entry::File(file) => self.files.name(*file),
            Entry::Object(_) => format!("array{index:02}"),
        }
    }

    fn load(&self, index: usize) -> btf_io::Result<Btf> {
        match &self.entries[index] {
            Entry::File(file) => self.files.load(*file),
            // The fit encodes and drops its material: a copy, one material at a time.
            Entry::Object(object) => Ok(object.get().btf.clone()),
        }
    }

    fn load_factors(&self, index: usize) -> btf_io::Result<Option<DfmfFactors>> {
        match &self.entries[index] {
            Entry::File(file) => self.files.load_factors(*file),
            Entry::Object(_) => Ok(None),
        }
    }

    /// Files as the file source describes them; an object by its shape, samplings and a
    /// hash of every value, so a checkpoint of other data is never reused.
    fn fingerprint(&self, index: usize) -> btf_io::Result<serde_json::Value> {
        match &self.entries[index] {
            Entry::File(file) => self.files.fingerprint(*file),
            Entry::Object(object) => {
                let b = &object.get().btf;
                let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
                for v in b.data() {
                    for byte in v.to_le_bytes() {
                        hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
                    }
                }
                Ok(serde_json::json!({
                    "source": "sparse_btf.Btf",
                    "shape": [b.channel_count(), b.height(), b.width(), b.views().len(), b.lights().len()],
                    "channels": b.channel_names(),
                    "lights": b.lights().directions().iter().map(|d| d.degrees()).collect::<Vec<_>>(),
                    "views": b.views().directions().iter().map(|d| d.degrees()).collect::<Vec<_>>(),
                    "fnv1a": format!("{hash:016x}"),
                }))
            }
        }
    }
}
