//! The built-in scenarios, two families over the paper's sections 6.1-6.3:
//! * `paper-*`: exactly the paper's form (method.md §4.9, §5): its cameras, keys, v_min/v_max/sigma/d_min,
//!   k = 12.5/tau, k_t, starts; the feedforward (17) with k_m by method.md §3.3's rule, the 1.1 tau
//!   timer; no extension of the project.
//! * `vpf-*`: the same set-ups with the project's best settings; each extension is named in a
//!   comment of the file.
//! * `long-*`: routes of 1 km and more under a generated field of points (`[scene] field`), as
//!   twins `long-paper-*` (the paper's form) and `long-vpf-*` (the extensions each file names), the
//!   15 km route of 10,000 key images and a Monte Carlo over seeds.
//! * `*-pixels`: the simulator from rendered images (`vision.source = "pixels"`): 6.4, 6.2 and a
//!   fisheye in the spirit of 6.5.
//! * `faults-*`: a `paper-*` or `vpf-*` scenario (its `base`) with faults: restarts of either end,
//!   a lossy link (`faults-lossy-link-*`), link outages (`faults-link-outage-*`), lost features.

/// The built-in scenarios: (name, TOML text).
pub const BUILTINS: &[(&str, &str)] = &[
    (
        "paper-6.4-pixels",
        include_str!("../../../../scenarios/paper-6.4-pixels.toml"),
    ),
    (
        "paper-6.2-pixels",
        include_str!("../../../../scenarios/paper-6.2-pixels.toml"),
    ),
    (
        "vpf-6.5-fisheye-pixels",
        include_str!("../../../../scenarios/vpf-6.5-fisheye-pixels.toml"),
    ),
    (
        "vpf-6.4-pixels",
        include_str!("../../../../scenarios/vpf-6.4-pixels.toml"),
    ),
    (
        "vpf-6.2-pixels",
        include_str!("../../../../scenarios/vpf-6.2-pixels.toml"),
    ),
    (
        "paper-6.1-tt",
        include_str!("../../../../scenarios/paper-6.1-tt.toml"),
    ),
    (
        "paper-6.1-eg",
        include_str!("../../../../scenarios/paper-6.1-eg.toml"),
    ),
    (
        "paper-6.2-rt",
        include_str!("../../../../scenarios/paper-6.2-rt.toml"),
    ),
    (
        "paper-6.2-ffrtw",
        include_str!("../../../../scenarios/paper-6.2-ffrtw.toml"),
    ),
    (
        "paper-6.3-ffrts",
        include_str!("../../../../scenarios/paper-6.3-ffrts.toml"),
    ),
    (
        "paper-6.3-noise",
        include_str!("../../../../scenarios/paper-6.3-noise.toml"),
    ),
    (
        "vpf-6.1-tt",
        include_str!("../../../../scenarios/vpf-6.1-tt.toml"),
    ),
    (
        "vpf-6.1-eg",
        include_str!("../../../../scenarios/vpf-6.1-eg.toml"),
    ),
    (
        "vpf-6.2-rt",
        include_str!("../../../../scenarios/vpf-6.2-rt.toml"),
    ),
    (
        "vpf-6.2-ffrtw",
        include_str!("../../../../scenarios/vpf-6.2-ffrtw.toml"),
    ),
    (
        "vpf-6.3-ffrts",
        include_str!("../../../../scenarios/vpf-6.3-ffrts.toml"),
    ),
    (
        "vpf-6.3-noise",
        include_str!("../../../../scenarios/vpf-6.3-noise.toml"),
    ),
    (
        "long-paper-1km-rt",
        include_str!("../../../../scenarios/long-paper-1km-rt.toml"),
    ),
    (
        "long-vpf-1km-rt",
        include_str!("../../../../scenarios/long-vpf-1km-rt.toml"),
    ),
    (
        "long-vpf-15km-rt",
        include_str!("../../../../scenarios/long-vpf-15km-rt.toml"),
    ),
    (
        "long-vpf-1km-montecarlo",
        include_str!("../../../../scenarios/long-vpf-1km-montecarlo.toml"),
    ),
    (
        "faults-lossy-link-paper-6.2-rt",
        include_str!("../../../../scenarios/faults-lossy-link-paper-6.2-rt.toml"),
    ),
    (
        "faults-lossy-link-vpf-6.2-rt",
        include_str!("../../../../scenarios/faults-lossy-link-vpf-6.2-rt.toml"),
    ),
    (
        "faults-link-outage-0.1s",
        include_str!("../../../../scenarios/faults-link-outage-0.1s.toml"),
    ),
    (
        "faults-link-outage-0.5s",
        include_str!("../../../../scenarios/faults-link-outage-0.5s.toml"),
    ),
    (
        "faults-link-outage-2s",
        include_str!("../../../../scenarios/faults-link-outage-2s.toml"),
    ),
    (
        "faults-link-outage-10s",
        include_str!("../../../../scenarios/faults-link-outage-10s.toml"),
    ),
    (
        "faults-host-restart",
        include_str!("../../../../scenarios/faults-host-restart.toml"),
    ),
    (
        "faults-mcu-reset",
        include_str!("../../../../scenarios/faults-mcu-reset.toml"),
    ),
    (
        "faults-vision-starvation-stop",
        include_str!("../../../../scenarios/faults-vision-starvation-stop.toml"),
    ),
    (
        "faults-vision-occlusion-short",
        include_str!("../../../../scenarios/faults-vision-occlusion-short.toml"),
    ),
];

