//! One closed-loop run on a simulated microsecond clock: the set-up (key images taught along
//! the path, the plan) and then the [`ClosedLoop`]: camera frames at their rate, rendered from
//! the true pose, the host estimator, measurement frames over the [`SimLink`] to the MCU (the
//! real firmware [`Node`](vpf_firmware::Node) on a board with motors and encoders) ticking at its own rate, wheel commands into the plant.
//!
//! Every random choice comes from the run's seed, one ChaCha8 stream per purpose, so a run is
//! reproducible and changing one source (say the pixel noise) leaves the others (the key spacing)
//! unchanged.
//!
//! [`SimLink`]: crate::link::SimLink

use super::closed_loop::{ClosedLoop, Flow};
use super::error::SimError;
use super::mcu::Mcu;
use super::measure::{EstimatorConfig, DEFAULT_MIN_ABS_F2};
use super::metrics::{Metrics, TickRecord};
use super::pixels::PixelSetup;
use super::plant::Plant;
use super::pose::Pose;
use super::record_stream::{RecordStream, TrajectoryWriter};
pub use super::recorder::SwitchEvent;
use super::scenario::Scenario;
use super::sim_board::SimBoard;
use super::teach::{teach, Memory, OdometryReading, TeachDrive};
use super::vision_faults::VisionFaults;
pub use super::world::World;
use crate::geometry::{EstimatorKind, MeasurementOptions};
use crate::link::SimLinkConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vpf_firmware::law::speed_mps;
use vpf_protocol::{ControlParams, Segment};

// The seed streams of a run, one per random purpose (ChaCha8 stream numbers on the run's seed).
// Every stream number a run uses is here; no two purposes share one.

/// Seed stream of the key spacing (where the key images are taken).
pub const STREAM_KEYS: u64 = 1;
/// Seed stream of the key images' pixel noise.
pub const STREAM_KEY_NOISE: u64 = 2;
/// Seed stream of the current images' pixel noise.
pub const STREAM_FRAME_NOISE: u64 = 3;
/// Seed stream of the plant's wheel noise.
pub const STREAM_WHEEL_NOISE: u64 = 4;
/// Seed stream of the teach odometry's noise.
pub const STREAM_ODOMETRY: u64 = 5;
/// Seed stream of the simulated link's host -> MCU faults.
pub const STREAM_LINK_HOST_TO_MCU: u64 = 6;
/// Seed stream of the simulated link's MCU -> host faults.
pub const STREAM_LINK_MCU_TO_HOST: u64 = 7;
/// Seed stream of the vision faults: which scene points a stretch hides, which a drop keeps.
pub const STREAM_VISION_FAULTS: u64 = 8;
/// Seed stream of the simulated link's host -> MCU burst errors (the burst chain and the faults
/// inside bursts).
pub const STREAM_LINK_BURST_HOST_TO_MCU: u64 = 9;
/// Seed stream of the simulated link's MCU -> host burst errors.
pub const STREAM_LINK_BURST_MCU_TO_HOST: u64 = 10;

/// Simulated time allowed for the session set-up on top of the route's limit [s].
const SETUP_ALLOWANCE_S: f64 = 5.0;
/// Conditioning below which an estimate is flagged degenerate (only truly singular fits).
const MIN_CONDITIONING: f64 = 1e-9;

/// Per-run overrides.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Seed (default: the scenario's).
    pub seed: Option<u64>,
    /// Use only the first keys (a shortened run).
    pub max_keys: Option<usize>,
    /// Pixel noise of current and key images (a sweep level); an explicit key noise stays.
    pub pixel_sigma_px: Option<f64>,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// The summary.
    pub metrics: Metrics,
    /// Closest approach of the robot to each key image, key 0 first [m].
    pub key_closest_m: Vec<f64>,
    /// Arc length of each key image [m].
    pub key_s_m: Vec<f64>,
    /// One record per controller tick while running.
    pub records: Vec<TickRecord>,
    /// The key images' poses.
    pub key_poses: Vec<Pose>,
    /// The plan.
    pub segments: Vec<Segment>,
    /// The teach odometry's reading at each key image, key 0 first.
    pub key_odometry: Vec<OdometryReading>,
    /// Every switch, in order.
    pub switches: Vec<SwitchEvent>,
    /// The records the plots draw: at most [`super::record_stream::PLOT_POINTS`] of them, evenly spread over the run
    /// (all of a short run).
    pub plot_series: Vec<TickRecord>,
    /// Where `trajectory.csv` was written as the run went ([`run_streaming`]), or why writing
    /// it failed; `None` when the records were kept in `records` instead.
    pub trajectory: Option<Result<std::path::PathBuf, String>>,
    /// One row per camera frame of a pixels run (`frames.csv`); empty in the points mode.
    pub frames: Vec<super::frame_log::FrameRow>,
}

