//! `vpf render`: the teach drive of a scenario rendered as PNG frames, with their true poses.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use vpf_host::sim::run::World;
use vpf_host::sim::scenario::Scenario;
use vpf_host::vision::render::{CameraPose, Renderer};

use super::BadInput;

/// Arguments of `vpf render`.
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct RenderArgs {
    /// A built-in scenario name (see `vpf scenarios`) or a TOML file.
    #[arg(long)]
    pub scenario: String,
    /// Output directory (default: out/render-<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Distance between two frames along the path [m] (default: the scenario's
    /// `world.frame_step_m`).
    #[arg(long)]
    pub step_m: Option<f64>,
    /// Render only the first N frames.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Seed of the image effects (default: the scenario's `world.image.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// One frame of the teach drive: its arc length and true robot pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeachFrame {
    /// Arc length along the path [m].
    pub s_m: f64,
    /// x, y [m] and heading [rad] of the robot.
    pub pose: [f64; 3],
}

/// The frames of a drive along `length_m` every `step_m`, the last at the path's end, at most `limit`.
pub fn frame_positions(length_m: f64, step_m: f64, limit: Option<usize>) -> Vec<f64> {
    let n = (length_m / step_m).floor() as usize;
    let mut s: Vec<f64> = (0..=n).map(|k| k as f64 * step_m).collect();
    if length_m - n as f64 * step_m > 1e-9 {
        s.push(length_m);
    }
    if let Some(limit) = limit {
        s.truncate(limit);
    }
    s
}

/// The checked arguments and scenario, built into the world and the frames to render.
fn prepare(args: &RenderArgs) -> Result<(World, Vec<TeachFrame>), BadInput> {
    if let Some(step) = args.step_m {
        if !(step.is_finite() && step > 0.0) {
            return Err(BadInput::new(format!("--step-m = {step} must be > 0")));
        }
    }
    if args.frames == Some(0) {
        return Err(BadInput::new("--frames must be at least 1"));
    }
    let (mut scenario, base) = Scenario::load(&args.scenario).map_err(BadInput::new)?;
    if let Some(seed) = args.seed {
        scenario.world.image.seed = seed;
    }
    let world = World::build(&scenario, &base).map_err(BadInput::new)?;
    let step = args.step_m.unwrap_or(scenario.world.frame_step_m);
    let frames = frame_positions(world.path.length_m(), step, args.frames)
        .into_iter()
        .map(|s_m| {
            let p = world.path.pose_at(s_m);
            TeachFrame {
                s_m,
                pose: [p.x_m, p.y_m, p.phi_rad],
            }
        })
        .collect();
    Ok((world, frames))
}

/// Runs `vpf render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let (world, frames) = prepare(args)?;
    let origin = world.scenario.origin.clone();
    let scene = world
        .scenario
        .world
        .build(&origin, &world.path, &world.camera)
        .map_err(BadInput::new)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("render-{}", world.scenario.name)));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let height_m = world.scenario.camera.height_m.unwrap_or(0.0);
    let settings = world.scenario.world.image;
    let renderer = Renderer::new(&world.camera);
    let bar = ProgressBar::new(frames.len() as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} frames")
    {
        bar.set_style(style);
    }
    let poses_path = out.join("poses.csv");
    let mut poses = std::io::BufWriter::new(
        std::fs::File::create(&poses_path)
            .with_context(|| format!("creating {}", poses_path.display()))?,
    );
    writeln!(poses, "frame,file,s_m,x_m,y_m,phi_rad,camera_height_m")?;
    for (k, f) in frames.iter().enumerate() {
        let pose = CameraPose::planar(f.pose[0], f.pose[1], f.pose[2], height_m);
        let image = renderer.render(&scene, &pose, &settings, k as u64);
        let name = format!("frame_{k:06}.png");
        image
            .save(out.join(&name))
            .with_context(|| format!("writing {}", out.join(&name).display()))?;
        writeln!(
            poses,
            "{k},{name},{:.6},{:.6},{:.6},{:.9},{height_m}",
            f.s_m, f.pose[0], f.pose[1], f.pose[2]
        )?;
        bar.inc(1);
    }
    poses.flush()?;
    bar.finish_and_clear();
    write_calibration(&out, &world)?;
    println!(
        "vpf render: {} frames of {} ({}x{}, {:?} world, {} surfaces) -> {}",
        frames.len(),
        world.scenario.name,
        world.camera.width_px(),
        world.camera.height_px(),
        world.scenario.world.preset_for(&world.camera),
        scene.rects.len(),
        out.display()
    );
    Ok(())
}

