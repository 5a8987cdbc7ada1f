//! The archive side: opening the zip, listing its image members by name, and reading one
//! member's bytes within the limits.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use crate::{Direction, Error, Limits, Result, Sampling};

use super::Ubo2003Kind;

/// The four angles `[θl, φl, θv, φv]` (integer degrees) of a member name, or `None` if the
/// name is not an archive image (`… tlNNN?plNNN?tvNNN?pvNNN.jpg|.hdr`).
pub fn parse_member_name(name: &str) -> Option<([u16; 4], Ubo2003Kind)> {
    let file = name.rsplit(['/', '\\']).next()?;
    if file.starts_with("._") || name.contains("__MACOSX/") {
        return None;
    }
    let (stem, ext) = file.rsplit_once('.')?;
    let kind = match ext.to_ascii_lowercase().as_str() {
        "jpg" | "jpeg" => Ubo2003Kind::Jpeg,
        "hdr" => Ubo2003Kind::Hdr,
        _ => return None,
    };
    let b = stem.as_bytes();
    // The last 23 bytes: tlNNN?plNNN?tvNNN?pvNNN (btf-extractor slices from the end too).
    if b.len() < 23 {
        return None;
    }
    let s = &b[b.len() - 23..];
    let mut out = [0u16; 4];
    for (k, tag) in ["tl", "pl", "tv", "pv"].iter().enumerate() {
        let f = &s[6 * k..6 * k + 5];
        if !f[..2].eq_ignore_ascii_case(tag.as_bytes()) || !f[2..].iter().all(u8::is_ascii_digit) {
            return None;
        }
        out[k] = f[2..].iter().fold(0u16, |a, &d| a * 10 + (d - b'0') as u16);
    }
    Some((out, kind))
}

pub(super) struct Member {
    pub(super) index: usize,
    pub(super) name: String,
    pub(super) offset: u64,
    pub(super) light: (u16, u16),
    pub(super) view: (u16, u16),
}

pub(super) struct Listing {
    pub(super) kind: Ubo2003Kind,
    pub(super) members: Vec<Member>,
    pub(super) lights: Vec<(u16, u16)>,
    pub(super) views: Vec<(u16, u16)>,
}

pub(super) fn zip_error(path: &Path, e: zip::result::ZipError) -> Error {
    match e {
        zip::result::ZipError::Io(source) => Error::io(path, source),
        other => Error::invalid(path, 0, format!("not a readable zip archive: {other}")),
    }
}

pub(super) fn open(path: &Path) -> Result<zip::ZipArchive<BufReader<File>>> {
    let file = crate::open_input(path)?;
    zip::ZipArchive::new(BufReader::new(file)).map_err(|e| zip_error(path, e))
}

/// Lists the images, checks the light × view product, and sorts the directions.
pub(super) fn list(path: &Path, archive: &mut zip::ZipArchive<BufReader<File>>) -> Result<Listing> {
    let mut kind = None;
    let mut members: Vec<Member> = Vec::new();
    let mut seen: BTreeMap<[u16; 4], usize> = BTreeMap::new();
    for index in 0..archive.len() {
        let file = archive.by_index_raw(index).map_err(|e| zip_error(path, e))?;
        if file.is_dir() {
            continue;
        }
        let name = file.name().to_string();
        let Some((a, k)) = parse_member_name(&name) else {
            log::debug!("{}: ignoring member {name:?}", path.display());
            continue;
        };
        let offset = file.header_start();
        match kind {
            None => kind = Some(k),
            Some(prev) if prev != k => {
                return Err(Error::invalid(
                    path,
                    offset,
                    format!("member {name:?} mixes {k:?} with {prev:?} images in one archive"),
                ));
            }
            Some(_) => {}
        }
        if let Some(&prev) = seen.get(&a) {
            return Err(Error::invalid(
                path,
                offset,
                format!(
                    "members {:?} and {name:?} have the same directions {a:?}",
                    members[prev].name
                ),
            ));
        }
        seen.insert(a, members.len());
        members.push(Member { index, name, offset, light: (a[0], a[1]), view: (a[2], a[3]) });
    }
    let kind = kind.ok_or_else(|| {
        Error::invalid(
            path,
            0,
            "no image members named like `tl000 pl000 tv000 pv000.jpg` or `.hdr`",
        )
    })?;
    let mut lights: Vec<(u16, u16)> = members.iter().map(|m| m.light).collect();
    let mut views: Vec<(u16, u16)> = members.iter().map(|m| m.view).collect();
    lights.sort_unstable();
    lights.dedup();
    views.sort_unstable();
    views.dedup();
    if lights.len() * views.len() != members.len() {
        // Names are unique, so a short count means some pair is missing: name the first.
        let missing = views
            .iter()
            .flat_map(|v| lights.iter().map(move |l| (*l, *v)))
            .find(|(l, v)| !seen.contains_key(&[l.0, l.1, v.0, v.1]))
            .unwrap_or_default();
        return Err(Error::invalid(
            path,
            0,
            format!(
                "the {} images do not form a full light × view product: {} lights × {} views need {}; e.g. tl{:03} pl{:03} tv{:03} pv{:03} is missing",
                members.len(),
                lights.len(),
                views.len(),
                lights.len() * views.len(),
                missing.0.0,
                missing.0.1,
                missing.1.0,
                missing.1.1
            ),
        ));
    }
    Ok(Listing { kind, members, lights, views })
}

pub(super) fn sampling(name: String, dirs: &[(u16, u16)]) -> Sampling {
    Sampling::new(
        name,
        dirs.iter().map(|&(t, p)| Direction::from_degrees(t as f64, p as f64)).collect(),
    )
}

pub(super) fn read_member(
    path: &Path,
    archive: &mut zip::ZipArchive<BufReader<File>>,
    m: &Member,
    limits: &Limits,
) -> Result<Vec<u8>> {
    let mut file = archive.by_index(m.index).map_err(|e| zip_error(path, e))?;
    let size = file.size();
    // The size comes from the archive's directory: checked, reserved fallibly.
    let mut bytes = limits
        .try_with_capacity::<u8>(&format!("{} member {:?}", path.display(), m.name), size.into())?;
    // Never trust the declared size beyond the limit: read at most one byte more than it.
    (&mut file).take(size + 1).read_to_end(&mut bytes).map_err(|e| {
        Error::invalid(path, m.offset, format!("member {:?} cannot be decompressed: {e}", m.name))
    })?;
    if bytes.len() as u64 != size {
        return Err(Error::invalid(
            path,
            m.offset,
            format!("member {:?} holds {} bytes, its header says {size}", m.name, bytes.len()),
        ));
    }
    Ok(bytes)
}
