//! A 10-segment route on a gentle arc closed around the exact TT model: every key is reached,
//! switches happen only after tau, and omega is continuous at the switches (method.md §4) in RT and,
//! with `feedforward_blend`, in FF+RT; the paper's FF+RT steps there by its feedforward (17).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{arc_keys, m_ki, RouteSim, Sample};
use vpf_protocol::{ControlMode, ControlParams, ControllerState};

/// Key spacings (>= d_min = 1.4 m, like the paper's 1.42-1.6 m).
const SPACINGS_M: [f64; 10] = [1.45, 1.52, 1.47, 1.58, 1.43, 1.55, 1.5, 1.6, 1.44, 1.49];
const RADIUS_M: f64 = 12.0;
/// The default fade-out of omega_t over the last 20 % of tau.
const FADE: f32 = 0.2;
/// Noise on m, about what 1 px gives on the paper's camera with the planar TT estimator (method.md §3.2).
const M_NOISE: f64 = 0.005;

/// Largest omega steps |omega(n) - omega(n-1)| while running, of the wheel commands and (`_law`)
/// of the law before the drive limits: on the tick of a switch and the one after (the new
/// segment's first tick), elsewhere, and on the tick where t crosses tau.
#[derive(Default)]
struct Steps {
    at_switch: f32,
    inside: f32,
    at_switch_law: f32,
    inside_law: f32,
    at_tau_law: f32,
    switches: usize,
}

fn omega_steps(log: &[Sample]) -> Steps {
    let mut steps = Steps::default();
    for n in 1..log.len() {
        let (a, b) = (&log[n - 1], &log[n]);
        if a.state != ControllerState::Running || b.state != ControllerState::Running {
            continue;
        }
        let step = (b.cmd.omega_radps - a.cmd.omega_radps).abs();
        let step_law = (b.omega_law - a.omega_law).abs();
        if b.cmd.switched {
            steps.switches += 1;
        }
        if b.cmd.switched || a.cmd.switched {
            steps.at_switch = steps.at_switch.max(step);
            steps.at_switch_law = steps.at_switch_law.max(step_law);
        } else {
            steps.inside = steps.inside.max(step);
            steps.inside_law = steps.inside_law.max(step_law);
            if a.t_segment_s < a.tau_s && b.t_segment_s >= b.tau_s {
                steps.at_tau_law = steps.at_tau_law.max(step_law);
            }
        }
    }
    steps
}

fn ff_rt_params(feedforward_blend: bool) -> ControlParams {
    let d_min_m = ControlParams::default().d_min_m;
    ControlParams {
        mode: ControlMode::FfRt,
        // k_m ~ -2 d_min / s (method.md §3.3) and the strong RT weight of the paper's 6.3.
        k_m: -2.0 * d_min_m / 1.5,
        k_t: 0.1,
        feedforward_blend,
        ..ControlParams::default()
    }
}

fn run_route(mode: ControlMode, m_noise: f64, rt_fade_fraction: f32) -> RouteSim {
    let base = match mode {
        ControlMode::Rt => ControlParams::default(),
        ControlMode::FfRt => ff_rt_params(true),
    };
    run_route_with(
        ControlParams {
            rt_fade_fraction,
            ..base
        },
        m_noise,
    )
}

fn run_route_with(params: ControlParams, m_noise: f64) -> RouteSim {
    let keys = arc_keys(RADIUS_M, &SPACINGS_M);
    let start = keys[0];
    let mut sim = RouteSim::new(params, keys, start);
    sim.m_noise = m_noise;
    sim.run(80.0);
    sim
}

fn check_route(sim: &RouteSim, label: &str) -> Steps {
    let last = sim.log.last().expect("ran");
    assert_eq!(
        sim.controller.state(),
        ControllerState::Finished,
        "{label}: route not finished at {} s",
        last.t_s
    );
    let steps = omega_steps(&sim.log);
    // Each switch is reported once and never before tau.
    let switch_ticks: Vec<&Sample> = sim.log.iter().filter(|s| s.cmd.switched).collect();
    assert_eq!(switch_ticks.len(), SPACINGS_M.len(), "{label}: switches");
    // Closest approach to every key along the route.
    let mut worst_m: f64 = 0.0;
    for (i, key) in sim.keys.iter().enumerate().skip(1) {
        let closest = sim
            .log
            .iter()
            .map(|s| s.pose.distance(key))
            .fold(f64::INFINITY, f64::min);
        worst_m = worst_m.max(closest);
        assert!(closest < 0.25, "{label}: key {i} missed by {closest} m");
    }
    eprintln!(
        "{label}: {} switches between segments (then the route end); largest omega step at switches {:.5} rad/s (law {:.5}), inside \
         segments {:.5} rad/s (law {:.5}), at tau (law) {:.5}; worst closest approach to a key \
         {:.3} m; finished at {:.1} s",
        steps.switches,
        steps.at_switch,
        steps.at_switch_law,
        steps.inside,
        steps.inside_law,
        steps.at_tau_law,
        worst_m,
        last.t_s
    );
    steps
}

