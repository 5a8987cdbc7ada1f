//! What part of a file a read decodes: a rectangle of texels ([`Crop`]) and a subset of its
//! (light, view) pairs (`Selection`), shared by the readers of every form.

use crate::{Error, Result, Sampling};

/// A rectangle of texels: columns `x..x + width`, stored rows `y..y + height` (row 0 on top).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Crop {
    /// First column.
    pub x: usize,
    /// First stored row.
    pub y: usize,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

impl Crop {
    /// The whole `width × height` texture.
    pub fn full(width: usize, height: usize) -> Self {
        Crop { x: 0, y: 0, width, height }
    }

    /// Checks that the crop is non-empty and lies inside a `width × height` texture.
    pub fn check(&self, width: usize, height: usize) -> Result<()> {
        let inside =
            |o: usize, l: usize, max: usize| l > 0 && o.checked_add(l).is_some_and(|e| e <= max);
        if inside(self.x, self.width, width) && inside(self.y, self.height, height) {
            Ok(())
        } else {
            Err(Error::invalid_parameter(
                "selection",
                format!(
                    "crop {},{},{},{} lies outside the {width}×{height} texture",
                    self.x, self.y, self.width, self.height
                ),
            ))
        }
    }
}

/// The (light, view) pairs a read decodes: the result's samplings and, per result pair
/// `v'·nL' + l'`, the file's pair index (`None` when everything is read in file order).
pub(crate) struct Selection {
    pub(crate) lights: Sampling,
    pub(crate) views: Sampling,
    pub(crate) pairs: Option<Vec<usize>>,
}

impl Selection {
    /// The pairs `lights × views` (indices into the file's samplings `file_lights` and
    /// `file_views`; `None` takes all, repeats are allowed) in the result's order.
    pub(crate) fn new(
        file_lights: &Sampling,
        file_views: &Sampling,
        lights: Option<&[usize]>,
        views: Option<&[usize]>,
    ) -> Result<Self> {
        let (nl, nv) = (file_lights.len(), file_views.len());
        let pick = |s: &Sampling, idx: Option<&[usize]>, what: &str| -> Result<Sampling> {
            match idx {
                None => Ok(s.clone()),
                Some([]) => {
                    Err(Error::invalid_parameter("selection", format!("an empty {what} selection")))
                }
                Some(idx) => {
                    if let Some(&bad) = idx.iter().find(|&&i| i >= s.len()) {
                        return Err(Error::invalid_parameter(
                            "selection",
                            format!(
                                "{what} index {bad} is out of range (the file has {} {what}s)",
                                s.len()
                            ),
                        ));
                    }
                    let dirs = idx.iter().map(|&i| s.direction(i)).collect();
                    Ok(Sampling::new(format!("{} (selected)", s.name()), dirs))
                }
            }
        };
        let sel_lights = pick(file_lights, lights, "light")?;
        let sel_views = pick(file_views, views, "view")?;
        let identity = |idx: Option<&[usize]>, n: usize| {
            idx.is_none_or(|i| i.len() == n && i.iter().enumerate().all(|(a, &b)| a == b))
        };
        let pairs = if identity(lights, nl) && identity(views, nv) {
            None
        } else {
            let all_l: Vec<usize> = (0..nl).collect();
            let all_v: Vec<usize> = (0..nv).collect();
            let (ls, vs) = (lights.unwrap_or(&all_l), views.unwrap_or(&all_v));
            Some(crate::product_rows(ls, vs, nl))
        };
        let (lights, views) = if pairs.is_none() {
            (file_lights.clone(), file_views.clone())
        } else {
            (sel_lights, sel_views)
        };
        Ok(Selection { lights, views, pairs })
    }

    /// The file's pair index of each result pair `v'·nL' + l'`, in result order.
    pub(crate) fn file_pairs(&self) -> Vec<usize> {
        match &self.pairs {
            Some(p) => p.clone(),
            None => (0..self.lights.len() * self.views.len()).collect(),
        }
    }
}
