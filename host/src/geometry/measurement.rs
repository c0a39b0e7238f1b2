//! The measurement front (method.md §3): what the simulator and the `vpf` command call per image.
//!
//! * [`tt_measurement`]: m = T221/T232 and f2 = T223/T232 from (target key, previous key, current) rays.
//! * [`eg_measurement`]: m = e_cx and the terms of (9) from (current, target) rays.
//! * [`key_curvature_m_ki`]: m_ki of a segment (method.md §3.3), TT form or EG form for the first segment.
//! * [`image_error_px`]: the image error (19).
//!
//! Rays may have any length (they are normalised here); estimator and RANSAC settings come per call.

use super::epipolar::EpipolarState;
use super::essential::EssentialProblem;
use super::parallax::derotated_median_parallax_rad;
use super::ransac::{ransac, Fit, RansacOptions, RansacProblem};
use super::sphere::normalised_rays;
use super::trifocal::{Trifocal, TrifocalProblem};
use super::{Conditioning, EstimatorKind, GeometryError, Ray};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// Per-call estimation settings.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct MeasurementOptions {
    /// Planar (default) or full estimator.
    pub estimator: EstimatorKind,
    /// RANSAC settings; `None` fits all correspondences directly (outlier-free data only).
    pub ransac: Option<RansacOptions>,
}

impl MeasurementOptions {
    /// The default estimator with RANSAC at its default settings.
    pub fn robust() -> MeasurementOptions {
        MeasurementOptions {
            estimator: EstimatorKind::Planar,
            ransac: Some(RansacOptions::default()),
        }
    }
}

/// The TT measurement of method.md §3.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TtMeasurement {
    /// m = T221 / T232.
    pub m: f64,
    /// f2 = T223 / T232 (10); near 0 is the TT law's singularity.
    pub f2: f64,
    /// Triplets the tensor was fitted on.
    pub inliers: usize,
    /// Conditioning of the final fit.
    pub conditioning: Conditioning,
    /// The estimated tensor, normalised by T232.
    pub tensor: Trifocal,
}

/// The EG measurement of method.md §3.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgMeasurement {
    /// m = e_cx.
    pub m: f64,
    /// e_tx.
    pub e_tx: f64,
    /// f2 = 1 / cos^2(phi - psi) (9).
    pub f2: f64,
    /// f1 * d = sin(phi - psi) / cos^2(phi - psi) (9, sign of method.md §3.1): divide by the assumed distance d > 0.
    pub f1_times_d: f64,
    /// psi = -atan(e_tx) (6), radians.
    pub psi: f64,
    /// phi - psi = atan(e_cx) (6), radians.
    pub phi_minus_psi: f64,
    /// Pairs E was fitted on.
    pub inliers: usize,
    /// Conditioning of the final fit (short baselines drive `next_over_largest` towards 0).
    pub conditioning: Conditioning,
    /// The estimated essential matrix (singular values 1, 1, 0).
    pub essential: Matrix3<f64>,
    /// Median angle between the pairs once the best rotation about the vertical is removed
    /// [rad] ([`super::parallax`]): the baseline's trace in the rays, which falls to the pixel
    /// noise's level near the target, where E describes the noise.
    pub parallax_rad: f64,
}

/// Fits with RANSAC or directly on all correspondences; returns the fit and its support.
fn solve<P: RansacProblem>(
    problem: &P,
    opts: &MeasurementOptions,
) -> Result<(Fit<P::Model>, usize), GeometryError> {
    match &opts.ransac {
        Some(r) => ransac(problem, r).map(|o| (o.fit, o.inliers.len())),
        None => {
            let all: Vec<usize> = (0..problem.len()).collect();
            problem
                .fit(&all)
                .map(|f| (f, all.len()))
                .ok_or(GeometryError::Degenerate)
        }
    }
}

/// Fails with [`GeometryError::NonFinite`] unless every value is finite.
fn finite(values: &[f64]) -> Result<(), GeometryError> {
    values
        .iter()
        .all(|v| v.is_finite())
        .then_some(())
        .ok_or(GeometryError::NonFinite)
}

