//! The in-memory BTF.

use ndarray::{Array2, ArrayView2, ArrayViewMut2, ShapeBuilder};
use serde::{Deserialize, Serialize};

use crate::{Error, Result, Sampling};

/// Memory limits checked against every allocation whose size comes from a header or an
/// argument, before it is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest single buffer, in bytes. Default: 8 GiB (a 128×128 crop at 151×151
    /// directions, 4.5 GB of f32 RGB, fits; a full 512×512 UBO2014 material, 72 GB, does
    /// not), or less when the machine has less ([`Limits::machine_bytes`]).
    pub max_bytes: u64,
}

/// The fixed part of the default limit.
const DEFAULT_MAX_BYTES: u64 = 8 << 30;

impl Default for Limits {
    fn default() -> Self {
        Limits { max_bytes: DEFAULT_MAX_BYTES.min(Self::machine_bytes()) }
    }
}

impl Limits {
    /// No limit beyond what the address space allows (for trusted, computed sizes).
    pub fn unlimited() -> Self {
        Limits { max_bytes: u64::MAX }
    }

    /// What this machine can give one buffer now: the smaller of the available memory
    /// (`MemAvailable` of `/proc/meminfo`) and the address space left under the soft
    /// `RLIMIT_AS` (`/proc/self/limits` minus `VmSize` of `/proc/self/status`);
    /// `u64::MAX` where these cannot be read (not Linux).
    pub fn machine_bytes() -> u64 {
        let kib = |text: &str, key: &str| -> Option<u64> {
            let line = text.lines().find(|l| l.starts_with(key))?;
            line[key.len()..].split_whitespace().next()?.parse::<u64>().ok().map(|k| k * 1024)
        };
        let available = std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|t| kib(&t, "MemAvailable:"))
            .unwrap_or(u64::MAX);
        let address_space = std::fs::read_to_string("/proc/self/limits")
            .ok()
            .and_then(|t| {
                let line = t.lines().find(|l| l.starts_with("Max address space"))?;
                line["Max address space".len()..].split_whitespace().next()?.parse::<u64>().ok()
            })
            .map_or(u64::MAX, |limit| {
                let used = std::fs::read_to_string("/proc/self/status")
                    .ok()
                    .and_then(|t| kib(&t, "VmSize:"))
                    .unwrap_or(0);
                limit.saturating_sub(used)
            });
        available.min(address_space)
    }

    /// Checks `count` elements of `elem_bytes` each against the limit; the product is
    /// computed without overflow. Returns the element count as `usize`.
    pub fn check(&self, context: &str, count: u128, elem_bytes: u128) -> Result<usize> {
        let needed = count.saturating_mul(elem_bytes);
        let too_large = || Error::TooLarge {
            context: context.to_string(),
            needed: needed.min(u64::MAX as u128) as u64,
            limit: self.max_bytes,
        };
        if needed > self.max_bytes as u128 {
            return Err(too_large());
        }
        usize::try_from(count).map_err(|_| too_large())
    }

    /// An empty vector with room for `count` elements, checked against the limit and
    /// reserved fallibly, so that an allocation the system refuses is an
    /// [`Error::TooLarge`] rather than an abort.
    pub fn try_with_capacity<T>(&self, context: &str, count: u128) -> Result<Vec<T>> {
        let n = self.check(context, count, std::mem::size_of::<T>().max(1) as u128)?;
        let mut v = Vec::new();
        v.try_reserve_exact(n).map_err(|_| Error::TooLarge {
            context: format!("{context} (the system refused the allocation)"),
            needed: (n as u64).saturating_mul(std::mem::size_of::<T>() as u64),
            limit: self.max_bytes,
        })?;
        Ok(v)
    }

    /// `count` copies of `value`, as [`Limits::try_with_capacity`].
    pub fn try_filled<T: Clone>(&self, context: &str, count: u128, value: T) -> Result<Vec<T>> {
        let mut v = self.try_with_capacity(context, count)?;
        v.resize(v.capacity().min(count as usize), value);
        Ok(v)
    }
}

/// What the Bonn meta-data block carries (docs/formats.md §2.1); metadata only, nothing applies it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metadata {
    /// Measurement setup (≤ 79 bytes are written).
    pub measurement_setup: String,
    /// Image sensor.
    pub image_sensor: String,
    /// Light source.
    pub light_source: String,
    /// Texture resolution in pixels per millimetre.
    pub ppmm: f32,
    /// RGB scale factor per channel.
    pub rgb_scale: [f32; 3],
    /// Whether the stored values include the factor `cos θ_l` (docs/formats.md §6.4).
    pub cosine: bool,
    /// The measurement XML string.
    pub xml: String,
}

