//! One entry point for every form a BTF travels in, told apart by what the path is:
//! inspecting it ([`inspect_any`]) and reading all or part of it ([`read_any`]).

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::manifest::MANIFEST_FILE;
use crate::{
    Btf, FileInfo, Format, Limits, Progress, ReadOptions, Result, Sampling, Ubo2003Kind,
    Ubo2003Options,
};

/// The form a BTF is stored in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// A Bonn file (BDI, DFMF, FMF or PVF).
    Bonn(Format),
    /// A folder of per-(light, view) OpenEXR images with `manifest.json`.
    ExrDir,
    /// A UBO2003 / ATRIUM zip of images.
    Ubo2003(Ubo2003Kind),
}

impl Form {
    /// The stable lower-case name used by the CLI and JSON: the Bonn format's name
    /// (`bdi`, `dfmf`, …), `exr-dir`, `ubo2003-jpeg` or `ubo2003-hdr`.
    pub fn name(self) -> &'static str {
        match self {
            Form::Bonn(f) => f.name(),
            Form::ExrDir => "exr-dir",
            Form::Ubo2003(Ubo2003Kind::Jpeg) => "ubo2003-jpeg",
            Form::Ubo2003(Ubo2003Kind::Hdr) => "ubo2003-hdr",
        }
    }
}

impl std::fmt::Display for Form {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What [`inspect_any`] learns of a BTF without decoding its values: the same for every
/// form, and what [`read_any`] would return in size, channels and samplings.
#[derive(Debug, Clone, PartialEq)]
pub struct BtfSummary {
    /// The file or folder.
    pub path: PathBuf,
    /// Its form.
    pub form: Form,
    /// Texels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Channel names of the values [`read_any`] returns.
    pub channels: Vec<String>,
    /// Light directions.
    pub lights: Sampling,
    /// View directions.
    pub views: Sampling,
    /// A Bonn file's header (`None` for the other forms).
    pub header: Option<FileInfo>,
}

impl BtfSummary {
    /// Whether the stored values carry the cosine of the light's elevation, which
    /// [`read_any`] divides out (a Bonn file's flag, docs/formats.md §6.4; the other forms
    /// never do).
    pub fn cosine(&self) -> bool {
        self.header.as_ref().is_some_and(|h| h.metadata.cosine)
    }
}

/// Whether `path` is a regular file that starts with a zip signature. Anything else (a
/// FIFO or device, which opening could block on; a file that cannot be opened or is
/// shorter than the signature) is not: the Bonn reader then names the problem.
fn is_zip(path: &Path) -> bool {
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut start = [0u8; 4];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut start))
        .is_ok_and(|()| &start == b"PK\x03\x04")
}

/// Reads what a BTF holds (size, channels, samplings; a Bonn file's header) without
/// decoding its values, in every form [`read_any`] reads. An exr-dir's manifest is checked
/// to be a full light × view product; an archive's member names likewise, and one image
/// is decoded for its size.
///
/// # Errors
/// As the form's own inspection ([`crate::inspect`], [`crate::read_manifest`],
/// [`crate::inspect_ubo2003`]); errors name the file.
pub fn inspect_any(path: &Path) -> Result<BtfSummary> {
    if path.is_dir() {
        let manifest = crate::read_manifest(path, &Limits::default())?;
        let product = manifest.product(&path.join(MANIFEST_FILE))?;
        return Ok(BtfSummary {
            path: path.to_path_buf(),
            form: Form::ExrDir,
            width: manifest.width,
            height: manifest.height,
            channels: manifest.channels,
            lights: product.lights,
            views: product.views,
            header: None,
        });
    }
    if is_zip(path) {
        let info = crate::inspect_ubo2003(path, &Limits::default())?;
        return Ok(BtfSummary {
            path: path.to_path_buf(),
            form: Form::Ubo2003(info.kind),
            width: info.width,
            height: info.height,
            channels: Btf::rgb_names(),
            lights: info.lights,
            views: info.views,
            header: None,
        });
    }
    let info = crate::inspect(path)?;
    Ok(BtfSummary {
        path: path.to_path_buf(),
        form: Form::Bonn(info.format),
        width: info.width,
        height: info.height,
        channels: info.channels.clone(),
        lights: info.lights.clone(),
        views: info.views.clone(),
        header: Some(info),
    })
}

