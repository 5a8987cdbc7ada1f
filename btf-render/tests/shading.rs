//! Rendered pixels against closed-form shading, computed here from the documented camera,
//! shape and radiometric conventions with an independent ray intersection.

use std::sync::atomic::{AtomicU64, Ordering};

use btf_core::{Btf, Direction, Flow, NoProgress, Progress, Sampling};
use btf_render::{BtfSampler, Camera, Error, Light, Scene, Shape, render};

type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn norm(a: V) -> V {
    scale(a, 1.0 / dot(a, a).sqrt())
}
fn sph(theta_deg: f64, phi_deg: f64) -> V {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
}

/// The pinhole camera as documented: eye at distance·(θ, φ), looking at the origin, +Z
/// up on the picture, vertical field of view, pixel centres, row 0 on top.
fn camera_ray(c: &Camera, x: usize, y: usize, w: usize, h: usize) -> (V, V) {
    let eye = scale(sph(c.theta_deg, c.phi_deg), c.distance);
    let f = norm(scale(eye, -1.0));
    let up = sub([0.0, 0.0, 1.0], scale(f, f[2]));
    // Straight above: the documented θ → 0 limit (−cos φ, −sin φ, 0).
    let (sp, cp) = c.phi_deg.to_radians().sin_cos();
    let up = if dot(up, up) < 1e-20 { [-cp, -sp, 0.0] } else { norm(up) };
    let right = cross(f, up);
    let th = (c.fov_deg.to_radians() / 2.0).tan();
    let sx = (2.0 * (x as f64 + 0.5) / w as f64 - 1.0) * th * w as f64 / h as f64;
    let sy = (1.0 - 2.0 * (y as f64 + 0.5) / h as f64) * th;
    let d = norm([
        f[0] + right[0] * sx + up[0] * sy,
        f[1] + right[1] * sx + up[1] * sy,
        f[2] + right[2] * sx + up[2] * sy,
    ]);
    (eye, d)
}

/// A BTF whose value at light l, any view, texel (x, y), channel c is `f(c, x, y, l)`.
fn btf_from(
    lights: Sampling,
    views: Sampling,
    w: usize,
    h: usize,
    f: impl Fn(usize, usize, usize, &Direction) -> f32,
) -> Btf {
    let (nl, nv) = (lights.len(), views.len());
    let mut data = Vec::with_capacity(3 * w * h * nl * nv);
    for c in 0..3 {
        for y in 0..h {
            for x in 0..w {
                for _v in 0..nv {
                    for l in lights.directions() {
                        data.push(f(c, x, y, l));
                    }
                }
            }
        }
    }
    Btf::from_data(w, h, Btf::rgb_names(), lights, views, data).unwrap()
}

/// Rings every 5° from the pole to 85°, about 5° apart in azimuth, plus a ring at 89°:
/// 900-odd directions reaching close to the horizon.
fn dense_lights() -> Sampling {
    let mut dirs = vec![Direction::NORMAL];
    let mut rings: Vec<f64> = (1..18).map(|k| 5.0 * k as f64).collect();
    rings.push(89.0);
    for (r, &theta) in rings.iter().enumerate() {
        let count = ((72.0 * theta.to_radians().sin()).round() as usize).max(6);
        let offset = if r % 2 == 0 { 0.0 } else { 180.0 / count as f64 };
        for k in 0..count {
            dirs.push(Direction::from_degrees(theta, offset + 360.0 * k as f64 / count as f64));
        }
    }
    Sampling::new("dense", dirs)
}

const ALBEDO: [f64; 3] = [0.8, 0.5, 0.2];

