//! Writing an exr-dir: one EXR image per pair and the manifest, built beside the target
//! and renamed into place.

use std::path::Path;

use rayon::prelude::*;

use crate::{
    Btf, Error, ExrOptions, ExrPixel, Limits, PlanarImage, Result, TempFolder, write_atomic,
    write_exr_image,
};

use super::schema::*;

fn entry_file_name(light: usize, view: usize, nl: usize, nv: usize) -> String {
    let digits = |n: usize| n.saturating_sub(1).max(1).to_string().len().max(3);
    format!("l{light:0lw$}_v{view:0vw$}.exr", lw = digits(nl), vw = digits(nv))
}

/// Writes every (light, view) pair of `btf` (or only `pairs`, as `(light, view)`) as one
/// EXR image each into `dir`, plus `manifest.json`; returns the manifest.
pub fn write_exr_dir(dir: &Path, btf: &Btf, pairs: Option<&[(usize, usize)]>) -> Result<Manifest> {
    write_exr_dir_with(dir, btf, pairs, &ExrDirOptions::default())
}

/// [`write_exr_dir`] with options. Images are named `l{light}_v{view}.exr`; a colour-model-11
/// BTF is written as linear RGB.
pub fn write_exr_dir_with(
    dir: &Path,
    btf: &Btf,
    pairs: Option<&[(usize, usize)]>,
    options: &ExrDirOptions,
) -> Result<Manifest> {
    let (nl, nv) = (btf.lights().len(), btf.views().len());
    let all: Vec<(usize, usize)>;
    let pairs = match pairs {
        Some(p) => p,
        None => {
            all = (0..nv).flat_map(|v| (0..nl).map(move |l| (l, v))).collect();
            &all
        }
    };
    crate::PairSet::new(pairs.iter().copied(), nl, nv).map_err(|e| {
        Error::invalid_parameter("exr-dir", format!("{}: the pairs to write: {e}", dir.display()))
    })?;
    if pairs.is_empty() {
        return Err(Error::invalid_parameter(
            "exr-dir",
            "an exr-dir needs at least one (light, view) pair",
        ));
    }
    build_exr_dir(dir, |dir| {
        let exr_options = ExrOptions { pixel: options.pixel, comment: None };
        // Images are independent files: encode and write them in parallel; report the first
        // failure in pair order.
        let written: Vec<Result<(ManifestEntry, Vec<String>)>> = pairs
            .par_iter()
            .map(|&(l, v)| {
                let file = entry_file_name(l, v, nl, nv);
                let image = PlanarImage::from_texture(btf, l, v);
                let (ld, vd) =
                    (btf.lights().direction(l).degrees(), btf.views().direction(v).degrees());
                let comment = format!(
                    "light {l} (theta {:.4}, phi {:.4} deg), view {v} (theta {:.4}, phi {:.4} deg)",
                    ld[0], ld[1], vd[0], vd[1]
                );
                write_exr_image(
                    &dir.join(&file),
                    &image,
                    &ExrOptions { comment: Some(comment), ..exr_options.clone() },
                )?;
                let entry = ManifestEntry {
                    file,
                    light: ld,
                    view: vd,
                    light_index: Some(l),
                    view_index: Some(v),
                };
                Ok((entry, image.channels))
            })
            .collect();
        let mut entries = Vec::with_capacity(pairs.len());
        let mut channels = Vec::new();
        for r in written {
            let (entry, names) = r?;
            entries.push(entry);
            channels = names;
        }
        let mut parameters = options.parameters.clone();
        let pixel = match options.pixel {
            ExrPixel::F32 => "f32",
            ExrPixel::F16 => "f16",
        };
        parameters.insert("pixel".into(), pixel.into());
        parameters.insert("lights".into(), nl.into());
        parameters.insert("views".into(), nv.into());
        parameters.insert("pairs".into(), pairs.len().into());
        parameters.insert("source_channels".into(), btf.channel_names().to_vec().into());
        let manifest = Manifest {
            format: EXR_DIR_FORMAT.into(),
            format_version: EXR_DIR_VERSION,
            width: btf.width(),
            height: btf.height(),
            channels,
            light_sampling: Some(btf.lights().name().to_string()),
            view_sampling: Some(btf.views().name().to_string()),
            writer: Some(WriterInfo {
                tool: options.tool.clone(),
                version: options.version.clone(),
                parameters,
            }),
            entries,
        };
        Ok(manifest)
    })
}

