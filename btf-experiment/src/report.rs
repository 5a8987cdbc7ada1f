//! The report of a run: markdown tables beside the paper's numbers, CSV, JSON, figures.

use std::fmt::Write as _;
use std::path::Path;

use btf_core::Sampling;
use serde::Serialize;

use crate::{ClassResult, PAPER_TABLE1, PAPER_TABLE2, Preset, Result, StageStat, figures};

/// Everything a run produced, as written to `results.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentReport {
    /// The preset, with every size.
    pub preset: Preset,
    /// Tool version.
    pub tool_version: String,
    /// Git revision of the sources, when the caller knows it.
    pub git_revision: Option<String>,
    /// Machine description (cores, memory, CPU model) as the caller gathered it.
    pub machine: String,
    /// Per-class results.
    pub classes: Vec<ClassResult>,
    /// Where each class was measured. A resumed run reuses finished classes, which another
    /// revision or machine may have measured; a class not listed was measured by this run.
    pub origins: Vec<ClassOrigin>,
    /// Wall time of this run in seconds. Classes it reused cost it nothing; each class's
    /// stages keep the times they were measured in.
    pub seconds: f64,
}

/// The revision and machine that measured one class of a report.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ClassOrigin {
    /// The class id, as in [`ClassResult::class`].
    pub class: String,
    /// Git revision of the sources, when known.
    pub git_revision: Option<String>,
    /// Machine description, as [`ExperimentReport::machine`].
    pub machine: String,
}

fn pct(v: f64) -> String {
    if v.is_finite() { format!("{:.1}", 100.0 * v) } else { "–".into() }
}

/// A small share in %, with the digits it needs (0.0004 % is not 0.0 %).
fn pct_fine(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v == 0.0 {
        "0".into()
    } else if v >= 0.001 {
        format!("{:.2}", 100.0 * v)
    } else {
        format!("{:.1e}", 100.0 * v)
    }
}

fn paper1(class: &str) -> Option<[f64; 8]> {
    PAPER_TABLE1.iter().find(|(c, _)| *c == class).map(|(_, v)| *v)
}

fn paper2(class: &str) -> Option<[f64; 6]> {
    PAPER_TABLE2.iter().find(|(c, _)| *c == class).map(|(_, v)| *v)
}

impl ExperimentReport {
    /// Table 1 as markdown: this run's log Y projection errors (%), the paper's in brackets
    /// where the column corresponds (same position in the list of basis sizes).
    pub fn table1_markdown(&self) -> String {
        let p = &self.preset;
        let mut s = String::new();
        let _ = write!(s, "| class | own rank {} |", p.own_rank);
        for k in &p.abrdf_table1 {
            let _ = write!(s, " ABRDF {k} |");
        }
        for k in &p.abtf_table1 {
            let _ = write!(s, " ABTF {k} |");
        }
        s.push('\n');
        s.push_str(&"|---".repeat(1 + 1 + p.abrdf_table1.len() + p.abtf_table1.len()));
        s.push_str("|\n");
        for c in &self.classes {
            let paper = paper1(&c.class);
            let bracket = |i: usize| paper.map_or(String::new(), |v| format!(" ({:.1})", v[i]));
            let _ = write!(s, "| {} | {}{} |", c.class, pct(c.own_projection), bracket(0));
            let na = c.abrdf_projection.len();
            for (i, (_, e)) in c.abrdf_projection.iter().enumerate() {
                // Align the largest sizes with the paper's largest (… 1024, 2048).
                let paper_col = 5usize.checked_sub(na - 1 - i).filter(|&j| j >= 1);
                let _ = write!(s, " {}{} |", pct(*e), paper_col.map_or(String::new(), bracket));
            }
            let nb = c.abtf_projection.len();
            for (i, (_, e)) in c.abtf_projection.iter().enumerate() {
                let paper_col = 7usize.checked_sub(nb - 1 - i).filter(|&j| j >= 6);
                let _ = write!(s, " {}{} |", pct(*e), paper_col.map_or(String::new(), bracket));
            }
            s.push('\n');
        }
        s
    }