/// Estimates the normalised tensor of a triplet of views in method.md §3.2's order.
fn estimate_tensor(
    v1: &[Ray],
    v2: &[Ray],
    v3: &[Ray],
    opts: &MeasurementOptions,
) -> Result<(Trifocal, usize, Conditioning), GeometryError> {
    let (v1, v2, v3) = (
        normalised_rays(v1)?,
        normalised_rays(v2)?,
        normalised_rays(v3)?,
    );
    let problem = TrifocalProblem::new(opts.estimator, &v1, &v2, &v3)?;
    let (fit, inliers) = solve(&problem, opts)?;
    Ok((fit.model.normalised_by_t232()?, inliers, fit.conditioning))
}

/// The TT measurement from matched rays of the target key image I_i (view 1), the previous key image
/// I_(i-1) (view 2) and the current image (view 3).
pub fn tt_measurement(
    target_rays: &[Ray],
    prev_rays: &[Ray],
    current_rays: &[Ray],
    opts: &MeasurementOptions,
) -> Result<TtMeasurement, GeometryError> {
    let (tensor, inliers, conditioning) =
        estimate_tensor(target_rays, prev_rays, current_rays, opts)?;
    let (m, f2) = (tensor.m(), tensor.f2());
    finite(&[m, f2])?;
    Ok(TtMeasurement {
        m,
        f2,
        inliers,
        conditioning,
        tensor,
    })
}

/// The EG measurement from matched rays of the current image and the target key image.
pub fn eg_measurement(
    current_rays: &[Ray],
    target_rays: &[Ray],
    opts: &MeasurementOptions,
) -> Result<EgMeasurement, GeometryError> {
    if current_rays.len() != target_rays.len() {
        return Err(GeometryError::LengthMismatch);
    }
    let (current, target) = (
        normalised_rays(current_rays)?,
        normalised_rays(target_rays)?,
    );
    let problem = EssentialProblem::new(opts.estimator, &current, &target)?;
    let (fit, inliers) = solve(&problem, opts)?;
    let s = EpipolarState::from_essential(&fit.model)?;
    finite(&[s.e_cx, s.e_tx, s.f1_times_d, s.f2])?;
    let (_, parallax_rad) =
        derotated_median_parallax_rad(&current, &target).ok_or(GeometryError::Degenerate)?;
    Ok(EgMeasurement {
        m: s.e_cx,
        e_tx: s.e_tx,
        f2: s.f2,
        f1_times_d: s.f1_times_d,
        psi: s.psi,
        phi_minus_psi: s.phi_minus_psi,
        inliers,
        conditioning: fit.conditioning,
        essential: fit.model,
        parallax_rad,
    })
}

/// m_ki of the segment ending at key i, TT form (method.md §3.3): T221 / T223 of the triplet
/// (I_i, I_(i-2), I_(i-1)); the target key I_i, the second previous I_(i-2), the previous I_(i-1).
pub fn key_curvature_m_ki_tt(
    target_key_rays: &[Ray],
    second_previous_key_rays: &[Ray],
    previous_key_rays: &[Ray],
    opts: &MeasurementOptions,
) -> Result<f64, GeometryError> {
    let (tensor, _, _) = estimate_tensor(
        target_key_rays,
        second_previous_key_rays,
        previous_key_rays,
        opts,
    )?;
    if tensor.t223().abs() <= f64::EPSILON * tensor.norm() {
        return Err(GeometryError::Degenerate);
    }
    let m_ki = tensor.m_ki();
    finite(&[m_ki])?;
    Ok(m_ki)
}

/// m_ki, EG form (method.md §3.3): e_cx of the pair current = I_(i-1), target = I_i.
pub fn key_curvature_m_ki_eg(
    previous_key_rays: &[Ray],
    target_key_rays: &[Ray],
    opts: &MeasurementOptions,
) -> Result<f64, GeometryError> {
    eg_measurement(previous_key_rays, target_key_rays, opts).map(|eg| eg.m)
}

/// m_ki of the segment ending at key i (the target key I_i, the previous I_(i-1), the second
/// previous I_(i-2)): the TT form when key i-2 exists, else the EG form (first segment).
pub fn key_curvature_m_ki(
    target_key_rays: &[Ray],
    previous_key_rays: &[Ray],
    second_previous_key_rays: Option<&[Ray]>,
    opts: &MeasurementOptions,
) -> Result<f64, GeometryError> {
    match second_previous_key_rays {
        Some(second_previous) => {
            key_curvature_m_ki_tt(target_key_rays, second_previous, previous_key_rays, opts)
        }
        None => key_curvature_m_ki_eg(previous_key_rays, target_key_rays, opts),
    }
}

