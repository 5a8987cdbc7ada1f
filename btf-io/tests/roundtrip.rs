//! Write → read round trips of every Bonn format, crop-on-read, component truncation, the
//! header fields, and the byte layout of docs/formats.md §15.

mod common;

use btf_io::{
    Btf, ChannelFactors, Crop, DfmfFactors, Format, Limits, Metadata, ReadOptions, Sampling,
    WriteOptions, inspect, read, write, write_dfmf_factors,
};
use common::{Rng, abrdf_norm, low_rank, random_btf, small_samplings};
use half::f16;
use ndarray::{Array1, Array2, ShapeBuilder};

const F16_HALF_ULP: f64 = 1.0 / 2048.0; // 2^-11: relative rounding of a normal f16
const F16_SUBNORMAL_STEP: f64 = 1.0 / 33_554_432.0; // 2^-25: half the f16 subnormal spacing
const F32_EPS: f64 = f32::EPSILON as f64;

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn opts(crop: Option<Crop>, components: Option<usize>, raw: bool) -> ReadOptions {
    ReadOptions { crop, components, raw, ..ReadOptions::default() }
}

fn model11_names() -> Vec<String> {
    vec!["log_y".into(), "u_over_y".into(), "v_over_y".into()]
}

// ------------------------------------------------------------------------------------ BDI

