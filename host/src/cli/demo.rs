//! `vpf demo`: a whole route replayed from rendered images (`paper-6.2-pixels`: the paper's 6.2
//! loop under a textured ceiling, the visual memory taught from the rendered teach drive, TT by
//! RANSAC on tracked features, RT), with a short table of results; `--points` runs the points
//! simulator's `vpf-6.2-ffrtw` instead.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use vpf_host::sim::output::write_run;
use vpf_host::sim::run::{
    nominal_duration_s, prepare, run_prepared_with_progress, RunOptions, World,
};
use vpf_host::sim::scenario::Scenario;
use vpf_host::sim::sim_board::SimBoard;

/// The scenario the demo runs: the replay from pixels. Measured here (release, seed 1): about
/// 65 s of wall time on two idle cores for 162 s of simulated route, under the two minutes that
/// make it the demo.
const DEMO_SCENARIO: &str = "paper-6.2-pixels";

/// The scenario of `vpf demo --points`: the 6.2 set-up with FF+RT and the project's extensions.
const POINTS_SCENARIO: &str = "vpf-6.2-ffrtw";

/// Runs the demo into `out` (the points simulator's scenario with `points`).
pub fn run(out: &std::path::Path, points: bool) -> anyhow::Result<()> {
    let name = if points {
        POINTS_SCENARIO
    } else {
        DEMO_SCENARIO
    };
    let scenario =
        Scenario::builtin(name).context("the demo scenario is missing from the built-ins")??;
    let world = World::build(&scenario, std::path::Path::new("."))?;
    let started = std::time::Instant::now();
    let spinner = ProgressBar::new_spinner();
    spinner.set_message(if world.pixels.is_some() {
        "teaching the visual memory from the rendered teach drive"
    } else {
        "teaching the key images"
    });
    spinner.enable_steady_tick(std::time::Duration::from_millis(200));
    let setup = prepare(&world, &RunOptions::default())?;
    spinner.finish_and_clear();
    let nominal_s = nominal_duration_s(&setup.params, &setup.memory)
        .ceil()
        .max(1.0);
    let bar = ProgressBar::new(nominal_s as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} s of the route simulated",
        )
        .context("the progress bar's template")?,
    );
    let r = run_prepared_with_progress(
        &world,
        &setup,
        SimBoard::new(&world.scenario.motor),
        &mut |t_us| bar.set_position((t_us / 1_000_000).min(nominal_s as u64)),
    )?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let files = write_run(out, &world, &r)
        .with_context(|| format!("writing the outputs into {}", out.display()))?;
    let m = &r.metrics;
    println!("vpf demo: {} ({})", m.scenario, scenario.description);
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
        "  {:<34} {} of {} ({} invalid, {} lost on the link, {} rejected: {} of them against another key image than the controller's target)",
        "frames not used by the controller",
        m.frames_dropped,
        m.frames,
        m.frames_invalid,
        m.frames_lost_on_link,
        m.frames_rejected_by_controller,
        m.frames_rejected.other_target
    );
    if world.pixels.is_some() {
        println!(
            "  {:<34} near a segment's end the host also measures against the next key image, so the new target's first measurement is ready at the switch; the controller holds only those against its target",
            ""
        );
    }
    let e = &m.estimator;
    if world.pixels.is_some() {
        println!(
            "  {:<34} {} of {} ({:.0} inliers on mean, {} at the fewest)",
            "frames measured valid",
            e.frames_valid,
            e.frames_measured,
            e.mean_inliers,
            e.min_inliers
        );
        println!(
            "  {:<34} {:.4} (max {:.4})",
            "rms error of m (true poses)", e.rms_m_error, e.max_abs_m_error
        );
        println!(
            "  {:<34} {:.1} ms median, render {:.1} ms",
            "estimator per frame", e.estimator_ms_median, e.render_ms_median
        );
    }
    println!("  {:<34} {:.2} s", "wall time", wall);
    println!("  outputs:");
    for f in files {
        println!("    {}", f.display());
    }
    Ok(())
}
