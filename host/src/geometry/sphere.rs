//! Small helpers for rays on the unit sphere.

use super::{GeometryError, Ray};

/// Copies rays, scaled to unit length; [`GeometryError::NonFinite`] for a zero or non-finite ray.
pub fn normalised_rays(rays: &[Ray]) -> Result<Vec<Ray>, GeometryError> {
    rays.iter()
        .map(|r| {
            let n = r.norm();
            if n.is_finite() && n > 0.0 {
                Ok(r / n)
            } else {
                Err(GeometryError::NonFinite)
            }
        })
        .collect()
}

/// Two orthonormal vectors perpendicular to the unit ray `x`: a basis of the lines (great circles)
/// through its point on the sphere. Rays are unit, so the two lines are as well conditioned as possible.
pub fn tangent_basis(x: &Ray) -> (Ray, Ray) {
    // Cross with the axis least aligned with x: never near-parallel.
    let a = x.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        Ray::x()
    } else if a.y <= a.z {
        Ray::y()
    } else {
        Ray::z()
    };
    let u = x.cross(&axis).normalize();
    let w = x.cross(&u);
    (u, w)
}

/// The sign-free angle (radians, in [0, pi/2]) between the lines spanned by `a` and `b`.
pub fn line_angle_rad(a: &Ray, b: &Ray) -> f64 {
    a.cross(b).norm().atan2(a.dot(b).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_basis_is_orthonormal() {
        for x in [
            Ray::new(0.0, 0.0, 1.0),
            Ray::new(1.0, 2.0, -3.0).normalize(),
            Ray::new(0.3, -0.95, 0.1).normalize(),
        ] {
            let (u, w) = tangent_basis(&x);
            for (p, q, expected) in [
                (u, u, 1.0),
                (w, w, 1.0),
                (u, w, 0.0),
                (u, x, 0.0),
                (w, x, 0.0),
            ] {
                assert!((p.dot(&q) - expected).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn rays_are_normalised_or_rejected() {
        let out = normalised_rays(&[Ray::new(0.0, 3.0, 4.0)]).unwrap();
        assert!((out[0] - Ray::new(0.0, 0.6, 0.8)).norm() < 1e-15);
        assert_eq!(
            normalised_rays(&[Ray::zeros()]),
            Err(GeometryError::NonFinite)
        );
        assert_eq!(
            normalised_rays(&[Ray::new(f64::NAN, 0.0, 1.0)]),
            Err(GeometryError::NonFinite)
        );
        let a = Ray::new(1.0, 0.0, 0.0);
        assert!((line_angle_rad(&a, &Ray::new(-1.0, 1e-3, 0.0)) - 1e-3f64.atan()).abs() < 1e-15);
    }
}
