//! A short route from rendered images (`tests/data/pixels-short.toml`, `vision.source =
//! "pixels"`): the teach drive rendered and taught by the memory's teach, the replay through the
//! image front end with the firmware over the simulated link. It completes (reach-based) close
//! to the path, on enough inliers, with m near the truth.

use vpf_host::sim::run::{run, RunOptions, World};
use vpf_host::sim::scenario::Scenario;

fn world() -> World {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/pixels-short.toml");
    let (scenario, base) = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    World::build(&scenario, &base).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_short_route_from_pixels_completes_close_to_the_path() {
    let world = world();
    assert!(world.pixels.is_some());
    let started = std::time::Instant::now();
    let out = run(
        &world,
        &RunOptions {
            seed: Some(1),
            ..RunOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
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
