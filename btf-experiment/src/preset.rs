//! The sizes of an experiment run, by name.

use btf_synth::Class;
use serde::Serialize;

use crate::{Error, Result};

/// Every size of an experiment run. All fields are public so a caller can adjust a preset;
/// [`Preset::by_name`] gives the named ones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Preset {
    /// Name (`tiny`, `quick`, `medium`, `paper`).
    pub name: String,
    /// Crop size in texels (square).
    pub size: usize,
    /// Angular sampling of lights and views (`btf_core::Sampling::by_name`).
    pub sampling: String,
    /// Classes to run, in order.
    #[serde(serialize_with = "class_ids")]
    pub classes: Vec<Class>,
    /// Database and algorithm seed.
    pub seed: u64,
    /// ABRDF components fitted per training material (log Y, U/Y, V/Y).
    pub abrdf_components: [usize; 3],
    /// ABRDF components kept after merging (the largest basis of Table 1).
    pub abrdf_keep: usize,
    /// ABRDF basis sizes of Table 1 (the paper: 128 … 2048).
    pub abrdf_table1: Vec<usize>,
    /// ABRDF basis size of Table 2 (the paper: 1024, the largest ≤ the sample count).
    pub abrdf_table2: usize,
    /// ABTF patch edge p.
    pub patch: usize,
    /// ABTF components fitted per training material.
    pub abtf_components: [usize; 3],
    /// ABTF components kept after merging.
    pub abtf_keep: usize,
    /// ABTF basis sizes of Table 1 (the paper: 1024, 2048).
    pub abtf_table1: Vec<usize>,
    /// Rank of the held-out material's own factorisation (the paper's "FMF 128" column).
    pub own_rank: usize,
    /// Parabolic-map grid (7 in the paper: 37 × 37 = 1369 pairs on the dome).
    pub pmap_grid: usize,
    /// Proposals of Algorithm 1.
    pub alg1_steps: usize,
    /// Edge of the rendered figure-4 images in pixels (0: no renderings).
    pub render_size: usize,
    /// Also run the sweeps: reconstruction error against the number of samples (Algorithm 1
    /// at budgets from `k/p²` to twice the parabolic map's) and against the basis size (the
    /// Table 1 sizes, at the optimised set of Table 2). Off in the named presets; `cargo
    /// xtask paper` turns it on.
    pub sweeps: bool,
    /// Number of budgets of the sample sweep (spaced geometrically).
    pub sweep_points: usize,
    /// Bound reconstructions by the training range (`btf_recon::Guard::Training`), as
    /// `btf reconstruct` does by default; `false` reports the paper's raw `U (MU)⁺ B̃`.
    pub guard: bool,
}

