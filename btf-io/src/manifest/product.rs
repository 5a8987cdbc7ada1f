//! A measured set as a full light × view product: its samplings and each image's indices,
//! and the BTF they make.

use std::path::Path;

use rayon::prelude::*;

use crate::{Btf, Direction, Error, Limits, Result, Sampling};

use super::schema::*;

/// Two directions closer than this (radians, about 0.2″) are the same sampled direction;
/// degrees written by this crate round-trip to ~1e-15.
const SAME_DIRECTION: f64 = 1e-6;

/// Distinct directions in order of first appearance; returns the list and each input's index.
fn cluster(dirs: impl Iterator<Item = Direction>) -> (Vec<Direction>, Vec<usize>) {
    let mut distinct: Vec<Direction> = Vec::new();
    let mut index = Vec::new();
    for d in dirs {
        let i = match distinct.iter().position(|x| x.angle_to(&d) <= SAME_DIRECTION) {
            Some(i) => i,
            None => {
                distinct.push(d);
                distinct.len() - 1
            }
        };
        index.push(i);
    }
    (distinct, index)
}

/// The samplings of a full light × view product of measured images
/// ([`MeasuredSet::product`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Product {
    /// The light sampling.
    pub lights: Sampling,
    /// The view sampling.
    pub views: Sampling,
    /// Each entry's `(light, view)` indices, in entry order.
    pub indices: Vec<(usize, usize)>,
}

/// What [`product_of`] needs of one image: its file and directions as the manifest gives them.
struct Placed<'a> {
    file: &'a str,
    light: Direction,
    view: Direction,
    light_index: Option<usize>,
    view_index: Option<usize>,
}

impl MeasuredSet {
    /// The light and view samplings of a full light × view product and each entry's
    /// `(light, view)` indices.
    ///
    /// With indices in the manifest (on every entry) those order the samplings, and entries
    /// sharing an index must share the direction; without any, distinct directions (closer
    /// than 1e-6 rad count as one) are numbered in order of first appearance. Every pair
    /// must occur exactly once, else [`Error::Invalid`] naming the manifest and a missing or
    /// repeated pair.
    pub fn product(&self) -> Result<Product> {
        let placed: Vec<Placed<'_>> = self
            .entries
            .iter()
            .map(|e| Placed {
                file: &e.file,
                light: e.light,
                view: e.view,
                light_index: e.light_index,
                view_index: e.view_index,
            })
            .collect();
        product_of(&self.source, &self.light_sampling, &self.view_sampling, &placed)
    }
    /// Turns a full light × view product of images into a [`Btf`] (see
    /// [`MeasuredSet::product`]); the channel names are the manifest's.
    pub fn into_btf(self, limits: &Limits) -> Result<Btf> {
        let Product { lights, views, indices: idx } = self.product()?;
        let (w, h) = (self.width, self.height);
        let mut btf = Btf::zeros(w, h, self.channels.clone(), lights, views, limits)?;
        // Gather per texel (its ABRDF is contiguous) rather than scatter per image: each
        // image is then read sequentially and each ABRDF written once, in parallel.
        let n = btf.pairs();
        let mut by_pair: Vec<&[f32]> = vec![&[]; n];
        for (e, &(l, v)) in self.entries.iter().zip(&idx) {
            by_pair[btf.pair_index(l, v)] =
                e.image.as_slice().expect("images are in standard layout");
        }
        btf.data_mut().par_chunks_mut(n).with_min_len(256).enumerate().for_each(|(ct, abrdf)| {
            for (dst, img) in abrdf.iter_mut().zip(&by_pair) {
                *dst = img[ct];
            }
        });
        Ok(btf)
    }
}

impl Manifest {
    /// [`MeasuredSet::product`] from the manifest alone (no image is opened); `source` is
    /// the manifest file, for error messages.
    pub fn product(&self, source: &Path) -> Result<Product> {
        let placed: Vec<Placed<'_>> = self
            .entries
            .iter()
            .map(|e| Placed {
                file: &e.file,
                light: Direction::from_degrees(e.light[0], e.light[1]),
                view: Direction::from_degrees(e.view[0], e.view[1]),
                light_index: e.light_index,
                view_index: e.view_index,
            })
            .collect();
        product_of(source, &self.light_sampling, &self.view_sampling, &placed)
    }
}

