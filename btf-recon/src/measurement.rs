//! Sparse measurements: the measured values of a material at a sample set's pairs, either
//! simulated from a fully measured BTF or matched from a lab's images by direction.

use std::path::Path;

use btf_io::{
    Btf, Direction, EXR_DIR_FORMAT, EXR_DIR_VERSION, ExrDirOptions, ExrOptions, Limits, Manifest,
    ManifestEntry, MeasuredImage, MeasuredSet, PlanarImage, Sampling, WriterInfo,
};
use ndarray::{Array2, Array3, ArrayView2, ShapeBuilder};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::{Error, Result};

/// Default tolerance for matching an image's directions to the model's sampling: 2°.
/// The Bonn dome's neighbouring directions are ≥ 7.5° apart, so a 2° cone never reaches
/// the wrong direction, while calibrated lab directions are off by well under 1°.
pub const DEFAULT_DIRECTION_TOLERANCE_DEG: f64 = 2.0;

/// Sensor noise for a simulated measurement (applied per value, independently):
/// `x' = x + sqrt(shot · max(x, 0)) · z₁ + read · z₂` with `z₁, z₂ ~ N(0, 1)`.
///
/// `shot` is the variance per unit of signal (Gaussian approximation of photon noise:
/// `1 / photons` at value 1), `read` the standard deviation of the signal-independent read
/// noise. The stream is seeded per (pair, channel), so the result does not depend on the
/// thread count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Variance per unit signal (≥ 0).
    pub shot: f64,
    /// Standard deviation of the read noise (≥ 0).
    pub read: f64,
    /// Seed.
    pub seed: u64,
}

impl Noise {
    fn check(&self) -> Result<()> {
        if self.shot.is_finite() && self.shot >= 0.0 && self.read.is_finite() && self.read >= 0.0 {
            Ok(())
        } else {
            Err(Error::InvalidParameter(format!(
                "noise needs finite shot ≥ 0 and read ≥ 0, got shot {} read {}",
                self.shot, self.read
            )))
        }
    }
}

/// The measured values of one material at `ns` (light, view) pairs, per channel an
/// `ns × m` matrix (column-major: one texel's measured values contiguous). Pair indices
/// refer to the `lights` and `views` samplings (the model's).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    width: usize,
    height: usize,
    lights: Sampling,
    views: Sampling,
    pairs: Vec<(usize, usize)>,
    channels: Vec<String>,
    /// `[channel][texel][sample]`.
    data: Vec<f32>,
}

impl Measurement {
    /// A measurement from data laid out `[channel][texel y·W + x][sample]`.
    ///
    /// # Errors
    /// [`Error::Mismatch`] for a wrong length, [`Error::PairOutOfRange`],
    /// [`Error::DuplicatePair`].
    pub fn from_data(
        width: usize,
        height: usize,
        lights: Sampling,
        views: Sampling,
        pairs: Vec<(usize, usize)>,
        channels: Vec<String>,
        data: Vec<f32>,
    ) -> Result<Self> {
        check_pairs(&pairs, lights.len(), views.len(), "measurement")?;
        let want = channels.len() * width * height * pairs.len();
        if data.len() != want || channels.is_empty() || width == 0 || height == 0 {
            return Err(Error::Mismatch(format!(
                "a {width}×{height} measurement of {} channels at {} pairs needs {want} values, got {}",
                channels.len(),
                pairs.len(),
                data.len()
            )));
        }
        Ok(Measurement { width, height, lights, views, pairs, channels, data })
    }

    /// Simulates measuring `full` at `pairs` (`M B` per channel), optionally with
    /// [`Noise`]. The channels are those of `full` (linear RGB for a lab simulation).
    ///
    /// # Errors
    /// Bad pairs as [`Measurement::from_data`], [`Error::InvalidParameter`] for bad noise.
    pub fn simulate(full: &Btf, pairs: &[(usize, usize)], noise: Option<&Noise>) -> Result<Self> {
        let (nl, nv) = (full.lights().len(), full.views().len());
        check_pairs(pairs, nl, nv, "sample set")?;
        if let Some(noise) = noise {
            noise.check()?;
        }
        let (ns, m, n, nc) = (pairs.len(), full.texels(), full.pairs(), full.channel_count());
        let rows: Vec<usize> = pairs.iter().map(|&(l, v)| v * nl + l).collect();
        let mut data = vec![0.0f32; nc * m * ns];
        let src = full.data();
        data.par_chunks_mut(ns).enumerate().for_each(|(ct, dst)| {
            let col = &src[ct * n..(ct + 1) * n];
            for (d, &r) in dst.iter_mut().zip(&rows) {
                *d = col[r];
            }
        });
        if let Some(noise) = noise {
            apply_noise(&mut data, nc, m, ns, noise);
        }
        Ok(Measurement {
            width: full.width(),
            height: full.height(),
            lights: full.lights().clone(),
            views: full.views().clone(),
            pairs: pairs.to_vec(),
            channels: full.channel_names().to_vec(),
            data,
        })
    }