    /// Table 2 as markdown (log Y, %), the paper's numbers in brackets, and the ratios the
    /// paper's claims are about.
    pub fn table2_markdown(&self) -> String {
        let mut s = String::from(
            "| class | ABRDF proj | pmap | optimised | pmap ÷ proj | ABTF proj | pmap | optimised | pmap ÷ proj |\n|---|---|---|---|---|---|---|---|---|\n",
        );
        for c in &self.classes {
            let paper = paper2(&c.class);
            let b = |i: usize| paper.map_or(String::new(), |v| format!(" ({:.1})", v[i]));
            let e = |r: &[crate::SamplingResult], i: usize| {
                r.get(i).map_or(f64::NAN, |x| x.reconstruction_error[0])
            };
            let (ap, ao) = (e(&c.abrdf_samplings, 0), e(&c.abrdf_samplings, 1));
            let (bp, bo) = (e(&c.abtf_samplings, 0), e(&c.abtf_samplings, 1));
            let _ = writeln!(
                s,
                "| {} | {}{} | {}{} | {}{} | {:.1}× | {}{} | {}{} | {}{} | {:.1}× |",
                c.class,
                pct(c.abrdf_proj[0]),
                b(0),
                pct(ap),
                b(1),
                pct(ao),
                b(2),
                ap / c.abrdf_proj[0],
                pct(c.abtf_proj[0]),
                b(3),
                pct(bp),
                b(4),
                pct(bo),
                b(5),
                bp / c.abtf_proj[0],
            );
        }
        s
    }

    /// Table 2 as a renderer sees it: per reconstruction the relative error in linear RGB,
    /// the PSNR of the reconstruction as it is and clamped to the truth's range, the share
    /// of values outside the truth's range (below 0, above twice its maximum) and the share
    /// of colour-model-11 values the guard clamped.
    pub fn table2_rgb_markdown(&self) -> String {
        let mut s = String::from(
            "| class | model | strategy | log Y % | RGB % | PSNR dB | PSNR clamped dB | out of range % | guard clamped % |\n|---|---|---|---|---|---|---|---|---|\n",
        );
        for c in &self.classes {
            for (model, list) in [("ABRDF", &c.abrdf_samplings), ("ABTF", &c.abtf_samplings)] {
                for r in list {
                    let _ = writeln!(
                        s,
                        "| {} | {model} | {} | {} | {} | {:.1} | {:.1} | {} | {} |",
                        c.class,
                        r.strategy,
                        pct(r.reconstruction_error[0]),
                        pct(r.rgb_error),
                        r.psnr_rgb,
                        r.psnr_rgb_clamped,
                        pct_fine(r.out_of_range),
                        pct_fine(r.guard_clamped),
                    );
                }
            }
        }
        s
    }

    /// A short fixed-width summary (the CLI prints it on stdout).
    pub fn summary(&self) -> String {
        let mut s = String::from(
            "class       ABRDF proj  pmap   opt  | ABTF proj  pmap   opt   (log Y, %)\n",
        );
        for c in &self.classes {
            let e = |r: &[crate::SamplingResult], i: usize| {
                r.get(i).map_or(f64::NAN, |x| x.reconstruction_error[0])
            };
            let _ = writeln!(
                s,
                "{:<11} {:>9} {:>6} {:>5}  | {:>9} {:>5} {:>5}",
                c.class,
                pct(c.abrdf_proj[0]),
                pct(e(&c.abrdf_samplings, 0)),
                pct(e(&c.abrdf_samplings, 1)),
                pct(c.abtf_proj[0]),
                pct(e(&c.abtf_samplings, 0)),
                pct(e(&c.abtf_samplings, 1)),
            );
        }
        s
    }

    fn stages(&self) -> Vec<&StageStat> {
        self.classes.iter().flat_map(|c| c.stages.iter()).collect()
    }

