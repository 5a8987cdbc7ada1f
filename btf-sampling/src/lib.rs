//! Measurement strategies (method.md §5): which direction pairs of a model's sampling to
//! measure, given a linear model and a budget.
//!
//! Every strategy implements the object-safe [`MeasurementStrategy`] trait and returns a
//! [`SampleSet`] of distinct `(light, view)` pairs with its cost for a device (pairs,
//! distinct lights = shots of a camera dome, distinct cameras) and its condition number
//! `κ(MU)` (ABTF: `κ((I_{p²}⊗M)U)`). [`strategy_by_name`] picks one at run time.
//!
//! Key design decision: the fast Algorithm 1 ([`alg1`]) never takes an SVD inside the
//! loop. It keeps the eigendecomposition of the Gram matrix `G = (MU)ᵀ(MU)` (f64); a swap
//! is a rank-`2p²` update `Λ + W D Wᵀ` in that eigenbasis, whose extreme eigenvalues it
//! finds by Rayleigh quotient iteration, each result certified by the Haynsworth inertia
//! count (with a safeguarded Newton/bisection search on the count as the fallback), so no
//! eigenvalue can be missed and it takes the same
//! accept/reject decisions as the naive reference that recomputes the singular values of
//! `MU` every step.
//!
//! ```
//! use btf_sampling::{Budget, strategy_by_name, StrategyParams};
//! # use btf_model::{ChannelModel, ModelKind};
//! # use btf_core::{Sampling, NoProgress};
//! # use ndarray::{Array1, Array2, ShapeBuilder};
//! let dome = Sampling::regular_hemisphere(2, 6);
//! let n = dome.len() * dome.len();
//! // A basis with orthonormal columns: 8 unit vectors e_i.
//! let mut u = Array2::<f32>::zeros((n, 8).f());
//! for j in 0..8 { u[[3 * j, j]] = 1.0; }
//! # let model = ChannelModel::new(ModelKind::Abrdf, btf_color::ModelChannel::LogY,
//! #     dome.clone(), dome, u, Array1::ones(8)).unwrap();
//! let pmap = strategy_by_name("pmap7", &StrategyParams::default()).unwrap();
//! let set = pmap.select(&model, &Budget::pairs(0), 1, &NoProgress).unwrap();
//! assert_eq!(set.cost().lights, set.cost().cameras);
//! ```

pub mod alg1;
mod by_name;
mod error;
mod fast;
pub mod greedy;
mod kappa;
pub mod pmap;
pub mod product;
pub mod random;
mod rows;
mod set;
mod strategy;

pub use by_name::{STRATEGY_NAMES, strategy_by_name};
pub use error::{Error, Result};
pub use rows::{PairRows, kappa_of_gram};
pub use set::{
    Cost, DIRECTION_TOLERANCE_DEG, ModelIdentity, PairDirections, SampleSet, SampleSetFile,
};
pub use strategy::{Budget, MeasurementStrategy, StrategyParams};
