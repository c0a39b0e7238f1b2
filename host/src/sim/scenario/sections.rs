//! The sections about the run rather than the world: image noise, estimator, rates, the serial
//! link, the robot, the teach odometry, metrics and the noise sweep.

use super::checks::{non_negative, positive, probability};
use crate::link::{
    BurstConfig, FaultConfig, LineConfig, Outage, OutageDirection, SimLink, SimLinkConfig,
    SimLinkConfigError,
};
use crate::sim::error::SimError;
use crate::sim::plant::{PlantConfig, Wheels};
use crate::sim::teach::OdometryModel;
use serde::{Deserialize, Serialize};
use vpf_protocol::DriveParams;

/// Gaussian pixel noise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSection {
    /// Standard deviation on each coordinate of the current images [px].
    pub pixel_sigma_px: f64,
    /// Standard deviation on the key images (rendered once at teach time) [px]; default: as above.
    pub key_pixel_sigma_px: Option<f64>,
}

impl Default for NoiseSection {
    fn default() -> Self {
        Self {
            pixel_sigma_px: 1.0,
            key_pixel_sigma_px: None,
        }
    }
}

impl NoiseSection {
    /// Checks the noise levels.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        non_negative(origin, "noise.pixel_sigma_px", self.pixel_sigma_px)?;
        if let Some(k) = self.key_pixel_sigma_px {
            non_negative(origin, "noise.key_pixel_sigma_px", k)?;
        }
        Ok(())
    }
}

/// Host estimator options.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorSection {
    /// Estimate all 27 tensor elements instead of the 12 of planar motion (method.md §3.2).
    pub full_tensor: bool,
    /// Estimate all 9 essential elements instead of the 4 of planar motion (method.md §3.1).
    pub full_essential: bool,
    /// Fit with RANSAC (the simulator's matches have no outliers, so it is off by default).
    pub ransac: bool,
    /// A measurement on fewer inliers is flagged invalid (`TOO_FEW_FEATURES`, method.md
    /// §7.13); default [`DEFAULT_MIN_INLIERS`], the paper's real-robot rule. `vpf sim
    /// --min-inliers N` overrides it.
    pub min_inliers: usize,
    /// An EG measurement whose rays, once the best rotation is removed, differ by a median angle
    /// below this [rad] is flagged invalid (`DEGENERATE`, method.md §7.14): the baseline to the
    /// target is too short. Default [`DEFAULT_MIN_PARALLAX_RAD`]; 0 turns the rule off.
    pub min_parallax_rad: f64,
}

/// Default of `estimator.min_inliers`: the paper's real robot stopped below 30 matches.
pub const DEFAULT_MIN_INLIERS: usize = 30;

/// Default of `estimator.min_parallax_rad` (method.md §7.14).
pub use crate::vision::measure::DEFAULT_MIN_PARALLAX_RAD;

impl Default for EstimatorSection {
    fn default() -> Self {
        Self {
            full_tensor: false,
            full_essential: false,
            ransac: false,
            min_inliers: DEFAULT_MIN_INLIERS,
            min_parallax_rad: DEFAULT_MIN_PARALLAX_RAD,
        }
    }
}

/// Rates and latency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RatesSection {
    /// Camera frame rate [Hz].
    pub camera_hz: f64,
    /// Controller (firmware) tick rate [Hz], 20 to 1000 (checked with the controller).
    pub controller_hz: u16,
    /// Time from image capture to the measurement being written to the link [ms].
    pub processing_latency_ms: f64,
    /// Plant integration step [us].
    pub plant_step_us: u64,
}

impl Default for RatesSection {
    fn default() -> Self {
        Self {
            camera_hz: 30.0,
            controller_hz: 100,
            processing_latency_ms: 10.0,
            plant_step_us: 1000,
        }
    }
}

impl RatesSection {
    /// Checks the camera rate, the latency and the plant step.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        positive(origin, "rates.camera_hz", self.camera_hz)?;
        if self.camera_hz > 1000.0 {
            return Err(SimError::field(
                origin,
                "rates.camera_hz",
                format!("= {} must be <= 1000", self.camera_hz),
            ));
        }
        non_negative(
            origin,
            "rates.processing_latency_ms",
            self.processing_latency_ms,
        )?;
        if !(1..=10_000).contains(&self.plant_step_us) {
            return Err(SimError::field(
                origin,
                "rates.plant_step_us",
                format!("= {} must be in 1..=10000", self.plant_step_us),
            ));
        }
        Ok(())
    }
}

/// The simulated serial line (both directions alike, each with its own fault streams) and its
/// outages.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkSection {
    /// Line rate [bit/s].
    pub baud: u32,
    /// Delay after a byte's last bit [us].
    pub latency_us: u64,
    /// Transmit queue capacity [bytes]; none: unbounded.
    pub tx_queue_bytes: Option<usize>,
    /// Probability that a byte is lost.
    pub drop_probability: f64,
    /// Probability that a bit is flipped.
    pub bit_flip_probability: f64,
    /// Burst errors (`[link.burst]`); none: no bursts.
    pub burst: Option<BurstSection>,
    /// Outages (`[[link.outages]]`).
    pub outages: Vec<OutageSection>,
}

