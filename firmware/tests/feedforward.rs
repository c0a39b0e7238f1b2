//! The feedforward omega_bar of FF+RT. The paper's (17): omega_bar = k_m v(t) m_ki / d_min on
//! every tick at the smoothed v, a step at each switch; with `feedforward_blend` no step. The
//! taught forms: distance-indexed, blended across the keys whatever `feedforward_blend` says.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::bench::{segment, Bench, TICK_US};
use vpf_firmware::law;
use vpf_protocol::{ControlMode, ControlParams, ControllerState, Feedforward, Segment};

/// One tick while running.
struct Tick {
    /// The segment switched on this tick.
    switched: bool,
    t_segment_s: f32,
    /// omega_bar the controller used [rad/s].
    omega_bar: f32,
    /// (17) at the tick's v with the current segment's m_ki [rad/s].
    paper: f32,
}

/// FF+RT with k_t = 0.5, the given feedforward form and blend, the rest default.
fn ff_rt(feedforward: Feedforward, feedforward_blend: bool) -> ControlParams {
    ControlParams {
        mode: ControlMode::FfRt,
        k_t: 0.5,
        feedforward,
        feedforward_blend,
        ..ControlParams::default()
    }
}

fn run(feedforward_blend: bool) -> (ControlParams, Vec<Tick>) {
    let params = ff_rt(Feedforward::PaperKm, feedforward_blend);
    let route = [
        segment(1, 0.0, false),
        segment(2, -0.1, false),
        segment(3, 0.05, false),
        segment(4, 0.0, true),
    ];
    let mut b = Bench::new(params, &route);
    let mut ticks = Vec::new();
    while b.c.state() == ControllerState::Running && b.t_s() < 60.0 {
        let cmd = b.tick_with(&mut |_| Some((0.0, 100.0)));
        if b.c.state() != ControllerState::Running {
            break;
        }
        let s = *b.c.status();
        let m_ki = b.c.segment_plan().unwrap().m_ki;
        ticks.push(Tick {
            switched: cmd.switched,
            t_segment_s: s.t_segment_s,
            omega_bar: s.omega_bar_radps,
            paper: law::omega_bar_radps(params.k_m, s.v_law_mps, m_ki, params.d_min_m),
        });
    }
    (params, ticks)
}

/// Largest |omega_bar| steps from one tick to the next.
#[derive(Default)]
struct Steps {
    /// On the ticks of a switch [rad/s].
    at_switch: f32,
    /// On the other ticks [rad/s].
    inside: f32,
    switches: usize,
}

fn steps(ticks: &[Tick]) -> Steps {
    let mut steps = Steps::default();
    for pair in ticks.windows(2) {
        let step = (pair[1].omega_bar - pair[0].omega_bar).abs();
        if pair[1].switched {
            steps.at_switch = steps.at_switch.max(step);
            steps.switches += 1;
        } else {
            steps.inside = steps.inside.max(step);
        }
    }
    steps
}

#[test]
fn paper_omega_bar_is_17_at_the_smoothed_v_and_steps_at_switches() {
    let (params, ticks) = run(false);
    assert!(ticks.len() > 1000);
    for t in &ticks {
        assert!(
            (t.omega_bar - t.paper).abs() <= 1e-6 * t.paper.abs().max(1e-3),
            "omega_bar {} vs (17) {} at t = {}",
            t.omega_bar,
            t.paper,
            t.t_segment_s
        );
    }
    let Steps {
        at_switch,
        inside,
        switches,
    } = steps(&ticks);
    assert_eq!(switches, 3);
    // Switch 1 -> 2: m_ki 0 -> -0.1 at v about v_max: k_m v 0.1 / d_min, about 0.05 rad/s.
    let step_1_2 = params.k_m * params.v_max_mps * -0.1 / params.d_min_m;
    eprintln!("paper (17): step at switches {at_switch:.5} rad/s, inside {inside:.5} rad/s");
    assert!(at_switch > 0.7 * step_1_2, "{at_switch}");
    // Inside a segment only v's sigmoid moves omega_bar: at most 1.5 dv / T per second.
    let dt = TICK_US as f32 * 1e-6;
    let dv = params.v_max_mps - params.v_min_mps;
    let largest_m = 0.1 * params.k_m.abs() / params.d_min_m;
    assert!(inside <= largest_m * 1.5 * dv / params.v_transition_s * dt + 1e-6);
    assert!(at_switch > 20.0 * inside);
}

