//! The feedforward omega_bar of FF+RT (15), evaluated on every tick (method.md §4).
//!
//! * `Feedforward::PaperKm`, the paper: omega_bar = (17) k_m v(t) m_ki / d_min
//!   ([`law::omega_bar_radps`]) with v(t) the smoothed v of the segment and m_ki the current
//!   segment's. At a switch m_ki changes at once, so omega_bar steps there; only v is smoothed,
//!   as in the paper, whose FF+RT omega_bar is constant over a segment.
//! * `feedforward_blend` (an extension): the segment's feedforward input, m_ki for `PaperKm`
//!   or the feedforward curvature [1/m] for the taught forms without a distance index, follows a
//!   smoothstep from its value at the switch to the new segment's over `v_transition_s`, so
//!   omega_bar has no step either.
//! * The taught forms (`TaughtArc`, `KeyRotation`, `KeyRotationRamp`), extensions themselves:
//!   where the first segment has a taught distance, the curvature follows the distance driven and
//!   blends across the taught key positions ([`TaughtFeedforward`]) whatever `feedforward_blend`
//!   says (that blending is part of those forms); omega_bar = c v(t).

use vpf_protocol::{ControlParams, Feedforward, Segment};

use crate::feedforward::TaughtFeedforward;
use crate::law::{self, SegmentPlan};
use crate::plan::PlanWindow;
use crate::smooth::Transition;

/// The feedforward of the route being followed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct OmegaBar {
    /// Distance-indexed curvature of the taught forms (`None`: indexed by segment).
    taught: Option<TaughtFeedforward>,
    /// Segment-indexed input ([`segment_input`]) at the last switch, blended from.
    from: f32,
    /// Blend weight 0 -> 1 from the last switch (1 throughout without `feedforward_blend`).
    blend: Transition,
    /// Segment-indexed input of the last tick.
    input: f32,
}

/// What omega_bar is made of, per segment: m_ki for `PaperKm` ((17) is applied to it), the
/// feedforward curvature [1/m] for the taught forms ([`law::curvature_ff_per_m`]).
fn segment_input(params: &ControlParams, plan: &SegmentPlan) -> f32 {
    match params.feedforward {
        Feedforward::PaperKm => plan.m_ki,
        _ => plan.curvature_ff_per_m,
    }
}

impl OmegaBar {
    /// No route started: omega_bar = 0 until [`OmegaBar::start`].
    pub(crate) const fn new() -> Self {
        Self {
            taught: None,
            from: 0.0,
            blend: Transition::constant(1.0),
            input: 0.0,
        }
    }

    /// At the route's start on `first` (planned as `plan`): no blend in progress.
    pub(crate) fn start(params: &ControlParams, first: &Segment, plan: &SegmentPlan) -> Self {
        let input = segment_input(params, plan);
        Self {
            taught: TaughtFeedforward::start(params, first),
            from: input,
            blend: Transition::constant(1.0),
            input,
        }
    }

    /// `ds_m` driven (moves the distance index of the taught forms).
    pub(crate) fn advance(&mut self, ds_m: f32, params: &ControlParams, window: &PlanWindow) {
        if let Some(taught) = self.taught.as_mut() {
            taught.advance(ds_m, params, window);
        }
    }

    /// A switch at `now_us`: with `feedforward_blend` the input blends from its last value to
    /// the next segment's; without, the next segment's applies at once.
    pub(crate) fn switch(&mut self, params: &ControlParams, now_us: u64) {
        if params.feedforward_blend {
            self.from = self.input;
            self.blend = Transition::new(0.0, 1.0, now_us, params.v_transition_s);
        } else {
            self.blend = Transition::constant(1.0);
        }
    }

    /// omega_bar [rad/s] at `now_us` on the segment planned as `plan`, at the law's `v_mps`.
    pub(crate) fn radps(
        &mut self,
        params: &ControlParams,
        window: &PlanWindow,
        plan: &SegmentPlan,
        v_mps: f32,
        now_us: u64,
    ) -> f32 {
        if let Some(taught) = self.taught {
            let blend_m = params.v_transition_s * params.v_max_mps;
            return taught.curvature_per_m(params, window, blend_m) * v_mps;
        }
        let target = segment_input(params, plan);
        let blend_weight = self.blend.value(now_us);
        self.input = if blend_weight >= 1.0 {
            target
        } else {
            self.from + (target - self.from) * blend_weight
        };
        match params.feedforward {
            Feedforward::PaperKm => {
                law::omega_bar_radps(params.k_m, v_mps, self.input, params.d_min_m)
            }
            _ => self.input * v_mps,
        }
    }
}