/// Whether built-in `name` replays from pixels (`*-pixels`).
pub fn is_pixels(name: &str) -> bool {
    name.ends_with("-pixels")
}

/// The built-ins of the two families (`paper-*` and `vpf-*`), without the `faults-*` and the
/// `*-pixels` ones.
pub fn family_builtins() -> impl Iterator<Item = &'static (&'static str, &'static str)> {
    BUILTINS
        .iter()
        .filter(|(n, _)| (n.starts_with("paper-") || n.starts_with("vpf-")) && !is_pixels(n))
}

#[cfg(test)]
mod tests {
    use super::super::{CameraPreset, Scenario};
    use super::{family_builtins, BUILTINS};
    use crate::sim::world::World;
    use vpf_protocol::{ControlMode, ControlParams, MeasurementKind, SwitchTiming};

    #[test]
    fn the_long_routes_are_what_they_say() {
        let world = |name: &str| {
            let s = Scenario::builtin(name).unwrap().unwrap();
            World::build(&s, std::path::Path::new(".")).unwrap()
        };
        let paper = world("long-paper-1km-rt");
        let ours = world("long-vpf-1km-rt");
        // Twins on the same route and scene; the paper form turns no extension on.
        assert!((paper.path.length_m() - 1000.0).abs() < 20.0);
        assert_eq!(paper.path.length_m(), ours.path.length_m());
        assert_eq!(paper.scene, ours.scene);
        assert!(paper.scene.field().is_some());
        assert_eq!(paper.base_params.reference_fraction, 1.0);
        assert_eq!(paper.base_params.switch_rise_px, 0.0);
        assert_eq!(paper.base_params.measurement_filter_s, 0.0);
        assert!(ours.base_params.reference_fraction < 1.0);
        assert_eq!(paper.base_params.switch_timing, SwitchTiming::Paper);
        assert_eq!(ours.base_params.switch_timing, SwitchTiming::KeyCrossing);
        let (_, text) = BUILTINS
            .iter()
            .find(|(n, _)| *n == "long-vpf-1km-rt")
            .unwrap();
        assert_eq!(text.matches("# Extension:").count(), 5);
        // 15 km, room for all 10,000 key images at their largest spacing... at their mean one.
        let long = world("long-vpf-15km-rt");
        assert!(
            long.path.length_m() > 10_000.0 * 1.51,
            "{}",
            long.path.length_m()
        );
        assert_eq!(long.scenario.keys.count, 10_000);
        let mc = Scenario::builtin("long-vpf-1km-montecarlo")
            .unwrap()
            .unwrap();
        assert_eq!(mc.sweep.as_ref().map(|s| s.runs_per_level), Some(20));
        assert_eq!(mc.path, ours.scenario.path);
    }

