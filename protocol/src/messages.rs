//! Message types of the vpf link, host <-> MCU.
//!
//! All quantities are SI (metres, seconds, radians) in `f32`; times on the wire are integers in
//! microseconds or milliseconds where the name says so. The wire form is postcard (varints,
//! little-endian floats); sizes are bounded at compile time through [`MaxSize`].

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

/// Version of this protocol. A peer that answers `Hello` with another version must not be driven.
pub const PROTOCOL_VERSION: u16 = 6;

/// Which control law runs (method.md §4, paper (14) and (15)).
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlMode {
    /// Reference tracking alone: omega = omega_t (14).
    #[serde(rename = "rt")]
    Rt,
    /// Feedforward plus reference tracking: omega = k_t omega_t + omega_bar (15).
    #[serde(rename = "ff+rt")]
    FfRt,
}

/// Which geometric constraint the measurement comes from (method.md §3).
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasurementKind {
    /// Trifocal tensor: m = T221/T232, f2 = T223/T232, f1 = 0 (method.md §3.2).
    #[serde(rename = "tt")]
    Tt,
    /// Epipolar geometry: m = e_cx, f1 = f1_times_d / d, f2 = 1/cos^2(phi - psi) (method.md §3.1).
    #[serde(rename = "eg")]
    Eg,
}

/// Where the feedforward omega_bar of FF+RT (15) comes from.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedforward {
    /// The paper's (17): omega_bar = k_m v m_ki / d_min.
    #[serde(rename = "paper-km")]
    PaperKm,
    /// The taught arc: a circular arc through keys i-1 and i turns by 2 atan(m_ki) over the
    /// taught key-to-key distance s_i (teach odometry, `Segment::taught_distance_m`), so
    /// omega_bar = -2 atan(m_ki) v / s_i. Falls back to `PaperKm` where s_i is unknown (0).
    #[serde(rename = "taught-arc")]
    TaughtArc,
    /// The key-to-key rotation: omega_bar = dphi_i v / s_i with dphi_i the heading change from key
    /// i-1 to key i estimated from the two key images (`Segment::rotation_rad`) and s_i the taught
    /// distance. Exact on any path shape, not only on arcs. `PaperKm` where s_i is unknown (0).
    #[serde(rename = "key-rotation")]
    KeyRotation,
    /// `KeyRotation` with a linear curvature profile over each segment: same total turn dphi_i,
    /// ramped so that the chord bearing atan(-m_ki) of key i from key i-1 is also matched (a turn
    /// that starts inside a segment is turned late, not spread over the segment).
    #[serde(rename = "key-rotation-ramp")]
    KeyRotationRamp,
}

/// What ends a segment besides Algorithm 1's image-error trigger: the timeout, and in the
/// `KeyCrossing` form the key image itself (method.md §7.18).
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchTiming {
    /// The paper's: switch at the latest when t > switch_timeout_factor * tau, tau = d_min / v (18).
    #[serde(rename = "paper")]
    Paper,
    /// Switch at the latest when the distance driven since the switch exceeds
    /// switch_timeout_factor * s_i, the taught key spacing (`Segment::taught_distance_m`), so a
    /// spacing longer than 1.1 d_min does not end the segment before the key. Never before tau;
    /// the paper's rule where s_i is unknown (0).
    #[serde(rename = "taught-distance")]
    TaughtDistance,
    /// An extension (method.md §7.18): with TT the segment ends at its key image, on the second
    /// consecutive measurement whose f2 (the remaining fraction of the segment, -1 at the
    /// previous key image, 0 at the target) is at or above 0, at any segment time; the image-error
    /// rises are not used. The timeout is `TaughtDistance`'s, as a backstop. With EG (no f2)
    /// the image-error rule and `TaughtDistance`'s timeout.
    #[serde(rename = "key-crossing")]
    KeyCrossing,
}

/// Differential-drive geometry and limits.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// Wheel radius [m].
    pub wheel_radius_m: f32,
    /// Distance between the two wheel contact points [m].
    pub track_width_m: f32,
    /// Largest wheel speed magnitude [rad/s].
    pub max_wheel_radps: f32,
    /// Largest wheel acceleration magnitude [rad/s^2]; also the deceleration used to stop.
    pub max_wheel_accel_radps2: f32,
    /// Deceleration of the stop after a link loss (`LinkTimeout`) [rad/s^2]: an emergency
    /// stop, harder than the normal limit (the larger of the two is used).
    pub link_loss_decel_radps2: f32,
}

