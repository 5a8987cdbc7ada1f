//! The renderer's effects exist and have the predicted size: closed forms on flat
//! surfaces, shadows, parallax, inter-reflection, determinism, and class statistics.

use btf_core::{Btf, Direction, NoProgress, Sampling};
use btf_synth::{
    Class, ClassSource, HeightField, MaterialMaps, MaterialSpec, SensorNoise, Surface,
    SynthOptions, generate, material_maps, render_btf,
};

fn lambert(albedo: f32) -> Surface {
    Surface { albedo: [albedo; 3], specular: [0.0; 3], roughness: [0.5, 0.5], ..Surface::default() }
}

fn sampling(name: &str, dirs: &[(f64, f64)]) -> Sampling {
    Sampling::new(name, dirs.iter().map(|&(t, p)| Direction::from_degrees(t, p)).collect())
}

fn grey(btf: &Btf, x: usize, y: usize, l: usize, v: usize) -> f32 {
    (0..3).map(|c| btf.value(c, x, y, l, v)).sum::<f32>() / 3.0
}

#[test]
fn flat_lambertian_plane_is_albedo_over_pi_times_cosine() {
    // A flat plane at any height: every value is ρ/π·cos θ_i (no shadows, no bounce since
    // the horizon is flat: occlusion 0), in f32 arithmetic: a few ulps of values ≤ 0.3.
    let hf = HeightField::new(8, 8, 2, vec![0.7; 256]).unwrap();
    let maps = MaterialMaps::uniform(hf, lambert(0.6));
    let hemi = Sampling::by_name("hemi3x8").unwrap();
    let btf = render_btf(&maps, 4, 4, &hemi, &hemi, &SynthOptions::default(), &NoProgress).unwrap();
    for (l, d) in hemi.directions().iter().enumerate() {
        let expect = 0.6 / std::f32::consts::PI * d.vector()[2] as f32;
        for v in 0..hemi.len() {
            for c in 0..3 {
                let got = btf.value(c, 2, 1, l, v);
                assert!((got - expect).abs() < 1e-6, "light {l} view {v}: {got} vs {expect}");
            }
        }
    }
}

#[test]
fn flat_specular_plane_is_reciprocal() {
    // On a flat plane the value divided by cos θ_i is the BRDF, which for GGX with separable
    // Smith masking and Schlick Fresnel is symmetric in (l, v). f32 evaluation of products
    // of ~10 factors: relative 1e-5.
    let hf = HeightField::new(8, 8, 1, vec![0.0; 64]).unwrap();
    let surf = Surface {
        albedo: [0.2; 3],
        specular: [0.5, 0.3, 0.1],
        roughness: [0.2, 0.4],
        tangent: 0.3,
        ..Surface::default()
    };
    let maps = MaterialMaps::uniform(hf, surf);
    let hemi = Sampling::by_name("hemi2x6").unwrap();
    let btf = render_btf(&maps, 2, 2, &hemi, &hemi, &SynthOptions::default(), &NoProgress).unwrap();
    for a in 0..hemi.len() {
        for b in 0..hemi.len() {
            let (ca, cb) =
                (hemi.direction(a).vector()[2] as f32, hemi.direction(b).vector()[2] as f32);
            for c in 0..3 {
                let fab = btf.value(c, 0, 0, a, b) / ca;
                let fba = btf.value(c, 0, 0, b, a) / cb;
                assert!(
                    (fab - fba).abs() <= 1e-5 * fab.abs().max(1.0),
                    "pair {a},{b} channel {c}: {fab} vs {fba}"
                );
            }
        }
    }
}

#[test]
fn gravel_shadows_grow_toward_grazing_light() {
    // A texel is "shadowed" if it is less than half as bright as without cast shadows.
    let spec = MaterialSpec::new(Class::Gravel, 12, 24);
    let lights =
        sampling("lights", &[(0.0, 0.0), (30.0, 0.0), (45.0, 0.0), (60.0, 0.0), (75.0, 0.0)]);
    let views = sampling("views", &[(0.0, 0.0)]);
    let with = generate(&spec, &lights, &views, &SynthOptions::default(), &NoProgress).unwrap();
    let without =
        SynthOptions { shadows: false, interreflection: false, ..SynthOptions::default() };
    let bare = generate(&spec, &lights, &views, &without, &NoProgress).unwrap();
    let fraction: Vec<f64> = (0..lights.len())
        .map(|l| {
            let mut n = 0;
            for y in 0..24 {
                for x in 0..24 {
                    if grey(&with, x, y, l, 0) < 0.5 * grey(&bare, x, y, l, 0) {
                        n += 1;
                    }
                }
            }
            n as f64 / 576.0
        })
        .collect();
    assert!(fraction[0] < 0.02, "no cast shadows under the camera-side light: {fraction:?}");
    for w in fraction.windows(2) {
        assert!(w[1] >= w[0], "shadowed fraction must grow: {fraction:?}");
    }
    assert!(fraction[4] > 0.2 && fraction[4] > 4.0 * fraction[1].max(0.01), "{fraction:?}");
}

