//! The taught feedforward of FF+RT, indexed by distance driven (method.md §4 invites a feedforward from
//! the key-to-key rotation computed offline).
//!
//! Segment i of the route covers the taught distance s_i from key i-1 to key i and turns by
//! dphi_i (`law::ff_rotation_rad`: the key-image rotation, or 2 atan(-m_ki) for an arc), so its
//! feedforward curvature is c_i = dphi_i / s_i over the distance interval [B_(i-1), B_i) of the
//! route, B_i = s_1 + ... + s_i (`KeyRotationRamp`: c_i plus a linear ramp over the span with
//! the same total turn, [`law::ff_ramp_per_m`]). The curvature follows the odometric distance s
//! driven since the start, not the visual switches: a switch before or after the key (the 1.1 tau
//! timeout, the image-error trigger) then does not move where the robot turns. Across each boundary B the
//! curvature blends by a smoothstep centred on B over `blend_m`; the smoothstep is antisymmetric
//! about its midpoint, so the blend does not change the total turn of the route.
//!
//! Distances are counted from the start of the current span, not from the start of the route:
//! an f32 route distance would lose a tick's few millimetres against its own size on long routes
//! (its spacing is 1 mm at 8-16 km), while a span's distances stay below a few metres.
//!
//! This distance-indexed blending is part of the taught forms, which are extensions of the paper
//! themselves, so it applies whatever `feedforward_blend` says. The paper's (17)
//! (`Feedforward::PaperKm`) is not handled here: it stays tied to the segments (`omega_bar`).

use vpf_protocol::{ControlParams, Segment};

use crate::law;
use crate::plan::PlanWindow;
use crate::smooth::smoothstep;

/// One segment of the route seen by the feedforward.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Span {
    index: u16,
    /// B_(i-1) - B_(j-1), with j the current span: where the segment starts, from the start
    /// of the current span (0 for the current span, -s_(j-1) for the one before it) [m].
    start_m: f32,
    /// s_i [m].
    length_m: f32,
    /// c_i = dphi_i / s_i [1/m]: the mean curvature.
    per_m: f32,
    /// Change of the curvature from the span's start to its end [1/m] (0: constant).
    ramp_per_m: f32,
}

impl Span {
    fn end_m(&self) -> f32 {
        self.start_m + self.length_m
    }

    /// Curvature at route distance `s_m` (clamped to the span) [1/m].
    fn at(&self, s_m: f32) -> f32 {
        let u = ((s_m - self.start_m) / self.length_m).clamp(0.0, 1.0);
        self.per_m + self.ramp_per_m * (u - 0.5)
    }
}

/// Distance-indexed feedforward curvature of the taught forms.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaughtFeedforward {
    /// Distance driven since the start of the current span [m].
    route_m: f32,
    /// What the last additions to `route_m` lost to rounding (a compensated sum) [m].
    carry_m: f32,
    span: Option<Span>,
    /// The span before the current one.
    previous: Option<Span>,
    /// The span after the current one, once looked up (from the middle of the current span on,
    /// so the look-up and its `atanf` run far from the boundary and the switch near it).
    next: Option<Span>,
}

impl TaughtFeedforward {
    /// Starts at the beginning of `first` (route distance 0). `None` when `first` carries no
    /// taught rotation (paper form, or no taught distance): the caller falls back to (17).
    pub fn start(params: &ControlParams, first: &Segment) -> Option<Self> {
        let span = span(params, first, 0.0)?;
        Some(Self {
            route_m: 0.0,
            carry_m: 0.0,
            span: Some(span),
            previous: None,
            next: None,
        })
    }

    /// Adds `ds_m` driven and moves to the next span(s) of `plan` when their start is passed.
    /// When the next span is not in the window the current one goes on.
    pub fn advance(&mut self, ds_m: f32, params: &ControlParams, plan: &PlanWindow) {
        // Compensated (Kahan) sum: the ticks' millimetres do not drift against the metres.
        let step_m = ds_m - self.carry_m;
        let sum_m = self.route_m + step_m;
        self.carry_m = (sum_m - self.route_m) - step_m;
        self.route_m = sum_m;
        // Bounded: one span per call at most (spans are much longer than a tick's distance).
        let Some(current) = self.span else {
            return;
        };
        let past_middle = self.route_m >= current.start_m + 0.5 * current.length_m;
        if self.next.is_none() && (past_middle || self.route_m >= current.end_m()) {
            self.next = next_span(params, plan, &current);
        }
        if self.route_m >= current.end_m() {
            if let Some(next) = self.next.take() {
                // Distances from the new span's start.
                let shift_m = current.end_m();
                self.route_m -= shift_m;
                self.previous = Some(Span {
                    start_m: current.start_m - shift_m,
                    ..current
                });
                self.span = Some(Span {
                    start_m: next.start_m - shift_m,
                    ..next
                });
            }
        }
    }

