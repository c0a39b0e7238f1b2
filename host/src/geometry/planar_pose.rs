//! Planar robot pose and angle helpers (method.md §1), and the true m of a frame from the poses
//! of its views (the ground truth the estimates are compared with).

use serde::{Deserialize, Serialize};
use vpf_protocol::MeasurementKind;

/// Robot pose chi = (x, y, phi) in the world plane (method.md §1): at phi = 0 the robot drives along +y,
/// omega > 0 turns left.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Pose {
    /// x [m].
    pub x_m: f64,
    /// y [m].
    pub y_m: f64,
    /// Heading phi [rad].
    pub phi_rad: f64,
}

impl Pose {
    /// A pose from its three components.
    pub const fn new(x_m: f64, y_m: f64, phi_rad: f64) -> Self {
        Self { x_m, y_m, phi_rad }
    }

    /// Unit heading (forward) direction in the world: (-sin phi, cos phi) (1).
    pub fn forward(&self) -> [f64; 2] {
        [-self.phi_rad.sin(), self.phi_rad.cos()]
    }

    /// Unit lateral direction to the right of the heading: (cos phi, sin phi).
    pub fn right(&self) -> [f64; 2] {
        [self.phi_rad.cos(), self.phi_rad.sin()]
    }

    /// Where `other` lies in this pose's frame: (lateral to the right, forward) [m]. For camera
    /// centres this is t = (t_x, t_y) of method.md §3.2.
    pub fn local_of(&self, other: &Pose) -> (f64, f64) {
        let d = [other.x_m - self.x_m, other.y_m - self.y_m];
        let (r, f) = (self.right(), self.forward());
        (d[0] * r[0] + d[1] * r[1], d[0] * f[0] + d[1] * f[1])
    }

    /// This pose moved by `lateral_m` to the right and `forward_m` ahead, heading turned by `dphi_rad`.
    pub fn offset(&self, lateral_m: f64, forward_m: f64, dphi_rad: f64) -> Self {
        let r = self.right();
        let f = self.forward();
        Self {
            x_m: self.x_m + lateral_m * r[0] + forward_m * f[0],
            y_m: self.y_m + lateral_m * r[1] + forward_m * f[1],
            phi_rad: self.phi_rad + dphi_rad,
        }
    }
}

/// Wraps an angle to (-pi, pi] (method.md §1).
pub fn wrap_angle(a_rad: f64) -> f64 {
    use std::f64::consts::PI;
    let mut w = a_rad.rem_euclid(2.0 * PI);
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// Below this forward distance [m] from the current camera to the target, EG's true m (a
/// tangent) is too steep to compare with: those frames are left out of the m error.
const EG_MIN_FORWARD_M: f64 = 0.05;

/// The true m of a frame taken at `current`, against the target key image at `target` with the
/// previous key image at `previous`; `None` where it is not defined (coincident keys, or the EG
/// target beside or behind the camera).
pub fn true_m(
    kind: MeasurementKind,
    previous: &Pose,
    target: &Pose,
    current: &Pose,
) -> Option<f64> {
    let (tx2, ty2) = current.local_of(target);
    match kind {
        MeasurementKind::Tt => {
            let (_, ty1) = previous.local_of(target);
            (ty1.abs() > 1e-9).then(|| tx2 / -ty1)
        }
        MeasurementKind::Eg => (ty2 > EG_MIN_FORWARD_M).then(|| tx2 / ty2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_angle(2.0 * PI + 0.25) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn directions_follow_spec_1() {
        // phi = 0 drives along +y; the right-hand side is +x.
        let p = Pose::new(0.0, 0.0, 0.0);
        assert!((p.forward()[1] - 1.0).abs() < 1e-12);
        assert!((p.right()[0] - 1.0).abs() < 1e-12);
        // phi = +90 deg (a left turn) drives along -x.
        let q = Pose::new(0.0, 0.0, PI / 2.0);
        assert!((q.forward()[0] + 1.0).abs() < 1e-12);
        let o = q.offset(1.0, 2.0, 0.0);
        assert!((o.x_m + 2.0).abs() < 1e-12 && (o.y_m - 1.0).abs() < 1e-12);
    }
}
