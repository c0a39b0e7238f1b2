//! Relative rotation about the vertical axis from a planar essential matrix.
//!
//! For planar motion the camera turns about the canonical Y axis (down) and translates in X-Z:
//! R = [[c, 0, s], [0, 1, 0], [-s, 0, c]], t = (t_x, 0, t_z), and E = [t]x R has only
//! E12 = -t_z, E32 = t_x, E21 = t_z c + t_x s, E23 = t_z s - t_x c (1-based). So
//! (E21, E23) is (-E12, -E32) turned by the rotation angle, whatever E's scale and sign:
//! angle = atan2(a x b, a . b) with a = (-E12, -E32), b = (E21, E23).
//!
//! With method.md §3.1's constraint X_c^T E X_t = 0 (current left, target right) the angle is the
//! heading change from the current view to the target view, phi_target - phi_current (radians,
//! positive = a left turn); checked against `vectors/epipolar.json`.

use nalgebra::Matrix3;

use super::GeometryError;

/// Heading change phi_target - phi_current [rad] encoded in a planar essential matrix.
/// `Degenerate` when E has no planar translation part (zero baseline).
pub fn heading_change_rad(e: &Matrix3<f64>) -> Result<f64, GeometryError> {
    let a = [-e[(0, 1)], -e[(2, 1)]];
    let b = [e[(1, 0)], e[(1, 2)]];
    let cross = a[0] * b[1] - a[1] * b[0];
    let dot = a[0] * b[0] + a[1] * b[1];
    let scale = e.norm();
    if !scale.is_finite() || cross.hypot(dot) <= 1e-12 * scale * scale {
        return Err(GeometryError::Degenerate);
    }
    // E's sign and scale cancel in atan2; a left turn of the robot is a negative rotation about Y
    // (down), hence the minus sign.
    Ok(-cross.atan2(dot))
}