impl Default for DriveParams {
    /// A small indoor robot (Pioneer-like): r = 0.0825 m, track 0.33 m, 12 rad/s, 8 rad/s^2;
    /// after a link loss 80 rad/s^2 (6.6 m/s^2 at the rim): from the wheel speed limit the
    /// wheels stand still 0.15 s after the link timeout.
    fn default() -> Self {
        Self {
            wheel_radius_m: 0.0825,
            track_width_m: 0.33,
            max_wheel_radps: 12.0,
            max_wheel_accel_radps2: 8.0,
            link_loss_decel_radps2: 80.0,
        }
    }
}

/// Every parameter of the on-line controller (method.md §4, Algorithm 1).
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub struct ControlParams {
    /// RT or FF+RT.
    pub mode: ControlMode,
    /// TT or EG measurement.
    pub kind: MeasurementKind,
    /// Lower translational speed of (16) [m/s].
    pub v_min_mps: f32,
    /// Upper translational speed of (16) [m/s].
    pub v_max_mps: f32,
    /// Conservative minimum key-image spacing d_min of (16)-(18) [m].
    pub d_min_m: f32,
    /// Spread sigma of the tanh mapping (16) [-].
    pub sigma: f32,
    /// Feedforward factor k_m < 0 of (17) [-].
    pub k_m: f32,
    /// Source of omega_bar in FF+RT.
    pub feedforward: Feedforward,
    /// Blend the feedforward curvature from its value at a switch to the new segment's over
    /// `v_transition_s` (an extension; false: the paper, omega_bar of (17) follows the segment's
    /// m_ki and steps at a switch, only v is smoothed).
    pub feedforward_blend: bool,
    /// Weight k_t of the RT term in (15) [-] (ignored in RT mode, where it is 1).
    pub k_t: f32,
    /// FF+RT recovery: the RT weight of a segment rises from `k_t` to 1 (a smoothstep) as the
    /// path deviation |m(0) - m_ki| at the reference start goes from half this value to this
    /// value [-]; 0 is off (the paper's fixed k_t). On the path m(0) is about m_ki (method.md §3.3).
    pub k_t_recovery_deviation: f32,
    /// The reference (13) runs from m(0) to 0 over this fraction of the time from its start to
    /// tau, then stays 0 [-] (1: the paper, m_d reaches 0 at tau).
    pub reference_fraction: f32,
    /// Time constant of the firmware's measurement filter [s] (0: off, m held as received):
    /// m is predicted between frames with (12) from the body speeds, each new measurement is
    /// predicted forward by its `age_us` with (12), and the estimate is corrected towards it by
    /// 1 - exp(-dt / this).
    pub measurement_filter_s: f32,
    /// k * tau: the RT gain is k = k_times_tau / tau (paper 6.1: 12.5) [-].
    pub k_times_tau: f32,
    /// TT singularity guard: omega_t fades to 0 as |f2| drops from 2x this to this value [-].
    pub f2_guard: f32,
    /// omega_t fades out over the last `rt_fade_fraction * tau` of each segment [-].
    pub rt_fade_fraction: f32,
    /// omega_t fades in over the first `rt_fade_in_fraction * tau` after the reference starts [-]
    /// (0: no fade-in). With it omega_t starts each segment at 0 with zero slope.
    pub rt_fade_in_fraction: f32,
    /// Switch at the latest when t > switch_timeout_factor * tau (paper: 1.1) [-].
    pub switch_timeout_factor: f32,
    /// What the timeout of the switching rule measures.
    pub switch_timing: SwitchTiming,
    /// Hysteresis of the image-error switch [px]: a rise of the image error counts towards the
    /// switch only when it is also at least this far above the segment's smallest image error
    /// (an extension; 0: the paper, every rise counts).
    pub switch_rise_px: f32,
    /// Duration of the sigmoid transition of v at a switch [s].
    pub v_transition_s: f32,
    /// Controller rate [Hz] (20 to 1000).
    pub tick_hz: u16,
    /// Drive geometry and limits.
    pub drive: DriveParams,
    /// No valid measurement for this long: omega_t = 0, feedforward only [ms].
    pub measurement_timeout_ms: u32,
    /// No valid measurement for this long: stop within the deceleration limit and hold until valid
    /// measurements return, then resume with the reference restarted there [ms]
    /// (> `measurement_timeout_ms`).
    pub measurement_stop_ms: u32,
    /// No message at all for this long: stop with `drive.link_loss_decel_radps2`, report a
    /// fault [ms]. The host resumes the route with `Start` when the link returns.
    pub link_timeout_ms: u32,
}

