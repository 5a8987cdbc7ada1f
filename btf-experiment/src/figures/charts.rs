//! The error charts: grouped bars per class and line charts of the sweeps, each with its
//! legend beside the plot.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::Result;
use crate::plot::{
    Drawn, Figure, LegendEntry, PALETTE, draw_legend, font, log_ticks, nice_ticks, save_svg_png,
    tick_label,
};

/// A grouped bar chart of errors (percent) per class: one group per class, one bar per
/// series, round ticks on the y axis, the legend beside the plot; SVG and PNG. `series`
/// are `(name, values per class)`; non-finite values are left out.
///
/// # Errors
/// Drawing and writing errors.
pub fn plot_errors(
    svg_path: &Path,
    png_path: &Path,
    title: &str,
    y_label: &str,
    classes: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    save_svg_png(&BarChart { title, y_label, classes, series }, svg_path, png_path)
}

pub(super) struct BarChart<'a> {
    pub(super) title: &'a str,
    pub(super) y_label: &'a str,
    pub(super) classes: &'a [String],
    pub(super) series: &'a [(String, Vec<f64>)],
}

/// Width of the legend column beside a chart.
const LEGEND_WIDTH: u32 = 200;

/// Fills `root` white, titles it, draws the legend of `names` (palette colours in order)
/// in a column on the right and returns the area left for the plot, so the legend never
/// covers data.
fn chart_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    names: &[&str],
) -> std::result::Result<DrawingArea<DB, Shift>, Box<dyn std::error::Error + Send + Sync>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(title, font(22.0))?;
    let (w, _) = root.dim_in_pixel();
    let (plot, legend) = root.split_horizontally(w - LEGEND_WIDTH);
    let entries: Vec<LegendEntry<'_>> = names
        .iter()
        .enumerate()
        .map(|(s, name)| LegendEntry { colour: PALETTE[s % PALETTE.len()], name })
        .collect();
    draw_legend(&legend, None, &entries)?;
    Ok(plot)
}

impl Figure for BarChart<'_> {
    fn size(&self) -> (u32, u32) {
        ((120 + 100 * self.classes.len() as u32).max(600) + LEGEND_WIDTH, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let names: Vec<&str> = self.series.iter().map(|(name, _)| name.as_str()).collect();
        let plot = chart_area(root, self.title, &names)?;
        let max = self
            .series
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let ticks = nice_ticks(max, 6);
        let (top, step) = (*ticks.last().unwrap_or(&1.0), ticks.get(1).copied().unwrap_or(1.0));
        let n = self.classes.len().max(1);
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(56)
            .y_label_area_size(72)
            // Groups centred on the integers, so plotters' integer ticks name the classes.
            .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..top)?;
        let classes = self.classes;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .y_labels(ticks.len())
            .x_desc("class (held-out member 12)")
            .y_desc(self.y_label)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    classes.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| tick_label(*v, step))
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .draw()?;
        let k = self.series.len().max(1) as f64;
        let bar = 0.8 / k;
        for (s, (_, values)) in self.series.iter().enumerate() {
            let colour = PALETTE[s % PALETTE.len()];
            chart.draw_series(values.iter().enumerate().filter(|(_, v)| v.is_finite()).map(
                |(c, &v)| {
                    let x0 = c as f64 - 0.4 + s as f64 * bar;
                    Rectangle::new([(x0, 0.0), (x0 + bar * 0.9, v)], colour.filled())
                },
            ))?;
        }
        Ok(())
    }
}

/// A line chart of `series` (`(name, points (x, y))`) with a logarithmic x axis (x > 0)
/// and a linear y axis from 0, both with round ticks and titled with their quantities and
/// units, the legend beside the plot; SVG and PNG. Used for the sweeps: reconstruction
/// error against the number of samples and the basis size.
///
/// # Errors
/// Drawing and writing errors.
pub fn plot_lines(
    svg_path: &Path,
    png_path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    save_svg_png(&LineChart { title, x_label, y_label, series }, svg_path, png_path)
}

struct LineChart<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [(String, Vec<(f64, f64)>)],
}

fn finite_point(&(x, y): &(f64, f64)) -> bool {
    x > 0.0 && x.is_finite() && y.is_finite()
}

impl Figure for LineChart<'_> {
    fn size(&self) -> (u32, u32) {
        (900 + LEGEND_WIDTH, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let names: Vec<&str> = self.series.iter().map(|(name, _)| name.as_str()).collect();
        let plot = chart_area(root, self.title, &names)?;
        let points =
            || self.series.iter().flat_map(|(_, p)| p.iter().copied()).filter(finite_point);
        let (lo, hi) =
            points().fold((f64::INFINITY, 0.0f64), |(lo, hi), (x, _)| (lo.min(x), hi.max(x)));
        let (lo, hi) = if lo.is_finite() && hi > lo { (lo / 1.2, hi * 1.2) } else { (1.0, 10.0) };
        let max = points().fold(0.0f64, |m, (_, y)| m.max(y));
        let ticks = nice_ticks(max, 6);
        let (top, step) = (*ticks.last().unwrap_or(&1.0), ticks.get(1).copied().unwrap_or(1.0));
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(56)
            .y_label_area_size(72)
            .build_cartesian_2d(
                (lo..hi).log_scale().with_key_points(log_ticks(lo, hi)),
                0.0..top,
            )?;
        chart
            .configure_mesh()
            .y_labels(ticks.len())
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .x_label_formatter(&|x| format!("{x}"))
            .y_label_formatter(&|v| tick_label(*v, step))
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (s, (_, pts)) in self.series.iter().enumerate() {
            let colour = PALETTE[s % PALETTE.len()];
            let mut pts: Vec<(f64, f64)> = pts.iter().copied().filter(finite_point).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
        }
        Ok(())
    }
}