#[test]
fn switches_only_after_tau_in_order() {
    let sim = run_route(ControlMode::Rt, 0.0, FADE);
    let mut previous_target = 1;
    for pair in sim.log.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if b.cmd.switched {
            // The tick before the switch was in the same segment, past tau.
            assert!(
                a.t_segment_s > a.tau_s,
                "switch at t = {} <= tau = {}",
                a.t_segment_s,
                a.tau_s
            );
            assert!(a.t_segment_s <= 1.1 * a.tau_s + 0.011, "late switch");
            if b.state == ControllerState::Running {
                assert_eq!(b.target, previous_target + 1);
                previous_target = b.target;
            }
        } else if b.state == ControllerState::Running {
            assert_eq!(b.target, a.target, "target changed without a switch");
        }
    }
    assert_eq!(previous_target, 10);
}

/// The route finishes, every key is passed closely, and the largest omega step across a switch
/// is no larger than the largest one inside the segments.
fn assert_continuous_at_switches(mode: ControlMode, m_noise: f64, label: &str) {
    let sim = run_route(mode, m_noise, FADE);
    let steps = check_route(&sim, label);
    assert!(
        steps.at_switch <= steps.inside,
        "{label}: step at switch {} > inside {}",
        steps.at_switch,
        steps.inside
    );
}

#[test]
fn omega_continuous_at_switches_rt() {
    assert_continuous_at_switches(ControlMode::Rt, 0.0, "RT");
}

#[test]
fn omega_continuous_at_switches_ff_rt_with_feedforward_blend() {
    assert_continuous_at_switches(ControlMode::FfRt, 0.0, "FF+RT blended");
}

#[test]
fn paper_ff_rt_steps_at_switches_by_its_feedforward() {
    // Without the blend omega_bar (17) follows each segment's m_ki: at a switch the law's omega
    // steps by about k_m v (m_k(i+1) - m_ki) / d_min, more than anything inside a segment.
    let params = ff_rt_params(false);
    let sim = run_route_with(params, 0.0);
    let steps = check_route(&sim, "FF+RT paper");
    let largest_m_ki_step = (1..sim.keys.len() - 1)
        .map(|i| {
            let a = m_ki(&sim.keys[i - 1], &sim.keys[i]);
            let b = m_ki(&sim.keys[i], &sim.keys[i + 1]);
            (b - a).abs() as f32
        })
        .fold(0.0, f32::max);
    let bound = params.k_m.abs() * params.v_max_mps * largest_m_ki_step / params.d_min_m;
    eprintln!("paper FF+RT: (17) steps by at most {bound:.5} rad/s at a switch");
    assert!(
        steps.at_switch_law > steps.inside_law,
        "no step at switches"
    );
    assert!(
        steps.at_switch_law <= bound + steps.inside_law,
        "step {} > (17) bound {bound}",
        steps.at_switch_law
    );
}

#[test]
fn omega_continuous_at_switches_with_noise() {
    assert_continuous_at_switches(ControlMode::Rt, M_NOISE, "RT noisy");
}

#[test]
fn fade_out_removes_the_jump_at_tau_under_noise() {
    let faded = omega_steps(&run_route(ControlMode::Rt, M_NOISE, FADE).log);
    let cut = omega_steps(&run_route(ControlMode::Rt, M_NOISE, 0.0).log);
    eprintln!(
        "omega_law step at tau with noise: faded {:.5} rad/s, hard cut {:.5} rad/s",
        faded.at_tau_law, cut.at_tau_law
    );
    assert!(
        faded.at_tau_law < 0.2 * cut.at_tau_law,
        "fade does not remove the jump"
    );
    assert!(faded.at_tau_law < 0.005, "jump at tau {}", faded.at_tau_law);
}
