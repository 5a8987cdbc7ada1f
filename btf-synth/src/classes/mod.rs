//! The nine material classes and their families of members.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::maps::MaterialMaps;
use crate::noise::{hash_str, mix64};
use crate::{Error, Result};

mod carpet;
mod cloth;
mod gravel;
mod leather;
mod metal;
mod stone;
mod tile;
mod wallpaper;
mod wood;

/// A material class of the paper; each is a family of 12 procedural members.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Class {
    /// Dense tall tufts or loops.
    Carpet,
    /// Woven threads.
    Cloth,
    /// Loose stones.
    Gravel,
    /// Grained hide under a glossy coat.
    Leather,
    /// Brushed, hammered or tread-plate metal.
    Metal,
    /// Natural rock surfaces.
    Stone,
    /// Glazed tiles in grout.
    WallTile,
    /// Printed, embossed paper.
    Wallpaper,
    /// Boards with grain.
    Wood,
}

impl Class {
    /// All classes in id order.
    pub const ALL: [Class; 9] = [
        Class::Carpet,
        Class::Cloth,
        Class::Gravel,
        Class::Leather,
        Class::Metal,
        Class::Stone,
        Class::WallTile,
        Class::Wallpaper,
        Class::Wood,
    ];

    /// The id used on the command line and in material names.
    pub fn id(self) -> &'static str {
        match self {
            Class::Carpet => "carpet",
            Class::Cloth => "cloth",
            Class::Gravel => "gravel",
            Class::Leather => "leather",
            Class::Metal => "metal",
            Class::Stone => "stone",
            Class::WallTile => "wall-tile",
            Class::Wallpaper => "wallpaper",
            Class::Wood => "wood",
        }
    }

    /// The class of an id (as printed by [`Class::id`]; `walltile` and `wall_tile` too).
    pub fn from_id(id: &str) -> Result<Class> {
        let norm = id.trim().to_ascii_lowercase().replace('_', "-");
        let norm = if norm == "walltile" { "wall-tile".to_string() } else { norm };
        Class::ALL.into_iter().find(|c| c.id() == norm).ok_or_else(|| Error::UnknownClass {
            given: id.to_string(),
            known: Class::ALL.map(|c| c.id()).join(" "),
        })
    }

    /// One line on the family.
    pub fn description(self) -> &'static str {
        match self {
            Class::Carpet => {
                "cut, shag and loop pile: tufts 4-9 texels tall, deep shadows, saturated colours, grazing sheen; grass-photo members"
            }
            Class::Cloth => {
                "plain, twill, satin and basket weaves: thread-scale relief, anisotropic highlights along twisted threads"
            }
            Class::Gravel => {
                "rounded and angular stones 3-6 texels high with dark gaps, per-stone albedo, strong cast shadows; gravel-photo members"
            }
            Class::Leather => {
                "cellular grain with wrinkle grooves and creases under a glossy coat over dark diffuse"
            }
            Class::Metal => {
                "brushed, hammered and tread-plate steel, aluminium, copper, gold, brass: strong coloured anisotropic specular"
            }
            Class::Stone => {
                "granite, sandstone, slate, basalt, marble, limestone: fractal relief, mineral speckles, faint gloss; photo members"
            }
            Class::WallTile => {
                "glossy tiles with a slight tilt each, matte grout grooves 1.5-3 texels deep; brick-photo members"
            }
            Class::Wallpaper => {
                "damask, stripes, florals and geometric prints with embossed relief, matte to satin or metallic ink"
            }
            Class::Wood => {
                "boards with growth rings, pores and seams: clear-coat specular over grain-aligned anisotropy"
            }
        }
    }
}

impl std::fmt::Display for Class {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

impl std::str::FromStr for Class {
    type Err = Error;
    fn from_str(s: &str) -> Result<Class> {
        Class::from_id(s)
    }
}

/// One material of the database: class, member index (1..=12, 12 held out), crop size in
/// texels and database seed (0 = the default database).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MaterialSpec {
    /// The class.
    pub class: Class,
    /// Member index, 1..=12.
    pub index: usize,
    /// Crop size (square, texels).
    pub size: usize,
    /// Database seed.
    pub seed: u64,
}

impl MaterialSpec {
    /// A member of the default database (seed 0).
    pub fn new(class: Class, index: usize, size: usize) -> Self {
        MaterialSpec { class, index, size, seed: 0 }
    }

    /// The same material from another database seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The Bonn-style name, `gravel03`.
    pub fn name(&self) -> String {
        format!("{}{:02}", self.class.id(), self.index)
    }

    /// Parses `gravel03` (or `wall-tile12`) into class and index.
    pub fn parse_name(name: &str, size: usize) -> Result<Self> {
        let split = name.find(|c: char| c.is_ascii_digit()).ok_or_else(|| {
            Error::invalid_parameter("material", format!("{name:?} has no member number"))
        })?;
        let class = Class::from_id(&name[..split])?;
        let index = name[split..].parse().map_err(|_| {
            Error::invalid_parameter("material", format!("{name:?}: bad member number"))
        })?;
        let spec = MaterialSpec::new(class, index, size);
        spec.validate()?;
        Ok(spec)
    }

