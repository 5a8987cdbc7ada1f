//! Interop with the free `btf.hh` loader (through btf-extractor 1.7.0's `Ubo2014`, docs/formats.md §12).
//!
//! 1. A DFMF this project writes is decoded by btf.hh to the values docs/formats.md §12 says btf.hh
//!    produces: its ε variant of the model-11 inverse, clamped to [0, 1], rows flipped, BGR
//!    (docs/formats.md §6.2, §11, §12), to a tolerance derived from f32 accumulation of the stored
//!    factors.
//! 2. The worked example of docs/formats.md §15, written byte by byte here from that page (not with this
//!    project's writer), loads in this project's reader with the expected values, and in
//!    btf.hh too.
//!
//! The Python side is installed on first use by `scripts/setup-interop.sh` (needs python3.11,
//! a C++ compiler and PyPI); if that fails the test fails, saying why. btf.hh kills the
//! process on a file it cannot load, so it always runs in a subprocess.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use btf_io::{Btf, Direction, Format, Limits, ReadOptions, Sampling, WriteOptions};
use half::f16;
use serde_json::Value;

/// YUV → RGB of the Bonn decoders (docs/formats.md §6.1), as btf.hh has it.
const M: [[f64; 3]; 3] = [[1.0, 0.0, 1.13983], [1.0, -0.39465, -0.5806], [1.0, 2.03211, 0.0]];
const EPS: f64 = 1e-5;
/// f32 unit roundoff.
const U32: f64 = 1.0 / (1u64 << 24) as f64;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root").to_path_buf()
}

/// The venv's python, after running the (idempotent) setup script once per test binary.
fn python() -> &'static Path {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON.get_or_init(|| {
        let script = root().join("scripts/setup-interop.sh");
        let out = Command::new("bash").arg(&script).output().unwrap_or_else(|e| {
            panic!("cannot run {}: {e}", script.display());
        });
        assert!(
            out.status.success(),
            "{} failed ({}); the interop test needs python3.11 (with venv), a C++ compiler and \
             access to PyPI to build btf-extractor 1.7.0.\nstderr:\n{}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let venv = std::env::var_os("BTF_INTEROP_VENV")
            .map(PathBuf::from)
            .unwrap_or_else(|| root().join(".venv-interop"));
        venv.join("bin/python")
    })
}

/// btf-extractor's view of a file (see scripts/interop_read.py).
struct Dump {
    img_shape: Vec<usize>,
    lights: Vec<[f64; 2]>,
    views: Vec<[f64; 2]>,
    /// `textures[v][l][row][x][bgr]`.
    textures: Value,
}

impl Dump {
    fn pixel(&self, l: usize, v: usize, row: usize, x: usize, bgr: usize) -> f64 {
        self.textures[v][l][row][x][bgr].as_f64().expect("a number")
    }
}

fn btf_hh_read(file: &Path) -> Dump {
    let out_json = file.with_extension("json");
    let out = Command::new(python())
        .arg(root().join("scripts/interop_read.py"))
        .arg(file)
        .arg(&out_json)
        .output()
        .expect("run the python reader");
    assert!(
        out.status.success(),
        "btf.hh (btf-extractor) could not load {} ({}: a signal means LoadBTF rejected it, docs/formats.md §12)\nstderr:\n{}",
        file.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&std::fs::read(&out_json).unwrap()).unwrap();
    let pairs = |key: &str| -> Vec<[f64; 2]> {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()])
            .collect()
    };
    let n = v["angles"].as_array().unwrap().len();
    assert_eq!(v["checked"].as_u64().unwrap() as usize, n, "angles_to_image agrees with indices");
    Dump {
        img_shape: v["img_shape"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as usize)
            .collect(),
        lights: pairs("lights"),
        views: pairs("views"),
        textures: v["textures"].clone(),
    }
}

/// A DFMF file read from the bytes by docs/formats.md alone (§1, §2, §4), independent of btf-io.
struct Spec {
    width: usize,
    height: usize,
    lights: Vec<Direction>,
    views: Vec<Direction>,
    color_model: i32,
    /// Per channel: `K`, `U` (`n × K` row-major), `SxV` (`W·H × K` row-major), as f64.
    planes: Vec<(usize, Vec<f64>, Vec<f64>)>,
}

struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> &[u8] {
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        s
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn scalar(&mut self, s: u8) -> f64 {
        match s {
            2 => f16::from_le_bytes(self.take(2).try_into().unwrap()).to_f64(),
            4 => self.f32() as f64,
            8 => f64::from_le_bytes(self.take(8).try_into().unwrap()),
            _ => panic!("scalar size {s}"),
        }
    }
}