/// Builds the exr-dir `dir` safely: `write` puts the images into a fresh temporary folder
/// beside `dir` (the path it is given) and returns their manifest; this writes
/// `manifest.json` there and renames the folder onto `dir` only when all is complete, so a
/// failed or interrupted run leaves `dir` as it was (see [`TempFolder`]).
///
/// An existing `dir` is replaced only if it is empty or an exr-dir this tool wrote (a
/// manifest whose writer is `btf-io` or a `btf` command, and no file or folder besides
/// the manifest and the images it lists); anything else is refused before any work.
///
/// # Errors
/// [`Error::Refused`] for a `dir` holding something else; [`Error::Io`]; the errors of
/// `write`.
pub fn build_exr_dir<E: From<Error>>(
    dir: &Path,
    write: impl FnOnce(&Path) -> std::result::Result<Manifest, E>,
) -> std::result::Result<Manifest, E> {
    check_replaceable(dir)?;
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    let folder = TempFolder::new(dir)?;
    let manifest = write(folder.path())?;
    let mut json = serde_json::to_vec_pretty(&manifest).map_err(|e| {
        Error::invalid_parameter("exr-dir", format!("cannot serialise the manifest: {e}"))
    })?;
    json.push(b'\n');
    write_atomic(&folder.path().join(MANIFEST_FILE), &json)?;
    // Checked again: another process may have written into the target meanwhile.
    check_replaceable(dir)?;
    folder.commit()?;
    Ok(manifest)
}

/// Whether an exr-dir writer may replace `dir` (see [`build_exr_dir`]).
fn check_replaceable(dir: &Path) -> Result<()> {
    let meta = match std::fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::io(dir, e)),
    };
    let refuse = |what: String| Error::Refused { path: dir.to_path_buf(), what };
    if !meta.is_dir() {
        return Err(refuse("exists and is not a folder; choose another output".into()));
    }
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        names.push(entry.map_err(|e| Error::io(dir, e))?.file_name());
    }
    if names.is_empty() {
        return Ok(());
    }
    let not_ours = "holds files this tool did not write; remove them or choose another output";
    if !names.iter().any(|n| n == MANIFEST_FILE) {
        return Err(refuse(format!("{not_ours} (no {MANIFEST_FILE})")));
    }
    let manifest =
        read_manifest(dir, &Limits::default()).map_err(|e| refuse(format!("{not_ours} ({e})")))?;
    let ours = manifest
        .writer
        .as_ref()
        .is_some_and(|w| w.tool == "btf-io" || w.tool == "btf" || w.tool.starts_with("btf "));
    if !ours {
        return Err(refuse(format!(
            "{not_ours} (its manifest was written by {})",
            manifest
                .writer
                .map_or_else(|| "an unnamed tool".to_string(), |w| format!("{:?}", w.tool))
        )));
    }
    let listed: std::collections::HashSet<&str> =
        manifest.entries.iter().map(|e| e.file.as_str()).collect();
    for name in &names {
        let name = name.to_string_lossy();
        let file = dir.join(name.as_ref());
        let plain_file = std::fs::symlink_metadata(&file).is_ok_and(|m| m.is_file());
        if name != MANIFEST_FILE && !(plain_file && listed.contains(name.as_ref())) {
            return Err(refuse(format!(
                "{not_ours} ({name:?} is not listed in its {MANIFEST_FILE})"
            )));
        }
    }
    Ok(())
}
