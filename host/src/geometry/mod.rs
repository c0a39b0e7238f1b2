//! Two- and three-view geometry on unit rays (method.md §3).
//!
//! Everything here works on **unit rays in the canonical camera frame** (X lateral right, Y down,
//! Z forward; method.md §1), never on image-plane points: catadioptric and fisheye rays can have z <= 0, so
//! nothing divides by z before the epipoles are formed.
//!
//! The estimators are written here by hand: no Rust crate estimates a trifocal tensor, and the rust-cv
//! two-view crates (`eight-point`, `cv-core`) are stale (2020) and work on image-plane points rather than
//! unit rays.
//!
//! * [`essential_8pt`], [`essential_planar`]: the essential matrix, X_c^T E X_t = 0 (3).
//! * [`epipolar`]: epipoles, e_cx, psi, phi - psi and the interaction terms of (9).
//! * [`trifocal`]: the [`trifocal::Trifocal`] type, its normalisation by T232 and the measurements (8), (10).
//! * [`trifocal_linear`], [`trifocal_planar`]: linear estimators from the incidence relation (7).
//! * [`trifocal_motion`]: the planar-motion tensor with its 5 degrees of freedom (the default refit).
//! * [`ransac`]: a seeded, adaptive RANSAC shared by all estimators.
//! * [`measurement`]: the front the simulator and the `vpf` command call.
//! * [`planar_rotation`]: the heading change between two views from a planar E (key-to-key feedforward).
//! * [`null_space`]: the stacked-system solver (null vector and conditioning) under all of them.

pub mod epipolar;
pub mod error;
pub mod essential;
pub mod essential_8pt;
pub mod essential_planar;
pub mod measurement;
pub mod null_space;
pub mod parallax;
pub mod planar_pose;
pub mod planar_rotation;
pub mod ransac;
pub mod sphere;
pub mod trifocal;
pub mod trifocal_linear;
pub mod trifocal_motion;
pub mod trifocal_planar;

#[cfg(test)]
mod test_support;
#[cfg(test)]
mod tests_noise;
#[cfg(test)]
mod tests_outliers;
#[cfg(test)]
mod tests_vectors;

pub use error::GeometryError;
pub use measurement::{
    eg_measurement, image_error_px, key_curvature_m_ki, tt_measurement, EgMeasurement,
    MeasurementOptions, TtMeasurement,
};
pub use null_space::Conditioning;
pub use trifocal::Trifocal;

use serde::{Deserialize, Serialize};

/// A ray in the canonical camera frame (unit length once it has passed [`sphere::normalised_rays`]).
pub type Ray = nalgebra::Vector3<f64>;

/// Which linear estimator to use (method.md §3.1, 3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// Planar motion: only the elements that planar motion leaves non-zero (4 of E, 12 of T),
    /// each the linear null vector. Default (the front end from pixels refits the tensor as
    /// [`EstimatorKind::PlanarMotion`], method.md §3.2).
    #[default]
    Planar,
    /// As [`EstimatorKind::Planar`], always linear, also from pixels (method.md §3.2's first form).
    PlanarLinear,
    /// As [`EstimatorKind::Planar`], but a trifocal tensor fitted to more than a minimal sample is
    /// fitted with its 5 degrees of freedom of planar motion ([`trifocal_motion`]). E is the same.
    PlanarMotion,
    /// General motion: all 9 elements of E (8-point) or all 27 of T.
    Full,
}
#[cfg(test)]
mod tests_near_key;
