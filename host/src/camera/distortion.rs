//! Radial-tangential lens distortion on the normalised plane and its Newton inverse.

use serde::{Deserialize, Serialize};

/// Largest number of Newton steps spent undistorting one point.
const UNDISTORT_MAX_ITERATIONS: usize = 30;
/// Accepted residual of the undistortion on the normalised plane (dimensionless).
const UNDISTORT_TOLERANCE: f64 = 1e-13;

/// Radial-tangential distortion on the normalised plane (Kalibr `radtan`, OpenCV's first four coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RadTan {
    /// Radial coefficient of r^2.
    pub k1: f64,
    /// Radial coefficient of r^4.
    pub k2: f64,
    /// First tangential coefficient.
    pub p1: f64,
    /// Second tangential coefficient.
    pub p2: f64,
}

impl RadTan {
    /// Distorts a normalised point (x, y).
    pub fn distort(&self, m: [f64; 2]) -> [f64; 2] {
        let [x, y] = m;
        let r2 = x * x + y * y;
        let radial = 1.0 + self.k1 * r2 + self.k2 * r2 * r2;
        [
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        ]
    }

    /// Jacobian of [`RadTan::distort`] at (x, y), row-major.
    fn jacobian(&self, m: [f64; 2]) -> [[f64; 2]; 2] {
        let [x, y] = m;
        let r2 = x * x + y * y;
        let radial = 1.0 + self.k1 * r2 + self.k2 * r2 * r2;
        // d(radial)/dx = 2 x g, d(radial)/dy = 2 y g.
        let g = self.k1 + 2.0 * self.k2 * r2;
        let cross = 2.0 * x * y * g + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
        [
            [
                radial + 2.0 * x * x * g + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
                cross,
            ],
            [
                cross,
                radial + 2.0 * y * y * g + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
            ],
        ]
    }

    /// Inverts [`RadTan::distort`] by Newton's method; `None` if it does not converge (e.g. far outside
    /// the region where the polynomial is invertible).
    pub fn undistort(&self, distorted: [f64; 2]) -> Option<[f64; 2]> {
        let mut m = distorted;
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let d = self.distort(m);
            let rx = d[0] - distorted[0];
            let ry = d[1] - distorted[1];
            if rx.abs().max(ry.abs()) < UNDISTORT_TOLERANCE {
                return Some(m);
            }
            let [[a, b], [c, e]] = self.jacobian(m);
            let det = a * e - b * c;
            if !det.is_finite() || det.abs() < 1e-12 {
                return None;
            }
            m = [
                m[0] - (e * rx - b * ry) / det,
                m[1] - (a * ry - c * rx) / det,
            ];
            if !(m[0].is_finite() && m[1].is_finite()) {
                return None;
            }
        }
        let d = self.distort(m);
        ((d[0] - distorted[0]).abs().max((d[1] - distorted[1]).abs()) < UNDISTORT_TOLERANCE)
            .then_some(m)
    }
}
