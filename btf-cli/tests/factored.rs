//! `btf reconstruct --factored` end to end on a tiny ABRDF model: the DFMF it writes holds
//! the dense reconstruction's values, its metadata records the per-texel guard, and the
//! cases it cannot do are one-line errors.

mod common;
use common::{btf, ok};

use std::path::Path;

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

#[test]
fn factored_reconstruction_matches_the_dense_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let small = ["--size", "9", "--sampling", "hemi2x6"];
    let (model, abtf, test) = (p(d, "m.safetensors"), p(d, "abtf.safetensors"), p(d, "wood12.bdi"));
    let fit =
        ["fit", "--class", "wood", "--components", "8,4,4", "--keep", "16", "--materials", "1-3"];
    ok(&[&fit[..], &small, &["--kind", "abrdf", "-o", &model]].concat());
    ok(&[&fit[..], &small, &["-o", &abtf]].concat());
    ok(&[&["synth", "--class", "wood", "--index", "12"][..], &small, &["-o", &test]].concat());
    let (samples, meas) = (p(d, "s.json"), p(d, "meas"));
    ok(&["sample", "--model", &model, "--strategy", "random", "--budget", "24", "-o", &samples]);
    ok(&["measure", &test, "--samples", &samples, "-o", &meas]);
    let rec = |extra: &[&str]| {
        let base = ["reconstruct", "--samples", &samples, "--measurements", &meas];
        btf(&[&base[..], extra].concat())
    };
    let (guarded, raw, dense) = (p(d, "g.btf"), p(d, "raw.btf"), p(d, "raw.bdi"));

    let out = rec(&["--model", &model, "--factored", "--json", "-o", &guarded]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["factored"], true);
    // The model's: log Y keeps 16 of 3 × 8, the chroma channels all 3 × 4.
    assert_eq!(v["components"], serde_json::json!([16, 12, 12]));
    assert_eq!(v["guard"]["mode"], "training");
    assert!(v["guard"]["shrunk_texels"].is_array(), "{v}");
    let info: serde_json::Value = serde_json::from_str(&ok(&["info", &guarded, "--json"])).unwrap();
    assert_eq!((info["format"].as_str(), info["width"].as_u64()), (Some("dfmf"), Some(9)));
    let back = btf_io::read_dfmf_factors(Path::new(&guarded), &Default::default()).unwrap();
    assert!(back.metadata.xml.contains("per_texel=\"true\""), "{}", back.metadata.xml);

    for (extra, out) in [(&["--factored"][..], &raw), (&[][..], &dense)] {
        let o = rec(&[&["--model", &model, "--raw", "-o", out][..], extra].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // log Y of the factors against log Y of the dense BDI. The factors are f16 planes, each
    // value rounded by at most 2⁻¹¹ relative, so their product is off by at most
    // 2⁻¹⁰·Σ|U||SxV|; the BDI's f16 RGB values are off by 2⁻¹¹ relative, and so is their
    // luminance (positive weights), with half the subnormal step 2⁻²⁵ as the absolute floor:
    // in ln(Y + ε) that is (2⁻¹¹·Y + 2⁻²⁵)/(Y + ε). A raw log Y below ln ε has no RGB
    // (Y < 0), so the BDI holds ln ε there. f32 work adds far less than 10⁻⁵.
    let floor = 1e-5f32.ln();
    let f = btf_io::read_dfmf_factors(Path::new(&raw), &Default::default()).unwrap();
    let mut full = btf_io::read(Path::new(&dense), &Default::default()).unwrap();
    full.encode_model11().unwrap();
    let (u, sxv) = (&f.planes[0].u, &f.planes[0].sxv);
    let mut worst = 0.0f32;
    for t in 0..81 {
        let want = full.abrdf(0, t % 9, t / 9);
        for (r, &w) in want.iter().enumerate() {
            let (mut got, mut size) = (0.0f32, 0.0f32);
            for j in 0..u.ncols() {
                got += u[[r, j]] * sxv[[t, j]];
                size += (u[[r, j]] * sxv[[t, j]]).abs();
            }
            let ye = w.exp();
            let bdi = (2f32.powi(-11) * (ye - 1e-5).max(0.0) + 2f32.powi(-25)) / ye;
            let tol = size * 2f32.powi(-10) + bdi + 1e-5;
            let got = got.max(floor);
            assert!((got - w).abs() <= tol, "texel {t} pair {r}: {got} vs {w} (tol {tol})");
            worst = worst.max((got - w).abs());
        }
    }
    assert!(worst > 0.0, "the two paths were compared");

    // `btf compare` of the truth and the factored file, against the library's metrics on the
    // same files read here; a crop compares that rectangle only.
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["compare", &test, &guarded, "--json"])).unwrap();
    let truth = btf_io::read(Path::new(&test), &Default::default()).unwrap();
    let estimate = btf_io::read(Path::new(&guarded), &Default::default()).unwrap();
    let rgb = btf_recon::compare_rgb(&truth, &estimate).unwrap();
    assert_eq!(v["rgb_error"].as_f64(), Some(rgb.relative_error));
    assert_eq!(v["out_of_range"].as_f64(), Some(rgb.out_of_range));
    assert!(v["log_y_error"].as_f64().unwrap() > 0.0, "{v}");
    let crop: serde_json::Value =
        serde_json::from_str(&ok(&["compare", &test, &test, "--crop", "1,2,4,3", "--json"]))
            .unwrap();
    assert_eq!((crop["width"].as_u64(), crop["height"].as_u64()), (Some(4), Some(3)));
    assert_eq!((crop["rgb_error"].as_f64(), crop["log_y_error"].as_f64()), (Some(0.0), Some(0.0)));
    let other = p(d, "other.bdi");
    ok(&[
        &["synth", "--class", "wood", "--index", "12", "--size", "8"][..],
        &small[2..],
        &["-o", &other],
    ]
    .concat());
    let o = btf(&["compare", &test, &other]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot be compared"));

    for (extra, needle) in [
        (vec!["--model", &abtf, "--factored", "-o", &guarded], "ABRDF"),
        (vec!["--model", &model, "--factored", "-o", &dense], "DFMF"),
    ] {
        let o = rec(&extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(needle) && err.trim_end().lines().count() == 1, "{err}");
    }
}