impl Default for ControlParams {
    /// The paper's form with its 6.2 set (TT, RT, d_min 1.4 m, v in [0.2, 0.4] m/s, sigma 0.1,
    /// k = 12.5/tau, fixed k_t, feedforward (17), switching at two image-error rises or 1.1 tau)
    /// plus only what the method adds to the paper (method.md §4): the smooth TT singularity guard and
    /// the fade-out of omega_t over the last 0.2 tau. k_m = -2 is method.md §3.3's rule
    /// -2 d_min / s for a key spacing s = d_min (the simulator applies the rule to the taught
    /// spacing). No extension is on: no fade-in, no measurement filter, no k_t recovery, full
    /// reference, no feedforward blend. 100 Hz, 250 ms measurement timeout, a stop after 1 s without measurements, 200 ms link
    /// timeout.
    fn default() -> Self {
        Self {
            mode: ControlMode::Rt,
            kind: MeasurementKind::Tt,
            v_min_mps: 0.2,
            v_max_mps: 0.4,
            d_min_m: 1.4,
            sigma: 0.1,
            k_m: -2.0,
            feedforward: Feedforward::PaperKm,
            feedforward_blend: false,
            k_t: 1.0,
            k_t_recovery_deviation: 0.0,
            reference_fraction: 1.0,
            measurement_filter_s: 0.0,
            k_times_tau: 12.5,
            f2_guard: 0.05,
            rt_fade_fraction: 0.2,
            rt_fade_in_fraction: 0.0,
            switch_timeout_factor: 1.1,
            switch_timing: SwitchTiming::Paper,
            switch_rise_px: 0.0,
            v_transition_s: 1.0,
            tick_hz: 100,
            drive: DriveParams::default(),
            measurement_timeout_ms: 250,
            measurement_stop_ms: 1000,
            link_timeout_ms: 200,
        }
    }
}

/// Why a measurement is valid or not. A bit set; `VALID` alone means usable.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct MeasurementFlags(pub u8);

impl MeasurementFlags {
    /// The measurement may drive the controller.
    pub const VALID: u8 = 1 << 0;
    /// Too few matched features for the estimator.
    pub const TOO_FEW_FEATURES: u8 = 1 << 1;
    /// The robust estimator did not converge or had too few inliers.
    pub const ESTIMATION_FAILED: u8 = 1 << 2;
    /// Degenerate geometry (short baseline, planar scene) or |normaliser| too small.
    pub const DEGENERATE: u8 = 1 << 3;
    /// The image is too old to be trusted.
    pub const STALE: u8 = 1 << 4;

    /// A valid measurement.
    pub const fn valid() -> Self {
        Self(Self::VALID)
    }
    /// An invalid measurement with the given reason bits (VALID cleared).
    pub const fn invalid(reason: u8) -> Self {
        Self(reason & !Self::VALID)
    }
    /// True when the VALID bit is set.
    pub const fn is_valid(self) -> bool {
        self.0 & Self::VALID != 0
    }
}

/// One visual measurement for the segment ending at key image `target_index` (method.md §3).
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Increasing sequence number (one per camera frame); older ones are ignored.
    pub seq: u32,
    /// Key image this measurement is taken against.
    pub target_index: u16,
    /// m: T221/T232 (TT) or e_cx (EG) [-].
    pub m: f32,
    /// f2: T223/T232 (TT) or 1/cos^2(phi - psi) (EG) [-].
    pub f2: f32,
    /// f1 * d = sin(phi - psi)/cos^2(phi - psi) for EG; 0 for TT [-].
    pub f1_times_d: f32,
    /// Image error (19) against the target key image [px].
    pub image_error_px: f32,
    /// Inliers of the robust estimate.
    pub inliers: u16,
    /// Time from image capture to sending [us]. The measurement timeout counts from the
    /// capture; the measurement filter predicts m forward by it.
    pub age_us: u32,
    /// Validity and, if invalid, why.
    pub flags: MeasurementFlags,
}

