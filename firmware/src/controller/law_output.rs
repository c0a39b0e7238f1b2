//! The law's outputs of one tick and the output check on them and on the drive stage
//! (method.md §7.11).

use vpf_protocol::{ControlParams, ControllerState, FaultCode};

use super::Controller;
use crate::drive::{NonFiniteRequest, WheelSpeeds};

/// Relative slack of the output check's limits (rounding of the sigmoid and of the scaling).
const OUTPUT_LIMIT_TOLERANCE: f32 = 1.0e-4;

/// The output check on the law (method.md §7.11): every output is finite and v is within
/// [0, v_max_mps] (the v sigmoid blends between speeds of (16) and the speed driven, all within
/// it). A finite omega beyond what the wheels can do is not a fault: saturation scales it down,
/// curvature kept.
pub(super) fn law_output_valid(out: &LawOutput, params: &ControlParams) -> bool {
    let finite = out.v_mps.is_finite()
        && out.omega_radps.is_finite()
        && out.omega_t_radps.is_finite()
        && out.omega_bar_radps.is_finite()
        && out.m_d.is_finite();
    let slack_mps = params.v_max_mps * OUTPUT_LIMIT_TOLERANCE;
    finite && -slack_mps <= out.v_mps && out.v_mps <= params.v_max_mps + slack_mps
}

/// Law outputs of one tick, before the drive stage.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LawOutput {
    pub v_mps: f32,
    pub omega_radps: f32,
    pub omega_t_radps: f32,
    pub omega_bar_radps: f32,
    pub m_d: f32,
    /// The segment ended on this tick.
    pub switched: bool,
}

impl Controller {
    /// The drive stage of a tick, with the output check: a non-finite request, or a command
    /// beyond the wheel speed limit (which saturation rules out), raises `InvalidOutput` and
    /// stops; what is sent is always finite and within the limit.
    pub(super) fn drive_command(&mut self, out: &LawOutput, limiter_dt_s: f32) -> WheelSpeeds {
        let wheels = match self
            .drive
            .try_command(out.v_mps, out.omega_radps, limiter_dt_s)
        {
            Ok(wheels) => wheels,
            Err(NonFiniteRequest { wheels }) => {
                self.invalid_output();
                wheels
            }
        };
        let drive = self.params.drive;
        if wheels.within(drive.max_wheel_radps * (1.0 + OUTPUT_LIMIT_TOLERANCE)) {
            return wheels;
        }
        self.invalid_output();
        self.drive.clamp_to_limits();
        self.drive.wheels()
    }

    /// Raises `InvalidOutput` and, while running, stops within the deceleration limit.
    pub(super) fn invalid_output(&mut self) {
        self.set_fault(FaultCode::InvalidOutput, true);
        if self.state == ControllerState::Running {
            self.begin_stop(ControllerState::Stopped);
        }
    }
}
