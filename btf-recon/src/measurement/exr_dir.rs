//! Measurements as a lab's images: matched to the model's samplings by direction, read
//! from and written to an exr-dir (linear EXR images and their `manifest.json`).

use std::path::Path;

use btf_core::{Direction, Limits, Sampling};
use btf_io::{
    EXR_DIR_FORMAT, EXR_DIR_VERSION, ExrDirOptions, ExrOptions, Manifest, ManifestEntry,
    MeasuredImage, MeasuredSet, PlanarImage, WriterInfo,
};
use ndarray::Array3;
use rayon::prelude::*;

use super::Measurement;
use crate::{Error, Result};

/// Default tolerance for matching an image's directions to the model's sampling: 2°.
/// The Bonn dome's neighbouring directions are ≥ 7.5° apart, so a 2° cone never reaches
/// the wrong direction, while calibrated lab directions are off by well under 1°.
pub const DEFAULT_DIRECTION_TOLERANCE_DEG: f64 = 2.0;

impl Measurement {
    /// A measurement from a lab's images (an exr-dir read by [`btf_io::read_exr_dir`]):
    /// each image's light and view direction is matched to the nearest direction of
    /// `lights` and `views` (the model's samplings); farther than `tolerance_deg` is an
    /// error naming the image, as is a second image at an already matched pair. Pairs are
    /// in manifest order; the manifest's own indices are not trusted (they may refer to
    /// another sampling).
    ///
    /// # Errors
    /// [`Error::UnmatchedDirection`], [`Error::AmbiguousImages`], [`Error::Mismatch`] for
    /// an empty set.
    pub fn from_measured_set(
        set: &MeasuredSet,
        lights: Sampling,
        views: Sampling,
        tolerance_deg: f64,
    ) -> Result<Self> {
        let dir = set.source.parent().map(Path::to_path_buf).unwrap_or_default();
        let pairs = match_directions(&lights, &views, &set.entries, &dir, tolerance_deg)?;
        let (w, h, nc, ns) = (set.width, set.height, set.channels.len(), set.entries.len());
        let m = w * h;
        for e in &set.entries {
            if e.image.dim() != (nc, h, w) {
                let (c, ih, iw) = e.image.dim();
                return Err(Error::mismatch(
                    "exr-dir image (the manifest's shape)",
                    format!("{nc} channels of {w}×{h}"),
                    format!("{c} channels of {iw}×{ih} in {}", dir.join(&e.file).display()),
                ));
            }
        }
        let mut data = vec![0.0f32; nc * m * ns];
        data.par_chunks_mut(ns.max(1)).enumerate().for_each(|(ct, dst)| {
            let (c, t) = (ct / m, ct % m);
            for (d, e) in dst.iter_mut().zip(&set.entries) {
                *d = e.image[[c, t / w, t % w]];
            }
        });
        Self::from_data(w, h, lights, views, pairs, set.channels.clone(), data)
    }

    /// Reads a lab's exr-dir (images + `manifest.json`) and matches it to the model's
    /// samplings (see [`Measurement::from_measured_set`]).
    ///
    /// # Errors
    /// [`Error::Io`] for unreadable or invalid files, else as
    /// [`Measurement::from_measured_set`].
    pub fn read_exr_dir(
        dir: &Path,
        lights: Sampling,
        views: Sampling,
        tolerance_deg: f64,
        limits: &Limits,
    ) -> Result<Self> {
        let set = btf_io::read_exr_dir(dir, limits)?;
        Self::from_measured_set(&set, lights, views, tolerance_deg)
    }

    /// Writes the measured textures as an exr-dir: one linear EXR per measured pair
    /// (`l{light}_v{view}.exr`) and `manifest.json` with each image's directions and
    /// indices; `options.parameters` are recorded in the manifest (e.g. the noise).
    /// Built beside `dir` and renamed into place when complete ([`btf_io::build_exr_dir`]),
    /// which also refuses a `dir` holding files this tool did not write.
    ///
    /// # Errors
    /// [`Error::Mismatch`] for a colour-model-11 measurement (images are linear);
    /// [`Error::Io`] if writing fails or `dir` is refused.
    pub fn write_exr_dir(&self, dir: &Path, options: &ExrDirOptions) -> Result<Manifest> {
        if self.is_model11() {
            return Err(Error::mismatch(
                "write_exr_dir: channels (decode colour model 11 first)",
                "linear images",
                format!("colour model 11 {:?}", self.channels),
            ));
        }
        btf_io::build_exr_dir(dir, |dir| self.write_exr_images(dir, options))
    }

