//! The database as a stream: materials of a class generated one at a time on demand.

use btf_core::{Btf, MaterialSource, NoProgress, Sampling};

use crate::{Class, MaterialSpec, SynthOptions, generate};

/// Materials of one class, generated on demand through [`btf_core::MaterialSource`], so that
/// fitting code never needs the database on disk.
///
/// ```
/// use btf_core::{MaterialSource, Sampling};
/// use btf_synth::{Class, ClassSource};
/// let hemi = Sampling::by_name("hemi1x4").unwrap();
/// let train = ClassSource::training(Class::Cloth, 4, hemi.clone(), hemi);
/// assert_eq!(train.len(), 11);
/// assert_eq!(train.name(0), "cloth01");
/// assert_eq!(train.load(10).unwrap().width(), 4);
/// ```
#[derive(Debug, Clone)]
pub struct ClassSource {
    /// The class.
    pub class: Class,
    /// Member indices (1..=12) in the order the source yields them.
    pub indices: Vec<usize>,
    /// Crop size in texels.
    pub size: usize,
    /// Light sampling.
    pub lights: Sampling,
    /// View sampling.
    pub views: Sampling,
    /// Database seed (0 is the default database).
    pub seed: u64,
    /// Rendering options.
    pub options: SynthOptions,
}

impl ClassSource {
    /// A source of the given members with default options and seed 0.
    pub fn new(
        class: Class,
        indices: Vec<usize>,
        size: usize,
        lights: Sampling,
        views: Sampling,
    ) -> Self {
        ClassSource {
            class,
            indices,
            size,
            lights,
            views,
            seed: 0,
            options: SynthOptions::default(),
        }
    }

    /// The training members `01`–`11`.
    pub fn training(class: Class, size: usize, lights: Sampling, views: Sampling) -> Self {
        Self::new(class, (1..=11).collect(), size, lights, views)
    }

    /// The held-out member `12` alone.
    pub fn held_out(class: Class, size: usize, lights: Sampling, views: Sampling) -> Self {
        Self::new(class, vec![12], size, lights, views)
    }

    /// The same source with another seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The specification of position `i`.
    ///
    /// # Panics
    /// If `i` is out of range.
    #[track_caller]
    pub fn spec(&self, i: usize) -> MaterialSpec {
        MaterialSpec { class: self.class, index: self.indices[i], size: self.size, seed: self.seed }
    }
}

impl MaterialSource for ClassSource {
    fn len(&self) -> usize {
        self.indices.len()
    }

    fn name(&self, index: usize) -> String {
        self.spec(index).name()
    }

    /// Class, member, size, seed, both samplings (name, count and a hash of the
    /// directions), the rendering options and the generator's version.
    fn fingerprint(&self, index: usize) -> btf_core::Result<serde_json::Value> {
        let spec = self.spec(index);
        let sampling = |s: &Sampling| {
            let text = serde_json::to_string(s).expect("plain data serialise");
            serde_json::json!({
                "name": s.name(),
                "directions": s.len(),
                "hash": format!("{:016x}", crate::noise::hash_str(0, &text)),
            })
        };
        Ok(serde_json::json!({
            "generator": concat!("btf-synth ", env!("CARGO_PKG_VERSION")),
            "class": spec.class.id(),
            "index": spec.index,
            "size": spec.size,
            "seed": spec.seed,
            "lights": sampling(&self.lights),
            "views": sampling(&self.views),
            "options": format!("{:?}", self.options),
        }))
    }

    fn load(&self, index: usize) -> btf_core::Result<Btf> {
        let spec = self.spec(index);
        log::info!("generating {}", spec.name());
        generate(&spec, &self.lights, &self.views, &self.options, &NoProgress).map_err(
            |e| match e {
                crate::Error::Io(e) => e,
                other => btf_core::Error::invalid_parameter(
                    "material selection",
                    format!("{}: {other}", spec.name()),
                ),
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Everything a generated material depends on is in its fingerprint.
    #[test]
    fn fingerprints_follow_what_the_material_depends_on() {
        let hemi = Sampling::by_name("hemi1x4").unwrap();
        let base = ClassSource::training(Class::Gravel, 8, hemi.clone(), hemi.clone());
        let fp = |s: &ClassSource, i: usize| s.fingerprint(i).unwrap();
        assert_eq!(fp(&base, 2), fp(&base.clone(), 2));
        let mut options = base.options;
        options.shadows = !options.shadows;
        let other_dome = Sampling::by_name("hemi2x6").unwrap();
        for changed in [
            ClassSource::training(Class::Gravel, 9, hemi.clone(), hemi.clone()),
            base.clone().with_seed(1),
            ClassSource::training(Class::Cloth, 8, hemi.clone(), hemi.clone()),
            ClassSource::training(Class::Gravel, 8, other_dome.clone(), hemi.clone()),
            ClassSource::training(Class::Gravel, 8, hemi.clone(), other_dome),
            ClassSource { options, ..base.clone() },
        ] {
            assert_ne!(fp(&base, 2), fp(&changed, 2), "{changed:?}");
        }
        assert_ne!(fp(&base, 2), fp(&base, 3));
        assert_eq!(fp(&base, 2)["generator"], concat!("btf-synth ", env!("CARGO_PKG_VERSION")));
    }
}