    /// Simulates a lab measuring `full` at `pairs`: the values in linear RGB, optionally
    /// with [`Noise`] (which acts on RGB, as a sensor's does). `full` may be linear RGB or
    /// colour model 11; in the latter case only the measured values are decoded, so a
    /// large material is never held twice.
    ///
    /// # Errors
    /// As [`Measurement::simulate`].
    pub fn simulate_rgb(
        full: &Btf,
        pairs: &[(usize, usize)],
        noise: Option<&Noise>,
    ) -> Result<Self> {
        if !full.is_model11() {
            return Self::simulate(full, pairs, noise);
        }
        if let Some(noise) = noise {
            noise.check()?;
        }
        let mut m = Self::simulate(full, pairs, None)?;
        let plane = m.texels() * m.pairs.len();
        let (a, rest) = m.data.split_at_mut(plane);
        let (b, c) = rest.split_at_mut(plane);
        btf_color::decode_model11_planar(a, b, c);
        m.channels = Btf::rgb_names();
        if let Some(noise) = noise {
            let (nc, texels, ns) = (m.channels.len(), m.texels(), m.pairs.len());
            apply_noise(&mut m.data, nc, texels, ns, noise);
        }
        Ok(m)
    }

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
                return Err(Error::Mismatch(format!(
                    "{}: image is {:?}, the manifest says {nc} channels of {w}×{h}",
                    dir.join(&e.file).display(),
                    e.image.dim()
                )));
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
            return Err(Error::Mismatch(
                "an exr-dir holds linear images; decode colour model 11 first".into(),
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

    /// Texels per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// `W·H`.
    pub fn texels(&self) -> usize {
        self.width * self.height
    }

    /// The light sampling the pair indices refer to.
    pub fn lights(&self) -> &Sampling {
        &self.lights
    }

    /// The view sampling the pair indices refer to.
    pub fn views(&self) -> &Sampling {
        &self.views
    }

    /// The measured (light, view) pairs, in storage order.
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Channel names.
    pub fn channel_names(&self) -> &[String] {
        &self.channels
    }

    /// One channel's values, texel-major (`[texel][sample]`).
    ///
    /// # Panics
    /// If the channel is out of range.
    #[track_caller]
    pub fn channel_slice(&self, channel: usize) -> &[f32] {
        let len = self.texels() * self.pairs.len();
        &self.data[channel * len..(channel + 1) * len]
    }

    /// One channel as the `ns × m` matrix `B̃ = M B` (column-major, a view).
    ///
    /// # Panics
    /// If the channel is out of range.
    #[track_caller]
    pub fn channel(&self, channel: usize) -> ArrayView2<'_, f32> {
        ArrayView2::from_shape((self.pairs.len(), self.texels()).f(), self.channel_slice(channel))
            .expect("layout matches shape")
    }

    /// All values, `[channel][texel][sample]`.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// The texture of one channel at the `sample`-th pair, `H×W`.
    ///
    /// # Panics
    /// If the channel or sample is out of range.
    #[track_caller]
    pub fn texture(&self, channel: usize, sample: usize) -> Array2<f32> {
        let ns = self.pairs.len();
        assert!(sample < ns, "sample out of range");
        let ch = self.channel_slice(channel);
        Array2::from_shape_fn((self.height, self.width), |(y, x)| {
            ch[(y * self.width + x) * ns + sample]
        })
    }

    /// Whether the channels are colour model 11.
    pub fn is_model11(&self) -> bool {
        self.channels.len() == 3
            && btf_color::ModelChannel::ALL.iter().zip(&self.channels).all(|(c, n)| c.name() == n)
    }

    /// Linear RGB → colour model 11, per measured value (the transform is per value, so
    /// measuring then encoding equals encoding then measuring).
    ///
    /// # Errors
    /// [`Error::Mismatch`] unless there are three non-model-11 channels.
    pub fn encode_model11(&mut self) -> Result<()> {
        if self.channels.len() != 3 || self.is_model11() {
            return Err(Error::Mismatch(format!(
                "colour model 11 needs three linear RGB channels, the measurement has {:?}",
                self.channels
            )));
        }
        let plane = self.texels() * self.pairs.len();
        let (r, rest) = self.data.split_at_mut(plane);
        let (g, b) = rest.split_at_mut(plane);
        btf_color::encode_model11_planar(r, g, b);
        self.channels = btf_color::ModelChannel::ALL.iter().map(|c| c.name().to_string()).collect();
        Ok(())
    }

    /// The same values in the order of `pairs` (a sample set); extra measured pairs are
    /// dropped.
    ///
    /// # Errors
    /// [`Error::MissingPair`] for a pair that was not measured, bad pairs as
    /// [`Measurement::from_data`].
    pub fn reordered(&self, pairs: &[(usize, usize)]) -> Result<Measurement> {
        check_pairs(pairs, self.lights.len(), self.views.len(), "sample set")?;
        let nl = self.lights.len();
        let mut index = vec![usize::MAX; nl * self.views.len()];
        for (i, &(l, v)) in self.pairs.iter().enumerate() {
            index[v * nl + l] = i;
        }
        let map: Vec<usize> = pairs
            .iter()
            .map(|&(light, view)| match index[view * nl + light] {
                usize::MAX => Err(Error::MissingPair { light, view }),
                i => Ok(i),
            })
            .collect::<Result<_>>()?;
        let ns_old = self.pairs.len();
        let mut data = vec![0.0f32; self.channels.len() * self.texels() * pairs.len()];
        data.par_chunks_mut(pairs.len()).enumerate().for_each(|(ct, dst)| {
            let src = &self.data[ct * ns_old..(ct + 1) * ns_old];
            for (d, &i) in dst.iter_mut().zip(&map) {
                *d = src[i];
            }
        });
        Ok(Measurement { pairs: pairs.to_vec(), data, ..self.clone_header() })
    }

    fn clone_header(&self) -> Measurement {
        Measurement {
            width: self.width,
            height: self.height,
            lights: self.lights.clone(),
            views: self.views.clone(),
            pairs: Vec::new(),
            channels: self.channels.clone(),
            data: Vec::new(),
        }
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
        return Err(Error::InvalidParameter(format!(
            "direction tolerance must be ≥ 0°, got {tolerance_deg}"
        )));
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
    let (i, angle) = s
        .nearest(d)
        .ok_or_else(|| Error::Mismatch(format!("the model's {which} sampling is empty")))?;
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

fn check_pairs(pairs: &[(usize, usize)], nl: usize, nv: usize, what: &'static str) -> Result<()> {
    let mut seen = vec![false; nl * nv];
    for &(light, view) in pairs {
        if light >= nl || view >= nv {
            return Err(Error::PairOutOfRange { light, view, lights: nl, views: nv });
        }
        if std::mem::replace(&mut seen[view * nl + light], true) {
            return Err(Error::DuplicatePair { light, view, what });
        }
    }
    if pairs.is_empty() {
        return Err(Error::InvalidParameter(format!("the {what} is empty")));
    }
    Ok(())
}

/// Adds noise to `[channel][texel][sample]` data; one ChaCha stream per (sample, channel).
fn apply_noise(data: &mut [f32], nc: usize, m: usize, ns: usize, noise: &Noise) {
    let plane = m * ns;
    data.par_chunks_mut(plane).enumerate().for_each(|(c, plane_data)| {
        for i in 0..ns {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(noise.seed);
            rng.set_stream((i * nc + c) as u64);
            for t in 0..m {
                let x = &mut plane_data[t * ns + i];
                let z1: f64 = StandardNormal.sample(&mut rng);
                let z2: f64 = StandardNormal.sample(&mut rng);
                let v = f64::from(*x);
                *x = (v + (noise.shot * v.max(0.0)).sqrt() * z1 + noise.read * z2) as f32;
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Btf {
        let s = Sampling::regular_hemisphere(2, 6);
        let mut btf =
            Btf::zeros(4, 3, Btf::rgb_names(), s.clone(), s, &btf_io::Limits::default()).unwrap();
        for (i, v) in btf.data_mut().iter_mut().enumerate() {
            *v = 0.05 + (i % 101) as f32 * 0.01;
        }
        btf
    }

    #[test]
    fn simulate_picks_rows_and_reorders() {
        let btf = ramp();
        let pairs = vec![(3, 1), (0, 0), (5, 7)];
        let meas = Measurement::simulate(&btf, &pairs, None).unwrap();
        for c in 0..3 {
            for y in 0..3 {
                for x in 0..4 {
                    for (i, &(l, v)) in pairs.iter().enumerate() {
                        assert_eq!(meas.channel(c)[[i, y * 4 + x]], btf.value(c, x, y, l, v));
                        assert_eq!(meas.texture(c, i)[[y, x]], btf.value(c, x, y, l, v));
                    }
                }
            }
        }
        let re = meas.reordered(&[(5, 7), (3, 1)]).unwrap();
        assert_eq!(re.channel(2)[[0, 5]], meas.channel(2)[[2, 5]]);
        assert_eq!(re.channel(2)[[1, 5]], meas.channel(2)[[0, 5]]);
        assert!(matches!(meas.reordered(&[(1, 1)]), Err(Error::MissingPair { light: 1, view: 1 })));
        assert!(matches!(
            Measurement::simulate(&btf, &[(0, 0), (0, 0)], None),
            Err(Error::DuplicatePair { .. })
        ));
        assert!(matches!(
            Measurement::simulate(&btf, &[(99, 0)], None),
            Err(Error::PairOutOfRange { .. })
        ));
    }

    /// Noise statistics: with read noise σ only, the mean residual over N values is
    /// within 5σ/√N of 0 and the variance within 5·√(2/N)·σ² of σ² (Gaussian sample
    /// moments, 5 standard errors). Same seed → same values; another seed → different.
    #[test]
    fn noise_is_seeded_with_the_right_variance() {
        let btf = ramp();
        let pairs: Vec<(usize, usize)> =
            (0..btf.views().len()).flat_map(|v| (0..4).map(move |l| (l, v))).collect();
        let clean = Measurement::simulate(&btf, &pairs, None).unwrap();
        let sigma = 0.01;
        let noise = Noise { shot: 0.0, read: sigma, seed: 7 };
        let a = Measurement::simulate(&btf, &pairs, Some(&noise)).unwrap();
        let b = Measurement::simulate(&btf, &pairs, Some(&noise)).unwrap();
        assert_eq!(a, b);
        let c = Measurement::simulate(&btf, &pairs, Some(&Noise { seed: 8, ..noise })).unwrap();
        assert_ne!(a, c);
        let d: Vec<f64> =
            a.data().iter().zip(clean.data()).map(|(x, y)| f64::from(x - y)).collect();
        let nn = d.len() as f64;
        let mean = d.iter().sum::<f64>() / nn;
        let var = d.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / nn;
        assert!(mean.abs() < 5.0 * sigma / nn.sqrt(), "mean {mean}");
        assert!((var - sigma * sigma).abs() < 5.0 * (2.0 / nn).sqrt() * sigma * sigma, "var {var}");
        // Shot noise: the variance scales with the signal (values ≥ 0.05 here).
        let shot =
            Measurement::simulate(&btf, &pairs, Some(&Noise { shot: 1e-4, read: 0.0, seed: 1 }))
                .unwrap();
        let ratio: f64 = shot
            .data()
            .iter()
            .zip(clean.data())
            .map(|(x, y)| f64::from(x - y).powi(2) / (1e-4 * f64::from(*y)))
            .sum::<f64>()
            / nn;
        assert!((ratio - 1.0).abs() < 5.0 * (2.0 / nn).sqrt(), "normalised shot variance {ratio}");
    }

    #[test]
    fn exr_dir_round_trip_and_direction_matching() {
        let btf = ramp();
        let pairs = vec![(2, 1), (0, 3), (10, 10)];
        let meas = Measurement::simulate(&btf, &pairs, None).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let manifest = meas.write_exr_dir(dir.path(), &ExrDirOptions::default()).unwrap();
        assert_eq!(manifest.entries.len(), 3);
        let (l, v) = (btf.lights().clone(), btf.views().clone());
        let back =
            Measurement::read_exr_dir(dir.path(), l.clone(), v.clone(), 2.0, &Limits::default())
                .unwrap();
        assert_eq!(back, meas, "f32 EXR round trip is exact");

        // Directions off by 0.5° still match; by 3° they name the image.
        let mut set = btf_io::read_exr_dir(dir.path(), &Limits::default()).unwrap();
        let tilt = |d: Direction, deg: f64| {
            let [t, p] = d.degrees();
            Direction::from_degrees(t + deg, p)
        };
        set.entries[1].light = tilt(set.entries[1].light, 0.5);
        let ok = Measurement::from_measured_set(&set, l.clone(), v.clone(), 2.0).unwrap();
        assert_eq!(ok.pairs(), meas.pairs());
        set.entries[1].view = tilt(set.entries[1].view, 3.0);
        let err = Measurement::from_measured_set(&set, l.clone(), v.clone(), 2.0).unwrap_err();
        assert!(matches!(&err, Error::UnmatchedDirection { which: "view", .. }));
        assert!(err.to_string().contains(&set.entries[1].file), "{err}");
        set.entries[1] = set.entries[0].clone();
        set.entries[1].file = "copy.exr".into();
        let err = Measurement::from_measured_set(&set, l, v, 2.0).unwrap_err();
        assert!(
            err.to_string().contains("copy.exr") && err.to_string().contains(&set.entries[0].file),
            "{err}"
        );
    }
}
