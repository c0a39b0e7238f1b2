//! `telemetry.csv`: one line per telemetry frame the live loop sees, with the host's receive
//! time. The session keeps the latest frame and the loop looks about once a millisecond, so a
//! frame is missing only when two arrived within one look (the telemetry comes at 10 Hz).

use std::io::{self, Write};
use vpf_protocol::{ControllerState, Telemetry};

/// The CSV header (the columns of [`TelemetryCsv::row`]).
pub const HEADER: &str = "host_t_s,tick,state,target_index,t_segment_s,v_mps,omega_radps,\
v_law_mps,omega_law_radps,omega_t_radps,m_d,wheel_left_radps,wheel_right_radps,odometry_m,\
left_duty,right_duty,faults";

/// The controller state as written in the CSV.
pub fn state_name(state: ControllerState) -> &'static str {
    match state {
        ControllerState::Idle => "idle",
        ControllerState::Ready => "ready",
        ControllerState::Running => "running",
        ControllerState::Stopping => "stopping",
        ControllerState::Stopped => "stopped",
        ControllerState::Finished => "finished",
    }
}

/// Writes telemetry lines to `W`.
pub struct TelemetryCsv<W: Write> {
    out: W,
    rows: u64,
}

impl<W: Write> TelemetryCsv<W> {
    /// A log on `out`; writes the header.
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        Ok(Self { out, rows: 0 })
    }

    /// One telemetry frame received at `host_t_s` (seconds since the run's start).
    pub fn row(&mut self, host_t_s: f64, t: &Telemetry) -> io::Result<()> {
        self.rows += 1;
        writeln!(
            self.out,
            "{host_t_s:.4},{},{},{},{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{:.4},{}",
            t.tick,
            state_name(t.state),
            t.target_index,
            t.t_segment_s,
            t.v_mps,
            t.omega_radps,
            t.v_law_mps,
            t.omega_law_radps,
            t.omega_t_radps,
            t.m_d,
            t.wheel_left_radps,
            t.wheel_right_radps,
            t.odometry_m,
            t.left_duty,
            t.right_duty,
            t.faults
        )
    }

    /// Lines written, the header not counted.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes and gives the writer back.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_has_a_field_per_column() {
        let mut log = TelemetryCsv::new(Vec::new()).unwrap();
        let t = Telemetry {
            tick: 7,
            state: ControllerState::Stopping,
            target_index: 3,
            t_segment_s: 1.25,
            v_mps: 0.3,
            omega_radps: -0.1,
            v_law_mps: 0.31,
            omega_law_radps: -0.11,
            omega_t_radps: 0.02,
            m_d: 0.5,
            wheel_left_radps: 4.0,
            wheel_right_radps: 3.5,
            odometry_m: 2.5,
            left_duty: 0.25,
            right_duty: -0.125,
            faults: 4,
            boot_id: 1,
        };
        log.row(0.5, &t).unwrap();
        assert_eq!(log.rows(), 1);
        let text = String::from_utf8(log.finish().unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        let columns = lines[0].split(',').count();
        assert_eq!(columns, 17);
        let fields: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(fields.len(), columns);
        assert_eq!((fields[1], fields[2], fields[3]), ("7", "stopping", "3"));
        assert_eq!(
            (fields[13], fields[14], fields[15], fields[16]),
            ("2.5000", "0.2500", "-0.1250", "4")
        );
    }
}