#[test]
fn bdi_round_trip_is_f16_rounding() {
    let (l, v) = small_samplings();
    // H = 7 is not a multiple of the 4 scan lines per chunk: the last chunk is short.
    let mut btf = random_btf(5, 7, 3, l, v, -0.5, 3000.0, 1);
    btf.data_mut()[3] = 1e-6; // an f16 subnormal
    btf.metadata = Metadata {
        measurement_setup: "dome 1".into(),
        image_sensor: "s".repeat(100),
        light_source: "LED".into(),
        ppmm: 12.5,
        rgb_scale: [1.0, 0.9, 1.1],
        cosine: false,
        xml: "<measurement id=\"7\"/>".into(),
    };
    let dir = tmp();
    let path = dir.path().join("a.bdi");
    write(&path, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
    let back = read(&path, &ReadOptions::default()).unwrap();
    assert_eq!((back.width(), back.height()), (5, 7));
    assert_eq!(back.channel_names(), btf.channel_names());
    for (a, b) in back.data().iter().zip(btf.data()) {
        // Independent truth: the half crate's round-to-nearest-even conversion.
        assert_eq!(*a, f16::from_f32(*b).to_f32());
    }
    // Direction angles go through f32: θ and φ each round by 2^-24 relative, ≤ 3e-7 rad.
    assert!(back.lights().same_directions(btf.lights(), 1e-6));
    assert!(back.views().same_directions(btf.views(), 1e-6));
    let mut expect = btf.metadata.clone();
    expect.image_sensor = "s".repeat(79);
    assert_eq!(back.metadata, expect);

    let info = inspect(&path).unwrap();
    assert_eq!(info.format, Format::Bdi);
    assert_eq!(info.signature.as_deref(), Some("!BDIF06R2!"));
    assert_eq!((info.meta_version, info.compression, info.rotations), (4, Some(0), 0));
    assert_eq!(info.components, None);
    assert_eq!(info.stored_texels, 35);
    assert_eq!(btf_io::detect(&path).unwrap(), Format::Bdi);
}

#[test]
fn bdi_crop_on_read_equals_crop_after_read() {
    let (l, v) = small_samplings();
    let btf = random_btf(9, 10, 4, l, v, 0.0, 1.0, 2);
    let dir = tmp();
    let path = dir.path().join("b.bdi");
    write(&path, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
    let full = read(&path, &ReadOptions::default()).unwrap();
    for crop in [
        Crop { x: 2, y: 3, width: 5, height: 6 },
        Crop { x: 8, y: 9, width: 1, height: 1 },
        Crop::full(9, 10),
    ] {
        let a = read(&path, &opts(Some(crop), None, false)).unwrap();
        let b = full.crop(crop.x, crop.y, crop.width, crop.height).unwrap();
        assert_eq!(a, b, "{crop:?}");
    }
    let err = read(&path, &opts(Some(Crop { x: 5, y: 0, width: 5, height: 1 }), None, false))
        .unwrap_err();
    assert!(matches!(err, btf_io::Error::InvalidParameter { .. }), "{err}");
}

/// Offsets of a BDI written by this crate, from docs/formats.md §7.
fn bdi_layout(bytes: &[u8], w: usize, h: usize) -> (usize, usize) {
    let meta = u32::from_le_bytes(bytes[10..14].try_into().unwrap()) as usize;
    let s = 10 + meta;
    let nv = u32::from_le_bytes(bytes[s..s + 4].try_into().unwrap()) as usize;
    let nl = u32::from_le_bytes(bytes[s + 12..s + 16].try_into().unwrap()) as usize;
    let after_size = s + 4 + nv * (12 + 8 * nl) + 8;
    (after_size, after_size + 4 + 1 + w * h + 4) // (nS offset, first chunk)
}

#[test]
fn bdi_sparse_compression_2_reads_masked_texels() {
    let (l, v) = small_samplings();
    let (w, h) = (6, 5);
    let btf = random_btf(w, h, 3, l, v, 0.1, 2.0, 3);
    let dir = tmp();
    let full_path = dir.path().join("full.bdi");
    write(&full_path, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
    let bytes = std::fs::read(&full_path).unwrap();
    let (ns_at, chunks_at) = bdi_layout(&bytes, w, h);
    let e = btf.channel_count() * btf.pairs();
    let per_chunk = 4 * w;
    let abrdf = |t: usize| {
        let at =
            chunks_at + (t / per_chunk) * (4 + per_chunk * e * 2) + 4 + (t % per_chunk) * e * 2;
        &bytes[at..at + e * 2]
    };
    // Mask byte y·W + x; every third texel missing.
    let mask: Vec<u8> = (0..w * h).map(|t| u8::from(t % 3 != 1)).collect();
    let stored: Vec<usize> = (0..w * h).filter(|&t| mask[t] == 1).collect();
    let mut sparse = bytes[..ns_at + 4].to_vec();
    sparse.push(2);
    sparse.extend_from_slice(&mask);
    sparse.extend_from_slice(&0u32.to_le_bytes());
    for chunk in stored.chunks(per_chunk) {
        sparse.extend_from_slice(&((chunk.len() * e * 2) as u32).to_le_bytes());
        for &t in chunk {
            sparse.extend_from_slice(abrdf(t));
        }
    }
    let sparse_path = dir.path().join("sparse.bdi");
    std::fs::write(&sparse_path, &sparse).unwrap();

    let full = read(&full_path, &ReadOptions::default()).unwrap();
    let mut expect = full.clone();
    for t in (0..w * h).filter(|&t| mask[t] == 0) {
        for c in 0..3 {
            expect.abrdf_mut(c, t % w, t / w).fill(0.0);
        }
    }
    assert_eq!(read(&sparse_path, &ReadOptions::default()).unwrap(), expect);
    let crop = Crop { x: 1, y: 1, width: 4, height: 3 };
    assert_eq!(
        read(&sparse_path, &opts(Some(crop), None, false)).unwrap(),
        expect.crop(1, 1, 4, 3).unwrap()
    );
    let info = inspect(&sparse_path).unwrap();
    assert_eq!((info.compression, info.stored_texels), (Some(2), stored.len()));
}

#[test]
fn bdi_cosine_flag_divides_by_light_z() {
    let (l, v) = small_samplings();
    let mut btf = random_btf(3, 2, 3, l, v, 0.0, 1.0, 4);
    btf.metadata.cosine = true;
    let dir = tmp();
    let path = dir.path().join("cos.bdi");
    write(&path, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
    let back = read(&path, &ReadOptions::default()).unwrap();
    assert!(!back.metadata.cosine, "the returned data no longer include the cosine");
    let raw = read(&path, &opts(None, None, true)).unwrap();
    assert!(raw.metadata.cosine);
    let nl = btf.lights().len();
    for c in 0..3 {
        for (((p, _), a), r) in
            back.channel_matrix(c).indexed_iter().zip(raw.channel_matrix(c).iter())
        {
            let z = btf.lights().direction(p % nl).vector()[2];
            // One f32 multiplication by the rounded 1/z: two roundings of 2^-24.
            let expect = *r as f64 / z;
            assert!((*a as f64 - expect).abs() <= 2.0 * F32_EPS * expect.abs(), "{a} vs {expect}");
        }
    }
}

#[test]
fn bdi_refuses_values_beyond_f16() {
    let (l, v) = small_samplings();
    let mut btf = random_btf(2, 2, 3, l, v, 0.0, 1.0, 5);
    btf.data_mut()[7] = 1e6;
    let dir = tmp();
    let path = dir.path().join("big.bdi");
    let err = write(&path, &btf, &WriteOptions::new(Format::Bdi)).unwrap_err();
    assert!(
        matches!(err, btf_io::Error::InvalidParameter { ref reason, .. } if reason.contains("f16")),
        "{err}"
    );
    assert!(!path.exists());
}

// ----------------------------------------------------------------------------------- DFMF

/// Model-11 data of exact rank ≤ 2 per channel (offset + one product), in the ranges of
/// real materials: `ln(Y+ε)` in [−4, −2], chroma ratios within ±0.2.
fn model11_low_rank(w: usize, h: usize, seed: u64) -> Btf {
    let (l, v) = small_samplings();
    let (n, m) = (l.len() * v.len(), w * h);
    let mut data = Vec::new();
    for (c, (offset, scale)) in [(-3.0, 1.0), (0.05, 0.1), (-0.03, 0.15)].into_iter().enumerate() {
        data.extend(
            low_rank(n, m, offset, &[scale], seed + c as u64).into_iter().map(|x| x as f32),
        );
    }
    Btf::from_data(w, h, model11_names(), l, v, data).unwrap()
}

/// Bound on a decoded value of a channel stored as truncated-SVD f16 planes, for a texel
/// whose (decorrelated) ABRDF has norm `norm` with `k` components kept:
/// `d = Σ_k U_pk SxV_tk`, each factor rounded to f16 (relative 2^-11, or 2^-25 absolute
/// when subnormal), so `|Δd| ≤ (2·2^-11 + 2^-22)·Σ|U_pk||SxV_tk| + 2^-25·Σ|SxV_tk|`;
/// Cauchy–Schwarz with `‖U_p‖ ≤ 1` (orthonormal columns) and `‖SxV_t‖ ≤ ‖b_t‖` bounds
/// both sums by `‖b_t‖` (times `√k` for the second); the f32 product adds `k·2^-24`
/// relative; `extra` covers what was lost before the factorisation.
fn factor_tolerance(norm: f64, k: usize, extra: f64) -> f64 {
    (2.0 * F16_HALF_ULP
        + F16_HALF_ULP * F16_HALF_ULP
        + F16_SUBNORMAL_STEP * (k as f64).sqrt()
        + k as f64 * F32_EPS)
        * norm
        + extra
}

#[test]
#[allow(clippy::needless_range_loop)] // pair and channel indices address several arrays
fn dfmf_round_trip_of_exactly_low_rank_data() {
    let d = model11_low_rank(7, 5, 10);
    let mut rgb = d.clone();
    rgb.decode_model11().unwrap();
    let dir = tmp();
    let path = dir.path().join("a.btf");
    write(&path, &rgb, &WriteOptions { format: Format::Dfmf, components: Some(2) }).unwrap();
    let info = inspect(&path).unwrap();
    assert_eq!(
        (info.format, info.color_model, info.components.clone()),
        (Format::Dfmf, Some(11), Some(vec![2, 2, 2]))
    );
    assert_eq!(info.scalar_bytes, Some(vec![2, 2, 2]));
    assert_eq!(info.channels, Btf::rgb_names());

    // Raw: the decorrelated channels against the rank-2 truth. The writer re-encodes the
    // f32 RGB it gets: with Y ≥ e^-4 that moves d by ≤ 3.5·2^-24·|rgb|/Y ≈ 4e-7 (2e-6 kept).
    let raw = read(&path, &opts(None, None, true)).unwrap();
    assert_eq!(raw.channel_names(), model11_names().as_slice());
    let mut tol_d = vec![0.0; 3 * d.texels()];
    for c in 0..3 {
        for t in 0..d.texels() {
            let (x, y) = (t % d.width(), t / d.width());
            let tol = factor_tolerance(abrdf_norm(d.abrdf(c, x, y)), 2, 2e-6);
            tol_d[c * d.texels() + t] = tol;
            for (a, b) in raw.abrdf(c, x, y).iter().zip(d.abrdf(c, x, y)) {
                assert!(
                    ((a - b) as f64).abs() <= tol,
                    "channel {c} texel {t}: {a} vs {b} (tol {tol})"
                );
            }
        }
    }

    // RGB: propagate the bound through the exact inverse of model 11:
    // ΔY ≤ e^{d0}(e^{δ0} − 1), ΔU ≤ e^{d0}(|d1|(e^{δ0} − 1) + δ1·e^{δ0}), same for V,
    // ΔRGB_i ≤ Σ_j |M_ij|·ΔYUV_j, plus the f32 decode's own 4·2^-24 relative.
    let back = read(&path, &ReadOptions::default()).unwrap();
    assert_eq!(back.channel_names(), Btf::rgb_names().as_slice());
    let m = btf_color::YUV_TO_RGB;
    let n = d.pairs();
    for t in 0..d.texels() {
        let (x, y) = (t % d.width(), t / d.width());
        let dt: Vec<&[f32]> = (0..3).map(|c| d.abrdf(c, x, y)).collect();
        for p in 0..n {
            let e0 = (dt[0][p] as f64).exp();
            let (d0, d1, d2) = (tol_d[t], tol_d[d.texels() + t], tol_d[2 * d.texels() + t]);
            let dyuv = [
                e0 * d0.exp_m1(),
                e0 * ((dt[1][p] as f64).abs() * d0.exp_m1() + d1 * d0.exp()),
                e0 * ((dt[2][p] as f64).abs() * d0.exp_m1() + d2 * d0.exp()),
            ];
            for i in 0..3 {
                let want = rgb.abrdf(i, x, y)[p] as f64;
                let tol = (0..3).map(|j| m[i][j].abs() * dyuv[j]).sum::<f64>()
                    + 4.0 * F32_EPS * want.abs();
                let got = back.abrdf(i, x, y)[p] as f64;
                assert!(
                    (got - want).abs() <= tol,
                    "rgb {i} texel {t} pair {p}: {got} vs {want} (tol {tol})"
                );
            }
        }
    }
    assert!(
        back.lights().same_directions(d.lights(), 1e-6)
            && back.views().same_directions(d.views(), 1e-6)
    );
}

#[test]
fn dfmf_crop_and_component_reads() {
    // Rank 4 per channel with decaying scales, stored with every component.
    let (l, v) = small_samplings();
    let (w, h) = (8, 6);
    let (n, m) = (l.len() * v.len(), w * h);
    let mut data = Vec::new();
    for c in 0..3 {
        let offset = if c == 0 { -2.5 } else { 0.0 };
        data.extend(low_rank(n, m, offset, &[0.8, 0.3, 0.1], 20 + c).into_iter().map(|x| x as f32));
    }
    let d = Btf::from_data(w, h, model11_names(), l, v, data).unwrap();
    let dir = tmp();
    let full_path = dir.path().join("full.btf");
    let two_path = dir.path().join("two.btf");
    write(&full_path, &d, &WriteOptions::new(Format::Dfmf)).unwrap();
    write(&two_path, &d, &WriteOptions { format: Format::Dfmf, components: Some(2) }).unwrap();
    assert_eq!(inspect(&full_path).unwrap().components, Some(vec![28, 28, 28]));

    // Crop-on-read equals crop-after-read, raw and decoded.
    for raw in [true, false] {
        let full = read(&full_path, &opts(None, None, raw)).unwrap();
        for crop in
            [Crop { x: 3, y: 1, width: 4, height: 5 }, Crop { x: 0, y: 5, width: 8, height: 1 }]
        {
            let a = read(&full_path, &opts(Some(crop), None, raw)).unwrap();
            assert_eq!(
                a,
                full.crop(crop.x, crop.y, crop.width, crop.height).unwrap(),
                "{crop:?} raw {raw}"
            );
        }
    }

    // Reading the first 2 of 28 components equals the file written with 2: the exact thin
    // SVD is the same decomposition, truncated at the same place, so the planes agree bit
    // for bit.
    let k2 = read(&full_path, &opts(None, Some(2), true)).unwrap();
    assert_eq!(k2, read(&two_path, &opts(None, None, true)).unwrap());
    assert_eq!(k2, read(&full_path, &opts(None, Some(2), true)).unwrap());

    // ... and equals the rank-2 truncation computed independently in f64. Besides the f16
    // bound, the f32 SVD differs from the f64 one by a perturbation ‖E‖ ≤ 8·√(n·m)·2^-24·σ₁,
    // which moves the rank-2 truncation by ≤ 2‖E‖·σ₁/(σ₂ − σ₃) (Wedin).
    for c in 0..3 {
        let b = Array2::from_shape_fn((n, m).f(), |(p, t)| d.channel_matrix(c)[[p, t]] as f64);
        let svd = btf_linalg::thin_svd(b.view()).unwrap();
        let (s1, s2, s3) = (svd.s[0], svd.s[1], svd.s[2]);
        let perturbation = 8.0 * ((n * m) as f64).sqrt() * F32_EPS * s1;
        let moved = 2.0 * perturbation * s1 / (s2 - s3);
        for t in 0..m {
            let mut truth = vec![0.0; n];
            for (p, value) in truth.iter_mut().enumerate() {
                *value = (0..2).map(|k| svd.u[[p, k]] * svd.s[k] * svd.v[[t, k]]).sum::<f64>();
            }
            let norm = truth.iter().map(|x| x * x).sum::<f64>().sqrt();
            let tol = factor_tolerance(norm, 2, moved);
            for (p, want) in truth.iter().enumerate() {
                let got = k2.channel_matrix(c)[[p, t]] as f64;
                assert!(
                    (got - want).abs() <= tol,
                    "channel {c} texel {t}: {got} vs {want} (tol {tol})"
                );
            }
        }
    }
    // Asking for more components than stored uses all of them.
    assert_eq!(
        read(&two_path, &opts(None, Some(50), true)).unwrap(),
        read(&two_path, &opts(None, None, true)).unwrap()
    );
}

#[test]
fn dfmf_cosine_flag_at_its_spec_offset() {
    let d = model11_low_rank(4, 3, 30);
    let mut rgb = d.clone();
    rgb.decode_model11().unwrap();
    let dir = tmp();
    let path = dir.path().join("c.btf");
    write(&path, &rgb, &WriteOptions { format: Format::Dfmf, components: Some(2) }).unwrap();
    let plain = read(&path, &ReadOptions::default()).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    // Spec §2.1: the cosine flag is at offset 264 of the meta block, which starts at 10.
    assert_eq!(&bytes[274..278], &0u32.to_le_bytes());
    bytes[274] = 1;
    let flagged_path = dir.path().join("flagged.btf");
    std::fs::write(&flagged_path, &bytes).unwrap();
    assert!(inspect(&flagged_path).unwrap().metadata.cosine);
    let flagged = read(&flagged_path, &ReadOptions::default()).unwrap();
    let nl = d.lights().len();
    for c in 0..3 {
        for (((p, _), a), b) in
            flagged.channel_matrix(c).indexed_iter().zip(plain.channel_matrix(c).iter())
        {
            let z = d.lights().direction(p % nl).vector()[2];
            let expect = *b as f64 / z;
            assert!((*a as f64 - expect).abs() <= 2.0 * F32_EPS * expect.abs());
        }
    }
}

#[test]
fn dfmf_spectral_channels_use_model_0_and_f32_when_f16_overflows() {
    let (l, v) = small_samplings();
    // Values ~1e5: SxV = B·U entries reach ‖b_t‖ ≈ 5e5, beyond f16's 65504.
    let btf = random_btf(4, 3, 4, l, v, 9e4, 1.1e5, 40);
    let dir = tmp();
    let path = dir.path().join("s.btf");
    write(&path, &btf, &WriteOptions::new(Format::Dfmf)).unwrap();
    let info = inspect(&path).unwrap();
    assert_eq!(info.color_model, Some(0));
    assert_eq!(info.scalar_bytes, Some(vec![4; 4]));
    assert_eq!(info.channels, btf.channel_names());
    let back = read(&path, &ReadOptions::default()).unwrap();
    for c in 0..4 {
        for t in 0..btf.texels() {
            let (x, y) = (t % 4, t / 4);
            // f32 planes: the exact SVD in f32 reconstructs to ~√(n·m)·2^-24·‖B‖; per value
            // 64·2^-24·‖b_t‖ is a generous multiple of that for this 28×12 matrix.
            let tol = 64.0 * F32_EPS * abrdf_norm(btf.abrdf(c, x, y));
            for (a, b) in back.abrdf(c, x, y).iter().zip(btf.abrdf(c, x, y)) {
                assert!(((a - b) as f64).abs() <= tol, "{a} vs {b}");
            }
        }
    }
}

/// The worked example of docs/formats.md §15: every offset and the file length.
#[test]
fn dfmf_layout_matches_spec_worked_example() {
    let dome6 = Sampling::regular_hemisphere(1, 5);
    assert_eq!(dome6.len(), 6);
    let mut rng = Rng::new(50);
    let planes = [9usize, 3, 2]
        .iter()
        .map(|&k| ChannelFactors {
            s: Array1::from_shape_fn(k, |i| 10.0 / (i + 1) as f32),
            u: Array2::from_shape_fn((36, k), |_| rng.uniform(-0.3, 0.3) as f32),
            sxv: Array2::from_shape_fn((48, k), |_| rng.uniform(-2.0, 2.0) as f32),
        })
        .collect();
    let factors = DfmfFactors {
        width: 8,
        height: 6,
        channels: Btf::rgb_names(),
        lights: dome6.clone(),
        views: dome6,
        metadata: Metadata { xml: "<x>12bytes</".into(), ..Metadata::default() },
        color_model: btf_color::ColorModel::YlogUdivYVdivY,
        planes,
    };
    let dir = tmp();
    let path = dir.path().join("spec15.btf");
    write_dfmf_factors(&path, &factors).unwrap();
    let b = std::fs::read(&path).unwrap();
    let u32_at = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    assert_eq!(b.len(), 3164);
    assert_eq!(&b[..10], b"!DFMF08FCR");
    assert_eq!((u32_at(10), u32_at(14)), (303, 4));
    assert_eq!((u32_at(278), u32_at(294)), (12, 3));
    assert_eq!(u32_at(313), 6);
    assert_eq!((u32_at(677), u32_at(681), u32_at(685)), (8, 6, 0));
    assert_eq!((u32_at(689), u32_at(693)), (9, 11));
    for (at, k) in [(745, 9), (2288, 3), (2811, 2)] {
        assert_eq!(b[at], 2);
        assert_eq!((u32_at(at + 1), u32_at(at + 5), u32_at(at + 9)), (k, 36, 48));
    }
    // And the decode is U·SxVᵀ of the f16-rounded factors, then model 11.
    let raw = read(&path, &opts(None, None, true)).unwrap();
    let q = |x: f32| f16::from_f32(x).to_f32() as f64;
    for (c, p) in factors.planes.iter().enumerate() {
        for t in [0, 17, 47] {
            for r in [0, 5, 35] {
                let want: f64 = (0..p.s.len()).map(|k| q(p.u[[r, k]]) * q(p.sxv[[t, k]])).sum();
                let got = raw.channel_matrix(c)[[r, t]] as f64;
                // f32 accumulation of ≤ 9 products of magnitude ≤ 0.6.
                assert!((got - want).abs() <= 9.0 * 0.6 * 2.0 * F32_EPS, "{got} vs {want}");
            }
        }
    }
}

/// A DFMF written in the transposed orientation (docs/formats.md §4: `U` holds texels) decodes to the
/// same values as the standard one.
#[test]
fn dfmf_transposed_orientation_reads_the_same() {
    let d = model11_low_rank(5, 4, 60);
    let dir = tmp();
    let path = dir.path().join("std.btf");
    write(&path, &d, &WriteOptions { format: Format::Dfmf, components: Some(2) }).unwrap();
    let b = std::fs::read(&path).unwrap();
    let (n, m, k) = (d.pairs(), d.texels(), 2);
    let channels_at = b.len() - 3 * (13 + 2 * (k + n * k + m * k));
    let mut t = b[..channels_at].to_vec();
    for c in 0..3 {
        let at = channels_at + c * (13 + 2 * (k + n * k + m * k));
        t.push(2);
        t.extend_from_slice(&(k as u32).to_le_bytes());
        t.extend_from_slice(&(m as u32).to_le_bytes());
        t.extend_from_slice(&(n as u32).to_le_bytes());
        let s = at + 13;
        let u = s + 2 * k;
        let sxv = u + 2 * n * k;
        t.extend_from_slice(&b[s..u]);
        t.extend_from_slice(&b[sxv..sxv + 2 * m * k]); // texel factor first
        t.extend_from_slice(&b[u..sxv]);
    }
    let tpath = dir.path().join("transposed.btf");
    std::fs::write(&tpath, &t).unwrap();
    for crop in [None, Some(Crop { x: 1, y: 2, width: 3, height: 2 })] {
        assert_eq!(
            read(&tpath, &opts(crop, None, true)).unwrap(),
            read(&path, &opts(crop, None, true)).unwrap()
        );
    }
}

// ------------------------------------------------------------------------------------ FMF

/// Linear RGB of exact rank 3 in FMF's interleaved matrix (row `pair·nC + c`).
fn fmf_low_rank(w: usize, h: usize, seed: u64) -> Btf {
    let (l, v) = small_samplings();
    let (n, m, nc) = (l.len() * v.len(), w * h, 3);
    let x = low_rank(n * nc, m, 1.0, &[0.5, 0.2], seed); // [texel][pair·nC + c]
    let mut btf = Btf::zeros(w, h, Btf::rgb_names(), l, v, &Limits::default()).unwrap();
    for t in 0..m {
        for c in 0..nc {
            let abrdf = btf.abrdf_mut(c, t % w, t / w);
            for (p, value) in abrdf.iter_mut().enumerate() {
                *value = x[t * n * nc + p * nc + c] as f32;
            }
        }
    }
    btf
}

#[test]
fn fmf_round_trip_crop_and_components() {
    let btf = fmf_low_rank(6, 5, 70);
    let dir = tmp();
    let path = dir.path().join("a.btf");
    let k3 = dir.path().join("k3.btf");
    write(&path, &btf, &WriteOptions::new(Format::Fmf)).unwrap();
    write(&k3, &btf, &WriteOptions { format: Format::Fmf, components: Some(3) }).unwrap();
    let info = inspect(&path).unwrap();
    assert_eq!((info.format, info.signature.as_deref()), (Format::Fmf, Some("!FMF12FCER")));
    assert_eq!(
        (info.components, info.color_model, info.log_range),
        (Some(vec![30; 3]), None, false)
    );
    let back = read(&path, &ReadOptions::default()).unwrap();
    for t in 0..btf.texels() {
        let (x, y) = (t % 6, t / 6);
        // One matrix for all channels: the texel's column holds all three ABRDFs.
        let norm = (0..3).map(|c| abrdf_norm(btf.abrdf(c, x, y)).powi(2)).sum::<f64>().sqrt();
        let tol = factor_tolerance(norm, 30, 0.0);
        for c in 0..3 {
            for (a, b) in back.abrdf(c, x, y).iter().zip(btf.abrdf(c, x, y)) {
                assert!(((a - b) as f64).abs() <= tol, "{a} vs {b} (tol {tol})");
            }
        }
    }
    let crop = Crop { x: 2, y: 1, width: 3, height: 4 };
    assert_eq!(
        read(&path, &opts(Some(crop), None, false)).unwrap(),
        back.crop(2, 1, 3, 4).unwrap()
    );
    assert_eq!(
        read(&path, &opts(Some(crop), Some(3), false)).unwrap(),
        read(&k3, &opts(Some(crop), None, false)).unwrap()
    );
}

#[test]
fn fmf_log_range_is_restored_after_the_product() {
    let btf = fmf_low_rank(3, 3, 80);
    let dir = tmp();
    let path = dir.path().join("a.btf");
    write(&path, &btf, &WriteOptions { format: Format::Fmf, components: Some(3) }).unwrap();
    let plain = read(&path, &ReadOptions::default()).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    // Spec §5.1: after the common header and the (empty) rotation block: u8 hv, u32 DRR.
    let meta = u32::from_le_bytes(bytes[10..14].try_into().unwrap()) as usize;
    let (nl, nv) = (btf.lights().len(), btf.views().len());
    let hv_at = 10 + meta + 4 + nv * (12 + 8 * nl) + 8 + 4;
    assert_eq!(bytes[hv_at], 2);
    bytes[hv_at + 1] = 1;
    let log_path = dir.path().join("log.btf");
    std::fs::write(&log_path, &bytes).unwrap();
    assert!(inspect(&log_path).unwrap().log_range);
    let restored = read(&log_path, &ReadOptions::default()).unwrap();
    for (a, b) in restored.data().iter().zip(plain.data()) {
        assert_eq!(*a, ((*b as f64).exp() - 1e-5) as f32);
    }
    // Raw skips the restoration.
    assert_eq!(read(&log_path, &opts(None, None, true)).unwrap().data(), plain.data());
}

#[test]
fn file_source_loads_each_file() {
    let (l, v) = small_samplings();
    let dir = tmp();
    let mut paths = Vec::new();
    for (i, name) in ["red felt.bdi", "wood.bdi"].iter().enumerate() {
        let btf = random_btf(2, 2, 3, l.clone(), v.clone(), 0.0, 1.0, 90 + i as u64);
        let p = dir.path().join(name);
        write(&p, &btf, &WriteOptions::new(Format::Bdi)).unwrap();
        paths.push(p);
    }
    use btf_io::MaterialSource;
    let src = btf_io::FileSource::new(paths, ReadOptions::default());
    assert_eq!(src.len(), 2);
    assert_eq!((src.name(0), src.name(1)), ("red_felt".to_string(), "wood".to_string()));
    assert_eq!(src.load(1).unwrap().width(), 2);
}

/// Reading a subset of lights and views (in a chosen order) equals picking them from the
/// full read, for every format and both BDI access paths (per pair, whole ABRDFs).
/// BDI values are copied, so they agree exactly. The factorised formats are compared raw:
/// a GEMM with fewer rows may sum `Σ_k U_pk·SxV_tk` in another order, and two f32 sums of
/// K terms differ by ≤ 2K·2^-24·Σ|U_pk||SxV_tk| ≤ 2K·2^-24·‖b_t‖ (Cauchy–Schwarz, ‖U_p‖ ≤ 1;
/// ‖b_t‖ of all channels bounds FMF's one matrix and each DFMF channel).
#[test]
fn direction_selection_equals_picking_from_the_full_read() {
    let dir = tmp();
    let rgb = fmf_low_rank(6, 5, 100);
    let mut cases = Vec::new();
    for (name, format) in [("s.bdi", Format::Bdi), ("s.btf", Format::Dfmf), ("f.btf", Format::Fmf)]
    {
        let path = dir.path().join(name);
        write(&path, &rgb, &WriteOptions { format, components: Some(3) }).unwrap();
        cases.push(path);
    }
    let crop = Crop { x: 1, y: 2, width: 4, height: 3 };
    type Pick = Option<Vec<usize>>;
    let selections: [(Pick, Pick); 4] = [
        (Some(vec![3]), Some(vec![2])),
        (Some(vec![6, 0]), Some(vec![1, 3])),
        (None, Some(vec![0])),
        (Some(vec![5]), None),
    ];
    for (f, path) in cases.iter().enumerate() {
        let raw = f > 0;
        let full = read(path, &opts(Some(crop), None, raw)).unwrap();
        for (lights, views) in &selections {
            let o = ReadOptions {
                crop: Some(crop),
                lights: lights.clone(),
                views: views.clone(),
                raw,
                ..ReadOptions::default()
            };
            let sel = read(path, &o).unwrap();
            let ls = lights.clone().unwrap_or_else(|| (0..full.lights().len()).collect());
            let vs = views.clone().unwrap_or_else(|| (0..full.views().len()).collect());
            assert_eq!((sel.lights().len(), sel.views().len()), (ls.len(), vs.len()));
            for (i, &l) in ls.iter().enumerate() {
                assert_eq!(sel.lights().direction(i), full.lights().direction(l));
            }
            for c in 0..3 {
                for (x, y) in [(0, 0), (3, 2), (1, 1)] {
                    let norm =
                        (0..3).map(|c| abrdf_norm(full.abrdf(c, x, y)).powi(2)).sum::<f64>().sqrt();
                    let tol = if raw { 2.0 * 3.0 * F32_EPS * norm } else { 0.0 };
                    for (j, &v) in vs.iter().enumerate() {
                        for (i, &l) in ls.iter().enumerate() {
                            let (a, b) = (sel.value(c, x, y, i, j), full.value(c, x, y, l, v));
                            assert!(
                                ((a - b) as f64).abs() <= tol,
                                "{} lights {lights:?} views {views:?}: {a} vs {b}",
                                path.display()
                            );
                        }
                    }
                }
            }
        }
        let bad = ReadOptions { lights: Some(vec![7]), ..ReadOptions::default() };
        assert!(matches!(read(path, &bad), Err(btf_io::Error::InvalidParameter { .. })));
    }
}
