//! `vpf sim`: one run, or a Monte Carlo with `--runs`.

use super::{BadInput, SimArgs};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use vpf_host::sim::metrics::to_json;
use vpf_host::sim::montecarlo::{jobs, run_jobs, summarise_runs, FailedStage};
use vpf_host::sim::output::{write_monte_carlo, write_run};
use vpf_host::sim::run::{run_streaming, RunOptions, World};
use vpf_host::sim::SimError;

/// Runs `vpf sim`.
pub fn run(args: &SimArgs) -> anyhow::Result<()> {
    if args.runs == Some(0) {
        return Err(BadInput::new("--runs must be at least 1").into());
    }
    let world = args.route.world(|scenario| {
        if let Some(n) = args.min_inliers {
            scenario.estimator.min_inliers = n;
        }
    })?;
    let scenario = &world.scenario;
    let out_dir = args.route.out_dir(&scenario.name);
    // A sweep scenario is a Monte Carlo even without --runs (its own runs per level).
    match (args.runs, &scenario.sweep) {
        (Some(n), _) => monte_carlo(&world, n, args, &out_dir),
        (None, Some(sweep)) => monte_carlo(&world, sweep.runs_per_level, args, &out_dir),
        (None, None) => single(&world, args, &out_dir),
    }
}

fn single(world: &World, args: &SimArgs, out_dir: &std::path::Path) -> anyhow::Result<()> {
    let out = run_streaming(
        world,
        &RunOptions {
            seed: None,
            max_keys: args.route.keys,
            pixel_sigma_px: None,
        },
        out_dir,
    )
    .map_err(|e| match e {
        // A scenario value refused once the teach phase is known (k_m by the rule).
        SimError::Field { .. } => anyhow::Error::new(BadInput::new(e)),
        other => anyhow::Error::new(other),
    })?;
    let files = write_run(out_dir, world, &out)
        .with_context(|| format!("writing the outputs into {}", out_dir.display()))?;
    if args.json {
        println!("{}", to_json(&out.metrics)?);
    } else {
        let m = &out.metrics;
        eprintln!(
            "{}: completed {} ({}/{} key images reached, stopped {:.3} m from the last), {:.1} s, \
             mean position error {:.3} m, max {:.3} m",
            m.scenario,
            m.completed,
            m.key_images_reached,
            m.key_images_total,
            m.final_distance_to_last_key_m,
            m.duration_s,
            m.mean_position_error_m,
            m.max_position_error_m
        );
        if !m.missed_key_images.is_empty() {
            eprintln!("  missed key images: {:?}", m.missed_key_images);
        }
        let loss = &m.measurement_loss;
        if loss.stops > 0 {
            eprintln!(
                "  stopped {} time(s) for lost measurements (first at {:.2} s), standing {:.2} s in                  all, resumed {} time(s)",
                loss.stops,
                loss.stop_times_s.first().copied().unwrap_or(0.0),
                loss.time_stopped_s,
                loss.resumes
            );
        }
        for f in files {
            eprintln!("  wrote {}", f.display());
        }
    }
    Ok(())
}

fn monte_carlo(
    world: &World,
    runs: usize,
    args: &SimArgs,
    out_dir: &std::path::Path,
) -> anyhow::Result<()> {
    let jobs = jobs(world, runs);
    let bar = ProgressBar::new(jobs.len() as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs (eta {eta})")
    {
        bar.set_style(style);
    }
    if args.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let metrics = run_jobs(world, &jobs, args.route.keys, &|| bar.inc(1));
    bar.finish_and_clear();
    let summary = summarise_runs(&world.scenario.name, &metrics)?;
    // Failed runs are named on the console even with --json (on stderr).
    for f in &summary.failures {
        eprintln!(
            "  run failed: seed {} at {:.2} px, {} failed: {}",
            f.seed,
            f.pixel_noise_px,
            match f.stage {
                FailedStage::SetUp => "set-up",
                FailedStage::Loop => "loop",
            },
            f.reason
        );
    }
    let file = write_monte_carlo(out_dir, &metrics, &summary)
        .with_context(|| format!("writing the outputs into {}", out_dir.display()))?;
    if args.json {
        println!("{}", to_json(&summary)?);
    } else {
        eprintln!(
            "{}: {} runs, {} completed, {} failed",
            summary.scenario, summary.runs, summary.completed_runs, summary.failed_runs
        );
        for l in &summary.levels {
            let g = |k: &str| l.metrics.get(k).map_or(f64::NAN, |s| s.mean);
            eprintln!(
                "  noise {:.2} px: {}/{} completed ({} failed), mean position error {:.4} m, \
                 mean angular error {:.4} rad",
                l.pixel_noise_px,
                l.completed_runs,
                l.runs,
                l.failed_runs,
                g("mean_position_error_m"),
                g("mean_angular_error_rad")
            );
        }
        eprintln!("  wrote {}", file.display());
    }
    Ok(())
}
