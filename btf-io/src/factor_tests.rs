//! Tests of [`crate::read_dfmf_factors`] and [`crate::FileSource::load_factors`]: the factors
//! come back as written (f16 rounding), their product is what the dense reader decodes.

use btf_color::ColorModel;
use half::f16;
use ndarray::{Array1, Array2, ArrayView2, ShapeBuilder};

use crate::{
    Btf, ChannelFactors, Crop, DfmfFactors, Error, FileSource, Format, Limits, MaterialSource,
    Metadata, ReadOptions, Sampling, WriteOptions, read, read_dfmf_factors, write,
    write_dfmf_factors,
};

const F32_EPS: f64 = f32::EPSILON as f64;

/// SplitMix64, uniform in `[lo, hi)`.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// 7 lights × 4 views (nV ≠ nL on purpose), 5×4 texels.
fn samplings() -> (Sampling, Sampling) {
    (Sampling::regular_hemisphere(1, 6), Sampling::regular_hemisphere(1, 3))
}

/// Random model-11 factors with `K_c` = 5, 3, 2: `|U| ≤ 0.3`, `|SxV| ≤ 1`.
fn random_factors(w: usize, h: usize, seed: u64) -> DfmfFactors {
    let (lights, views) = samplings();
    let n = lights.len() * views.len();
    let mut rng = Rng(seed);
    let planes = [5usize, 3, 2]
        .iter()
        .map(|&k| ChannelFactors {
            s: Array1::from_shape_fn(k, |i| 4.0 / (i + 1) as f32),
            u: Array2::from_shape_fn((n, k).f(), |_| rng.uniform(-0.3, 0.3) as f32),
            sxv: Array2::from_shape_fn((w * h, k).f(), |_| rng.uniform(-1.0, 1.0) as f32),
        })
        .collect();
    DfmfFactors {
        width: w,
        height: h,
        channels: Btf::rgb_names(),
        lights,
        views,
        metadata: Metadata { measurement_setup: "test".into(), ..Metadata::default() },
        color_model: ColorModel::YlogUdivYVdivY,
        planes,
    }
}

fn f16_round(a: ArrayView2<'_, f32>) -> Array2<f32> {
    a.mapv(|x| f16::from_f32(x).to_f32())
}

/// `U·SxVᵀ` in f64.
fn product(p: &ChannelFactors) -> Array2<f64> {
    p.u.mapv(f64::from).dot(&p.sxv.mapv(f64::from).t())
}

#[test]
fn factors_round_trip_at_f16_precision_and_multiply_to_the_dense_decode() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.btf");
    let f = random_factors(5, 4, 1);
    write_dfmf_factors(&path, &f).unwrap();
    let back = read_dfmf_factors(&path, &ReadOptions::default()).unwrap();
    assert_eq!((back.width, back.height), (5, 4));
    assert_eq!(back.channels, f.channels);
    assert!(back.lights.same_directions(&f.lights, 1e-6));
    assert!(back.views.same_directions(&f.views, 1e-6));
    assert_eq!(back.metadata.measurement_setup, "test");
    assert_eq!(back.color_model, ColorModel::YlogUdivYVdivY);
    assert_eq!(back.planes.len(), 3);
    for (a, b) in f.planes.iter().zip(&back.planes) {
        // f16 → f32 is exact, so the planes are exactly the f16-rounded written ones.
        assert_eq!(b.u, f16_round(a.u.view()));
        assert_eq!(b.sxv, f16_round(a.sxv.view()));
        assert_eq!(b.s, a.s.mapv(|x| f16::from_f32(x).to_f32()));
        assert!(b.u.t().is_standard_layout() && b.sxv.t().is_standard_layout());
    }
    // The raw dense decode is the product (f32 GEMM of K ≤ 5 terms of size ≤ 0.3: error
    // ≤ 5·0.3·2ε), and the RGB decode, encoded again, is the same model-11 data.
    let raw = read(&path, &ReadOptions { raw: true, ..ReadOptions::default() }).unwrap();
    let mut rgb = read(&path, &ReadOptions::default()).unwrap();
    rgb.encode_model11().unwrap();
    for (c, p) in back.planes.iter().enumerate() {
        let want = product(p);
        let k = p.s.len() as f64;
        for ((&w, &r), &e) in
            want.iter().zip(raw.channel_matrix(c).iter()).zip(rgb.channel_matrix(c).iter())
        {
            assert!((f64::from(r) - w).abs() <= k * 0.3 * 2.0 * F32_EPS, "raw {r} vs {w}");
            // Decode + encode in f32: exp/ln and the two 3×3 YUV matrices (entries ≤ 2.04,
            // three terms) each add a few ulps of `Y + ε` to U and V, i.e. a few ε relative
            // to the chroma ratios; |d| ≤ 1.5 here, so 64ε·(1 + |d|) bounds it with margin.
            assert!((f64::from(e) - w).abs() <= 64.0 * F32_EPS * (1.0 + w.abs()), "{e} vs {w}");
        }
    }
}