    /// The whole report as markdown.
    pub fn markdown(&self) -> String {
        let p = &self.preset;
        let mut s = String::new();
        let _ = writeln!(s, "# sparse-btf: the paper's experiment, preset `{}`\n", p.name);
        let _ = writeln!(
            s,
            "Built-in procedural database, {}×{} texels, sampling `{}` for lights and views, seed {}; held-out material `…12` of each class, models fitted on `…01`–`…11`.",
            p.size, p.size, p.sampling, p.seed
        );
        let _ = writeln!(
            s,
            "ABRDF: {:?} components per material, {} kept; ABTF: {}×{} patches, {:?} per material, {} kept. Parabolic map `pmap{}`; Algorithm 1 with {} proposals at the same pair count.\n",
            p.abrdf_components,
            p.abrdf_keep,
            p.patch,
            p.patch,
            p.abtf_components,
            p.abtf_keep,
            p.pmap_grid,
            p.alg1_steps
        );
        let staged: f64 = self.stages().iter().map(|st| st.seconds).sum();
        let _ = writeln!(
            s,
            "Tool {}; git {}; machine: {}; this run {:.0} s; the classes' stages {:.0} s in all.\n",
            self.tool_version,
            self.git_revision.as_deref().unwrap_or("unknown"),
            self.machine,
            self.seconds,
            staged
        );
        let elsewhere: Vec<&ClassOrigin> = self
            .origins
            .iter()
            .filter(|o| o.git_revision != self.git_revision || o.machine != self.machine)
            .collect();
        if !elsewhere.is_empty() {
            s.push_str("Classes measured at another revision or on another machine (reused by this run):\n\n");
            for o in elsewhere {
                let _ = writeln!(
                    s,
                    "- {}: git {}; machine: {}",
                    o.class,
                    o.git_revision.as_deref().unwrap_or("unknown"),
                    o.machine
                );
            }
            s.push('\n');
        }
        s.push_str(
            "## Table 1: projection errors (log Y, %; the paper's UBO2014 numbers in brackets)\n\n",
        );
        s.push_str("Basis sizes scale with the preset; brackets align this run's largest bases with the paper's largest (ABRDF 2048, ABTF 2048).\n\n");
        s.push_str(&self.table1_markdown());
        let _ = writeln!(
            s,
            "\n## Table 2: reconstruction errors (log Y, %; paper in brackets)\n\nABRDF with {} basis vectors, ABTF with {}; samples per material: see below.\n",
            self.classes.first().map_or(0, |c| c.table2_k[0]),
            self.classes.first().map_or(0, |c| c.table2_k[1])
        );
        s.push_str(&self.table2_markdown());
        s.push_str("\nThe same reconstructions as a renderer sees them, in linear RGB: relative error over all values, PSNR (peak: the truth's maximum) of the reconstruction as it is and, as an extra figure, clamped to the truth's range; the share of values below 0 or above twice the truth's maximum; and the share of colour-model-11 values the guard clamped to the training range (widened: luminance ×2, chromaticity ±10 % of its span).\n\n");
        s.push_str(&self.table2_rgb_markdown());
        if self.classes.iter().any(|c| {
            c.abrdf_samplings
                .iter()
                .chain(&c.abtf_samplings)
                .any(|r| r.strategy.ends_with("+ridge"))
        }) {
            s.push_str("\nA strategy marked `+ridge` in the list below had a rank-deficient `MU`, which the paper's pseudo-inverse refuses; its cell holds the cross-validated ridge reconstruction instead.\n");
        }
        s.push_str("\nSample sets (pairs, distinct lights, distinct cameras, κ for the log Y basis):\n\n| class | model | strategy | pairs | lights | cameras | κ |\n|---|---|---|---|---|---|---|\n");
        for c in &self.classes {
            for (model, list) in [("ABRDF", &c.abrdf_samplings), ("ABTF", &c.abtf_samplings)] {
                for r in list {
                    let _ = writeln!(
                        s,
                        "| {} | {model} | {} | {} | {} | {} | {:.3e} |",
                        c.class, r.strategy, r.pairs, r.lights, r.views, r.kappa
                    );
                }
            }
        }
        s.push_str("\n## Figures\n\n");
        s.push_str("- `figures/table2.svg|png`: Table 2 as bars.\n- `figures/<class>-samples-<model>-<strategy>.svg|png`: figure 3b, lights (left) and cameras (right) on the parabolic disk, marker area proportional to the pairs using a direction.\n");
        let order: Vec<String> = crate::FIGURE4_ORDER.iter().map(|l| figures::caption(l)).collect();
        let _ = writeln!(
            s,
            "- `figures/<class>-figure4.png`: renderings on a draped cloth, left to right: truth, {}; below them the truth's texture at θ_l ≈ 45°, θ_v = 0° and each reconstruction's |Δ| there (colour bar up to 1/{}); `<class>-<label>-diff20.png`: that difference image alone, with its colour bar.\n",
            order.join(", "),
            crate::DIFFERENCE_SCALE
        );
        if let Some(c) = self.classes.first() {
            let _ = writeln!(s, "![figure 4, {}](figures/{}-figure4.png)\n", c.class, c.class);
        }
        s.push_str("![Table 2](figures/table2.png)\n\n");
        s.push_str(&self.sweeps_markdown());
        s.push_str(
            "## Time and peak memory per stage\n\n| stage | seconds | peak MiB |\n|---|---|---|\n",
        );
        for st in self.stages() {
            let _ = writeln!(
                s,
                "| {} | {:.2} | {} |",
                st.stage,
                st.seconds,
                st.peak_mib.map_or("–".into(), |m| format!("{m:.0}"))
            );
        }
        s
    }

