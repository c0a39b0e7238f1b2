//! Tests of the scenario files: each kind of error names the file and the field.

use super::*;
use crate::sim::teach::{Memory, OdometryReading};
use crate::sim::world::World;
use crate::sim::Pose;
use vpf_protocol::{ControlMode, MeasurementKind, Segment};

const BASE: &str = r#"
name = "t"
[camera]
preset = "paper-6.2-paracatadioptric"
[keys]
count = 36
min_spacing_m = 1.42
max_spacing_m = 1.6
[controller]
mode = "ff+rt"
measurement = "tt"
k_t = 0.003
"#;

/// `BASE` with `line` (`key = value`) set in `[section]`.
fn base_with(section: &str, line: &str) -> String {
    let mut doc: toml::Table = toml::from_str(BASE).unwrap();
    let entry: toml::Table = toml::from_str(line).unwrap();
    let table = doc
        .entry(section)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = table {
        t.extend(entry);
    }
    toml::to_string(&doc).unwrap()
}

/// The error of `BASE` with `line` set in `[section]`, read as `x.toml`.
fn error_with(section: &str, line: &str) -> String {
    let text = base_with(section, line);
    match Scenario::from_toml(&text, "x.toml") {
        Ok(s) => World::build(&s, std::path::Path::new("."))
            .map(|_| ())
            .map_err(|e| e.to_string())
            .expect_err("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn field_errors_name_the_file_and_the_field() {
    let cases = [
        (
            "keys",
            "min_spacing_m = -1",
            "x.toml: keys.min_spacing_m = -1 must be > 0",
        ),
        ("keys", "count = 1", "x.toml: keys.count = 1 must be >= 2"),
        (
            "noise",
            "pixel_sigma_px = -0.5",
            "x.toml: noise.pixel_sigma_px = -0.5 must be >= 0",
        ),
        (
            "rates",
            "camera_hz = 0",
            "x.toml: rates.camera_hz = 0 must be > 0",
        ),
        (
            "rates",
            "controller_hz = 5",
            "x.toml: rates.controller_hz = 5 must be in 20..=1000",
        ),
        ("link", "baud = 0", "x.toml: link.baud = 0 must be >= 1"),
        (
            "link",
            "drop_probability = 1.5",
            "x.toml: link.drop_probability = 1.5 must be in [0, 1]",
        ),
        (
            "plant",
            "track_width_m = 0",
            "x.toml: plant.track_width_m = 0 must be > 0",
        ),
        (
            "motor",
            "time_constant_s = -1",
            "x.toml: motor.time_constant_s = -1 must be >= 0",
        ),
        (
            "teach",
            "odometry_noise_fraction = -0.1",
            "x.toml: teach.odometry_noise_fraction = -0.1 must be >= 0",
        ),
        (
            "metrics",
            "reach_radius_m = 0",
            "x.toml: metrics.reach_radius_m = 0 must be > 0",
        ),
        (
            "start",
            "s_m = 100",
            "x.toml: start.s_m = 100 must be in [0, 54.000]",
        ),
        (
            "camera",
            "height_m = nan",
            "x.toml: camera.height_m = NaN must be finite",
        ),
        ("path", "step_m = 0", "x.toml: path.step_m = 0 must be > 0"),
        (
            "scene",
            "preset = \"moon\"",
            "x.toml: scene.preset = \"moon\" is unknown",
        ),
    ];
    for (section, line, expected) in cases {
        let e = error_with(section, line);
        assert!(e.starts_with(expected), "{section} {line}: {e}");
    }
}

#[test]
fn a_bad_controller_value_is_refused_at_load_naming_the_field() {
    let cases = [
        (
            "k_m = 0.5",
            "x.toml: controller.k_m = 0.5 must be < 0 in FF+RT",
        ),
        ("k_t = 0", "x.toml: controller.k_t = 0 must be > 0"),
        ("sigma = -1", "x.toml: controller.sigma = -1 must be > 0"),
        (
            "v_max_mps = 0.1",
            "x.toml: controller.v_min_mps = 0.2 must be <= v_max_mps = 0.1",
        ),
        (
            "reference_fraction = 1.5",
            "x.toml: controller.reference_fraction = 1.5 must be <= 1",
        ),
        (
            "measurement_filter_s = -1",
            "x.toml: controller.measurement_filter_s = -1 must be >= 0",
        ),
        (
            "rt_fade_in_fraction = 0.9",
            "x.toml: controller.rt_fade_in_fraction: rt_fade_fraction + rt_fade_in_fraction = 0.2 + 0.9 must be <= 1",
        ),
        (
            "switch_timeout_factor = 0.5",
            "x.toml: controller.switch_timeout_factor = 0.5 must be >= 1",
        ),
        (
            "k_times_tau = inf",
            "x.toml: controller.k_times_tau = inf must be a finite number",
        ),
        (
            "link_timeout_ms = 0",
            "x.toml: controller.link_timeout_ms = 0 must be > 0",
        ),
    ];
    for (line, expected) in cases {
        let e = Scenario::from_toml(&base_with("controller", line), "x.toml").unwrap_err();
        assert!(matches!(e, SimError::Field { .. }), "{e:?}");
        assert!(e.to_string().starts_with(expected), "{line}: {e}");
    }
}

#[test]
fn parse_errors_name_the_file_and_the_key() {
    let bad = BASE.replace("[keys]", "[keys]\nbogus = 1");
    let e = Scenario::from_toml(&bad, "x.toml").unwrap_err();
    assert!(matches!(e, SimError::Parse { .. }), "{e:?}");
    let e = e.to_string();
    assert!(e.starts_with("x.toml: ") && e.contains("bogus"), "{e}");
    let bad = BASE.replace("mode = \"ff+rt\"", "mode = \"pid\"");
    let e = Scenario::from_toml(&bad, "x.toml").unwrap_err().to_string();
    assert!(e.starts_with("x.toml: ") && e.contains("pid"), "{e}");
}

#[test]
fn unknown_names_and_unreadable_files_are_told_apart() {
    let e = Scenario::load("/no/such/file.toml").unwrap_err();
    assert!(matches!(e, SimError::UnknownScenario { .. }), "{e:?}");
    let e = e.to_string();
    assert!(
        e.contains("neither a built-in") && e.contains("paper-6.2-rt"),
        "{e}"
    );
    let text = BASE.replace(
        "preset = \"paper-6.2-paracatadioptric\"",
        "preset = \"paper-6.2-paracatadioptric\"\n[scene]\ncsv = \"missing.csv\"",
    );
    let s = Scenario::from_toml(&text, "x.toml").unwrap();
    let e = World::build(&s, std::path::Path::new("/no/such/dir")).unwrap_err();
    assert!(
        matches!(&e, SimError::Io { path, .. } if path.contains("missing.csv")),
        "{e:?}"
    );
}

#[test]
fn csv_errors_name_the_file_and_the_line() {
    let dir = std::env::temp_dir().join(format!("vpf-scenario-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("pts.csv"), "x,y,z\n0,5,1\n1,2\n").unwrap();
    let text = format!("{BASE}\n[scene]\ncsv = \"pts.csv\"\n");
    let s = Scenario::from_toml(&text, "x.toml").unwrap();
    let e = World::build(&s, &dir).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    assert!(matches!(e, SimError::Csv { line: 3, .. }), "{e:?}");
    assert!(e.to_string().contains("pts.csv: line 3"), "{e}");
}

#[test]
fn a_section_with_two_alternatives_is_refused_by_name() {
    let scene = SceneSection {
        preset: Some("paper".into()),
        points: Some(vec![[0.0, 0.0, 3.0]]),
        ..SceneSection::default()
    };
    let err = scene
        .build("x.toml", std::path::Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("x.toml: scene: give only one of `preset`, `points`"),
        "{err}"
    );
    let path = PathSection {
        preset: Some("paper-loop".into()),
        csv: Some("p.csv".into()),
        ..PathSection::default()
    };
    let err = path
        .build("x.toml", std::path::Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("x.toml: path: give only one of"), "{err}");
    let bad = PathSection {
        primitives: Some(vec![]),
        ..PathSection::default()
    };
    let err = bad
        .build("x.toml", std::path::Path::new("."))
        .unwrap_err()
        .to_string();
    assert_eq!(err, "x.toml: path.primitives: no primitives");
}

#[test]
fn custom_camera_scene_and_path() {
    let text = r#"
name = "custom"
[camera]
intrinsics = { alpha_x = 300.0, alpha_y = 300.0, u0 = 320.0, v0 = 240.0, xi = 0.0 }
width_px = 640
height_px = 480
mounting = "forward"
[scene]
points = [[0.0, 5.0, 1.0], [1.0, 6.0, 0.5]]
[path]
start = { x_m = 0.0, y_m = 0.0, phi_rad = 0.0 }
primitives = [{ kind = "straight", length_m = 3.0 }, { kind = "arc", radius_m = 2.0, angle_rad = 0.5 }]
[keys]
count = 3
min_spacing_m = 1.0
max_spacing_m = 1.2
[controller]
mode = "ff+rt"
measurement = "tt"
k_t = 0.2
"#;
    let s = Scenario::from_toml(text, "t").unwrap();
    let w = World::build(&s, std::path::Path::new(".")).unwrap();
    assert_eq!(w.camera.width_px(), 640);
    assert_eq!(w.scene.len(), 2);
    assert!((w.path.length_m() - 4.0).abs() < 1e-9);
    assert_eq!(w.base_params.k_t, 0.2);
    // Both a preset and intrinsics: refused, naming the section.
    let both = text.replace(
        "[camera]",
        "[camera]\npreset = \"paper-6.2-paracatadioptric\"",
    );
    let e = Scenario::from_toml(&both, "t").unwrap_err().to_string();
    assert!(e.starts_with("t: camera: give either `preset`"), "{e}");
    // A camera value is refused naming its field.
    let bad = text.replace("alpha_x = 300.0", "alpha_x = -300.0");
    let e = Scenario::from_toml(&bad, "t").unwrap_err().to_string();
    assert_eq!(e, "t: camera.intrinsics.alpha_x = -300 must be > 0");
    let bad = text.replace("width_px = 640", "width_px = 0");
    let e = Scenario::from_toml(&bad, "t").unwrap_err().to_string();
    assert_eq!(e, "t: camera.width_px = 0 must be > 0");
}

/// A memory with the given taught spacings (only the segments matter to the k_m rule).
fn memory_with_spacings(spacings: &[f32]) -> Memory {
    let segments = spacings
        .iter()
        .enumerate()
        .map(|(i, &s)| Segment {
            index: (i + 1) as u16,
            m_ki: 0.0,
            taught_distance_m: s,
            rotation_rad: 0.0,
            last: i + 1 == spacings.len(),
        })
        .collect();
    Memory {
        keys: Vec::new(),
        segments,
        odometry: vec![
            OdometryReading {
                distance_m: 0.0,
                pose: Pose::default(),
            };
            spacings.len() + 1
        ],
    }
}

#[test]
fn k_m_follows_the_rule_where_the_scenario_gives_none() {
    assert_eq!(paper_k_m(1.4, 1.4), -2.0);
    let s = Scenario::builtin("paper-6.2-ffrtw").unwrap().unwrap();
    assert!(s.controller.k_m_by_rule());
    // Spacings 1.4, 1.5, 1.6 m: mean 1.5 m, k_m = -2 * 1.4 / 1.5.
    let memory = memory_with_spacings(&[1.4, 1.5, 1.6]);
    assert_eq!(
        memory.mean_taught_spacing_m().map(|m| (m * 1e6).round()),
        Some(1.5e6)
    );
    let p = s.control_params(&memory).unwrap();
    assert!((p.k_m - (-2.8 / 1.5)).abs() < 1e-6, "{}", p.k_m);
    assert_eq!((p.mode, p.kind), (ControlMode::FfRt, MeasurementKind::Tt));
    // A k_m in the file, or another feedforward, keeps the file's value.
    let s = Scenario::builtin("vpf-6.2-ffrtw").unwrap().unwrap();
    assert!(!s.controller.k_m_by_rule());
    assert_eq!(s.control_params(&memory).unwrap().k_m, -2.0);
    // RT does not use k_m.
    let s = Scenario::builtin("paper-6.2-rt").unwrap().unwrap();
    assert!(!s.controller.k_m_by_rule());
    // No taught spacing: refused.
    let s = Scenario::builtin("paper-6.3-ffrts").unwrap().unwrap();
    assert!(s.control_params(&memory_with_spacings(&[])).is_err());
}

#[test]
fn metrics_names_are_the_file_names() {
    assert_eq!(ControlMode::FfRt.name(), "ff+rt");
    assert_eq!(ControlMode::Rt.name(), "rt");
    assert_eq!(MeasurementKind::Eg.name(), "eg");
    for (kind, name) in [(MeasurementKind::Tt, "tt"), (MeasurementKind::Eg, "eg")] {
        assert_eq!(
            serde_json::to_value(kind).unwrap(),
            serde_json::Value::String(name.into())
        );
    }
    assert_eq!(
        vpf_protocol::Feedforward::KeyRotationRamp.name(),
        "key-rotation-ramp"
    );
    assert_eq!(
        vpf_protocol::SwitchTiming::TaughtDistance.name(),
        "taught-distance"
    );
}

#[test]
fn link_bursts_and_outages_are_read_and_a_bad_one_is_refused_naming_the_field() {
    let text = format!(
        "{BASE}\n[link]\ndrop_probability = 0.01\n[link.burst]\nenter_probability = 1e-3\n\
         mean_length_bytes = 20\n[[link.outages]]\nstart_s = 60\nduration_s = 2\n\
         [[link.outages]]\nstart_s = 90\nduration_s = 0.5\ndirection = \"host-to-mcu\"\n"
    );
    let s = Scenario::from_toml(&text, "x.toml").unwrap();
    let link = s.link.build("x.toml").unwrap();
    let burst = link.host_to_mcu.faults.burst.unwrap();
    assert_eq!(
        (burst.enter_probability, burst.mean_length_bytes),
        (1e-3, 20.0)
    );
    // The defaults inside a burst: every byte lost, no flips.
    assert_eq!(
        (burst.drop_probability, burst.bit_flip_probability),
        (1.0, 0.0)
    );
    assert_eq!(link.mcu_to_host.faults, link.host_to_mcu.faults);
    use crate::link::OutageDirection::{Both, HostToMcu};
    let outages: Vec<_> = link
        .outages
        .iter()
        .map(|o| (o.start_s, o.duration_s, o.direction))
        .collect();
    assert_eq!(outages, vec![(60.0, 2.0, Both), (90.0, 0.5, HostToMcu)]);
    let cases = [
        (
            "burst = { enter_probability = 0.1, mean_length_bytes = 0.5 }",
            "x.toml: link.burst.mean_length_bytes = 0.5 must be >= 1",
        ),
        (
            "burst = { enter_probability = 2.0, mean_length_bytes = 4.0 }",
            "x.toml: link.burst.enter_probability = 2 must be in [0, 1]",
        ),
        (
            "burst = { enter_probability = 0.1, mean_length_bytes = 4.0, drop_probability = -1.0 }",
            "x.toml: link.burst.drop_probability = -1 must be in [0, 1]",
        ),
        (
            "outages = [{ start_s = 1.0, duration_s = 1.0 }, { start_s = 1.0, duration_s = 0.0 }]",
            "x.toml: link.outages[1].duration_s = 0 must be finite and > 0",
        ),
        (
            "outages = [{ start_s = -1.0, duration_s = 1.0 }]",
            "x.toml: link.outages[0].start_s = -1 must be finite and >= 0",
        ),
    ];
    for (line, expected) in cases {
        let e = error_with("link", line);
        assert!(e.starts_with(expected), "{line}: {e}");
    }
    let e = error_with(
        "link",
        "outages = [{ start_s = 1.0, duration_s = 1.0, direction = \"sideways\" }]",
    );
    assert!(e.contains("x.toml") && e.contains("sideways"), "{e}");
}

#[test]
fn a_long_route_is_described_by_pieces_repeats_and_a_field() {
    let text = format!(
        "{BASE}\n[scene]\nfield = {{ spacing_m = 5.0, z_min_m = 12.0, z_max_m = 18.0 }}\n\
         [path]\nprimitives = [{{ kind = \"straight\", length_m = 100.0 }}, \
         {{ kind = \"u_turn\", radius_m = 5.0, side = \"right\" }}]\nrepeat = 3\n"
    );
    let s = Scenario::from_toml(&text, "t").unwrap();
    let w = World::build(&s, std::path::Path::new(".")).unwrap();
    assert!((w.path.length_m() - 3.0 * (100.0 + 5.0 * std::f64::consts::PI)).abs() < 1e-6);
    assert_eq!(w.scene.field().map(|f| f.spacing_m), Some(5.0));
    let refused = |from: &str, to: &str| {
        let bad = text.replace(from, to);
        let s = Scenario::from_toml(&bad, "t")
            .and_then(|s| World::build(&s, std::path::Path::new(".")).map(|_| ()));
        s.unwrap_err().to_string()
    };
    let e = refused("z_max_m = 18.0", "z_max_m = 10.0");
    assert_eq!(e, "t: scene.field: z_max_m must be >= z_min_m");
    let e = refused("repeat = 3", "repeat = 0");
    assert_eq!(e, "t: path.repeat = 0 must be in 1..=10000");
    let e = refused("side = \"right\"", "side = \"up\"");
    assert!(e.starts_with("t: "), "{e}");
    assert!(e.contains("up"), "{e}");
    // `repeat` without primitives, and a field beside explicit points, are refused.
    let e = refused(
        "primitives = [{ kind = \"straight\", length_m = 100.0 }, { kind = \"u_turn\", radius_m = 5.0, side = \"right\" }]\n",
        "preset = \"paper-loop\"\n",
    );
    assert_eq!(e, "t: path.repeat: only applies to `primitives`");
    let e = refused("[scene]\n", "[scene]\npoints = [[0.0, 0.0, 10.0]]\n");
    assert!(e.starts_with("t: scene"), "{e}");
}
