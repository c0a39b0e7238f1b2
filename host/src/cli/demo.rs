//! `vpf demo`: the paper's 6.2 set-up with FF+RT and the project's extensions (`vpf-6.2-ffrtw`),
//! a whole route, with a short table of results.

use anyhow::Context;
use vpf_host::sim::output::write_run;
use vpf_host::sim::run::{run as run_once, RunOptions, World};
use vpf_host::sim::scenario::Scenario;

/// The scenario the demo runs.
const DEMO_SCENARIO: &str = "vpf-6.2-ffrtw";

/// Why the demo is not the replay from pixels (`paper-6.2-pixels`): measured, release build.
const WHY_NOT_PIXELS: &str = "the replay from rendered images (paper-6.2-pixels) completes its \
    route but takes more than two minutes here (102-657 s wall per run, release, 2 cores shared \
    with other jobs: about 1,700 frames of 640x480 rendered and tracked, and 1,100 teach frames), \
    so the demo keeps the points simulator; run it with `vpf sim --scenario paper-6.2-pixels`";

/// Runs the demo into `out`.
pub fn run(out: &std::path::Path) -> anyhow::Result<()> {
    let scenario = Scenario::builtin(DEMO_SCENARIO)
        .context("the demo scenario is missing from the built-ins")??;
    let world = World::build(&scenario, std::path::Path::new("."))?;
    let started = std::time::Instant::now();
    let r = run_once(&world, &RunOptions::default())?;
    let wall = started.elapsed().as_secs_f64();
    let files = write_run(out, &world, &r)
        .with_context(|| format!("writing the outputs into {}", out.display()))?;
    let m = &r.metrics;
    println!("vpf demo: {} ({})", m.scenario, scenario.description);
    println!("  ({WHY_NOT_PIXELS})");
    println!("  {:<34} {}", "completed", m.completed);
    println!(
        "  {:<34} {}/{}",
        "key images reached", m.key_images_reached, m.key_images_total
    );
    println!("  {:<34} {:.1} s", "duration (simulated)", m.duration_s);
    println!("  {:<34} {:.1} m", "distance", m.distance_m);
    println!(
        "  {:<34} {:.3} m (max {:.3} m)",
        "mean position error", m.mean_position_error_m, m.max_position_error_m
    );
    println!(
        "  {:<34} {:.2} deg (max {:.2} deg)",
        "mean angular error",
        m.mean_angular_error_rad.to_degrees(),
        m.max_angular_error_rad.to_degrees()
    );
    println!(
        "  {:<34} {:.2} px",
        "mean image error", m.mean_image_error_px
    );
    println!(
        "  {:<34} {:.4} rad/s (at switches {:.4}, rms {:.4})",
        "max law omega step per tick",
        m.max_law_omega_step_radps,
        m.max_law_omega_step_at_switch_radps,
        m.rms_law_omega_step_radps
    );
    println!(
        "  {:<34} {:.4} rad/s (at switches {:.4})",
        "max wheel omega step per tick",
        m.max_wheel_omega_step_radps,
        m.max_wheel_omega_step_at_switch_radps
    );
    println!(
        "  {:<34} {:.3} m",
        "final distance to the last key", m.final_distance_to_last_key_m
    );
    println!(
        "  {:<34} {} of {} ({} invalid, {} lost on the link, {} rejected)",
        "frames dropped",
        m.frames_dropped,
        m.frames,
        m.frames_invalid,
        m.frames_lost_on_link,
        m.frames_rejected_by_controller
    );
    println!("  {:<34} {:.2} s", "wall time", wall);
    println!("  outputs:");
    for f in files {
        println!("    {}", f.display());
    }
    Ok(())
}
