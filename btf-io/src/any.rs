//! One entry point for every form a whole BTF travels in, told apart by what the path is.

use std::io::Read;
use std::path::Path;

use crate::{Btf, Progress, ReadOptions, Result, Ubo2003Options};

/// Reads a whole BTF in any form this crate reads: a Bonn file (BDI, DFMF or FMF, told by
/// its signature), an exr-dir folder holding a full light × view product, or a UBO2003 /
/// ATRIUM zip of images (told by its zip signature; 8-bit JPEGs read as v/255, linear).
///
/// `options.crop` and `options.limits` apply to every form; the other options (components,
/// threads) to the Bonn files only. Errors name the file.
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
    if path.is_dir() {
        let btf = crate::read_exr_dir_btf(path, &options.limits)?;
        return match options.crop {
            Some(c) => btf.crop(c.x, c.y, c.width, c.height),
            None => Ok(btf),
        };
    }
    // A file that cannot be opened or is shorter than a zip signature goes to the Bonn
    // reader, whose error names the file and the problem.
    let mut start = [0u8; 4];
    let is_zip = std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut start))
        .is_ok_and(|()| &start == b"PK\x03\x04");
    if is_zip {
        let ubo = Ubo2003Options { crop: options.crop, limits: options.limits, srgb: false };
        return crate::read_ubo2003_with(path, &ubo, progress);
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

    /// A missing file is the Bonn reader's error, naming the file.
    #[test]
    fn a_missing_file_is_named() {
        let path = std::path::Path::new("no/such/material.btf");
        let err = read_any(path, &ReadOptions::default(), &NoProgress).unwrap_err();
        assert!(err.to_string().contains("no/such/material.btf"), "{err}");
    }
}
