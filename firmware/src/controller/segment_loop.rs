//! The segment loop of a tick (method.md §4, Algorithm 1): segment time, the switching rule and
//! the law while running; the segment's distance clock while stopping; the switch itself.

use vpf_protocol::{ControlMode, ControllerState, FaultCode};

use super::law_output::LawOutput;
use super::Controller;
use crate::law;
use crate::segment::RtTerm;
use crate::smooth::Transition;
use crate::switching::SwitchCause;

impl Controller {
    /// The running part of a tick: segment time, switching rule, then the law.
    pub(super) fn run(&mut self, now_us: u64, dt_us: u64, fresh: bool) -> LawOutput {
        let driven = self.driven();
        let Some(seg) = self.segment.as_mut() else {
            self.begin_stop(ControllerState::Stopped);
            return LawOutput::default();
        };
        let params = &self.params;
        let ds_m = seg.advance(params, dt_us, now_us, driven);
        self.omega_bar.advance(ds_m, params, &self.plan);
        if seg.begin_final_approach(params) {
            // The route's end comes at v_min (method.md §7.16).
            let v_final_mps = crate::float::min_f32(params.v_min_mps, seg.plan.v_mps);
            let v_now_mps = self.v.value(now_us);
            self.v = Transition::new(v_now_mps, v_final_mps, now_us, params.v_transition_s);
        }
        let end_cause = seg.end_cause(params);
        let switched = end_cause.is_some();
        if switched {
            self.switch(now_us, end_cause);
        }
        let params = &self.params;
        let Some(seg) = self
            .segment
            .as_ref()
            .filter(|_| self.state == ControllerState::Running)
        else {
            return LawOutput {
                switched,
                ..LawOutput::default()
            };
        };
        let v_mps = self.v.value(now_us);
        let omega_bar_radps = match params.mode {
            ControlMode::FfRt => self
                .omega_bar
                .radps(params, &self.plan, &seg.plan, v_mps, now_us),
            ControlMode::Rt => 0.0,
        };
        let RtTerm {
            omega_t_radps,
            m_d,
            k_t,
        } = seg.rt_term(params, v_mps, fresh);
        let omega_radps = law::omega_radps(params.mode, k_t, omega_t_radps, omega_bar_radps);
        LawOutput {
            v_mps,
            omega_radps,
            omega_t_radps,
            omega_bar_radps,
            m_d,
            switched,
        }
    }

    /// A stopping tick: the segment (by its distance clock) and the distance-indexed feedforward
    /// follow the distance the deceleration still drives.
    pub(super) fn coast(&mut self, now_us: u64, dt_us: u64) {
        let driven = self.driven();
        if let Some(seg) = self.segment.as_mut() {
            let ds_m = seg.advance(&self.params, dt_us, now_us, driven);
            self.omega_bar.advance(ds_m, &self.params, &self.plan);
        }
    }

    /// Ends the current segment for `cause`: the next one starts, or the route finishes, or the
    /// plan starved.
    fn switch(&mut self, now_us: u64, cause: Option<SwitchCause>) {
        let ended_last = self.segment.as_ref().is_some_and(|s| s.is_last);
        let _ended = self.plan.pop();
        self.status.switches = self.status.switches.saturating_add(1);
        self.status.last_switch_cause = cause;
        let next = self.plan.front().filter(|_| !ended_last);
        let (Some(next), Some(segment)) = (next, self.segment.as_mut()) else {
            self.segment = None;
            if ended_last {
                self.begin_stop(ControllerState::Finished);
            } else {
                self.set_fault(FaultCode::PlanStarved, true);
                self.begin_stop(ControllerState::Stopped);
            }
            return;
        };
        // Renewed in place (the runtime is large; a new one moved in would be copied whole).
        segment.renew(&self.params, next);
        let v_mps = segment.plan.v_mps;
        let blend_s = self.params.v_transition_s;
        self.v = Transition::new(self.v.value(now_us), v_mps, now_us, blend_s);
        self.omega_bar.switch(&self.params, now_us);
    }
}
