//! `vpf bench render`: wall and CPU time per 640x480 frame of the renderer for each kind of
//! camera, in the world of its kind (walls along an arc, a ceiling, a room), clean, with the
//! pixels scenarios' sensor noise, and with noise, blur, vignetting and a lighting change.

use std::time::Instant;

use serde::Serialize;
use vpf_host::vision::render::{bench_worlds, ImageSettings, Renderer};

/// The render time goal: wall milliseconds per 640x480 frame.
const RENDER_GOAL_MS: f64 = 20.0;

/// One camera kind's figures with one set of image effects.
#[derive(Serialize)]
struct RenderFigure {
    camera: String,
    effects: &'static str,
    scene_rects: usize,
    frames: usize,
    median_ms: f64,
    p95_ms: f64,
    /// Process CPU time per frame over all threads [ms] (robust to other load).
    cpu_ms_per_frame: Option<f64>,
    setup_ms: f64,
}

/// Everything `vpf bench render --json` prints.
#[derive(Serialize)]
struct RenderReport {
    threads: usize,
    load_before: Option<String>,
    load_after: Option<String>,
    figures: Vec<RenderFigure>,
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

/// The machine's load averages over 1, 5 and 15 minutes (Linux).
fn load_average() -> Option<String> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    Some(
        text.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" "),
    )
}

/// Median and 95th percentile of `ms` (sorted in place).
fn median_p95(ms: &mut [f64]) -> (f64, f64) {
    ms.sort_by(f64::total_cmp);
    let p95 = ms[((ms.len() as f64 * 0.95).ceil() as usize).clamp(1, ms.len()) - 1];
    (ms[ms.len() / 2], p95)
}

/// Runs the render benchmark; prints a table (or JSON).
pub fn run_render_bench(frames: usize, json: bool) -> anyhow::Result<()> {
    let scenario_effects = ImageSettings {
        noise_sigma: 1.0,
        ..ImageSettings::default()
    };
    let all_effects = ImageSettings {
        noise_sigma: 2.0,
        blur_sigma_px: 0.8,
        vignetting: 0.3,
        gain_jitter: 0.05,
        ..ImageSettings::default()
    };
    let settings = [
        ("clean", ImageSettings::default()),
        ("noise 1", scenario_effects),
        ("all effects", all_effects),
    ];
    let frames = frames.max(2);
    let load_before = load_average();
    let mut figures = Vec::new();
    for world in bench_worlds()? {
        let t0 = Instant::now();
        let renderer = Renderer::new(&world.camera);
        let setup_ms = t0.elapsed().as_secs_f64() * 1e3;
        for (effects, s) in &settings {
            let cpu0 = process_cpu_ms();
            let mut ms: Vec<f64> = (0..frames)
                .map(|i| {
                    let t0 = Instant::now();
                    let image = renderer.render(&world.scene, &world.pose(i), s, i as u64);
                    std::hint::black_box(image);
                    t0.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            let cpu_ms_per_frame = cpu0
                .zip(process_cpu_ms())
                .map(|(a, b)| (b - a) / frames as f64);
            let (median_ms, p95_ms) = median_p95(&mut ms);
            figures.push(RenderFigure {
                camera: world.name.into(),
                effects,
                scene_rects: world.scene.rects.len(),
                frames,
                median_ms,
                p95_ms,
                cpu_ms_per_frame,
                setup_ms,
            });
        }
    }
    let report = RenderReport {
        threads: rayon::current_num_threads(),
        load_before,
        load_after: load_average(),
        figures,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "vpf bench render (640x480, {frames} frames each, {} threads; wall ms per frame, and the \
         process's CPU ms per frame over all threads, which other load does not inflate; load \
         average {} before, {} after)",
        report.threads,
        report.load_before.as_deref().unwrap_or("-"),
        report.load_after.as_deref().unwrap_or("-"),
    );
    println!(
        "  {:<28} {:<12} {:>5} {:>10} {:>8} {:>12} {:>9} {:>5}",
        "camera (world)",
        "effects",
        "rects",
        "median ms",
        "p95 ms",
        "cpu ms/frame",
        "setup ms",
        "goal"
    );
    for f in &report.figures {
        println!(
            "  {:<28} {:<12} {:>5} {:>10.2} {:>8.2} {:>12} {:>9.1} {:>5}",
            f.camera,
            f.effects,
            f.scene_rects,
            f.median_ms,
            f.p95_ms,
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
        "  goal: a median wall time of at most {RENDER_GOAL_MS} ms per 640x480 frame for each \
         camera kind (on a shared machine the wall time includes waiting for other load; the CPU \
         time per frame over the threads does not)"
    );
    Ok(())
}
