//! The closed-loop simulator (issue 3): a taught path and a scene, key images rendered at teach
//! time, the camera and the host estimator running at their own rate, the real firmware
//! controller behind a simulated serial link, and a unicycle plant.
//!
//! * [`path`]: the taught path (primitives or a polyline), closest point, key placement.
//! * [`scene`]: the 3D points the camera sees.
//! * [`plant`]: the robot (unicycle (1) driven by wheel speeds).
//! * [`metrics`]: ground-truth errors, `metrics.json`, `trajectory.csv`.
//! * [`plots`]: SVG figures of a run and of a noise sweep.

pub mod error;
pub mod metrics;
pub mod path;
pub mod plant;
pub mod plots;
pub mod pose;
pub mod scene;

pub use error::SimError;
pub use pose::{wrap_angle, Pose};