    #[test]
    fn the_pixels_builtins_replay_from_rendered_images() {
        let names: Vec<&str> = BUILTINS
            .iter()
            .map(|(n, _)| *n)
            .filter(|n| super::is_pixels(n))
            .collect();
        assert_eq!(
            names,
            [
                "paper-6.4-pixels",
                "paper-6.2-pixels",
                "vpf-6.5-fisheye-pixels",
                "vpf-6.4-pixels",
                "vpf-6.2-pixels"
            ]
        );
        for name in names {
            let s = Scenario::builtin(name).unwrap().unwrap();
            assert!(s.vision.pixels(), "{name}");
            let w = World::build(&s, std::path::Path::new(".")).unwrap();
            let pw = w.pixels.as_ref().unwrap();
            assert!(!pw.scene.rects.is_empty(), "{name}");
            assert!(w.camera.width_px() >= 640, "{name}");
        }
        let fisheye = Scenario::builtin("vpf-6.5-fisheye-pixels")
            .unwrap()
            .unwrap();
        assert_eq!(fisheye.controller.measurement, MeasurementKind::Tt);
        assert_eq!(fisheye.controller.v_min_mps, Some(0.1));
        assert_eq!(fisheye.controller.d_min_m, Some(0.6));
    }

    #[test]
    fn every_builtin_parses_and_builds() {
        assert_eq!(BUILTINS.len(), 31);
        assert_eq!(family_builtins().count(), 12);
        for (name, text) in BUILTINS {
            let s = Scenario::builtin(name).unwrap().unwrap();
            assert_eq!(&s.name, name);
            assert!(!s.description.is_empty());
            if name.starts_with("faults-") {
                assert!(text.contains("\nbase = \""), "{name} names its base");
                World::build(&s, std::path::Path::new(".")).unwrap();
            }
        }
        for (name, _) in family_builtins() {
            let s = Scenario::builtin(name).unwrap().unwrap();
            assert_eq!(&s.name, name);
            assert_eq!(&s.origin, name);
            assert!(!s.description.is_empty());
            let w = World::build(&s, std::path::Path::new(".")).unwrap();
            assert!((w.path.length_m() - 54.0).abs() < 0.01);
            // Every built-in's 12-point scene asks for fewer inliers than the default 30.
            assert_eq!(s.estimator.min_inliers, 8, "{name}");
            if name.starts_with("faults-") {
                assert!(!s.vision_faults.is_empty(), "{name}");
                continue;
            }
            assert!(s.vision_faults.is_empty(), "{name}");
            // Each family has its twin.
            let twin = match name.strip_prefix("paper-") {
                Some(rest) => format!("vpf-{rest}"),
                None => format!("paper-{}", &name["vpf-".len()..]),
            };
            assert!(
                BUILTINS.iter().any(|(n, _)| *n == twin),
                "{name} has no twin"
            );
        }
        assert!(Scenario::builtin("nope").is_none());
        assert!(Scenario::builtin("paper-6.2-ffrtw-km").is_none());
    }

    /// The paper's values of one of its set-ups (method.md §4.9, §5).
    struct PaperSetup {
        mode: ControlMode,
        kind: MeasurementKind,
        d_min_m: f32,
        k_t: f32,
        camera: CameraPreset,
        key_count: usize,
        spacing_m: [f64; 2],
        start_lateral_m: f64,
        start_heading_rad: f64,
    }

    /// The paper's set-up of a built-in (either family).
    fn paper_setup(name: &str) -> PaperSetup {
        use CameraPreset::{Hyper61, Para62};
        use ControlMode::{FfRt, Rt};
        use MeasurementKind::{Eg, Tt};
        let section_6_1 = |kind| PaperSetup {
            mode: Rt,
            kind,
            d_min_m: 1.75,
            k_t: 1.0,
            camera: Hyper61,
            key_count: 28,
            spacing_m: [1.8, 2.0],
            start_lateral_m: 0.3,
            start_heading_rad: 0.1,
        };
        let section_6_2 = |mode, k_t| PaperSetup {
            mode,
            kind: Tt,
            d_min_m: 1.4,
            k_t,
            camera: Para62,
            key_count: 36,
            spacing_m: [1.42, 1.6],
            start_lateral_m: 0.0,
            start_heading_rad: 0.0,
        };
        match name.split_once('-').map(|(_, rest)| rest) {
            Some("6.1-tt") => section_6_1(Tt),
            Some("6.1-eg") => section_6_1(Eg),
            Some("6.2-rt") => section_6_2(Rt, 1.0),
            Some("6.2-ffrtw") => section_6_2(FfRt, 0.003),
            Some("6.3-ffrts") => PaperSetup {
                start_lateral_m: -0.8,
                start_heading_rad: 0.2,
                ..section_6_2(FfRt, 0.1)
            },
            Some("6.3-noise") => section_6_2(FfRt, 0.1),
            _ => panic!("no paper set-up for {name}"),
        }
    }

