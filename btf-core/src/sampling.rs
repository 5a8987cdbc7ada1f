//! Angular samplings: the ordered list of light (or view) directions of a measurement.

use serde::{Deserialize, Serialize};

use crate::Direction;

/// An ordered set of directions; a light index or view index is a position in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sampling {
    name: String,
    directions: Vec<Direction>,
}

/// Rings of the Bonn dome 1 (docs/formats.md §10): inclination (deg), count, azimuth offset (deg).
const DOME151_RINGS: [(f64, usize, f64); 10] = [
    (0.0, 1, 0.0),
    (11.0, 6, 15.0),
    (23.5, 12, 0.0),
    (30.0, 12, 15.0),
    (37.5, 12, 0.0),
    (45.0, 18, 0.0),
    (52.5, 18, 7.5),
    (60.0, 24, 0.0),
    (67.5, 24, 7.5),
    (75.0, 24, 0.0),
];

/// Rings of the UBO2003 81-direction set (docs/formats.md §9, from the literature).
const UBO81_RINGS: [(f64, usize, f64); 6] = [
    (0.0, 1, 0.0),
    (15.0, 6, 0.0),
    (30.0, 12, 0.0),
    (45.0, 18, 0.0),
    (60.0, 20, 0.0),
    (75.0, 24, 0.0),
];

impl Sampling {
    /// A sampling from explicit directions.
    pub fn new(name: impl Into<String>, directions: Vec<Direction>) -> Self {
        Sampling { name: name.into(), directions }
    }

    fn from_rings(name: &str, rings: &[(f64, usize, f64)]) -> Self {
        let mut directions = Vec::new();
        for &(theta, count, offset) in rings {
            for k in 0..count {
                let mut phi = offset + 360.0 * k as f64 / count as f64;
                if phi >= 180.0 {
                    phi -= 360.0;
                }
                directions.push(Direction::from_degrees(theta, phi));
            }
        }
        Sampling::new(name, directions)
    }

    /// The 151 directions of the Bonn dome 1 (UBO2014), in the order of docs/formats.md §10.
    pub fn ubo_dome151() -> Self {
        Self::from_rings("dome151", &DOME151_RINGS)
    }

    /// The 81 directions of UBO2003 (θ ∈ {0,15,…,75}°, {1,6,12,18,20,24} azimuths).
    pub fn ubo2003_81() -> Self {
        Self::from_rings("ubo81", &UBO81_RINGS)
    }

    /// A small regular hemisphere for tests: the pole and `rings` rings at inclinations
    /// `75°·r/rings`, ring `r` holding about `outer·sinθ_r / sin 75°` directions (at least 3),
    /// so the directions are roughly evenly spread. `outer` is the outermost ring's count.
    pub fn regular_hemisphere(rings: usize, outer: usize) -> Self {
        let max_theta = 75f64.to_radians();
        let mut spec = vec![(0.0, 1, 0.0)];
        for r in 1..=rings {
            let theta = max_theta * r as f64 / rings as f64;
            let count = ((outer as f64 * theta.sin() / max_theta.sin()).round() as usize).max(3);
            spec.push((
                theta.to_degrees(),
                count,
                if r % 2 == 1 { 0.0 } else { 180.0 / count as f64 },
            ));
        }
        Self::from_rings(&format!("hemi{rings}x{outer}"), &spec)
    }

    /// A sampling chosen by name: `dome151`, `ubo81`, or `hemiRxO` (see
    /// [`Sampling::regular_hemisphere`]), e.g. `hemi3x8`.
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "dome151" => Some(Self::ubo_dome151()),
            "ubo81" => Some(Self::ubo2003_81()),
            _ => {
                let rest = name.strip_prefix("hemi")?;
                let (r, o) = rest.split_once('x')?;
                let (r, o) = (r.parse().ok()?, o.parse().ok()?);
                (1..=32).contains(&r).then_some(())?;
                (3..=360).contains(&o).then(|| Self::regular_hemisphere(r, o))
            }
        }
    }

    /// The sampling's name (`dome151`, `ubo81`, `hemi3x8`, or the file it came from).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The directions in index order.
    pub fn directions(&self) -> &[Direction] {
        &self.directions
    }

    /// Number of directions.
    pub fn len(&self) -> usize {
        self.directions.len()
    }

    /// Whether there are no directions.
    pub fn is_empty(&self) -> bool {
        self.directions.is_empty()
    }

    /// Direction at an index.
    ///
    /// # Panics
    /// If the index is out of range.
    #[track_caller]
    pub fn direction(&self, index: usize) -> Direction {
        self.directions[index]
    }

    /// The index of the direction closest to `d` and the angle to it in radians.
    /// `None` for an empty sampling.
    pub fn nearest(&self, d: &Direction) -> Option<(usize, f64)> {
        let (i, best) =
            self.directions.iter().enumerate().max_by(|a, b| a.1.dot(d).total_cmp(&b.1.dot(d)))?;
        Some((i, best.angle_to(d)))
    }

    /// Whether two samplings hold the same directions in the same order (to `tol` radians).
    pub fn same_directions(&self, other: &Sampling, tol: f64) -> bool {
        self.len() == other.len()
            && self.directions.iter().zip(&other.directions).all(|(a, b)| a.angle_to(b) <= tol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dome_matches_spec_table() {
        let dome = Sampling::ubo_dome151();
        assert_eq!(dome.len(), 151);
        // Ring starts of docs/formats.md §10.
        for (first, theta) in [(0, 0.0), (1, 11.0), (7, 23.5), (19, 30.0), (43, 45.0), (127, 75.0)]
        {
            assert!((dome.direction(first).degrees()[0] - theta).abs() < 1e-9);
        }
        // Ring 1 azimuths 15, 75, 135, −165, −105, −45.
        let phis: Vec<f64> = (1..7).map(|i| dome.direction(i).degrees()[1].round()).collect();
        assert_eq!(phis, vec![15.0, 75.0, 135.0, -165.0, -105.0, -45.0]);
        assert_eq!(Sampling::ubo2003_81().len(), 81);
    }

    #[test]
    fn nearest_finds_each_direction_itself() {
        let dome = Sampling::ubo_dome151();
        for (i, d) in dome.directions().iter().enumerate() {
            let (j, angle) = dome.nearest(d).unwrap();
            assert_eq!(i, j);
            assert!(angle < 1e-7);
        }
        let hemi = Sampling::by_name("hemi3x8").unwrap();
        assert_eq!(hemi.directions()[0], Direction::NORMAL);
        assert!(Sampling::by_name("hemi0x8").is_none() && Sampling::by_name("nope").is_none());
    }
}
