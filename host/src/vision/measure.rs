//! The measurement of one frame from its rays: the TT or EG estimate against the current target
//! key image and the image error (19), packed as a protocol [`Measurement`]. The simulator (rays of
//! scene points), `vpf estimate` and the image front end (rays of tracked features) all build their
//! measurement here. A frame the estimator cannot use is flagged invalid with the reason, never
//! sent as valid (method.md §7.13):
//!
//! * `TOO_FEW_FEATURES`: fewer matched points than the estimator needs, or fewer inliers than
//!   `min_inliers`;
//! * `DEGENERATE`: a fit whose conditioning is below `min_conditioning` (a planar or collinear
//!   scene), an EG pair with less parallax than `min_parallax_rad` (the short baseline near the
//!   target), an epipole at infinity, or a TT |f2| below `min_abs_f2`;
//! * `ESTIMATION_FAILED`: RANSAC found no consensus, or a value is not finite.

use crate::geometry::{
    eg_measurement, tt_measurement, GeometryError, MeasurementOptions, Ray, Trifocal,
};
use nalgebra::Matrix3;
use vpf_protocol::{Measurement, MeasurementFlags, MeasurementKind};

/// Fewest points handed to an estimator (the planar TT needs 7 triplets, the 8-point EG 8 pairs:
/// the estimator itself reports the exact need).
pub const MIN_POINTS: usize = 7;

/// Estimator settings of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// TT or EG.
    pub kind: MeasurementKind,
    /// Options of the TT estimator.
    pub tt: MeasurementOptions,
    /// Options of the EG estimator.
    pub eg: MeasurementOptions,
    /// A fit whose `next_over_largest` conditioning is below this is flagged DEGENERATE.
    pub min_conditioning: f64,
    /// A measurement whose estimate rests on fewer inliers than this is flagged
    /// TOO_FEW_FEATURES (the paper's real robot stopped below 30 matches).
    pub min_inliers: usize,
    /// A TT measurement with |f2| below this is flagged DEGENERATE: (14) divides by f2.
    pub min_abs_f2: f64,
    /// An EG measurement whose derotated median parallax is below this [rad] is flagged
    /// DEGENERATE: the baseline is too short for E to describe more than the pixel noise
    /// (method.md §7.14).
    pub min_parallax_rad: f64,
}

/// Default of [`EstimatorConfig::min_abs_f2`]: far below the firmware's singularity guard
/// (`f2_guard`, 0.05), which already fades the RT term out there, so only a numerically
/// singular TT measurement is refused.
pub const DEFAULT_MIN_ABS_F2: f64 = 1e-6;

/// Default of [`EstimatorConfig::min_parallax_rad`]: the lower edge of the noise floor of 1 px
/// on the built-in cameras (method.md §7.14).
pub const DEFAULT_MIN_PARALLAX_RAD: f64 = 0.004;

/// The matched rays of one frame, in the view order of the method.
#[derive(Clone, Copy, Debug)]
pub enum FrameRays<'a> {
    /// TT: rays of the same points in the target key image I_i, the previous key image I_(i-1)
    /// and the current image (method.md §3.2).
    Triplets {
        /// View 1, the target key image.
        target: &'a [Ray],
        /// View 2, the previous key image.
        previous: &'a [Ray],
        /// View 3, the current image.
        current: &'a [Ray],
    },
    /// EG: rays of the same points in the current image and the target key image (method.md §3.1).
    Pairs {
        /// The current image.
        current: &'a [Ray],
        /// The target key image.
        target: &'a [Ray],
    },
}

