//! The switch figures of a run (`switches` in `metrics.json`): how many segments ended by each
//! cause, the share the timeout ended, and the along-path error at the switches by cause
//! (docs/scenarios.md, "switches").

use super::recorder::SwitchEvent;
use serde::{Deserialize, Serialize};
use vpf_firmware::SwitchCause;

/// Switch counts by cause and the along-path error at the switches (0 where there is none).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SwitchMetrics {
    /// Switches, the route end included.
    pub total: u64,
    /// Switches the image-error trigger made (two rises after tau).
    pub image_error: u64,
    /// Switches the timeout made (1.1 tau, or the taught distance).
    pub timeout: u64,
    /// Switches the key-crossing form's f2 rule made (method.md §7.18).
    pub key_crossing: u64,
    /// The end of the route's last segment (0 or 1).
    pub route_end: u64,
    /// Switches whose cause the MCU did not tell.
    pub cause_untold: u64,
    /// `timeout / (image_error + timeout + key_crossing)`: the share of switches to a next key
    /// image the timeout made (0 without such switches).
    pub timeout_share: f64,
    /// Mean signed along-path error (robot arc length minus the key's) of the switches to a
    /// next key image [m]: < 0 they come early, short of the key.
    pub mean_along_path_error_m: f64,
    /// Mean |along-path error| of the switches to a next key image [m].
    pub mean_abs_along_path_error_m: f64,
    /// Largest |along-path error| of the switches to a next key image [m].
    pub max_abs_along_path_error_m: f64,
    /// Mean signed along-path error of the image-error switches [m].
    pub image_error_mean_along_path_error_m: f64,
    /// Mean |along-path error| of the image-error switches [m].
    pub image_error_mean_abs_along_path_error_m: f64,
    /// Largest |along-path error| of the image-error switches [m].
    pub image_error_max_abs_along_path_error_m: f64,
    /// Mean signed along-path error of the timeout switches [m].
    pub timeout_mean_along_path_error_m: f64,
    /// Mean |along-path error| of the timeout switches [m].
    pub timeout_mean_abs_along_path_error_m: f64,
    /// Largest |along-path error| of the timeout switches [m].
    pub timeout_max_abs_along_path_error_m: f64,
    /// Share of the image-error switches that came short of their key image (along-path error
    /// < 0) [-].
    pub image_error_early_share: f64,
    /// Share of the timeout switches that came short of their key image [-].
    pub timeout_early_share: f64,
    /// Mean signed along-path error of the key-crossing switches [m].
    pub key_crossing_mean_along_path_error_m: f64,
    /// Largest |along-path error| of the key-crossing switches [m].
    pub key_crossing_max_abs_along_path_error_m: f64,
    /// Signed along-path error at the route end [m] (0 when the route did not end).
    pub route_end_along_path_error_m: f64,
    /// Mean |lateral error| at the switches to a next key image [m].
    pub mean_abs_lateral_error_m: f64,
    /// Mean |heading error| at the switches to a next key image [rad].
    pub mean_abs_heading_error_rad: f64,
    /// Mean |m(0)| of the segments a switch started (those with a measurement): the size of
    /// the reference (13) each segment must follow down to 0 [-].
    pub mean_abs_m0: f64,
    /// Share of consecutive segment pairs (both with m(0)) whose m(0) changes sign: near 1 an
    /// alternation from one segment to the next (on a straight, an oscillation about the path),
    /// near 0 a steady side (on a bend) [-].
    pub m0_sign_changes: f64,
    /// Gain of the heading error from one switch to the next, the least-squares slope g of
    /// e_(n+1) = g e_n over consecutive switches to a next key image: near -1 each segment hands
    /// the next one its heading error with the sign turned, and the errors alternate without
    /// dying out (|g| > 1: they grow); near 0 a segment removes it (method.md §7.15) [-].
    pub heading_flip_gain: f64,
}

