//! `vpf run --memory DIR --images DIR`: a visual memory replayed on an image sequence against a
//! real controller on a serial port (the scenario gives the controller, estimator and rates).
//! Writes telemetry.csv and summary.json; Ctrl-C sends `Stop` and waits for the standstill.

use super::run::{end_text, progress_bar, show, stop_on_ctrl_c};
use super::{BadInput, RunArgs};
use anyhow::Context;
use std::path::Path;
use vpf_host::link::SerialLink;
use vpf_host::live::image_setup::prepare_image_run;
use vpf_host::live::{ImageLoop, ImageSummary};
use vpf_host::memory::VisualMemory;
use vpf_host::sim::output::ensure_dir;
use vpf_host::sim::scenario::Scenario;
use vpf_host::vision::image_files::image_files;

/// Runs `vpf run` from `memory` on `images`. Errors in the arguments, the files or the port are
/// [`BadInput`].
pub fn run(args: &RunArgs, memory_dir: &Path, images_dir: &Path) -> anyhow::Result<()> {
    let (mut scenario, _) = Scenario::load(&args.route.scenario).map_err(BadInput::new)?;
    if let Some(seed) = args.route.seed {
        scenario.seed = seed;
    }
    scenario.validate().map_err(BadInput::new)?;
    let memory = VisualMemory::load(memory_dir).map_err(BadInput::new)?;
    let images = image_files(images_dir).map_err(BadInput::new)?;
    let setup = prepare_image_run(&scenario, &memory, images, args.fps).map_err(BadInput::new)?;
    let link = SerialLink::open(&args.port, args.baud).map_err(|e| BadInput::new(&e))?;
    let out_dir = args.route.out_dir(format!("live-{}", scenario.name));
    ensure_dir(&out_dir)?;
    let telemetry_path = out_dir.join("telemetry.csv");
    let telemetry_file = std::fs::File::create(&telemetry_path)
        .with_context(|| format!("creating {}", telemetry_path.display()))?;

    let stop = stop_on_ctrl_c()?;
    let (keys, start, n_images) = (memory.keys.len(), setup.start_key, setup.images.len());
    let mut live = ImageLoop::new(setup, link)?;
    live.log_telemetry(Box::new(std::io::BufWriter::new(telemetry_file)))?;
    let bar = progress_bar(keys.saturating_sub(1) as u64);
    eprintln!(
        "vpf run: memory {} ({keys} key images, starting after key {start}) on {n_images} images \
         of {}, {} on {} at {} baud; Ctrl-C stops the robot",
        memory_dir.display(),
        images_dir.display(),
        scenario.name,
        args.port,
        args.baud
    );
    let end = live.run(&stop, |p| show(&bar, p));
    bar.finish();
    let summary = live.finish(end?)?;
    let path = out_dir.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", path.display()))?;
    report(&summary, &out_dir);
    Ok(())
}

fn report(s: &ImageSummary, dir: &Path) {
    eprintln!(
        "{}; key image {} of {} targeted last ({} switches), {} of {} images measured ({} valid, \
         {} skipped), mean inliers {:.0}, {:.1} s",
        end_text(s.end),
        s.last_target,
        s.key_images_total.saturating_sub(1),
        s.switches,
        s.frames_measured,
        s.images,
        s.frames_valid,
        s.frames_skipped,
        s.mean_inliers,
        s.duration_s
    );
    if let Some(e) = &s.first_image_error {
        eprintln!(
            "  {} images unreadable; the first: {e}",
            s.images_unreadable
        );
    }
    if !s.faults.is_empty() {
        eprintln!("  faults: {}", s.faults.join(", "));
    }
    eprintln!("  wrote {}/{{telemetry.csv,summary.json}}", dir.display());
}
