//! The firmware's figures from a run on the emulated board: instructions per control tick
//! (while the controller runs, with and without a measurement frame to decode), per decoded
//! frame, and the image's flash and static RAM, beside the goals of docs/method.md §9.

use serde::Serialize;
use vpf_protocol::plant_port::state_code;
use vpf_protocol::ControllerState;

use super::board_mcu::BoardLog;
use super::elf::ImageSize;

/// Goal: instructions of any tick (worst case). The tick is what the timer runs; frames are
/// decoded in the board's main loop between ticks (docs/method.md §9).
pub const GOAL_TICK_INSTRUCTIONS: u32 = 1_500;
/// Goal: instructions to decode one measurement frame.
pub const GOAL_FRAME_INSTRUCTIONS: u32 = 1_500;
/// Goal: flash of the release image [bytes].
pub const GOAL_FLASH_BYTES: u64 = 32 * 1024;
/// Goal: static RAM [bytes].
pub const GOAL_STATIC_RAM_BYTES: u64 = 16 * 1024;

/// Median and maximum of a set of instruction counts (0 and 0 for none).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Spread {
    /// How many.
    pub samples: usize,
    /// Median (the upper one of an even count).
    pub median: u32,
    /// Maximum.
    pub max: u32,
}

impl Spread {
    /// The spread of `values`.
    pub fn of(mut values: Vec<u32>) -> Self {
        values.sort_unstable();
        Self {
            samples: values.len(),
            median: values.get(values.len() / 2).copied().unwrap_or(0),
            max: values.last().copied().unwrap_or(0),
        }
    }
}

/// What the firmware cost on the emulated board.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FirmwareFigures {
    /// Ticks run.
    pub ticks: usize,
    /// Node ticks while running, the frames decoded before them not counted.
    pub running_tick: Spread,
    /// Running ticks with no frame decoded since the previous tick.
    pub running_tick_without_frame: Spread,
    /// Running ticks with a frame decoded since the previous tick: tick plus decoding.
    pub running_tick_with_frame: Spread,
    /// Running ticks after exactly one frame, a measurement: tick plus its decoding.
    pub running_tick_with_measurement: Spread,
    /// Every tick in any state, the frames decoded before it not counted (the worst case of
    /// any mode: what the timer's tick costs).
    pub any_tick: Spread,
    /// Every tick in any state plus the frames decoded in the main loop since the previous
    /// tick: the board's work per control period.
    pub any_tick_with_decoding: Spread,
    /// Decoding one frame (any message) in the node.
    pub frame_decode: Spread,
    /// Decoding one measurement frame in the node.
    pub measurement_frame_decode: Spread,
    /// Ticks whose board time differed from the loop's time.
    pub clock_mismatches: u64,
    /// The image's size.
    pub image: ImageSize,
}

impl FirmwareFigures {
    /// The figures of `log` and the image's `image` size.
    pub fn from_log(log: &BoardLog, image: ImageSize) -> Self {
        let running = state_code(ControllerState::Running);
        let ticks = &log.ticks;
        let pick = |f: &dyn Fn(&super::board_mcu::BoardTick) -> Option<u32>| {
            Spread::of(ticks.iter().filter_map(f).collect())
        };
        Self {
            ticks: ticks.len(),
            running_tick: pick(&|t| {
                (t.report.probe.state == running).then_some(t.tick_instructions)
            }),
            running_tick_without_frame: pick(&|t| {
                (t.report.probe.state == running && t.frames == 0).then_some(t.tick_instructions)
            }),
            running_tick_with_frame: pick(&|t| {
                (t.report.probe.state == running && t.frames > 0)
                    .then_some(t.tick_instructions + t.rx_instructions)
            }),
            running_tick_with_measurement: pick(&|t| {
                (t.report.probe.state == running && t.frames == 1 && t.measurement_frames == 1)
                    .then_some(t.tick_instructions + t.rx_instructions)
            }),
            any_tick: pick(&|t| Some(t.tick_instructions)),
            any_tick_with_decoding: pick(&|t| Some(t.tick_instructions + t.rx_instructions)),
            frame_decode: Spread::of(log.frame_instructions.clone()),
            measurement_frame_decode: Spread::of(log.measurement_frame_instructions.clone()),
            clock_mismatches: log.clock_mismatches,
            image,
        }
    }

    /// A table of the figures beside the goals.
    pub fn table(&self) -> String {
        let row = |name: &str, s: &Spread, goal: u32| {
            format!(
                "  {name:<48} median {:>6}  max {:>6}  ({} samples; goal max <= {goal}{})\n",
                s.median,
                s.max,
                s.samples,
                if s.max <= goal { ", met" } else { ", not met" }
            )
        };
        let mut t = String::from("instructions (QEMU -icount, exact):\n");
        t += &row(
            "tick while running",
            &self.running_tick,
            GOAL_TICK_INSTRUCTIONS,
        );
        t += &row(
            "  without a frame to decode",
            &self.running_tick_without_frame,
            GOAL_TICK_INSTRUCTIONS,
        );
        t += &row(
            "  after one measurement frame, decoding included",
            &self.running_tick_with_measurement,
            GOAL_TICK_INSTRUCTIONS,
        );
        t += &row(
            "  after any frames, decoding included",
            &self.running_tick_with_frame,
            GOAL_TICK_INSTRUCTIONS,
        );
        t += &row("any tick", &self.any_tick, GOAL_TICK_INSTRUCTIONS);
        t += &format!(
            "  {:<48} median {:>6}  max {:>6}  (main loop and tick per period)\n",
            "any tick, decoding before it included",
            self.any_tick_with_decoding.median,
            self.any_tick_with_decoding.max
        );
        t += &row(
            "decoding one measurement frame",
            &self.measurement_frame_decode,
            GOAL_FRAME_INSTRUCTIONS,
        );
        t += &row(
            "decoding one frame, any message",
            &self.frame_decode,
            GOAL_FRAME_INSTRUCTIONS,
        );
        let size = |name: &str, v: u64, goal: u64| {
            format!(
                "  {name:<48} {v:>7} bytes ({:.1} KiB; goal <= {} KiB{})\n",
                v as f64 / 1024.0,
                goal / 1024,
                if v <= goal { ", met" } else { ", not met" }
            )
        };
        t += "image:\n";
        t += &size("flash", self.image.flash_bytes, GOAL_FLASH_BYTES);
        t += &size(
            "static RAM",
            self.image.static_ram_bytes,
            GOAL_STATIC_RAM_BYTES,
        );
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_median_and_max() {
        assert_eq!(
            Spread::of(vec![5, 1, 9, 3]),
            Spread {
                samples: 4,
                median: 5,
                max: 9
            }
        );
        assert_eq!(Spread::of(vec![]), Spread::default());
    }
}