impl Preset {
    /// The preset names, smallest first.
    pub const NAMES: [&'static str; 4] = ["tiny", "quick", "medium", "paper"];

    /// A named preset.
    ///
    /// - `tiny`: two classes, 12×12 texels on a 49-direction test hemisphere; seconds (CI).
    /// - `quick`: all nine classes, 24×24 texels on the UBO2003 81-direction set, a 5×5
    ///   parabolic grid (21 × 21 = 441 pairs, 6.7 % of 6561, the paper's 6 %); minutes.
    /// - `medium`: all nine, 48×48 texels on the 151-direction dome with the paper's pmap7
    ///   (1369 of 22801 pairs); hours on 2 cores, run it in the background.
    /// - `paper`: the paper's scale, 128×128 texels at 151×151 directions, ABRDF and ABTF
    ///   bases of 2048; many hours, run it in the background (`cargo xtask paper`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an unknown name.
    pub fn by_name(name: &str) -> Result<Preset> {
        let all = Class::ALL.to_vec();
        let base = |name: &str| Preset {
            name: name.into(),
            size: 24,
            sampling: "ubo81".into(),
            classes: all.clone(),
            seed: 0,
            abrdf_components: [48, 24, 24],
            abrdf_keep: 256,
            abrdf_table1: vec![32, 64, 128, 256],
            abrdf_table2: 256,
            patch: 3,
            abtf_components: [32, 16, 16],
            abtf_keep: 256,
            abtf_table1: vec![128, 256],
            own_rank: 32,
            pmap_grid: 5,
            alg1_steps: 300,
            render_size: 160,
            sweeps: false,
            sweep_points: 6,
            guard: true,
        };
        Ok(match name {
            "tiny" => Preset {
                size: 12,
                sampling: "hemi3x12".into(),
                classes: vec![Class::Gravel, Class::Cloth],
                abrdf_components: [16, 8, 8],
                abrdf_keep: 64,
                abrdf_table1: vec![16, 32, 64],
                abrdf_table2: 32,
                abtf_components: [12, 6, 6],
                abtf_keep: 64,
                abtf_table1: vec![32, 64],
                own_rank: 8,
                pmap_grid: 5,
                alg1_steps: 200,
                render_size: 48,
                ..base("tiny")
            },
            "quick" => base("quick"),
            "medium" => Preset {
                size: 48,
                sampling: "dome151".into(),
                abrdf_components: [128, 64, 64],
                abrdf_keep: 1024,
                abrdf_table1: vec![128, 256, 512, 1024],
                abrdf_table2: 1024,
                abtf_components: [200, 100, 100],
                abtf_keep: 2048,
                abtf_table1: vec![1024, 2048],
                own_rank: 128,
                pmap_grid: 7,
                alg1_steps: 3000,
                render_size: 256,
                ..base("medium")
            },
            "paper" => Preset {
                size: 128,
                sampling: "dome151".into(),
                abrdf_components: [200, 100, 100],
                abrdf_keep: 2048,
                abrdf_table1: vec![128, 256, 512, 1024, 2048],
                abrdf_table2: 1024,
                abtf_components: [200, 100, 100],
                abtf_keep: 2048,
                abtf_table1: vec![1024, 2048],
                own_rank: 128,
                pmap_grid: 7,
                alg1_steps: 10000,
                render_size: 512,
                ..base("paper")
            },
            other => {
                return Err(Error::invalid_parameter(
                    "preset",
                    format!("unknown preset {other:?}; known: {}", Self::NAMES.join(", ")),
                ));
            }
        })
    }

    /// The same preset restricted to some classes.
    pub fn with_classes(mut self, classes: Vec<Class>) -> Self {
        self.classes = classes;
        self
    }
}

fn class_ids<S: serde::Serializer>(
    classes: &[Class],
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    s.collect_seq(classes.iter().map(|c| c.id()))
}

/// The paper's Table 1 (log Y projection errors, %), per class in `Class::ALL` order:
/// FMF 128, ABRDF 128, 256, 512, 1024, 2048, ABTF 1024, 2048.
pub const PAPER_TABLE1: [(&str, [f64; 8]); 9] = [
    ("carpet", [5.4, 6.2, 5.6, 5.1, 4.6, 4.0, 5.3, 5.1]),
    ("cloth", [2.7, 4.0, 3.2, 2.6, 2.1, 1.7, 2.9, 2.7]),
    ("gravel", [5.0, 8.0, 6.7, 5.6, 4.7, 4.0, 5.4, 4.9]),
    ("leather", [1.5, 2.9, 2.4, 2.0, 1.6, 1.3, 1.9, 1.8]),
    ("metal", [1.0, 3.2, 2.5, 2.1, 1.8, 1.6, 2.7, 2.2]),
    ("stone", [0.6, 3.1, 2.5, 2.0, 1.5, 1.2, 1.8, 1.5]),
    ("wall-tile", [0.4, 5.6, 4.7, 3.8, 2.9, 2.1, 2.2, 1.7]),
    ("wallpaper", [2.7, 5.2, 4.4, 3.6, 3.0, 2.4, 3.4, 3.1]),
    ("wood", [0.8, 2.3, 1.9, 1.6, 1.3, 1.0, 1.2, 1.1]),
];

/// The paper's Table 2 (log Y, %, 1369 samples): ABRDF proj, pmap7, optimised, ABTF proj,
/// pmap7, optimised.
pub const PAPER_TABLE2: [(&str, [f64; 6]); 9] = [
    ("carpet", [4.6, 27.6, 11.4, 5.1, 7.3, 6.3]),
    ("cloth", [2.1, 11.1, 5.4, 2.7, 3.6, 3.2]),
    ("gravel", [4.7, 26.7, 11.8, 4.9, 8.0, 7.0]),
    ("leather", [1.6, 8.0, 4.0, 1.8, 2.3, 2.1]),
    ("metal", [1.8, 8.8, 4.6, 2.2, 3.8, 3.3]),
    ("stone", [1.5, 6.3, 3.4, 1.5, 2.3, 2.3]),
    ("wall-tile", [2.9, 10.0, 6.3, 1.7, 6.9, 6.8]),
    ("wallpaper", [3.0, 14.8, 7.0, 3.1, 4.2, 4.2]),
    ("wood", [1.3, 6.3, 2.9, 1.1, 1.6, 1.5]),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_consistent() {
        for name in Preset::NAMES {
            let p = Preset::by_name(name).unwrap();
            assert_eq!(p.name, name);
            let sampling = btf_core::Sampling::by_name(&p.sampling)
                .unwrap_or_else(|| panic!("{name}: sampling {} unknown", p.sampling));
            assert!(!p.classes.is_empty() && p.size >= p.patch, "{name}");
            assert!(!p.abrdf_components.contains(&0) && !p.abtf_components.contains(&0), "{name}");
            // Table 1 and Table 2 truncate the fitted bases: they cannot ask for more.
            assert!(p.abrdf_table1.iter().all(|&k| k <= p.abrdf_keep), "{name}");
            assert!(p.abtf_table1.iter().all(|&k| k <= p.abtf_keep), "{name}");
            assert!(p.abrdf_table2 <= p.abrdf_keep, "{name}");
            // The parabolic grid gets one direction per centre inside the disk: its pairs
            // are light centres × view centres, below the sampling's own pair count.
            let pmap = btf_sampling::pmap::ParabolicMap::new(p.pmap_grid);
            let side = pmap.snap(&sampling).len();
            assert_eq!(side, pmap.centres().len(), "{name}: pmap{} lost a centre", p.pmap_grid);
            assert!(side * side < sampling.len() * sampling.len(), "{name}");
        }
    }

    #[test]
    fn the_larger_presets_are_the_papers_settings() {
        let paper = Preset::by_name("paper").unwrap();
        assert_eq!((paper.size, paper.sampling.as_str(), paper.pmap_grid), (128, "dome151", 7));
        assert_eq!((paper.abrdf_keep, paper.abtf_keep, paper.patch), (2048, 2048, 3));
        assert_eq!(paper.classes.len(), 9);
        let medium = Preset::by_name("medium").unwrap();
        assert_eq!((medium.sampling.as_str(), medium.pmap_grid), ("dome151", 7));
        // The paper's 1369 = 37 × 37 pairs at pmap7, and the quick preset's 441 = 21 × 21.
        let centres = |grid| btf_sampling::pmap::ParabolicMap::new(grid).centres().len();
        assert_eq!((centres(7), centres(Preset::by_name("quick").unwrap().pmap_grid)), (37, 21));
    }

    #[test]
    fn an_unknown_preset_names_the_known_ones() {
        let err = Preset::by_name("huge").unwrap_err().to_string();
        assert!(err.contains("\"huge\"") && err.contains("tiny, quick, medium, paper"), "{err}");
    }

    #[test]
    fn the_papers_tables_list_the_classes_in_database_order() {
        let ids: Vec<&str> = Class::ALL.iter().map(|c| c.id()).collect();
        assert_eq!(PAPER_TABLE1.map(|r| r.0).to_vec(), ids);
        assert_eq!(PAPER_TABLE2.map(|r| r.0).to_vec(), ids);
    }
}
