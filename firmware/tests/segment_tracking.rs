//! One segment closed around the exact TT model (method.md §3.2) and a unicycle (method.md §1): RT tracks
//! the reference (13) and brings m to 0 by t = tau.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{Pose, RouteSim};
use vpf_protocol::ControlParams;

#[test]
fn rt_tracks_reference_and_zeroes_m_by_tau() {
    let params = ControlParams::default(); // TT, RT, d_min 1.4 m, 100 Hz
    let spacing_m = 1.5;
    // Previous key at (0, -D), target at the origin; start beside the previous key so m(0) = 0.1:
    // m = t_x2 / (-t_y1) = x / D for a robot at (x, -D, 0).
    let keys = vec![Pose::new(0.0, -spacing_m, 0.0), Pose::new(0.0, 0.0, 0.0)];
    let start = Pose::new(0.1 * spacing_m, -spacing_m, 0.0);
    let mut sim = RouteSim::new(params, keys, start);
    let first = sim.measure(1);
    assert!((first.m - 0.1).abs() < 1e-6, "m(0) = {}", first.m);
    sim.seq = 0;

    let mut worst_zeta: f64 = 0.0;
    let mut m_at_tau = None;
    let mut tau_s = 0.0;
    while m_at_tau.is_none() && sim.now_us < 10_000_000 {
        let s = sim.step();
        tau_s = s.tau_s;
        if f64::from(s.t_segment_s) >= f64::from(s.tau_s) {
            m_at_tau = Some(s.m_true);
        } else {
            worst_zeta = worst_zeta.max((s.m_true - f64::from(s.m_d)).abs());
        }
    }
    let m_at_tau = m_at_tau.expect("segment reached tau");
    eprintln!(
        "tau {tau_s:.3} s, |m(tau)| = {:.5}, max |m - m_d| = {worst_zeta:.5}",
        m_at_tau.abs()
    );
    assert!(m_at_tau.abs() < 0.01, "|m(tau)| = {m_at_tau}");
    // The reference is followed closely all along (k = 12.5 / tau, camera at 30 Hz).
    assert!(worst_zeta < 0.01, "max |zeta| = {worst_zeta}");
    // After tau omega_t = 0 (feedforward only, here 0 on a straight segment): m stays at its
    // value, i.e. the robot keeps heading at the target until the segment ends.
    sim.run(20.0);
    let m_end = sim.log.last().map(|s| s.m_true).expect("ran");
    eprintln!("|m| at the end of the segment {:.5}", m_end.abs());
    assert!(
        (m_end - m_at_tau).abs() < 1e-3,
        "m drifted from {m_at_tau} to {m_end}"
    );
}