/// Everything a run fixes before the loop starts: the seed, the taught memory and plan, the
/// controller parameters, the estimator, the noise and the time limit.
#[derive(Clone, Debug)]
pub struct RunSetup {
    /// Seed of the run.
    pub seed: u64,
    /// The key images and the plan.
    pub memory: Memory,
    /// The controller parameters sent in Configure.
    pub params: ControlParams,
    /// The host estimator.
    pub estimator: EstimatorConfig,
    /// Pixel noise of the current images [px].
    pub pixel_sigma_px: f64,
    /// Camera height above the rotation axis [m].
    pub camera_height_m: f64,
    /// The simulated serial link.
    pub link: SimLinkConfig,
    /// The run ends at this simulated time at the latest [us].
    pub limit_us: u64,
    /// What the camera does not see, and when.
    pub vision_faults: VisionFaults,
    /// The pixels mode's memory, estimator and start (`None` in the points mode).
    pub pixels: Option<PixelSetup>,
}

impl RunSetup {
    /// The stream of the current images' pixel noise.
    pub fn frame_rng(&self) -> ChaCha8Rng {
        stream(self.seed, STREAM_FRAME_NOISE)
    }

    /// The segments the host streams: the plan from the key the replay starts at (the whole
    /// plan in the points mode).
    pub fn session_segments(&self) -> Vec<Segment> {
        let start = self.pixels.as_ref().map_or(0, |p| p.start_key);
        self.memory
            .segments
            .iter()
            .filter(|s| usize::from(s.index) > start)
            .copied()
            .collect()
    }

    /// The robot at the scenario's start pose, with its own wheel-noise stream.
    pub fn plant(&self, world: &World) -> Plant {
        Plant::new(
            world.start,
            world.robot.wheels,
            world.robot.actuators,
            &world.scenario.motor,
            stream(self.seed, STREAM_WHEEL_NOISE),
        )
    }
}

/// The stream `s` of the run's `seed` (the streams are the `STREAM_*` constants).
pub fn stream(seed: u64, s: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(s);
    r
}

/// Nominal duration of the route: each key spacing at the speed (16) of its segment [s].
pub fn nominal_duration_s(params: &ControlParams, memory: &Memory) -> f64 {
    memory
        .segments
        .iter()
        .map(|seg| {
            let i = usize::from(seg.index);
            let spacing = memory.keys[i].s_m - memory.keys[i - 1].s_m;
            let v = f64::from(speed_mps(
                params.v_min_mps,
                params.v_max_mps,
                params.d_min_m,
                params.sigma,
                seg.m_ki,
            ));
            spacing / v.max(1e-3)
        })
        .sum()
}

/// Options of the TT and EG estimators of a scenario.
fn estimator_options(scenario: &Scenario) -> (MeasurementOptions, MeasurementOptions) {
    let opts = |full: bool| MeasurementOptions {
        estimator: if full {
            EstimatorKind::Full
        } else {
            EstimatorKind::Planar
        },
        ransac: scenario
            .estimator
            .ransac
            .then(|| MeasurementOptions::robust().ransac)
            .flatten(),
    };
    (
        opts(scenario.estimator.full_tensor),
        opts(scenario.estimator.full_essential),
    )
}

/// The set-up of one run of `world`: key images taught along the path and the plan. Fails when
/// the plan cannot be built (for instance a segment whose key images share too few points).
pub fn prepare(world: &World, opts: &RunOptions) -> Result<RunSetup, SimError> {
    let sc = &world.scenario;
    let seed = opts.seed.unwrap_or(sc.seed);
    let sigma_px = opts.pixel_sigma_px.unwrap_or(sc.noise.pixel_sigma_px);
    let key_sigma_px = sc.noise.key_pixel_sigma_px.unwrap_or(sigma_px);
    let camera_height_m = sc.camera.height_m.unwrap_or(0.0);
    let (tt, eg) = estimator_options(sc);
    let count = opts
        .max_keys
        .map_or(sc.keys.count, |k| k.min(sc.keys.count));
    let (memory, pixels) = if world.pixels.is_some() {
        let (memory, pixels) = super::pixel_setup::prepare(world, seed, opts.max_keys, &eg)?;
        (memory, Some(pixels))
    } else {
        (
            teach_points(world, seed, count, key_sigma_px, camera_height_m, &tt, &eg)?,
            None,
        )
    };
    let params = world.control_params(&memory)?;
    let nominal_s = nominal_duration_s(&params, &memory);
    let limit_s = if sc.time_limit_s > 0.0 {
        sc.time_limit_s
    } else {
        2.0 * nominal_s
    } + SETUP_ALLOWANCE_S;
    let vision_faults = VisionFaults::build(
        &sc.vision_faults,
        &sc.origin,
        world.scene.mask_size(),
        &mut stream(seed, STREAM_VISION_FAULTS),
    )?;
    let points_estimator = EstimatorConfig {
        kind: params.kind,
        tt,
        eg,
        min_conditioning: MIN_CONDITIONING,
        min_inliers: sc.estimator.min_inliers,
        min_abs_f2: DEFAULT_MIN_ABS_F2,
        min_parallax_rad: sc.estimator.min_parallax_rad,
    };
    Ok(RunSetup {
        seed,
        estimator: pixels.as_ref().map_or(points_estimator, |p| p.estimator),
        memory,
        params,
        pixel_sigma_px: sigma_px,
        camera_height_m,
        link: SimLinkConfig {
            seed,
            ..world.link.clone()
        },
        limit_us: (limit_s * 1e6) as u64,
        vision_faults,
        pixels,
    })
}

