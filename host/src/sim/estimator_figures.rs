//! How well and how fast the host estimator measured during a run: the inliers its estimates
//! rest on, the wall time of one measurement, and the error of m against the m of the true poses
//! (metrics `estimator`, docs/scenarios.md).
//!
//! The true m is the geometry's value at the true poses (method.md §3.1, 3.2): in TT
//! `m = t_x2 / (-t_y1)`, with (t_x2, t_y2) the target key seen from the current camera and t_y1
//! the previous key's forward distance to the target; in EG `m = e_cx = t_x2 / t_y2`, the tangent
//! of the target's bearing. The wall times are the only figures of a run that are not
//! deterministic for a seed ([`EstimatorFigures::without_wall_times`]).

use super::frame_log::FrameRow;
use crate::memory::replay::TrackingFigures;
use serde::{Deserialize, Serialize};
use vpf_protocol::Measurement;

pub use crate::geometry::planar_pose::true_m;

/// What the run's frames have told of the estimator, frame by frame.
#[derive(Clone, Debug, Default)]
pub struct EstimatorLog {
    inliers: Vec<u16>,
    wall_ms: Vec<f64>,
    m_error_sq_sum: f64,
    m_error_abs_max: f64,
    m_compared: u64,
    render_ms: Vec<f64>,
    rows: Vec<FrameRow>,
}

impl EstimatorLog {
    /// Takes one frame's measurement, the wall time it took [ms] and the true m (if defined).
    /// The inliers and the m error count for valid measurements only.
    pub fn frame(&mut self, m: &Measurement, wall_ms: f64, truth: Option<f64>) {
        self.wall_ms.push(wall_ms);
        if !m.flags.is_valid() {
            return;
        }
        self.inliers.push(m.inliers);
        if let Some(t) = truth {
            let e = f64::from(m.m) - t;
            self.m_error_sq_sum += e * e;
            self.m_error_abs_max = self.m_error_abs_max.max(e.abs());
            self.m_compared += 1;
        }
    }

    /// Keeps one frame's row of `frames.csv` (pixels mode).
    pub fn row(&mut self, row: FrameRow) {
        self.rows.push(row);
    }

    /// The rows kept so far, handed over (the log keeps none after).
    pub fn take_rows(&mut self) -> Vec<FrameRow> {
        std::mem::take(&mut self.rows)
    }

    /// Takes the wall time of rendering one frame (pixels mode) [ms].
    pub fn rendered(&mut self, wall_ms: f64) {
        self.render_ms.push(wall_ms);
    }

    /// The figures of the frames so far.
    pub fn figures(&self) -> EstimatorFigures {
        let mut ms = self.wall_ms.clone();
        ms.sort_by(f64::total_cmp);
        let mut render = self.render_ms.clone();
        render.sort_by(f64::total_cmp);
        let n = self.inliers.len();
        EstimatorFigures {
            frames_measured: self.wall_ms.len() as u64,
            frames_valid: n as u64,
            mean_inliers: if n == 0 {
                0.0
            } else {
                self.inliers.iter().map(|&v| f64::from(v)).sum::<f64>() / n as f64
            },
            min_inliers: self.inliers.iter().copied().min().unwrap_or(0),
            estimator_ms_median: quantile(&ms, 0.5),
            estimator_ms_p95: quantile(&ms, 0.95),
            rms_m_error: if self.m_compared == 0 {
                0.0
            } else {
                (self.m_error_sq_sum / self.m_compared as f64).sqrt()
            },
            max_abs_m_error: self.m_error_abs_max,
            m_error_frames: self.m_compared,
            render_ms_median: quantile(&render, 0.5),
            render_ms_p95: quantile(&render, 0.95),
            tracking: None,
        }
    }
}

/// The `estimator` figures of `metrics.json`. Equality leaves the wall times out: the rest is
/// deterministic for a seed.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct EstimatorFigures {
    /// Frames the estimator measured.
    pub frames_measured: u64,
    /// Of them, the measurements flagged valid.
    pub frames_valid: u64,
    /// Mean inliers of the valid measurements.
    pub mean_inliers: f64,
    /// Fewest inliers of a valid measurement (0 without any).
    pub min_inliers: u16,
    /// Median wall time of one measurement [ms] (not deterministic).
    pub estimator_ms_median: f64,
    /// 95th percentile of the wall time of one measurement [ms] (not deterministic).
    pub estimator_ms_p95: f64,
    /// RMS of the valid measurements' m minus the true m ([`true_m`]) [-].
    pub rms_m_error: f64,
    /// Largest |m - true m| of a valid measurement [-].
    pub max_abs_m_error: f64,
    /// Valid measurements the m error was taken over.
    pub m_error_frames: u64,
    /// Median wall time of rendering one frame [ms] (pixels mode; 0 otherwise; not deterministic).
    #[serde(default)]
    pub render_ms_median: f64,
    /// 95th percentile of the wall time of rendering one frame [ms] (not deterministic).
    #[serde(default)]
    pub render_ms_p95: f64,
    /// The replay front end's tracking figures (pixels mode only).
    #[serde(default)]
    pub tracking: Option<TrackingFiguresJson>,
}

/// The tracking figures of the pixels mode in `metrics.json`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrackingFiguresJson {
    /// Frames measured against the controller's target.
    pub frames: u64,
    /// Features lost: per frame, the segment's features not followed into it, summed.
    pub features_lost: u64,
    /// Mean features lost per frame.
    pub features_lost_per_frame: u64,
    /// Re-anchorings of the trackers against their key images.
    pub reanchors: u64,
    /// Frames with too few tracks (`vision.min_tracks`).
    pub frames_few_tracks: u64,
    /// Frames also measured against the next target (near the end of a segment).
    pub next_target_frames: u64,
}

