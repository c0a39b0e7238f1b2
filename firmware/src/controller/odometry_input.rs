//! Where the controller's odometry comes from (method.md §10): the wheels' measured travel when
//! the board has encoders ([`Controller::tick_with_odometry`]), else its own wheel command. The
//! body speeds chosen here drive everything distance-indexed: the segment's distance driven (the
//! EG distance estimate, taught-distance switching), the distance-indexed feedforward, the
//! segment's distance clock through a stop, and the measurement filter's prediction (12).

use crate::drive::BodySpeeds;
use crate::odometry::{body_speeds, WheelTravel};
use crate::smooth::us_to_seconds;

use super::Controller;

/// Odometry state of the controller.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct OdometryInput {
    /// Body speeds over the last tick from the measured wheel travel (`None`: no encoders yet,
    /// the wheel command stands in).
    measured: Option<BodySpeeds>,
    /// Travel reported on ticks that took no time, carried to the next tick that does.
    pending: WheelTravel,
}

impl Controller {
    /// [`Controller::tick`] for a board with wheel encoders: `travel` is how far each wheel
    /// turned since the previous tick (from [`crate::odometry::WheelOdometry`]). From then on
    /// the controller's distance, distance clock and prediction use this measured motion
    /// instead of its own wheel command. Travel that is not finite is ignored.
    pub fn tick_with_odometry(&mut self, now_us: u64, travel: WheelTravel) -> crate::WheelCommand {
        let since_us = self
            .last_tick_us
            .map_or(0, |last_us| now_us.saturating_sub(last_us));
        let travel = if travel.is_finite() {
            self.odometry.pending.plus(travel)
        } else {
            self.odometry.pending
        };
        // The first tick has no interval: its travel is taken over one tick period.
        let period_us = 1_000_000 / u64::from(self.params.tick_hz.max(1));
        let dt_us = if self.last_tick_us.is_some() {
            since_us
        } else {
            period_us
        };
        match body_speeds(&self.params.drive, travel, us_to_seconds(dt_us)) {
            Some(body) => {
                self.odometry.measured = Some(body);
                self.odometry.pending = WheelTravel::ZERO;
            }
            None => self.odometry.pending = travel,
        }
        self.tick(now_us)
    }

    /// The body speeds the robot drove over the last tick: measured by the encoders when the
    /// board reports them, else those of the wheel command.
    pub(super) fn driven(&self) -> BodySpeeds {
        self.odometry.measured.unwrap_or_else(|| self.drive.body())
    }

    /// True when the odometry comes from the wheel encoders.
    pub fn odometry_measured(&self) -> bool {
        self.odometry.measured.is_some()
    }

    /// Adds a tick of `dt_us` at the driven speed to the distance reported in the status.
    pub(super) fn count_distance(&mut self, dt_us: u64) {
        let ds_m = self.driven().v_mps * us_to_seconds(dt_us);
        if ds_m.is_finite() {
            self.status.odometry_m += ds_m;
        }
    }
}