    fn has_sweeps(&self) -> bool {
        self.classes.iter().any(|c| !c.sweep_samples.is_empty() || !c.sweep_basis.is_empty())
    }

    /// The sweeps as markdown tables (log Y reconstruction error, %), empty without sweeps.
    pub fn sweeps_markdown(&self) -> String {
        let mut s = String::new();
        if !self.has_sweeps() {
            return s;
        }
        s.push_str("## Sweeps\n\nAlgorithm 1 sample sets at budgets from `k/p²` (the fewest pairs a plain pseudo-inverse can use) to twice the parabolic map's; and the Table 1 basis sizes at the optimised sample set of Table 2. Log Y reconstruction error, %; `r` marks a rank-deficient `MU`, where the cross-validated ridge solution stands in for the pseudo-inverse.\n\n");
        for (title, pick) in [
            (
                "Samples",
                (|c: &ClassResult| &c.sweep_samples) as fn(&ClassResult) -> &Vec<crate::SweepPoint>,
            ),
            ("Basis size", |c: &ClassResult| &c.sweep_basis),
        ] {
            for model in ["abrdf", "abtf"] {
                let points: Vec<(usize, usize)> = {
                    let mut v: Vec<(usize, usize)> = self
                        .classes
                        .iter()
                        .flat_map(|c| {
                            pick(c).iter().filter(|p| p.model == model).map(|p| (p.pairs, p.k))
                        })
                        .collect();
                    v.sort_unstable();
                    v.dedup();
                    v
                };
                let by_samples = title == "Samples";
                let mut columns: Vec<usize> =
                    points.iter().map(|&(pairs, k)| if by_samples { pairs } else { k }).collect();
                columns.sort_unstable();
                columns.dedup();
                if columns.is_empty() {
                    continue;
                }
                let _ = writeln!(
                    s,
                    "{title}, {}:\n\n| class |{}\n|---|{}",
                    model.to_uppercase(),
                    columns.iter().map(|c| format!(" {c} |")).collect::<String>(),
                    "---|".repeat(columns.len())
                );
                for c in &self.classes {
                    let _ = write!(s, "| {} |", c.class);
                    for &col in &columns {
                        let cell = pick(c)
                            .iter()
                            .find(|p| {
                                p.model == model && (if by_samples { p.pairs } else { p.k }) == col
                            })
                            .map_or(String::new(), |p| {
                                let mark = if p.strategy.ends_with("+ridge") { "r" } else { "" };
                                p.log_y.map_or("–".into(), |e| format!("{}{mark}", pct(e)))
                            });
                        let _ = write!(s, " {cell} |");
                    }
                    s.push('\n');
                }
                s.push('\n');
            }
        }
        s.push_str("![samples sweep, ABTF](figures/sweep-samples-abtf.png)\n![basis sweep, ABTF](figures/sweep-basis-abtf.png)\n\n");
        s
    }

