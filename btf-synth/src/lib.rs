//! The built-in procedural material database: BTFs that are hard in the way measured
//! materials are hard.
//!
//! A material is a periodic height field with spatially varying reflectance
//! ([`MaterialMaps`]), rendered as a camera dome measures it ([`render_btf`]): every texel and
//! view traces its camera ray into the relief (parallax and masking), every light is tested
//! against a horizon map (cast shadows with a small penumbra), the local shading is Lambert
//! plus an anisotropic GGX lobe (optionally a clear coat and a fibre sheen), concave points
//! receive a one-bounce inter-reflection estimate, and each texel averages a few footprint
//! sub-samples. Values are linear RGB, reflected radiance per unit beam irradiance from
//! `ω_i`, so grazing light is dim.
//!
//! Design decision: everything that does not depend on the light is computed once per
//! (texel, view) and everything that does not depend on the view once per (surface point,
//! light), so the innermost loop over lights only evaluates a microfacet lobe. That makes a
//! 32×32 material at 151×151 directions take about a second on two cores, and lets the
//! fitting code generate materials on demand ([`ClassSource`]) instead of storing them.
//!
//! The nine classes of the paper ([`Class`]) are families of 12 members each (`gravel01` …
//! `gravel12`, `12` held out); some members take their relief and albedo from the CC0
//! photographs embedded in the crate. Output is deterministic for a [`MaterialSpec`] and
//! sampling on any thread count.
//!
//! ```
//! use btf_core::{NoProgress, Sampling};
//! use btf_synth::{generate, Class, MaterialSpec, SynthOptions};
//! let hemi = Sampling::by_name("hemi1x4").unwrap();
//! let spec = MaterialSpec::new(Class::Gravel, 12, 4);
//! let btf = generate(&spec, &hemi, &hemi, &SynthOptions::default(), &NoProgress).unwrap();
//! assert_eq!((btf.width(), btf.pairs()), (4, hemi.len() * hemi.len()));
//! assert!(btf.data().iter().all(|v| v.is_finite() && *v >= 0.0));
//! ```

mod classes;
mod error;
mod maps;
pub mod noise;
pub mod photo;
mod render;
pub mod sheet;
mod source;

pub use classes::{Class, MaterialSpec, material_maps, tile_period};
pub use error::{Error, Result};
pub use maps::{AlbedoStats, HeightField, HeightStats, MaterialMaps, Surface};
pub use render::{SensorNoise, SynthOptions, horizon_elevation, render_btf, trace_view_ray};
pub use source::ClassSource;

use btf_core::{Btf, Progress, Sampling};

/// Generates one material of the database at the given samplings.
///
/// The maps are built at `options.subsamples` grid points per texel
/// ([`material_maps`]), rendered over the `size × size` crop at the tile's origin, and the
/// sensor noise (if any) is seeded from the material and `noise.seed`.
pub fn generate(
    spec: &MaterialSpec,
    lights: &Sampling,
    views: &Sampling,
    options: &SynthOptions,
    progress: &dyn Progress,
) -> Result<Btf> {
    spec.validate()?;
    if options.subsamples == 0 || options.subsamples > 8 {
        return Err(Error::invalid_parameter(
            "material",
            format!("subsamples must be 1 to 8, got {}", options.subsamples),
        ));
    }
    let maps = material_maps(spec, options.subsamples)?;
    let mut opts = *options;
    if let Some(n) = opts.noise.as_mut() {
        n.seed = noise::mix64(n.seed ^ spec.material_seed());
    }
    let mut btf = render_btf(&maps, spec.size, spec.size, lights, views, &opts, progress)?;
    btf.metadata.measurement_setup = format!(
        "btf-synth {} {} seed {} size {}",
        env!("CARGO_PKG_VERSION"),
        spec.name(),
        spec.seed,
        spec.size
    );
    btf.metadata.image_sensor = "procedural height-field renderer".into();
    btf.metadata.light_source = "point light, values include cos(theta_i)".into();
    btf.metadata.xml = format!(
        "<synth class=\"{}\" index=\"{}\" seed=\"{}\" size=\"{}\" subsamples=\"{}\" shadows=\"{}\" interreflection=\"{}\" noise=\"{}\" lights=\"{}\" views=\"{}\"/>",
        spec.class.id(),
        spec.index,
        spec.seed,
        spec.size,
        options.subsamples,
        options.shadows,
        options.interreflection,
        options.noise.is_some(),
        lights.name(),
        views.name()
    );
    Ok(btf)
}