#[test]
fn crop_selection_and_components_pick_rows_and_columns() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.btf");
    let f = random_factors(5, 4, 2);
    write_dfmf_factors(&path, &f).unwrap();
    let full = read_dfmf_factors(&path, &ReadOptions::default()).unwrap();
    let (lights, views) = (vec![2usize, 0, 5], vec![3usize, 1]);
    let options = ReadOptions {
        crop: Some(Crop { x: 1, y: 1, width: 3, height: 2 }),
        components: Some(2),
        lights: Some(lights.clone()),
        views: Some(views.clone()),
        ..ReadOptions::default()
    };
    let part = read_dfmf_factors(&path, &options).unwrap();
    assert_eq!((part.width, part.height), (3, 2));
    assert_eq!((part.lights.len(), part.views.len()), (3, 2));
    let nl = f.lights.len();
    for (a, b) in full.planes.iter().zip(&part.planes) {
        let k = a.s.len().min(2);
        assert_eq!(b.u.dim(), (6, k));
        assert_eq!(b.sxv.dim(), (6, k));
        assert_eq!(b.s.len(), k);
        for (vi, &v) in views.iter().enumerate() {
            for (li, &l) in lights.iter().enumerate() {
                for j in 0..k {
                    assert_eq!(b.u[[vi * 3 + li, j]], a.u[[v * nl + l, j]]);
                }
            }
        }
        for y in 0..2 {
            for x in 0..3 {
                for j in 0..k {
                    assert_eq!(b.sxv[[y * 3 + x, j]], a.sxv[[(y + 1) * 5 + x + 1, j]]);
                }
            }
        }
    }
    // The dense read with the same options is the product of the partial factors.
    let raw = read(&path, &ReadOptions { raw: true, ..options }).unwrap();
    for (c, p) in part.planes.iter().enumerate() {
        for (&w, &r) in product(p).iter().zip(raw.channel_matrix(c).iter()) {
            assert!((f64::from(r) - w).abs() <= 2.0 * 0.3 * 2.0 * F32_EPS, "{r} vs {w}");
        }
    }
}

/// A random linear-RGB BTF in [0.05, 1).
fn random_rgb(w: usize, h: usize, seed: u64) -> Btf {
    let (l, v) = samplings();
    let mut btf = Btf::zeros(w, h, Btf::rgb_names(), l, v, &Limits::default()).unwrap();
    let mut rng = Rng(seed);
    for x in btf.data_mut() {
        *x = rng.uniform(0.05, 1.0) as f32;
    }
    btf
}

#[test]
fn fmf_factors_are_per_channel_rows_of_the_one_matrix() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.fmf");
    let btf = random_rgb(4, 3, 3);
    write(&path, &btf, &WriteOptions { format: Format::Fmf, components: Some(4) }).unwrap();
    let f = read_dfmf_factors(&path, &ReadOptions::default()).unwrap();
    assert_eq!(f.color_model, ColorModel::Rgb);
    assert_eq!(f.planes.len(), 3);
    let raw = read(&path, &ReadOptions { raw: true, ..ReadOptions::default() }).unwrap();
    for (c, p) in f.planes.iter().enumerate() {
        assert_eq!(p.u.dim(), (28, 4));
        assert_eq!(p.sxv.dim(), (12, 4));
        let scale = p.u.iter().fold(0f32, |m, x| m.max(x.abs()))
            * p.sxv.iter().fold(0f32, |m, x| m.max(x.abs()));
        for (&w, &r) in product(p).iter().zip(raw.channel_matrix(c).iter()) {
            // f32 GEMM of 4 products of magnitude ≤ scale.
            assert!((f64::from(r) - w).abs() <= 4.0 * f64::from(scale) * 2.0 * F32_EPS);
        }
    }
    // With the dynamic-range-reduction field set (patched into the file: it sits 29 bytes
    // before the planes, docs/formats.md §5.1) the same factors decode with colour model 12.
    let mut bytes = std::fs::read(&path).unwrap();
    let planes_bytes = 2 * (4 + 3 * 28 * 4 + 12 * 4);
    let at = bytes.len() - planes_bytes - 17 - 8 - 4;
    assert_eq!(&bytes[at..at + 4], &[0, 0, 0, 0]);
    bytes[at] = 1;
    let log_path = dir.path().join("log.fmf");
    std::fs::write(&log_path, &bytes).unwrap();
    assert!(crate::inspect(&log_path).unwrap().log_range);
    let g = read_dfmf_factors(&log_path, &ReadOptions::default()).unwrap();
    assert_eq!(g.color_model, ColorModel::SimpleLog);
    assert_eq!(g.planes[1].u, f.planes[1].u);
    // Neither is offered as model-11 factors.
    let source = FileSource::new(vec![path, log_path], ReadOptions::default());
    assert!(source.load_factors(0).unwrap().is_none());
    assert!(source.load_factors(1).unwrap().is_none());
}

