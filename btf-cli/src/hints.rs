//! A line of advice under an error when the file given is of the other kind: a model
//! file where a BTF was expected, or a BTF where a model file was.

use std::io::Read;
use std::path::Path;

/// What a file looks like from its first bytes.
#[derive(Debug, PartialEq, Eq)]
enum Kind {
    /// A safetensors file: an 8-byte little-endian header length, then a JSON object.
    Model,
    /// A BTF in any form the tool reads (`btf_io::inspect_any` accepts it).
    Btf,
    Other,
}

fn sniff(path: &Path) -> Kind {
    // A BTF is whatever the tool reads as one (Bonn header, exr-dir manifest, zip listing).
    if btf_io::inspect_any(path).is_ok() {
        return Kind::Btf;
    }
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return Kind::Other;
    }
    let mut start = [0u8; 10];
    let Ok(n) = std::fs::File::open(path).and_then(|mut f| f.read(&mut start)) else {
        return Kind::Other;
    };
    if n == 10 && start[8] == b'{' && start[9] == b'"' { Kind::Model } else { Kind::Other }
}

/// The hint for `error`, if it is a failure to read a file of the other kind.
pub fn for_error(error: &anyhow::Error) -> Option<String> {
    for cause in error.chain() {
        if let Some(btf_io::Error::Invalid { path, offset: 0, .. }) = cause.downcast_ref()
            && sniff(path) == Kind::Model
        {
            return Some(format!(
                "{} is a model file, not a BTF; `btf model-info` shows what it holds",
                path.display()
            ));
        }
        if let Some(btf_model::Error::File { path, .. }) = cause.downcast_ref()
            && sniff(path) == Kind::Btf
        {
            return Some(format!(
                "{} is a BTF, not a model file; `btf info` shows what it holds",
                path.display()
            ));
        }
    }
    None
}
