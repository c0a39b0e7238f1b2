//! The plant port of a hardware-in-the-loop rig: a second serial line between a board and a
//! plant emulator (docs/method.md §9). The board's motor driver writes its wheel command there
//! once per control tick; the emulator answers with the encoder counts, which also lets the
//! board run its next tick (lockstep, so the rig is deterministic).
//!
//! Every packet is [`SYNC`], one kind byte, then a fixed-size little-endian payload (so no
//! framing is needed on a lossless line; a wrong sync byte is an error, not a resync).
//!
//! Board to emulator:
//! * [`BoardPacket::Tick`] (`'T'`, 70 bytes): after tick `k`: its time, the wheel command, the
//!   motor drivers' duties, the controller's odometry, what the controller did, the bytes written to the host link so far and the tick's cost.
//! * [`BoardPacket::RxAck`] (`'A'`, 50 bytes): the board has handed every byte received on the
//!   host link so far to its node: the count, the decoder's and the measurement counters, and
//!   the instructions spent on them.
//! * [`BoardPacket::Duty`] (`'D'`, 10 bytes): after a run of the wheel speed loop between two
//!   ticks: the motor drivers' duties from now on.
//! * [`BoardPacket::MotorsOff`] (`'Z'`, 3 bytes): the motors were set to zero by a fault path
//!   (a panic, a CPU fault, an unexpected interrupt); the board then exits with [`exit_code`].
//!
//! Emulator to board:
//! * [`PlantPacket::Go`] (`'G'`, 14 bytes): the encoder counts and the bytes written to the host
//!   link so far; the board runs its next tick once it has received all of them.
//! * [`PlantPacket::Run`] (`'R'`, 10 bytes): the encoder counts at a run of the board's wheel
//!   speed loop between two ticks (the plant sub-stepped to it); answered by one `Duty`.
//! * [`PlantPacket::Expect`] (`'E'`, 6 bytes): the bytes the host will have written to the host
//!   link once its current write is done; the board answers with one `RxAck` when it has handed
//!   that many to its node.
//! * [`PlantPacket::Inject`] (`'P'`, 3 bytes): a rig test: provoke the fault path named.

/// First byte of every packet.
pub const SYNC: u8 = 0xA5;

/// Length of a [`BoardPacket::Tick`], sync and kind included.
pub const TICK_LEN: usize = 70;
/// Length of a [`BoardPacket::RxAck`].
pub const RX_ACK_LEN: usize = 54;
/// Length of a [`BoardPacket::MotorsOff`].
pub const MOTORS_OFF_LEN: usize = 3;
/// Length of a [`PlantPacket::Go`].
pub const GO_LEN: usize = 14;
/// Bytes of a `Run` packet.
pub const RUN_LEN: usize = 10;
/// Bytes of a `Duty` packet.
pub const DUTY_LEN: usize = 10;
/// Length of a [`PlantPacket::Expect`].
pub const EXPECT_LEN: usize = 6;
/// Length of a [`PlantPacket::Inject`].
pub const INJECT_LEN: usize = 3;
/// The longest packet.
pub const MAX_LEN: usize = TICK_LEN;

/// Why the motors were turned off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultPath {
    /// The panic handler ran.
    Panic,
    /// A HardFault (bus, usage or memory fault escalated).
    HardFault,
    /// An interrupt without a handler.
    UnexpectedInterrupt,
    /// The plant port received a malformed packet.
    PlantPortError,
}

impl FaultPath {
    /// Every fault path.
    pub const ALL: [Self; 4] = [
        Self::Panic,
        Self::HardFault,
        Self::UnexpectedInterrupt,
        Self::PlantPortError,
    ];

    /// Its byte on the plant port.
    pub const fn code(self) -> u8 {
        match self {
            Self::Panic => 1,
            Self::HardFault => 2,
            Self::UnexpectedInterrupt => 3,
            Self::PlantPortError => 4,
        }
    }

    /// The fault path of a byte.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.code() == code)
    }
}

/// The board's exit status after a fault path (semihosting): 100 + the fault's code. A clean
/// exit is 0.
pub const fn exit_code(fault: FaultPath) -> u32 {
    100 + fault.code() as u32
}

/// What the controller did on one tick (the rig's view of the controller's internals).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickProbe {
    /// Controller state after the tick, as [`state_code`](crate::plant_port::state_code).
    pub state: u8,
    /// Key image targeted during the tick.
    pub target_index: u16,
    /// The segment ended on this tick.
    pub switched: bool,
    /// v of the control law [m/s].
    pub v_law_mps: f32,
    /// omega of the control law [rad/s].
    pub omega_law_radps: f32,
    /// RT term omega_t [rad/s].
    pub omega_t_radps: f32,
    /// Reference m_d(t).
    pub m_d: f32,
    /// Translational speed of the wheel command [m/s].
    pub v_mps: f32,
    /// Rotational speed of the wheel command [rad/s].
    pub omega_radps: f32,
}

