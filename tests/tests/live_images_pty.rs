//! `vpf run` from a visual memory and an image sequence, over a real pseudo-terminal pair: the
//! memory is taught from the rendered teach drive of a short route, saved and loaded back; the
//! image sequence is a rendered replay drive beside the route, written as PNG files; the controller
//! is the host-built firmware node on the slave side.

use serialport::TTYPort;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use vpf_host::link::SerialLink;
use vpf_host::live::image_setup::prepare_image_run;
use vpf_host::live::{ImageLoop, LiveEnd};
use vpf_host::memory::VisualMemory;
use vpf_host::sim::pose::Pose;
use vpf_host::sim::run::{prepare, RunOptions, World};
use vpf_host::sim::scenario::Scenario;
use vpf_host::vision::image_files::image_files;
use vpf_host::vision::render::ImageSettings;
use vpf_tests::pty_controller::{spawn_controller, SharedBuf, ONE_AT_A_TIME};

/// Frames per second of the replayed sequence.
const FPS: f64 = 10.0;
/// Distance between two replayed frames [m]: 0.18 m/s, within the route's speed range.
const FRAME_STEP_M: f64 = 0.018;
/// Lateral offset of the replay drive from the taught path [m].
const LATERAL_M: f64 = 0.05;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vpf-live-images-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The short route from pixels, its memory taught from the rendered teach drive and saved.
fn taught_memory(tag: &str) -> (Scenario, World, PathBuf) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/pixels-short.toml");
    let (scenario, base) = Scenario::load(&file.display().to_string()).unwrap();
    let world = World::build(&scenario, &base).unwrap();
    let setup = prepare(&world, &RunOptions::default()).unwrap();
    let visual = &setup.pixels.as_ref().unwrap().teach.visual;
    assert!(visual.keys.len() >= 8, "{} key images", visual.keys.len());
    let dir = temp_dir(&format!("memory-{tag}"));
    visual.save(&dir).unwrap();
    (scenario, world, dir)
}

/// A replay drive `LATERAL_M` beside the path from arc length `from_m`, at most `max_frames`
/// frames, rendered as PNG files.
fn replay_images(world: &World, from_m: f64, max_frames: u64, tag: &str) -> PathBuf {
    let dir = temp_dir(&format!("images-{tag}"));
    let pixels = world.pixels.as_ref().unwrap();
    let height_m = world.scenario.camera.height_m.unwrap_or(0.0);
    let settings = ImageSettings {
        seed: 99,
        ..world.scenario.world.image
    };
    let mut s_m = from_m;
    let mut k = 0u64;
    while s_m <= world.path.length_m() && k < max_frames {
        let on = world.path.pose_at(s_m);
        let [rx, ry] = on.right();
        let pose = Pose {
            x_m: on.x_m + LATERAL_M * rx,
            y_m: on.y_m + LATERAL_M * ry,
            phi_rad: on.phi_rad,
        };
        let image = pixels.image(&pose, height_m, &settings, k);
        image.save(dir.join(format!("frame_{k:05}.png"))).unwrap();
        s_m += FRAME_STEP_M;
        k += 1;
    }
    dir
}

#[test]
fn a_memory_replayed_on_images_drives_the_controller_to_the_last_key() {
    let _one_at_a_time = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (scenario, world, memory_dir) = taught_memory("run");
    let memory = VisualMemory::load(&memory_dir).unwrap();
    let images_dir = replay_images(&world, 0.0, u64::MAX, "run");
    let images = image_files(&images_dir).unwrap();
    let n_images = images.len();
    let setup = prepare_image_run(&scenario, &memory, images, Some(FPS)).unwrap();
    assert_eq!(
        setup.start_key, 0,
        "the first image is at the first key image"
    );
    assert_eq!(setup.segments.len(), memory.keys.len() - 1);

    let (master, slave) = TTYPort::pair().unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let controller = spawn_controller(slave, world.robot.wheels.wheel_radius_m, done.clone());
    let link = SerialLink::from_port(Box::new(master), "pty master").unwrap();
    let mut live = ImageLoop::new(setup, link).unwrap();
    let log = Arc::new(std::sync::Mutex::new(Vec::new()));
    live.log_telemetry(Box::new(SharedBuf(log.clone())))
        .unwrap();
    let stop = AtomicBool::new(false);
    let end = live.run(&stop, |_| {}).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    done.store(true, Ordering::Relaxed);
    let s = live.finish(end).unwrap();
    let mcu = controller.join().unwrap();
    eprintln!("run from images: {s:?}, controller {mcu:?}");

    // The route ends either on the controller's last switch or when the images run out; the
    // robot stands still either way.
    assert!(
        matches!(end, LiveEnd::Finished | LiveEnd::ImagesEnded),
        "{end:?}"
    );
    assert_eq!(mcu.wheels_radps, (0.0, 0.0), "{mcu:?}");
    let last = u16::try_from(memory.keys.len() - 1).unwrap();
    assert_eq!(
        s.last_target, last,
        "the controller reached the last segment"
    );
    assert!(s.switches >= u64::from(last) - 1, "{s:?}");
    // Measured from the images: nearly every image processed, nearly every measurement valid,
    // on the memory's features.
    assert!(s.frames_measured as f64 >= 0.8 * n_images as f64, "{s:?}");
    assert!(
        s.frames_valid as f64 >= 0.9 * s.frames_measured as f64,
        "{s:?}"
    );
    assert!(s.mean_inliers >= 30.0, "{s:?}");
    assert_eq!(s.images_unreadable, 0);
    assert_eq!(s.frames_dropped, 0);
    // On a loaded machine a slow frame (a new segment's trackers) may leave the controller
    // without a measurement for its timeout; no other fault.
    assert!(
        s.faults.iter().all(|f| f.starts_with("MeasurementTimeout")),
        "{s:?}"
    );
    let csv = String::from_utf8(log.lock().unwrap().clone()).unwrap();
    assert_eq!(csv.lines().count() as u64, s.telemetry_frames + 1);
    std::fs::remove_dir_all(&memory_dir).unwrap();
    std::fs::remove_dir_all(&images_dir).unwrap();
}

#[test]
fn images_from_mid_route_start_the_plan_at_the_nearest_key_image() {
    let (scenario, world, memory_dir) = taught_memory("start");
    let memory = VisualMemory::load(&memory_dir).unwrap();
    let third_key_m = {
        let i = memory.keys[3].frame_index;
        i as f64 * world.scenario.world.frame_step_m
    };
    let images_dir = replay_images(&world, third_key_m + 0.01, 3, "start");
    let images = image_files(&images_dir).unwrap();
    let setup = prepare_image_run(&scenario, &memory, images.clone(), Some(FPS)).unwrap();
    assert_eq!(setup.start_key, 3);
    assert_eq!(setup.segments.first().map(|s| s.index), Some(4));
    // A sequence with an image of another size is refused, naming the file.
    image::GrayImage::new(32, 24)
        .save(images_dir.join("frame_00001.png"))
        .unwrap();
    let e = prepare_image_run(&scenario, &memory, images, Some(FPS))
        .err()
        .unwrap();
    assert!(e.contains("frame_00001.png") && e.contains("32x24"), "{e}");
    std::fs::remove_dir_all(&memory_dir).unwrap();
    std::fs::remove_dir_all(&images_dir).unwrap();
}
