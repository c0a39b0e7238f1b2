//! One run of a scenario with the emulated board as the MCU: the same world, set-up and closed
//! loop as `vpf sim`, the firmware running on QEMU's mps2-an386 instead of in process.

use super::board_mcu::{BoardLog, BoardMcu};
use super::elf::image_size_of;
use super::error::HilError;
use super::figures::FirmwareFigures;
use super::qemu::QemuConfig;
use crate::sim::closed_loop::{ClosedLoop, Flow};
use crate::sim::motor::MotorSection;
use crate::sim::run::{prepare, RunOptions, RunOutput, World};
use crate::sim::SimError;
use vpf_firmware::speed_loop::SpeedLoopRate;

/// How to run the board.
#[derive(Clone, Debug, PartialEq)]
pub struct HilOptions {
    /// Seed, key count, noise.
    pub run: RunOptions,
    /// The emulator and the firmware image.
    pub qemu: QemuConfig,
    /// Cut the host link (both ways) from this time on [us] (a failsafe test).
    pub cut_host_link_at_us: Option<u64>,
}

/// Everything a run on the board produced.
#[derive(Clone, Debug)]
pub struct HilOutput {
    /// The run's outputs, as `vpf sim` writes them.
    pub run: RunOutput,
    /// What the rig saw of the board.
    pub log: BoardLog,
    /// The firmware's cost figures.
    pub figures: FirmwareFigures,
}

/// Runs `world`'s scenario with the board; `progress(t_us, limit_us)` is called as the loop's
/// time advances. Fails when the board could not be started or stopped answering, or took a
/// fault path.
pub fn run_hil(
    world: &World,
    opts: &HilOptions,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<HilOutput, HilError> {
    let image = image_size_of(&opts.qemu.firmware)?;
    board_wheels_match(&world.scenario.motor, &world.scenario.origin)?;
    let setup = prepare(world, &opts.run)?;
    let mut mcu = BoardMcu::start(opts.qemu.clone())?;
    let sc = &world.scenario;
    let rate = SpeedLoopRate::new(sc.motor.speed_loop_hz, sc.rates.controller_hz)
        .map_err(|e| SimError::field(&sc.origin, "motor.speed_loop_hz", e.to_string()))?;
    mcu.set_speed_loop_runs(rate.runs_per_tick);
    if let Some(t) = opts.cut_host_link_at_us {
        mcu.cut_host_link_at(t);
    }
    let log = mcu.log();
    let mut closed_loop = ClosedLoop::new(world, &setup, mcu)?;
    let mut steps: u64 = 0;
    let end = loop {
        let flow = closed_loop.step()?;
        steps += 1;
        if steps.is_multiple_of(256) {
            progress(closed_loop.next_event_us(), setup.limit_us);
        }
        if log.borrow().error.is_some() {
            break Flow::Stopped;
        }
        if flow != Flow::Continue {
            break flow;
        }
    };
    progress(setup.limit_us, setup.limit_us);
    let run = closed_loop.finish(end == Flow::Finished);
    let log = log.borrow().clone();
    if let Some(e) = &log.error {
        return Err(HilError::Failed(e.clone()));
    }
    let figures = FirmwareFigures::from_log(&log, image);
    Ok(HilOutput { run, log, figures })
}

/// The emulated board is built with the `[motor]` defaults of its wheel speed loop and encoders
/// (`firmware/boards/mps2-an386/src/wheels.rs`): a scenario that sets others cannot run on it.
fn board_wheels_match(motor: &MotorSection, origin: &str) -> Result<(), SimError> {
    let board = MotorSection::default();
    let fields = [
        (
            "motor.counts_per_rev",
            f64::from(motor.counts_per_rev),
            f64::from(board.counts_per_rev),
        ),
        (
            "motor.free_speed_radps",
            motor.free_speed_radps,
            board.free_speed_radps,
        ),
        ("motor.speed_kp", motor.speed_kp, board.speed_kp),
        ("motor.speed_ki", motor.speed_ki, board.speed_ki),
        (
            "motor.speed_loop_hz",
            f64::from(motor.speed_loop_hz),
            f64::from(board.speed_loop_hz),
        ),
    ];
    for (field, value, built) in fields {
        if value != built {
            return Err(SimError::field(
                origin,
                field,
                format!("= {value}: the emulated board is built with {built}"),
            ));
        }
    }
    Ok(())
}