#[test]
fn lambertian_sphere_matches_closed_form_shading() {
    let lights = dense_lights();
    let view = Sampling::new("normal", vec![Direction::NORMAL]);
    // Convention: values carry cos θ_l, so a Lambertian BTF is ρ·cos θ_l/π, view-independent.
    let btf = btf_from(lights.clone(), view, 4, 4, |c, _, _, l| {
        (ALBEDO[c] * l.vector()[2] / std::f64::consts::PI) as f32
    });
    let sampler = BtfSampler::new(&btf).unwrap();
    let tri = sampler.light_interpolator();
    let pts = tri.points();
    let real = tri.real_count();
    // Linear interpolation error on a triangle of circumradius R for f with second
    // directional derivatives ≤ M is ≤ M·R²/2 (Σ wᵢ|vᵢ−p|² = R² − |p−c|² about the
    // circumcentre c). cos θ = 2/(1+s) − 1 (s = |p|²) has Hessian eigenvalues
    // −4/(1+s)² and (12s−4)/(1+s)³, so M = 4 on the unit disk: bound 2R².
    let circumradius2 = |t: [usize; 3]| {
        let [a, b, c] = t.map(|v| pts[v]);
        let (la, lb, lc) = (
            (b[0] - c[0]).hypot(b[1] - c[1]),
            (a[0] - c[0]).hypot(a[1] - c[1]),
            (a[0] - b[0]).hypot(a[1] - b[1]),
        );
        let area2 = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
        (la * lb * lc / (2.0 * area2)).powi(2)
    };
    let triangles: Vec<[usize; 3]> = tri.triangles().collect();
    let r2_max = triangles
        .iter()
        .filter(|t| t.iter().all(|&v| v < real))
        .map(|&t| circumradius2(t))
        .fold(0.0, f64::max);
    assert!(2.0 * r2_max < 0.01, "dense sampling: bound {}", 2.0 * r2_max);
    // The error bound (in units of ρ·E/π) for a light direction `l` in the BTF frame: 2R² in
    // a triangle of sampled directions; in a triangle touching the virtual ring the value
    // is a convex combination of its sampled vertices' cosines, so the error is at most the
    // largest difference between those and the true cosine.
    let bound = |l: [f64; 3]| {
        let p = [l[0] / (1.0 + l[2]), l[1] / (1.0 + l[2])];
        let (t, _) = tri.locate(p);
        let t = triangles[t];
        if t.iter().all(|&v| v < real) {
            2.0 * circumradius2(t)
        } else {
            t.iter()
                .filter(|&&v| v < real)
                .map(|&v| (lights.direction(v).vector()[2] - l[2]).abs())
                .fold(0.0, f64::max)
        }
    };

    let scene = Scene {
        shape: Shape::Sphere,
        camera: Camera { theta_deg: 60.0, phi_deg: -70.0, distance: 4.0, fov_deg: 40.0 },
        light: Light::Directional { theta_deg: 50.0, phi_deg: 30.0, irradiance: 2.0 },
        size: [96, 80],
        tiling: 3.0,
        exposure: 0.5,
        samples: 1,
    };
    let img = render(&btf, &scene, &NoProgress).unwrap();
    let to_light = sph(50.0, 30.0);
    let gain = 2.0 * 2f64.powf(0.5);
    let (mut lit, mut dark, mut background, mut worst) = (0, 0, 0, 0f64);
    for y in 0..80 {
        for x in 0..96 {
            let (o, d) = camera_ray(&scene.camera, x, y, 96, 80);
            let b = dot(o, d);
            let disc = b * b - (dot(o, o) - 1.0);
            let got = img.pixel(x, y);
            if disc < -1e-9 {
                background += 1;
                assert_eq!(got, [0.0; 3], "background at ({x}, {y})");
                continue;
            }
            if disc < 1e-9 {
                continue; // the silhouette, where a rounding decides hit or miss
            }
            let t = -b - disc.sqrt();
            let n = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
            let cos = dot(n, to_light);
            // The documented frame: tangent east, bitangent n × t (north).
            let t = norm([-n[1], n[0], 0.0]);
            let bt = cross(n, t);
            let theta = cos.clamp(-1.0, 1.0).acos().to_degrees();
            let bound =
                if cos > 0.0 { bound([dot(to_light, t), dot(to_light, bt), cos]) } else { 0.0 };
            for c in 0..3 {
                let want = gain * ALBEDO[c] * cos.max(0.0) / std::f64::consts::PI;
                // f32 storage and output: a few ε of values ≤ 1.
                let tol = gain * ALBEDO[c] / std::f64::consts::PI * bound + 1e-6;
                let err = (got[c] as f64 - want).abs();
                assert!(
                    err <= tol,
                    "pixel ({x}, {y}) channel {c}: {} vs {want} (θ_l = {theta:.2}°, bound {bound})",
                    got[c]
                );
                if theta < 80.0 {
                    worst = worst.max(err / (gain * ALBEDO[c] / std::f64::consts::PI));
                }
            }
            if cos > 0.0 { lit += 1 } else { dark += 1 }
        }
    }
    assert!(
        lit > 1500 && dark > 300 && background > 1500,
        "{lit} lit, {dark} dark, {background} background"
    );
    // Away from the horizon the measured error stays below the global bound 2R²_max.
    assert!(worst <= 2.0 * r2_max, "worst {worst}");
}

