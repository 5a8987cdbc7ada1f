//! Tests of the pictures: labels and sizes of the charts and figures, figure 4's order.

use std::path::Path;

use btf_core::Sampling;

use super::charts::BarChart;
use super::figure4::{caption, rank};
use super::{plot_difference, plot_errors, plot_lines, plot_samples};
use crate::plot::{Figure, PALETTE, heat};

/// The trimmed contents of an SVG's `<text>` elements.
fn svg_texts(path: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap();
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..t.find("</text>")?];
            Some(body.trim().to_string())
        })
        .collect()
}

#[test]
fn charts_carry_unicode_labels_and_have_the_stated_size() {
    let dir = tempfile::tempdir().unwrap();
    let (svg, png) = (dir.path().join("bars.svg"), dir.path().join("bars.png"));
    let classes = vec!["gravel".to_string(), "cloth".to_string()];
    let series = vec![
        ("ABRDF θ-map".to_string(), vec![8.6, 34.3]),
        ("ABTF".to_string(), vec![f64::NAN, 12.0]),
    ];
    plot_errors(&svg, &png, "Error × 100 at θ = 45°", "log Y error (%)", &classes, &series)
        .unwrap();
    let texts = svg_texts(&svg);
    for label in ["Error × 100 at θ = 45°", "ABRDF θ-map", "log Y error (%)", "gravel", "cloth"]
    {
        assert!(texts.iter().any(|t| t == label), "{label} missing from the SVG: {texts:?}");
    }
    let ticks: Vec<&str> =
        texts.iter().map(String::as_str).filter(|t| t.parse::<f64>().is_ok()).collect();
    assert_eq!(ticks, ["0", "10", "20", "30", "40"], "round ticks up to the maximum 34.3");
    let img = image::open(&png).unwrap();
    assert_eq!(
        (img.width(), img.height()),
        BarChart { title: "", y_label: "", classes: &classes, series: &series }.size()
    );
    // Not blank: the bars' colours are drawn.
    let rgb = img.to_rgb8();
    let c = PALETTE[0];
    assert!(rgb.pixels().any(|p| p.0 == [c.0, c.1, c.2]));

    let (svg, png) = (dir.path().join("lines.svg"), dir.path().join("lines.png"));
    let series = vec![("φ sweep".to_string(), vec![(40.0, 30.0), (80.0, 20.0), (400.0, 9.0)])];
    plot_lines(&svg, &png, "Sweep", "pairs measured", "error (%)", &series).unwrap();
    let texts = svg_texts(&svg);
    for label in ["φ sweep", "pairs measured", "50", "100", "200", "30"] {
        assert!(texts.iter().any(|t| t == label), "{label} missing from the SVG: {texts:?}");
    }
    assert_eq!(image::image_dimensions(&png).unwrap(), (1100, 520));
}

#[test]
fn sample_plot_labels_lights_cameras_and_the_marker_scale() {
    let dir = tempfile::tempdir().unwrap();
    let (svg, png) = (dir.path().join("s.svg"), dir.path().join("s.png"));
    let s = Sampling::regular_hemisphere(3, 8);
    let pairs = [(0, 0), (0, 1), (0, 2), (5, 2)];
    plot_samples(Some(&svg), Some(&png), "pmap on hemi3x8", &pairs, &s, &s).unwrap();
    let text = svg_texts(&svg).join("\n");
    for label in ["lights (2 of", "cameras (3 of", "θ = 30°", "φ = 90°", "marker area ∝", "4 pairs"]
    {
        assert!(text.contains(label), "{label} missing from the SVG: {text}");
    }
    assert_eq!(image::image_dimensions(&png).unwrap(), (1000, 600));
    assert!(plot_samples(Some(&svg), None, "", &[(99, 0)], &s, &s).is_err());
}

#[test]
fn difference_images_are_enlarged_and_carry_a_colour_bar() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.png");
    let map = ndarray::Array2::from_shape_fn((12, 12), |(y, x)| (x + y) as f32 * 0.003);
    plot_difference(&path, &map, 0.05, "|Δ| at θ_l = 45°").unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    // 12 texels × 22 = 264 ≥ 256 pixels, plus the colour bar's column.
    assert!(img.width() >= 264 + 120 && img.height() >= 264);
    // The top of the bar's colours (viridis yellow) appears: the bar is drawn.
    let top = heat(1.0, 1.0);
    assert!(img.pixels().any(|p| p.0 == top));
}

#[test]
fn figure4_order_is_the_papers() {
    let mut labels = ["abtf-pmap5", "abrdf-alg1", "abtf-alg1", "abrdf-pmap5"];
    labels.sort_by_key(|l| rank(l));
    assert_eq!(labels, ["abrdf-pmap5", "abrdf-alg1", "abtf-alg1", "abtf-pmap5"]);
    assert_eq!(caption("abrdf-alg1"), "ABRDF optimised");
    assert_eq!(caption("abtf-pmap5"), "ABTF pmap5");
}