    fn csv_sweeps(&self) -> String {
        let mut s = String::from("class,sweep,model,k,pairs,strategy,kappa,log_y\n");
        for c in &self.classes {
            for (sweep, list) in [("samples", &c.sweep_samples), ("basis", &c.sweep_basis)] {
                for p in list {
                    let _ = writeln!(
                        s,
                        "{},{sweep},{},{},{},{},{},{}",
                        c.class,
                        p.model,
                        p.k,
                        p.pairs,
                        p.strategy,
                        p.kappa,
                        p.log_y.map_or(String::new(), |e| e.to_string())
                    );
                }
            }
        }
        s
    }

    fn csv_table1(&self) -> String {
        let mut s = String::from("class,basis,k,log_y_projection_error\n");
        for c in &self.classes {
            let _ = writeln!(s, "{},own,{},{}", c.class, self.preset.own_rank, c.own_projection);
            for (k, e) in &c.abrdf_projection {
                let _ = writeln!(s, "{},abrdf,{k},{e}", c.class);
            }
            for (k, e) in &c.abtf_projection {
                let _ = writeln!(s, "{},abtf,{k},{e}", c.class);
            }
        }
        s
    }

    fn csv_table2(&self) -> String {
        let mut s = String::from(
            "class,model,strategy,pairs,lights,cameras,kappa,log_y,u_over_y,v_over_y,rgb,psnr_rgb,psnr_rgb_clamped,out_of_range,guard_clamped\n",
        );
        for c in &self.classes {
            for (model, proj, list) in [
                ("abrdf", c.abrdf_proj, &c.abrdf_samplings),
                ("abtf", c.abtf_proj, &c.abtf_samplings),
            ] {
                let _ = writeln!(
                    s,
                    "{},{model},projection,,,,,{},{},{},,,,,",
                    c.class, proj[0], proj[1], proj[2]
                );
                for r in list {
                    let e = r.reconstruction_error;
                    let _ = writeln!(
                        s,
                        "{},{model},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                        c.class,
                        r.strategy,
                        r.pairs,
                        r.lights,
                        r.views,
                        r.kappa,
                        e[0],
                        e[1],
                        e[2],
                        r.rgb_error,
                        r.psnr_rgb,
                        r.psnr_rgb_clamped,
                        r.out_of_range,
                        r.guard_clamped
                    );
                }
            }
        }
        s
    }
}