fn parse_spec(bytes: &[u8]) -> Spec {
    assert_eq!(&bytes[..10], b"!DFMF08FCR");
    let mut c = Cursor { b: bytes, at: 10 };
    let meta = c.u32() as usize;
    c.at = 10 + meta;
    let nv = c.u32() as usize;
    let (mut views, mut lights) = (Vec::new(), Vec::new());
    for v in 0..nv {
        let (t, p) = (c.f32(), c.f32());
        views.push(Direction::from_spherical(t as f64, p as f64));
        let nl = c.u32() as usize;
        let list: Vec<Direction> =
            (0..nl).map(|_| Direction::from_spherical(c.f32() as f64, c.f32() as f64)).collect();
        if v == 0 {
            lights = list;
        } else {
            assert_eq!(list, lights, "every view repeats the light list (docs/formats.md §2.2)");
        }
    }
    let (width, height) = (c.u32() as usize, c.u32() as usize);
    assert_eq!(c.u32(), 0, "nRot = 0 (docs/formats.md §2.4)");
    let _k_max = c.u32();
    let color_model = c.u32() as i32;
    c.take(48);
    let mut planes = Vec::new();
    while c.at < bytes.len() {
        let s = c.take(1)[0];
        let k = c.u32() as usize;
        let (rows, cols) = (c.u32() as usize, c.u32() as usize);
        assert_eq!(
            (rows, cols),
            (lights.len() * views.len(), width * height),
            "standard orientation"
        );
        c.take(s as usize * k);
        let u = (0..rows * k).map(|_| c.scalar(s)).collect();
        let sxv = (0..cols * k).map(|_| c.scalar(s)).collect();
        planes.push((k, u, sxv));
    }
    assert_eq!(c.at, bytes.len());
    Spec { width, height, lights, views, color_model, planes }
}

impl Spec {
    /// `d_c` in f64 and `S_c = Σ_k |U·SxV|`, the scale of f32 accumulation error.
    fn d(
        &self,
        c: usize,
        l: usize,
        v: usize,
        x: usize,
        y: usize,
        k_use: Option<usize>,
    ) -> (f64, f64) {
        let (k, u, sxv) = &self.planes[c];
        let (row, col) = (v * self.lights.len() + l, y * self.width + x);
        let kk = k_use.map_or(*k, |q| q.min(*k));
        let terms = (0..kk).map(|i| u[row * k + i] * sxv[col * k + i]);
        terms.fold((0.0, 0.0), |(s, a), t| (s + t, a + t.abs()))
    }
}

/// Model-11 inverse in f64: exact (`hh = false`, btflib, docs/formats.md §6.2) or btf.hh's variant
/// (`U = d1·Y + ε`) and its clamp to [0, 1] (`hh = true`). Also returns the first-order
/// error bound of the RGB result for errors `delta` in `d` plus the f32 rounding of the
/// evaluation (a few ulps of the largest YUV term, through the matrix).
fn model11(d: [f64; 3], delta: [f64; 3], hh: bool) -> ([f64; 3], [f64; 3]) {
    let e = d[0].exp();
    let y = e - EPS;
    let yuv = if hh { [y, d[1] * y + EPS, d[2] * y + EPS] } else { [y, d[1] * e, d[2] * e] };
    // ∂Y = e·δ0, ∂U = e·(|d1|·δ0 + δ1), ∂V = e·(|d2|·δ0 + δ2).
    let dyuv = [
        e * delta[0],
        e * (d[1].abs() * delta[0] + delta[1]),
        e * (d[2].abs() * delta[0] + delta[2]),
    ];
    // expf and each product/sum in f32: ≤ 8 roundings of magnitude ≤ e·(1 + |d1| + |d2|).
    let round = 8.0 * U32 * e * (1.0 + d[1].abs() + d[2].abs());
    let mut rgb = [0.0; 3];
    let mut tol = [0.0; 3];
    for i in 0..3 {
        rgb[i] = (0..3).map(|j| M[i][j] * yuv[j]).sum();
        tol[i] = (0..3).map(|j| M[i][j].abs() * (dyuv[j] + round)).sum();
        if hh {
            rgb[i] = rgb[i].clamp(0.0, 1.0); // 1-Lipschitz: the bound stays valid
        }
    }
    (rgb, tol)
}

/// `θ = acos(z)`, `φ = atan2(y, x) mod 360` in degrees, as btf-extractor computes them
/// before rounding to 0.1°.
fn extractor_angles(d: &Direction) -> [f64; 2] {
    let [x, y, z] = d.vector();
    [z.acos().to_degrees(), y.atan2(x).to_degrees().rem_euclid(360.0)]
}

