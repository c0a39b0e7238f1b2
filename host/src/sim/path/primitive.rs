//! The pieces a taught path is made of, and the paper's loop as such a chain.

use super::super::error::SimError;
use super::super::pose::Pose;
use serde::{Deserialize, Serialize};

/// One piece of a path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Primitive {
    /// A straight line.
    Straight {
        /// Length [m] (> 0).
        length_m: f64,
    },
    /// A circular arc; a positive angle turns left (omega > 0, method.md §1).
    Arc {
        /// Radius [m] (> 0).
        radius_m: f64,
        /// Signed turned angle [rad] (non-zero).
        angle_rad: f64,
    },
}

impl Primitive {
    /// Arc length of the piece [m].
    pub fn length_m(&self) -> f64 {
        match *self {
            Primitive::Straight { length_m } => length_m,
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => radius_m * angle_rad.abs(),
        }
    }

    /// The pose after travelling `s_m` (0 <= s_m <= length) along this piece from `start`.
    /// Closed forms of (1) with constant curvature.
    pub fn pose_after(&self, start: Pose, s_m: f64) -> Pose {
        match *self {
            Primitive::Straight { .. } => start.offset(0.0, s_m, 0.0),
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => {
                let k = angle_rad.signum() / radius_m;
                let phi = start.phi_rad + k * s_m;
                Pose::new(
                    start.x_m + (phi.cos() - start.phi_rad.cos()) / k,
                    start.y_m + (phi.sin() - start.phi_rad.sin()) / k,
                    phi,
                )
            }
        }
    }

    pub(super) fn validate(&self) -> Result<(), SimError> {
        let ok = match *self {
            Primitive::Straight { length_m } => length_m.is_finite() && length_m > 0.0,
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => {
                radius_m.is_finite() && radius_m > 0.0 && angle_rad.is_finite() && angle_rad != 0.0
            }
        };
        if ok {
            Ok(())
        } else {
            Err(SimError::Path {
                problem: format!(
                    "invalid primitive {self:?}: lengths and radii must be > 0, angles non-zero"
                ),
            })
        }
    }
}

/// The paper's loop (Section 6, method.md §5): start at (5 m, -5 m, heading 0), an initial left curve
/// (R 6 m, 120 deg), a 13.9 m straight, a sharp U-turn (R 2 m), a straight, a right curve
/// (R 2.5 m, 45 deg), a straight and a last left curve (R 2 m) stopped 0.5 m before the loop closes:
/// 54.0 m long. The straights' lengths were solved so that the uncut loop (54.5 m) closes.
pub fn paper_loop_primitives() -> Vec<Primitive> {
    use std::f64::consts::PI;
    let deg = PI / 180.0;
    vec![
        Primitive::Arc {
            radius_m: 6.0,
            angle_rad: 120.0 * deg,
        },
        Primitive::Straight { length_m: 13.90015 },
        Primitive::Arc {
            radius_m: 2.0,
            angle_rad: 180.0 * deg,
        },
        Primitive::Straight { length_m: 9.50029 },
        Primitive::Arc {
            radius_m: 2.5,
            angle_rad: -45.0 * deg,
        },
        Primitive::Straight { length_m: 6.62132 },
        // 105 deg at R 2 m would be 3.66519 m; the loop ends 0.5 m short.
        Primitive::Arc {
            radius_m: 2.0,
            angle_rad: (3.66519 - 0.5) / 2.0,
        },
    ]
}

/// Start pose of the paper's loop: (5 m, -5 m, 0).
pub const PAPER_LOOP_START: Pose = Pose::new(5.0, -5.0, 0.0);