/// Burst errors of the line: a two-state chain per byte ([`BurstConfig`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BurstSection {
    /// Probability that a byte outside a burst starts one.
    pub enter_probability: f64,
    /// Mean burst length [bytes], at least 1.
    pub mean_length_bytes: f64,
    /// Probability that a byte inside a burst is lost (default 1).
    #[serde(default = "one")]
    pub drop_probability: f64,
    /// Probability that a bit of a byte inside a burst is flipped (default 0).
    #[serde(default)]
    pub bit_flip_probability: f64,
}

fn one() -> f64 {
    1.0
}

/// One outage of the line ([`Outage`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutageSection {
    /// Start, in simulated time since the host opened the session [s].
    pub start_s: f64,
    /// Length [s].
    pub duration_s: f64,
    /// The directions cut (default both).
    #[serde(default = "both")]
    pub direction: OutageDirection,
}

fn both() -> OutageDirection {
    OutageDirection::Both
}

impl Default for LinkSection {
    fn default() -> Self {
        Self {
            baud: 115_200,
            latency_us: 1_000,
            tx_queue_bytes: Some(4096),
            drop_probability: 0.0,
            bit_flip_probability: 0.0,
            burst: None,
            outages: Vec::new(),
        }
    }
}

impl LinkSection {
    /// The link (its seed 0: a run sets its own), checked by building a link with it.
    pub fn build(&self, origin: &str) -> Result<SimLinkConfig, SimError> {
        let line = LineConfig {
            baud: self.baud,
            latency_us: self.latency_us,
            tx_queue_bytes: self.tx_queue_bytes,
            faults: FaultConfig {
                drop_probability: self.drop_probability,
                bit_flip_probability: self.bit_flip_probability,
                burst: self.burst.map(|b| BurstConfig {
                    enter_probability: b.enter_probability,
                    mean_length_bytes: b.mean_length_bytes,
                    drop_probability: b.drop_probability,
                    bit_flip_probability: b.bit_flip_probability,
                }),
            },
        };
        let link = SimLinkConfig {
            outages: self
                .outages
                .iter()
                .map(|o| Outage {
                    start_s: o.start_s,
                    duration_s: o.duration_s,
                    direction: o.direction,
                })
                .collect(),
            ..SimLinkConfig::symmetric(line, 0)
        };
        match SimLink::new(link.clone()) {
            Ok(_) => Ok(link),
            Err(SimLinkConfigError::ZeroBaud(_)) => {
                Err(SimError::field(origin, "link.baud", "= 0 must be >= 1"))
            }
            Err(SimLinkConfigError::BadProbability { field, value, .. }) => {
                probability(origin, &format!("link.{field}"), value)?;
                Err(SimError::field(
                    origin,
                    "link",
                    format!(": {field} = {value}"),
                ))
            }
            Err(SimLinkConfigError::BadBurstLength { value, .. }) => Err(SimError::field(
                origin,
                "link.burst.mean_length_bytes",
                format!("= {value} must be >= 1"),
            )),
            Err(SimLinkConfigError::BadOutage {
                index,
                field,
                value,
            }) => {
                let must = if field == "start_s" { ">= 0" } else { "> 0" };
                Err(SimError::field(
                    origin,
                    &format!("link.outages[{index}].{field}"),
                    format!("= {value} must be finite and {must}"),
                ))
            }
        }
    }
}

/// The robot: drive geometry and limits (also sent to the firmware) and wheel slip noise (the
/// motors and encoders are `[motor]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSection {
    /// Wheel radius [m].
    pub wheel_radius_m: f64,
    /// Track width [m].
    pub track_width_m: f64,
    /// Wheel speed limit [rad/s].
    pub max_wheel_radps: f64,
    /// Wheel acceleration limit [rad/s^2].
    pub max_wheel_accel_radps2: f64,
    /// Wheel deceleration of the firmware's stop after a link loss [rad/s^2].
    pub link_loss_decel_radps2: f64,
    /// Wheel speed noise [rad/s] (0: none).
    pub wheel_noise_radps: f64,
}

impl Default for PlantSection {
    fn default() -> Self {
        let d = DriveParams::default();
        Self {
            wheel_radius_m: f64::from(d.wheel_radius_m),
            track_width_m: f64::from(d.track_width_m),
            max_wheel_radps: f64::from(d.max_wheel_radps),
            max_wheel_accel_radps2: f64::from(d.max_wheel_accel_radps2),
            link_loss_decel_radps2: f64::from(d.link_loss_decel_radps2),
            wheel_noise_radps: 0.0,
        }
    }
}