    #[test]
    fn paper_parameters_of_the_builtins() {
        for (name, _) in family_builtins() {
            let s = Scenario::builtin(name).unwrap().unwrap();
            let setup = paper_setup(name);
            let p = s.base_control_params().unwrap();
            assert_eq!((p.mode, p.kind), (setup.mode, setup.kind), "{name}");
            let law = (p.v_min_mps, p.v_max_mps, p.sigma, p.k_times_tau);
            assert_eq!(law, (0.2, 0.4, 0.1, 12.5), "{name}");
            assert_eq!((p.d_min_m, p.k_t), (setup.d_min_m, setup.k_t), "{name}");
            assert_eq!(s.camera.preset, Some(setup.camera), "{name}");
            assert_eq!(s.keys.count, setup.key_count, "{name}");
            let spacing = [s.keys.min_spacing_m, s.keys.max_spacing_m];
            assert_eq!(spacing, setup.spacing_m, "{name}");
            let start = (s.start.lateral_m, s.start.heading_rad);
            let paper_start = (setup.start_lateral_m, setup.start_heading_rad);
            assert_eq!(start, paper_start, "{name}");
            assert_eq!(s.noise.pixel_sigma_px, 1.0, "{name}");
        }
        let s = Scenario::builtin("paper-6.3-noise").unwrap().unwrap();
        let sweep = s.sweep.unwrap();
        assert_eq!((sweep.pixel_sigma_px.len(), sweep.runs_per_level), (6, 50));
    }

    #[test]
    fn no_paper_file_turns_on_an_extension() {
        for (name, _) in family_builtins().filter(|(n, _)| n.starts_with("paper-")) {
            let s = Scenario::builtin(name).unwrap().unwrap();
            let setup = paper_setup(name);
            // The paper's form: the defaults with the section's own values; k_m by the rule.
            let paper = ControlParams {
                mode: setup.mode,
                kind: setup.kind,
                d_min_m: setup.d_min_m,
                k_t: setup.k_t,
                ..ControlParams::default()
            };
            assert_eq!(s.base_control_params().unwrap(), paper, "{name}");
            assert_eq!(s.controller.k_m, None, "{name}: k_m must follow the rule");
            assert_eq!(
                s.controller.k_m_by_rule(),
                setup.mode == ControlMode::FfRt,
                "{name}"
            );
            // And the defaults are the paper's form, field by field.
            let d = ControlParams::default();
            assert_eq!(d.measurement_filter_s, 0.0);
            assert_eq!(d.rt_fade_in_fraction, 0.0);
            assert_eq!(d.k_t_recovery_deviation, 0.0);
            assert_eq!(d.reference_fraction, 1.0);
            assert_eq!(d.feedforward, vpf_protocol::Feedforward::PaperKm);
            assert_eq!(d.switch_timing, SwitchTiming::Paper);
            assert_eq!(d.switch_timeout_factor, 1.1);
            assert!(!d.feedforward_blend);
            assert!(!s.estimator.full_tensor && !s.estimator.full_essential);
        }
    }

    #[test]
    fn a_filter_in_a_paper_file_would_be_caught() {
        let text = BUILTINS[0]
            .1
            .replace("[controller]", "[controller]\nmeasurement_filter_s = 0.1");
        let s = Scenario::from_toml(&text, "paper-6.1-tt").unwrap();
        let paper = ControlParams {
            d_min_m: 1.75,
            ..ControlParams::default()
        };
        assert_ne!(s.base_control_params().unwrap(), paper);
    }

    #[test]
    fn every_vpf_twin_names_its_extensions() {
        for (name, text) in family_builtins().filter(|(n, _)| n.starts_with("vpf-")) {
            let s = Scenario::builtin(name).unwrap().unwrap();
            let p = s.base_control_params().unwrap();
            assert_eq!(p.rt_fade_in_fraction, 0.1, "{name}");
            let ff = p.mode == ControlMode::FfRt;
            assert_eq!(p.feedforward_blend, ff, "{name}");
            // Each extension's line follows a comment block that names it.
            let lines: Vec<&str> = text.lines().collect();
            let extensions = [
                "measurement_filter_s",
                "rt_fade_in_fraction",
                "feedforward_blend",
                "feedforward =",
                "k_t_recovery_deviation",
            ];
            for (i, line) in lines.iter().enumerate() {
                if extensions.iter().any(|k| line.starts_with(k)) {
                    let named = lines[..i]
                        .iter()
                        .rev()
                        .take_while(|l| l.starts_with('#'))
                        .any(|l| l.starts_with("# Extension:"));
                    assert!(named, "{name}: `{line}` has no `# Extension:` comment");
                }
            }
            // No measured figures in the comments.
            assert!(!text.contains("mean 0."), "{name}");
        }
    }

