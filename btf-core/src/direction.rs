//! Unit directions in the local frame of the material sample (z = surface normal).

use serde::{Deserialize, Serialize};

/// A unit vector on the upper hemisphere of the sample's local frame: `z` is the surface
/// normal, `x` the texture's column direction, `y` its row direction (docs/formats.md §14).
///
/// Angles follow docs/formats.md §3: `θ` is the inclination from +z, `φ` the azimuth from +x
/// towards +y, both in radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Direction {
    v: [f64; 3],
}

impl Direction {
    /// The surface normal (θ = 0).
    pub const NORMAL: Direction = Direction { v: [0.0, 0.0, 1.0] };

    /// From inclination and azimuth in radians: `(sinθ cosφ, sinθ sinφ, cosθ)`.
    pub fn from_spherical(theta: f64, phi: f64) -> Self {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        Direction { v: [st * cp, st * sp, ct] }
    }

    /// From inclination and azimuth in degrees.
    pub fn from_degrees(theta_deg: f64, phi_deg: f64) -> Self {
        Self::from_spherical(theta_deg.to_radians(), phi_deg.to_radians())
    }

    /// From any non-zero vector (normalised here). `None` for a zero or non-finite vector.
    pub fn from_vector(v: [f64; 3]) -> Option<Self> {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        (n.is_finite() && n > 0.0).then(|| Direction { v: [v[0] / n, v[1] / n, v[2] / n] })
    }

    /// The unit vector.
    pub fn vector(&self) -> [f64; 3] {
        self.v
    }

    /// Inclination from the normal, radians in `[0, π]`.
    pub fn theta(&self) -> f64 {
        (self.v[0].hypot(self.v[1])).atan2(self.v[2])
    }

    /// Azimuth, radians in `(−π, π]`.
    pub fn phi(&self) -> f64 {
        self.v[1].atan2(self.v[0])
    }

    /// `[θ, φ]` in degrees (the form used in JSON output).
    pub fn degrees(&self) -> [f64; 2] {
        [self.theta().to_degrees(), self.phi().to_degrees()]
    }

    /// Parabolic map (stereographic projection from −z): `(x, y) / (1 + z)`; the upper
    /// hemisphere maps into the unit disk.
    pub fn to_parabolic(&self) -> [f64; 2] {
        let d = 1.0 + self.v[2];
        [self.v[0] / d, self.v[1] / d]
    }

    /// Inverse parabolic map: `(2u, 2v, 1 − s) / (1 + s)` with `s = u² + v²`.
    pub fn from_parabolic(p: [f64; 2]) -> Self {
        let s = p[0] * p[0] + p[1] * p[1];
        let d = 1.0 + s;
        Direction { v: [2.0 * p[0] / d, 2.0 * p[1] / d, (1.0 - s) / d] }
    }

    /// Cosine of the angle between two directions.
    pub fn dot(&self, other: &Direction) -> f64 {
        self.v[0] * other.v[0] + self.v[1] * other.v[1] + self.v[2] * other.v[2]
    }

    /// Angle between two directions in radians (stable for small angles).
    pub fn angle_to(&self, other: &Direction) -> f64 {
        let c = [
            self.v[1] * other.v[2] - self.v[2] * other.v[1],
            self.v[2] * other.v[0] - self.v[0] * other.v[2],
            self.v[0] * other.v[1] - self.v[1] * other.v[0],
        ];
        let sin = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        sin.atan2(self.dot(other))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    proptest! {
        #[test]
        fn spherical_round_trip(theta in 0.0f64..FRAC_PI_2 * 0.9999, phi in -PI * 0.99999..PI * 0.99999) {
            let d = Direction::from_spherical(theta, phi);
            let n = d.dot(&d);
            prop_assert!((n - 1.0).abs() < 4.0 * f64::EPSILON);
            prop_assert!((d.theta() - theta).abs() < 1e-12);
            if theta > 1e-6 {
                // atan2 of quantities with relative error ~ε: the azimuth error grows as 1/sinθ.
                prop_assert!((d.phi() - phi).abs() < 1e-12 / theta.sin());
            }
        }

        #[test]
        fn parabolic_round_trip(theta in 0.0f64..FRAC_PI_2 * 0.9999, phi in -PI * 0.99999..PI * 0.99999) {
            let d = Direction::from_spherical(theta, phi);
            let p = d.to_parabolic();
            prop_assert!(p[0] * p[0] + p[1] * p[1] <= 1.0 + 1e-12, "inside the unit disk");
            let back = Direction::from_parabolic(p);
            prop_assert!(d.angle_to(&back) < 1e-12);
        }

        #[test]
        fn angle_is_symmetric(a in 0.0f64..1.5, b in 0.0f64..1.5, pa in -3.0f64..3.0, pb in -3.0f64..3.0) {
            let (x, y) = (Direction::from_spherical(a, pa), Direction::from_spherical(b, pb));
            prop_assert!((x.angle_to(&y) - y.angle_to(&x)).abs() < 1e-12);
            prop_assert!((x.angle_to(&y).cos() - x.dot(&y)).abs() < 1e-12);
        }
    }

    #[test]
    fn parabolic_closed_forms() {
        // The normal maps to the centre, the horizon to the unit circle, 90° at radius 1.
        assert_eq!(Direction::NORMAL.to_parabolic(), [0.0, 0.0]);
        let h = Direction::from_degrees(90.0, 0.0).to_parabolic();
        assert!((h[0] - 1.0).abs() < 1e-15 && h[1].abs() < 1e-15);
        // θ = 60°: r = sinθ / (1 + cosθ) = tan(θ/2) = tan 30°.
        let p = Direction::from_degrees(60.0, 90.0).to_parabolic();
        assert!((p[1] - 30f64.to_radians().tan()).abs() < 1e-15);
    }
}