/// Writes `report.md`, `results.json`, `table1.csv`, `table2.csv` and the figures into
/// `dir` (figure-4 renderings are written during the run, see [`crate::run_class`]).
pub fn write_report(dir: &Path, report: &ExperimentReport) -> Result<()> {
    let figures_dir = dir.join("figures");
    std::fs::create_dir_all(&figures_dir).map_err(|e| btf_core::Error::io(&figures_dir, e))?;
    let sampling = Sampling::by_name(&report.preset.sampling);
    for c in &report.classes {
        for (model, list) in [("abrdf", &c.abrdf_samplings), ("abtf", &c.abtf_samplings)] {
            for r in list {
                if let (Some(set), Some(s)) = (&r.set, &sampling) {
                    let stem = format!("{}-samples-{model}-{}", c.class, r.strategy);
                    let title = format!(
                        "{}, {}: {} ({} pairs, κ = {:.4})",
                        c.class,
                        model.to_uppercase(),
                        r.strategy,
                        set.pairs.len(),
                        r.kappa
                    );
                    figures::plot_samples(
                        Some(&figures_dir.join(format!("{stem}.svg"))),
                        Some(&figures_dir.join(format!("{stem}.png"))),
                        &title,
                        &set.pairs,
                        s,
                        s,
                    )
                    .map(drop)?;
                }
            }
        }
    }
    let classes: Vec<String> = report.classes.iter().map(|c| c.class.clone()).collect();
    let col = |f: &dyn Fn(&ClassResult) -> f64| -> Vec<f64> {
        report.classes.iter().map(|c| 100.0 * f(c)).collect()
    };
    let e = |r: &[crate::SamplingResult], i: usize| {
        r.get(i).map_or(f64::NAN, |x| x.reconstruction_error[0])
    };
    let series = vec![
        ("ABRDF proj".to_string(), col(&|c| c.abrdf_proj[0])),
        ("ABRDF pmap".to_string(), col(&|c| e(&c.abrdf_samplings, 0))),
        ("ABRDF optimised".to_string(), col(&|c| e(&c.abrdf_samplings, 1))),
        ("ABTF proj".to_string(), col(&|c| c.abtf_proj[0])),
        ("ABTF pmap".to_string(), col(&|c| e(&c.abtf_samplings, 0))),
        ("ABTF optimised".to_string(), col(&|c| e(&c.abtf_samplings, 1))),
    ];
    figures::plot_errors(
        &figures_dir.join("table2.svg"),
        &figures_dir.join("table2.png"),
        "Reconstruction error of the held-out material, log Y",
        "relative error ‖Δ‖/‖Y‖ of log Y (%)",
        &classes,
        &series,
    )?;
    if report.has_sweeps() {
        for (sweep, x_label) in [
            ("samples", "direction pairs measured (log scale)"),
            ("basis", "basis vectors k (log scale)"),
        ] {
            for model in ["abrdf", "abtf"] {
                let series: Vec<(String, Vec<(f64, f64)>)> = report
                    .classes
                    .iter()
                    .map(|c| {
                        let list =
                            if sweep == "samples" { &c.sweep_samples } else { &c.sweep_basis };
                        let points = list
                            .iter()
                            .filter(|p| p.model == model)
                            .filter_map(|p| {
                                let x = if sweep == "samples" { p.pairs } else { p.k };
                                p.log_y.map(|e| (x as f64, 100.0 * e))
                            })
                            .collect();
                        (c.class.clone(), points)
                    })
                    .collect();
                let name = format!("sweep-{sweep}-{model}");
                figures::plot_lines(
                    &figures_dir.join(format!("{name}.svg")),
                    &figures_dir.join(format!("{name}.png")),
                    &format!(
                        "{} reconstruction error against {}",
                        model.to_uppercase(),
                        if sweep == "samples" { "pairs measured" } else { "basis size" }
                    ),
                    x_label,
                    "relative error of log Y (%)",
                    &series,
                )?;
            }
        }
        btf_core::write_atomic(&dir.join("sweeps.csv"), report.csv_sweeps().as_bytes())?;
    }
    btf_core::write_atomic(&dir.join("table1.csv"), report.csv_table1().as_bytes())?;
    btf_core::write_atomic(&dir.join("table2.csv"), report.csv_table2().as_bytes())?;
    let json = serde_json::to_string_pretty(report)
        .map_err(|e| crate::Error::invalid_parameter("report", e.to_string()))?;
    btf_core::write_atomic(&dir.join("results.json"), json.as_bytes())?;
    btf_core::write_atomic(&dir.join("report.md"), report.markdown().as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_print_as_percentages_with_the_digits_they_need() {
        assert_eq!(
            (pct(0.1234), pct(1.0), pct(f64::NAN)),
            ("12.3".into(), "100.0".into(), "–".into())
        );
        assert_eq!(pct_fine(0.0), "0");
        assert_eq!(pct_fine(0.01234), "1.23");
        // Below 0.1 %, a fixed two decimals would read 0.00: the exponent keeps the digits.
        assert_eq!(pct_fine(0.000004), "4.0e-4");
        assert_eq!(pct_fine(f64::INFINITY), "–");
    }

    #[test]
    fn the_papers_rows_are_found_by_class_id() {
        assert!(paper1("gravel").is_some() && paper2("gravel").is_some());
        assert_eq!((paper1("plastic"), paper2("")), (None, None));
    }
}
