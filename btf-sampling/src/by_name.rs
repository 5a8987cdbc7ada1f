//! Choosing a strategy by name, as command lines and experiments do.

use crate::alg1::{Alg1, Alg1Method};
use crate::greedy::Greedy;
use crate::pmap::ParabolicMap;
use crate::product::Product;
use crate::random::RandomSampling;
use crate::{Error, MeasurementStrategy, Result, StrategyParams};

/// The names [`strategy_by_name`] knows (`pmapN` for any grid `N`; `pmap7` listed).
pub const STRATEGY_NAMES: [&str; 6] =
    ["alg1", "alg1-naive", "pmap7", "product", "greedy", "random"];

/// A strategy by name: `alg1` (fast Algorithm 1), `alg1-naive` (SVD every step), `pmapN`
/// (`N×N` parabolic grid, `pmap7` the paper's), `product` (dome-aware light × camera
/// subsets), `greedy` (greedy growth + refinement), `random`.
///
/// # Errors
/// [`Error::InvalidParameter`] for an unknown name or a grid size outside `1..=64`.
pub fn strategy_by_name(
    name: &str,
    params: &StrategyParams,
) -> Result<Box<dyn MeasurementStrategy>> {
    Ok(match name {
        "alg1" => Box::new(Alg1::new(Alg1Method::Fast, params)),
        "alg1-naive" => Box::new(Alg1::new(Alg1Method::Naive, params)),
        "product" => Box::new(Product::new(params)),
        "greedy" => Box::new(Greedy::new(params)),
        "random" => Box::new(RandomSampling),
        _ => {
            let grid = name.strip_prefix("pmap").and_then(|g| g.parse::<usize>().ok());
            match grid {
                Some(g) if (1..=64).contains(&g) => Box::new(ParabolicMap::new(g)),
                _ => {
                    return Err(Error::invalid_parameter(
                        "strategy",
                        format!(
                            "unknown strategy {name:?}; known: {} (pmapN for any grid N in 1..=64)",
                            STRATEGY_NAMES.join(", ")
                        ),
                    ));
                }
            }
        }
    })
}
