//! Tests of the scene: every shape's hits and frames, the cloth's shadows, camera frames
//! and lights.

use std::f64::consts::PI;

use super::shape::{CLOTH_A, CLOTH_K, cloth};
use super::*;

fn assert_frame(h: &Hit) {
    // Orthonormal and right-handed to rounding.
    assert!((h.normal.norm() - 1.0).abs() < 1e-12 && (h.tangent.norm() - 1.0).abs() < 1e-12);
    assert!(h.normal.dot(&h.tangent).abs() < 1e-12);
    assert!((h.tangent.cross(&h.bitangent) - h.normal).norm() < 1e-12);
}

#[test]
fn every_shape_is_hit_from_the_default_camera_through_the_centre() {
    let frame = Camera::default().frame();
    let d = frame.ray(255, 255, 512, 512);
    for shape in Shape::ALL {
        let h = shape.intersect(&frame.eye, &d).unwrap_or_else(|| panic!("{shape} missed"));
        assert_frame(&h);
        assert!(h.normal.dot(&d) < 0.0, "{shape}: front face");
        assert_eq!(shape.name().parse::<Shape>().unwrap(), shape);
    }
}

#[test]
fn sphere_and_plane_closed_forms() {
    // A ray down the −Z axis hits the sphere's north pole at distance 4 − 1.
    let o = Vec3::new(0.3, 0.0, 4.0);
    let h = Shape::Sphere.intersect(&o, &-Vec3::z()).unwrap();
    assert!(
        (h.position.norm() - 1.0).abs() < 1e-12
            && (h.distance - (4.0 - (1.0f64 - 0.09).sqrt())).abs() < 1e-12
    );
    // Equator at φ = 0: t east (+Y), b north (+Z), u = 0, v = ½.
    let h = Shape::Sphere.intersect(&Vec3::new(5.0, 0.0, 0.0), &-Vec3::x()).unwrap();
    assert!((h.tangent - Vec3::y()).norm() < 1e-12 && (h.bitangent - Vec3::z()).norm() < 1e-12);
    assert!(h.uv[0].abs() < 1e-12 && (h.uv[1] - 0.5).abs() < 1e-12);
    let h = Shape::Plane.intersect(&Vec3::new(0.5, -0.5, 2.0), &-Vec3::z()).unwrap();
    assert_eq!(h.uv, [0.75, 0.25]);
    assert!(Shape::Plane.intersect(&Vec3::new(1.5, 0.0, 2.0), &-Vec3::z()).is_none());
}

#[test]
fn cylinder_side_and_caps() {
    let h = Shape::Cylinder.intersect(&Vec3::new(3.0, 0.0, 0.25), &-Vec3::x()).unwrap();
    assert!((h.position.x - 0.5).abs() < 1e-12 && (h.bitangent - Vec3::z()).norm() < 1e-12);
    let top = Shape::Cylinder.intersect(&Vec3::new(0.1, 0.2, 3.0), &-Vec3::z()).unwrap();
    assert!((top.position.z - 1.0).abs() < 1e-12 && (top.normal - Vec3::z()).norm() < 1e-12);
    let bottom = Shape::Cylinder.intersect(&Vec3::new(0.1, 0.2, -3.0), &Vec3::z()).unwrap();
    assert_frame(&bottom);
    assert!((bottom.normal + Vec3::z()).norm() < 1e-12);
    assert!(Shape::Cylinder.intersect(&Vec3::new(0.6, 0.0, 3.0), &-Vec3::z()).is_none());
}

#[test]
fn cloth_hits_lie_on_the_height_field_and_shadow_themselves() {
    let frame = Camera { theta_deg: 60.0, ..Camera::default() }.frame();
    let mut hits = 0;
    for y in (0..64).step_by(3) {
        for x in (0..64).step_by(3) {
            let d = frame.ray(x, y, 64, 64);
            if let Some(h) = Shape::Cloth.intersect(&frame.eye, &d) {
                hits += 1;
                let (z, hx, hy) = cloth(h.position.x, h.position.y);
                // Bisection to 1e-12 in t, slope ≤ 1.33: height error ≲ 1e-11.
                assert!((h.position.z - z).abs() < 1e-9);
                assert!((h.normal - Vec3::new(-hx, -hy, 1.0).normalize()).norm() < 1e-12);
                assert_frame(&h);
            }
        }
    }
    assert!(hits > 100, "{hits}");
    // A trough's floor, lit from a grazing angle across the folds, is in shadow; lit
    // from straight above it is not.
    // At y = 0 the phase is K·x: a trough (h = −A, flat) at K·x = −π/2, the next crest
    // (h = +A) 0.4 further along +X, so light below atan(2A/0.4) ≈ 27° is blocked.
    let x = -PI / 2.0 / CLOTH_K;
    assert!((cloth(x, 0.0).0 + CLOTH_A).abs() < 1e-15);
    let h = Shape::Cloth.intersect(&Vec3::new(x, 0.0, 1.0), &-Vec3::z()).unwrap();
    let grazing = Vec3::new(1.0, 0.0, 0.05).normalize();
    assert!(Shape::Cloth.occluded(&h, &grazing, f64::INFINITY));
    assert!(!Shape::Cloth.occluded(&h, &Vec3::z(), f64::INFINITY));
}

#[test]
fn camera_basis_and_validation() {
    let f = Camera { theta_deg: 0.0, phi_deg: -90.0, ..Camera::default() }.frame();
    // Straight above with φ = −90°: up on the picture is +Y, right is +X.
    assert!((f.up - Vec3::y()).norm() < 1e-12 && (f.right - Vec3::x()).norm() < 1e-12);
    let f = Camera::default().frame();
    assert!(f.up.z > 0.0 && f.right.x > 0.99);
    assert!(Scene::default().validate().is_ok());
    assert!(Scene { tiling: 0.0, ..Scene::default() }.validate().is_err());
    assert!(Scene { size: [0, 3], ..Scene::default() }.validate().is_err());
    let far = Light::Point { position: [0.0, 0.0, 2.0], intensity: 8.0 };
    let (d, e, dist) = far.at(&Vec3::zeros());
    assert!(
        (d - Vec3::z()).norm() < 1e-15 && (e - 2.0).abs() < 1e-15 && (dist - 2.0).abs() < 1e-15
    );
}
