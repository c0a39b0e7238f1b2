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
    /// A U-turn: a half circle that reverses the heading (an arc of pi to `side`).
    UTurn {
        /// Radius [m] (> 0): the two legs are 2 radius_m apart.
        radius_m: f64,
        /// The side it turns to.
        side: Side,
    },
}

/// The side a turn goes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// To the left (omega > 0).
    Left,
    /// To the right (omega < 0).
    Right,
}

impl Primitive {
    /// The piece as a straight or an arc (a U-turn is an arc of +-pi).
    fn basic(&self) -> Self {
        match *self {
            Primitive::UTurn { radius_m, side } => Primitive::Arc {
                radius_m,
                angle_rad: match side {
                    Side::Left => std::f64::consts::PI,
                    Side::Right => -std::f64::consts::PI,
                },
            },
            other => other,
        }
    }

    /// Arc length of the piece [m].
    pub fn length_m(&self) -> f64 {
        match self.basic() {
            Primitive::Straight { length_m } => length_m,
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => radius_m * angle_rad.abs(),
            Primitive::UTurn { .. } => f64::NAN,
        }
    }

    /// The pose after travelling `s_m` (0 <= s_m <= length) along this piece from `start`.
    /// Closed forms of (1) with constant curvature.
    pub fn pose_after(&self, start: Pose, s_m: f64) -> Pose {
        match self.basic() {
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
            Primitive::UTurn { .. } => start,
        }
    }

    pub(super) fn validate(&self) -> Result<(), SimError> {
        let ok = match self.basic() {
            Primitive::Straight { length_m } => length_m.is_finite() && length_m > 0.0,
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => {
                radius_m.is_finite() && radius_m > 0.0 && angle_rad.is_finite() && angle_rad != 0.0
            }
            Primitive::UTurn { .. } => false,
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