/// See [`MeasuredSet::product`].
fn product_of(
    source: &Path,
    light_sampling: &Option<String>,
    view_sampling: &Option<String>,
    entries: &[Placed<'_>],
) -> Result<Product> {
    let bad = |what: String| Error::invalid(source, 0, what);
    let with = entries.iter().filter(|e| e.light_index.is_some() && e.view_index.is_some()).count();
    let (lights, views, idx): (Vec<Direction>, Vec<Direction>, Vec<(usize, usize)>) = if with
        == entries.len()
    {
        let idx: Vec<(usize, usize)> = entries
            .iter()
            .map(|e| (e.light_index.unwrap_or(0), e.view_index.unwrap_or(0)))
            .collect();
        let nl = idx.iter().map(|p| p.0).max().unwrap_or(0) + 1;
        let nv = idx.iter().map(|p| p.1).max().unwrap_or(0) + 1;
        if nl as u128 * nv as u128 > entries.len() as u128 {
            return Err(bad(format!(
                "not a full light × view product: indices up to light {} and view {} need {} images, the manifest lists {}",
                nl - 1,
                nv - 1,
                nl as u128 * nv as u128,
                entries.len()
            )));
        }
        let mut lights: Vec<Option<(Direction, &str)>> = vec![None; nl];
        let mut views: Vec<Option<(Direction, &str)>> = vec![None; nv];
        for (e, &(l, v)) in entries.iter().zip(&idx) {
            for (slot, d, kind, i) in
                [(&mut lights[l], e.light, "light", l), (&mut views[v], e.view, "view", v)]
            {
                match slot {
                    None => *slot = Some((d, e.file)),
                    Some((first, file)) if first.angle_to(&d) > SAME_DIRECTION => {
                        return Err(bad(format!(
                            "{kind} index {i} has different directions in {file} and {} ({:.3}° apart)",
                            e.file,
                            first.angle_to(&d).to_degrees()
                        )));
                    }
                    Some(_) => {}
                }
            }
        }
        // nl·nv ≤ entries and every index 0..max is then checked by the pair grid below.
        let lights =
            lights.into_iter().map(|s| s.map(|s| s.0).unwrap_or(Direction::NORMAL)).collect();
        let views =
            views.into_iter().map(|s| s.map(|s| s.0).unwrap_or(Direction::NORMAL)).collect();
        (lights, views, idx)
    } else if with == 0 && entries.iter().all(|e| e.light_index.is_none() && e.view_index.is_none())
    {
        let (lights, li) = cluster(entries.iter().map(|e| e.light));
        let (views, vi) = cluster(entries.iter().map(|e| e.view));
        (lights, views, li.into_iter().zip(vi).collect())
    } else {
        return Err(bad(
            "light_index and view_index must be given on every entry or on none".into()
        ));
    };
    let (nl, nv) = (lights.len(), views.len());
    let mut grid: Vec<Option<usize>> = vec![None; nl * nv];
    for (k, &(l, v)) in idx.iter().enumerate() {
        if let Some(prev) = grid[crate::Pair::new(l, v).row(nl)].replace(k) {
            return Err(bad(format!(
                "not a full light × view product: (light {l}, view {v}) occurs twice ({} and {})",
                entries[prev].file, entries[k].file
            )));
        }
    }
    if let Some(missing) = grid.iter().position(|g| g.is_none()) {
        let (l, v) = (missing % nl, missing / nl);
        let (ld, vd) = (lights[l].degrees(), views[v].degrees());
        return Err(bad(format!(
            "not a full light × view product: {} images for {nl} lights × {nv} views; (light {l} [{:.2}°, {:.2}°], view {v} [{:.2}°, {:.2}°]) is missing",
            entries.len(),
            ld[0],
            ld[1],
            vd[0],
            vd[1]
        )));
    }
    let name = |given: &Option<String>, kind: &str| {
        given.clone().unwrap_or_else(|| {
            format!("{} {kind}", source.parent().unwrap_or(Path::new("")).display())
        })
    };
    Ok(Product {
        lights: Sampling::new(name(light_sampling, "lights"), lights),
        views: Sampling::new(name(view_sampling, "views"), views),
        indices: idx,
    })
}
