//! Tests of the run summary: means, maxima, switch steps, completion, the documented keys.

use super::*;
use crate::sim::pose::Pose;

fn rec(t: f64, err: f64, omega: f64, target: u16) -> TickRecord {
    TickRecord {
        t_s: t,
        pose: Pose::default(),
        s_m: 0.0,
        position_error_m: err,
        lateral_error_m: err,
        angular_error_rad: -err,
        image_error_px: 2.0,
        v_mps: 0.3,
        omega_radps: omega,
        v_law_mps: 0.3,
        omega_law_radps: 2.0 * omega,
        omega_t_radps: 0.0,
        m: f64::NAN,
        m_d: 0.0,
        target_index: target,
        measurement_timeout: false,
        measurement_lost: false,
    }
}

fn info(switch_ticks: Vec<usize>) -> RunSummaryInput {
    RunSummaryInput {
        scenario: "t".into(),
        measurement: "tt".into(),
        controller: "rt".into(),
        seed: 1,
        pixel_noise_px: 1.0,
        finished: true,
        key_closest_m: vec![0.0, 0.1, 0.2],
        final_distance_to_last_key_m: 0.05,
        reach_radius_m: 0.3,
        switch_distances_m: vec![0.1, 0.2],
        switch_ticks,
        switches: Vec::new(),
        distance_m: 1.0,
        frames: FrameAccounting {
            frames: 10,
            invalid_at_host: 1,
            used: 9,
            valid_sent: 9,
            ..FrameAccounting::default()
        },
        link: LinkAccounting::default(),
        session: SessionAccounting::default(),
        tick_period_s: 0.01,
        switch_window_s: 0.02,
        settled_from_key: 2,
        link_outages: Vec::new(),
        firmware_faults: Vec::new(),
        faults_received_by_host: Vec::new(),
        estimator: Default::default(),
    }
}

#[test]
fn the_rt_start_step_is_the_step_where_the_new_segment_starts_steering() {
    // Switch at tick 3; omega_t is 0 on ticks 3-4 and starts at tick 5 with a law step of
    // 0.4; a later noise step of 0.7 at tick 6 is in the switch window but not the RT start.
    let mut r: Vec<TickRecord> = (0..10).map(|k| rec(k as f64 * 0.01, 0.0, 0.0, 1)).collect();
    let law = [0.1, 0.1, 0.1, 0.0, 0.0, 0.4, -0.3, -0.3, -0.3, -0.3];
    for (k, rec) in r.iter_mut().enumerate() {
        rec.omega_law_radps = law[k];
        rec.omega_t_radps = if (3..5).contains(&k) { 0.0 } else { law[k] };
    }
    let mut i = info(vec![3]);
    i.switch_window_s = 0.05;
    let m = summarise(&r, &i);
    assert!(
        (m.max_law_omega_step_at_rt_start_radps - 0.4).abs() < 1e-12,
        "{m:?}"
    );
    assert!(
        (m.max_law_omega_step_at_switch_radps - 0.7).abs() < 1e-12,
        "{m:?}"
    );
    // A feedforward step of 0.5 into the switch tick counts too.
    r[3].omega_law_radps = 0.6;
    r[4].omega_law_radps = 0.6;
    let m = summarise(&r, &i);
    let at_start = m.max_law_omega_step_at_rt_start_radps;
    assert!((at_start - 0.5).abs() < 1e-12, "{m:?}");
    // An RT term that never starts within the window: the window's largest step counts.
    for rec in r.iter_mut() {
        rec.omega_t_radps = 0.0;
    }
    let m = summarise(&r, &i);
    let at_start = m.max_law_omega_step_at_rt_start_radps;
    assert!((at_start - 0.7).abs() < 1e-12, "{m:?}");
}