    /// Checks index and size.
    pub fn validate(&self) -> Result<()> {
        if !(1..=12).contains(&self.index) {
            return Err(Error::invalid_parameter(
                "material",
                format!("member index must be 1 to 12, got {}", self.index),
            ));
        }
        if self.size == 0 || self.size > 4096 {
            return Err(Error::invalid_parameter(
                "material",
                format!("crop size must be 1 to 4096 texels, got {}", self.size),
            ));
        }
        Ok(())
    }

    /// The seed all of this material's randomness derives from (class, index, seed).
    pub fn material_seed(&self) -> u64 {
        mix64(
            hash_str(self.seed, self.class.id())
                ^ (self.index as u64).wrapping_mul(0x2545_F491_4F6C_DD1D),
        )
    }
}

/// Tile period (texels) of the periodic material from which a crop of `size` texels is
/// taken: 128 for crops up to 128 (so a 32×32 crop is the corner of the 128×128 one), the
/// next power of two above.
pub fn tile_period(size: usize) -> usize {
    size.next_power_of_two().max(128)
}

/// The maps of a material at `res` grid points per texel, heights centred on the
/// reference plane.
pub fn material_maps(spec: &MaterialSpec, res: usize) -> Result<MaterialMaps> {
    spec.validate()?;
    if res == 0 {
        return Err(Error::invalid_parameter("material", "need at least one grid point per texel"));
    }
    let seed = spec.material_seed();
    let mut m = Member {
        period: tile_period(spec.size) as f32,
        p: tile_period(spec.size),
        res,
        seed,
        index: spec.index,
        rng: ChaCha8Rng::seed_from_u64(seed),
    };
    let mut maps = match spec.class {
        Class::Carpet => carpet::build(&mut m)?,
        Class::Cloth => cloth::build(&mut m)?,
        Class::Gravel => gravel::build(&mut m)?,
        Class::Leather => leather::build(&mut m)?,
        Class::Metal => metal::build(&mut m)?,
        Class::Stone => stone::build(&mut m)?,
        Class::WallTile => tile::build(&mut m)?,
        Class::Wallpaper => wallpaper::build(&mut m)?,
        Class::Wood => wood::build(&mut m)?,
    };
    maps.height.center();
    maps.validate()?;
    Ok(maps)
}

/// The per-member context a family builds from.
pub(crate) struct Member {
    /// Tile period in texels (float and integer).
    pub period: f32,
    pub p: usize,
    /// Grid points per texel.
    pub res: usize,
    /// Hash seed for per-feature randomness.
    pub seed: u64,
    /// Member index 1..=12.
    pub index: usize,
    /// Sequential generator for member-level parameters.
    pub rng: ChaCha8Rng,
}

impl Member {
    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.rng.random::<f32>()
    }

    /// A random element.
    pub fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.rng.random_range(0..xs.len())]
    }

    /// Uniform integer in `0..n` (0 if `n` is 0).
    pub fn rng_index(&mut self, n: usize) -> usize {
        self.rng.random_range(0..n.max(1))
    }

    /// A coin flip with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.rng.random::<f32>() < p
    }

    /// Integer number of cells of about `feature` texels that fit the tile, at least
    /// `min`, rounded to a multiple of `multiple`.
    pub fn cells(&self, feature: f32, multiple: usize, min: usize) -> usize {
        let n = (self.period / feature / multiple as f32).round().max(1.0) as usize * multiple;
        n.max(min)
    }

    /// [`Member::cells`] of a feature size drawn uniformly from `[a, b)`.
    pub fn rcells(&mut self, a: f32, b: f32, multiple: usize, min: usize) -> usize {
        let f = self.range(a, b);
        self.cells(f, multiple, min)
    }

    /// A sub-seed.
    pub fn sub(&self, k: u64) -> u64 {
        mix64(self.seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15))
    }

    /// Builds the maps from a per-point function.
    pub fn maps(
        &self,
        f: impl Fn(f32, f32) -> (f32, crate::Surface) + Sync,
    ) -> Result<MaterialMaps> {
        MaterialMaps::from_fn(self.p, self.p, self.res, f)
    }
}

/// sRGB 8-bit to linear.
pub(crate) fn srgb(r: u8, g: u8, b: u8) -> [f32; 3] {
    let l = |v: u8| {
        let c = v as f32 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    [l(r), l(g), l(b)]
}

/// Display value (as in the photos) to linear.
pub(crate) fn to_linear(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// Multiplies a colour by a brightness factor and shifts its hue a little toward `other`.
pub(crate) fn vary(c: [f32; 3], bright: f32, other: [f32; 3], t: f32) -> [f32; 3] {
    let m = crate::noise::lerp3(c, other, t);
    [
        (m[0] * bright).clamp(0.0, 0.95),
        (m[1] * bright).clamp(0.0, 0.95),
        (m[2] * bright).clamp(0.0, 0.95),
    ]
}