/// Least-squares slope of e_(n+1) against e_n over consecutive finite values (0 without any).
pub fn flip_gain(errors: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for w in errors.windows(2) {
        if w[0].is_finite() && w[1].is_finite() {
            num += w[0] * w[1];
            den += w[0] * w[0];
        }
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// Mean, mean of |x| and max of |x| of the finite values (0s when there are none).
fn signed_and_abs(values: impl Iterator<Item = f64>) -> (f64, f64, f64) {
    let (mut n, mut sum, mut sum_abs, mut max_abs) = (0usize, 0.0, 0.0, 0.0f64);
    for v in values.filter(|v| v.is_finite()) {
        n += 1;
        sum += v;
        sum_abs += v.abs();
        max_abs = max_abs.max(v.abs());
    }
    if n == 0 {
        (0.0, 0.0, 0.0)
    } else {
        (sum / n as f64, sum_abs / n as f64, max_abs)
    }
}

/// Mean of the finite values (0 when there are none).
fn mean(values: impl Iterator<Item = f64>) -> f64 {
    signed_and_abs(values).0
}

/// The switch figures of the switches `events` of a run.
pub fn switch_metrics(events: &[SwitchEvent]) -> SwitchMetrics {
    let count = |cause: Option<SwitchCause>| events.iter().filter(|e| e.cause == cause).count();
    let image_error = count(Some(SwitchCause::ImageError));
    let timeout = count(Some(SwitchCause::Timeout));
    let key_crossing = count(Some(SwitchCause::KeyCrossing));
    let early_share = |cause: SwitchCause| {
        let of_cause = || events.iter().filter(move |e| e.cause == Some(cause));
        let n = of_cause().count();
        let early = of_cause().filter(|e| e.along_path_error_m < 0.0).count();
        if n > 0 {
            early as f64 / n as f64
        } else {
            0.0
        }
    };
    let to_next = || {
        events
            .iter()
            .filter(|e| e.cause != Some(SwitchCause::RouteEnd))
    };
    let along = |cause: SwitchCause| {
        signed_and_abs(
            events
                .iter()
                .filter(move |e| e.cause == Some(cause))
                .map(|e| e.along_path_error_m),
        )
    };
    let (all_mean, all_mean_abs, all_max_abs) =
        signed_and_abs(to_next().map(|e| e.along_path_error_m));
    let (ie_mean, ie_mean_abs, ie_max_abs) = along(SwitchCause::ImageError);
    let (to_mean, to_mean_abs, to_max_abs) = along(SwitchCause::Timeout);
    let (kc_mean, _, kc_max_abs) = along(SwitchCause::KeyCrossing);
    let m0: Vec<f64> = to_next().map(|e| e.m0).collect();
    let pairs = m0
        .windows(2)
        .filter(|w| w[0].is_finite() && w[1].is_finite() && w[0] != 0.0 && w[1] != 0.0);
    let (mut n_pairs, mut changes) = (0usize, 0usize);
    for w in pairs {
        n_pairs += 1;
        changes += usize::from(w[0].signum() != w[1].signum());
    }
    SwitchMetrics {
        total: events.len() as u64,
        image_error: image_error as u64,
        timeout: timeout as u64,
        key_crossing: key_crossing as u64,
        route_end: count(Some(SwitchCause::RouteEnd)) as u64,
        cause_untold: count(None) as u64,
        timeout_share: if image_error + timeout + key_crossing > 0 {
            timeout as f64 / (image_error + timeout + key_crossing) as f64
        } else {
            0.0
        },
        mean_along_path_error_m: all_mean,
        mean_abs_along_path_error_m: all_mean_abs,
        max_abs_along_path_error_m: all_max_abs,
        image_error_mean_along_path_error_m: ie_mean,
        image_error_mean_abs_along_path_error_m: ie_mean_abs,
        image_error_max_abs_along_path_error_m: ie_max_abs,
        timeout_mean_along_path_error_m: to_mean,
        timeout_mean_abs_along_path_error_m: to_mean_abs,
        timeout_max_abs_along_path_error_m: to_max_abs,
        image_error_early_share: early_share(SwitchCause::ImageError),
        timeout_early_share: early_share(SwitchCause::Timeout),
        key_crossing_mean_along_path_error_m: kc_mean,
        key_crossing_max_abs_along_path_error_m: kc_max_abs,
        route_end_along_path_error_m: along(SwitchCause::RouteEnd).0,
        mean_abs_lateral_error_m: mean(to_next().map(|e| e.lateral_error_m.abs())),
        mean_abs_heading_error_rad: mean(to_next().map(|e| e.heading_error_rad.abs())),
        mean_abs_m0: mean(m0.iter().map(|m| m.abs())),
        m0_sign_changes: if n_pairs > 0 {
            changes as f64 / n_pairs as f64
        } else {
            0.0
        },
        heading_flip_gain: flip_gain(&to_next().map(|e| e.heading_error_rad).collect::<Vec<f64>>()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(key_index: u16, cause: Option<SwitchCause>, along_m: f64, m0: f64) -> SwitchEvent {
        SwitchEvent {
            t_s: f64::from(key_index),
            key_index,
            key_s_m: 1.5 * f64::from(key_index),
            robot_s_m: 1.5 * f64::from(key_index) + along_m,
            distance_m: along_m.abs(),
            cause,
            along_path_error_m: along_m,
            lateral_error_m: -0.02,
            heading_error_rad: 0.01,
            m0,
            m_ki: 0.1,
        }
    }

    #[test]
    fn switches_are_counted_and_measured_by_cause() {
        let ie = Some(SwitchCause::ImageError);
        let to = Some(SwitchCause::Timeout);
        let events = [
            event(1, ie, -0.2, 0.05),
            event(2, to, 0.1, -0.05),
            event(3, to, -0.3, 0.02),
            event(4, ie, 0.0, f64::NAN),
            event(5, None, 0.5, 0.1),
            event(6, Some(SwitchCause::RouteEnd), -0.05, f64::NAN),
        ];
        let m = switch_metrics(&events);
        assert_eq!(
            (
                m.total,
                m.image_error,
                m.timeout,
                m.route_end,
                m.cause_untold
            ),
            (6, 2, 2, 1, 1)
        );
        assert!((m.timeout_share - 0.5).abs() < 1e-12);
        // Image error: -0.2 (early), 0.0 (not early); timeout: 0.1, -0.3.
        assert!((m.image_error_early_share - 0.5).abs() < 1e-12);
        assert!((m.timeout_early_share - 0.5).abs() < 1e-12);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(m.image_error_mean_along_path_error_m, -0.1));
        assert!(close(m.image_error_mean_abs_along_path_error_m, 0.1));
        assert!(close(m.image_error_max_abs_along_path_error_m, 0.2));
        assert!(close(m.timeout_mean_along_path_error_m, -0.1));
        assert!(close(m.timeout_mean_abs_along_path_error_m, 0.2));
        assert!(close(m.timeout_max_abs_along_path_error_m, 0.3));
        // Every switch to a next key image, the untold one included; the route end apart.
        assert!(close(m.max_abs_along_path_error_m, 0.5));
        assert!(close(m.mean_abs_along_path_error_m, 1.1 / 5.0));
        assert!(close(m.route_end_along_path_error_m, -0.05));
        assert!(close(m.mean_abs_lateral_error_m, 0.02));
        // m(0): +0.05, -0.05, +0.02, NaN, +0.1: pairs (1,2) and (2,3) change sign; 4 has no
        // m(0), so (3,4) and (4,5) are no pairs.
        assert!(close(m.mean_abs_m0, (0.05 + 0.05 + 0.02 + 0.1) / 4.0));
        assert!(close(m.m0_sign_changes, 1.0));
    }

    #[test]
    fn key_crossing_switches_count_apart_and_share_the_timeout_share() {
        let kc = Some(SwitchCause::KeyCrossing);
        let events = [
            event(1, kc, 0.02, 0.01),
            event(2, kc, -0.04, 0.01),
            event(3, Some(SwitchCause::Timeout), 0.15, 0.01),
        ];
        let m = switch_metrics(&events);
        assert_eq!((m.key_crossing, m.timeout, m.image_error), (2, 1, 0));
        assert!((m.timeout_share - 1.0 / 3.0).abs() < 1e-12);
        assert!((m.key_crossing_mean_along_path_error_m + 0.01).abs() < 1e-12);
        assert!((m.key_crossing_max_abs_along_path_error_m - 0.04).abs() < 1e-12);
        assert_eq!(m.timeout_early_share, 0.0);
    }

    #[test]
    fn a_run_without_switches_has_zeros() {
        let m = switch_metrics(&[]);
        assert_eq!(m, SwitchMetrics::default());
        let only_end = switch_metrics(&[event(1, Some(SwitchCause::RouteEnd), 0.1, f64::NAN)]);
        assert_eq!(only_end.timeout_share, 0.0);
        assert_eq!(only_end.total, 1);
    }

    #[test]
    fn the_flip_gain_is_the_slope_from_one_switch_to_the_next() {
        // Alternating and growing by 1.5 per switch: -1.5; decaying by half, same side: 0.5.
        let grow = [0.01, -0.015, 0.0225, -0.03375];
        assert!((flip_gain(&grow) + 1.5).abs() < 1e-12);
        assert!((flip_gain(&[0.08, 0.04, 0.02, 0.01]) - 0.5).abs() < 1e-12);
        assert_eq!(flip_gain(&[0.1]), 0.0);
        assert_eq!(flip_gain(&[0.0, 0.0, 0.0]), 0.0);
        // NaN pairs are left out.
        assert!((flip_gain(&[0.02, -0.02, f64::NAN, 0.04, -0.04]) + 1.0).abs() < 1e-12);
    }
}
