//! `vpf hil`: one run of a scenario with the firmware on the emulated board (QEMU mps2-an386).

use super::RouteArgs;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use vpf_host::hil::{default_firmware, run_hil, HilOptions, QemuConfig};
use vpf_host::sim::metrics::to_json;
use vpf_host::sim::output::write_run;
use vpf_host::sim::run::RunOptions;

/// Arguments of `vpf hil`.
#[derive(clap::Args, Debug)]
pub struct HilArgs {
    /// Scenario, seed, output directory (default: out/hil/<scenario name>), key images.
    #[command(flatten)]
    pub route: RouteArgs,
    /// The board's firmware image (default: what `cargo board` builds).
    #[arg(long)]
    pub firmware: Option<PathBuf>,
    /// Print metrics.json and the firmware's figures as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `vpf hil`.
pub fn run(args: &HilArgs) -> anyhow::Result<()> {
    let world = args.route.world(|_| {})?;
    let firmware = args.firmware.clone().unwrap_or_else(default_firmware);
    let opts = HilOptions {
        run: RunOptions {
            seed: None,
            max_keys: args.route.keys,
            pixel_sigma_px: None,
        },
        qemu: QemuConfig::new(firmware)?,
        cut_host_link_at_us: None,
    };
    let bar = ProgressBar::new(1);
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {msg} simulated (limit; the run ends when the route does)",
    ) {
        bar.set_style(style);
    }
    if args.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let out = run_hil(&world, &opts, &mut |t_us, limit_us| {
        bar.set_length(limit_us.max(1));
        bar.set_position(t_us.min(limit_us));
        bar.set_message(format!("{:.1} s", t_us as f64 * 1e-6));
    })?;
    bar.finish_and_clear();
    let out_dir = args
        .route
        .out_dir(std::path::Path::new("hil").join(&world.scenario.name));
    let mut files = write_run(&out_dir, &world, &out.run)
        .with_context(|| format!("writing the outputs into {}", out_dir.display()))?;
    let firmware_json = out_dir.join("firmware.json");
    std::fs::write(&firmware_json, serde_json::to_string_pretty(&out.figures)?)
        .with_context(|| format!("writing {}", firmware_json.display()))?;
    files.push(firmware_json);
    let ticks_csv = out_dir.join("firmware_ticks.csv");
    let mut csv = String::from(
        "t_us,state,target_index,switched,left_radps,right_radps,left_duty,right_duty,odometry_m,tick_instructions,rx_instructions,frames,measurement_frames\n",
    );
    for t in &out.log.ticks {
        let r = &t.report;
        csv += &format!(
            "{},{},{},{},{},{},{:.4},{:.4},{:.4},{},{},{},{}\n",
            r.time_us,
            r.probe.state,
            r.probe.target_index,
            u8::from(r.probe.switched),
            r.left_radps,
            r.right_radps,
            r.left_duty,
            r.right_duty,
            r.odometry_m,
            t.tick_instructions,
            t.rx_instructions,
            t.frames,
            t.measurement_frames
        );
    }
    std::fs::write(&ticks_csv, csv).with_context(|| format!("writing {}", ticks_csv.display()))?;
    files.push(ticks_csv);
    let telemetry_csv = out_dir.join("telemetry.csv");
    write_telemetry(&telemetry_csv, &out.log.telemetry)
        .with_context(|| format!("writing {}", telemetry_csv.display()))?;
    files.push(telemetry_csv);
    if args.json {
        println!(
            "{{\"metrics\": {}, \"firmware\": {}}}",
            to_json(&out.run.metrics)?,
            serde_json::to_string(&out.figures)?
        );
        return Ok(());
    }
    let m = &out.run.metrics;
    eprintln!(
        "{} on the emulated board: completed {} ({}/{} key images reached), {:.1} s, mean position \
         error {:.3} m, max {:.3} m, {} ticks",
        m.scenario,
        m.completed,
        m.key_images_reached,
        m.key_images_total,
        m.duration_s,
        m.mean_position_error_m,
        m.max_position_error_m,
        out.figures.ticks
    );
    eprint!("{}", out.figures.table());
    for f in files {
        eprintln!("  wrote {}", f.display());
    }
    Ok(())
}

/// `telemetry.csv` as `vpf run` writes it (the same writer), one line per `Telemetry` frame the
/// board wrote, at the loop's time of the tick it followed.
fn write_telemetry(
    path: &std::path::Path,
    telemetry: &[(u64, vpf_protocol::Telemetry)],
) -> std::io::Result<()> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut csv = vpf_host::live::TelemetryCsv::new(file)?;
    for (t_us, t) in telemetry {
        csv.row(*t_us as f64 * 1e-6, t)?;
    }
    csv.finish().map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::RouteArgs;

    fn args(scenario: &str, keys: Option<usize>, firmware: &str) -> HilArgs {
        HilArgs {
            route: RouteArgs {
                scenario: scenario.into(),
                out: Some(std::env::temp_dir().join("vpf-hil-cli-test-unused")),
                seed: None,
                keys,
            },
            firmware: Some(PathBuf::from(firmware)),
            json: false,
        }
    }

    #[test]
    fn bad_inputs_are_named_errors() {
        let e = run(&args("no-such-scenario", None, "x")).unwrap_err();
        assert!(e.to_string().contains("neither a built-in"), "{e}");
        let e = run(&args("paper-6.2-rt", Some(1), "x")).unwrap_err();
        assert!(e.to_string().contains("--keys"), "{e}");
        // A missing image (or, on a machine without QEMU, the emulator) is named.
        let e = run(&args("paper-6.2-rt", Some(3), "/no/such/firmware.elf")).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("/no/such/firmware.elf") || text.contains("qemu-system-arm"),
            "{text}"
        );
    }
}