impl Default for Metadata {
    fn default() -> Self {
        Metadata {
            measurement_setup: String::new(),
            image_sensor: String::new(),
            light_source: String::new(),
            ppmm: 1.0,
            rgb_scale: [1.0; 3],
            cosine: false,
            xml: String::new(),
        }
    }
}

/// A bidirectional texture function of one material: per channel the matrix
/// `B ∈ R^{n×m}`, `n = views·lights` direction pairs (row `v·nL + l`), `m = W·H` texels
/// (column `y·W + x`), column-major so that one texel's ABRDF is contiguous.
///
/// Texel `(x, y)`: `x` is the column, `y` the stored row, row 0 at the top (as btflib).
#[derive(Debug, Clone, PartialEq)]
pub struct Btf {
    width: usize,
    height: usize,
    channels: Vec<String>,
    lights: Sampling,
    views: Sampling,
    /// `[channel][texel][pair]`.
    data: Vec<f32>,
    /// Bonn meta-data carried along from and to files.
    pub metadata: Metadata,
}

impl Btf {
    /// A BTF of zeros, after checking its size against `limits`.
    pub fn zeros(
        width: usize,
        height: usize,
        channels: Vec<String>,
        lights: Sampling,
        views: Sampling,
        limits: &Limits,
    ) -> Result<Self> {
        let len =
            Self::checked_len(width, height, channels.len(), lights.len(), views.len(), limits)?;
        let data = limits.try_filled(
            &format!(
                "a {width}×{height} BTF with {} channels at {}×{} directions",
                channels.len(),
                lights.len(),
                views.len()
            ),
            len as u128,
            0.0f32,
        )?;
        Ok(Btf { width, height, channels, lights, views, data, metadata: Metadata::default() })
    }

    /// A BTF from data already laid out as `[channel][texel][pair]`.
    pub fn from_data(
        width: usize,
        height: usize,
        channels: Vec<String>,
        lights: Sampling,
        views: Sampling,
        data: Vec<f32>,
    ) -> Result<Self> {
        let len = Self::checked_len(
            width,
            height,
            channels.len(),
            lights.len(),
            views.len(),
            &Limits::unlimited(),
        )?;
        if data.len() != len {
            return Err(Error::invalid_parameter(
                "BTF shape",
                format!(
                    "BTF data hold {} values, {}×{} texels × {} channels × {}×{} directions need {len}",
                    data.len(),
                    width,
                    height,
                    channels.len(),
                    lights.len(),
                    views.len()
                ),
            ));
        }
        Ok(Btf { width, height, channels, lights, views, data, metadata: Metadata::default() })
    }

    /// Element count of a BTF of these dimensions, checked against `limits` (4-byte values).
    pub fn checked_len(
        width: usize,
        height: usize,
        channels: usize,
        lights: usize,
        views: usize,
        limits: &Limits,
    ) -> Result<usize> {
        if width == 0 || height == 0 || channels == 0 || lights == 0 || views == 0 {
            return Err(Error::invalid_parameter(
                "BTF shape",
                format!(
                    "a BTF needs at least one texel, channel and direction (got {width}×{height} texels, {channels} channels, {lights}×{views} directions)"
                ),
            ));
        }
        let count =
            width as u128 * height as u128 * channels as u128 * lights as u128 * views as u128;
        limits.check(
            &format!(
                "a {width}×{height} BTF with {channels} channels at {lights}×{views} directions"
            ),
            count,
            4,
        )
    }

    /// The standard channel names `R`, `G`, `B`.
    pub fn rgb_names() -> Vec<String> {
        vec!["R".into(), "G".into(), "B".into()]
    }

    /// Texels per row (W).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows (H).
    pub fn height(&self) -> usize {
        self.height
    }

    /// `W·H`.
    pub fn texels(&self) -> usize {
        self.width * self.height
    }

    /// Number of (light, view) pairs `n = lights·views`.
    pub fn pairs(&self) -> usize {
        self.lights.len() * self.views.len()
    }

    /// Channel names (`R`,`G`,`B`, or `log_y`,`u_over_y`,`v_over_y` after colour model 11).
    pub fn channel_names(&self) -> &[String] {
        &self.channels
    }

    /// Number of channels.
    pub fn channel_count(&self) -> usize {
        self.channels.len()
    }

