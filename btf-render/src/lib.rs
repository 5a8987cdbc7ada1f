//! A small renderer for BTFs: a material on a plane, sphere, cylinder or draped cloth,
//! under a directional or point light, seen by a pinhole camera.
//!
//! Per pixel the local frame of the surface turns light and view into the BTF's frame
//! (`x` = texture column, `y` = row, `z` = normal), and the BTF is interpolated between
//! its sampled directions as the Bonn tools do (docs/formats.md §3): barycentric weights in a
//! Delaunay triangulation of the parabolic disk, extended by a virtual ring below the
//! horizon whose weights are dropped ([`DirectionInterpolator`]). Light and view are
//! interpolated independently. Texels wrap. Output: a linear RGB [`Image`]
//! (btf-io writes it as EXR, or as PNG from [`Image::to_srgb8`]).
//!
//! Design decision: a BTF value is reflected radiance per unit irradiance onto a surface
//! facing the light, `cos θ_l` included (see [`render`]); the renderer multiplies by the
//! irradiance only.
//!
//! ```
//! use btf_core::{Btf, Limits, NoProgress, Sampling};
//! use btf_render::{render, Scene, Shape};
//! let dome = Sampling::regular_hemisphere(3, 8);
//! let mut btf = Btf::zeros(2, 2, Btf::rgb_names(), dome.clone(), dome, &Limits::default()).unwrap();
//! btf.data_mut().fill(0.25);
//! let scene = Scene { shape: Shape::Cylinder, size: [32, 24], ..Scene::default() };
//! let image = render(&btf, &scene, &NoProgress).unwrap();
//! assert_eq!((image.width, image.height, image.rgb.len()), (32, 24, 32 * 24));
//! ```

mod error;
mod image;
mod interp;
mod render;
mod scene;

pub use error::{Error, Result};
pub use image::Image;
pub use interp::{DirectionInterpolator, Weights};
pub use render::{BtfSampler, multiply_cosine, render};
pub use scene::{Camera, Hit, Light, MAX_SAMPLES, MAX_SIZE, Scene, Shape, Vec3};
