//! The streamed plan window: a fixed ring of the next [`Segment`]s of the route.
//!
//! While running, the front of the window is the segment being followed; the host streams the
//! following ones on request ([`PlanWindow::need`], sent as `NeedSegments`). Indices must be
//! contiguous after the first accepted segment; a segment with `last` ends the route.

use heapless::Deque;
use vpf_protocol::Segment;

use crate::plausibility::check_segment;

/// How many segments the window holds (reported in `HelloAck` as `plan_capacity`).
pub const PLAN_CAPACITY: usize = 16;

/// Why a segment was not taken into the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanError {
    /// The window is full.
    Full,
    /// Already received (index below the next expected one): ignored.
    Duplicate,
    /// Not the next index (a gap): the host must resend from [`PlanWindow::need`].
    Gap {
        /// The index expected next.
        expected: u16,
    },
    /// The route's last segment was already received.
    AfterLast,
    /// Sent before the plan's first index (`PlanFrom`) is known.
    NoStart,
    /// `m_ki`, `taught_distance_m` or `rotation_rad` is not finite, or `taught_distance_m` < 0.
    BadValue,
    /// `field` is finite but outside its plausible range ([`crate::plausibility`]).
    OutOfRange {
        /// The segment field.
        field: &'static str,
    },
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            PlanError::Full => write!(f, "segment refused: the plan window is full"),
            PlanError::Duplicate => write!(f, "segment refused: index already received"),
            PlanError::Gap { expected } => {
                write!(f, "segment refused: index must be {expected} (the next one)")
            }
            PlanError::AfterLast => write!(f, "segment refused: the route's last segment was received"),
            PlanError::NoStart => write!(f, "segment refused: the plan's first index (PlanFrom) is not known yet"),
            PlanError::BadValue => write!(
                f,
                "segment refused: m_ki, taught_distance_m and rotation_rad must be finite, taught_distance_m >= 0"
            ),
            PlanError::OutOfRange { field } => write!(
                f,
                "segment refused: {field} is outside its plausible range"
            ),
        }
    }
}

impl core::error::Error for PlanError {}

/// A fixed-capacity ring of upcoming segments.
#[derive(Clone, Debug)]
pub struct PlanWindow {
    ring: Deque<Segment, PLAN_CAPACITY>,
    /// Index expected next; `None` until the first segment of the route arrives.
    next_index: Option<u16>,
    /// The segment with `last` was received.
    last_received: bool,
    /// The index the first segment must have (`PlanFrom`); `None`: any.
    first_index: Option<u16>,
}

impl Default for PlanWindow {
    fn default() -> Self {
        Self::new()
    }
}

impl PlanWindow {
    /// An empty window for a new route.
    pub const fn new() -> Self {
        Self {
            ring: Deque::new(),
            next_index: None,
            last_received: false,
            first_index: None,
        }
    }

    /// The route's first segment must have `first_index` (until one is taken; later calls with
    /// the same index change nothing, another one restarts nothing either: it is ignored).
    pub fn expect_first(&mut self, first_index: u16) {
        if self.next_index.is_none() {
            self.first_index = Some(first_index);
        }
    }

    /// True once the first index is known (`PlanFrom`) or a segment was taken.
    pub fn has_start(&self) -> bool {
        self.first_index.is_some() || self.next_index.is_some()
    }

    /// Forgets the route.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// Appends `segment`. The first segment of a route must have the index given to
    /// [`PlanWindow::expect_first`] (any index when none was given); later ones must follow on.
    pub fn push(&mut self, segment: Segment) -> Result<(), PlanError> {
        if !segment.m_ki.is_finite()
            || !segment.taught_distance_m.is_finite()
            || !segment.rotation_rad.is_finite()
            || segment.taught_distance_m < 0.0
        {
            return Err(PlanError::BadValue);
        }
        check_segment(&segment)?;
        let expected = self.next_index.or(self.first_index);
        if let Some(expected) = expected {
            if segment.index < expected {
                return Err(PlanError::Duplicate);
            }
            if self.last_received {
                return Err(PlanError::AfterLast);
            }
            if segment.index != expected {
                return Err(PlanError::Gap { expected });
            }
        }
        self.ring.push_back(segment).map_err(|_| PlanError::Full)?;
        self.last_received = segment.last;
        // An index of u16::MAX cannot be followed: the route must end there.
        self.next_index = Some(segment.index.saturating_add(1));
        if segment.index == u16::MAX {
            self.last_received = true;
        }
        Ok(())
    }

