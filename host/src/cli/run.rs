//! `vpf run`: the simulated world against a real controller on a serial port, in wall-clock
//! time; or, with `--memory` and `--images`, a visual memory replayed on an image sequence
//! against it. Ctrl-C sends `Stop` and waits for the standstill telemetry.

use super::{run_images, BadInput, RunArgs};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use vpf_host::link::SerialLink;
use vpf_host::live::live_loop::LiveOutput;
use vpf_host::live::telemetry_csv::state_name;
use vpf_host::live::{LiveEnd, LiveLoop, LiveProgress};
use vpf_host::sim::output::ensure_dir;
use vpf_host::sim::run::{prepare, RunOptions};
use vpf_host::sim::trajectory::trajectory_csv;

/// Runs `vpf run`. Errors in the arguments, the scenario or the port are [`BadInput`].
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    if args.baud == 0 {
        return Err(BadInput::new("--baud must be a positive number of bits per second").into());
    }
    if let (Some(memory), Some(images)) = (&args.memory, &args.images) {
        return run_images::run(args, memory, images);
    }
    let world = args.route.world(|_| {})?;
    let link = SerialLink::open(&args.port, args.baud).map_err(|e| BadInput::new(&e))?;
    let setup = prepare(
        &world,
        &RunOptions {
            seed: None,
            max_keys: args.route.keys,
            pixel_sigma_px: None,
        },
    )
    .with_context(|| format!("teaching the route of {}", world.scenario.name))?;
    let out_dir = args.route.out_dir(format!("live-{}", world.scenario.name));
    ensure_dir(&out_dir)?;
    let telemetry_path = out_dir.join("telemetry.csv");
    let telemetry_file = std::fs::File::create(&telemetry_path)
        .with_context(|| format!("creating {}", telemetry_path.display()))?;

    let stop = stop_on_ctrl_c()?;
    let mut live = LiveLoop::new(&world, &setup, link)?;
    live.log_telemetry(Box::new(std::io::BufWriter::new(telemetry_file)))?;
    let last_key = setup.memory.keys.len().saturating_sub(1) as u64;
    let bar = progress_bar(last_key);
    eprintln!(
        "vpf run: {} on {} at {} baud, {} key images; Ctrl-C stops the robot",
        world.scenario.name,
        args.port,
        args.baud,
        last_key + 1
    );
    let end = live.run(&stop, |p| show(&bar, p));
    bar.finish();
    let out = live.finish(end?)?;
    write_outputs(&out_dir, &out)?;
    report(&out, &out_dir);
    Ok(())
}

/// A flag that turns true on Ctrl-C.
pub fn stop_on_ctrl_c() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C handler")?;
    Ok(stop)
}

/// The progress bar over the key images up to `last_key`.
pub fn progress_bar(last_key: u64) -> ProgressBar {
    let bar = ProgressBar::new(last_key);
    if let Ok(style) = ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {msg}") {
        bar.set_style(style);
    }
    bar
}

/// How a run ended, in words.
pub fn end_text(end: LiveEnd) -> &'static str {
    match end {
        LiveEnd::Finished => "finished",
        LiveEnd::StoppedOnRequest => "stopped on request (standstill reported)",
        LiveEnd::StoppedByController => "stopped by the controller",
        LiveEnd::TimeUp => "time limit reached",
        LiveEnd::ImagesEnded => "the images ended (Stop sent, standstill reported)",
    }
}

/// The progress line: key k of n, v, omega, inliers, state.
pub fn show(bar: &ProgressBar, p: &LiveProgress) {
    bar.set_position(u64::from(p.target_index.saturating_sub(1)));
    bar.set_message(format!(
        "key {}/{}  v {:.2} m/s  omega {:+.3} rad/s  inliers {}  {}{}",
        p.target_index,
        p.last_key,
        p.v_mps,
        p.omega_radps,
        p.inliers,
        p.state.map_or("waiting", state_name),
        if p.faults != 0 {
            format!("  faults {:#06x}", p.faults)
        } else {
            String::new()
        }
    ));
}

fn write_outputs(dir: &std::path::Path, out: &LiveOutput) -> anyhow::Result<()> {
    let traj = dir.join("trajectory.csv");
    std::fs::write(&traj, trajectory_csv(&out.records))
        .with_context(|| format!("writing {}", traj.display()))?;
    let summary = dir.join("summary.json");
    std::fs::write(&summary, serde_json::to_string_pretty(&out.summary)?)
        .with_context(|| format!("writing {}", summary.display()))?;
    Ok(())
}

fn report(out: &LiveOutput, dir: &std::path::Path) {
    let s = &out.summary;
    let how = end_text(s.end);
    eprintln!(
        "{}: {how}; {}/{} key images reached, {:.1} s, mean position error {:.3} m, {} telemetry \
         frames, {} dropped",
        s.scenario,
        s.key_images_reached,
        s.key_images_total,
        s.duration_s,
        s.mean_position_error_m,
        s.telemetry_frames,
        s.frames_dropped
    );
    if !s.faults.is_empty() {
        eprintln!("  faults: {}", s.faults.join(", "));
    }
    eprintln!(
        "  wrote {}/{{telemetry.csv,trajectory.csv,summary.json}}",
        dir.display()
    );
}
