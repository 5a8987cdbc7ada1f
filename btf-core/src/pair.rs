//! Direction pairs: one (light, view) pair of a BTF's samplings, its row in the data, and
//! a validated set of them.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// One (light, view) pair: indices into a light and a view sampling. Its row in a BTF's
/// matrix (and in a model's basis) is `view·nL + light`, light fastest, as the Bonn files
/// store it. Serialised as `[light, view]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(from = "(usize, usize)", into = "(usize, usize)")]
pub struct Pair {
    /// Index into the light sampling.
    pub light: usize,
    /// Index into the view sampling.
    pub view: usize,
}

impl Pair {
    /// The pair of light `light` and view `view`.
    pub fn new(light: usize, view: usize) -> Self {
        Pair { light, view }
    }

    /// Its row `view·lights + light` for a light sampling of `lights` directions.
    pub fn row(self, lights: usize) -> usize {
        self.view * lights + self.light
    }

    /// The pair of row `row` for a light sampling of `lights` directions (`lights > 0`).
    pub fn of_row(row: usize, lights: usize) -> Self {
        Pair { light: row % lights, view: row / lights }
    }
}

impl From<(usize, usize)> for Pair {
    fn from((light, view): (usize, usize)) -> Self {
        Pair { light, view }
    }
}

impl From<Pair> for (usize, usize) {
    fn from(p: Pair) -> Self {
        (p.light, p.view)
    }
}

/// The rows of every pair of `lights × views` (indices, repeats allowed) in product
/// order, views outer and lights inner, for a light sampling of `light_count` directions:
/// the order a BTF of those lights and views stores its rows in.
pub fn product_rows(lights: &[usize], views: &[usize], light_count: usize) -> Vec<usize> {
    views
        .iter()
        .flat_map(|&v| lights.iter().map(move |&l| Pair::new(l, v).row(light_count)))
        .collect()
}

/// Distinct pairs of an `lights × views` sampling, in a given order: every index in range,
/// no pair twice.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PairSet {
    pairs: Vec<Pair>,
    lights: usize,
    views: usize,
}

impl PairSet {
    /// Checks `pairs` against a sampling of `lights × views` directions.
    ///
    /// # Errors
    /// [`Error::PairOutOfRange`] or [`Error::DuplicatePair`] for the first pair outside the
    /// sampling or seen before.
    pub fn new(
        pairs: impl IntoIterator<Item = impl Into<Pair>>,
        lights: usize,
        views: usize,
    ) -> Result<Self> {
        let pairs: Vec<Pair> = pairs.into_iter().map(Into::into).collect();
        let mut seen = vec![false; lights * views];
        for (i, p) in pairs.iter().enumerate() {
            let (light, view) = (p.light, p.view);
            if light >= lights || view >= views {
                return Err(Error::PairOutOfRange { index: i, light, view, lights, views });
            }
            if std::mem::replace(&mut seen[p.row(lights)], true) {
                return Err(Error::DuplicatePair { index: i, light, view });
            }
        }
        Ok(PairSet { pairs, lights, views })
    }

    /// The pairs, in the given order.
    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// Their rows `view·nL + light`, in the same order.
    pub fn rows(&self) -> Vec<usize> {
        self.pairs.iter().map(|p| p.row(self.lights)).collect()
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Directions of the light sampling the indices refer to.
    pub fn light_count(&self) -> usize {
        self.lights
    }

    /// Directions of the view sampling the indices refer to.
    pub fn view_count(&self) -> usize {
        self.views
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_light_fastest_and_invert() {
        // A 4-light, 3-view sampling: row = 4·view + light, every row once.
        let mut rows = Vec::new();
        for view in 0..3 {
            for light in 0..4 {
                let p = Pair::new(light, view);
                assert_eq!(Pair::of_row(p.row(4), 4), p);
                rows.push(p.row(4));
            }
        }
        assert_eq!(rows, (0..12).collect::<Vec<_>>());
        assert_eq!(product_rows(&[3, 0], &[2, 2], 4), vec![11, 8, 11, 8]);
    }

    #[test]
    fn a_pair_set_refuses_repeats_and_indices_outside() {
        let set = PairSet::new([(1, 2), (0, 0)], 2, 3).unwrap();
        assert_eq!(set.rows(), vec![5, 0]);
        assert_eq!((set.len(), set.light_count(), set.view_count()), (2, 2, 3));
        let twice = PairSet::new([(1, 2), (0, 0), (1, 2)], 2, 3).unwrap_err();
        assert!(matches!(twice, Error::DuplicatePair { index: 2, light: 1, view: 2 }), "{twice:?}");
        assert!(twice.to_string().contains("pair 2 = [1, 2] appears twice"), "{twice}");
        let outside = PairSet::new([(0, 0), (2, 0)], 2, 3).unwrap_err();
        assert!(
            matches!(
                outside,
                Error::PairOutOfRange { index: 1, light: 2, view: 0, lights: 2, views: 3 }
            ),
            "{outside:?}"
        );
        assert!(outside.to_string().contains("outside the 2×3 light×view sampling"), "{outside}");
    }

    #[test]
    fn a_pair_is_written_as_light_view() {
        let json = serde_json::to_string(&Pair::new(4, 7)).unwrap();
        assert_eq!(json, "[4,7]");
        assert_eq!(serde_json::from_str::<Pair>(&json).unwrap(), Pair::new(4, 7));
    }
}