impl From<TrackingFigures> for TrackingFiguresJson {
    fn from(t: TrackingFigures) -> Self {
        Self {
            frames: t.frames,
            features_lost: t.features_lost,
            features_lost_per_frame: t.features_lost / t.frames.max(1),
            reanchors: t.reanchors,
            frames_few_tracks: t.frames_few_tracks,
            next_target_frames: t.next_target_frames,
        }
    }
}

impl PartialEq for EstimatorFigures {
    fn eq(&self, other: &Self) -> bool {
        let (a, b) = (self.without_wall_times(), other.without_wall_times());
        (
            a.frames_measured,
            a.frames_valid,
            a.min_inliers,
            a.m_error_frames,
        ) == (
            b.frames_measured,
            b.frames_valid,
            b.min_inliers,
            b.m_error_frames,
        ) && (a.mean_inliers, a.rms_m_error, a.max_abs_m_error)
            == (b.mean_inliers, b.rms_m_error, b.max_abs_m_error)
            && a.tracking == b.tracking
    }
}

impl EstimatorFigures {
    /// The figures with the wall times set to 0: what is deterministic for a seed.
    pub fn without_wall_times(self) -> Self {
        Self {
            estimator_ms_median: 0.0,
            estimator_ms_p95: 0.0,
            render_ms_median: 0.0,
            render_ms_p95: 0.0,
            ..self
        }
    }
}

impl EstimatorFigures {
    /// The figures with the replay front end's tracking figures (pixels mode).
    pub fn with_tracking(self, tracking: Option<TrackingFigures>) -> Self {
        Self {
            tracking: tracking.map(TrackingFiguresJson::from),
            ..self
        }
    }
}

/// The `q` quantile of sorted values (nearest rank; 0 for none).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::pose::Pose;
    use vpf_protocol::{MeasurementFlags, MeasurementKind};

    fn measurement(m: f32, inliers: u16, valid: bool) -> Measurement {
        Measurement {
            seq: 0,
            target_index: 1,
            m,
            f2: 1.0,
            f1_times_d: 0.0,
            image_error_px: 1.0,
            inliers,
            age_us: 0,
            flags: if valid {
                MeasurementFlags::valid()
            } else {
                MeasurementFlags::invalid(MeasurementFlags::DEGENERATE)
            },
        }
    }

    #[test]
    fn true_m_is_the_target_s_side_offset_in_key_spacings_for_tt_and_its_bearing_for_eg() {
        let previous = Pose {
            x_m: 0.0,
            y_m: 0.0,
            phi_rad: 0.0,
        };
        let target = Pose {
            x_m: 0.0,
            y_m: 2.0,
            ..previous
        };
        // 0.5 m behind the target and 0.1 m to its left: the target is 0.1 m to the right.
        let current = Pose {
            x_m: -0.1,
            y_m: 1.5,
            ..previous
        };
        let (tx2, ty2) = current.local_of(&target);
        assert!(
            (tx2 - 0.1).abs() < 1e-12 && (ty2 - 0.5).abs() < 1e-12,
            "{tx2} {ty2}"
        );
        let tt = true_m(MeasurementKind::Tt, &previous, &target, &current).unwrap();
        assert!((tt - 0.1 / -2.0).abs() < 1e-12, "{tt}");
        let eg = true_m(MeasurementKind::Eg, &previous, &target, &current).unwrap();
        assert!((eg - 0.1 / 0.5).abs() < 1e-12, "{eg}");
        // Beside the target EG's tangent is not compared; TT's m stays defined.
        let beside = Pose {
            x_m: -0.1,
            y_m: 2.0,
            ..previous
        };
        assert!(true_m(MeasurementKind::Eg, &previous, &target, &beside).is_none());
        assert!(true_m(MeasurementKind::Tt, &previous, &target, &beside).is_some());
        assert!(true_m(MeasurementKind::Tt, &target, &target, &current).is_none());
    }

    #[test]
    fn figures_count_valid_frames_and_compare_m_with_the_truth() {
        let mut log = EstimatorLog::default();
        log.frame(&measurement(0.3, 12, true), 1.0, Some(0.0));
        log.frame(&measurement(-0.4, 10, true), 3.0, Some(0.0));
        log.frame(&measurement(9.0, 2, false), 2.0, Some(0.0));
        log.frame(&measurement(7.0, 11, true), 4.0, None);
        let f = log.figures();
        assert_eq!((f.frames_measured, f.frames_valid), (4, 3));
        assert!((f.mean_inliers - 11.0).abs() < 1e-12);
        assert_eq!(f.min_inliers, 10);
        // The invalid frame's m of 9 and the frame without a truth are not compared.
        assert_eq!(f.m_error_frames, 2);
        assert!(
            (f.rms_m_error - (0.125f64).sqrt()).abs() < 1e-6,
            "{}",
            f.rms_m_error
        );
        assert!((f.max_abs_m_error - 0.4).abs() < 1e-6);
        assert_eq!((f.estimator_ms_median, f.estimator_ms_p95), (2.0, 4.0));
        let d = f.without_wall_times();
        assert_eq!((d.estimator_ms_median, d.estimator_ms_p95), (0.0, 0.0));
        assert_eq!(d.rms_m_error, f.rms_m_error);
    }

    #[test]
    fn no_frames_give_zero_figures() {
        assert_eq!(
            EstimatorLog::default().figures(),
            EstimatorFigures::default()
        );
    }
}
