//! The `[restarts]` section: the host program or the MCU restarting during the route, to show
//! that the session resynchronises (method.md §7.13) and the route completes.

use super::checks::non_negative;
use crate::sim::error::SimError;
use serde::{Deserialize, Serialize};

/// Restarts of either end of the link during the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RestartsSection {
    /// Times at which the host program stops [s]; each time a new host process (a new session
    /// id) starts `host_down_s` later. Measurements in processing are lost.
    pub host_restart_at_s: Vec<f64>,
    /// How long the host is gone at each restart [s] (default 0.5).
    pub host_down_s: Option<f64>,
    /// Times at which the MCU resets [s]: its motor outputs go to 0 at once, bytes sent to it are
    /// lost, and it boots `mcu_down_s` later with a new boot id and no configuration.
    pub mcu_reset_at_s: Vec<f64>,
    /// How long the MCU is off at each reset [s] (default 0.1).
    pub mcu_down_s: Option<f64>,
}

/// Default time the host is gone at a restart [s].
pub const HOST_DOWN_S: f64 = 0.5;
/// Default time the MCU is off at a reset [s].
pub const MCU_DOWN_S: f64 = 0.1;

/// One restart, in microseconds of simulated time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Restart {
    /// When the end goes down [us].
    pub down_us: u64,
    /// When it is back [us].
    pub up_us: u64,
}

impl RestartsSection {
    /// The host restarts, in time order.
    pub fn host_restarts(&self, origin: &str) -> Result<Vec<Restart>, SimError> {
        let down_s = self.host_down_s.unwrap_or(HOST_DOWN_S);
        let fields = ("restarts.host_restart_at_s", "restarts.host_down_s");
        restarts(origin, fields, &self.host_restart_at_s, down_s)
    }

    /// The MCU resets, in time order.
    pub fn mcu_resets(&self, origin: &str) -> Result<Vec<Restart>, SimError> {
        let down_s = self.mcu_down_s.unwrap_or(MCU_DOWN_S);
        let fields = ("restarts.mcu_reset_at_s", "restarts.mcu_down_s");
        restarts(origin, fields, &self.mcu_reset_at_s, down_s)
    }

    /// Checks every value.
    pub fn build(&self, origin: &str) -> Result<(), SimError> {
        self.host_restarts(origin)?;
        self.mcu_resets(origin)?;
        Ok(())
    }

    /// True when the section asks for anything.
    pub fn any(&self) -> bool {
        !self.host_restart_at_s.is_empty() || !self.mcu_reset_at_s.is_empty()
    }
}

/// The restarts at `at_s`, each `down_s` long; `fields` are (times, duration) for the errors.
fn restarts(
    origin: &str,
    (at_field, down_field): (&str, &str),
    at_s: &[f64],
    down_s: f64,
) -> Result<Vec<Restart>, SimError> {
    non_negative(origin, down_field, down_s)?;
    let mut out = Vec::with_capacity(at_s.len());
    for (i, &t_s) in at_s.iter().enumerate() {
        let field = format!("{at_field}[{i}]");
        non_negative(origin, &field, t_s)?;
        let down_us = (t_s * 1e6).round() as u64;
        let up_us = down_us + (down_s * 1e6).round() as u64;
        if let Some(prev) = out.last().copied().map(|r: Restart| r.up_us) {
            if down_us < prev {
                return Err(SimError::field(
                    origin,
                    &field,
                    format!("= {t_s} must come after the previous restart is over"),
                ));
            }
        }
        out.push(Restart { down_us, up_us });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restarts_are_checked_and_ordered() {
        let r = RestartsSection {
            host_restart_at_s: vec![10.0, 20.0],
            host_down_s: Some(1.0),
            mcu_reset_at_s: vec![5.0],
            mcu_down_s: None,
        };
        assert_eq!(
            r.host_restarts("t").unwrap(),
            vec![
                Restart {
                    down_us: 10_000_000,
                    up_us: 11_000_000
                },
                Restart {
                    down_us: 20_000_000,
                    up_us: 21_000_000
                }
            ]
        );
        assert_eq!(r.mcu_resets("t").unwrap()[0].up_us, 5_100_000);
        let overlapping = RestartsSection {
            host_restart_at_s: vec![10.0, 10.5],
            host_down_s: Some(1.0),
            ..RestartsSection::default()
        };
        let e = overlapping.build("f.toml").unwrap_err().to_string();
        assert!(
            e.contains("f.toml") && e.contains("restarts.host_restart_at_s[1]"),
            "{e}"
        );
        let negative = RestartsSection {
            mcu_reset_at_s: vec![f64::NAN],
            ..RestartsSection::default()
        };
        let e = negative.build("f.toml").unwrap_err().to_string();
        assert!(e.contains("restarts.mcu_reset_at_s[0]"), "{e}");
    }
}
