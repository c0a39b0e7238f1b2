//! From E to the EG measurement (method.md §3.1): epipoles, e_cx, e_tx, psi, phi - psi (6) and the
//! interaction terms of (9) with the + sign for f1 (method.md §6, item 2).

use super::{GeometryError, Ray};
use nalgebra::Matrix3;

/// Below this |z| relative to |e| an epipole is taken to be at infinity (the target 90 degrees aside).
const EPIPOLE_Z_MIN: f64 = 1e-12;

/// The two epipoles of E (unit vectors, arbitrary sign).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Epipoles {
    /// Current epipole: left null vector, E^T e_c = 0 (the target centre seen from the current camera).
    pub e_c: Ray,
    /// Target epipole: right null vector, E e_t = 0 (the current centre seen from the target camera).
    pub e_t: Ray,
}

/// The left and right null vectors of E (singular vectors of its smallest singular value).
pub fn epipoles(e: &Matrix3<f64>) -> Result<Epipoles, GeometryError> {
    if e.iter().any(|x| !x.is_finite()) {
        return Err(GeometryError::NonFinite);
    }
    let svd = e
        .try_svd(true, true, f64::EPSILON, 200)
        .ok_or(GeometryError::Degenerate)?;
    let (u, v_t) = (
        svd.u.ok_or(GeometryError::Degenerate)?,
        svd.v_t.ok_or(GeometryError::Degenerate)?,
    );
    // try_svd sorts the singular values in descending order: index 2 is the smallest.
    Ok(Epipoles {
        e_c: u.column(2).into_owned(),
        e_t: v_t.row(2).transpose(),
    })
}

/// Everything the EG control law needs, computed from the two epipoles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpipolarState {
    /// e_cx = e_c.x / e_c.z (alpha_x = 1 on the sphere), sign-free: the measurement m of the EG law.
    pub e_cx: f64,
    /// e_tx = e_t.x / e_t.z.
    pub e_tx: f64,
    /// psi = -atan(e_tx) (6), radians.
    pub psi: f64,
    /// phi - psi = atan(e_cx) (6), radians.
    pub phi_minus_psi: f64,
    /// f1 * d = sin(phi - psi) / cos^2(phi - psi) (9), sign (+) of method.md §3.1, for d > 0 to a target ahead.
    pub f1_times_d: f64,
    /// f2 = 1 / cos^2(phi - psi) (9).
    pub f2: f64,
}

impl EpipolarState {
    /// The state from the two epipoles; [`GeometryError::Degenerate`] if an epipole is at infinity.
    pub fn from_epipoles(ep: &Epipoles) -> Result<EpipolarState, GeometryError> {
        let ratio = |e: &Ray| {
            if e.z.abs() > EPIPOLE_Z_MIN * e.norm() {
                Ok(e.x / e.z)
            } else {
                Err(GeometryError::Degenerate)
            }
        };
        let (e_cx, e_tx) = (ratio(&ep.e_c)?, ratio(&ep.e_t)?);
        let phi_minus_psi = e_cx.atan();
        let cos2 = phi_minus_psi.cos().powi(2);
        Ok(EpipolarState {
            e_cx,
            e_tx,
            psi: -e_tx.atan(),
            phi_minus_psi,
            f1_times_d: phi_minus_psi.sin() / cos2,
            f2: 1.0 / cos2,
        })
    }

    /// The state of an essential matrix.
    pub fn from_essential(e: &Matrix3<f64>) -> Result<EpipolarState, GeometryError> {
        EpipolarState::from_epipoles(&epipoles(e)?)
    }

    /// f1 of (9) for a distance `d_m` > 0 to the target (EG does not measure d: the caller supplies it).
    pub fn f1(&self, d_m: f64) -> f64 {
        self.f1_times_d / d_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    #[test]
    fn epipoles_of_a_known_motion() {
        // X_c = R X_t + t: E = [t]x R; E^T t = 0 and E (R^T t) = 0.
        let r = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.3).into_inner();
        let t = Vector3::new(0.4, 0.0, 2.0);
        let e = t.cross_matrix() * r;
        let ep = epipoles(&e).unwrap();
        assert!(ep.e_c.cross(&t.normalize()).norm() < 1e-12);
        assert!(ep.e_t.cross(&(r.transpose() * t).normalize()).norm() < 1e-12);
        let st = EpipolarState::from_essential(&(-2.0 * e)).unwrap();
        assert!((st.e_cx - 0.2).abs() < 1e-12);
        assert!((st.phi_minus_psi - 0.2f64.atan()).abs() < 1e-12);
        assert!((st.f2 - 1.04).abs() < 1e-12); // 1 / cos^2(atan 0.2) = 1 + 0.04
        assert!((st.f1(2.0) - st.f1_times_d / 2.0).abs() < 1e-15);
        // Target straight aside: e_c.z = 0.
        let aside = Vector3::new(1.0, 0.0, 0.0).cross_matrix();
        assert_eq!(
            EpipolarState::from_essential(&aside),
            Err(GeometryError::Degenerate)
        );
        assert_eq!(
            epipoles(&Matrix3::from_element(f64::NAN)),
            Err(GeometryError::NonFinite)
        );
    }
}
