//! What the controller reports: a tick's wheel command, the status of the last tick, and what
//! became of a measurement ([`MeasurementGate`]).

use vpf_protocol::{ControllerState, Measurement};

use crate::drive::WheelSpeeds;
use crate::plausibility::measurement_plausible;
use crate::switching::SwitchCause;

/// One tick's output: wheel speed commands and the body speeds they make.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelCommand {
    /// Left wheel speed command [rad/s].
    pub left_radps: f32,
    /// Right wheel speed command [rad/s].
    pub right_radps: f32,
    /// Translational speed of the wheel commands [m/s].
    pub v_mps: f32,
    /// Rotational speed of the wheel commands [rad/s].
    pub omega_radps: f32,
    /// The segment ended on this tick: a switch to the next key image, or the end of the route
    /// (then the state is no longer `Running`).
    pub switched: bool,
}

/// What the controller did on its last tick (for telemetry and the simulator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// State machine state.
    pub state: ControllerState,
    /// Key image currently targeted.
    pub target_index: u16,
    /// Segment time t since the switch [s].
    pub t_segment_s: f32,
    /// v of the law, before the drive limits [m/s].
    pub v_law_mps: f32,
    /// omega of the law (15), before the drive limits [rad/s].
    pub omega_law_radps: f32,
    /// RT term omega_t (14), weights applied [rad/s].
    pub omega_t_radps: f32,
    /// Feedforward omega_bar of (15) [rad/s] (0 in RT).
    pub omega_bar_radps: f32,
    /// m the law uses: the held measurement or, with the measurement filter, its estimate [-]
    /// (0 before the segment's first valid measurement).
    pub m_law: f32,
    /// Reference m_d(t) (13) [-].
    pub m_d: f32,
    /// Wheel speed commands after saturation and acceleration limit.
    pub wheels: WheelSpeeds,
    /// Body speeds of the wheel commands: v [m/s].
    pub v_mps: f32,
    /// Body speeds of the wheel commands: omega [rad/s].
    pub omega_radps: f32,
    /// Active fault bits ([`vpf_protocol::FaultCode::bit`]) raised by the controller.
    pub faults: u16,
    /// Segments ended since `Configure` (key images reached or given up).
    pub switches: u32,
    /// Why the last segment ended (`None` before the first switch since `Configure`): on the
    /// tick where `WheelCommand::switched` is set, the cause of that switch.
    pub last_switch_cause: Option<SwitchCause>,
    /// Distance driven since `Configure` by the controller's odometry [m]: from the wheel
    /// encoders when the board reports them (`Controller::tick_with_odometry`), else from the
    /// wheel command.
    pub odometry_m: f32,
}

/// What happened to a measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasurementUse {
    /// Held as the current measurement.
    Used,
    /// Not running: ignored.
    NotRunning,
    /// Taken against another key image than the target: ignored.
    OtherTarget,
    /// Its `seq` is not newer than the newest seen: ignored.
    Old,
    /// Captured before the controller's last stop began, or older than
    /// `measurement_timeout_ms` when it arrived: ignored (a resumed route never steers on what
    /// was seen before the stop).
    Stale,
    /// Not valid (flags, or a value outside its plausible range, NaN and infinities
    /// included: [`crate::plausibility`]): ignored.
    Invalid,
}

impl Status {
    /// The status of a controller that has not run: `Idle`, everything 0.
    pub const fn idle() -> Self {
        Self {
            state: ControllerState::Idle,
            target_index: 0,
            t_segment_s: 0.0,
            v_law_mps: 0.0,
            omega_law_radps: 0.0,
            omega_t_radps: 0.0,
            omega_bar_radps: 0.0,
            m_law: 0.0,
            m_d: 0.0,
            wheels: WheelSpeeds::ZERO,
            v_mps: 0.0,
            omega_radps: 0.0,
            faults: 0,
            switches: 0,
            last_switch_cause: None,
            odometry_m: 0.0,
        }
    }
}

/// Lets through the measurements newer than every one seen that carry usable values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeasurementGate {
    newest_seq: Option<u32>,
}

impl MeasurementGate {
    /// No measurement seen yet.
    pub const fn new() -> Self {
        Self { newest_seq: None }
    }

    /// `Ok` for a measurement newer (by `seq`, in serial-number order, robust to the u32
    /// wrapping) than every one seen, flagged valid and with plausible values; else why not. A
    /// newer but invalid one still becomes the newest seen.
    pub fn admit(&mut self, m: &Measurement) -> Result<(), MeasurementUse> {
        if let Some(newest) = self.newest_seq {
            if (m.seq.wrapping_sub(newest) as i32) <= 0 {
                return Err(MeasurementUse::Old);
            }
        }
        self.newest_seq = Some(m.seq);
        if m.flags.is_valid() && measurement_plausible(m) {
            Ok(())
        } else {
            Err(MeasurementUse::Invalid)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vpf_protocol::MeasurementFlags;

    fn measurement(seq: u32) -> Measurement {
        Measurement {
            seq,
            target_index: 1,
            m: 0.1,
            f2: -0.5,
            f1_times_d: 0.0,
            image_error_px: 10.0,
            inliers: 20,
            age_us: 0,
            flags: MeasurementFlags::valid(),
        }
    }

    #[test]
    fn gate_takes_newer_valid_measurements_across_the_wrap() {
        let mut gate = MeasurementGate::new();
        assert_eq!(gate.admit(&measurement(u32::MAX - 1)), Ok(()));
        assert_eq!(
            gate.admit(&measurement(u32::MAX - 1)),
            Err(MeasurementUse::Old)
        );
        assert_eq!(gate.admit(&measurement(3)), Ok(()), "newer after the wrap");
        assert_eq!(gate.admit(&measurement(u32::MAX)), Err(MeasurementUse::Old));
        let mut nan = measurement(4);
        nan.image_error_px = f32::NAN;
        assert_eq!(gate.admit(&nan), Err(MeasurementUse::Invalid));
        let mut flagged = measurement(5);
        flagged.flags = MeasurementFlags::invalid(MeasurementFlags::DEGENERATE);
        assert_eq!(gate.admit(&flagged), Err(MeasurementUse::Invalid));
        assert_eq!(gate.admit(&measurement(5)), Err(MeasurementUse::Old));
        assert_eq!(gate.admit(&measurement(6)), Ok(()));
    }
}
