//! Streams of materials: the fitting code takes materials one at a time from a source, so a
//! database never needs to sit on disk or in memory whole.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::{Btf, DfmfFactors, Error, Result};

/// An indexed collection of materials, loaded (or generated) one at a time on demand.
///
/// Indexed rather than a plain iterator so that a fit can resume at material `i` and a
/// batch job can take material `i` alone. Implemented by the procedural database
/// (`btf-synth`) and by lists of files.
pub trait MaterialSource: Send + Sync {
    /// Number of materials.
    fn len(&self) -> usize;

    /// Whether the source is empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A stable, file-name-safe name of material `index` (e.g. `gravel03`).
    fn name(&self, index: usize) -> String;

    /// Loads or generates material `index` as linear RGB.
    fn load(&self, index: usize) -> Result<Btf>;

    /// Material `index` as stored factors of its colour-model-11 channels, if the source
    /// has them: `Some(f)` promises that channel `c` of `load(index)` after
    /// `Btf::encode_model11` (or as loaded, if already model 11) is
    /// `f.planes[c].u · f.planes[c].sxvᵀ` up to rounding, at `f`'s samplings and size, so a
    /// fit can work on the factors without forming the `n×m` product. The default is
    /// `Ok(None)` (only the dense `load`); `btf_io::FileSource` offers DFMF model-11 files.
    fn load_factors(&self, index: usize) -> Result<Option<DfmfFactors>> {
        let _ = index;
        Ok(None)
    }

    /// What material `index` is, as plain JSON: two calls give equal values only if
    /// `load(index)` gives the same data. A fit stores it in its checkpoints and refuses a
    /// checkpoint whose fingerprint differs, so a rerun after an input changed never mixes
    /// old and new materials. Sources should describe everything the data depend on
    /// (generator version and parameters, or a file's identity and content hash, see
    /// [`file_fingerprint`]); the default is the name and the source's type only.
    ///
    /// # Errors
    /// As `load` (a file that cannot be examined).
    fn fingerprint(&self, index: usize) -> Result<serde_json::Value> {
        Ok(serde_json::json!({
            "source": std::any::type_name::<Self>(),
            "name": self.name(index),
        }))
    }
}

/// Materials already in memory, as a [`MaterialSource`]: what a caller holding [`Btf`]s
/// (generated, decoded from another format, or cropped) hands to a fit.
///
/// `load` returns a copy, as a fit encodes and drops each material in turn. The fingerprint
/// hashes each material's samplings, size and values, so a checkpoint made from other data
/// under the same name is never reused.
#[derive(Debug, Clone, Default)]
pub struct MaterialSet {
    names: Vec<String>,
    materials: Vec<Btf>,
}

impl MaterialSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// The set of `materials` named `material01`, `material02`, ….
    pub fn from_materials(materials: Vec<Btf>) -> Self {
        let names = (1..=materials.len()).map(|i| format!("material{i:02}")).collect();
        MaterialSet { names, materials }
    }

    /// Adds `btf` under `name` (a stable, file-name-safe name, as [`MaterialSource::name`]
    /// promises; checkpoints are named after it).
    pub fn push(&mut self, name: impl Into<String>, btf: Btf) {
        self.names.push(name.into());
        self.materials.push(btf);
    }

    /// Material `index`, borrowed.
    ///
    /// # Panics
    /// If `index >= self.len()`.
    pub fn get(&self, index: usize) -> &Btf {
        &self.materials[index]
    }

    /// The materials, in order.
    pub fn materials(&self) -> &[Btf] {
        &self.materials
    }

    /// The materials, moved out.
    pub fn into_materials(self) -> Vec<Btf> {
        self.materials
    }
}

impl FromIterator<(String, Btf)> for MaterialSet {
    fn from_iter<I: IntoIterator<Item = (String, Btf)>>(iter: I) -> Self {
        let (names, materials) = iter.into_iter().unzip();
        MaterialSet { names, materials }
    }
}

impl MaterialSource for MaterialSet {
    fn len(&self) -> usize {
        self.materials.len()
    }

    fn name(&self, index: usize) -> String {
        self.names[index].clone()
    }

    fn load(&self, index: usize) -> Result<Btf> {
        Ok(self.materials[index].clone())
    }

