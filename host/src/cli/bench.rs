//! `vpf bench`: speed figures measured side by side in one run, as medians and ratios (the
//! machines are noisy: absolute times vary, ratios much less).
//!
//! * the estimators on the paper's 6.2 scene (12 points, 1 px noise): planar vs full trifocal
//!   tensor, planar vs 8-point essential matrix;
//! * one controller tick of the firmware (host build);
//! * whole closed-loop runs of a scenario: wall time and simulated seconds per wall second.

use std::time::Instant;

use anyhow::{anyhow, Context};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use vpf_firmware::Controller;
use vpf_host::geometry::{eg_measurement, tt_measurement, EstimatorKind, MeasurementOptions, Ray};
use vpf_host::sim::render::render;
use vpf_host::sim::run::{run, RunOptions, World};
use vpf_host::sim::scenario::Scenario;
use vpf_host::sim::teach::common_rays;
use vpf_protocol::{ControlParams, Measurement, MeasurementFlags, Segment};

/// One measured figure.
#[derive(Serialize)]
struct Figure {
    name: String,
    median_us: f64,
    samples: usize,
}

/// Everything `vpf bench --json` prints.
#[derive(Serialize)]
struct Report {
    figures: Vec<Figure>,
    tt_full_over_planar: f64,
    eg_8pt_over_planar: f64,
    loop_scenario: String,
    loop_simulated_s: f64,
    loop_realtime_factor: f64,
}

/// Median of the per-call time of `f` over `samples` batches of `batch` calls [us].
fn median_us(samples: usize, batch: usize, mut f: impl FnMut()) -> f64 {
    let mut per_call: Vec<f64> = (0..samples)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..batch {
                f();
            }
            t0.elapsed().as_secs_f64() * 1e6 / batch as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    per_call[per_call.len() / 2]
}

/// Ray triplet (target key, previous key, current) of the 6.2 setup, seen by all three views.
fn triplet(world: &World) -> [Vec<Ray>; 3] {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let s = [11.4, 10.0, 10.7];
    let frames: Vec<_> = s
        .iter()
        .map(|&s_m| {
            render(
                &world.camera,
                &world.scene,
                &world.path.pose_at(s_m),
                0.0,
                1.0,
                &mut rng,
            )
        })
        .collect();
    let (_, rays) = common_rays(&[&frames[0], &frames[1], &frames[2]]);
    let mut it = rays.into_iter();
    let mut next = || it.next().unwrap_or_default();
    [next(), next(), next()]
}