impl FrameRays<'_> {
    /// Number of correspondences (of the first view).
    pub fn len(&self) -> usize {
        match self {
            FrameRays::Triplets { target, .. } | FrameRays::Pairs { target, .. } => target.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The model behind a measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatedModel {
    /// The trifocal tensor, normalised by T232.
    Tensor(Trifocal),
    /// The essential matrix with its epipoles' x.
    Essential {
        /// E, with X_c^T E X_t = 0.
        matrix: Matrix3<f64>,
        /// e_cx, the current epipole's x (= m).
        e_cx: f64,
        /// e_tx, the target epipole's x.
        e_tx: f64,
    },
}

/// A frame's measurement and, when the estimate succeeded, its model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The protocol measurement (seq and age_us left 0 for the caller).
    pub measurement: Measurement,
    /// The fitted tensor or essential matrix; `None` when estimation failed.
    pub model: Option<EstimatedModel>,
    /// Correspondences handed to the estimator.
    pub matches: usize,
}

fn flag_of(e: &GeometryError) -> u8 {
    match e {
        GeometryError::TooFewPoints { .. } => MeasurementFlags::TOO_FEW_FEATURES,
        GeometryError::Degenerate => MeasurementFlags::DEGENERATE,
        _ => MeasurementFlags::ESTIMATION_FAILED,
    }
}

/// A measurement against `target_index` that has nothing measured yet: every value 0, flagged
/// invalid (`ESTIMATION_FAILED`) until an estimate says otherwise.
pub fn unmeasured(target_index: u16) -> Measurement {
    Measurement {
        seq: 0,
        target_index,
        m: 0.0,
        f2: 0.0,
        f1_times_d: 0.0,
        image_error_px: 0.0,
        inliers: 0,
        age_us: 0,
        flags: MeasurementFlags::invalid(MeasurementFlags::ESTIMATION_FAILED),
    }
}

/// The measurement of one frame against target key `target_index` from its matched `rays` and
/// the image error (19) computed by the caller from its pixels. The method follows the rays'
/// variant (triplets: TT, pairs: EG); `cfg` gives the estimator options and the validity rules.
pub fn measure_rays(
    cfg: &EstimatorConfig,
    target_index: u16,
    rays: FrameRays<'_>,
    image_error: Result<f64, GeometryError>,
) -> Estimate {
    let mut out = unmeasured(target_index);
    let matches = rays.len();
    let (needed, is_tt) = match rays {
        FrameRays::Triplets { .. } => (MIN_POINTS.max(cfg.min_inliers), true),
        FrameRays::Pairs { .. } => ((MIN_POINTS + 1).max(cfg.min_inliers), false),
    };
    // (m, f2, f1 d, inliers, conditioning, parallax [rad]; TT needs no baseline of its own).
    type Fitted = (f64, f64, f64, usize, f64, f64, EstimatedModel);
    let estimate: Result<Fitted, GeometryError> = if matches < needed {
        Err(GeometryError::TooFewPoints {
            needed,
            got: matches,
        })
    } else {
        match rays {
            FrameRays::Triplets {
                target,
                previous,
                current,
            } => tt_measurement(target, previous, current, &cfg.tt).map(|t| {
                let model = EstimatedModel::Tensor(t.tensor);
                (
                    t.m,
                    t.f2,
                    0.0,
                    t.inliers,
                    t.conditioning.next_over_largest,
                    f64::INFINITY,
                    model,
                )
            }),
            FrameRays::Pairs { current, target } => {
                eg_measurement(current, target, &cfg.eg).map(|e| {
                    let model = EstimatedModel::Essential {
                        matrix: e.essential,
                        e_cx: e.m,
                        e_tx: e.e_tx,
                    };
                    let cond = e.conditioning.next_over_largest;
                    (
                        e.m,
                        e.f2,
                        e.f1_times_d,
                        e.inliers,
                        cond,
                        e.parallax_rad,
                        model,
                    )
                })
            }
        }
    };
    let mut model = None;
    match (estimate, image_error) {
        (Ok((m, f2, f1_times_d, inliers, cond, parallax, fitted)), Ok(err)) => {
            model = Some(fitted);
            out.m = m as f32;
            out.f2 = f2 as f32;
            out.f1_times_d = f1_times_d as f32;
            out.image_error_px = err as f32;
            out.inliers = u16::try_from(inliers).unwrap_or(u16::MAX);
            let finite = [out.m, out.f2, out.f1_times_d, out.image_error_px]
                .iter()
                .all(|v| v.is_finite());
            let singular_f2 = is_tt && f2.abs() < cfg.min_abs_f2;
            out.flags = if !finite {
                MeasurementFlags::invalid(MeasurementFlags::ESTIMATION_FAILED)
            } else if inliers < cfg.min_inliers {
                MeasurementFlags::invalid(MeasurementFlags::TOO_FEW_FEATURES)
            } else if cond.is_nan()
                || cond < cfg.min_conditioning
                || singular_f2
                || parallax < cfg.min_parallax_rad
            {
                MeasurementFlags::invalid(MeasurementFlags::DEGENERATE)
            } else {
                MeasurementFlags::valid()
            };
        }
        (Err(e), _) | (_, Err(e)) => {
            if let GeometryError::TooFewPoints { got, .. } = e {
                out.inliers = u16::try_from(got).unwrap_or(u16::MAX);
            }
            out.flags = MeasurementFlags::invalid(flag_of(&e));
        }
    }
    Estimate {
        measurement: out,
        model,
        matches,
    }
}
