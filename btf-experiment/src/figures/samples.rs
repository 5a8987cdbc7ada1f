//! Figure 3b: a sample set's light and camera directions on the parabolic disk.

use std::path::Path;

use btf_core::Sampling;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::Result;
use crate::plot::{Drawn, Figure, font, nice_ticks, save_png, save_svg};

/// Marker colours of figure 3b: lights red, cameras blue (as in the paper).
const LIGHT_COLOUR: RGBColor = RGBColor(213, 94, 0);
const VIEW_COLOUR: RGBColor = RGBColor(0, 114, 178);

/// Figure 3b: a sample set's light directions (left) and camera directions (right) on the
/// parabolic disk (the normal at the centre, the horizon on the outer circle, thin circles
/// at θ = 30° and 60°, φ = 0° to the right and 90° up). A direction's marker area is
/// proportional to the number of pairs that use it (a legend gives the scale); the
/// sampling's unused directions are small grey dots. Written as SVG to `svg` and as PNG to
/// `png`, each where given.
///
/// `pairs` are `(light, view)` indices into `lights` and `views`. Returns the figure's
/// size in pixels (the PNG's).
///
/// # Errors
/// Drawing and writing errors; [`crate::Error::InvalidParameter`] for an index out of range.
pub fn plot_samples(
    svg: Option<&Path>,
    png: Option<&Path>,
    title: &str,
    pairs: &[(usize, usize)],
    lights: &Sampling,
    views: &Sampling,
) -> Result<(u32, u32)> {
    let mut light_use = vec![0usize; lights.len()];
    let mut view_use = vec![0usize; views.len()];
    for &(l, v) in pairs {
        if l >= lights.len() || v >= views.len() {
            return Err(crate::Error::invalid_parameter(
                "figure",
                format!("pair ({l}, {v}) outside the {}×{} directions", lights.len(), views.len()),
            ));
        }
        light_use[l] += 1;
        view_use[v] += 1;
    }
    let fig = SamplesFigure {
        title,
        panels: [
            Panel { name: "lights", colour: LIGHT_COLOUR, sampling: lights, uses: light_use },
            Panel { name: "cameras", colour: VIEW_COLOUR, sampling: views, uses: view_use },
        ],
        pairs: pairs.len(),
    };
    if let Some(svg) = svg {
        save_svg(&fig, svg)?;
    }
    if let Some(png) = png {
        save_png(&fig, png)?;
    }
    Ok(fig.size())
}

struct Panel<'a> {
    name: &'static str,
    colour: RGBColor,
    sampling: &'a Sampling,
    uses: Vec<usize>,
}

struct SamplesFigure<'a> {
    title: &'a str,
    panels: [Panel<'a>; 2],
    pairs: usize,
}

/// Largest marker radius (pixels) of figure 3b, for the most used direction.
const MAX_MARKER: f64 = 11.0;

impl SamplesFigure<'_> {
    fn max_use(&self) -> usize {
        self.panels.iter().flat_map(|p| p.uses.iter().copied()).max().unwrap_or(1).max(1)
    }

    /// Marker radius for `n` uses: area ∝ n, shared by both panels.
    fn radius(&self, n: usize) -> f64 {
        MAX_MARKER * (n as f64 / self.max_use() as f64).sqrt()
    }
}

impl Figure for SamplesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(self.title, font(24.0))?;
        let (disks, key) = root.split_vertically(root.dim_in_pixel().1 - 60);
        let halves = disks.split_evenly((1, 2));
        for (panel, area) in self.panels.iter().zip(&halves) {
            let used = panel.uses.iter().filter(|&&n| n > 0).count();
            let caption =
                format!("{} ({used} of {} directions used)", panel.name, panel.sampling.len());
            let mut chart = ChartBuilder::on(area)
                .caption(caption, font(18.0))
                .margin(12)
                .build_cartesian_2d(-1.2..1.2, -1.2..1.2)?;
            for (theta, colour) in [(30.0f64, 200u8), (60.0, 200), (90.0, 0)] {
                let r = (theta.to_radians() / 2.0).tan();
                let ring = (0..=180).map(|i| {
                    let a = i as f64 / 180.0 * std::f64::consts::TAU;
                    (r * a.cos(), r * a.sin())
                });
                chart.draw_series(LineSeries::new(ring, RGBColor(colour, colour, colour)))?;
                // Ring labels along the lower right diagonal, where no direction is drawn
                // over them in the common samplings' sparse outer rings.
                let a = -std::f64::consts::FRAC_PI_4;
                chart.draw_series(std::iter::once(Text::new(
                    format!("θ = {theta:.0}°"),
                    (r * a.cos() + 0.02, r * a.sin() - 0.02),
                    font(13.0).color(&RGBColor(90, 90, 90)),
                )))?;
            }
            chart.draw_series([
                Text::new("φ = 0°", (1.04, 0.03), font(13.0).color(&RGBColor(90, 90, 90))),
                Text::new("φ = 90°", (0.03, 1.16), font(13.0).color(&RGBColor(90, 90, 90))),
            ])?;
            let points: Vec<(f64, f64)> = panel
                .sampling
                .directions()
                .iter()
                .map(|d| {
                    let [u, v] = d.to_parabolic();
                    (u, v)
                })
                .collect();
            chart.draw_series(
                points.iter().map(|&p| Circle::new(p, 2, RGBColor(170, 170, 170).filled())),
            )?;
            chart.draw_series(points.iter().zip(&panel.uses).filter(|(_, n)| **n > 0).map(
                |(&p, &n)| Circle::new(p, self.radius(n).max(2.0), panel.colour.mix(0.8).filled()),
            ))?;
        }
        // The marker scale: the same area law as the disks, at a few round use counts.
        let max = self.max_use();
        let mut counts = vec![1, max];
        for t in nice_ticks(max as f64, 3) {
            let t = t as usize;
            if t > 1 && t < max {
                counts.push(t);
            }
        }
        counts.sort_unstable();
        counts.dedup();
        let mut x = 20;
        let y = 28;
        key.draw(&Text::new(
            format!("marker area ∝ pairs using the direction ({} pairs in all):", self.pairs),
            (x, y - 8),
            font(15.0),
        ))?;
        x += 470;
        for n in counts {
            let r = self.radius(n).max(2.0);
            key.draw(&Circle::new((x, y), r as i32, RGBColor(90, 90, 90).filled()))?;
            key.draw(&Text::new(format!("{n}"), (x + r as i32 + 4, y - 8), font(15.0)))?;
            x += 2 * r as i32 + 50;
        }
        key.draw(&Circle::new((x, y), 2, RGBColor(170, 170, 170).filled()))?;
        key.draw(&Text::new("unused", (x + 8, y - 8), font(15.0)))?;
        Ok(())
    }
}
