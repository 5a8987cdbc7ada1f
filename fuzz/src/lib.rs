//! What each fuzz target does with its bytes, shared with the stable regression test that
//! replays the committed corpus and crash inputs (`tests/tests/all/fuzz_replay.rs`).
//!
//! Every function must return (an `Ok` or an error) for any bytes: a panic, an abort, a
//! hang or an allocation beyond [`LIMITS`] is a bug. Readers that take a path get the bytes
//! through a file in a per-process temporary folder.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Memory limit of every read: far below libFuzzer's 2 GB RSS limit, far above what the
/// seed inputs need.
pub const LIMITS: btf_io::Limits = btf_io::Limits { max_bytes: 64 << 20 };

/// What a target does with one input.
pub type Target = fn(&[u8]);

/// The fuzz targets, by name (each `fuzz_targets/<name>.rs` calls the function of that name).
pub const TARGETS: [(&str, Target); 6] = [
    ("bonn", bonn),
    ("ubo2003", ubo2003),
    ("manifest", manifest),
    ("exr", exr),
    ("model", model),
    ("sample_set", sample_set),
];

fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("btf-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a scratch folder in the temporary directory");
        dir
    })
}

/// `data` as the file `name` of the scratch folder.
fn as_file(name: &str, data: &[u8]) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, data).expect("writing the scratch file");
    path
}

/// Bonn files (BDI, DFMF, all header versions): the header, then the data under [`LIMITS`].
pub fn bonn(data: &[u8]) {
    if btf_io::parse_header_bytes(data).is_ok() {
        let options = btf_io::ReadOptions { limits: LIMITS, ..Default::default() };
        let _ = btf_io::read_bytes(data, &options);
    }
}

/// UBO2003 zip archives: the directory, then every image.
pub fn ubo2003(data: &[u8]) {
    let path = as_file("input.zip", data);
    if btf_io::inspect_ubo2003(&path, &LIMITS).is_ok() {
        let options = btf_io::Ubo2003Options { limits: LIMITS, ..Default::default() };
        let _ = btf_io::read_ubo2003(&path, &options);
    }
}

/// exr-dir manifests (`manifest.json` of a folder of images).
pub fn manifest(data: &[u8]) {
    let dir = scratch().join("exr-dir");
    std::fs::create_dir_all(&dir).expect("the scratch exr-dir");
    std::fs::write(dir.join(btf_io::MANIFEST_FILE), data).expect("writing the manifest");
    let _ = btf_io::read_manifest(&dir, &LIMITS);
}

/// OpenEXR images, any channels and sample types.
pub fn exr(data: &[u8]) {
    let path = as_file("input.exr", data);
    let _ = btf_io::read_exr_image(&path, &LIMITS);
}

/// safetensors model files, validated on load.
pub fn model(data: &[u8]) {
    let path = as_file("input.safetensors", data);
    let _ = btf_model::ClusterModel::load(&path);
}

/// Sample-set JSON files.
pub fn sample_set(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = btf_sampling::SampleSetFile::from_json(text, Path::new("input.json"));
    }
}