    /// Feedforward curvature at the current route distance [1/m], blended over `blend_m` across
    /// the span boundaries (the next span is looked up in `plan`).
    pub fn curvature_per_m(&self, params: &ControlParams, plan: &PlanWindow, blend_m: f32) -> f32 {
        let Some(current) = self.span else {
            return 0.0;
        };
        let half_m = 0.5 * blend_m;
        let route_m = self.route_m;
        if route_m < current.start_m + half_m {
            // Second half of the blend across the start boundary.
            let weight = smoothstep(current.start_m - half_m, current.start_m + half_m, route_m);
            let previous_per_m = self
                .previous
                .map_or(current.at(route_m), |previous| previous.at(route_m));
            return previous_per_m + (current.at(route_m) - previous_per_m) * weight;
        }
        if route_m > current.end_m() - half_m {
            let next = match self.next {
                Some(next) => Some(next),
                None => next_span(params, plan, &current),
            };
            let next_per_m = next.map_or(current.at(route_m), |next| next.at(route_m));
            let weight = smoothstep(current.end_m() - half_m, current.end_m() + half_m, route_m);
            return current.at(route_m) + (next_per_m - current.at(route_m)) * weight;
        }
        current.at(route_m)
    }

    /// Distance driven since the start of the current span [m].
    pub fn into_span_m(&self) -> f32 {
        self.route_m
    }
}

/// The span after `current`, when its segment is in `plan` and carries a taught rotation.
fn next_span(params: &ControlParams, plan: &PlanWindow, current: &Span) -> Option<Span> {
    let segment = plan.find(current.index.checked_add(1)?)?;
    span(params, segment, current.end_m())
}

