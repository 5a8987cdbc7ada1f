//! The parabolic-map grid (`pmapN`, the paper's `pmap7`): a rough stand-in for a
//! kaleidoscope's sampling.
//!
//! The centres of an `N×N` grid of cells over `[−1, 1]²` that lie strictly inside the
//! unit disk (37 for `N = 7`) are mapped to directions by the inverse parabolic map
//! `(x, y) ↦ (2x, 2y, 1 − x² − y²)/(1 + x² + y²)` and snapped to the model's light
//! sampling and, separately, to its view sampling; the sample set is every light × view
//! pair (37 × 37 = 1369 on the 151-direction dome).
//!
//! Uniqueness: snapping is greedy. Centres are taken in order of how close they are to
//! their nearest direction (ties: grid order, row by row from `y = −1`), and each takes
//! the nearest direction that no earlier centre took. So the snapped directions are
//! always distinct, a centre keeps its nearest direction unless a closer centre claimed
//! it first, and a sampling with at least as many directions as centres yields exactly
//! one direction per centre (with fewer, every direction once).

use btf_core::{Direction, Progress, Sampling};
use btf_model::LinearModel;

use crate::{Budget, Error, MeasurementStrategy, PairRows, Result, SampleSet};

/// The `N×N` parabolic-map strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParabolicMap {
    grid: usize,
    /// `pmap{grid}` in ASCII, inline so the strategy stays `Copy`: "pmap" and at most 20
    /// digits.
    name: [u8; 24],
    name_len: u8,
}

impl ParabolicMap {
    /// The strategy for an `grid × grid` parabolic grid (`pmap7`: `grid = 7`).
    pub fn new(grid: usize) -> Self {
        let text = format!("pmap{grid}");
        let mut name = [0u8; 24];
        name[..text.len()].copy_from_slice(text.as_bytes());
        ParabolicMap { grid, name, name_len: text.len() as u8 }
    }

    /// The grid edge `N`.
    pub fn grid(&self) -> usize {
        self.grid
    }

    /// The grid centres inside the unit disk, in grid order (row by row from `y = −1`).
    pub fn centres(&self) -> Vec<[f64; 2]> {
        let n = self.grid as f64;
        let c = |i: usize| -1.0 + (2 * i + 1) as f64 / n;
        let mut out = Vec::new();
        for iy in 0..self.grid {
            for ix in 0..self.grid {
                let (x, y) = (c(ix), c(iy));
                if x * x + y * y < 1.0 {
                    out.push([x, y]);
                }
            }
        }
        out
    }

    /// The centres' directions snapped uniquely to `sampling` (see the module docs), in
    /// ascending index order.
    pub fn snap(&self, sampling: &Sampling) -> Vec<usize> {
        let dirs: Vec<Direction> =
            self.centres().into_iter().map(Direction::from_parabolic).collect();
        let mut order: Vec<(f64, usize)> = dirs
            .iter()
            .enumerate()
            .map(|(i, d)| (sampling.nearest(d).map_or(f64::INFINITY, |(_, a)| a), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut taken = vec![false; sampling.len()];
        let mut chosen = Vec::new();
        for (_, i) in order {
            let best =
                sampling.directions().iter().enumerate().filter(|(j, _)| !taken[*j]).max_by(
                    |a, b| a.1.dot(&dirs[i]).total_cmp(&b.1.dot(&dirs[i])).then(b.0.cmp(&a.0)),
                );
            if let Some((j, _)) = best {
                taken[j] = true;
                chosen.push(j);
            }
        }
        chosen.sort_unstable();
        chosen
    }
}

impl MeasurementStrategy for ParabolicMap {
    fn name(&self) -> &str {
        std::str::from_utf8(&self.name[..usize::from(self.name_len)]).expect("ASCII")
    }

    fn select(
        &self,
        model: &dyn LinearModel,
        _budget: &Budget,
        seed: u64,
        _progress: &dyn Progress,
    ) -> Result<SampleSet> {
        let lights = self.snap(model.lights());
        let views = self.snap(model.views());
        if lights.is_empty() || views.is_empty() {
            return Err(Error::Infeasible("empty light or view sampling".into()));
        }
        let nl = model.lights().len();
        let rows = btf_core::product_rows(&lights, &views, nl);
        let pr = PairRows::new(model);
        Budget::check_pairs(rows.len(), &pr)?;
        let kappa = pr.kappa_gram(&rows)?;
        Ok(SampleSet::from_rows(&rows, model, self.name(), seed, kappa))
    }
}