/// Reads a whole BTF in any form this crate reads: a Bonn file (BDI, DFMF or FMF, told by
/// its signature), an exr-dir folder holding a full light × view product, or a UBO2003 /
/// ATRIUM zip of images (told by its zip signature; 8-bit JPEGs read as v/255, linear).
///
/// `options.crop`, `options.lights`, `options.views` and `options.limits` apply to every
/// form (an exr-dir or an archive then opens only the selected images); `components` and
/// `raw` to the Bonn files only. Errors name the file.
///
/// ```no_run
/// let btf = btf_io::read_any(
///     std::path::Path::new("wool.btf"),
///     &btf_io::ReadOptions::default(),
///     &btf_io::NoProgress,
/// )?;
/// # Ok::<(), btf_io::Error>(())
/// ```
pub fn read_any(path: &Path, options: &ReadOptions, progress: &dyn Progress) -> Result<Btf> {
    let (lights, views) = (options.lights.as_deref(), options.views.as_deref());
    if path.is_dir() {
        return crate::manifest::read_exr_dir_selected(
            path,
            lights,
            views,
            options.crop,
            &options.limits,
        );
    }
    if is_zip(path) {
        let ubo = Ubo2003Options { crop: options.crop, limits: options.limits, srgb: false };
        return crate::ubo2003::read_ubo2003_selected(path, &ubo, lights, views, progress);
    }
    crate::read_with(path, options, progress)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Crop, Format, Limits, NoProgress, Sampling, WriteOptions};

    fn sample_btf() -> Btf {
        let lights = Sampling::regular_hemisphere(1, 4);
        let views = Sampling::regular_hemisphere(1, 3);
        let mut btf =
            Btf::zeros(5, 4, Btf::rgb_names(), lights, views, &Limits::default()).unwrap();
        for (i, v) in btf.data_mut().iter_mut().enumerate() {
            *v = 0.3 + (i as f32 * 0.37).sin() * 0.2;
        }
        btf
    }

    /// Each form is read by its own reader: the result equals that reader's, crop applied.
    #[test]
    fn each_form_goes_to_its_reader_with_the_crop() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let crop = Crop { x: 1, y: 2, width: 3, height: 2 };
        let cropped = ReadOptions { crop: Some(crop), ..ReadOptions::default() };

        let bdi = dir.path().join("m.bdi");
        crate::write(&bdi, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
        let whole = crate::read_with(&bdi, &ReadOptions::default(), &NoProgress).unwrap();
        assert_eq!(read_any(&bdi, &ReadOptions::default(), &NoProgress).unwrap(), whole);
        assert_eq!(read_any(&bdi, &cropped, &NoProgress).unwrap(), whole.crop(1, 2, 3, 2).unwrap());

        let exr = dir.path().join("exr");
        crate::write_exr_dir(&exr, &btf, None).unwrap();
        assert_eq!(
            read_any(&exr, &ReadOptions::default(), &NoProgress).unwrap().data(),
            btf.data()
        );
        assert_eq!(
            read_any(&exr, &cropped, &NoProgress).unwrap().data(),
            btf.crop(1, 2, 3, 2).unwrap().data()
        );
    }

    /// A selection of pairs with a crop reads, from a BDI and from an exr-dir alike, the
    /// full read's textures at those pairs in the selection's order; the exr-dir opens only
    /// the selected images (an unselected one may be missing).
    #[test]
    fn a_selection_reads_the_selected_textures_in_every_form() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let bdi = dir.path().join("m.bdi");
        crate::write(&bdi, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
        let exr = dir.path().join("exr");
        let manifest = crate::write_exr_dir(&exr, &btf, None).unwrap();
        let (lights, views) = (vec![3, 0, 3], vec![2, 1]);
        let options = ReadOptions {
            crop: Some(Crop { x: 1, y: 0, width: 3, height: 3 }),
            lights: Some(lights.clone()),
            views: Some(views.clone()),
            ..ReadOptions::default()
        };
        let full_bdi = read_any(&bdi, &ReadOptions::default(), &NoProgress).unwrap();
        let full_exr = read_any(&exr, &ReadOptions::default(), &NoProgress).unwrap();
        // Light 1 is not selected: its images need not exist.
        for e in manifest.entries.iter().filter(|e| e.light_index == Some(1)) {
            std::fs::remove_file(exr.join(&e.file)).unwrap();
        }
        for (path, full) in [(&bdi, full_bdi), (&exr, full_exr)] {
            let part = read_any(path, &options, &NoProgress).unwrap();
            let full = full.crop(1, 0, 3, 3).unwrap();
            assert_eq!((part.lights().len(), part.views().len()), (3, 2));
            for (j, &v) in views.iter().enumerate() {
                assert_eq!(part.views().direction(j), full.views().direction(v));
                for (i, &l) in lights.iter().enumerate() {
                    assert_eq!(part.lights().direction(i), full.lights().direction(l));
                    for c in 0..3 {
                        assert_eq!(part.texture(c, i, j), full.texture(c, l, v), "{path:?}");
                    }
                }
            }
        }
        let err = read_any(&exr, &ReadOptions::default(), &NoProgress).unwrap_err().to_string();
        assert!(err.contains("missing"), "{err}");
    }

    /// `inspect_any` tells every form's size, channels and samplings as `read_any` reads them.
    #[test]
    fn inspect_any_agrees_with_read_any() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let bdi = dir.path().join("m.bdi");
        crate::write(&bdi, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
        let exr = dir.path().join("exr");
        crate::write_exr_dir(&exr, &btf, None).unwrap();
        for (path, form) in [(&bdi, Form::Bonn(Format::Bdi)), (&exr, Form::ExrDir)] {
            let summary = inspect_any(path).unwrap();
            let read = read_any(path, &ReadOptions::default(), &NoProgress).unwrap();
            assert_eq!(summary.form, form);
            assert_eq!((summary.width, summary.height), (read.width(), read.height()));
            assert_eq!(summary.channels, read.channel_names());
            assert!(summary.lights.same_directions(read.lights(), 1e-12));
            assert!(summary.views.same_directions(read.views(), 1e-12));
            assert_eq!(summary.header.is_some(), form == Form::Bonn(Format::Bdi));
        }
        assert_eq!(Form::ExrDir.to_string(), "exr-dir");
        assert_eq!(Form::Ubo2003(Ubo2003Kind::Hdr).name(), "ubo2003-hdr");
    }

    /// A missing file is the Bonn reader's error, naming the file.
    #[test]
    fn a_missing_file_is_named() {
        let path = std::path::Path::new("no/such/material.btf");
        let err = read_any(path, &ReadOptions::default(), &NoProgress).unwrap_err();
        assert!(err.to_string().contains("no/such/material.btf"), "{err}");
    }
}