#[test]
fn shadows_fall_away_from_the_light() {
    // A ridge 4 texels high along y at x = 16, light from +x at 60° (elevation 30°): the
    // shadow lies on the −x side, as far as 4·tan 60° = 6.9 texels from the crest. Texels
    // 10–12 see the crest at elevations ≥ 33.5°, beyond the 2.5° penumbra.
    let (p, res) = (32usize, 2usize);
    let hf =
        HeightField::from_fn(p, p, res, |x, _| 4.0 * (-(x - 16.0).powi(2) / 2.0).exp()).unwrap();
    let maps = MaterialMaps::uniform(hf, lambert(0.5));
    let lights = sampling("l", &[(60.0, 0.0)]);
    let views = sampling("v", &[(0.0, 0.0)]);
    let opts = SynthOptions { interreflection: false, ..SynthOptions::default() };
    let btf = render_btf(&maps, p, p, &lights, &views, &opts, &NoProgress).unwrap();
    let flat = 0.5 / std::f32::consts::PI * 0.5;
    // Texels at y = 16: left of the bump (x = 10..13) dark, right (x = 19..22) lit or brighter.
    for x in 10..13 {
        assert!(grey(&btf, x, 16, 0, 0) < 0.2 * flat, "x {x} should be in shadow");
    }
    for x in 20..23 {
        assert!(grey(&btf, x, 16, 0, 0) > 0.9 * flat, "x {x} should be lit");
    }
    // Far from the bump everything is lit exactly like the flat plane.
    assert!((grey(&btf, 2, 2, 0, 0) - flat).abs() < 1e-4);
}

/// Centroid of `1 − value/max` (the dark blob) over the texture.
fn dark_centroid(btf: &Btf, l: usize, v: usize) -> (f64, f64) {
    let (w, h) = (btf.width(), btf.height());
    let max = (0..w * h).map(|t| grey(btf, t % w, t / w, l, v)).fold(0f32, f32::max);
    let (mut sx, mut sy, mut sw) = (0f64, 0f64, 0f64);
    for y in 0..h {
        for x in 0..w {
            let wgt = (1.0 - grey(btf, x, y, l, v) / max) as f64;
            sx += wgt * x as f64;
            sy += wgt * y as f64;
            sw += wgt;
        }
    }
    (sx / sw, sy / sw)
}

#[test]
fn parallax_shift_is_height_times_tangent() {
    // Two flat plateaus, at +1.5 (x < 16) and −1.5 texels (x ≥ 16), each carrying a dark
    // albedo blob; camera tilted to 60° toward +y. A point at height h appears at Error budget: nearest-grid-point shading quantises positions to half a
    // texel, averaged over 4 sub-samples and the blob's ~30 texels: 0.1 texel.
    let (p, res) = (32usize, 2usize);
    let height = |x: f32| if x < 16.0 { 1.5 } else { -1.5 };
    let hf = HeightField::from_fn(p, p, res, |x, _| height(x)).unwrap();
    let mut maps = MaterialMaps::uniform(hf, lambert(0.8));
    let n = p * res;
    for g in 0..n * n {
        let (x, y) = (((g % n) as f32 + 0.5) / res as f32, ((g / n) as f32 + 0.5) / res as f32);
        let cx = if x < 16.0 { 8.0 } else { 24.0 };
        let d2 = (x - cx).powi(2) + (y - 16.0).powi(2);
        let a = 0.8 - 0.7 * (-d2 / 4.0).exp();
        maps.surface[g].albedo = [a; 3];
    }
    let lights = sampling("l", &[(0.0, 0.0)]);
    let views = sampling("v", &[(0.0, 0.0), (60.0, 90.0)]);
    let opts = SynthOptions { shadows: false, interreflection: false, ..SynthOptions::default() };
    // Render each half separately so each centroid sees one blob: crop x 0..16 is the high
    // plateau; for the low one shift the maps by rendering the whole width and masking.
    let btf = render_btf(&maps, p, p, &lights, &views, &opts, &NoProgress).unwrap();
    let left = btf.crop(2, 4, 12, 24).unwrap();
    let right = btf.crop(18, 4, 12, 24).unwrap();
    let tan60 = 3f64.sqrt();
    for (part, h, x0) in [(&left, 1.5, 2.0), (&right, -1.5, 18.0)] {
        let (x_a, y_a) = dark_centroid(part, 0, 0);
        let (x_b, y_b) = dark_centroid(part, 0, 1);
        // Texel centres are at x + 0.5; the blob centre at 8.0 or 24.0, y 16.0.
        assert!((x_a + x0 + 0.5 - if h > 0.0 { 8.0 } else { 24.0 }).abs() < 0.1, "x {x_a}");
        assert!((y_a + 4.0 + 0.5 - 16.0).abs() < 0.1, "y {y_a}");
        assert!((x_b - x_a).abs() < 0.1, "no sideways shift: {x_a} → {x_b}");
        let shift = y_b - y_a;
        assert!(
            (shift + h * tan60).abs() < 0.15,
            "height {h}: shift {shift}, predicted {}",
            -h * tan60
        );
    }
}