fn assert_angles(what: &str, ours: &[Direction], theirs: &[[f64; 2]]) {
    assert_eq!(ours.len(), theirs.len(), "{what} count");
    for (i, (d, t)) in ours.iter().zip(theirs).enumerate() {
        let a = extractor_angles(d);
        // Rounded to 0.1° (±0.05) from f32 unit vectors (≲ 1e-4° more); φ wraps at 360.
        let dphi = (a[1] - t[1]).rem_euclid(360.0).min((t[1] - a[1]).rem_euclid(360.0));
        assert!(
            (a[0] - t[0]).abs() <= 0.051 && dphi <= 0.051,
            "{what} {i}: ours {a:?}, btf.hh {t:?}"
        );
    }
}

/// A small HDR material: 8×6 (non-square, so a transposition or a flip shows), six
/// directions (btf.hh needs nV = nL), values from 1e-4 (where btf.hh's ε variant shows) to
/// above 1 (where it clamps).
fn material() -> Btf {
    let dirs = Sampling::regular_hemisphere(1, 5);
    assert_eq!(dirs.len(), 6);
    let mut btf =
        Btf::zeros(8, 6, Btf::rgb_names(), dirs.clone(), dirs, &Limits::default()).unwrap();
    let (nl, nv) = (btf.lights().len(), btf.views().len());
    let cos: Vec<f64> = btf.lights().directions().iter().map(|d| d.vector()[2]).collect();
    for y in 0..6 {
        for x in 0..8 {
            // Texel (0, 0) is very dark; the rest a colour gradient.
            let scale = if (x, y) == (0, 0) { 1e-4 } else { 1.0 };
            let albedo = [0.15 + 0.08 * x as f64, 0.2 + 0.1 * y as f64, 0.6 - 0.04 * x as f64];
            for (c, albedo) in albedo.into_iter().enumerate() {
                let a = btf.abrdf_mut(c, x, y);
                for v in 0..nv {
                    for l in 0..nl {
                        let spec = 1.6 * (cos[l] * cos[v]).powi(8);
                        a[v * nl + l] = (scale * albedo * (0.3 + 0.7 * cos[l] + spec)) as f32;
                    }
                }
            }
        }
    }
    btf
}

#[test]
fn our_dfmf_decodes_in_btf_hh_as_the_spec_says() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ours.btf");
    let btf = material();
    btf_io::write(&path, &btf, &WriteOptions::new(Format::Dfmf)).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let spec = parse_spec(&bytes);
    assert_eq!(spec.color_model, 11);
    assert_eq!((spec.width, spec.height), (8, 6));

    let hh = btf_hh_read(&path);
    assert_eq!(hh.img_shape, vec![8, 6, 3], "btf-extractor reports (W, H, 3)");
    assert_angles("light", &spec.lights, &hh.lights);
    assert_angles("view", &spec.views, &hh.views);
    assert_angles("light (our sampling)", btf.lights().directions(), &hh.lights);

    let ours = btf_io::read(&path, &ReadOptions::default()).unwrap();
    let (nl, nv, (w, h)) = (btf.lights().len(), btf.views().len(), (8, 6));
    let (mut checked, mut clamped, mut biased) = (0, 0, 0);
    for v in 0..nv {
        for l in 0..nl {
            for row in 0..h {
                // btf-extractor's row r is stored row H−1−r (docs/formats.md §11).
                let y = h - 1 - row;
                for x in 0..w {
                    let ds: Vec<(f64, f64)> = (0..3).map(|c| spec.d(c, l, v, x, y, None)).collect();
                    let d = [ds[0].0, ds[1].0, ds[2].0];
                    // btf.hh sums K f32 products (exact: f16·f16 fits f32) in f32: each
                    // d_c is off by at most (K_c − 1)·u·S_c; our reader likewise.
                    let delta: [f64; 3] =
                        std::array::from_fn(|c| spec.planes[c].0 as f64 * U32 * ds[c].1);
                    let (want_hh, tol_hh) = model11(d, delta, true);
                    let (exact, tol_exact) = model11(d, delta, false);
                    for c in 0..3 {
                        let got = hh.pixel(l, v, row, x, 2 - c); // BGR
                        assert!(
                            (got - want_hh[c]).abs() <= tol_hh[c],
                            "btf.hh vs spec: l{l} v{v} x{x} y{y} c{c}: {got} vs {} (tol {:e})",
                            want_hh[c],
                            tol_hh[c]
                        );
                        // Our reader (exact inverse) against the same stored factors.
                        let mine = ours.value(c, x, y, l, v) as f64;
                        assert!(
                            (mine - exact[c]).abs() <= tol_exact[c],
                            "btf-io vs spec: l{l} v{v} x{x} y{y} c{c}: {mine} vs {} (tol {:e})",
                            exact[c],
                            tol_exact[c]
                        );
                        // Ours and btf.hh differ only by the ε variant and the clamp.
                        let bias: f64 = (1..3).map(|j| M[c][j] * EPS * (1.0 - d[j])).sum();
                        let (lo, hi) = ((mine + bias).clamp(0.0, 1.0), tol_hh[c] + tol_exact[c]);
                        assert!((got - lo).abs() <= hi, "btf.hh vs btf-io: {got} vs {lo}");
                        clamped += usize::from(mine > 1.0);
                        biased += usize::from(bias.abs() > 10.0 * hi && got < 1.0);
                        checked += 1;
                    }
                }
            }
        }
    }
    assert_eq!(checked, 3 * nl * nv * w * h);
    // The comparison is sensitive to both documented deviations of btf.hh.
    assert!(clamped > 0, "some values exceed 1 and are clamped by btf.hh");
    assert!(biased > 0, "btf.hh's ε variant is visible above the tolerance in dark texels");
}