#[test]
fn file_source_offers_factors_only_for_model11_without_cosine() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.btf");
    let cosine = dir.path().join("cosine.btf");
    let bdi = dir.path().join("m.bdi");
    let spectral = dir.path().join("spectral.btf");
    let mut btf = random_rgb(4, 3, 4);
    write(&plain, &btf, &WriteOptions::new(Format::Dfmf)).unwrap();
    write(&bdi, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
    btf.metadata.cosine = true;
    write(&cosine, &btf, &WriteOptions::new(Format::Dfmf)).unwrap();
    let (l, v) = samplings();
    let four = Btf::from_data(
        2,
        2,
        (0..4).map(|c| format!("{}", 400 + 50 * c)).collect(),
        l,
        v,
        vec![0.5; 4 * 4 * 28],
    )
    .unwrap();
    write(&spectral, &four, &WriteOptions::new(Format::Dfmf)).unwrap();
    let paths = vec![plain, cosine, bdi, spectral];
    let source = FileSource::new(paths.clone(), ReadOptions::default());
    let f = source.load_factors(0).unwrap().expect("model 11, no cosine");
    assert_eq!(f.planes[0].u.dim(), (28, 12));
    for i in 1..4 {
        assert!(source.load_factors(i).unwrap().is_none(), "file {i}");
    }
    // Raw reads do not divide by the cosine, so its stored channels are what `load` gives.
    let raw = FileSource::new(paths, ReadOptions { raw: true, ..ReadOptions::default() });
    assert!(raw.load_factors(1).unwrap().is_some());
    assert!(raw.load_factors(3).unwrap().is_none());
}

#[test]
fn bad_requests_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.btf");
    let bdi = dir.path().join("m.bdi");
    let btf = random_rgb(4, 3, 5);
    write(&path, &btf, &WriteOptions::new(Format::Dfmf)).unwrap();
    write(&bdi, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
    let err = read_dfmf_factors(&bdi, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, Error::Unsupported { .. }), "{err}");
    assert!(err.to_string().contains("m.bdi"), "{err}");
    let bad = [
        ReadOptions { components: Some(0), ..ReadOptions::default() },
        ReadOptions {
            crop: Some(Crop { x: 2, y: 0, width: 3, height: 1 }),
            ..ReadOptions::default()
        },
        ReadOptions { lights: Some(vec![7]), ..ReadOptions::default() },
    ];
    for options in bad {
        let err = read_dfmf_factors(&path, &options).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
        assert!(err.to_string().contains("m.btf"), "{err}");
    }
    // U is 28×12 f32 = 1344 bytes: a 1 KB limit refuses it before allocating.
    let small = ReadOptions { limits: Limits { max_bytes: 1024 }, ..ReadOptions::default() };
    let err = read_dfmf_factors(&path, &small).unwrap_err();
    assert!(matches!(err, Error::TooLarge { .. }), "{err}");
    assert!(err.to_string().contains("m.btf"), "{err}");
}

/// A DFMF in the transposed orientation (docs/formats.md §4: `U` holds texels, `SxV` direction
/// pairs) gives the same factors, in the standard orientation.
#[test]
fn transposed_files_give_standard_factors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("std.btf");
    let f = random_factors(5, 4, 6);
    write_dfmf_factors(&path, &f).unwrap();
    let b = std::fs::read(&path).unwrap();
    let (n, m) = (28usize, 20usize);
    let sizes: Vec<usize> = f.planes.iter().map(|p| 13 + 2 * (p.s.len() * (1 + n + m))).collect();
    let channels_at = b.len() - sizes.iter().sum::<usize>();
    let mut t = b[..channels_at].to_vec();
    let mut at = channels_at;
    for (p, size) in f.planes.iter().zip(&sizes) {
        let k = p.s.len();
        t.push(2);
        t.extend_from_slice(&(k as u32).to_le_bytes());
        t.extend_from_slice(&(m as u32).to_le_bytes());
        t.extend_from_slice(&(n as u32).to_le_bytes());
        let s = at + 13;
        let u = s + 2 * k;
        let sxv = u + 2 * n * k;
        t.extend_from_slice(&b[s..u]);
        t.extend_from_slice(&b[sxv..sxv + 2 * m * k]); // the texel factor first
        t.extend_from_slice(&b[u..sxv]);
        at += size;
    }
    let tpath = dir.path().join("transposed.btf");
    std::fs::write(&tpath, &t).unwrap();
    let options = ReadOptions {
        crop: Some(Crop { x: 1, y: 2, width: 3, height: 2 }),
        views: Some(vec![2, 0]),
        ..ReadOptions::default()
    };
    for o in [ReadOptions::default(), options] {
        let a = read_dfmf_factors(&path, &o).unwrap();
        let b = read_dfmf_factors(&tpath, &o).unwrap();
        for (x, y) in a.planes.iter().zip(&b.planes) {
            assert_eq!((&x.s, &x.u, &x.sxv), (&y.s, &y.u, &y.sxv));
        }
    }
}
