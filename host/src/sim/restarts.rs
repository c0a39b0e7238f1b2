//! The schedule of host and MCU restarts of a run (`[restarts]`), and the counters of the host
//! sessions and MCU boots that a restart retires, so the run's accounting spans all of them.

use super::scenario::restarts::Restart;
use crate::session::{FaultEvent, ResyncStats};
use serde::{Deserialize, Serialize};
use vpf_protocol::DecodeStats;

/// What happens at a restart event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RestartEvent {
    /// The host program stops.
    HostDown,
    /// A new host program starts, with this session id.
    HostUp {
        /// Its session id.
        session_id: u32,
    },
    /// The MCU loses power (or its reset line is held).
    McuDown,
    /// The MCU boots, with this boot id.
    McuUp {
        /// Its boot id.
        boot_id: u32,
    },
}

/// Counters of the host sessions that ended.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RetiredHosts {
    /// Frames they wrote.
    pub frames_sent: u64,
    /// Their decoders' counters.
    pub decode: DecodeStats,
    /// Their resynchronisation counters.
    pub resync: ResyncStats,
    /// The faults they received.
    pub faults: Vec<FaultEvent>,
    /// Valid measurements that were in processing when their host stopped.
    pub measurements_lost: u64,
}

/// The restarts of one run, in time order, and where the run is in them.
#[derive(Clone, Debug, Default)]
pub struct RestartSchedule {
    host: Vec<Restart>,
    mcu: Vec<Restart>,
    host_k: usize,
    mcu_k: usize,
    host_down: bool,
    mcu_down: bool,
    /// Counters of the host sessions and MCU boots that ended.
    pub retired_hosts: RetiredHosts,
    /// Decoder counters of the MCU boots that ended.
    pub retired_mcu_decode: DecodeStats,
}

impl RestartSchedule {
    /// Host sessions opened so far.
    pub fn host_sessions(&self) -> u32 {
        self.host_k as u32 + 1
    }

    /// MCU boots so far.
    pub fn mcu_boots(&self) -> u32 {
        self.mcu_k as u32 + 1
    }
}

impl RestartSchedule {
    /// The schedule of `host` restarts and `mcu` resets.
    pub fn new(host: Vec<Restart>, mcu: Vec<Restart>) -> Self {
        Self {
            host,
            mcu,
            ..Self::default()
        }
    }

    /// The time of the next event [us] (`u64::MAX`: none).
    pub fn next_us(&self) -> u64 {
        let next = |list: &[Restart], k: usize, down: bool| {
            list.get(k)
                .map_or(u64::MAX, |r| if down { r.up_us } else { r.down_us })
        };
        next(&self.host, self.host_k, self.host_down).min(next(
            &self.mcu,
            self.mcu_k,
            self.mcu_down,
        ))
    }

    /// The events due at `t_us`, in order; the schedule moves past them.
    pub fn due(&mut self, t_us: u64) -> Vec<RestartEvent> {
        let mut events = Vec::new();
        // Session 1 was the first host's, boot 1 the MCU's first.
        while let Some(up) = step(&self.host, &mut self.host_k, &mut self.host_down, t_us) {
            events.push(if up {
                RestartEvent::HostUp {
                    session_id: self.host_k as u32 + 1,
                }
            } else {
                RestartEvent::HostDown
            });
        }
        while let Some(up) = step(&self.mcu, &mut self.mcu_k, &mut self.mcu_down, t_us) {
            events.push(if up {
                RestartEvent::McuUp {
                    boot_id: self.mcu_k as u32 + 1,
                }
            } else {
                RestartEvent::McuDown
            });
        }
        events
    }

    /// True while the host program is stopped.
    pub fn host_down(&self) -> bool {
        self.host_down
    }

    /// True while the MCU is off.
    pub fn mcu_down(&self) -> bool {
        self.mcu_down
    }
}

/// The next transition of one end due at `t_us`: `Some(false)` it goes down, `Some(true)` it is
/// back (and `k` moves to its next restart), `None` nothing is due.
fn step(list: &[Restart], k: &mut usize, down: &mut bool, t_us: u64) -> Option<bool> {
    let r = list.get(*k)?;
    if !*down && r.down_us <= t_us {
        *down = true;
        Some(false)
    } else if *down && r.up_us <= t_us {
        *down = false;
        *k += 1;
        Some(true)
    } else {
        None
    }
}

/// The counters of `a` and `b` added (saturating).
pub fn add_decode_stats(a: &DecodeStats, b: &DecodeStats) -> DecodeStats {
    DecodeStats {
        frames_ok: a.frames_ok.saturating_add(b.frames_ok),
        crc_errors: a.crc_errors.saturating_add(b.crc_errors),
        cobs_errors: a.cobs_errors.saturating_add(b.cobs_errors),
        unknown_message: a.unknown_message.saturating_add(b.unknown_message),
        oversize: a.oversize.saturating_add(b.oversize),
    }
}

/// The counters of `a` and `b` added.
pub fn add_resync(a: &ResyncStats, b: &ResyncStats) -> ResyncStats {
    ResyncStats {
        restarts: a.restarts + b.restarts,
        mcu_resets: a.mcu_resets + b.mcu_resets,
        adopted: a.adopted + b.adopted,
        configures: a.configures + b.configures,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_come_in_order_with_new_ids() {
        let r = |down_us, up_us| Restart { down_us, up_us };
        let mut s = RestartSchedule::new(vec![r(10, 20), r(30, 40)], vec![r(15, 16)]);
        assert_eq!(s.next_us(), 10);
        assert!(s.due(9).is_empty());
        assert_eq!(s.due(10), vec![RestartEvent::HostDown]);
        assert!(s.host_down());
        assert_eq!(s.next_us(), 15);
        assert_eq!(
            s.due(16),
            vec![RestartEvent::McuDown, RestartEvent::McuUp { boot_id: 2 }]
        );
        assert_eq!(s.due(20), vec![RestartEvent::HostUp { session_id: 2 }]);
        assert_eq!(
            s.due(100),
            vec![
                RestartEvent::HostDown,
                RestartEvent::HostUp { session_id: 3 }
            ]
        );
        assert_eq!(s.next_us(), u64::MAX);
    }
}

/// How the host kept in step with the controller over the run (`session` in metrics.json).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SessionAccounting {
    /// Host sessions opened (1 plus the host restarts).
    pub host_sessions: u32,
    /// Times the MCU booted (1 plus the resets).
    pub mcu_boots: u32,
    /// MCU resets the host saw (boot id changed or tick counter went back).
    pub mcu_resets_seen: u32,
    /// Routes a new host session found running with its configuration and resumed, without a
    /// Configure.
    pub routes_adopted: u32,
    /// Configures sent over all sessions.
    pub configures: u32,
    /// `Start`s the host sent again to a controller that had stopped without being asked (after
    /// a link loss or a starved plan).
    pub restarts_after_stop: u32,
}

impl SessionAccounting {
    /// From the sessions' resynchronisation counters and the numbers of sessions and boots.
    pub fn new(resync: &ResyncStats, host_sessions: u32, mcu_boots: u32) -> Self {
        Self {
            host_sessions,
            mcu_boots,
            mcu_resets_seen: resync.mcu_resets,
            routes_adopted: resync.adopted,
            configures: resync.configures,
            restarts_after_stop: resync.restarts,
        }
    }
}