/// One control tick as the board reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickReport {
    /// Ticks done before this one (the first tick is 0).
    pub tick: u32,
    /// The board's time of the tick [us].
    pub time_us: u64,
    /// Left wheel speed command [rad/s].
    pub left_radps: f32,
    /// Right wheel speed command [rad/s].
    pub right_radps: f32,
    /// Duty the left motor driver holds until the next tick [-1, 1].
    pub left_duty: f32,
    /// Duty the right motor driver holds until the next tick [-1, 1].
    pub right_duty: f32,
    /// Distance driven since `Configure` by the controller's odometry [m].
    pub odometry_m: f32,
    /// The controller's internals.
    pub probe: TickProbe,
    /// Bytes written to the host link so far, this tick's frames included.
    pub host_tx_total: u32,
    /// SysTick counts (processor clock) spent in the node's tick, without the UART writes; under
    /// QEMU's `-icount` a fixed number of instructions per count (docs/method.md §9).
    pub tick_systick_counts: u32,
}

/// The board's counters after handing received bytes to its node.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RxAckReport {
    /// Bytes received on the host link and handed to the node so far.
    pub host_rx_total: u32,
    /// Frames decoded into a message.
    pub frames_ok: u32,
    /// Frames dropped (CRC, COBS, unknown message, oversize).
    pub frames_dropped: u32,
    /// Measurements held as current.
    pub used: u32,
    /// Measurements that arrived while not running.
    pub not_running: u32,
    /// Measurements for another key image.
    pub other_target: u32,
    /// Measurements not newer than the newest.
    pub old: u32,
    /// Measurements captured before the latest stop, or older than the measurement timeout.
    pub stale: u32,
    /// Measurements flagged invalid or implausible.
    pub invalid: u32,
    /// CRC errors among the dropped frames.
    pub crc_errors: u32,
    /// COBS errors among the dropped frames.
    pub cobs_errors: u32,
    /// Frames of an unknown message among the dropped ones.
    pub unknown_message: u32,
    /// SysTick counts spent handing these bytes to the node (as `tick_systick_counts`).
    pub systick_counts: u32,
}

/// A packet from the board.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoardPacket {
    /// After a control tick.
    Tick(TickReport),
    /// After received bytes were handled.
    RxAck(RxAckReport),
    /// The motors were turned off by a fault path.
    MotorsOff(FaultPath),
    /// After a run of the wheel speed loop between ticks.
    Duty {
        /// Signed duty of the left motor driver [-1, 1].
        left_duty: f32,
        /// Signed duty of the right motor driver [-1, 1].
        right_duty: f32,
    },
}

/// A packet from the plant emulator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantPacket {
    /// Run the next tick.
    Go {
        /// Left encoder count (cumulative, wrapping).
        left_count: i32,
        /// Right encoder count.
        right_count: i32,
        /// Bytes the host has written to the host link so far.
        host_tx_total: u32,
    },
    /// Run the wheel speed loop once (between two ticks).
    Run {
        /// Left encoder count (cumulative, wrapping).
        left_count: i32,
        /// Right encoder count.
        right_count: i32,
    },
    /// Acknowledge once this many bytes of the host link were handled.
    Expect {
        /// Bytes the host will have written to the host link.
        host_tx_total: u32,
    },
    /// Provoke a fault path (rig test).
    Inject(FaultPath),
}

/// A malformed plant-port packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantPortError {
    /// The first byte is not [`SYNC`].
    BadSync(u8),
    /// The kind byte names no packet.
    UnknownKind(u8),
    /// A fault code names no fault path.
    UnknownFault(u8),
    /// Fewer bytes than the packet needs.
    Short,
}

impl core::fmt::Display for PlantPortError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BadSync(b) => write!(f, "plant port: byte {b:#04x} where the sync byte was due"),
            Self::UnknownKind(k) => write!(f, "plant port: unknown packet kind {k:#04x}"),
            Self::UnknownFault(c) => write!(f, "plant port: unknown fault code {c}"),
            Self::Short => write!(f, "plant port: packet cut short"),
        }
    }
}

/// The code of a controller state on the plant port.
pub fn state_code(state: crate::ControllerState) -> u8 {
    use crate::ControllerState as S;
    match state {
        S::Idle => 0,
        S::Ready => 1,
        S::Running => 2,
        S::Stopping => 3,
        S::Stopped => 4,
        S::Finished => 5,
    }
}

/// The controller state of a code.
pub fn state_from_code(code: u8) -> Option<crate::ControllerState> {
    use crate::ControllerState as S;
    [
        S::Idle,
        S::Ready,
        S::Running,
        S::Stopping,
        S::Stopped,
        S::Finished,
    ]
    .into_iter()
    .find(|s| state_code(*s) == code)
}

/// The length of the packet whose first two bytes are `sync` and `kind` (board to emulator).
pub fn board_packet_len(sync: u8, kind: u8) -> Result<usize, PlantPortError> {
    if sync != SYNC {
        return Err(PlantPortError::BadSync(sync));
    }
    match kind {
        b'T' => Ok(TICK_LEN),
        b'A' => Ok(RX_ACK_LEN),
        b'Z' => Ok(MOTORS_OFF_LEN),
        b'D' => Ok(DUTY_LEN),
        k => Err(PlantPortError::UnknownKind(k)),
    }
}

/// The length of the packet whose first two bytes are `sync` and `kind` (emulator to board).
pub fn plant_packet_len(sync: u8, kind: u8) -> Result<usize, PlantPortError> {
    if sync != SYNC {
        return Err(PlantPortError::BadSync(sync));
    }
    match kind {
        b'G' => Ok(GO_LEN),
        b'R' => Ok(RUN_LEN),
        b'E' => Ok(EXPECT_LEN),
        b'P' => Ok(INJECT_LEN),
        k => Err(PlantPortError::UnknownKind(k)),
    }
}

mod codec;
#[cfg(test)]
mod tests;