/// Runs the benchmark; prints a table (or JSON).
pub fn run_bench(scenario_name: &str, runs: usize, json: bool) -> anyhow::Result<()> {
    let world_of = |name: &str| -> anyhow::Result<World> {
        let scenario = Scenario::builtin(name)
            .ok_or_else(|| anyhow!("bench: no built-in scenario {name:?}"))?
            .with_context(|| format!("bench: scenario {name}"))?;
        World::build(&scenario, std::path::Path::new(".")).with_context(|| format!("bench: {name}"))
    };
    let geometry_world = world_of("paper-6.2-rt")?;
    let [target, previous, current] = triplet(&geometry_world);
    if target.len() < 8 {
        return Err(anyhow!(
            "bench: only {} points common to the triplet",
            target.len()
        ));
    }
    let opts = |estimator| MeasurementOptions {
        estimator,
        ransac: None,
    };
    let robust = |estimator| MeasurementOptions {
        estimator,
        ..MeasurementOptions::robust()
    };
    let mut figures = Vec::new();
    let mut bench = |name: &str, batch: usize, f: &mut dyn FnMut()| -> f64 {
        let m = median_us(31, batch, f);
        figures.push(Figure {
            name: name.into(),
            median_us: m,
            samples: 31,
        });
        m
    };
    let tt_planar = bench("tt planar", 200, &mut || {
        let _ = tt_measurement(&target, &previous, &current, &opts(EstimatorKind::Planar));
    });
    let tt_full = bench("tt full", 50, &mut || {
        let _ = tt_measurement(&target, &previous, &current, &opts(EstimatorKind::Full));
    });
    bench("tt planar + ransac", 100, &mut || {
        let _ = tt_measurement(&target, &previous, &current, &robust(EstimatorKind::Planar));
    });
    let eg_planar = bench("eg planar", 500, &mut || {
        let _ = eg_measurement(&current, &target, &opts(EstimatorKind::Planar));
    });
    let eg_full = bench("eg 8-point", 500, &mut || {
        let _ = eg_measurement(&current, &target, &opts(EstimatorKind::Full));
    });
    // One controller tick with a fresh measurement every third tick (30 Hz camera, 100 Hz).
    // An endless route of gentle segments, streamed as the plan window makes room (as the host
    // does), so every tick runs the full law.
    let params = ControlParams::default();
    let segment = |index| Segment {
        index,
        m_ki: 0.02,
        taught_distance_m: 1.5,
        rotation_rad: 0.03,
        last: false,
    };
    let refill = |c: &mut Controller| {
        while let Some(from) = c.need_segments() {
            if c.push_segment(segment(from.max(1))).is_err() {
                break;
            }
        }
    };
    let mut c = Controller::new();
    c.configure(params)
        .map_err(|e| anyhow!("bench: configure: {e:?}"))?;
    refill(&mut c);
    if !c.start(0) {
        return Err(anyhow!("bench: the controller did not start"));
    }
    let (mut now_us, mut seq) = (0u64, 0u32);
    bench("controller tick", 1000, &mut || {
        now_us += 10_000;
        seq += 1;
        if seq % 3 == 0 {
            let m = Measurement {
                seq,
                target_index: c.target_index(),
                m: 0.01,
                f2: -0.5,
                f1_times_d: 0.0,
                image_error_px: 20.0,
                inliers: 12,
                age_us: 0,
                flags: MeasurementFlags::valid(),
            };
            c.measurement(&m, now_us);
        }
        c.link_activity(now_us);
        c.tick(now_us);
        refill(&mut c);
    });
    if c.state() != vpf_protocol::ControllerState::Running {
        return Err(anyhow!("bench: the controller stopped ({:?})", c.state()));
    }
    // Whole closed-loop runs.
    let loop_world = world_of(scenario_name).map_err(|e| super::BadInput::new(format!("{e:#}")))?;
    let mut walls_s = Vec::new();
    let mut simulated_s = 0.0;
    for seed in 0..runs.max(1) as u64 {
        let t0 = Instant::now();
        let out = run(
            &loop_world,
            &RunOptions {
                seed: Some(seed + 1),
                max_keys: None,
                pixel_sigma_px: None,
            },
        )
        .with_context(|| format!("bench: run of {scenario_name}"))?;
        walls_s.push(t0.elapsed().as_secs_f64());
        simulated_s = out.metrics.duration_s;
    }
    walls_s.sort_by(f64::total_cmp);
    let wall_s = walls_s[walls_s.len() / 2];
    figures.push(Figure {
        name: format!("closed-loop run of {scenario_name}"),
        median_us: wall_s * 1e6,
        samples: walls_s.len(),
    });
    let report = Report {
        figures,
        tt_full_over_planar: tt_full / tt_planar,
        eg_8pt_over_planar: eg_full / eg_planar,
        loop_scenario: scenario_name.into(),
        loop_simulated_s: simulated_s,
        loop_realtime_factor: simulated_s / wall_s,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "vpf bench (medians; {} points, 1 px noise, 6.2 camera)",
        target.len()
    );
    for f in &report.figures {
        println!(
            "  {:<40} {:>12.2} us  (n = {})",
            f.name, f.median_us, f.samples
        );
    }
    println!(
        "  ratio tt full / planar                   {:>12.2}",
        report.tt_full_over_planar
    );
    println!(
        "  ratio eg 8-point / planar                {:>12.2}",
        report.eg_8pt_over_planar
    );
    println!(
        "  closed loop: {:.1} s simulated per run, {:.0}x faster than real time",
        report.loop_simulated_s, report.loop_realtime_factor
    );
    Ok(())
}

/// The render time goal: median milliseconds per 640x480 frame.
const RENDER_GOAL_MS: f64 = 20.0;

/// One camera kind's render figure.
#[derive(Serialize)]
struct RenderFigure {
    camera: String,
    scene_rects: usize,
    frames: usize,
    median_ms: f64,
    p95_ms: f64,
    with_effects_median_ms: f64,
    /// Process CPU time per clean frame over all threads [ms] (robust to other load).
    cpu_ms_per_frame: Option<f64>,
    setup_ms: f64,
}

/// CPU time of this process so far (user + system) [ms], from /proc/self/stat (Linux).
fn process_cpu_ms() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses): utime is the 12th, stime the 13th.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    // The kernel reports in USER_HZ, 100 on Linux.
    Some(ticks * 10.0)
}