/// One key-image segment of the plan, streamed: the firmware holds a fixed window.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Index of the key image this segment ends at (the first segment ends at key 1).
    pub index: u16,
    /// Key-image curvature m_ki of method.md §3.3 [-].
    pub m_ki: f32,
    /// Distance from key i-1 to key i measured by odometry while teaching [m]; 0 when unknown.
    /// Used by the taught feedforward forms ([`Feedforward::TaughtArc`], [`Feedforward::KeyRotation`],
    /// [`Feedforward::KeyRotationRamp`]), [`SwitchTiming::TaughtDistance`] and the EG distance
    /// estimate.
    pub taught_distance_m: f32,
    /// Heading change from key i-1 to key i estimated from the key images [rad] (positive = left);
    /// used by [`Feedforward::KeyRotation`].
    pub rotation_rad: f32,
    /// True for the last segment of the route: after it the robot stops.
    pub last: bool,
}

/// Messages from the host to the MCU.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub enum HostToMcu {
    /// Opens a session; the MCU answers `HelloAck`. A `session_id` other than the current
    /// session's starts a new session: the MCU forgets the measurement sequence numbers of the
    /// old one (a restarted host numbers from 1 again) but keeps its configuration, plan and
    /// state, which `HelloAck` reports so the host can resume.
    Hello {
        /// The host's [`PROTOCOL_VERSION`].
        protocol_version: u16,
        /// The host session; a host draws a new one each time it starts (never 0).
        session_id: u32,
    },
    /// Sets every controller parameter. Only accepted while not running.
    Configure(ControlParams),
    /// One segment of the plan.
    Segment(Segment),
    /// One visual measurement.
    Measurement(Measurement),
    /// Start (or resume) following the plan.
    Start,
    /// Stop now (decelerate within the limits).
    Stop,
    /// Keeps the link alive when there is nothing else to send.
    Heartbeat,
    /// The plan of the configured route starts at this segment index: the controller takes no
    /// segment before it and no other first one. Sent before the segments, answering
    /// `NeedSegments { from_index: 0 }` (so a lost first segment is asked for again instead of
    /// the route starting at the second).
    PlanFrom {
        /// Index of the plan's first segment.
        first_index: u16,
    },
    /// `Start` in the middle of a segment, after an MCU reset: the host uploaded the plan from
    /// the key image targeted before the reset and tells how far into that segment the robot
    /// was, so the switching timeout keeps its place. Ignored unless the first segment of the
    /// plan is `target_index`; the segment time is taken within [0, the segment's timeout].
    Resume {
        /// The key image the segment ends at.
        target_index: u16,
        /// Segment time t reached before the reset [s].
        t_segment_s: f32,
    },
}

/// Controller state reported in telemetry.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerState {
    /// Not configured or no plan.
    Idle,
    /// Configured, plan present, waiting for `Start`.
    Ready,
    /// Following the plan.
    Running,
    /// Decelerating to a stop (Stop, link loss, lost measurements, plan starvation, a fault).
    Stopping,
    /// Standing still after a stop or a fault.
    Stopped,
    /// The last key image was reached.
    Finished,
}

/// Fault bits (also in `Telemetry::faults`).
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultCode {
    /// No message for `link_timeout_ms`.
    LinkTimeout,
    /// No valid measurement for `measurement_timeout_ms`.
    MeasurementTimeout,
    /// The plan window ran empty while running.
    PlanStarved,
    /// `Configure` carried a parameter out of range.
    BadConfig,
    /// `Hello` carried another protocol version.
    VersionMismatch,
    /// Frames were dropped by the decoder (CRC, COBS, unknown, oversize).
    BadFrames,
    /// The control law or the drive stage produced a non-finite value or a wheel command beyond
    /// the drive limits: the controller stopped within the deceleration limit (state `Stopping`,
    /// then `Stopped`) and holds until the next `Start` or `Configure`.
    InvalidOutput,
    /// No valid measurement for `measurement_stop_ms`: the controller stopped within the
    /// deceleration limit and holds; it resumes by itself when valid measurements return.
    MeasurementLost,
    /// The controller's clock (`now_us` of a tick or a message) went back: it stopped within the
    /// deceleration limit and holds until the next `Start` or `Configure`.
    ClockBackwards,
}