#[test]
fn bilinear_functions_of_light_and_view_are_reproduced_inside_the_hull() {
    // f(l, v) = a + b·l_px + c·v_py + d·l_px·v_py in parabolic coordinates: the tensor
    // product of barycentric weights reproduces it exactly wherever both directions lie in
    // triangles of sampled directions (θ ≤ 74° for dome151: its 75° 24-gon's inscribed
    // circle is at θ = 74.6°).
    let dome = Sampling::ubo_dome151();
    let ubo = Sampling::ubo2003_81();
    let f = |l: &Direction, v: &Direction| {
        let (pl, pv) = (l.to_parabolic(), v.to_parabolic());
        0.5 + 0.2 * pl[0] - 0.3 * pv[1] + 0.1 * pl[0] * pv[1]
    };
    let (nl, nv) = (dome.len(), ubo.len());
    let mut data = Vec::with_capacity(3 * nl * nv);
    for c in 0..3 {
        for v in ubo.directions() {
            for l in dome.directions() {
                data.push((f(l, v) * (c + 1) as f64) as f32);
            }
        }
    }
    let btf = Btf::from_data(1, 1, Btf::rgb_names(), dome, ubo, data).unwrap();
    let sampler = BtfSampler::new(&btf).unwrap();
    let mut state = 7u64;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..500 {
        let l = Direction::from_degrees(74.0 * next().sqrt(), 360.0 * next());
        let v = Direction::from_degrees(74.0 * next().sqrt(), 360.0 * next());
        let got = sampler.value(0, 0, &l, &v);
        for (c, g) in got.iter().enumerate() {
            let want = f(&l, &v) * (c + 1) as f64;
            // Values ≤ 3 stored in f32 (ε·3 ≈ 4e-7) and summed in f64, output f32: 1e-6.
            assert!((*g as f64 - want).abs() < 1e-6, "{g} vs {want}");
        }
    }
}

#[test]
fn point_light_falls_off_with_the_inverse_square() {
    // A Lambertian plane under a point light at height 1.5 above (0.3, −0.2): radiance
    // ρ/π · cos θ · I/d² with cos θ = 1.5/d.
    let lights = dense_lights();
    let view = Sampling::new("normal", vec![Direction::NORMAL]);
    let btf = btf_from(lights, view, 2, 2, |_, _, _, l| {
        (0.6 * l.vector()[2] / std::f64::consts::PI) as f32
    });
    let pos = [0.3, -0.2, 1.5];
    let camera = Camera { theta_deg: 0.0, ..Camera::default() };
    let scene = Scene {
        shape: Shape::Plane,
        camera,
        light: Light::Point { position: pos, intensity: 5.0 },
        size: [40, 40],
        tiling: 1.0,
        exposure: 0.0,
        samples: 1,
    };
    let img = render(&btf, &scene, &NoProgress).unwrap();
    let mut checked = 0;
    for y in (0..40).step_by(2) {
        for x in (0..40).step_by(2) {
            let (o, d) = camera_ray(&camera, x, y, 40, 40);
            let t = -o[2] / d[2];
            let p = [o[0] + t * d[0], o[1] + t * d[1], 0.0];
            if p[0].abs() > 0.999 || p[1].abs() > 0.999 {
                continue;
            }
            let to = sub(pos, p);
            let d2 = dot(to, to);
            let cos = 1.5 / d2.sqrt();
            let want = 0.6 / std::f64::consts::PI * cos * 5.0 / d2;
            // Light within 50° of the normal: the dense sampling's bound 2R² < 0.01 of ρ/π·E.
            let tol = 0.6 / std::f64::consts::PI * 5.0 / d2 * 0.01;
            for c in img.pixel(x, y) {
                assert!((c as f64 - want).abs() <= tol, "({x}, {y}): {c} vs {want}");
            }
            checked += 1;
        }
    }
    assert!(checked > 100);
}

