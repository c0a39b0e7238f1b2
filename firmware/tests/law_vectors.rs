//! The formulas (13), (16), (17), (18) against `tests/data/vectors/control.json`, computed in f32.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use vpf_firmware::law::{reference, SegmentPlan};
use vpf_protocol::{ControlParams, Segment};

const TOL: f64 = 1e-5;

fn vectors() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/vectors/control.json"
    );
    let text = std::fs::read_to_string(path).expect("tests/data/vectors/control.json is readable");
    serde_json::from_str(&text).expect("control.json is JSON")
}

fn num(v: &Value, key: &str) -> f64 {
    v.get(key)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("number {key} in {v}"))
}

fn close(what: &str, got: f32, want: f64) {
    assert!(
        (f64::from(got) - want).abs() <= TOL,
        "{what}: got {got}, want {want}"
    );
}

#[test]
fn segment_plan_and_reference_match_vectors() {
    let doc = vectors();
    let p = &doc["params"];
    let params = ControlParams {
        v_min_mps: num(p, "v_min") as f32,
        v_max_mps: num(p, "v_max") as f32,
        d_min_m: num(p, "d_min") as f32,
        sigma: num(p, "sigma") as f32,
        k_m: num(p, "k_m") as f32,
        k_times_tau: num(p, "gain_k_times_tau") as f32,
        ..ControlParams::default()
    };
    let segments = doc["segments"].as_array().expect("segments array");
    assert!(segments.len() >= 5, "too few vector segments");
    let mut samples = 0;
    for s in segments {
        let m_ki = num(s, "m_ki") as f32;
        let plan = SegmentPlan::new(
            &params,
            &Segment {
                index: 1,
                m_ki,
                taught_distance_m: 0.0,
                rotation_rad: 0.0,
                last: false,
            },
        );
        close(&format!("v(m_ki={m_ki})"), plan.v_mps, num(s, "v"));
        close(&format!("tau(m_ki={m_ki})"), plan.tau_s, num(s, "tau"));
        close(&format!("k(m_ki={m_ki})"), plan.k, num(s, "k"));
        close(
            &format!("omega_bar(m_ki={m_ki})"),
            plan.omega_bar_radps,
            num(s, "omega_bar"),
        );
        for r in s["reference"].as_array().expect("reference array") {
            let t = num(r, "t") as f32;
            let got = reference(num(r, "m0") as f32, t, plan.tau_s);
            close(&format!("m_d(t={t})"), got.m_d, num(r, "m_d"));
            close(&format!("m_d'(t={t})"), got.m_d_dot, num(r, "m_d_dot"));
            samples += 1;
        }
    }
    assert!(samples >= 20, "only {samples} reference samples");
}
