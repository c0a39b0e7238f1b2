//! `vpf bench`: speed figures measured side by side in one run, as medians and ratios (the
//! machines are noisy: absolute times vary, ratios much less).
//!
//! * the estimators on the paper's 6.2 scene (12 points, 1 px noise): planar vs full trifocal
//!   tensor, planar vs 8-point essential matrix;
//! * one controller tick of the firmware (host build);
//! * whole closed-loop runs of a scenario: wall time and simulated seconds per wall second.

use std::time::Instant;

use anyhow::{anyhow, Context};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use vpf_firmware::Controller;
use vpf_host::geometry::{eg_measurement, tt_measurement, EstimatorKind, MeasurementOptions, Ray};
use vpf_host::sim::render::render;
use vpf_host::sim::run::{run, RunOptions, World};
use vpf_host::sim::scenario::Scenario;
use vpf_host::sim::teach::common_rays;
use vpf_protocol::{ControlParams, Measurement, MeasurementFlags, Segment};

/// One measured figure.
#[derive(Serialize)]
struct Figure {
    name: String,
    median_us: f64,
    samples: usize,
}

/// Everything `vpf bench --json` prints.
#[derive(Serialize)]
struct Report {
    figures: Vec<Figure>,
    tt_full_over_planar: f64,
    eg_8pt_over_planar: f64,
    loop_scenario: String,
    loop_simulated_s: f64,
    loop_realtime_factor: f64,
}

/// Median of the per-call time of `f` over `samples` batches of `batch` calls [us].
fn median_us(samples: usize, batch: usize, mut f: impl FnMut()) -> f64 {
    let mut per_call: Vec<f64> = (0..samples)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..batch {
                f();
            }
            t0.elapsed().as_secs_f64() * 1e6 / batch as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    per_call[per_call.len() / 2]
}

/// Ray triplet (target key, previous key, current) of the 6.2 setup, seen by all three views.
fn triplet(world: &World) -> [Vec<Ray>; 3] {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let s = [11.4, 10.0, 10.7];
    let frames: Vec<_> = s
        .iter()
        .map(|&s_m| {
            render(
                &world.camera,
                &world.scene,
                &world.path.pose_at(s_m),
                0.0,
                1.0,
                &mut rng,
            )
        })
        .collect();
    let (_, rays) = common_rays(&[&frames[0], &frames[1], &frames[2]]);
    let mut it = rays.into_iter();
    let mut next = || it.next().unwrap_or_default();
    [next(), next(), next()]
}

