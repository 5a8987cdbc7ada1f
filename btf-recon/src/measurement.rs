//! Sparse measurements: the measured values of a material at a sample set's pairs, either
//! simulated from a fully measured BTF or matched from a lab's images by direction.

use std::path::PathBuf;

use btf_io::{Btf, Direction, Sampling};
use ndarray::{Array2, ArrayView2, ShapeBuilder};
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

/// One measured image: a texture of `W×H` texels at a (light, view) direction pair,
/// planar channels (`data[c·W·H + y·W + x]`).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredImage {
    /// File name or label, for error messages.
    pub name: PathBuf,
    /// Light direction.
    pub light: Direction,
    /// View direction.
    pub view: Direction,
    /// Channel values, planar.
    pub data: Vec<f32>,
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

    /// A measurement from a lab's images: each image's light and view direction is
    /// matched to the nearest direction of `lights` and `views` (the model's samplings);
    /// farther than `tolerance_deg` is an error naming the image, as is a second image at
    /// an already matched pair. Pairs are in image order.
    ///
    /// # Errors
    /// [`Error::UnmatchedDirection`], [`Error::AmbiguousImages`], [`Error::Mismatch`] for
    /// images of different sizes.
    pub fn from_images(
        lights: Sampling,
        views: Sampling,
        width: usize,
        height: usize,
        channels: Vec<String>,
        images: &[MeasuredImage],
        tolerance_deg: f64,
    ) -> Result<Self> {
        let pairs = match_directions(&lights, &views, images, tolerance_deg)?;
        let (m, ns, nc) = (width * height, images.len(), channels.len());
        for img in images {
            if img.data.len() != nc * m {
                return Err(Error::Mismatch(format!(
                    "{}: holds {} values, a {width}×{height} image of {nc} channels needs {}",
                    img.name.display(),
                    img.data.len(),
                    nc * m
                )));
            }
        }
        let mut data = vec![0.0f32; nc * m * ns];
        data.par_chunks_mut(ns).enumerate().for_each(|(ct, dst)| {
            let (c, t) = (ct / m, ct % m);
            for (d, img) in dst.iter_mut().zip(images) {
                *d = img.data[c * m + t];
            }
        });
        Self::from_data(width, height, lights, views, pairs, channels, data)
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
/// `tolerance_deg`; returns the (light, view) index pairs in image order.
///
/// # Errors
/// [`Error::UnmatchedDirection`] naming the image, [`Error::AmbiguousImages`] when two
/// images land on one pair, [`Error::InvalidParameter`] for a bad tolerance.
pub fn match_directions(
    lights: &Sampling,
    views: &Sampling,
    images: &[MeasuredImage],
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
        let l = nearest(lights, &img.light, &img.name, "light", tolerance_deg)?;
        let v = nearest(views, &img.view, &img.name, "view", tolerance_deg)?;
        if let Some(first) = owner[v * nl + l].replace(k) {
            return Err(Error::AmbiguousImages {
                first: images[first].name.clone(),
                second: img.name.clone(),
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
    fn images_match_by_direction_or_name_the_culprit() {
        let s = Sampling::regular_hemisphere(2, 6);
        let (w, h) = (2, 2);
        let tilt = |d: Direction, deg: f64| {
            let [t, p] = d.degrees();
            Direction::from_degrees(t + deg, p)
        };
        let img = |name: &str, l: usize, v: usize, off: f64| MeasuredImage {
            name: name.into(),
            light: tilt(s.direction(l), off),
            view: s.direction(v),
            data: (0..3 * w * h).map(|i| (l * 100 + v * 10 + i) as f32).collect(),
        };
        let images = vec![img("a.exr", 2, 1, 0.5), img("b.exr", 0, 3, -0.3)];
        let meas =
            Measurement::from_images(s.clone(), s.clone(), w, h, Btf::rgb_names(), &images, 2.0)
                .unwrap();
        assert_eq!(meas.pairs(), &[(2, 1), (0, 3)]);
        // Channel 1, texel 3 of image b: planar index 1·4 + 3.
        assert_eq!(meas.channel(1)[[1, 3]], images[1].data[7]);

        let far = vec![img("far.exr", 2, 1, 3.0)];
        let err = Measurement::from_images(s.clone(), s.clone(), w, h, Btf::rgb_names(), &far, 2.0)
            .unwrap_err();
        assert!(matches!(&err, Error::UnmatchedDirection { which: "light", .. }));
        assert!(err.to_string().contains("far.exr"), "{err}");
        let twice = vec![img("a.exr", 2, 1, 0.0), img("c.exr", 2, 1, 0.4)];
        let err = Measurement::from_images(s.clone(), s, w, h, Btf::rgb_names(), &twice, 2.0)
            .unwrap_err();
        assert!(err.to_string().contains("a.exr") && err.to_string().contains("c.exr"), "{err}");
    }
}