#[test]
fn texels_wrap_with_the_tiling() {
    // Seen from straight above (φ = −90°: +X right, +Y up on the picture), the plane shows
    // texel (⌊frac(u·k)·W⌋, ⌊frac(v·k)·H⌋), u = (X+1)/2, v = (Y+1)/2; value = texel id.
    let s = Sampling::regular_hemisphere(2, 6);
    let (w, h) = (4, 3);
    let btf = btf_from(s.clone(), s, w, h, |c, x, y, _| (y * w + x) as f32 + 0.1 * c as f32);
    let camera = Camera { theta_deg: 0.0, ..Camera::default() };
    let scene = Scene {
        shape: Shape::Plane,
        camera,
        light: Light::Directional { theta_deg: 0.0, phi_deg: 0.0, irradiance: 1.0 },
        size: [64, 64],
        tiling: 2.5,
        exposure: 0.0,
        samples: 1,
    };
    let img = render(&btf, &scene, &NoProgress).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    for y in 0..64 {
        for x in 0..64 {
            let (o, d) = camera_ray(&camera, x, y, 64, 64);
            let t = -o[2] / d[2];
            let (px, py) = (o[0] + t * d[0], o[1] + t * d[1]);
            if px.abs() > 0.999 || py.abs() > 0.999 {
                continue;
            }
            let fu = ((px + 1.0) / 2.0 * 2.5).rem_euclid(1.0) * w as f64;
            let fv = ((py + 1.0) / 2.0 * 2.5).rem_euclid(1.0) * h as f64;
            let near_edge = |f: f64| (f - f.round()).abs() < 1e-6;
            if near_edge(fu) || near_edge(fv) {
                continue;
            }
            let id = fv.floor() as usize * w + fu.floor() as usize;
            seen.insert(id);
            let got = img.pixel(x, y);
            for (c, g) in got.iter().enumerate() {
                // A constant BTF: every weight combination gives the texel's value (f32 sums).
                let want = id as f32 + 0.1 * c as f32;
                assert!((g - want).abs() < 1e-5, "({x}, {y}) channel {c}: {g} vs texel {id}");
            }
        }
    }
    assert_eq!(seen.len(), w * h, "every texel shows up");
}