    /// Renames the channels (same count), e.g. after a colour transform applied in place.
    ///
    /// # Panics
    /// If the count differs.
    #[track_caller]
    pub fn set_channel_names(&mut self, names: Vec<String>) {
        assert_eq!(names.len(), self.channels.len(), "channel count must not change");
        self.channels = names;
    }

    /// The light sampling.
    pub fn lights(&self) -> &Sampling {
        &self.lights
    }

    /// The view sampling.
    pub fn views(&self) -> &Sampling {
        &self.views
    }

    /// Row index of a (light, view) pair: `v·nL + l`.
    #[inline]
    pub fn pair_index(&self, light: usize, view: usize) -> usize {
        crate::Pair::new(light, view).row(self.lights.len())
    }

    #[inline]
    fn abrdf_offset(&self, channel: usize, x: usize, y: usize) -> usize {
        assert!(
            channel < self.channels.len() && x < self.width && y < self.height,
            "texel out of range"
        );
        (channel * self.texels() + y * self.width + x) * self.pairs()
    }

    /// One texel's ABRDF in one channel: `n` values, index `v·nL + l`.
    ///
    /// # Panics
    /// If the channel or texel is out of range.
    #[track_caller]
    pub fn abrdf(&self, channel: usize, x: usize, y: usize) -> &[f32] {
        let o = self.abrdf_offset(channel, x, y);
        &self.data[o..o + self.pairs()]
    }

    /// Mutable ABRDF (see [`Btf::abrdf`]).
    #[track_caller]
    pub fn abrdf_mut(&mut self, channel: usize, x: usize, y: usize) -> &mut [f32] {
        let o = self.abrdf_offset(channel, x, y);
        let n = self.pairs();
        &mut self.data[o..o + n]
    }

    /// One value.
    #[track_caller]
    pub fn value(&self, channel: usize, x: usize, y: usize, light: usize, view: usize) -> f32 {
        self.abrdf(channel, x, y)[self.pair_index(light, view)]
    }