    /// The segment at the front (the one being followed while running).
    pub fn front(&self) -> Option<&Segment> {
        self.ring.front()
    }

    /// The held segment with this index, if any.
    pub fn find(&self, index: u16) -> Option<&Segment> {
        self.ring.iter().find(|s| s.index == index)
    }

    /// Removes the front segment (at a switch).
    pub fn pop(&mut self) -> Option<Segment> {
        self.ring.pop_front()
    }

    /// Segments held.
    pub fn len(&self) -> usize {
        self.ring.len()
    }

    /// True when no segment is held.
    pub fn is_empty(&self) -> bool {
        self.ring.is_empty()
    }

    /// Free slots.
    pub fn room(&self) -> usize {
        PLAN_CAPACITY.saturating_sub(self.ring.len())
    }

    /// True once the route's last segment has been received.
    pub fn last_received(&self) -> bool {
        self.last_received
    }

    /// The index expected next (`None` before the first segment of the route).
    pub fn next_index(&self) -> Option<u16> {
        self.next_index
    }

    /// `Some(from_index)` when there is room and the route is not complete: the host should send
    /// segments from `from_index` on. Before the first segment and its index are known
    /// `from_index` is 0, meaning "from the start of the route" (`PlanFrom`, then the segments).
    pub fn need(&self) -> Option<u16> {
        if self.last_received || self.room() == 0 {
            None
        } else {
            Some(self.next_index.or(self.first_index).unwrap_or(0))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(index: u16, last: bool) -> Segment {
        Segment {
            index,
            m_ki: 0.01 * f32::from(index),
            taught_distance_m: 1.5,
            rotation_rad: 0.0,
            last,
        }
    }

    #[test]
    fn contiguous_route_fills_requests_and_ends() {
        let mut plan = PlanWindow::new();
        assert_eq!(plan.need(), Some(0));
        assert_eq!(plan.push(seg(3, false)), Ok(()));
        assert_eq!(plan.need(), Some(4));
        assert_eq!(plan.push(seg(3, false)), Err(PlanError::Duplicate));
        assert_eq!(
            plan.push(seg(5, false)),
            Err(PlanError::Gap { expected: 4 })
        );
        for i in 4..(3 + PLAN_CAPACITY as u16) {
            assert_eq!(plan.push(seg(i, false)), Ok(()));
        }
        assert_eq!(plan.room(), 0);
        assert_eq!(plan.need(), None);
        assert_eq!(plan.push(seg(19, false)), Err(PlanError::Full));
        assert_eq!(plan.pop().map(|s| s.index), Some(3));
        assert_eq!(plan.need(), Some(19));
        assert_eq!(plan.push(seg(19, true)), Ok(()));
        assert_eq!(plan.need(), None);
        assert_eq!(plan.pop().map(|s| s.index), Some(4));
        assert_eq!(plan.push(seg(20, false)), Err(PlanError::AfterLast));
        assert_eq!(plan.front().map(|s| s.index), Some(5));
        let bad = Segment {
            index: 20,
            m_ki: f32::NAN,
            taught_distance_m: 1.5,
            rotation_rad: 0.0,
            last: false,
        };
        assert_eq!(plan.push(bad), Err(PlanError::BadValue));
        extern crate std;
        use std::string::ToString;
        assert_eq!(
            PlanError::Gap { expected: 4 }.to_string(),
            "segment refused: index must be 4 (the next one)"
        );
        plan.clear();
        assert!(plan.is_empty());
        assert_eq!(plan.need(), Some(0));
    }
}
