//! A short route from rendered images (`tests/data/pixels-short.toml`, `vision.source =
//! "pixels"`): the teach drive rendered and taught by the memory's teach, the replay through the
//! image front end with the firmware over the simulated link. It completes (reach-based) close
//! to the path, on enough inliers, with m near the truth; with the key-crossing switch its
//! segments end at their key images, on TT measurements valid at and past them.

use vpf_host::sim::run::{run, RunOptions, RunOutput, World};
use vpf_host::sim::scenario::Scenario;
use vpf_protocol::SwitchTiming;

fn world() -> World {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/pixels-short.toml");
    let (scenario, base) = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    World::build(&scenario, &base).unwrap_or_else(|e| panic!("{e}"))
}

/// One run of `world` on seed 1.
fn run_seed_1(world: &World) -> RunOutput {
    run(
        world,
        &RunOptions {
            seed: Some(1),
            ..RunOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_short_route_from_pixels_completes_close_to_the_path() {
    let world = world();
    assert!(world.pixels.is_some());
    let started = std::time::Instant::now();
    let out = run_seed_1(&world);
    let m = &out.metrics;
    let e = &m.estimator;
    eprintln!(
        "pixels-short: completed {} keys {}/{} mean {:.4} m max {:.4} m, rms m error {:.4}, \
         inliers mean {:.0} min {}, tracking {:?}, render {:.1} ms, estimator {:.1} ms, wall {:.1} s",
        m.completed,
        m.key_images_reached,
        m.key_images_total,
        m.mean_position_error_m,
        m.max_position_error_m,
        e.rms_m_error,
        e.mean_inliers,
        e.min_inliers,
        e.tracking,
        e.render_ms_median,
        e.estimator_ms_median,
        started.elapsed().as_secs_f64()
    );
    assert!(m.key_images_total >= 8, "{} keys", m.key_images_total);
    assert!(m.completed, "{m:?}");
    assert!(
        m.mean_position_error_m <= 0.05,
        "{}",
        m.mean_position_error_m
    );
    assert!(m.max_position_error_m <= 0.12, "{}", m.max_position_error_m);
    assert!(e.mean_inliers >= 60.0, "{}", e.mean_inliers);
    assert!(e.min_inliers >= 30, "{}", e.min_inliers);
    assert!(e.rms_m_error <= 0.05, "{}", e.rms_m_error);
    let t = e.tracking.unwrap_or_else(|| panic!("no tracking figures"));
    assert!(t.frames > 50, "{t:?}");
    assert!(t.next_target_frames > 0, "{t:?}");
    assert!(e.render_ms_median > 0.0);
    // The pixels mode has no scene points to hide: vision faults are refused, naming the field.
    let mut s = world.scenario.clone();
    s.vision_faults = Scenario::builtin("faults-vision-occlusion-short")
        .unwrap_or_else(|| panic!("missing built-in"))
        .unwrap_or_else(|e| panic!("{e}"))
        .vision_faults;
    let err = s.validate().unwrap_err().to_string();
    assert!(err.contains("vision_faults"), "{err}");
}

#[test]
fn from_pixels_the_segments_end_by_key_crossing() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/pixels-short.toml");
    let (mut scenario, base) = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    scenario.controller.switch_timing = Some(SwitchTiming::KeyCrossing);
    scenario.controller.reference_fraction = Some(0.5);
    let world = World::build(&scenario, &base).unwrap_or_else(|e| panic!("{e}"));
    let out = run_seed_1(&world);
    let m = &out.metrics;
    let sw = &m.switches;
    let near: Vec<_> = out
        .frames
        .iter()
        .filter(|f| f.target_ahead_m.abs() <= 0.06)
        .collect();
    let near_invalid = near.iter().filter(|f| f.flags & 1 == 0).count();
    eprintln!(
        "pixels-short, key crossing: completed {} mean {:.4} m, switches {sw:?}, \
         frames within 0.06 m of the key {} ({} invalid)",
        m.completed,
        m.mean_position_error_m,
        near.len(),
        near_invalid
    );
    assert!(m.completed, "{m:?}");
    assert!(
        m.mean_position_error_m <= 0.05,
        "{}",
        m.mean_position_error_m
    );
    // Every switch to a next key image but at most one is a key crossing (the first segment may
    // end on its backstop), shortly past the key.
    let to_next = sw.image_error + sw.timeout + sw.key_crossing;
    assert!(to_next >= 6, "{sw:?}");
    assert!(sw.key_crossing + 1 >= to_next, "{sw:?}");
    assert!(sw.key_crossing_max_abs_along_path_error_m <= 0.1, "{sw:?}");
    // The TT is valid at and around the key images.
    assert!(near.len() >= 10, "{} frames near a key", near.len());
    assert_eq!(near_invalid, 0, "{near:?}");
}