#[test]
fn v_groove_is_brighter_with_interreflection() {
    // V-grooves with 45° walls (period 8 texels, depth 4), white-ish Lambertian, light from
    // the normal: the walls see each other, so the bounce must add light, and at most what
    // an infinite series of bounces between two walls facing at 90° could (factor 1/(1−ρ)).
    let (p, res) = (16usize, 2usize);
    let hf = HeightField::from_fn(p, p, res, |x, _| {
        let t = (x / 8.0).rem_euclid(1.0);
        4.0 * (2.0 * t - 1.0).abs()
    })
    .unwrap();
    let rho = 0.8;
    let maps = MaterialMaps::uniform(hf, lambert(rho));
    let lights = sampling("l", &[(0.0, 0.0), (30.0, 90.0)]);
    let views = sampling("v", &[(0.0, 0.0), (45.0, 90.0)]);
    let on =
        render_btf(&maps, p, p, &lights, &views, &SynthOptions::default(), &NoProgress).unwrap();
    let off = SynthOptions { interreflection: false, ..SynthOptions::default() };
    let off = render_btf(&maps, p, p, &lights, &views, &off, &NoProgress).unwrap();
    for l in 0..2 {
        for v in 0..2 {
            let mean = |b: &Btf| {
                (0..p * p).map(|t| grey(b, t % p, t / p, l, v) as f64).sum::<f64>() / (p * p) as f64
            };
            let (a, b) = (mean(&on), mean(&off));
            assert!(a > 1.1 * b, "light {l} view {v}: with bounce {a}, without {b}");
            assert!(
                a < b / (1.0 - rho as f64),
                "light {l} view {v}: bounce too strong: {a} vs {b}"
            );
        }
    }
    // The bottom of the groove gains relatively more than the rim.
    let gain = |x: usize| grey(&on, x, 3, 0, 0) / grey(&off, x, 3, 0, 0);
    assert!(gain(0) < gain(3), "rim gain {} vs groove gain {}", gain(0), gain(3));
}

