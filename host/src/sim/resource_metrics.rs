//! What a run costs the host and what it holds in the firmware: wall time (per simulated
//! kilometre), the host process's peak resident memory, and the size of the firmware's node with
//! its plan window, which does not grow with the route.

use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Resources of one run.
///
/// The wall time and the host memory are measurements of the machine, not of the simulated
/// run: two runs of the same seed compare equal whatever they took (`PartialEq` compares the
/// firmware's figures only).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct ResourceMetrics {
    /// Wall time of the closed loop (teach phase excluded) [s].
    pub wall_time_s: f64,
    /// Wall time per simulated kilometre driven [s/km] (0 when nothing was driven).
    pub wall_time_per_km_s: f64,
    /// Peak resident memory of the host process so far (`VmHWM` of `/proc/self/status`), when
    /// known [KiB]. Several runs in one process (`--runs`) share it.
    pub host_peak_memory_kib: Option<u64>,
    /// Size of the firmware node, the plan window included: the controller's whole RAM state,
    /// the same for every route [bytes].
    pub firmware_node_bytes: usize,
    /// Segments the firmware's plan window holds, whatever the route's length.
    pub plan_window_segments: usize,
}

impl PartialEq for ResourceMetrics {
    fn eq(&self, other: &Self) -> bool {
        self.firmware_node_bytes == other.firmware_node_bytes
            && self.plan_window_segments == other.plan_window_segments
    }
}

impl ResourceMetrics {
    /// The resources of a run that took `wall` and drove `distance_m`.
    pub fn measure(wall: Duration, distance_m: f64) -> Self {
        let wall_time_s = wall.as_secs_f64();
        let km = distance_m / 1000.0;
        Self {
            wall_time_s,
            wall_time_per_km_s: if km > 0.0 { wall_time_s / km } else { 0.0 },
            host_peak_memory_kib: peak_memory_kib(),
            ..Self::firmware()
        }
    }

    /// The firmware's figures alone (the host's left at 0).
    pub fn firmware() -> Self {
        Self {
            firmware_node_bytes: std::mem::size_of::<vpf_firmware::Node>(),
            plan_window_segments: vpf_firmware::PLAN_CAPACITY,
            ..Self::default_host()
        }
    }

    const fn default_host() -> Self {
        Self {
            wall_time_s: 0.0,
            wall_time_per_km_s: 0.0,
            host_peak_memory_kib: None,
            firmware_node_bytes: 0,
            plan_window_segments: 0,
        }
    }
}

/// `VmHWM` of `/proc/self/status` [KiB], `None` where there is no such file or line.
pub fn peak_memory_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    parse_vm_hwm_kib(&status)
}

fn parse_vm_hwm_kib(status: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.trim_start_matches("VmHWM:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_memory_is_read_from_the_status_text() {
        let text = "Name:\tvpf\nVmPeak:\t  20000 kB\nVmHWM:\t   12345 kB\nVmRSS:\t 100 kB\n";
        assert_eq!(parse_vm_hwm_kib(text), Some(12345));
        assert_eq!(parse_vm_hwm_kib("Name: x\n"), None);
        if std::path::Path::new("/proc/self/status").exists() {
            assert!(peak_memory_kib().is_some_and(|k| k > 0));
        }
    }

    #[test]
    fn wall_time_per_km_and_equality_of_the_firmware_figures() {
        let a = ResourceMetrics::measure(Duration::from_secs(10), 2000.0);
        assert!((a.wall_time_per_km_s - 5.0).abs() < 1e-12);
        assert_eq!(
            ResourceMetrics::measure(Duration::ZERO, 0.0).wall_time_per_km_s,
            0.0
        );
        let b = ResourceMetrics::measure(Duration::from_secs(99), 1.0);
        assert_eq!(a, b, "host figures are not compared");
        assert_eq!(a.plan_window_segments, vpf_firmware::PLAN_CAPACITY);
        assert!(a.firmware_node_bytes > 0);
        assert_ne!(a, ResourceMetrics::default());
    }
}