    #[test]
    fn the_fault_builtins_are_vpf_6_2_ffrtw_with_an_occlusion() {
        use crate::sim::scenario::vision_faults::Span;
        let base = Scenario::builtin("vpf-6.2-ffrtw").unwrap().unwrap();
        let params = base.base_control_params().unwrap();
        // (name, occlusion longer than the stop time)
        for (name, stops) in [
            ("faults-vision-starvation-stop", true),
            ("faults-vision-occlusion-short", false),
        ] {
            let s = Scenario::builtin(name).unwrap().unwrap();
            assert_eq!(s.base_control_params().unwrap(), params, "{name}");
            let same = Scenario {
                origin: base.origin.clone(),
                name: base.name.clone(),
                description: base.description.clone(),
                controller: base.controller,
                vision_faults: base.vision_faults.clone(),
                ..s.clone()
            };
            assert_eq!(same, base, "{name}: only the vision faults differ");
            let spans = s.vision_faults.occlusion_spans(name).unwrap();
            let [Span::Time { from_s, to_s }] = spans[..] else {
                panic!("{name}: one occlusion in time expected, got {spans:?}");
            };
            let length_ms = (to_s - from_s) * 1e3;
            let stop_ms = f64::from(params.measurement_stop_ms);
            let timeout_ms = f64::from(params.measurement_timeout_ms);
            assert_eq!(length_ms > stop_ms, stops, "{name}");
            assert!(length_ms > timeout_ms, "{name}");
        }
    }
    /// The scenario a `faults-*` built-in adds its fault to.
    fn base_of(name: &str) -> &'static str {
        match name.strip_prefix("faults-lossy-link-") {
            Some("paper-6.2-rt") => "paper-6.2-rt",
            Some("vpf-6.2-rt") => "vpf-6.2-rt",
            Some(other) => panic!("no base scenario {other}"),
            None if name.starts_with("faults-link-outage-") => "vpf-6.2-rt",
            None => panic!("{name} is no link-fault built-in"),
        }
    }

    #[test]
    fn every_link_fault_builtin_is_its_base_scenario_with_the_link_faults_it_names() {
        let link_faults = BUILTINS
            .iter()
            .filter(|(n, _)| n.starts_with("faults-lossy-link-") || n.starts_with("faults-link-"));
        let mut count = 0;
        for (name, _) in link_faults {
            count += 1;
            let s = Scenario::builtin(name).unwrap().unwrap();
            let base = Scenario::builtin(base_of(name)).unwrap().unwrap();
            // Everything but the names and the link is the base scenario's.
            let mut same = s.clone();
            same.name = base.name.clone();
            same.origin = base.origin.clone();
            same.description = base.description.clone();
            same.link = base.link.clone();
            assert_eq!(same, base, "{name}");
            assert_eq!((s.link.baud, s.link.latency_us), (115_200, 1_000), "{name}");
            if name.starts_with("faults-lossy-link-") {
                assert_eq!(s.link.drop_probability, 0.01, "{name}");
                let per_byte = 1.0 - (1.0 - s.link.bit_flip_probability).powi(8);
                assert!((per_byte - 1e-3).abs() < 1e-6, "{name}: {per_byte}");
                assert!(
                    s.link.outages.is_empty() && s.link.burst.is_none(),
                    "{name}"
                );
            } else {
                // The name ends in the outage's length.
                let length = name["faults-link-outage-".len()..].trim_end_matches('s');
                let o = &s.link.outages;
                assert_eq!(o.len(), 1, "{name}");
                assert_eq!(o[0].duration_s, length.parse::<f64>().unwrap(), "{name}");
                assert_eq!(o[0].direction, crate::link::OutageDirection::Both);
                assert_eq!(
                    (s.link.drop_probability, s.link.bit_flip_probability),
                    (0.0, 0.0)
                );
            }
        }
        assert_eq!(count, 6);
    }
}
