//! Tests of measurements: simulation and reordering, seeded noise, exr-dir round trips.

use btf_core::{Direction, Limits};
use btf_io::ExrDirOptions;

use super::*;

fn ramp() -> Btf {
    let s = Sampling::regular_hemisphere(2, 6);
    let mut btf =
        Btf::zeros(4, 3, Btf::rgb_names(), s.clone(), s, &btf_core::Limits::default()).unwrap();
    for (i, v) in btf.data_mut().iter_mut().enumerate() {
        *v = 0.05 + (i % 101) as f32 * 0.01;
    }
    btf
}

#[test]
fn simulate_picks_rows_and_reorders() {
    let btf = ramp();
    let pairs = vec![(3, 1), (0, 0), (5, 7)];
    let meas = Measurement::simulate(&btf, &pairs, None).unwrap();
    for c in 0..3 {
        for y in 0..3 {
            for x in 0..4 {
                for (i, &(l, v)) in pairs.iter().enumerate() {
                    assert_eq!(meas.channel(c)[[i, y * 4 + x]], btf.value(c, x, y, l, v));
                    assert_eq!(meas.texture(c, i)[[y, x]], btf.value(c, x, y, l, v));
                }
            }
        }
    }
    let re = meas.reordered(&[(5, 7), (3, 1)]).unwrap();
    assert_eq!(re.channel(2)[[0, 5]], meas.channel(2)[[2, 5]]);
    assert_eq!(re.channel(2)[[1, 5]], meas.channel(2)[[0, 5]]);
    assert!(matches!(meas.reordered(&[(1, 1)]), Err(Error::MissingPair { light: 1, view: 1 })));
    assert!(matches!(
        Measurement::simulate(&btf, &[(0, 0), (0, 0)], None),
        Err(Error::DuplicatePair { .. })
    ));
    assert!(matches!(
        Measurement::simulate(&btf, &[(99, 0)], None),
        Err(Error::PairOutOfRange { .. })
    ));
}

/// Noise statistics: with read noise σ only, the mean residual over N values is
/// within 5σ/√N of 0 and the variance within 5·√(2/N)·σ² of σ² (Gaussian sample
/// moments, 5 standard errors). Same seed → same values; another seed → different.
#[test]
fn noise_is_seeded_with_the_right_variance() {
    let btf = ramp();
    let pairs: Vec<(usize, usize)> =
        (0..btf.views().len()).flat_map(|v| (0..4).map(move |l| (l, v))).collect();
    let clean = Measurement::simulate(&btf, &pairs, None).unwrap();
    let sigma = 0.01;
    let noise = Noise { shot: 0.0, read: sigma, seed: 7 };
    let a = Measurement::simulate(&btf, &pairs, Some(&noise)).unwrap();
    let b = Measurement::simulate(&btf, &pairs, Some(&noise)).unwrap();
    assert_eq!(a, b);
    let c = Measurement::simulate(&btf, &pairs, Some(&Noise { seed: 8, ..noise })).unwrap();
    assert_ne!(a, c);
    let d: Vec<f64> = a.data().iter().zip(clean.data()).map(|(x, y)| f64::from(x - y)).collect();
    let nn = d.len() as f64;
    let mean = d.iter().sum::<f64>() / nn;
    let var = d.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / nn;
    assert!(mean.abs() < 5.0 * sigma / nn.sqrt(), "mean {mean}");
    assert!((var - sigma * sigma).abs() < 5.0 * (2.0 / nn).sqrt() * sigma * sigma, "var {var}");
    // Shot noise: the variance scales with the signal (values ≥ 0.05 here).
    let shot = Measurement::simulate(&btf, &pairs, Some(&Noise { shot: 1e-4, read: 0.0, seed: 1 }))
        .unwrap();
    let ratio: f64 = shot
        .data()
        .iter()
        .zip(clean.data())
        .map(|(x, y)| f64::from(x - y).powi(2) / (1e-4 * f64::from(*y)))
        .sum::<f64>()
        / nn;
    assert!((ratio - 1.0).abs() < 5.0 * (2.0 / nn).sqrt(), "normalised shot variance {ratio}");
}

#[test]
fn exr_dir_round_trip_and_direction_matching() {
    let btf = ramp();
    let pairs = vec![(2, 1), (0, 3), (10, 10)];
    let meas = Measurement::simulate(&btf, &pairs, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let manifest = meas.write_exr_dir(dir.path(), &ExrDirOptions::default()).unwrap();
    assert_eq!(manifest.entries.len(), 3);
    let (l, v) = (btf.lights().clone(), btf.views().clone());
    let back = Measurement::read_exr_dir(dir.path(), l.clone(), v.clone(), 2.0, &Limits::default())
        .unwrap();
    assert_eq!(back, meas, "f32 EXR round trip is exact");

    // Directions off by 0.5° still match; by 3° they name the image.
    let mut set = btf_io::read_exr_dir(dir.path(), &Limits::default()).unwrap();
    let tilt = |d: Direction, deg: f64| {
        let [t, p] = d.degrees();
        Direction::from_degrees(t + deg, p)
    };
    set.entries[1].light = tilt(set.entries[1].light, 0.5);
    let ok = Measurement::from_measured_set(&set, l.clone(), v.clone(), 2.0).unwrap();
    assert_eq!(ok.pairs(), meas.pairs());
    set.entries[1].view = tilt(set.entries[1].view, 3.0);
    let err = Measurement::from_measured_set(&set, l.clone(), v.clone(), 2.0).unwrap_err();
    assert!(matches!(&err, Error::UnmatchedDirection { which: "view", .. }));
    assert!(err.to_string().contains(&set.entries[1].file), "{err}");
    set.entries[1] = set.entries[0].clone();
    set.entries[1].file = "copy.exr".into();
    let err = Measurement::from_measured_set(&set, l, v, 2.0).unwrap_err();
    assert!(
        err.to_string().contains("copy.exr") && err.to_string().contains(&set.entries[0].file),
        "{err}"
    );
}