/// The simulated robot as the plant section describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    /// Geometry of the simulated wheels.
    pub wheels: Wheels,
    /// Actuator imperfections.
    pub actuators: PlantConfig,
    /// Drive parameters sent to the firmware.
    pub drive: DriveParams,
}

impl PlantSection {
    /// Builds the robot.
    pub fn build(&self, origin: &str) -> Result<Robot, SimError> {
        positive(origin, "plant.wheel_radius_m", self.wheel_radius_m)?;
        positive(origin, "plant.track_width_m", self.track_width_m)?;
        positive(origin, "plant.max_wheel_radps", self.max_wheel_radps)?;
        positive(
            origin,
            "plant.max_wheel_accel_radps2",
            self.max_wheel_accel_radps2,
        )?;
        positive(
            origin,
            "plant.link_loss_decel_radps2",
            self.link_loss_decel_radps2,
        )?;
        non_negative(origin, "plant.wheel_noise_radps", self.wheel_noise_radps)?;
        Ok(Robot {
            wheels: Wheels {
                wheel_radius_m: self.wheel_radius_m,
                track_width_m: self.track_width_m,
            },
            actuators: PlantConfig {
                wheel_noise_radps: self.wheel_noise_radps,
            },
            drive: DriveParams {
                wheel_radius_m: self.wheel_radius_m as f32,
                track_width_m: self.track_width_m as f32,
                max_wheel_radps: self.max_wheel_radps as f32,
                max_wheel_accel_radps2: self.max_wheel_accel_radps2 as f32,
                link_loss_decel_radps2: self.link_loss_decel_radps2 as f32,
            },
        })
    }
}

/// The teach drive's wheel odometry, which gives the taught key spacings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TeachSection {
    /// Standard deviation of each wheel's distance scale error, drawn once per run [-]; and of
    /// each wheel's distance random walk after 1 m [sqrt(m)]: `odometry_noise_fraction *
    /// sqrt(L * 1 m)` after L metres, whatever the path's sample step.
    pub odometry_noise_fraction: f64,
    /// Drift of the odometry heading per metre driven [rad/m] (a gyro or wheel-radius bias;
    /// it moves the odometry pose, not the taught distances).
    pub heading_drift_radpm: f64,
}

impl Default for TeachSection {
    fn default() -> Self {
        Self {
            odometry_noise_fraction: 0.01,
            heading_drift_radpm: 0.0,
        }
    }
}

impl TeachSection {
    /// The odometry model of a robot with this track width [m].
    pub fn build(&self, origin: &str, track_width_m: f64) -> Result<OdometryModel, SimError> {
        non_negative(
            origin,
            "teach.odometry_noise_fraction",
            self.odometry_noise_fraction,
        )?;
        if self.odometry_noise_fraction > 0.2 {
            return Err(SimError::field(
                origin,
                "teach.odometry_noise_fraction",
                format!("= {} must be <= 0.2", self.odometry_noise_fraction),
            ));
        }
        super::checks::finite(
            origin,
            "teach.heading_drift_radpm",
            self.heading_drift_radpm,
        )?;
        Ok(OdometryModel {
            noise_fraction: self.odometry_noise_fraction,
            heading_drift_radpm: self.heading_drift_radpm,
            track_width_m,
        })
    }
}

/// Metric options.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Half width of the window around a switch for the `*_omega_step_at_switch_radps` figures [s]
    /// (default 0.1: the last ticks of the old segment and the new segment's first measurements).
    pub switch_window_s: f64,
    /// Settled errors are taken once the target key image is at least this one.
    pub settled_from_key: u16,
    /// A key image is reached when the robot passes within this distance of its taught
    /// position [m].
    pub reach_radius_m: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            switch_window_s: 0.1,
            settled_from_key: 6,
            reach_radius_m: 0.3,
        }
    }
}

impl MetricsSection {
    /// Checks the window and the reach radius.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        non_negative(origin, "metrics.switch_window_s", self.switch_window_s)?;
        positive(origin, "metrics.reach_radius_m", self.reach_radius_m)
    }
}

/// A Monte Carlo sweep over pixel noise levels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// Pixel noise levels [px].
    pub pixel_sigma_px: Vec<f64>,
    /// Runs (seeds) per level; `vpf sim --runs N` overrides it.
    pub runs_per_level: usize,
}

impl SweepSection {
    /// Checks the levels and the run count.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        if self.pixel_sigma_px.is_empty() {
            return Err(SimError::field(origin, "sweep.pixel_sigma_px", "is empty"));
        }
        for v in &self.pixel_sigma_px {
            non_negative(origin, "sweep.pixel_sigma_px", *v)?;
        }
        if self.runs_per_level == 0 {
            return Err(SimError::field(
                origin,
                "sweep.runs_per_level",
                "= 0 must be >= 1",
            ));
        }
        Ok(())
    }
}