fn span(params: &ControlParams, segment: &Segment, start_m: f32) -> Option<Span> {
    let rotation_rad = law::ff_rotation_rad(params, segment)?;
    let length_m = segment.taught_distance_m;
    let per_m = rotation_rad / length_m;
    Some(Span {
        index: segment.index,
        start_m,
        length_m,
        per_m,
        ramp_per_m: law::ff_ramp_per_m(params, segment, per_m),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use vpf_protocol::Feedforward;

    fn seg(index: u16, length_m: f32, rotation_rad: f32) -> Segment {
        Segment {
            index,
            m_ki: 0.0,
            taught_distance_m: length_m,
            rotation_rad,
            last: false,
        }
    }

    #[test]
    fn curvature_follows_distance_and_blending_keeps_the_total_turn() {
        let params = ControlParams {
            feedforward: Feedforward::KeyRotation,
            ..ControlParams::default()
        };
        let segs = [seg(1, 1.5, 0.3), seg(2, 1.6, 0.0), seg(3, 1.4, -0.2)];
        let mut plan = PlanWindow::new();
        for s in segs {
            plan.push(s).unwrap();
        }
        let mut ff = TaughtFeedforward::start(&params, &segs[0]).unwrap();
        let (ds_m, blend_m) = (0.001, 0.4);
        let mut turned_rad = 0.0;
        let mut previous = ff.curvature_per_m(&params, &plan, blend_m);
        let mut largest_change = 0.0_f32;
        let mut route_m = 0.0_f64;
        while route_m < 4.5 - 0.5 * f64::from(blend_m) {
            let c = ff.curvature_per_m(&params, &plan, blend_m);
            // The next span looked up ahead gives what a look-up on the tick gives.
            let uncached = TaughtFeedforward { next: None, ..ff };
            assert_eq!(c, uncached.curvature_per_m(&params, &plan, blend_m));
            largest_change = largest_change.max((c - previous).abs());
            previous = c;
            turned_rad += c * ds_m;
            ff.advance(ds_m, &params, &plan);
            route_m += f64::from(ds_m);
        }
        // Up to 4.3 m: spans 1 and 2 whole, 1.2 m of span 3 (its end blend starts at 4.3 m).
        let expected_rad = 0.3 + 0.0 - 0.2 * 1.2 / 1.4;
        assert!(
            (turned_rad - expected_rad).abs() < 2e-3,
            "turned {turned_rad}"
        );
        // No step: the largest change per mm is that of the smoothstep.
        assert!(largest_change < 0.01, "{largest_change}");
        // Mid-span values are the spans' own.
        let mut probe = TaughtFeedforward::start(&params, &segs[0]).unwrap();
        probe.advance(0.75, &params, &plan);
        assert!((probe.curvature_per_m(&params, &plan, blend_m) - 0.2).abs() < 1e-6);
    }

    #[test]
    fn a_next_segment_that_arrives_after_the_middle_of_the_span_is_still_taken() {
        let params = ControlParams {
            feedforward: Feedforward::KeyRotation,
            ..ControlParams::default()
        };
        let (first, second) = (seg(1, 1.0, 0.2), seg(2, 1.0, -0.4));
        let mut plan = PlanWindow::new();
        plan.push(first).unwrap();
        let mut ff = TaughtFeedforward::start(&params, &first).unwrap();
        ff.advance(0.8, &params, &plan);
        assert_eq!(ff.next, None);
        plan.push(second).unwrap();
        ff.advance(0.1, &params, &plan);
        assert_eq!(ff.next.map(|n| n.index), Some(2));
        ff.advance(0.2, &params, &plan);
        assert!((ff.curvature_per_m(&params, &plan, 0.0) + 0.4).abs() < 1e-6);
        assert_eq!(ff.previous.map(|p| p.index), Some(1));
    }

    #[test]
    fn paper_form_has_no_taught_feedforward() {
        let params = ControlParams::default();
        assert!(TaughtFeedforward::start(&params, &seg(1, 1.5, 0.3)).is_none());
        let taught = ControlParams {
            feedforward: Feedforward::KeyRotation,
            ..params
        };
        assert!(TaughtFeedforward::start(&taught, &seg(1, 0.0, 0.3)).is_none());
    }

    #[test]
    #[allow(clippy::indexing_slicing)] // a fixed table of span starts, indexed by the bounded loop
    fn fifteen_km_of_ticks_keep_the_spans_where_f64_puts_them() {
        // 10,000 spans of 1.42-1.6 m (15.1 km) driven in ticks of 4 mm (0.4 m/s at 100 Hz),
        // the plan window refilled as a node would: the span in use and the distance into it
        // stay those of the same sums in f64. (A route distance in f32 was 0.5 mm off per tick
        // at 8-16 km: tens of metres by the end.)
        let params = ControlParams {
            feedforward: Feedforward::KeyRotation,
            ..ControlParams::default()
        };
        let length = |i: u16| 1.42 + 0.18 * f32::from(i % 7) / 6.0;
        let segment = |i: u16| seg(i, length(i), 0.01);
        let mut plan = PlanWindow::new();
        let mut next = 1u16;
        while plan.room() > 0 {
            plan.push(segment(next)).unwrap();
            next += 1;
        }
        let mut ff = TaughtFeedforward::start(&params, &segment(1)).unwrap();
        let (ds_m, blend_m) = (0.004_f32, 0.4);
        // Where each span starts, summed in f64 (index 0 unused).
        let mut starts_m = [0.0_f64; 10_002];
        for i in 2..10_002u16 {
            starts_m[usize::from(i)] = starts_m[usize::from(i - 1)] + f64::from(length(i - 1));
        }
        let (mut driven_m, mut worst_m) = (0.0_f64, 0.0_f64);
        let mut plain_route_m = 0.0_f32;
        let mut index = 1u16;
        while index < 10_000 {
            ff.advance(ds_m, &params, &plan);
            driven_m += f64::from(ds_m);
            plain_route_m += ds_m;
            index = ff.span.map_or(0, |s| s.index);
            // The window drops the segments behind the current one and takes the next.
            while plan.front().is_some_and(|s| s.index + 1 < index) {
                plan.pop();
                plan.push(segment(next)).unwrap();
                next += 1;
            }
            // Where the feedforward is on the route, against the f64 sum of the ticks.
            let at_m = starts_m[usize::from(index)] + f64::from(ff.into_span_m());
            worst_m = worst_m.max((at_m - driven_m).abs());
            let c = ff.curvature_per_m(&params, &plan, blend_m);
            assert!(c.is_finite());
        }
        assert!(driven_m > 15_000.0);
        // What a plain f32 route distance would read: far off (4 mm is 4.1 of its 1 mm steps
        // at 8-16 km and rounds to 4).
        let plain_error_m = (f64::from(plain_route_m) - driven_m).abs();
        assert!(plain_error_m > 100.0, "{plain_error_m}");
        // With a plain f32 sum of the ticks into each span it was 0.053 m after 15 km; the
        // compensated sum keeps it within a tenth of a millimetre.
        assert!(worst_m < 1e-4, "{worst_m}");
    }
}
