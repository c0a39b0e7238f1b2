//! The built-in scenarios, two families over the paper's sections 6.1-6.3:
//! * `paper-*`: exactly the paper's form (SPEC 4/5): its cameras, keys, v_min/v_max/sigma/d_min,
//!   k = 12.5/tau, k_t, starts; the feedforward (17) with k_m by SPEC 3.3's rule, the 1.1 tau
//!   timer; no extension of the project.
//! * `vpf-*`: the same set-ups with the project's best settings; each extension is named in a
//!   comment of the file.

/// The built-in scenarios: (name, TOML text).
pub const BUILTINS: &[(&str, &str)] = &[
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
];

#[cfg(test)]
mod tests {
    use super::super::{CameraPreset, Scenario};
    use super::BUILTINS;
    use crate::sim::world::World;
    use vpf_protocol::{ControlMode, ControlParams, MeasurementKind};

    #[test]
    fn every_builtin_parses_and_builds() {
        assert_eq!(BUILTINS.len(), 12);
        for (name, _) in BUILTINS {
            let s = Scenario::builtin(name).unwrap().unwrap();
            assert_eq!(&s.name, name);
            assert_eq!(&s.origin, name);
            assert!(!s.description.is_empty());
            let w = World::build(&s, std::path::Path::new(".")).unwrap();
            assert!((w.path.length_m() - 54.0).abs() < 0.01);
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

    /// The paper's values of a section (SPEC 4/5): (mode, kind, d_min, k_t, camera, keys,
    /// spacing, start lateral, start heading).
    fn paper_values(
        name: &str,
    ) -> (
        ControlMode,
        MeasurementKind,
        f32,
        f32,
        CameraPreset,
        usize,
        [f64; 2],
        f64,
        f64,
    ) {
        use CameraPreset::{Hyper61, Para62};
        use ControlMode::{FfRt, Rt};
        use MeasurementKind::{Eg, Tt};
        let s62 = [1.42, 1.6];
        match name.split_once('-').map(|(_, rest)| rest) {
            Some("6.1-tt") => (Rt, Tt, 1.75, 1.0, Hyper61, 28, [1.8, 2.0], 0.3, 0.1),
            Some("6.1-eg") => (Rt, Eg, 1.75, 1.0, Hyper61, 28, [1.8, 2.0], 0.3, 0.1),
            Some("6.2-rt") => (Rt, Tt, 1.4, 1.0, Para62, 36, s62, 0.0, 0.0),
            Some("6.2-ffrtw") => (FfRt, Tt, 1.4, 0.003, Para62, 36, s62, 0.0, 0.0),
            Some("6.3-ffrts") => (FfRt, Tt, 1.4, 0.1, Para62, 36, s62, -0.8, 0.2),
            Some("6.3-noise") => (FfRt, Tt, 1.4, 0.1, Para62, 36, s62, 0.0, 0.0),
            _ => panic!("no paper values for {name}"),
        }
    }

    #[test]
    fn paper_parameters_of_the_builtins() {
        for (name, _) in BUILTINS {
            let s = Scenario::builtin(name).unwrap().unwrap();
            let (mode, kind, d_min, k_t, camera, count, spacing, lateral, heading) =
                paper_values(name);
            let p = s.base_control_params().unwrap();
            assert_eq!((p.mode, p.kind), (mode, kind), "{name}");
            assert_eq!(
                (
                    p.d_min_m,
                    p.k_t,
                    p.v_min_mps,
                    p.v_max_mps,
                    p.sigma,
                    p.gain_k_tau
                ),
                (d_min, k_t, 0.2, 0.4, 0.1, 12.5),
                "{name}"
            );
            assert_eq!(s.camera.preset, Some(camera), "{name}");
            assert_eq!(s.keys.count, count, "{name}");
            assert_eq!(
                [s.keys.min_spacing_m, s.keys.max_spacing_m],
                spacing,
                "{name}"
            );
            assert_eq!((s.start.lateral_m, s.start.heading_rad), (lateral, heading));
            assert_eq!(s.noise.pixel_sigma_px, 1.0, "{name}");
        }
        let s = Scenario::builtin("paper-6.3-noise").unwrap().unwrap();
        let sweep = s.sweep.unwrap();
        assert_eq!((sweep.pixel_sigma_px.len(), sweep.runs_per_level), (6, 50));
    }

    #[test]
    fn no_paper_file_turns_on_an_extension() {
        for (name, _) in BUILTINS.iter().filter(|(n, _)| n.starts_with("paper-")) {
            let s = Scenario::builtin(name).unwrap().unwrap();
            let (mode, kind, d_min, k_t, ..) = paper_values(name);
            // The paper's form: the defaults with the section's own values; k_m by the rule.
            let paper = ControlParams {
                mode,
                kind,
                d_min_m: d_min,
                k_t,
                ..ControlParams::default()
            };
            assert_eq!(s.base_control_params().unwrap(), paper, "{name}");
            assert_eq!(s.controller.k_m, None, "{name}: k_m must follow the rule");
            assert_eq!(
                s.controller.k_m_by_rule(),
                mode == ControlMode::FfRt,
                "{name}"
            );
            // And the defaults are the paper's form, field by field.
            let d = ControlParams::default();
            assert_eq!(d.measurement_filter_s, 0.0);
            assert_eq!(d.rt_fade_in_fraction, 0.0);
            assert_eq!(d.k_t_recovery_deviation, 0.0);
            assert_eq!(d.reference_fraction, 1.0);
            assert_eq!(d.feedforward, vpf_protocol::Feedforward::PaperKm);
            assert_eq!(d.switch_timing, vpf_protocol::SwitchTiming::Paper);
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
        for (name, text) in BUILTINS.iter().filter(|(n, _)| n.starts_with("vpf-")) {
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
}