    fn fingerprint(&self, index: usize) -> Result<serde_json::Value> {
        let btf = &self.materials[index];
        let mut hash = Fnv1a::default();
        for v in btf.data() {
            hash.write(&v.to_bits().to_le_bytes());
        }
        let directions =
            |s: &crate::Sampling| s.directions().iter().map(|d| d.vector()).collect::<Vec<_>>();
        Ok(serde_json::json!({
            "source": "memory",
            "name": self.names[index],
            "size": [btf.width(), btf.height()],
            "channels": btf.channel_names(),
            "lights": directions(btf.lights()),
            "views": directions(btf.views()),
            "value_hash": format!("{:016x}", hash.0),
        }))
    }
}

/// Bytes hashed at the start of a file and at each of [`SAMPLES`] evenly spaced offsets.
const SAMPLE_BYTES: u64 = 64 << 10;
/// Evenly spaced samples of a file's content beyond its header.
const SAMPLES: u64 = 16;

/// A file's identity and content, cheaply: its canonical path, size, modification time and
/// an FNV-1a hash of its first 64 KiB and 16 evenly spaced 64 KiB samples (about 1 MiB
/// read whatever the size). A file replaced or rewritten changes size, time or hash.
///
/// # Errors
/// [`Error::Io`] if the file cannot be examined.
pub fn file_fingerprint(path: &Path) -> Result<serde_json::Value> {
    let io = |e| Error::io(path, e);
    let canonical = std::fs::canonicalize(path).map_err(io)?;
    let mut file = crate::open_input(path)?;
    let meta = file.metadata().map_err(io)?;
    let len = meta.len();
    let mtime = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map(|d| d.as_nanos().to_string());
    let mut hash = Fnv1a::default();
    let mut buf = vec![0u8; SAMPLE_BYTES as usize];
    let starts = std::iter::once(0).chain((1..=SAMPLES).map(|i| i * len / (SAMPLES + 1)));
    for start in starts {
        file.seek(SeekFrom::Start(start)).map_err(io)?;
        let n = (&mut file).take(SAMPLE_BYTES).read(&mut buf).map_err(io)?;
        hash.write(&start.to_le_bytes());
        hash.write(&buf[..n]);
    }
    Ok(serde_json::json!({
        "path": canonical.display().to_string(),
        "size": len,
        "mtime_ns": mtime,
        "sample_hash": format!("{:016x}", hash.0),
    }))
}

/// 64-bit FNV-1a: stable across Rust versions and platforms, unlike `DefaultHasher`.
struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Limits, Sampling};

    fn material(value: f32) -> Btf {
        let s = Sampling::regular_hemisphere(1, 4);
        let mut btf = Btf::zeros(3, 2, Btf::rgb_names(), s.clone(), s, &Limits::default()).unwrap();
        btf.data_mut().iter_mut().enumerate().for_each(|(i, v)| *v = value + i as f32);
        btf
    }

    #[test]
    fn a_material_set_hands_out_its_materials_by_name() {
        let mut set = MaterialSet::new();
        set.push("felt", material(1.0));
        set.push("silk", material(2.0));
        assert_eq!(set.len(), 2);
        assert_eq!([set.name(0), set.name(1)], ["felt", "silk"]);
        assert_eq!(set.load(1).unwrap().data(), material(2.0).data());
        let numbered = MaterialSet::from_materials(vec![material(0.0), material(0.0)]);
        assert_eq!(numbered.name(1), "material02");
    }

    #[test]
    fn a_material_sets_fingerprint_follows_its_values() {
        let set: MaterialSet = [("a".to_string(), material(1.0)), ("b".to_string(), material(1.0))]
            .into_iter()
            .collect();
        let mut changed = material(1.0);
        changed.data_mut()[5] += 1e-6;
        let other: MaterialSet = [("a".to_string(), changed)].into_iter().collect();
        // Equal data under another name differ by name only; one value changed alters the hash.
        assert_eq!(
            set.fingerprint(0).unwrap()["value_hash"],
            set.fingerprint(1).unwrap()["value_hash"]
        );
        assert_ne!(set.fingerprint(0).unwrap(), other.fingerprint(0).unwrap());
        assert_eq!(set.fingerprint(0).unwrap(), set.fingerprint(0).unwrap());
    }
}