#[test]
fn blended_omega_bar_has_no_step_and_is_17_after_the_blend() {
    let (params, ticks) = run(true);
    let Steps {
        at_switch,
        inside,
        switches,
    } = steps(&ticks);
    assert_eq!(switches, 3);
    eprintln!("blended (17): step at switches {at_switch:.5} rad/s, inside {inside:.5} rad/s");
    // A smoothstep of the m_ki step over v_transition_s: at most 1.5 times its mean slope.
    let dt = TICK_US as f32 * 1e-6;
    let step_2_3 = params.k_m.abs() * params.v_max_mps * 0.15 / params.d_min_m;
    let bound = 1.5 * step_2_3 / params.v_transition_s * dt + 1e-4;
    assert!(at_switch <= bound, "step at switch {at_switch} > {bound}");
    assert!(inside <= bound, "step inside {inside} > {bound}");
    // Once the blend is over, omega_bar is (17) of the segment again.
    let mut checked = 0;
    for t in ticks
        .iter()
        .filter(|t| t.t_segment_s > params.v_transition_s)
    {
        assert!(
            (t.omega_bar - t.paper).abs() <= 1e-6 * t.paper.abs().max(1e-3),
            "{} vs {}",
            t.omega_bar,
            t.paper
        );
        checked += 1;
    }
    assert!(checked > 500);
}

#[test]
fn rt_mode_has_no_feedforward() {
    let params = ControlParams {
        mode: ControlMode::Rt,
        ..ControlParams::default()
    };
    let mut b = Bench::new(params, &[segment(1, -0.2, false), segment(2, 0.0, true)]);
    for _ in 0..300 {
        b.tick_with(&mut |_| None);
        assert_eq!(b.c.status().omega_bar_radps, 0.0);
    }
    // No measurement at all: omega_t = 0, so RT does not turn.
    assert_eq!(b.c.status().omega_law_radps, 0.0);
}

#[test]
fn taught_forms_blend_by_distance_whatever_feedforward_blend_says() {
    let taught = |index: u16, rotation_rad: f32, last: bool| Segment {
        taught_distance_m: 1.5,
        rotation_rad,
        ..segment(index, -0.05, last)
    };
    let route = [
        taught(1, 0.0, false),
        taught(2, 0.3, false),
        taught(3, -0.2, true),
    ];
    let omega_bar = |feedforward_blend: bool| {
        let params = ff_rt(Feedforward::KeyRotation, feedforward_blend);
        let mut b = Bench::new(params, &route);
        let mut log = Vec::new();
        while b.c.state() == ControllerState::Running && b.t_s() < 30.0 {
            b.tick_with(&mut |_| Some((0.0, 100.0)));
            if b.c.state() == ControllerState::Running {
                log.push(b.c.status().omega_bar_radps);
            }
        }
        log
    };
    let plain = omega_bar(false);
    assert_eq!(plain, omega_bar(true));
    // Curvatures 0, 0.2 and -0.133 1/m, blended by a smoothstep over v_transition_s v_max of
    // distance: per tick at most 1.5 dc / blend_m of the distance driven, times v.
    let largest_step = plain
        .windows(2)
        .map(|pair| (pair[1] - pair[0]).abs())
        .fold(0.0, f32::max);
    let peak = plain.iter().fold(0.0f32, |peak, w| peak.max(w.abs()));
    eprintln!("taught KeyRotation: peak omega_bar {peak:.4}, largest step {largest_step:.5}");
    assert!(peak > 0.05, "{peak}");
    let p = ControlParams::default();
    let (blend_m, per_tick_m) = (
        p.v_transition_s * p.v_max_mps,
        p.v_max_mps * TICK_US as f32 * 1e-6,
    );
    let bound = 1.5 * (0.3 + 0.2) / 1.5 / blend_m * per_tick_m * p.v_max_mps;
    assert!(largest_step <= 1.01 * bound, "{largest_step} > {bound}");
}
