//! The per-tick records of a run and `trajectory.csv`, one line per tick.

use super::pose::Pose;
use std::io::Write;

/// One controller tick as seen by the simulator (ground truth and controller internals).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickRecord {
    /// Simulated time since the start command [s].
    pub t_s: f64,
    /// True pose.
    pub pose: Pose,
    /// Arc length of the closest path point [m].
    pub s_m: f64,
    /// Distance to the taught path [m].
    pub position_error_m: f64,
    /// Signed lateral offset, positive to the right of the path [m].
    pub lateral_error_m: f64,
    /// Heading minus the path tangent at the closest point, wrapped [rad].
    pub angular_error_rad: f64,
    /// Latest image error (19) against the current target [px] (NaN before the first frame).
    pub image_error_px: f64,
    /// Translational speed of the wheel commands [m/s].
    pub v_mps: f64,
    /// Rotational speed of the wheel commands [rad/s].
    pub omega_radps: f64,
    /// v of the control law, before the drive limits [m/s] (NaN when the law did not run).
    pub v_law_mps: f64,
    /// omega of the control law (omega_bar + k_t omega_t), before the drive limits [rad/s]
    /// (NaN when the law did not run).
    pub omega_law_radps: f64,
    /// RT term omega_t [rad/s].
    pub omega_t_radps: f64,
    /// Latest measurement m sent to the controller (NaN before the first).
    pub m: f64,
    /// Reference m_d(t) (13).
    pub m_d: f64,
    /// Key image targeted by the controller.
    pub target_index: u16,
    /// No valid measurement for `measurement_timeout_ms`: the law runs on feedforward only.
    pub measurement_timeout: bool,
    /// No valid measurement for `measurement_stop_ms`: stopping or stopped, waiting for features.
    pub measurement_lost: bool,
}

/// Header of `trajectory.csv`.
pub const TRAJECTORY_HEADER: &str = "t_s,x_m,y_m,phi_rad,s_m,position_error_m,lateral_error_m,\
angular_error_rad,image_error_px,v_mps,omega_radps,v_law_mps,omega_law_radps,omega_t_radps,m,m_d,\
target,measurement_timeout,measurement_lost";

/// Writes the header line of `trajectory.csv`.
pub fn write_trajectory_header(out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "{TRAJECTORY_HEADER}")
}

/// Writes one tick's line of `trajectory.csv`.
pub fn write_trajectory_line(out: &mut impl Write, r: &TickRecord) -> std::io::Result<()> {
    writeln!(
        out,
        "{:.4},{:.5},{:.5},{:.6},{:.4},{:.5},{:.5},{:.6},{:.3},{:.5},{:.6},{:.5},{:.6},{:.6},\
         {:.6},{:.6},{},{},{}",
        r.t_s,
        r.pose.x_m,
        r.pose.y_m,
        r.pose.phi_rad,
        r.s_m,
        r.position_error_m,
        r.lateral_error_m,
        r.angular_error_rad,
        r.image_error_px,
        r.v_mps,
        r.omega_radps,
        r.v_law_mps,
        r.omega_law_radps,
        r.omega_t_radps,
        r.m,
        r.m_d,
        r.target_index,
        u8::from(r.measurement_timeout),
        u8::from(r.measurement_lost)
    )
}

/// `trajectory.csv`: one line per tick (a run that streams its records writes the same lines
/// as it goes, [`super::record_stream::TrajectoryWriter`]).
pub fn trajectory_csv(records: &[TickRecord]) -> String {
    let mut out: Vec<u8> = Vec::with_capacity(records.len() * 160 + 256);
    // Writing to a Vec cannot fail.
    let _ = write_trajectory_header(&mut out);
    for r in records {
        let _ = write_trajectory_line(&mut out, r);
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(t: f64) -> TickRecord {
        TickRecord {
            t_s: t,
            pose: Pose::default(),
            s_m: 0.0,
            position_error_m: 0.1,
            lateral_error_m: 0.1,
            angular_error_rad: -0.1,
            image_error_px: 2.0,
            v_mps: 0.3,
            omega_radps: 0.2,
            v_law_mps: 0.3,
            omega_law_radps: f64::NAN,
            omega_t_radps: 0.0,
            m: f64::NAN,
            m_d: 0.0,
            target_index: 1,
            measurement_timeout: false,
            measurement_lost: false,
        }
    }

    #[test]
    fn trajectory_has_header_and_one_line_per_tick() {
        let csv = trajectory_csv(&[rec(0.0), rec(0.01)]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], TRAJECTORY_HEADER);
        assert_eq!(
            lines[1].split(',').count(),
            TRAJECTORY_HEADER.split(',').count()
        );
        let doc = include_str!("../../../docs/scenarios.md");
        for column in TRAJECTORY_HEADER.split(',') {
            assert!(
                doc.contains(&format!("`{column}`")),
                "{column} is not documented"
            );
        }
    }
}