/// The points-mode teach phase: key images placed along the path and rendered from the scene.
fn teach_points(
    world: &World,
    seed: u64,
    count: usize,
    key_sigma_px: f64,
    camera_height_m: f64,
    tt: &MeasurementOptions,
    eg: &MeasurementOptions,
) -> Result<Memory, SimError> {
    let sc = &world.scenario;
    let key_s = world.path.key_positions(
        &mut stream(seed, STREAM_KEYS),
        sc.keys.min_spacing_m,
        sc.keys.max_spacing_m,
        count,
    )?;
    let drive = TeachDrive {
        path: &world.path,
        scene: &world.scene,
        camera: &world.camera,
        camera_height_m,
        key_s_m: &key_s,
        key_sigma_px,
        odometry: world.odometry,
    };
    teach(
        &drive,
        tt,
        eg,
        &mut stream(seed, STREAM_KEY_NOISE),
        &mut stream(seed, STREAM_ODOMETRY),
    )
}

/// Runs the closed loop of `setup` with `mcu` behind the link.
pub fn run_prepared<M: Mcu>(
    world: &World,
    setup: &RunSetup,
    mcu: M,
) -> Result<RunOutput, SimError> {
    run_prepared_with_progress(world, setup, mcu, &mut |_| {})
}

/// Simulated time between two calls of a run's progress callback [us].
const PROGRESS_EVERY_US: u64 = 1_000_000;

/// Runs the closed loop like [`run_prepared`], calling `progress` with the simulated time [us]
/// about once per simulated second (for a progress bar on long runs).
pub fn run_prepared_with_progress<M: Mcu>(
    world: &World,
    setup: &RunSetup,
    mcu: M,
    progress: &mut dyn FnMut(u64),
) -> Result<RunOutput, SimError> {
    let started = std::time::Instant::now();
    let mut closed_loop = ClosedLoop::new(world, setup, mcu)?;
    let mut next_report_us = 0;
    let end = loop {
        let now_us = closed_loop.next_event_us();
        if now_us >= next_report_us {
            progress(now_us);
            next_report_us = now_us + PROGRESS_EVERY_US;
        }
        match closed_loop.step()? {
            Flow::Continue => {}
            end => break end,
        }
    };
    let mut out = closed_loop.finish(end == Flow::Finished);
    out.metrics.resources = super::resource_metrics::ResourceMetrics::measure(
        started.elapsed(),
        out.metrics.distance_m,
    );
    Ok(out)
}

/// Runs the scenario of `world` once, the firmware [`Node`] on the simulated board as the MCU.
pub fn run(world: &World, opts: &RunOptions) -> Result<RunOutput, SimError> {
    let setup = prepare(world, opts)?;
    run_prepared(world, &setup, SimBoard::new(&world.scenario.motor))
}

/// Runs the scenario of `world` once like [`run`], streaming its tick records instead of keeping
/// them: `trajectory.csv` is written into `dir` as the run goes, the tick figures of the
/// metrics are computed online and the plots get a decimated series, so host memory does not
/// grow with the route (`records` of the output is empty).
pub fn run_streaming(
    world: &World,
    opts: &RunOptions,
    dir: &std::path::Path,
) -> Result<RunOutput, SimError> {
    let setup = prepare(world, opts)?;
    super::output::ensure_dir(dir)?;
    let trajectory = TrajectoryWriter::create(&dir.join(super::output::TRAJECTORY_FILE))?;
    let started = std::time::Instant::now();
    let mut closed_loop = ClosedLoop::new(world, &setup, SimBoard::new(&world.scenario.motor))?;
    let sc = &world.scenario;
    closed_loop.stream_records(RecordStream::new(
        1.0 / f64::from(sc.rates.controller_hz.max(1)),
        sc.metrics.switch_window_s,
        sc.metrics.settled_from_key,
        Some(trajectory),
    ));
    let end = closed_loop.run_to_end()?;
    let mut out = closed_loop.finish(end == Flow::Finished);
    if let Some(Err(reason)) = &out.trajectory {
        return Err(SimError::Io {
            path: dir
                .join(super::output::TRAJECTORY_FILE)
                .display()
                .to_string(),
            source: std::io::Error::other(reason.clone()),
        });
    }
    out.metrics.resources = super::resource_metrics::ResourceMetrics::measure(
        started.elapsed(),
        out.metrics.distance_m,
    );
    Ok(out)
}
