//! `frames.csv` of a pixels run: one row per camera frame with what the estimator measured
//! against the controller's target and the ground truth beside it (docs/scenarios.md).

use super::pose::Pose;
use vpf_protocol::{Measurement, MeasurementFlags};

/// One camera frame of a pixels run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRow {
    /// Simulated time of the frame [s].
    pub t_s: f64,
    /// The target key image the frame was measured against.
    pub target_index: u16,
    /// The measurement's flag bits (bit 0 valid, then too few features, estimation failed,
    /// degenerate).
    pub flags: u8,
    /// Inliers of the estimate.
    pub inliers: u16,
    /// Triplets the tracker followed into the frame.
    pub tracked: usize,
    /// The measured m.
    pub m: f32,
    /// The m of the true poses (NaN where undefined).
    pub m_true: f64,
    /// The measured f2.
    pub f2: f32,
    /// The target key's distance ahead of the camera, along the camera's heading [m]
    /// (negative once the camera has passed it).
    pub target_ahead_m: f64,
    /// The target key's distance to the right of the camera [m].
    pub target_right_m: f64,
    /// Whether a measurement against the next target went out with this frame, and its
    /// validity (empty, `true` or `false`).
    pub next_valid: Option<bool>,
}

impl FrameRow {
    /// The row of frame `m` taken at `t_s` from `current` against the key at `target`.
    pub fn of(
        t_s: f64,
        m: &Measurement,
        tracked: usize,
        m_true: Option<f64>,
        current: &Pose,
        target: &Pose,
        next: Option<&Measurement>,
    ) -> FrameRow {
        let (right, ahead) = current.local_of(target);
        FrameRow {
            t_s,
            target_index: m.target_index,
            flags: m.flags.0,
            inliers: m.inliers,
            tracked,
            m: m.m,
            m_true: m_true.unwrap_or(f64::NAN),
            f2: m.f2,
            target_ahead_m: ahead,
            target_right_m: right,
            next_valid: next.map(|n| n.flags.is_valid()),
        }
    }
}

/// Header of `frames.csv`.
pub const FRAMES_HEADER: &str = "t_s,target_index,valid,reason,inliers,tracked,m,m_true,f2,\
target_ahead_m,target_right_m,next_valid";

/// The reason a measurement is invalid, by its flag bits (empty for a valid one).
fn reason(flags: u8) -> &'static str {
    let f = MeasurementFlags(flags);
    if f.is_valid() {
        ""
    } else if flags & MeasurementFlags::TOO_FEW_FEATURES != 0 {
        "too-few-features"
    } else if flags & MeasurementFlags::DEGENERATE != 0 {
        "degenerate"
    } else if flags & MeasurementFlags::STALE != 0 {
        "stale"
    } else {
        "estimation-failed"
    }
}

/// `frames.csv` of `rows`.
pub fn frames_csv(rows: &[FrameRow]) -> String {
    let mut text = format!("{FRAMES_HEADER}\n");
    for r in rows {
        let m_true = if r.m_true.is_finite() {
            format!("{:.5}", r.m_true)
        } else {
            String::new()
        };
        text.push_str(&format!(
            "{:.3},{},{},{},{},{},{:.5},{},{:.5},{:.4},{:.4},{}\n",
            r.t_s,
            r.target_index,
            MeasurementFlags(r.flags).is_valid(),
            reason(r.flags),
            r.inliers,
            r.tracked,
            r.m,
            m_true,
            r.f2,
            r.target_ahead_m,
            r.target_right_m,
            r.next_valid.map_or(String::new(), |v| v.to_string()),
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_name_the_reason_and_the_geometry() {
        let mut m = crate::vision::measure::unmeasured(4);
        m.flags = MeasurementFlags::invalid(MeasurementFlags::DEGENERATE);
        let target = Pose::new(0.0, 1.0, 0.0);
        let row = FrameRow::of(2.5, &m, 120, None, &Pose::new(0.1, 0.9, 0.0), &target, None);
        assert!((row.target_ahead_m - 0.1).abs() < 1e-12);
        assert!((row.target_right_m + 0.1).abs() < 1e-12);
        let text = frames_csv(&[row]);
        let line = text.lines().nth(1).unwrap_or_default();
        assert!(
            line.starts_with("2.500,4,false,degenerate,0,120,"),
            "{line}"
        );
        assert!(line.ends_with(",0.1000,-0.1000,"), "{line}");
    }
}