#[test]
fn same_seed_same_bits_on_one_and_two_threads() {
    let spec = MaterialSpec::new(Class::Carpet, 5, 12).with_seed(7);
    let hemi = Sampling::by_name("hemi2x6").unwrap();
    let opts = SynthOptions {
        noise: Some(SensorNoise { shot: 1e-3, read: 1e-3, seed: 3 }),
        ..SynthOptions::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| generate(&spec, &hemi, &hemi, &opts, &NoProgress).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert!(
        a.data().iter().zip(b.data()).all(|(x, y)| x.to_bits() == y.to_bits()),
        "thread count changed the output"
    );
    // Another seed is another material; no noise differs only by the noise.
    let other = generate(&spec.with_seed(8), &hemi, &hemi, &opts, &NoProgress).unwrap();
    assert_ne!(a.data(), other.data());
    let quiet = generate(&spec, &hemi, &hemi, &SynthOptions::default(), &NoProgress).unwrap();
    let diff = a.data().iter().zip(quiet.data()).map(|(x, y)| (x - y) as f64).collect::<Vec<_>>();
    let rms = (diff.iter().map(|d| d * d).sum::<f64>() / diff.len() as f64).sqrt();
    // σ² = shot·v + read²: with values ~0.1, σ ≈ 0.01.
    assert!(rms > 1e-3 && rms < 0.05, "noise rms {rms}");
}

const FEATURES: usize = 9;
const MEMBERS: [usize; 5] = [1, 3, 4, 6, 8];

/// Per-material features: ln(height std), ln(height range), mean slope, albedo grey level, albedo contrast,
/// ln(mean F0), ln(roughness), anisotropy, and the correlation of height with albedo (a
/// print embossed in register, dark gaps between stones, …).
fn features(class: Class, index: usize) -> [f64; FEATURES] {
    let maps = material_maps(&MaterialSpec::new(class, index, 32), 1).unwrap();
    let h = maps.height.stats();
    let a = maps.albedo_stats();
    let heights = maps.height.data();
    let greys: Vec<f64> = maps
        .surface
        .iter()
        .map(|s| s.albedo.iter().map(|&v| v as f64).sum::<f64>() / 3.0)
        .collect();
    let cov =
        heights.iter().zip(&greys).map(|(&z, &g)| (z as f64 - h.mean) * (g - a.grey)).sum::<f64>()
            / greys.len() as f64;
    let corr = (cov / (h.std * a.std).max(1e-12)).abs();
    [
        h.std.ln(),
        ((h.max - h.min) as f64).ln(),
        h.mean_slope,
        a.grey,
        a.std / a.grey,
        a.specular.ln(),
        a.roughness.ln(),
        a.anisotropy,
        corr,
    ]
}

#[test]
fn classes_differ_in_relief_and_reflectance_statistics() {
    let members = MEMBERS;
    let stats: Vec<Vec<[f64; FEATURES]>> =
        Class::ALL.iter().map(|&c| members.iter().map(|&i| features(c, i)).collect()).collect();
    // Members of a class differ from one another…
    for (c, s) in Class::ALL.iter().zip(&stats) {
        assert!(s.windows(2).all(|w| w[0] != w[1]), "{c}: identical members");
    }
    // …but every pair of classes differs in the mean of some feature, by a Welch t
    // statistic above 4 (|Δmean| / √(s_a²/n + s_b²/n), n = 5 members each; 4 is far beyond
    // chance at these sample sizes, p < 0.01 two-sided even for 4 degrees of freedom).
    let mean_var = |s: &[[f64; FEATURES]], k: usize| {
        let m = s.iter().map(|f| f[k]).sum::<f64>() / s.len() as f64;
        let v = s.iter().map(|f| (f[k] - m).powi(2)).sum::<f64>() / (s.len() - 1) as f64;
        (m, v)
    };
    let n = members.len() as f64;
    let mut close = Vec::new();
    for a in 0..9 {
        for b in a + 1..9 {
            let t = (0..FEATURES)
                .map(|k| {
                    let (ma, va) = mean_var(&stats[a], k);
                    let (mb, vb) = mean_var(&stats[b], k);
                    (ma - mb).abs() / ((va + vb) / n).sqrt().max(1e-9)
                })
                .fold(0f64, f64::max);
            if t <= 4.0 {
                close.push(format!("{} and {}: largest t {t:.2}", Class::ALL[a], Class::ALL[b]));
            }
        }
    }
    assert!(close.is_empty(), "classes with indistinguishable statistics:\n{}", close.join("\n"));
    // The relief the hardness depends on: gravel and carpet stand several texels high.
    for (class, min_std) in [(Class::Gravel, 0.8), (Class::Carpet, 1.0)] {
        let maps = material_maps(&MaterialSpec::new(class, 12, 32), 1).unwrap();
        let s = maps.height.stats();
        assert!(s.std > min_std && s.max - s.min > 4.0, "{class}: relief {s:?}");
    }
}

#[test]
fn class_source_streams_named_members() {
    use btf_core::MaterialSource;
    let hemi = Sampling::by_name("hemi1x4").unwrap();
    let src = ClassSource::held_out(Class::WallTile, 4, hemi.clone(), hemi.clone());
    assert_eq!((src.len(), src.name(0).as_str()), (1, "wall-tile12"));
    let a = src.load(0).unwrap();
    let b = generate(
        &MaterialSpec::new(Class::WallTile, 12, 4),
        &hemi,
        &hemi,
        &SynthOptions::default(),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(a.data(), b.data());
    assert_eq!(Class::from_id("wall-tile").unwrap(), Class::WallTile);
    assert!(Class::from_id("plastic").is_err());
    assert_eq!(
        Class::ALL.map(|c| c.id()).join(" "),
        "carpet cloth gravel leather metal stone wall-tile wallpaper wood"
    );
}