#[test]
fn rendering_is_deterministic_across_thread_counts_and_can_be_cancelled() {
    let dome = Sampling::regular_hemisphere(3, 8);
    let btf = btf_from(dome.clone(), dome, 8, 8, |c, x, y, l| {
        (0.1 + 0.05 * ((x * 3 + y * 5 + c) % 7) as f64 + 0.3 * l.vector()[0].abs()) as f32
    });
    for shape in Shape::ALL {
        let scene = Scene { shape, size: [48, 40], tiling: 2.0, ..Scene::default() };
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let a = one.install(|| render(&btf, &scene, &NoProgress)).unwrap();
        let b = two.install(|| render(&btf, &scene, &NoProgress)).unwrap();
        assert_eq!(a, b, "{shape}");
        let lit = a.rgb.iter().filter(|p| p[0] > 0.0).count();
        assert!(lit > 48 * 40 / 10, "{shape}: only {lit} lit pixels");
    }

    struct StopAfter(AtomicU64);
    impl Progress for StopAfter {
        fn begin(&self, _: &str, total: u64) {
            assert_eq!(total, 40);
        }
        fn advance(&self, _: u64) -> Flow {
            if self.0.fetch_add(1, Ordering::Relaxed) >= 3 { Flow::Stop } else { Flow::Continue }
        }
        fn finish(&self) {}
    }
    let scene = Scene { size: [48, 40], ..Scene::default() };
    assert!(matches!(render(&btf, &scene, &StopAfter(AtomicU64::new(0))), Err(Error::Cancelled)));
    // multiply_cosine scales pair v·nL + l by the z of light l.
    let mut with_cos = btf.clone();
    btf_render::multiply_cosine(&mut with_cos);
    let nl = btf.lights().len();
    for (p, (a, b)) in with_cos.abrdf(1, 2, 3).iter().zip(btf.abrdf(1, 2, 3)).enumerate() {
        let z = btf.lights().direction(p % nl).vector()[2] as f32;
        assert_eq!(*a, b * z);
    }
    let mut model11 = btf.clone();
    model11.encode_model11().unwrap();
    assert!(matches!(render(&model11, &scene, &NoProgress), Err(Error::Unsupported { .. })));
}

/// A uniform material on the plane, seen obliquely: every sub-sample of an interior pixel
/// sees the same value, so anti-aliasing leaves the interior as it is (to rounding of the
/// mean) and only changes pixels on the plane's edge, which become partial coverage.
#[test]
fn anti_aliasing_changes_edge_pixels_not_the_uniform_interior() {
    let dome = Sampling::regular_hemisphere(3, 8);
    let btf = btf_from(dome.clone(), dome, 4, 4, |_, _, _, _| 0.25);
    let base = Scene {
        shape: Shape::Plane,
        camera: Camera { theta_deg: 30.0, ..Camera::default() },
        light: Light::Directional { theta_deg: 0.0, phi_deg: 0.0, irradiance: 1.0 },
        size: [64, 64],
        ..Scene::default()
    };
    let one = render(&btf, &base, &NoProgress).unwrap();
    let four = render(&btf, &Scene { samples: 4, ..base }, &NoProgress).unwrap();
    let (mut interior, mut edge_changed, mut edge) = (0, 0, 0);
    for y in 0..64 {
        for x in 0..64 {
            let a = one.pixel(x, y)[1];
            let b = four.pixel(x, y)[1];
            // A pixel whose 3×3 neighbourhood is all plane (at one sample) is interior.
            let all_plane = (y.saturating_sub(1)..=(y + 1).min(63))
                .all(|j| (x.saturating_sub(1)..=(x + 1).min(63)).all(|i| one.pixel(i, j)[1] > 0.0));
            let any_plane = (y.saturating_sub(1)..=(y + 1).min(63))
                .any(|j| (x.saturating_sub(1)..=(x + 1).min(63)).any(|i| one.pixel(i, j)[1] > 0.0));
            if all_plane {
                interior += 1;
                // 16 equal f32 values summed in f64 and divided: exact.
                assert_eq!(a, b, "interior pixel ({x}, {y})");
                assert!((a - 0.25).abs() < 1e-6);
            } else if any_plane {
                edge += 1;
                if a != b {
                    edge_changed += 1;
                    assert!((0.0..=0.25 + 1e-6).contains(&b), "partial coverage lies between");
                }
            } else {
                assert_eq!((a, b), (0.0, 0.0), "background stays black");
            }
        }
    }
    assert!(interior > 1000, "{interior} interior pixels");
    // The band around the outline is about three pixels wide and the outline crosses about
    // one of them per row and column: at least a quarter of the band changes.
    assert!(edge_changed * 4 > edge, "{edge_changed} of {edge} edge pixels changed");
    assert!(Scene { samples: 0, ..base }.validate().is_err());
    assert!(Scene { samples: 17, ..base }.validate().is_err());
}