/// Writes the camera of the frames as `calibration.toml` (the project's calibration format).
fn write_calibration(out: &Path, world: &World) -> anyhow::Result<()> {
    let path = out.join("calibration.toml");
    let text = vpf_host::camera::calib::to_toml(&world.camera)?;
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use vpf_host::sim::render::world_to_canonical;
    use vpf_host::sim::Pose;

    fn args(scenario: &str) -> RenderArgs {
        RenderArgs {
            scenario: scenario.into(),
            out: None,
            step_m: None,
            frames: None,
            seed: None,
        }
    }

    #[test]
    fn frames_cover_the_path_every_step() {
        assert_eq!(frame_positions(1.0, 0.5, None), vec![0.0, 0.5, 1.0]);
        assert_eq!(frame_positions(1.2, 0.5, None), vec![0.0, 0.5, 1.0, 1.2]);
        assert_eq!(frame_positions(1.2, 0.5, Some(2)), vec![0.0, 0.5]);
    }

    #[test]
    fn the_camera_pose_matches_the_simulators_frame() {
        let pose = Pose::new(1.5, -2.0, 0.7);
        let cam = CameraPose::planar(pose.x_m, pose.y_m, pose.phi_rad, 0.4);
        for p in [[3.0, 1.0, 2.0], [-1.0, 0.5, 0.0], [1.5, -1.0, 5.0]] {
            let sim = world_to_canonical(&pose, 0.4, &p);
            let ours = cam.canonical_ray_to(&nalgebra::Vector3::from(p));
            assert!((sim - ours).norm() < 1e-12, "{sim} {ours}");
        }
    }

    #[test]
    fn bad_arguments_name_the_argument() {
        let e = prepare(&RenderArgs {
            step_m: Some(-1.0),
            ..args("paper-6.2-rt")
        })
        .unwrap_err();
        assert!(e.to_string().contains("--step-m"), "{e}");
        let e = prepare(&RenderArgs {
            frames: Some(0),
            ..args("paper-6.2-rt")
        })
        .unwrap_err();
        assert!(e.to_string().contains("--frames"), "{e}");
        let e = prepare(&args("no-such-scenario")).unwrap_err();
        assert!(e.to_string().contains("neither a built-in"), "{e}");
        let bad = std::env::temp_dir().join(format!("vpf-render-bad-{}.toml", std::process::id()));
        std::fs::write(
            &bad,
            "base = \"paper-6.2-rt\"\n[world]\nceiling_height_m = -2.0\n",
        )
        .unwrap();
        let e = prepare(&args(&bad.display().to_string())).unwrap_err();
        assert!(e.to_string().contains("world.ceiling_height_m"), "{e}");
        std::fs::write(
            &bad,
            "base = \"paper-6.2-rt\"\n[world.image]\nvignetting = 2.0\n",
        )
        .unwrap();
        let e = prepare(&args(&bad.display().to_string())).unwrap_err();
        assert!(e.to_string().contains("world.image.vignetting"), "{e}");
        std::fs::remove_file(&bad).ok();
    }

    #[test]
    fn a_short_render_writes_frames_poses_and_the_calibration() {
        let dir = std::env::temp_dir().join(format!("vpf-render-{}", std::process::id()));
        let a = RenderArgs {
            out: Some(dir.clone()),
            frames: Some(3),
            step_m: Some(0.2),
            ..args("paper-6.2-rt")
        };
        run(&a).unwrap();
        let poses = std::fs::read_to_string(dir.join("poses.csv")).unwrap();
        let lines: Vec<&str> = poses.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(
            lines[2].starts_with("1,frame_000001.png,0.200000,"),
            "{}",
            lines[2]
        );
        let img = image::open(dir.join("frame_000002.png"))
            .unwrap()
            .to_luma8();
        assert_eq!((img.width(), img.height()), (1024, 768));
        let calib = std::fs::read_to_string(dir.join("calibration.toml")).unwrap();
        let cam = vpf_host::camera::calib::read_str(&calib, "calibration.toml").unwrap();
        assert_eq!(cam.config.intrinsics.alpha_x, 950.0);
        assert_eq!(cam.config.mounting, vpf_host::camera::Mounting::Up);
        std::fs::remove_dir_all(&dir).ok();
    }
}