/// Heading change from key image I_(i-1) to I_i [rad] (positive = left turn), from the essential
/// matrix of the pair (current = I_(i-1), target = I_i): the key-to-key rotation the feedforward
/// of FF+RT may use (method.md §4). Only meaningful for planar motion.
pub fn key_rotation_rad(
    previous_key_rays: &[Ray],
    target_key_rays: &[Ray],
    opts: &MeasurementOptions,
) -> Result<f64, GeometryError> {
    let eg = eg_measurement(previous_key_rays, target_key_rays, opts)?;
    super::planar_rotation::heading_change_rad(&eg.essential)
}

/// The image error (19): mean over the matched points of |p_j - p_ij| (pixels), current vs target.
pub fn image_error_px(
    current_px: &[[f64; 2]],
    target_px: &[[f64; 2]],
) -> Result<f64, GeometryError> {
    if current_px.len() != target_px.len() {
        return Err(GeometryError::LengthMismatch);
    }
    if current_px.is_empty() {
        return Err(GeometryError::TooFewPoints { needed: 1, got: 0 });
    }
    let sum: f64 = current_px
        .iter()
        .zip(target_px)
        .map(|(c, t)| (c[0] - t[0]).hypot(c[1] - t[1]))
        .sum();
    let mean = sum / current_px.len() as f64;
    finite(&[mean])?;
    Ok(mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_error_is_the_mean_distance() {
        let c = [[0.0, 0.0], [10.0, 10.0], [5.0, 5.0]];
        let t = [[3.0, 4.0], [10.0, 10.0], [5.0, 7.0]];
        assert!((image_error_px(&c, &t).unwrap() - 7.0 / 3.0).abs() < 1e-15);
        assert_eq!(
            image_error_px(&c, &t[..2]),
            Err(GeometryError::LengthMismatch)
        );
        assert_eq!(
            image_error_px(&[], &[]),
            Err(GeometryError::TooFewPoints { needed: 1, got: 0 })
        );
        assert_eq!(
            image_error_px(&[[f64::NAN, 0.0]], &[[0.0, 0.0]]),
            Err(GeometryError::NonFinite)
        );
    }

    #[test]
    fn options_parse_from_toml() {
        let o: MeasurementOptions =
            toml::from_str("estimator = \"full\"\n[ransac]\nthreshold_rad = 0.004\nseed = 9\n")
                .unwrap();
        assert_eq!(o.estimator, EstimatorKind::Full);
        let r = o.ransac.unwrap();
        assert_eq!(
            (r.threshold_rad, r.seed, r.max_iterations),
            (0.004, 9, RansacOptions::default().max_iterations)
        );
        let d: MeasurementOptions = toml::from_str("").unwrap();
        assert_eq!(d, MeasurementOptions::default());
        assert_eq!(d.estimator, EstimatorKind::Planar);
        assert!(d.ransac.is_none());
    }

    #[test]
    fn bad_inputs_are_errors() {
        let r = vec![Ray::z(); 12];
        let opts = MeasurementOptions::robust();
        assert_eq!(
            tt_measurement(&r, &r, &r[..11], &opts),
            Err(GeometryError::LengthMismatch)
        );
        assert_eq!(
            tt_measurement(&r[..2], &r[..2], &r[..2], &opts),
            Err(GeometryError::TooFewPoints { needed: 3, got: 2 })
        );
        let full = MeasurementOptions {
            estimator: EstimatorKind::Full,
            ..opts
        };
        assert_eq!(
            eg_measurement(&r[..7], &r[..7], &full),
            Err(GeometryError::TooFewPoints { needed: 8, got: 7 })
        );
        let mut bad = r.clone();
        bad[3] = Ray::zeros();
        assert_eq!(
            eg_measurement(&bad, &r, &opts),
            Err(GeometryError::NonFinite)
        );
        // Twelve identical rays determine nothing.
        assert!(matches!(
            tt_measurement(&r, &r, &r, &opts),
            Err(GeometryError::Degenerate | GeometryError::NoConsensus { .. })
        ));
    }
}
