//! The law's outputs of one tick and the output check on them (method.md §7.11).

use vpf_protocol::ControlParams;

/// Relative slack of the output check's limits (rounding of the sigmoid and of the scaling).
pub(super) const OUTPUT_LIMIT_TOLERANCE: f32 = 1.0e-4;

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
