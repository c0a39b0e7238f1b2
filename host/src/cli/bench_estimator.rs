//! `vpf bench estimator`: the image front end's time per frame and per stage (corners, pyramid,
//! tracking, RANSAC, total) on rendered 640x480 frames, median and p95; each frame's pyramid is
//! built once, as along a live sequence. The frames are written as
//! PNG with the camera (`camera.json`) and our figures (`ours.json`), so `bench/opencv_compare.py`
//! runs OpenCV's equivalent pipeline on the same files and prints the ratio.

use anyhow::Context;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use vpf_host::camera::{Camera, CameraIntrinsics};
use vpf_host::geometry::EstimatorKind;
use vpf_host::vision::corners::{detect_corners, CornerOptions};
use vpf_host::vision::frontend::{measure_pixels, pixel_estimator_config, PixelTriplets};
use vpf_host::vision::lk::{track, LkOptions};
use vpf_host::vision::pyramid::{Pyramid, DEFAULT_LEVELS};
use vpf_host::vision::render::{
    BoxSpec, CameraPose, ImageSettings, Renderer, Texture, TexturedScene,
};
use vpf_protocol::MeasurementKind;

/// Arguments of `vpf bench estimator`.
#[derive(clap::Args, Debug)]
pub struct EstimatorBenchArgs {
    /// Frames rendered (pairs measured: one fewer).
    #[arg(long, default_value_t = 40)]
    pub frames: usize,
    /// Directory for the frames, camera.json and ours.json (default: a temporary directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Median and 95th percentile of one stage [ms].
#[derive(Serialize, Debug)]
struct Stage {
    name: &'static str,
    median_ms: f64,
    p95_ms: f64,
}

/// What the bench prints and writes to ours.json.
#[derive(Serialize, Debug)]
struct Report {
    frames_dir: String,
    pairs: usize,
    median_tracked_points: usize,
    min_tracked_points: usize,
    stages: Vec<Stage>,
}

fn stage(name: &'static str, mut v: Vec<f64>) -> Stage {
    v.sort_by(f64::total_cmp);
    let at = |f: f64| {
        v.get(((v.len().saturating_sub(1)) as f64 * f).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    Stage {
        name,
        median_ms: at(0.5),
        p95_ms: at(0.95),
    }
}

/// The bench's world: a textured room 2 m around the drive with two boxes in view, and the
/// camera's height [m].
fn bench_world() -> (TexturedScene, f64) {
    let boxes = [
        BoxSpec {
            centre_m: [0.9, 0.5],
            size_m: [0.6, 0.6, 0.9],
            yaw_rad: 0.4,
        },
        BoxSpec {
            centre_m: [-1.0, 1.2],
            size_m: [0.8, 0.5, 1.2],
            yaw_rad: -0.2,
        },
    ];
    let route = [[0.0, -3.5], [0.0, 1.5]];
    (
        TexturedScene::room(&route, 2.0, 2.5, &boxes, Texture::default()),
        0.4,
    )
}

/// Runs the bench.
pub fn run(args: &EstimatorBenchArgs) -> anyhow::Result<()> {
    let dir = args.out.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("vpf-bench-estimator-{}", std::process::id()))
    });
    std::fs::create_dir_all(&dir).with_context(|| format!("{}", dir.display()))?;
    let k = CameraIntrinsics::new(400.0, 400.0, 319.5, 239.5, 0.0);
    let camera = Camera::perspective_forward(k, 640, 480)?;
    let (scene, height_m) = bench_world();
    let renderer = Renderer::new(&camera);
    let settings = ImageSettings {
        noise_sigma: 1.0,
        ..ImageSettings::default()
    };
    let n = args.frames.max(2);
    let mut frames = Vec::with_capacity(n);
    for i in 0..n {
        // A slow forward drive with a gentle weave, about 3 cm and 0.6 degrees between frames.
        let s = i as f64;
        let pose = CameraPose::planar(
            0.2 * (s * 0.08).sin(),
            -3.0 + 0.03 * s,
            0.1 * (s * 0.05).sin(),
            height_m,
        );
        let img = renderer.render(&scene, &pose, &settings, i as u64);
        let path = dir.join(format!("frame_{i:04}.png"));
        img.save(&path)
            .with_context(|| format!("{}", path.display()))?;
        // Benchmark what is read back from disk, as OpenCV will.
        frames.push(
            image::open(&path)
                .with_context(|| format!("{}", path.display()))?
                .into_luma8(),
        );
    }
    let cam_json = serde_json::json!({ "fx": k.alpha_x, "fy": k.alpha_y, "cx": k.u0, "cy": k.v0, "width": 640, "height": 480 });
    std::fs::write(dir.join("camera.json"), cam_json.to_string())?;
    let corners_opts = CornerOptions {
        max_corners: 300,
        ..CornerOptions::default()
    };
    let lk = LkOptions::default();
    let cfg = pixel_estimator_config(&camera, MeasurementKind::Eg, EstimatorKind::Planar);
    let (mut t_corners, mut t_pyr, mut t_track, mut t_ransac, mut t_total) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut tracked = Vec::new();
    // One warm-up pass, then the measured one. As along a live sequence, each frame's pyramid is
    // built once and serves as the next pair's first.
    for pass in 0..2 {
        let mut last: Option<Pyramid> = None;
        for pair in frames.windows(2) {
            let t0 = Instant::now();
            let corners = detect_corners(&pair[0], &corners_opts, &[]);
            let t1 = Instant::now();
            let a = last
                .take()
                .unwrap_or_else(|| Pyramid::build(&pair[0], DEFAULT_LEVELS));
            let b = Pyramid::build(&pair[1], DEFAULT_LEVELS);
            let t2 = Instant::now();
            let moved = track(&a, &b, &corners, None, &lk)?;
            let t3 = Instant::now();
            let mut px = PixelTriplets::default();
            for (p, q) in corners.iter().zip(&moved) {
                if let Some(q) = q {
                    px.target.push(*p);
                    px.previous.push(*p);
                    px.current.push(*q);
                }
            }
            let est = measure_pixels(&camera, &cfg, 1, &px);
            let t4 = Instant::now();
            last = Some(b);
            if pass == 1 {
                let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
                t_corners.push(ms(t0, t1));
                t_pyr.push(ms(t1, t2));
                t_track.push(ms(t2, t3));
                t_ransac.push(ms(t3, t4));
                t_total.push(ms(t0, t4));
                tracked.push(px.len());
                std::hint::black_box(est);
            }
        }
    }
    tracked.sort_unstable();
    let report = Report {
        frames_dir: dir.display().to_string(),
        pairs: tracked.len(),
        median_tracked_points: tracked.get(tracked.len() / 2).copied().unwrap_or(0),
        min_tracked_points: tracked.first().copied().unwrap_or(0),
        stages: vec![
            stage("corners", t_corners),
            stage("pyramid", t_pyr),
            stage("tracking", t_track),
            stage("ransac", t_ransac),
            stage("total", t_total),
        ],
    };
    std::fs::write(
        dir.join("ours.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{} frame pairs of 640x480 in {}, tracked points median {} (min {})",
            report.pairs,
            report.frames_dir,
            report.median_tracked_points,
            report.min_tracked_points
        );
        println!("{:<10} {:>10} {:>10}", "stage", "median ms", "p95 ms");
        for s in &report.stages {
            println!("{:<10} {:>10.3} {:>10.3}", s.name, s.median_ms, s.p95_ms);
        }
        println!(
            "OpenCV on the same frames: python3 bench/opencv_compare.py {}",
            report.frames_dir
        );
    }
    Ok(())
}