/// The example of docs/formats.md §15: W = 8, H = 6, nL = nV = 6, model 11, f16, header v4 with a
/// 12-byte XML string, channel names R, G, B, components (9, 3, 2). Written byte by byte.
fn spec_example() -> (Vec<u8>, Vec<(f32, f32)>) {
    let mut b: Vec<u8> = Vec::new();
    let u32 = |b: &mut Vec<u8>, v: u32| b.extend_from_slice(&v.to_le_bytes());
    let f32 = |b: &mut Vec<u8>, v: f32| b.extend_from_slice(&v.to_le_bytes());
    let text80 = |b: &mut Vec<u8>, s: &str| {
        let mut field = [0u8; 80];
        field[..s.len()].copy_from_slice(s.as_bytes());
        b.extend_from_slice(&field);
    };
    b.extend_from_slice(b"!DFMF08FCR");
    u32(&mut b, 303);
    u32(&mut b, 4);
    text80(&mut b, "spec section 15");
    text80(&mut b, "none");
    text80(&mut b, "none");
    assert_eq!(b.len(), 258);
    f32(&mut b, 10.0); // ppmm
    for _ in 0..3 {
        f32(&mut b, 1.0); // RGB scale
    }
    u32(&mut b, 0); // cosine flag
    u32(&mut b, 12);
    b.extend_from_slice(b"<a>tests</a>");
    u32(&mut b, 3);
    for name in ["R", "G", "B"] {
        u32(&mut b, 1);
        b.extend_from_slice(name.as_bytes());
    }
    assert_eq!(b.len(), 313);
    // Six directions (radians): the normal, three at 30°, two at 60°.
    let dirs: Vec<(f32, f32)> =
        [(0.0, 0.0), (30.0, 0.0), (30.0, 120.0), (30.0, -120.0), (60.0, 60.0), (60.0, -60.0)]
            .iter()
            .map(|&(t, p): &(f32, f32)| (t.to_radians(), p.to_radians()))
            .collect();
    u32(&mut b, 6);
    for &(t, p) in &dirs {
        f32(&mut b, t);
        f32(&mut b, p);
        u32(&mut b, 6);
        for &(tl, pl) in &dirs {
            f32(&mut b, tl);
            f32(&mut b, pl);
        }
    }
    assert_eq!(b.len(), 677);
    u32(&mut b, 8);
    u32(&mut b, 6);
    u32(&mut b, 0); // nRot
    assert_eq!(b.len(), 689);
    u32(&mut b, 9); // K_max
    u32(&mut b, 11); // colour model
    for _ in 0..12 {
        f32(&mut b, 0.0); // mean, transform (unused by model 11)
    }
    assert_eq!(b.len(), 745);
    let ks = [9usize, 3, 2];
    for (c, &k) in ks.iter().enumerate() {
        assert_eq!(b.len(), [745, 2288, 2811][c], "channel {c} starts where §15 says");
        b.push(2);
        u32(&mut b, k as u32);
        u32(&mut b, 36);
        u32(&mut b, 48);
        for i in 0..k {
            b.extend_from_slice(&f16::from_f32(10.0 / (1 + i) as f32).to_le_bytes());
        }
        // Channel 0 (log Y): component 0 carries a level around −2.5 (Y ≈ 0.08), the others
        // smaller modulations; channels 1, 2 (U/Y, V/Y): |d| ≲ 0.15.
        let u: Vec<f16> = (0..36 * k)
            .map(|i| {
                let (r, q) = ((i / k) as f32, (i % k) as f32);
                let v = if c == 0 && q == 0.0 {
                    1.0
                } else {
                    0.3 * (0.7 * r + 1.3 * q + c as f32).sin()
                };
                f16::from_f32(v)
            })
            .collect();
        let sxv: Vec<f16> = (0..48 * k)
            .map(|i| {
                let (t, q) = ((i / k) as f32, (i % k) as f32);
                let v = match (c, q as usize) {
                    (0, 0) => -2.5 + 0.02 * t,
                    (0, _) => 0.4 * (0.37 * t + q).cos() / (1.0 + q),
                    _ => 0.25 * (0.5 * t - 0.9 * q + c as f32).cos() / (1.0 + q),
                };
                f16::from_f32(v)
            })
            .collect();
        for v in u.iter().chain(&sxv) {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    assert_eq!(b.len(), 3164, "the file ends where §15 says");
    (b, dirs)
}

#[test]
fn spec_worked_example_loads_here_and_in_btf_hh() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("spec15.btf");
    let (bytes, dirs) = spec_example();
    std::fs::write(&path, &bytes).unwrap();
    let spec = parse_spec(&bytes);

    let info = btf_io::inspect(&path).unwrap();
    assert_eq!(info.format, Format::Dfmf);
    assert_eq!((info.width, info.height), (8, 6));
    assert_eq!(info.channels, vec!["R", "G", "B"]);
    assert_eq!(info.components, Some(vec![9, 3, 2]));
    assert_eq!(info.color_model, Some(11));
    assert_eq!(info.meta_version, 4);
    assert_eq!(info.metadata.xml, "<a>tests</a>");
    for (i, &(t, p)) in dirs.iter().enumerate() {
        let want = Direction::from_spherical(t as f64, p as f64);
        assert!(info.lights.direction(i).angle_to(&want) < 1e-12);
        assert!(info.views.direction(i).angle_to(&want) < 1e-12);
    }

    let full = btf_io::read(&path, &ReadOptions::default()).unwrap();
    let raw = btf_io::read(&path, &ReadOptions { raw: true, ..Default::default() }).unwrap();
    let two =
        btf_io::read(&path, &ReadOptions { components: Some(2), ..Default::default() }).unwrap();
    let hh = btf_hh_read(&path);
    assert_eq!(hh.img_shape, vec![8, 6, 3]);
    assert_angles("light", &spec.lights, &hh.lights);
    for v in 0..6 {
        for l in 0..6 {
            for y in 0..6 {
                for x in 0..8 {
                    let ds: Vec<(f64, f64)> = (0..3).map(|c| spec.d(c, l, v, x, y, None)).collect();
                    let d = [ds[0].0, ds[1].0, ds[2].0];
                    let delta: [f64; 3] =
                        std::array::from_fn(|c| [9.0, 3.0, 2.0][c] * U32 * ds[c].1);
                    let (exact, tol) = model11(d, delta, false);
                    let (want_hh, tol_hh) = model11(d, delta, true);
                    let d2: Vec<(f64, f64)> =
                        (0..3).map(|c| spec.d(c, l, v, x, y, Some(2))).collect();
                    let delta2: [f64; 3] = std::array::from_fn(|c| 2.0 * U32 * d2[c].1);
                    let (exact2, tol2) = model11([d2[0].0, d2[1].0, d2[2].0], delta2, false);
                    for c in 0..3 {
                        // Raw channel values: the sum itself, f32 accumulation plus output rounding.
                        let r = raw.value(c, x, y, l, v) as f64;
                        assert!(
                            (r - d[c]).abs() <= delta[c] + U32 * d[c].abs(),
                            "raw c{c}: {r} vs {}",
                            d[c]
                        );
                        let got = full.value(c, x, y, l, v) as f64;
                        assert!(
                            (got - exact[c]).abs() <= tol[c],
                            "l{l} v{v} ({x},{y}) c{c}: {got} vs {}",
                            exact[c]
                        );
                        let got2 = two.value(c, x, y, l, v) as f64;
                        assert!(
                            (got2 - exact2[c]).abs() <= tol2[c],
                            "K=2 c{c}: {got2} vs {}",
                            exact2[c]
                        );
                        let theirs = hh.pixel(l, v, 5 - y, x, 2 - c);
                        assert!(
                            (theirs - want_hh[c]).abs() <= tol_hh[c],
                            "btf.hh c{c}: {theirs} vs {}",
                            want_hh[c]
                        );
                    }
                }
            }
        }
    }
}
