//! `vpf bench firmware`: the firmware's cost on the emulated board (QEMU mps2-an386,
//! `-icount`: instructions counted exactly, deterministic for a seed): per control tick while
//! the controller runs, with and without a measurement frame decoded before the tick, per
//! decoded measurement frame, for RT and for FF+RT with every feedforward form; and the image's
//! flash and static RAM. The goals are printed beside the figures.

use anyhow::Context;
use serde::Serialize;
use std::path::PathBuf;
use vpf_host::hil::figures::{Spread, GOAL_FRAME_INSTRUCTIONS, GOAL_TICK_INSTRUCTIONS};
use vpf_host::hil::{default_firmware, run_hil, FirmwareFigures, HilOptions, QemuConfig};
use vpf_host::sim::run::{RunOptions, World};
use vpf_host::sim::scenario::Scenario;
use vpf_protocol::Feedforward;

/// Arguments of `vpf bench firmware`.
#[derive(clap::Args, Debug)]
pub struct FirmwareBenchArgs {
    /// The board's firmware image (default: what `cargo board` builds).
    #[arg(long)]
    pub firmware: Option<PathBuf>,
    /// Key images of each route.
    #[arg(long, default_value_t = 8)]
    pub keys: usize,
    /// Seed of every route.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One controller configuration measured.
#[derive(Serialize)]
struct Case {
    name: String,
    scenario: String,
    figures: FirmwareFigures,
}

/// The controller configurations: RT, and FF+RT with each feedforward form, in the paper's
/// form; then the scenarios with the extensions on (measurement filter, fade-in, switch
/// hysteresis, feedforward blend), for TT and EG.
fn cases() -> Vec<(String, &'static str, Option<Feedforward>)> {
    let mut v = vec![("RT".to_string(), "paper-6.2-rt", None)];
    for (label, ff) in [
        ("paper-km", Feedforward::PaperKm),
        ("taught-arc", Feedforward::TaughtArc),
        ("key-rotation", Feedforward::KeyRotation),
        ("key-rotation-ramp", Feedforward::KeyRotationRamp),
    ] {
        v.push((format!("FF+RT {label}"), "paper-6.2-ffrtw", Some(ff)));
    }
    for (label, scenario) in [
        ("RT, extensions", "vpf-6.2-rt"),
        ("FF+RT, extensions", "vpf-6.2-ffrtw"),
        ("RT EG, extensions", "vpf-6.1-eg"),
    ] {
        v.push((label.to_string(), scenario, None));
    }
    v
}

/// Runs `vpf bench firmware`.
pub fn run(args: &FirmwareBenchArgs) -> anyhow::Result<()> {
    if args.keys < 2 {
        anyhow::bail!("--keys must be at least 2");
    }
    let firmware = args.firmware.clone().unwrap_or_else(default_firmware);
    let qemu = QemuConfig::new(firmware)?;
    let mut measured = Vec::new();
    for (name, scenario_name, feedforward) in cases() {
        let (mut scenario, base) = Scenario::load(scenario_name)?;
        if feedforward.is_some() {
            scenario.controller.feedforward = feedforward;
        }
        let world = World::build(&scenario, &base)?;
        let opts = HilOptions {
            run: RunOptions {
                seed: Some(args.seed),
                max_keys: Some(args.keys),
                pixel_sigma_px: None,
            },
            qemu: qemu.clone(),
            cut_host_link_at_us: None,
        };
        if !args.json {
            eprintln!(
                "  running {name} ({scenario_name}, {} keys) on the board",
                args.keys
            );
        }
        let out = run_hil(&world, &opts, &mut |_, _| {})
            .with_context(|| format!("{name} on the emulated board"))?;
        measured.push(Case {
            name,
            scenario: scenario_name.into(),
            figures: out.figures,
        });
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&measured)?);
        return Ok(());
    }
    print!("{}", table(&measured));
    Ok(())
}

fn cell(s: &Spread) -> String {
    format!("{:>6} {:>6}", s.median, s.max)
}

/// The figures of every case beside the goals.
fn table(cases: &[Case]) -> String {
    let mut t = format!(
        "Instructions on the emulated Cortex-M4F (QEMU -icount, exact; median max), seed and \
         route as given.\nColumns: a running tick; without a frame decoded before it; after one measurement frame \
         (tick plus decoding); after any frames (segments, heartbeats); decoding one measurement frame.\nGoals: a tick at most {GOAL_TICK_INSTRUCTIONS} in the worst case, \
         decoding a frame at most {GOAL_FRAME_INSTRUCTIONS}.\n\n{:<24} {:>13} {:>13} {:>13} {:>13} {:>13}\n",
        "controller", "tick running", "no frame", "measurement", "any frames", "decode meas."
    );
    for c in cases {
        let f = &c.figures;
        t += &format!(
            "{:<24} {:>13} {:>13} {:>13} {:>13} {:>13}\n",
            c.name,
            cell(&f.running_tick),
            cell(&f.running_tick_without_frame),
            cell(&f.running_tick_with_measurement),
            cell(&f.running_tick_with_frame),
            cell(&f.measurement_frame_decode)
        );
    }
    let worst_of = |f: &dyn Fn(&FirmwareFigures) -> u32| {
        cases.iter().map(|c| f(&c.figures)).max().unwrap_or(0)
    };
    let worst = worst_of(&|f| f.any_tick.max);
    let worst_period = worst_of(&|f| f.any_tick_with_decoding.max);
    let worst_measurement = worst_of(&|f| f.measurement_frame_decode.max);
    let worst_frame = cases
        .iter()
        .map(|c| c.figures.frame_decode.max)
        .max()
        .unwrap_or(0);
    let verdict = |ok: bool| if ok { "met" } else { "not met" };
    t += &format!(
        "\nworst tick of any mode (the timer's tick; frames are decoded in the main loop): {worst} \
         (goal <= {GOAL_TICK_INSTRUCTIONS}: {})\n\
         worst measurement frame decode: {worst_measurement} (goal <= {GOAL_FRAME_INSTRUCTIONS}: {})\n\
         worst frame decode, any message (a Configure, validated in the main loop): {worst_frame}\n\
         worst main-loop work in one control period (tick and the frames before it): {worst_period}\n",
        verdict(worst <= GOAL_TICK_INSTRUCTIONS),
        verdict(worst_measurement <= GOAL_FRAME_INSTRUCTIONS)
    );
    if let Some(c) = cases.first() {
        let tail: String = c
            .figures
            .table()
            .lines()
            .skip_while(|l| !l.starts_with("image"))
            .collect::<Vec<_>>()
            .join("\n");
        t += &tail;
        t += "\n";
    }
    t
}