#[test]
fn summary_means_maxima_and_switch_steps() {
    // omega: 0, 0, 0.5 (step 0.5 at tick 2), 0.5, ..., 0.6 at tick 8 (step 0.1); the law's
    // omega is twice that.
    let mut r: Vec<TickRecord> = (0..10)
        .map(|k| {
            let omega = if k >= 8 {
                0.6
            } else if k >= 2 {
                0.5
            } else {
                0.0
            };
            rec(
                k as f64 * 0.01,
                k as f64 * 0.01,
                omega,
                if k >= 5 { 2 } else { 1 },
            )
        })
        .collect();
    r[3].image_error_px = f64::NAN; // not counted
    let m = summarise(&r, &info(vec![8]));
    assert!((m.mean_position_error_m - 0.045).abs() < 1e-12);
    assert!((m.max_position_error_m - 0.09).abs() < 1e-12);
    assert!((m.max_angular_error_rad - 0.09).abs() < 1e-12);
    assert!((m.max_wheel_omega_step_radps - 0.5).abs() < 1e-12);
    assert!((m.max_law_omega_step_radps - 1.0).abs() < 1e-12);
    // Only the step at tick 8 is within 2 ticks of the switch.
    assert!((m.max_wheel_omega_step_at_switch_radps - 0.1).abs() < 1e-12);
    assert!((m.max_law_omega_step_at_switch_radps - 0.2).abs() < 1e-12);
    // Steps 1.0 and 0.2 among 9: rms = sqrt(1.04 / 9).
    assert!((m.rms_law_omega_step_radps - (1.04f64 / 9.0).sqrt()).abs() < 1e-12);
    // Settled: targets >= 2, ticks 5..9.
    assert!((m.settled_mean_position_error_m - 0.07).abs() < 1e-12);
    assert!((m.duration_s - 0.1).abs() < 1e-12);
    assert!(m.completed);
    assert_eq!((m.key_images_total, m.key_images_reached), (3, 3));
    assert_eq!(m.ticks, 10);
    assert!((m.max_switch_distance_m - 0.2).abs() < 1e-12);
    assert_eq!((m.frames, m.frames_used, m.frames_dropped), (10, 9, 1));
    assert_eq!(m.frames_invalid, 1);
    // A switch at tick 2 sees the large step.
    let m2 = summarise(&r, &info(vec![2]));
    assert!((m2.max_wheel_omega_step_at_switch_radps - 0.5).abs() < 1e-12);
}

#[test]
fn a_run_is_completed_only_by_the_reach_rule() {
    let r = vec![rec(0.0, 0.0, 0.0, 1)];
    let mut i = info(vec![]);
    assert!(summarise(&r, &i).completed);
    i.finished = false;
    assert!(!summarise(&r, &i).completed);
    // Finished, but key 2 (>= settled_from_key) passed 0.5 m away.
    i.finished = true;
    i.key_closest_m = vec![0.0, 0.1, 0.5];
    let m = summarise(&r, &i);
    assert!(!m.completed && m.controller_finished);
    assert_eq!((m.key_images_reached, m.key_images_missed), (2, 1));
    assert_eq!(m.missed_key_images, vec![2]);
    // Key 1 (before settled_from_key) missed: still completed.
    i.key_closest_m = vec![0.0, 0.9, 0.1];
    assert!(summarise(&r, &i).completed);
    // Stopped 0.4 m from the last key image.
    i.final_distance_to_last_key_m = 0.4;
    assert!(!summarise(&r, &i).completed);
}

#[test]
fn metrics_json_has_every_documented_key() {
    let mut i = info(vec![]);
    let mut tracker = crate::sim::link_faults::OutageTracker::new(&[crate::link::Outage {
        start_s: 1.0,
        duration_s: 1.0,
        direction: crate::link::OutageDirection::Both,
    }]);
    tracker.mcu_received(900_000, 1, 1);
    i.link_outages = tracker.reports();
    i.firmware_faults = vec![FaultEvent {
        code: vpf_protocol::FaultCode::LinkTimeout,
        t_s: 1.2,
    }];
    i.faults_received_by_host = i.firmware_faults.clone();
    let m = summarise(&[rec(0.0, 0.0, 0.0, 1)], &i);
    let v: serde_json::Value = serde_json::from_str(&to_json(&m).unwrap()).unwrap();
    let doc = include_str!("../../../docs/scenarios.md");
    let obj = v.as_object().unwrap();
    for (key, value) in obj {
        assert!(doc.contains(&format!("`{key}`")), "{key} is not documented");
        // Nested objects, and the objects of a list (an outage, a fault), name their keys too.
        let inner = value
            .as_object()
            .or_else(|| value.as_array().and_then(|a| a.first()?.as_object()));
        for k in inner.into_iter().flat_map(|o| o.keys()) {
            assert!(
                doc.contains(&format!("`{k}`")),
                "{key}.{k} is not documented"
            );
        }
    }
    for key in [
        "completed",
        "key_images_reached",
        "missed_key_images",
        "final_distance_to_last_key_m",
        "max_law_omega_step_radps",
        "max_law_omega_step_at_switch_radps",
        "max_law_omega_step_at_rt_start_radps",
        "rms_law_omega_step_radps",
        "max_wheel_omega_step_radps",
        "max_wheel_omega_step_at_switch_radps",
        "frames_dropped",
        "frames_lost_on_link",
        "link",
        "link_outages",
        "stop_time_after_link_loss_s",
        "firmware_faults",
        "faults_received_by_host",
    ] {
        assert!(obj.contains_key(key), "missing {key}");
    }
    let dir = &v["link"]["host_to_mcu"];
    for key in [
        "bytes_sent",
        "bytes_bit_flipped",
        "frames_rejected_crc",
        "frames_lost",
        "frames_consistent",
        "bytes_dropped_outage",
        "bytes_dropped_in_burst",
        "bursts",
    ] {
        assert!(dir.get(key).is_some(), "missing link.host_to_mcu.{key}");
    }
}