    /// A channel as the matrix `B` of method.md §1: `n×m`, column-major (a view, no copy).
    ///
    /// # Panics
    /// If the channel is out of range.
    #[track_caller]
    pub fn channel_matrix(&self, channel: usize) -> ArrayView2<'_, f32> {
        let (n, m) = (self.pairs(), self.texels());
        let slice = &self.data[channel * n * m..(channel + 1) * n * m];
        ArrayView2::from_shape((n, m).f(), slice).expect("layout matches shape")
    }

    /// Mutable channel matrix (see [`Btf::channel_matrix`]).
    #[track_caller]
    pub fn channel_matrix_mut(&mut self, channel: usize) -> ArrayViewMut2<'_, f32> {
        let (n, m) = (self.pairs(), self.texels());
        let slice = &mut self.data[channel * n * m..(channel + 1) * n * m];
        ArrayViewMut2::from_shape((n, m).f(), slice).expect("layout matches shape")
    }

    /// The texture of one channel at a (light, view) pair, as an `H×W` image (row 0 on top).
    #[track_caller]
    pub fn texture(&self, channel: usize, light: usize, view: usize) -> Array2<f32> {
        assert!(
            light < self.lights.len() && view < self.views.len(),
            "direction index out of range"
        );
        let r = self.pair_index(light, view);
        let m = self.channel_matrix(channel);
        Array2::from_shape_fn((self.height, self.width), |(y, x)| m[[r, y * self.width + x]])
    }

    /// All values, `[channel][texel][pair]`.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// All values, mutable.
    pub fn data_mut(&mut self) -> &mut [f32] {
        &mut self.data
    }

    /// A `w×h` crop starting at texel `(x, y)`; the samplings are kept.
    pub fn crop(&self, x: usize, y: usize, w: usize, h: usize) -> Result<Btf> {
        if w == 0
            || h == 0
            || x.checked_add(w).is_none_or(|e| e > self.width)
            || y.checked_add(h).is_none_or(|e| e > self.height)
        {
            return Err(Error::invalid_parameter(
                "crop",
                format!(
                    "crop {x},{y},{w},{h} lies outside the {}×{} texture",
                    self.width, self.height
                ),
            ));
        }
        let n = self.pairs();
        let mut data = Vec::with_capacity(self.channels.len() * w * h * n);
        for c in 0..self.channels.len() {
            for yy in y..y + h {
                for xx in x..x + w {
                    data.extend_from_slice(self.abrdf(c, xx, yy));
                }
            }
        }
        let mut out = Btf::from_data(
            w,
            h,
            self.channels.clone(),
            self.lights.clone(),
            self.views.clone(),
            data,
        )?;
        out.metadata = self.metadata.clone();
        Ok(out)
    }

    /// Whether the channels are the three of colour model 11 (`log_y`, `u_over_y`, `v_over_y`).
    pub fn is_model11(&self) -> bool {
        btf_color::ModelChannel::are_names(&self.channels)
    }

    /// Converts linear RGB to colour model 11 in place (method.md §2) and renames the
    /// channels `log_y`, `u_over_y`, `v_over_y`.
    pub fn encode_model11(&mut self) -> Result<()> {
        if self.channels.len() != 3 || self.is_model11() {
            return Err(Error::invalid_parameter(
                "colour model",
                format!(
                    "colour model 11 needs three linear RGB channels, this BTF has {:?}",
                    self.channels
                ),
            ));
        }
        let plane = self.texels() * self.pairs();
        let (r, rest) = self.data.split_at_mut(plane);
        let (g, b) = rest.split_at_mut(plane);
        btf_color::encode_model11_planar(r, g, b);
        self.channels = btf_color::ModelChannel::names();
        Ok(())
    }

    /// Converts colour model 11 back to linear RGB in place with the exact inverse.
    pub fn decode_model11(&mut self) -> Result<()> {
        if !self.is_model11() {
            return Err(Error::invalid_parameter(
                "colour model",
                format!("this BTF's channels {:?} are not colour model 11", self.channels),
            ));
        }
        let plane = self.texels() * self.pairs();
        let (a, rest) = self.data.split_at_mut(plane);
        let (b, c) = rest.split_at_mut(plane);
        btf_color::decode_model11_planar(a, b, c);
        self.channels = Self::rgb_names();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Btf {
        let s = Sampling::regular_hemisphere(2, 6);
        let mut btf = Btf::zeros(5, 3, Btf::rgb_names(), s.clone(), s, &Limits::default()).unwrap();
        let n = btf.pairs();
        for (i, v) in btf.data_mut().iter_mut().enumerate() {
            *v = 0.01 + (i % 97) as f32 * 0.01 + (i / n) as f32 * 1e-3;
        }
        btf
    }

    #[test]
    fn layout_matches_method_section_1() {
        let btf = ramp();
        let (nl, n) = (btf.lights().len(), btf.pairs());
        let m = btf.channel_matrix(1);
        // Entry (v·nL + l, y·W + x) of channel c lives at ((c·m + y·W + x)·n + v·nL + l).
        let (x, y, l, v) = (3, 2, 4, 5);
        let flat = (btf.texels() + y * 5 + x) * n + v * nl + l;
        assert_eq!(m[[v * nl + l, y * 5 + x]], btf.data()[flat]);
        assert_eq!(btf.value(1, x, y, l, v), btf.data()[flat]);
        assert_eq!(btf.texture(1, l, v)[[y, x]], btf.data()[flat]);
    }

    #[test]
    fn crop_keeps_values_and_rejects_outside() {
        let btf = ramp();
        let c = btf.crop(1, 1, 3, 2).unwrap();
        assert_eq!(c.abrdf(2, 0, 0), btf.abrdf(2, 1, 1));
        assert_eq!(c.abrdf(0, 2, 1), btf.abrdf(0, 3, 2));
        assert!(btf.crop(3, 0, 3, 1).is_err());
        assert!(btf.crop(usize::MAX, 0, 2, 1).is_err());
    }

    #[test]
    fn limits_refuse_before_allocating() {
        let dome = Sampling::ubo_dome151();
        let err = Btf::zeros(512, 512, Btf::rgb_names(), dome.clone(), dome, &Limits::default())
            .unwrap_err();
        assert!(
            matches!(err, Error::TooLarge { needed, .. } if needed == 512 * 512 * 3 * 151 * 151 * 4)
        );
    }

    #[test]
    fn model11_round_trip_in_place() {
        let mut btf = ramp();
        let orig = btf.clone();
        btf.encode_model11().unwrap();
        assert!(btf.is_model11());
        assert!(btf.encode_model11().is_err(), "encoding twice is refused");
        btf.decode_model11().unwrap();
        for (a, b) in btf.data().iter().zip(orig.data()) {
            // Values ≤ 1: the colour crate's bound is a few ulps of 1.
            assert!((a - b).abs() < 2e-6, "{a} vs {b}");
        }
    }
}