    fn write_exr_images(&self, dir: &Path, options: &ExrDirOptions) -> Result<Manifest> {
        let (nc, ns, w, h) = (self.channels.len(), self.pairs.len(), self.width, self.height);
        let digits = |n: usize| n.saturating_sub(1).to_string().len().max(3);
        let (dl, dv) = (digits(self.lights.len()), digits(self.views.len()));
        let mut entries = Vec::with_capacity(ns);
        for (i, &(l, v)) in self.pairs.iter().enumerate() {
            let file = format!("l{l:0dl$}_v{v:0dv$}.exr");
            let data = Array3::from_shape_fn((nc, h, w), |(c, y, x)| {
                self.channel_slice(c)[(y * w + x) * ns + i]
            });
            let image = PlanarImage { channels: self.channels.clone(), data };
            let (ld, vd) = (self.lights.direction(l).degrees(), self.views.direction(v).degrees());
            let comment = format!(
                "light {l} (theta {:.4}, phi {:.4} deg), view {v} (theta {:.4}, phi {:.4} deg)",
                ld[0], ld[1], vd[0], vd[1]
            );
            let exr = ExrOptions { pixel: options.pixel, comment: Some(comment) };
            btf_io::write_exr_image(&dir.join(&file), &image, &exr)?;
            entries.push(ManifestEntry {
                file,
                light: ld,
                view: vd,
                light_index: Some(l),
                view_index: Some(v),
            });
        }
        let mut parameters = options.parameters.clone();
        parameters.insert("pairs".into(), ns.into());
        parameters.insert("lights".into(), self.lights.len().into());
        parameters.insert("views".into(), self.views.len().into());
        let manifest = Manifest {
            format: EXR_DIR_FORMAT.into(),
            format_version: EXR_DIR_VERSION,
            width: w,
            height: h,
            channels: self.channels.clone(),
            light_sampling: Some(self.lights.name().to_string()),
            view_sampling: Some(self.views.name().to_string()),
            writer: Some(WriterInfo {
                tool: options.tool.clone(),
                version: options.version.clone(),
                parameters,
            }),
            entries,
        };
        Ok(manifest)
    }
}

/// Matches each image's directions to the nearest sampling directions within
/// `tolerance_deg`; returns the (light, view) index pairs in image order. Images are
/// named `dir/file` in errors.
///
/// # Errors
/// [`Error::UnmatchedDirection`] naming the image, [`Error::AmbiguousImages`] when two
/// images land on one pair, [`Error::InvalidParameter`] for a bad tolerance.
pub fn match_directions(
    lights: &Sampling,
    views: &Sampling,
    images: &[MeasuredImage],
    dir: &Path,
    tolerance_deg: f64,
) -> Result<Vec<(usize, usize)>> {
    if !(tolerance_deg.is_finite() && tolerance_deg >= 0.0) {
        return Err(Error::invalid_parameter(
            "measurement",
            format!("direction tolerance must be ≥ 0°, got {tolerance_deg}"),
        ));
    }
    let nl = lights.len();
    let mut owner: Vec<Option<usize>> = vec![None; nl * views.len()];
    let mut pairs = Vec::with_capacity(images.len());
    for (k, img) in images.iter().enumerate() {
        let name = dir.join(&img.file);
        let l = nearest(lights, &img.light, &name, "light", tolerance_deg)?;
        let v = nearest(views, &img.view, &name, "view", tolerance_deg)?;
        if let Some(first) = owner[v * nl + l].replace(k) {
            return Err(Error::AmbiguousImages {
                first: dir.join(&images[first].file),
                second: name,
                light: l,
                view: v,
            });
        }
        pairs.push((l, v));
    }
    Ok(pairs)
}

fn nearest(
    s: &Sampling,
    d: &Direction,
    name: &std::path::Path,
    which: &'static str,
    tol: f64,
) -> Result<usize> {
    let (i, angle) = s.nearest(d).ok_or_else(|| {
        Error::invalid_parameter("sampling", format!("the model's {which} sampling is empty"))
    })?;
    let angle_deg = angle.to_degrees();
    if angle_deg > tol {
        let [theta_deg, phi_deg] = d.degrees();
        return Err(Error::UnmatchedDirection {
            image: name.to_path_buf(),
            which,
            theta_deg,
            phi_deg,
            nearest: i,
            angle_deg,
            tolerance_deg: tol,
        });
    }
    Ok(i)
}
