//! Sparse measurements: the measured values of a material at a sample set's pairs, either
//! simulated from a fully measured BTF or matched from a lab's images by direction.

mod exr_dir;

use btf_core::{Btf, Pair, Sampling};
use ndarray::{Array2, ArrayView2, ShapeBuilder};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::measured::pair_set;
use crate::{Error, Result};

pub use exr_dir::{DEFAULT_DIRECTION_TOLERANCE_DEG, match_directions};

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
            Err(Error::invalid_parameter(
                "measurement",
                format!(
                    "noise needs finite shot ≥ 0 and read ≥ 0, got shot {} read {}",
                    self.shot, self.read
                ),
            ))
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
        pair_set(&pairs, lights.len(), views.len(), "measurement")?;
        let want = channels.len() * width * height * pairs.len();
        if data.len() != want || channels.is_empty() || width == 0 || height == 0 {
            return Err(Error::mismatch(
                "Measurement::new: values",
                format!(
                    "{want}, at least one ({width}×{height} texels, {} channels, {} pairs)",
                    channels.len(),
                    pairs.len()
                ),
                data.len(),
            ));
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
        let rows = pair_set(pairs, nl, nv, "sample set")?.rows();
        if let Some(noise) = noise {
            noise.check()?;
        }
        let (ns, m, n, nc) = (pairs.len(), full.texels(), full.pairs(), full.channel_count());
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

    /// Adds sensor [`Noise`] to the values, exactly as [`Measurement::simulate`] with that
    /// noise would have: for a measurement gathered in parts (say, one view at a time from
    /// a file too large to read whole) and built with [`Measurement::from_data`].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad noise.
    pub fn add_noise(&mut self, noise: &Noise) -> Result<()> {
        noise.check()?;
        let (nc, m, ns) = (self.channels.len(), self.texels(), self.pairs.len());
        apply_noise(&mut self.data, nc, m, ns, noise);
        Ok(())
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
        btf_color::ModelChannel::are_names(&self.channels)
    }

    /// Linear RGB → colour model 11, per measured value (the transform is per value, so
    /// measuring then encoding equals encoding then measuring).
    ///
    /// # Errors
    /// [`Error::Mismatch`] unless there are three non-model-11 channels.
    pub fn encode_model11(&mut self) -> Result<()> {
        if self.channels.len() != 3 || self.is_model11() {
            return Err(Error::mismatch(
                "encode_model11: channels",
                "three linear RGB channels",
                format!("{:?}", self.channels),
            ));
        }
        let plane = self.texels() * self.pairs.len();
        let (r, rest) = self.data.split_at_mut(plane);
        let (g, b) = rest.split_at_mut(plane);
        btf_color::encode_model11_planar(r, g, b);
        self.channels = btf_color::ModelChannel::names();
        Ok(())
    }

    /// The same values in the order of `pairs` (a sample set); extra measured pairs are
    /// dropped.
    ///
    /// # Errors
    /// [`Error::MissingPair`] for a pair that was not measured, bad pairs as
    /// [`Measurement::from_data`].
    pub fn reordered(&self, pairs: &[(usize, usize)]) -> Result<Measurement> {
        let wanted = pair_set(pairs, self.lights.len(), self.views.len(), "sample set")?;
        let nl = self.lights.len();
        let mut index = vec![usize::MAX; nl * self.views.len()];
        for (i, &p) in self.pairs.iter().enumerate() {
            index[Pair::from(p).row(nl)] = i;
        }
        let map: Vec<usize> = wanted
            .pairs()
            .iter()
            .map(|p| match index[p.row(nl)] {
                usize::MAX => Err(Error::MissingPair { light: p.light, view: p.view }),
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
mod tests;