/// Runs the benchmark; prints a table (or JSON).
pub fn run_bench(scenario_name: &str, runs: usize, json: bool) -> anyhow::Result<()> {
    let world_of = |name: &str| -> anyhow::Result<World> {
        let scenario = Scenario::builtin(name)
            .ok_or_else(|| anyhow!("bench: no built-in scenario {name:?}"))?
            .with_context(|| format!("bench: scenario {name}"))?;
        World::build(&scenario, std::path::Path::new(".")).with_context(|| format!("bench: {name}"))
    };
    let geometry_world = world_of("paper-6.2-rt")?;
    let [target, previous, current] = triplet(&geometry_world);
    if target.len() < 8 {
        return Err(anyhow!(
            "bench: only {} points common to the triplet",
            target.len()
        ));
    }
    let opts = |estimator| MeasurementOptions {
        estimator,
        ransac: None,
    };
    let robust = |estimator| MeasurementOptions {
        estimator,
        ..MeasurementOptions::robust()
    };
    let mut figures = Vec::new();
    let mut bench = |name: &str, batch: usize, f: &mut dyn FnMut()| -> f64 {
        let m = median_us(31, batch, f);
        figures.push(Figure {
            name: name.into(),
            median_us: m,
            samples: 31,
        });
        m
    };
    let tt_planar = bench("tt planar", 200, &mut || {
        let _ = tt_measurement(&target, &previous, &current, &opts(EstimatorKind::Planar));
    });
    let tt_full = bench("tt full", 50, &mut || {
        let _ = tt_measurement(&target, &previous, &current, &opts(EstimatorKind::Full));
    });
    bench("tt planar + ransac", 100, &mut || {
        let _ = tt_measurement(&target, &previous, &current, &robust(EstimatorKind::Planar));
    });
    let eg_planar = bench("eg planar", 500, &mut || {
        let _ = eg_measurement(&current, &target, &opts(EstimatorKind::Planar));
    });
    let eg_full = bench("eg 8-point", 500, &mut || {
        let _ = eg_measurement(&current, &target, &opts(EstimatorKind::Full));
    });
    // One controller tick with a fresh measurement every third tick (30 Hz camera, 100 Hz).
    // An endless route of gentle segments, streamed as the plan window makes room (as the host
    // does), so every tick runs the full law.
    let params = ControlParams::default();
    let segment = |index| Segment {
        index,
        m_ki: 0.02,
        taught_distance_m: 1.5,
        rotation_rad: 0.03,
        last: false,
    };
    let refill = |c: &mut Controller| {
        while let Some(from) = c.need_segments() {
            if c.push_segment(segment(from.max(1))).is_err() {
                break;
            }
        }
    };
    let mut c = Controller::new();
    c.configure(params)
        .map_err(|e| anyhow!("bench: configure: {e:?}"))?;
    refill(&mut c);
    if !c.start(0) {
        return Err(anyhow!("bench: the controller did not start"));
    }
    let (mut now_us, mut seq) = (0u64, 0u32);
    bench("controller tick", 1000, &mut || {
        now_us += 10_000;
        seq += 1;
        if seq % 3 == 0 {
            let m = Measurement {
                seq,
                target_index: c.target_index(),
                m: 0.01,
                f2: -0.5,
                f1_times_d: 0.0,
                image_error_px: 20.0,
                inliers: 12,
                age_us: 0,
                flags: MeasurementFlags::valid(),
            };
            c.measurement(&m, now_us);
        }
        c.link_activity(now_us);
        c.tick(now_us);
        refill(&mut c);
    });
    if c.state() != vpf_protocol::ControllerState::Running {
        return Err(anyhow!("bench: the controller stopped ({:?})", c.state()));
    }
    // Whole closed-loop runs.
    let loop_world = world_of(scenario_name).map_err(|e| super::BadInput::new(format!("{e:#}")))?;
    let mut walls_s = Vec::new();
    let mut simulated_s = 0.0;
    for seed in 0..runs.max(1) as u64 {
        let t0 = Instant::now();
        let out = run(
            &loop_world,
            &RunOptions {
                seed: Some(seed + 1),
                max_keys: None,
                pixel_sigma_px: None,
            },
        )
        .with_context(|| format!("bench: run of {scenario_name}"))?;
        walls_s.push(t0.elapsed().as_secs_f64());
        simulated_s = out.metrics.duration_s;
    }
    walls_s.sort_by(f64::total_cmp);
    let wall_s = walls_s[walls_s.len() / 2];
    figures.push(Figure {
        name: format!("closed-loop run of {scenario_name}"),
        median_us: wall_s * 1e6,
        samples: walls_s.len(),
    });
    let report = Report {
        figures,
        tt_full_over_planar: tt_full / tt_planar,
        eg_8pt_over_planar: eg_full / eg_planar,
        loop_scenario: scenario_name.into(),
        loop_simulated_s: simulated_s,
        loop_realtime_factor: simulated_s / wall_s,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "vpf bench (medians; {} points, 1 px noise, 6.2 camera)",
        target.len()
    );
    for f in &report.figures {
        println!(
            "  {:<40} {:>12.2} us  (n = {})",
            f.name, f.median_us, f.samples
        );
    }
    println!(
        "  ratio tt full / planar                   {:>12.2}",
        report.tt_full_over_planar
    );
    println!(
        "  ratio eg 8-point / planar                {:>12.2}",
        report.eg_8pt_over_planar
    );
    println!(
        "  closed loop: {:.1} s simulated per run, {:.0}x faster than real time",
        report.loop_simulated_s, report.loop_realtime_factor
    );
    Ok(())
}
