//! The key-crossing switch (method.md §7.18) around the exact TT model on a gentle arc whose key
//! spacings reach 1.6 m, more than the paper timer's 1.1 d_min = 1.54 m: with
//! `switch_timing = "key-crossing"` every segment ends just past its key image, where f2 reaches
//! 0; with the paper's rule (two image-error rises after tau, or 1.1 tau) the timer ends the long
//! segments short of their key and the lag is carried on.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{arc_keys, tt_measurement, RouteSim};
use vpf_firmware::SwitchCause;
use vpf_protocol::{ControlParams, SwitchTiming};

const SPACINGS_M: [f64; 8] = [1.6, 1.58, 1.6, 1.5, 1.6, 1.6, 1.55, 1.6];
const RADIUS_M: f64 = 12.0;

/// The along-path error at each switch, the route's end included [m] (> 0 past the key: f2 times
/// the spacing, f2 of the key just left at the switch tick) and the causes told.
fn switches(params: ControlParams) -> (Vec<f64>, Vec<Option<SwitchCause>>) {
    let keys = arc_keys(RADIUS_M, &SPACINGS_M);
    let mut sim = RouteSim::new(params, keys.clone(), keys[0]);
    let (mut along, mut causes) = (Vec::new(), Vec::new());
    let mut target = sim.controller.target_index();
    for _ in 0..200_000 {
        let sample = sim.step();
        if sample.target != target {
            let k = usize::from(target);
            let (_, f2) = tt_measurement(&keys[k - 1], &keys[k], &sample.pose);
            along.push(f2 * SPACINGS_M[k - 1]);
            causes.push(sim.controller.status().last_switch_cause);
            target = sample.target;
        }
        if !matches!(sample.state, vpf_protocol::ControllerState::Running) {
            break;
        }
    }
    (along, causes)
}

#[test]
fn the_key_crossing_switch_ends_every_segment_just_past_its_key_image() {
    let params = ControlParams {
        switch_timing: SwitchTiming::KeyCrossing,
        ..ControlParams::default()
    };
    let (along, causes) = switches(params);
    assert_eq!(along.len(), SPACINGS_M.len(), "{along:?}");
    // Two frames at 30 Hz at <= 0.4 m/s: the second measurement at f2 >= 0 comes at most
    // 2.7 cm past the key image (measured 1.7-2.3 cm, the last key image too); never before it,
    // and it does not add up from one segment to the next.
    for (i, a) in along.iter().enumerate() {
        assert!((0.0..0.03).contains(a), "switch {}: {a:.4} m", i + 1);
    }
    let (to_next, last) = causes.split_at(causes.len() - 1);
    let crossings = to_next.iter().all(|c| *c == Some(SwitchCause::KeyCrossing));
    assert!(crossings, "{causes:?}");
    assert_eq!(last, [Some(SwitchCause::RouteEnd)]);
}

#[test]
fn the_paper_rule_ends_the_long_segments_short_of_their_key_image() {
    let (along, causes) = switches(ControlParams::default());
    assert_eq!(along.len(), SPACINGS_M.len(), "{along:?}");
    // 1.1 tau at 0.4 m/s covers at most 1.54 m from the switch (less on the first segment, from
    // standstill): a 1.6 m segment times out short of its key image, the next one starts there,
    // and the lag grows: measured -0.25 m at the first switch to -0.49 m at the route's end
    // (bounds: every switch at least 0.2 m short, the last 0.15 m shorter than the first).
    assert!(along.iter().all(|a| *a < -0.2), "{along:?}");
    assert!(along[along.len() - 1] < along[0] - 0.15, "{along:?}");
    assert!(causes.contains(&Some(SwitchCause::Timeout)), "{causes:?}");
}