impl FaultCode {
    /// Every fault code, in bit order.
    pub const ALL: [FaultCode; 9] = [
        FaultCode::LinkTimeout,
        FaultCode::MeasurementTimeout,
        FaultCode::PlanStarved,
        FaultCode::BadConfig,
        FaultCode::VersionMismatch,
        FaultCode::BadFrames,
        FaultCode::InvalidOutput,
        FaultCode::MeasurementLost,
        FaultCode::ClockBackwards,
    ];

    /// The bit of this fault in `Telemetry::faults`.
    pub const fn bit(self) -> u16 {
        match self {
            FaultCode::LinkTimeout => 1 << 0,
            FaultCode::MeasurementTimeout => 1 << 1,
            FaultCode::PlanStarved => 1 << 2,
            FaultCode::BadConfig => 1 << 3,
            FaultCode::VersionMismatch => 1 << 4,
            FaultCode::BadFrames => 1 << 5,
            FaultCode::InvalidOutput => 1 << 6,
            FaultCode::MeasurementLost => 1 << 7,
            FaultCode::ClockBackwards => 1 << 8,
        }
    }
}

/// Periodic controller state.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub struct Telemetry {
    /// Controller tick counter.
    pub tick: u32,
    /// State machine state.
    pub state: ControllerState,
    /// Key image currently targeted.
    pub target_index: u16,
    /// Time since the last switch [s].
    pub t_segment_s: f32,
    /// Commanded translational speed [m/s].
    pub v_mps: f32,
    /// Commanded rotational speed [rad/s].
    pub omega_radps: f32,
    /// v of the control law (16) with its transition, before the drive limits [m/s].
    pub v_law_mps: f32,
    /// omega of the control law, before the drive limits [rad/s]: (15) omega_bar + k_t omega_t
    /// in FF+RT, omega_t (14) in RT.
    pub omega_law_radps: f32,
    /// RT term omega_t (14) [rad/s].
    pub omega_t_radps: f32,
    /// Reference m_d(t) (13) [-].
    pub m_d: f32,
    /// Left wheel speed command [rad/s].
    pub wheel_left_radps: f32,
    /// Right wheel speed command [rad/s].
    pub wheel_right_radps: f32,
    /// Distance driven since the last `Configure`, from the wheel encoders (the controller's
    /// odometry; from its own wheel command on a board without encoders) [m].
    pub odometry_m: f32,
    /// Duty the left motor driver held over the last control period, signed (forward
    /// positive), in [-1, 1] (0 on a board that reports none) [-].
    pub left_duty: f32,
    /// Duty the right motor driver held over the last control period [-].
    pub right_duty: f32,
    /// Active fault bits ([`FaultCode::bit`]).
    pub faults: u16,
    /// The MCU's boot id (as in [`HelloAck::boot_id`]): another value means the MCU restarted.
    pub boot_id: u32,
}

/// The MCU's answer to `Hello`: who it is and where it is, so a host can resume a route
/// instead of starting it again.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub struct HelloAck {
    /// The MCU's [`PROTOCOL_VERSION`].
    pub protocol_version: u16,
    /// How many segments the plan window holds.
    pub plan_capacity: u16,
    /// Changes at every start of the MCU (given by the board: a boot counter or a random
    /// number); also in every `Telemetry`, so a host sees a reset.
    pub boot_id: u32,
    /// The session now current (the `Hello`'s).
    pub session_id: u32,
    /// True once a `Configure` was accepted since the MCU started.
    pub configured: bool,
    /// [`params_digest`](crate::params_digest) of the configuration in use (0 when not configured).
    pub params_digest: u32,
    /// Controller state.
    pub state: ControllerState,
    /// Key image targeted.
    pub target_index: u16,
    /// The segment index the plan window expects next (0: none received yet).
    pub next_segment_index: u16,
    /// The route's last segment is in the plan window (or was followed).
    pub last_segment_received: bool,
}

/// Messages from the MCU to the host.
#[derive(Serialize, Deserialize, MaxSize, Clone, Copy, Debug, PartialEq)]
pub enum McuToHost {
    /// Answer to `Hello`.
    HelloAck(HelloAck),
    /// Periodic state.
    Telemetry(Telemetry),
    /// The plan window has room: send segments from this index on.
    NeedSegments {
        /// First segment index wanted.
        from_index: u16,
    },
    /// A fault was raised.
    Fault {
        /// Which one.
        code: FaultCode,
    },
}