/// `vpf bench render`: time per 640x480 frame of the renderer for each kind of camera, in the
/// world of its kind (walls along an arc, a ceiling, a room), clean and with noise, blur,
/// vignetting and a lighting change.
pub fn run_render_bench(frames: usize, json: bool) -> anyhow::Result<()> {
    use vpf_host::camera::{Camera, CameraIntrinsics};
    use vpf_host::vision::render::{CameraPose, ImageSettings, Renderer, Texture, TexturedScene};
    let k = |f: f64, xi: f64| CameraIntrinsics::new(f, f, 319.5, 239.5, xi);
    // A gentle arc of 8 m (radius 10 m) sampled every 5 cm: the route of the frames.
    let arc: Vec<[f64; 2]> = (0..=160)
        .map(|i| {
            let a = f64::from(i) * 0.05 / 10.0;
            [10.0 * (1.0 - a.cos()), 10.0 * a.sin()]
        })
        .collect();
    let texture = Texture::default();
    let kinds: Vec<(&str, Camera, TexturedScene, f64)> = vec![
        (
            "perspective (walls)",
            Camera::perspective_forward(k(500.0, 0.0), 640, 480)?,
            TexturedScene::walls_along(&arc, 1.0, 2.0, 0.5, texture),
            0.3,
        ),
        (
            "paracatadioptric (ceiling)",
            Camera::paracatadioptric_up(k(300.0, 1.0), 640, 480)?,
            TexturedScene::ceiling(&arc, 3.0, 4.0, texture),
            0.0,
        ),
        (
            "hypercatadioptric (ceiling)",
            Camera::hypercatadioptric_up(k(290.0, 0.9662), 640, 480)?,
            TexturedScene::ceiling(&arc, 3.0, 4.0, texture),
            0.0,
        ),
        (
            "fisheye (room)",
            Camera::fisheye_forward(k(374.0, 1.6), 640, 480)?,
            TexturedScene::room(&arc, 2.0, 3.0, &[], texture),
            0.5,
        ),
    ];
    let effects = ImageSettings {
        noise_sigma: 2.0,
        blur_sigma_px: 0.8,
        vignetting: 0.3,
        gain_jitter: 0.05,
        ..ImageSettings::default()
    };
    let frames = frames.max(2);
    let mut out = Vec::new();
    for (name, camera, scene, height_m) in kinds {
        let t0 = Instant::now();
        let renderer = Renderer::new(&camera);
        let setup_ms = t0.elapsed().as_secs_f64() * 1e3;
        let pose = |i: usize| {
            let p = arc[(i * 7) % (arc.len() - 1)];
            let q = arc[(i * 7) % (arc.len() - 1) + 1];
            let phi = -(q[0] - p[0]).atan2(q[1] - p[1]);
            CameraPose::planar(p[0], p[1], phi, height_m)
        };
        let time = |settings: &ImageSettings| {
            let mut ms: Vec<f64> = (0..frames)
                .map(|i| {
                    let t0 = Instant::now();
                    let image = renderer.render(&scene, &pose(i), settings, i as u64);
                    std::hint::black_box(image);
                    t0.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            ms.sort_by(f64::total_cmp);
            let p95 = ms[((ms.len() as f64 * 0.95).ceil() as usize).clamp(1, ms.len()) - 1];
            (ms[ms.len() / 2], p95)
        };
        let cpu0 = process_cpu_ms();
        let (median_ms, p95_ms) = time(&ImageSettings::default());
        let cpu_ms_per_frame = cpu0
            .zip(process_cpu_ms())
            .map(|(a, b)| (b - a) / frames as f64);
        let (with_effects_median_ms, _) = time(&effects);
        out.push(RenderFigure {
            camera: name.into(),
            scene_rects: scene.rects.len(),
            frames,
            median_ms,
            p95_ms,
            with_effects_median_ms,
            cpu_ms_per_frame,
            setup_ms,
        });
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "vpf bench render (640x480, {frames} frames each, {} threads; cpu ms/frame is the \
         process's CPU time per clean frame over all threads, which other load does not inflate)",
        rayon::current_num_threads()
    );
    println!(
        "  {:<30} {:>6} {:>10} {:>8} {:>12} {:>12} {:>9} {:>5}",
        "camera (world)",
        "rects",
        "median ms",
        "p95 ms",
        "+effects ms",
        "cpu ms/frame",
        "setup ms",
        "goal"
    );
    for f in &out {
        println!(
            "  {:<30} {:>6} {:>10.2} {:>8.2} {:>12.2} {:>12} {:>9.1} {:>5}",
            f.camera,
            f.scene_rects,
            f.median_ms,
            f.p95_ms,
            f.with_effects_median_ms,
            f.cpu_ms_per_frame
                .map_or_else(|| "-".into(), |c| format!("{c:.2}")),
            f.setup_ms,
            if f.median_ms <= RENDER_GOAL_MS {
                "met"
            } else {
                "not"
            }
        );
    }
    println!(
        "  goal: a median of at most {RENDER_GOAL_MS} ms per 640x480 frame for each camera kind"
    );
    Ok(())
}
